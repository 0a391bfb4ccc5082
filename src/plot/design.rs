//! The design figure: every candidate hand against its total cycle time. A complete hand is a dot at
//! its total (green), a pruned one a ring at the bound that pruned it (its total lies above), an
//! infeasible one a red cross along the top; the best hand is circled.

use super::{FAIL_RED, Figure, Format, OK_GREEN, PlotError, Sample, draw_legend, err, render, titled};
use crate::spec::DesignResultDoc;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::Deserialize;

/// Pruned hands' bounds.
const BOUND_GREY: RGBColor = RGBColor(0x78, 0x90, 0x9c);

/// Draws a design's candidates against their total cycle time.
pub fn design_figure(result: &DesignResultDoc, format: Format) -> Result<Vec<u8>, PlotError> {
    design_figure_of(&serde_json::to_value(result).map_err(err)?, format)
}

/// Draws a stored DesignResult (JSON) as [`design_figure`] does.
pub fn design_figure_of(result: &serde_json::Value, format: Format) -> Result<Vec<u8>, PlotError> {
    let result = Plotted::deserialize(result).map_err(err)?;
    render(&DesignFigure { result: &result }, format)
}

/// What the figure reads of a DesignResult.
#[derive(Debug, Deserialize)]
struct Plotted {
    best: Option<PlottedBest>,
    candidates: Vec<PlottedCandidate>,
    searches: usize,
    pairs: usize,
    evaluations: u64,
    certified: bool,
}

#[derive(Debug, Deserialize)]
struct PlottedBest {
    hand: PlottedHand,
    total_time: f64,
}

#[derive(Debug, Deserialize)]
struct PlottedCandidate {
    hand: PlottedHand,
    status: String,
    total_time: Option<f64>,
    bound: Option<f64>,
}

#[derive(Debug, Deserialize)]
struct PlottedHand {
    fingers: usize,
    finger_radius: f64,
    friction: f64,
}

struct DesignFigure<'a> {
    result: &'a Plotted,
}

impl DesignFigure<'_> {
    fn subtitle(&self) -> String {
        let r = self.result;
        let mut s = match &r.best {
            Some(b) => format!(
                "best: {} fingers, r_F = {:.1} mm, mu_c = {}; total {:.3} s",
                b.hand.fingers,
                b.hand.finger_radius * 1000.0,
                b.hand.friction,
                b.total_time
            ),
            None => "no candidate serves every part".to_string(),
        };
        s.push_str(&format!("; {} searches of {} pairs, {} simulations", r.searches, r.pairs, r.evaluations));
        if r.certified {
            s.push_str(", certified");
        }
        s
    }
}

/// A hand's short label: fingers, radius (mm) and friction.
fn hand_label(r: &Plotted, index: usize) -> String {
    let h = &r.candidates[index].hand;
    format!("{}f {:.1}mm μ{}", h.fingers, h.finger_radius * 1000.0, h.friction)
}

impl Figure for DesignFigure<'_> {
    fn size(&self) -> (u32, u32) {
        // Room for each candidate's label under its column.
        let n = self.result.candidates.len() as u32;
        ((110 * n + 200).max(1100), 700)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let body = titled(root, "Candidate hands against the weighted cycle time", &self.subtitle())?;
        let r = self.result;
        let n = r.candidates.len().max(1);
        let value = |c: &PlottedCandidate| c.total_time.or(c.bound);
        let top = r.candidates.iter().filter_map(value).fold(1e-9, f64::max) * 1.25;
        let x_range = -0.5..n as f64 - 0.5;
        let mut chart = ChartBuilder::on(&body)
            .margin(20)
            .margin_right(30)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(x_range, 0.0..top)
            .map_err(err)?;
        let label_style = TextStyle::from(("sans-serif", 13).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
        chart
            .configure_mesh()
            .max_light_lines(0)
            .bold_line_style(RGBColor(225, 225, 225))
            .x_labels(n.min(64))
            .x_label_style(label_style)
            .x_label_formatter(&|v| {
                let k = v.round();
                if (v - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < r.candidates.len() {
                    hand_label(r, k as usize)
                } else {
                    String::new()
                }
            })
            .y_desc("total cycle time sum w_p T_p [s]")
            .y_label_formatter(&|v| format!("{v:.1}"))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 16))
            .draw()
            .map_err(err)?;
        let at = |k: usize| k as f64;
        let complete = r.candidates.iter().enumerate().filter_map(|(k, c)| c.total_time.map(|t| (at(k), t)));
        chart.draw_series(complete.map(|p| Circle::new(p, 6, OK_GREEN.filled()))).map_err(err)?;
        let pruned = r.candidates.iter().enumerate().filter(|(_, c)| c.status == "pruned");
        let pruned: Vec<(f64, f64)> = pruned.filter_map(|(k, c)| c.bound.map(|b| (at(k), b))).collect();
        chart.draw_series(pruned.iter().map(|&p| Circle::new(p, 6, BOUND_GREY.stroke_width(2)))).map_err(err)?;
        chart
            .draw_series(pruned.iter().map(|&(x, b)| {
                PathElement::new(vec![(x, b), (x, (b + 0.06 * top).min(top))], BOUND_GREY.stroke_width(2))
            }))
            .map_err(err)?;
        let infeasible = r.candidates.iter().enumerate().filter(|(_, c)| c.status == "infeasible");
        chart
            .draw_series(infeasible.map(|(k, _)| Cross::new((at(k), 0.95 * top), 6, FAIL_RED.stroke_width(2))))
            .map_err(err)?;
        if let Some(best) = &r.best
            && let Some(k) = r.candidates.iter().position(|c| c.status == "optimal")
        {
            chart
                .draw_series(std::iter::once(Circle::new((at(k), best.total_time), 12, BLACK.stroke_width(2))))
                .map_err(err)?;
        }
        let (w, _) = body.dim_in_pixel();
        let entries = vec![
            (Sample::Dot(OK_GREEN), "every part served: total".to_string()),
            (Sample::Ring(BOUND_GREY), "pruned: bound above the best".to_string()),
            (Sample::Cross(FAIL_RED), "infeasible: a part no strategy serves".to_string()),
            (Sample::Ring(BLACK), "best hand".to_string()),
        ];
        draw_legend(&body, (w as i32 - 360, 25), &entries, 14)?;
        Ok(())
    }
}
