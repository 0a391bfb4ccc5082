//! The bench verification figure of Fig. 14: each physical grasp as a dot (success) or a cross
//! (failure) over the simulated region, its boundary and R_a, one panel per fingertip (and per
//! orientation layer for a 3-D region). Poses where the simulation finds interference are left out, as
//! in the paper. The colours are the dashboard's (`benchPlot` in `web-ui/src/plots.ts`): green where the
//! simulation agrees with the bench, red where it does not, R_a dashed pink.

use super::region::{MM, MmChart, draw_boundary, draw_cells, millimetre_axes, ra_outline};
use super::{FAIL_RED, Figure, Format, OK_GREEN, PlotError, RA_PINK, draw_series_legend, err, render};
use grasplab_search::{ErrorRegion, Region};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Most panels drawn.
const MAX_PANELS: usize = 6;

/// One physical grasp as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchPoint<'a> {
    /// Initial x (m).
    pub x: f64,
    /// Initial y (m).
    pub y: f64,
    /// The region layer it belongs to (0 for a 2-D region).
    pub layer: usize,
    /// Whether it succeeded.
    pub success: bool,
    /// Whether the simulation excludes it (interference at t = 0).
    pub excluded: bool,
    /// Whether the simulation agrees with it (false when excluded).
    pub agrees: bool,
    /// Its fingertip label.
    pub fingertip: &'a str,
}

/// What a verification figure shows.
#[derive(Debug, Clone, Copy)]
pub struct VerificationFigure<'a> {
    /// The simulated region.
    pub region: &'a Region,
    /// The physical grasps.
    pub points: &'a [BenchPoint<'a>],
    /// The region's R_a, drawn where its layer has one.
    pub ra: Option<&'a ErrorRegion>,
    /// A title.
    pub title: &'a str,
}

/// Draws a bench verification as the paper's Fig. 14.
pub fn verification_figure(figure: &VerificationFigure<'_>, format: Format) -> Result<Vec<u8>, PlotError> {
    render(figure, format)
}

impl VerificationFigure<'_> {
    /// The panels: (fingertip, layer), in first-seen order.
    fn panels(&self) -> Vec<(&str, usize)> {
        let mut panels: Vec<(&str, usize)> = Vec::new();
        for p in self.points {
            if !panels.contains(&(p.fingertip, p.layer)) {
                panels.push((p.fingertip, p.layer));
            }
        }
        if panels.is_empty() {
            panels.push(("", 0));
        }
        panels.truncate(MAX_PANELS);
        panels
    }
}

impl Figure for VerificationFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let n = self.panels().len() as u32;
        let cols = n.min(3);
        (800 * cols, 840 * n.div_ceil(cols))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let panels = self.panels();
        let cols = panels.len().min(3);
        let areas = root.split_evenly((panels.len().div_ceil(cols), cols));
        for (area, &(tip, layer)) in areas.iter().zip(&panels) {
            let mut caption = self.title.to_string();
            if !tip.is_empty() {
                caption = format!("{caption} — {tip} fingertip");
            }
            if let Some(theta) = self.region.lattice.theta {
                caption = format!("{caption}, theta = {:.1} deg", theta.value(layer).to_degrees());
            }
            let points: Vec<&BenchPoint<'_>> =
                self.points.iter().filter(|p| p.fingertip == tip && p.layer == layer && !p.excluded).collect();
            draw_panel(area, self.region, self.ra, layer, &caption, &points)?;
        }
        Ok(())
    }
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    region: &Region,
    ra: Option<&ErrorRegion>,
    layer: usize,
    caption: &str,
    points: &[&BenchPoint<'_>],
) -> Result<(), PlotError> {
    let l = &region.lattice;
    let half = 0.5 * l.x.step;
    let (mut x0, mut x1) = ((l.x.start() - half) * MM, (l.x.value(l.x.count - 1) + half) * MM);
    let (mut y0, mut y1) = ((l.y.start() - half) * MM, (l.y.value(l.y.count - 1) + half) * MM);
    // The view takes in every mark, with a margin, so that no dot or cross is cut at an edge.
    for p in points {
        (x0, x1, y0, y1) = (x0.min(p.x * MM), x1.max(p.x * MM), y0.min(p.y * MM), y1.max(p.y * MM));
    }
    let pad = 0.04 * (x1 - x0).max(y1 - y0);
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let mut chart: MmChart<'_, DB> = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 20))
        .margin(25)
        .x_label_area_size(50)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    millimetre_axes(&mut chart)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(err)?;
    // The simulated cells faintly, so that the marks and the boundary stand out.
    draw_cells(&mut chart, region, layer, 0.25)?;
    draw_boundary(&mut chart, region, layer)?;
    let theta = l.theta.map_or(0.0, |t| t.value(layer));
    if let Some(outline) = ra.and_then(|ra| ra_outline(ra, theta)) {
        chart
            .draw_series(DashedLineSeries::new(outline, 8, 5, RA_PINK.stroke_width(2)))
            .map_err(err)?
            .label("R_a")
            .legend(move |(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], RA_PINK.stroke_width(2)));
    }
    // Shape by the bench (dot: success, cross: failure), colour by agreement with the simulation.
    let colour = |p: &BenchPoint<'_>| if p.agrees { OK_GREEN } else { FAIL_RED };
    chart
        .draw_series(
            points.iter().filter(|p| p.success).map(|p| Circle::new((p.x * MM, p.y * MM), 5, colour(p).filled())),
        )
        .map_err(err)?
        .label("bench success")
        .legend(|(x, y)| Circle::new((x, y), 4, BLACK.filled()));
    chart
        .draw_series(
            points
                .iter()
                .filter(|p| !p.success)
                .map(|p| Cross::new((p.x * MM, p.y * MM), 6, colour(p).stroke_width(2))),
        )
        .map_err(err)?
        .label("bench failure")
        .legend(|(x, y)| Cross::new((x, y), 5, BLACK.stroke_width(2)));
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
        .map_err(err)?
        .label("agrees with the simulation")
        .legend(|(x, y)| Rectangle::new([(x - 6, y - 5), (x + 6, y + 5)], OK_GREEN.filled()));
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
        .map_err(err)?
        .label("disagrees")
        .legend(|(x, y)| Rectangle::new([(x - 6, y - 5), (x + 6, y + 5)], FAIL_RED.filled()));
    draw_series_legend(&mut chart, 16)
}
