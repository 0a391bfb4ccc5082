//! Region figures: Fig. 9 (a 2-D region with the hand) and Fig. 11 (a 3-D region as a projection and
//! orientation slices).

use super::{Figure, Format, PlotError, err, outcome_colour, render};
use crate::spec::geometry;
use grasplab_search::{ErrorRegion, Region};
use grasplab_sim::geometry::Pose;
use grasplab_sim::grasp::{Outcome, Scenario};
use grasplab_sim::shape::Shape;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Metres to millimetres: figures are labelled in mm.
pub(super) const MM: f64 = 1000.0;
/// Most orientation slices drawn for a 3-D region.
const MAX_SLICES: usize = 12;

/// What a region figure shows.
#[derive(Debug, Clone, Copy)]
pub struct RegionFigure<'a> {
    /// The evaluated region.
    pub region: &'a Region,
    /// The scenario whose hand and object are drawn.
    pub scenario: &'a Scenario,
    /// R_a, outlined when given.
    pub ra: Option<&'a ErrorRegion>,
    /// A title.
    pub title: &'a str,
}

/// Draws a region as the paper's Fig. 9 (2-D) or Fig. 11 (3-D).
pub fn region_figure(figure: &RegionFigure<'_>, format: Format) -> Result<Vec<u8>, PlotError> {
    render(figure, format)
}

impl Figure for RegionFigure<'_> {
    fn size(&self) -> (u32, u32) {
        if self.region.lattice.theta.is_some() { (1500, 900) } else { (900, 900) }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        match self.region.lattice.theta {
            None => draw_layer(root, self, 0, self.title, true),
            Some(axis) => {
                let (left, right) = root.split_horizontally(620);
                draw_projection(&left, self)?;
                let layers: Vec<usize> = (0..axis.count)
                    .filter(|&m| {
                        (0..self.layer_len()).any(|j| self.region.cells[m * self.layer_len() + j] == Outcome::Grasped)
                    })
                    .collect();
                let layers = if layers.is_empty() { vec![axis.count / 2] } else { layers };
                let picked: Vec<usize> = if layers.len() <= MAX_SLICES {
                    layers
                } else {
                    (0..MAX_SLICES).map(|s| layers[s * (layers.len() - 1) / (MAX_SLICES - 1)]).collect()
                };
                let cols = 4;
                let rows = picked.len().div_ceil(cols);
                let panels = right.split_evenly((rows.max(1), cols));
                for (panel, &m) in panels.iter().zip(&picked) {
                    let title = format!("theta = {:.1} deg", axis.value(m).to_degrees());
                    draw_layer(panel, self, m, &title, false)?;
                }
                Ok(())
            }
        }
    }
}

impl RegionFigure<'_> {
    fn layer_len(&self) -> usize {
        self.region.lattice.x.count * self.region.lattice.y.count
    }
}

/// One orientation layer with its cells, boundary, R_a and (if `hand`) the fingers' paths.
fn draw_layer<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: &RegionFigure<'_>,
    m: usize,
    title: &str,
    hand: bool,
) -> Result<(), PlotError> {
    let l = &fig.region.lattice;
    let half = 0.5 * l.x.step;
    let (x0, x1) = ((l.x.start() - half) * MM, (l.x.value(l.x.count - 1) + half) * MM);
    let (y0, y1) = ((l.y.start() - half) * MM, (l.y.value(l.y.count - 1) + half) * MM);
    let font = if hand { 22 } else { 13 };
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", font))
        .margin(if hand { 15 } else { 4 })
        .x_label_area_size(if hand { 45 } else { 22 })
        .y_label_area_size(if hand { 55 } else { 30 })
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(if hand { "x [mm]" } else { "" })
        .y_desc(if hand { "y [mm]" } else { "" })
        .x_labels(if hand { 10 } else { 5 })
        .y_labels(if hand { 10 } else { 5 })
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style(("sans-serif", if hand { 15 } else { 10 }))
        .draw()
        .map_err(err)?;
    draw_cells(&mut chart, fig.region, m, 1.0)?;
    if hand {
        draw_hand(&mut chart, fig.scenario)?;
    }
    draw_boundary(&mut chart, fig.region, m)?;
    if let Some(ra) = fig.ra {
        let theta = l.theta.map_or(0.0, |t| t.value(m));
        if let Some(outline) = ra_outline(ra, theta) {
            chart.draw_series(DashedLineSeries::new(outline, 8, 5, BLUE.stroke_width(2))).map_err(err)?;
        }
    }
    Ok(())
}

/// A chart in millimetres.
pub(super) type MmChart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

/// The cells of layer `m` coloured by outcome (run-length merged along each row), at `opacity`.
pub(super) fn draw_cells<DB: DrawingBackend>(
    chart: &mut MmChart<'_, DB>,
    region: &Region,
    m: usize,
    opacity: f64,
) -> Result<(), PlotError> {
    let l = &region.lattice;
    let half = 0.5 * l.x.step;
    let rows = region.rows(m);
    let mut rects = Vec::new();
    for (k, row) in rows.iter().enumerate() {
        let chars: Vec<char> = row.chars().collect();
        let mut i = 0;
        while i < chars.len() {
            let c = chars[i];
            let mut j = i;
            while j + 1 < chars.len() && chars[j + 1] == c {
                j += 1;
            }
            if let Some(colour) = outcome_colour(c) {
                let (xa, xb) = ((l.x.value(i) - half) * MM, (l.x.value(j) + half) * MM);
                let (ya, yb) = ((l.y.value(k) - half) * MM, (l.y.value(k) + half) * MM);
                rects.push(Rectangle::new([(xa, ya), (xb, yb)], colour.mix(opacity).filled()));
            }
            i = j + 1;
        }
    }
    chart.draw_series(rects).map_err(err)?;
    Ok(())
}

/// The boundary of R_g in layer `m` (marching squares).
pub(super) fn draw_boundary<DB: DrawingBackend>(
    chart: &mut MmChart<'_, DB>,
    region: &Region,
    m: usize,
) -> Result<(), PlotError> {
    for ring in grasplab_search::boundary::boundary(region, m) {
        chart
            .draw_series(LineSeries::new(ring.iter().map(|p| (p[0] * MM, p[1] * MM)), BLACK.stroke_width(2)))
            .map_err(err)?;
    }
    Ok(())
}

/// The object at its goal pose (grey), the fingers at the start (solid centres, dash-dotted contours)
/// and at the end (open centres), and the finger paths (dashed), as in Fig. 9 (a).
fn draw_hand<DB: DrawingBackend>(chart: &mut MmChart<'_, DB>, s: &Scenario) -> Result<(), PlotError> {
    let grey = RGBColor(120, 120, 120);
    let outline = shape_outline(s.object.shape(), &s.goal);
    chart.draw_series(std::iter::once(Polygon::new(outline.clone(), grey.mix(0.25).filled()))).map_err(err)?;
    chart.draw_series(LineSeries::new(outline, grey)).map_err(err)?;
    for path in geometry::finger_paths(s) {
        let path = mm(path);
        chart.draw_series(DashedLineSeries::new(path.clone(), 6, 4, BLACK.into())).map_err(err)?;
        let (start, end) = (path[0], path[path.len() - 1]);
        let contour = circle((start.0 / MM, start.1 / MM), s.finger_radius);
        chart.draw_series(DashedLineSeries::new(contour, 10, 3, grey.into())).map_err(err)?;
        chart.draw_series(std::iter::once(Circle::new(start, 4, BLACK.filled()))).map_err(err)?;
        chart.draw_series(std::iter::once(Circle::new(end, 4, BLACK.stroke_width(2)))).map_err(err)?;
    }
    Ok(())
}

fn mm(points: Vec<[f64; 2]>) -> Vec<(f64, f64)> {
    points.into_iter().map(|[x, y]| (x * MM, y * MM)).collect()
}

fn circle(centre: (f64, f64), radius: f64) -> Vec<(f64, f64)> {
    mm(geometry::circle([centre.0, centre.1], radius))
}

fn shape_outline(shape: &Shape, pose: &Pose) -> Vec<(f64, f64)> {
    mm(geometry::shape_outline(shape, pose))
}

/// R_a's outline in a layer of orientation `theta` (none when the layer is outside its range).
pub(super) fn ra_outline(ra: &ErrorRegion, theta: f64) -> Option<Vec<(f64, f64)>> {
    geometry::ra_outline(ra, theta).map(mm)
}

/// The permissible points of a 3-D region in (x, theta, y), theta up, as Fig. 11.
fn draw_projection<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, fig: &RegionFigure<'_>) -> Result<(), PlotError> {
    let l = &fig.region.lattice;
    let theta = l.theta.expect("a 3-D region");
    let (x0, x1) = (l.x.start() * MM, l.x.value(l.x.count - 1) * MM);
    let (y0, y1) = (l.y.start() * MM, l.y.value(l.y.count - 1) * MM);
    let (t0, t1) = (theta.start().to_degrees(), theta.value(theta.count - 1).to_degrees());
    let mut chart = ChartBuilder::on(area)
        .caption(fig.title, ("sans-serif", 22))
        .margin(60)
        .build_cartesian_3d(x0..x1, t0..t1.max(t0 + 1e-9), y0..y1.max(y0 + 1e-9))
        .map_err(err)?;
    chart.with_projection(|mut p| {
        p.yaw = 0.6;
        p.pitch = 0.35;
        p.scale = 0.85;
        p.into_matrix()
    });
    chart
        .configure_axes()
        .label_style(("sans-serif", 12))
        .x_formatter(&|v| format!("x {v:.0}"))
        .y_formatter(&|v| format!("{v:.0} deg"))
        .z_formatter(&|v| format!("y {v:.0}"))
        .draw()
        .map_err(err)?;
    let green = outcome_colour('G').expect("a colour for G");
    let points = fig.region.cells.iter().enumerate().filter(|(_, c)| **c == Outcome::Grasped).map(|(i, _)| {
        let p = l.pose(i);
        Circle::new((p.x * MM, p.theta.to_degrees(), p.y * MM), 2, green.filled())
    });
    chart.draw_series(points).map_err(err)?;
    Ok(())
}
