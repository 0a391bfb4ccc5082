//! The search figure of Fig. 16, in two panels: above, the objective 1/T of every trial (feasible or
//! not) and of the best feasible strategy found so far; below, the simulations each trial took.

use super::{FAIL_RED, Figure, Format, OK_GREEN, PATH_BLUE, PlotError, Sample, draw_legend, err, render, titled};
use crate::spec::SearchResultDoc;
use grasplab_sim::motion::Motion;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Draws a search's progress as the paper's Fig. 16; `optimum` is the optimal strategy's motion, named
/// in the subtitle with its T and the area of its R_g.
pub fn search_figure(
    result: &SearchResultDoc,
    optimum: Option<&Motion>,
    title: &str,
    format: Format,
) -> Result<Vec<u8>, PlotError> {
    render(&SearchFigure { result, optimum, title }, format)
}

struct SearchFigure<'a> {
    result: &'a SearchResultDoc,
    optimum: Option<&'a Motion>,
    title: &'a str,
}

impl SearchFigure<'_> {
    fn subtitle(&self) -> String {
        let r = self.result;
        let Some(o) = &r.optimum else { return format!("{} trials: no feasible strategy found", r.trials.len()) };
        let strategy = match self.optimum {
            Some(m) => super::strategy_text(m),
            None => o.params.0.iter().map(|(k, v)| format!("{k} = {v:.4}")).collect::<Vec<_>>().join(", "),
        };
        let mut s = format!("optimum {strategy}; T = {:.2} s", o.time);
        if let Some(a) = o.robustness {
            s.push_str(&format!("; area of R_g = {a:.3e} m²"));
        }
        if let Some(k) = r.trials_to_optimum {
            s.push_str(&format!("; at trial {k} of {}", r.trials.len()));
        }
        if r.certified {
            s.push_str(", certified");
        }
        s
    }
}

impl Figure for SearchFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1100, 900)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let body = titled(root, self.title, &self.subtitle())?;
        let (w, h) = body.dim_in_pixel();
        let (top, bottom) = body.split_vertically(h * 3 / 5);
        let trials = &self.result.trials;
        let n = trials.len().max(1) as f64;
        let x_range = 0.5..n + 0.5;
        let label_area = 80;
        // Above: the objective. A trial's own 1/T, filled green when feasible and a red cross when not,
        // and the objective of the best feasible strategy after each trial (0 before the first).
        let mut best: f64 = 0.0;
        let best_so_far: Vec<(f64, f64)> = trials
            .iter()
            .map(|t| {
                if t.feasible {
                    best = best.max(1.0 / t.time);
                }
                (t.index as f64, best)
            })
            .collect();
        let objective_max = trials.iter().map(|t| 1.0 / t.time).fold(1e-9, f64::max) * 1.5;
        let mut chart = ChartBuilder::on(&top)
            .margin(20)
            .margin_right(30)
            .x_label_area_size(45)
            .y_label_area_size(label_area)
            .build_cartesian_2d(x_range.clone(), 0.0..objective_max)
            .map_err(err)?;
        chart
            .configure_mesh()
            .max_light_lines(0)
            .bold_line_style(RGBColor(225, 225, 225))
            .x_desc("trial")
            .y_desc("objective 1/T [1/s]")
            .x_label_formatter(&trial_label)
            .y_label_formatter(&|v| format!("{v:.2}"))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 16))
            .draw()
            .map_err(err)?;
        chart.draw_series(LineSeries::new(staircase(&best_so_far), PATH_BLUE.stroke_width(2))).map_err(err)?;
        chart
            .draw_series(
                trials
                    .iter()
                    .filter(|t| t.feasible)
                    .map(|t| Circle::new((t.index as f64, 1.0 / t.time), 5, OK_GREEN.filled())),
            )
            .map_err(err)?;
        chart
            .draw_series(
                trials
                    .iter()
                    .filter(|t| !t.feasible)
                    .map(|t| Cross::new((t.index as f64, 1.0 / t.time), 5, FAIL_RED.stroke_width(2))),
            )
            .map_err(err)?;
        if let Some(k) = self.result.trials_to_optimum {
            let t = &trials[k - 1];
            chart
                .draw_series(std::iter::once(Circle::new((k as f64, 1.0 / t.time), 10, BLACK.stroke_width(2))))
                .map_err(err)?;
        }
        // The legend above the objective panel, right of the axis.
        let entries = vec![
            (Sample::Dot(OK_GREEN), "feasible trial (R_a ⊆ R_g)".to_string()),
            (Sample::Cross(FAIL_RED), "infeasible trial".to_string()),
            (Sample::Line(PATH_BLUE, 2, false), "best feasible objective so far".to_string()),
            (Sample::Ring(BLACK), "optimum".to_string()),
        ];
        draw_legend(&top, (w as i32 - 330, 25), &entries, 14)?;

        // Below: the simulations of each trial (bars) and in all trials so far (dashed, right axis).
        let sims_max = trials.iter().map(|t| t.simulations as f64).fold(1.0, f64::max) * 1.15;
        let total: Vec<(f64, f64)> = trials
            .iter()
            .scan(0.0, |sum, t| {
                *sum += t.simulations as f64;
                Some((t.index as f64, *sum))
            })
            .collect();
        let total_max = total.last().map_or(1.0, |p| p.1.max(1.0)) * 1.15;
        let mut chart = ChartBuilder::on(&bottom)
            .margin(20)
            .margin_right(30)
            .x_label_area_size(45)
            .y_label_area_size(label_area)
            .right_y_label_area_size(label_area)
            .build_cartesian_2d(x_range.clone(), 0.0..sims_max)
            .map_err(err)?
            .set_secondary_coord(x_range, 0.0..total_max);
        chart
            .configure_mesh()
            .max_light_lines(0)
            .bold_line_style(RGBColor(225, 225, 225))
            .x_desc("trial")
            .y_desc("simulations in the trial")
            .x_label_formatter(&trial_label)
            .y_label_formatter(&|v| format!("{v:.0}"))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 16))
            .draw()
            .map_err(err)?;
        chart
            .configure_secondary_axes()
            .y_desc("simulations in all trials")
            .y_label_formatter(&|v| format!("{v:.0}"))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 16))
            .draw()
            .map_err(err)?;
        let bar = RGBColor(0x90, 0xa4, 0xae);
        let half = if trials.len() > 60 { 0.5 } else { 0.35 };
        chart
            .draw_series(trials.iter().map(|t| {
                let x = t.index as f64;
                Rectangle::new([(x - half, 0.0), (x + half, t.simulations as f64)], bar.filled())
            }))
            .map_err(err)?;
        let purple = RGBColor(0x6a, 0x1b, 0x9a);
        chart
            .draw_secondary_series(DashedLineSeries::new(total.iter().copied(), 8, 5, purple.stroke_width(2)))
            .map_err(err)?;
        let entries = vec![
            (Sample::Fill(bar), "simulations in the trial (left axis)".to_string()),
            (Sample::Line(purple, 2, true), "simulations in all trials so far (right axis)".to_string()),
        ];
        draw_legend(&bottom, (label_area + 40, 25), &entries, 14)?;
        Ok(())
    }
}

/// Whole trial numbers only.
fn trial_label(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-6 { format!("{v:.0}") } else { String::new() }
}

/// A step-after line through `points`: the best objective holds until the next trial.
fn staircase(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(2 * points.len());
    for (k, &(x, y)) in points.iter().enumerate() {
        if k > 0 {
            out.push((x, points[k - 1].1));
        }
        out.push((x, y));
    }
    out
}
