//! The search figure of Fig. 16: the objective of the best strategy found against the trial, with the
//! simulations each trial took.

use super::{Figure, Format, PlotError, err, render};
use crate::spec::SearchResultDoc;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Draws a search's progress as the paper's Fig. 16.
pub fn search_figure(result: &SearchResultDoc, title: &str, format: Format) -> Result<Vec<u8>, PlotError> {
    render(&SearchFigure { result, title }, format)
}

struct SearchFigure<'a> {
    result: &'a SearchResultDoc,
    title: &'a str,
}

impl Figure for SearchFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let trials = &self.result.trials;
        let n = trials.len().max(1) as f64;
        // The objective 1/T of the best feasible strategy after each trial (0 before the first).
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
        let objective_max = trials.iter().map(|t| 1.0 / t.time).fold(1e-9, f64::max) * 1.1;
        let sims_max = trials.iter().map(|t| t.simulations as f64).fold(1.0, f64::max) * 1.1;
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .right_y_label_area_size(70)
            .build_cartesian_2d(0.5..n + 0.5, 0.0..objective_max)
            .map_err(err)?
            .set_secondary_coord(0.5..n + 0.5, 0.0..sims_max);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("trial")
            .y_desc("objective 1/T [1/s]")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(err)?;
        chart
            .configure_secondary_axes()
            .y_desc("simulations in the trial")
            .y_label_formatter(&|v| format!("{v:.0}"))
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(err)?;
        chart
            .draw_secondary_series(DashedLineSeries::new(
                trials.iter().map(|t| (t.index as f64, t.simulations as f64)),
                6,
                4,
                RGBColor(120, 120, 120).stroke_width(2),
            ))
            .map_err(err)?
            .label("simulations per trial")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(120, 120, 120)));
        chart
            .draw_series(LineSeries::new(best_so_far.iter().copied(), BLACK.stroke_width(2)))
            .map_err(err)?
            .label("objective of the best feasible strategy")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        // Every trial's own objective: filled when feasible, hollow when not.
        chart
            .draw_series(trials.iter().map(|t| {
                let style = if t.feasible { BLUE.filled() } else { RED.stroke_width(1) };
                Circle::new((t.index as f64, 1.0 / t.time), 4, style)
            }))
            .map_err(err)?;
        if let Some(k) = self.result.trials_to_optimum {
            let t = &trials[k - 1];
            chart
                .draw_series(std::iter::once(Cross::new((k as f64, 1.0 / t.time), 9, BLACK.stroke_width(3))))
                .map_err(err)?
                .label("optimum")
                .legend(|(x, y)| Cross::new((x + 10, y), 6, BLACK.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(err)?;
        Ok(())
    }
}
