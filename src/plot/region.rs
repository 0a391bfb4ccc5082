//! Region figures: Fig. 9 (a 2-D region with the hand) and Fig. 11 (a 3-D region as a projection and
//! orientation slices).

use super::{
    FAIL_RED, FINGER_BLUE, Figure, Format, OBJECT_GREY, OUTCOMES, PATH_BLUE, PlotError, RA_PINK, Sample, draw_legend,
    err, outcome_colour, render, strategy_subtitle, titled,
};
use crate::spec::geometry;
use grasplab_search::{ErrorRegion, Region};
use grasplab_sim::geometry::Pose;
use grasplab_sim::grasp::{Outcome, Scenario};
use grasplab_sim::shape::Shape;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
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
        if self.region.lattice.theta.is_some() { (1650, 1180) } else { (1250, 960) }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let subtitle = strategy_subtitle(
            &self.scenario.motion,
            Some((self.region.measure(), self.region.lattice.theta.is_some())),
        );
        let body = titled(root, self.title, &subtitle)?;
        match self.region.lattice.theta {
            None => {
                let (w, _) = body.dim_in_pixel();
                let (left, right) = body.split_horizontally(w - 320);
                draw_layer(&left, self, 0, None, true)?;
                draw_legend(&right, (10, 40), &self.legend(true), 15)
            }
            Some(axis) => {
                let (left, right) = body.split_horizontally(600);
                let (top, bottom) = left.split_vertically(660);
                draw_projection(&top, self)?;
                draw_legend(&bottom, (30, 10), &self.legend(false), 15)?;
                let picked = self.slices(axis);
                let cols = 3;
                let rows = picked.len().div_ceil(cols);
                let panels = right.split_evenly((rows.max(1), cols));
                for (panel, &m) in panels.iter().zip(&picked) {
                    let caption = format!("theta = {:.0} deg", axis.value(m).to_degrees());
                    draw_layer(panel, self, m, Some(&caption), false)?;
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

    /// The orientation layers drawn: evenly spaced (every k-th layer) over those holding permissible
    /// points, at most [`MAX_SLICES`].
    fn slices(&self, axis: grasplab_search::lattice::Axis) -> Vec<usize> {
        let n = self.layer_len();
        let holds = |m: usize| (0..n).any(|j| self.region.cells[m * n + j] == Outcome::Grasped);
        let (Some(first), Some(last)) =
            ((0..axis.count).find(|&m| holds(m)), (0..axis.count).rev().find(|&m| holds(m)))
        else {
            return vec![axis.count / 2];
        };
        let stride = (last - first + 1).div_ceil(MAX_SLICES);
        (first..=last).step_by(stride).collect()
    }

    /// The R_a lattice points of layer `m` that are in the lattice but not permissible, in mm.
    fn failures(&self, m: usize) -> Vec<(f64, f64)> {
        let Some(ra) = self.ra else { return Vec::new() };
        let l = &self.region.lattice;
        ra.lattice_points(l.x.step, l.theta.map(|t| t.step))
            .into_iter()
            .filter_map(|([a, b, c], pose)| {
                let i = l.index_of(a, b, c)?;
                (l.coordinates(i).2 == m && self.region.cells[i] != Outcome::Grasped)
                    .then_some((pose.x * MM, pose.y * MM))
            })
            .collect()
    }

    /// The legend: the outcomes present, the boundary, R_a and its failing points, and the hand.
    fn legend(&self, hand: bool) -> Vec<(Sample, String)> {
        let mut entries = Vec::new();
        for (letter, name) in OUTCOMES {
            let colour = outcome_colour(letter).expect("a colour per outcome");
            if self.region.cells.iter().any(|c| c.letter() == letter) {
                let name = if !hand && letter == 'G' { "grasped (R_g; dots in 3-D)" } else { name };
                entries.push((Sample::Fill(colour), name.to_string()));
            }
        }
        entries.push((Sample::Line(BLACK, 2, false), "boundary of R_g".into()));
        if self.ra.is_some() {
            let layers = self.region.lattice.layers();
            let failing: usize = (0..layers).map(|m| self.failures(m).len()).sum();
            entries.push((Sample::Line(RA_PINK, 2, true), "R_a".into()));
            entries.push((Sample::Cross(FAIL_RED), format!("R_a point not grasped ({failing})")));
        }
        if hand {
            entries.push((Sample::Line(OBJECT_GREY, 2, false), "object at the goal".into()));
            entries.push((Sample::Dot(FINGER_BLUE), "finger at the start".into()));
            entries.push((Sample::Ring(FINGER_BLUE), "finger at the end".into()));
            entries.push((Sample::Line(PATH_BLUE, 1, true), "finger path".into()));
        }
        entries
    }
}

/// Margins that keep one millimetre as long on x as on y: `(left, right, top, bottom)` in pixels, the
/// chart centred across and at the top (under its caption).
fn equal_aspect(area: (u32, u32), labels: (u32, u32), base: u32, span: (f64, f64)) -> (u32, u32, u32, u32) {
    let w = area.0.saturating_sub(labels.1 + 2 * base) as f64;
    let h = area.1.saturating_sub(labels.0 + 2 * base) as f64;
    let scale = (w / span.0).min(h / span.1);
    let (ex, ey) = (((w - scale * span.0) / 2.0) as u32, ((h - scale * span.1) / 2.0) as u32);
    (base + ex, base + ex, base, base + 2 * ey)
}

/// One orientation layer with its cells, boundary, R_a and its failing points, and (if `hand`) the
/// object and the fingers' paths; the view takes in the fingers' start, with a margin so that nothing
/// is cut at the edges.
fn draw_layer<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: &RegionFigure<'_>,
    m: usize,
    caption: Option<&str>,
    hand: bool,
) -> Result<(), PlotError> {
    let area = match caption {
        Some(c) => area.titled(c, ("sans-serif", 15)).map_err(err)?,
        None => area.clone(),
    };
    let l = &fig.region.lattice;
    let half = 0.5 * l.x.step;
    let (mut x0, mut x1) = ((l.x.start() - half) * MM, (l.x.value(l.x.count - 1) + half) * MM);
    let (mut y0, mut y1) = ((l.y.start() - half) * MM, (l.y.value(l.y.count - 1) + half) * MM);
    let paths: Vec<Vec<(f64, f64)>> =
        if hand { geometry::finger_paths(fig.scenario).into_iter().map(mm).collect() } else { Vec::new() };
    let r = fig.scenario.finger_radius * MM;
    for p in paths.iter().flatten() {
        (x0, x1, y0, y1) = (x0.min(p.0 - r), x1.max(p.0 + r), y0.min(p.1 - r), y1.max(p.1 + r));
    }
    let pad = 0.03 * (x1 - x0).max(y1 - y0);
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let labels = if hand { (55, 65) } else { (42, 48) };
    let (ml, mr, mt, mb) = equal_aspect(area.dim_in_pixel(), labels, if hand { 20 } else { 10 }, (x1 - x0, y1 - y0));
    let mut chart = ChartBuilder::on(&area)
        .margin_left(ml)
        .margin_right(mr)
        .margin_top(mt)
        .margin_bottom(mb)
        .x_label_area_size(labels.0)
        .y_label_area_size(labels.1)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    millimetre_axes(&mut chart)
        .x_labels(if hand { 10 } else { 6 })
        .y_labels(if hand { 10 } else { 5 })
        .label_style(("sans-serif", if hand { 15 } else { 12 }))
        .axis_desc_style(("sans-serif", if hand { 16 } else { 13 }))
        .draw()
        .map_err(err)?;
    draw_cells(&mut chart, fig.region, m, 1.0)?;
    draw_boundary(&mut chart, fig.region, m)?;
    if hand {
        draw_hand(&mut chart, fig.scenario, &paths)?;
    }
    if let Some(ra) = fig.ra {
        let theta = l.theta.map_or(0.0, |t| t.value(m));
        if let Some(outline) = ra_outline(ra, theta) {
            chart.draw_series(DashedLineSeries::new(outline, 8, 5, RA_PINK.stroke_width(2))).map_err(err)?;
        }
        let size = if hand { 4 } else { 3 };
        chart
            .draw_series(fig.failures(m).into_iter().map(|p| Cross::new(p, size, FAIL_RED.stroke_width(2))))
            .map_err(err)?;
    }
    Ok(())
}

/// A chart in millimetres.
pub(super) type MmChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A millimetre chart's axes as every region figure draws them: no grid, `x [mm]` and `y [mm]`,
/// labelled in whole millimetres; the caller sets the sizes and draws.
pub(super) fn millimetre_axes<'a, 'b, DB: DrawingBackend>(
    chart: &'a mut MmChart<'b, DB>,
) -> plotters::chart::MeshStyle<'b, 'a, RangedCoordf64, RangedCoordf64, DB> {
    let mut mesh = chart.configure_mesh();
    mesh.disable_mesh()
        .x_desc("x [mm]")
        .y_desc("y [mm]")
        .x_label_formatter(&whole_millimetres)
        .y_label_formatter(&whole_millimetres);
    mesh
}

fn whole_millimetres(v: &f64) -> String {
    format!("{v:.0}")
}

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

/// The object at its goal pose (outlined), the fingers at the start (filled discs with their centres)
/// and at the end (open discs), and the finger paths (dashed), as in Fig. 9 (a).
fn draw_hand<DB: DrawingBackend>(
    chart: &mut MmChart<'_, DB>,
    s: &Scenario,
    paths: &[Vec<(f64, f64)>],
) -> Result<(), PlotError> {
    let outline = shape_outline(s.object.shape(), &s.goal);
    chart.draw_series(LineSeries::new(outline, OBJECT_GREY.stroke_width(2))).map_err(err)?;
    for path in paths {
        chart.draw_series(DashedLineSeries::new(path.clone(), 6, 4, PATH_BLUE.stroke_width(1))).map_err(err)?;
        let (start, end) = (path[0], path[path.len() - 1]);
        let disc = circle((start.0 / MM, start.1 / MM), s.finger_radius);
        chart.draw_series(std::iter::once(Polygon::new(disc.clone(), FINGER_BLUE.mix(0.3).filled()))).map_err(err)?;
        chart.draw_series(LineSeries::new(disc, FINGER_BLUE.stroke_width(1))).map_err(err)?;
        let disc = circle((end.0 / MM, end.1 / MM), s.finger_radius);
        chart.draw_series(LineSeries::new(disc, FINGER_BLUE.stroke_width(1))).map_err(err)?;
        chart.draw_series(std::iter::once(Circle::new(start, 4, FINGER_BLUE.filled()))).map_err(err)?;
        chart.draw_series(std::iter::once(Circle::new(end, 4, FINGER_BLUE.stroke_width(2)))).map_err(err)?;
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
        .caption("permissible poses (x, y, theta)", ("sans-serif", 16))
        .margin(40)
        .margin_left(120)
        .build_cartesian_3d(x0..x1, t0..t1.max(t0 + 1e-9), y0..y1.max(y0 + 1e-9))
        .map_err(err)?;
    chart.with_projection(|mut p| {
        p.yaw = 0.6;
        p.pitch = 0.35;
        p.scale = 0.8;
        p.into_matrix()
    });
    chart
        .configure_axes()
        .label_style(("sans-serif", 13))
        .x_formatter(&|v| format!("x {v:.0} mm"))
        .y_formatter(&|v| format!("theta {v:.0} deg"))
        .z_formatter(&|v| format!("y {v:.0} mm"))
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
