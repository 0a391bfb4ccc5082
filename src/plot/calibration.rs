//! The calibration figure: the profile likelihood of the fingertip friction as a deviance
//! `2 (L_max − L(mu_c))`, the chi-squared threshold that bounds the confidence set, the set shaded,
//! and the estimate marked.

use super::{Figure, Format, PlotError, draw_series_legend, err, render};
use crate::spec::CalibrationResultDoc;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Draws a calibration's profile.
pub fn calibration_figure(result: &CalibrationResultDoc, format: Format) -> Result<Vec<u8>, PlotError> {
    render(&CalibrationFigure(result), format)
}

struct CalibrationFigure<'a>(&'a CalibrationResultDoc);

impl Figure for CalibrationFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let r = self.0;
        let l_max = r.profile.iter().map(|p| p.log_likelihood).fold(f64::NEG_INFINITY, f64::max);
        let deviance: Vec<(f64, f64)> =
            r.profile.iter().filter_map(|p| Some((*p.value.value()?, 2.0 * (l_max - p.log_likelihood)))).collect();
        let name = if r.parameters.finger_friction.is_some() {
            "fingertip friction mu_c"
        } else if r.parameters.pressure_centre_x.is_some() {
            "centre of pressure x [m]"
        } else {
            "centre of pressure y [m]"
        };
        let threshold = grasplab_search::calibration::chi_squared_1_quantile(r.confidence.level);
        let (x0, x1) = deviance.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
        let y1 = deviance.iter().map(|p| p.1).fold(threshold * 2.0, f64::max).min(threshold * 8.0).max(1.0);
        let [lo, hi] = r.confidence.interval.value().copied().unwrap_or([x0, x1]);
        let estimate = r.parameters.value().copied().unwrap_or(0.5 * (x0 + x1));
        let caption = format!(
            "{name}: {estimate:.4}, {:.0} % set [{lo:.4}, {hi:.4}], label noise {:.3}",
            100.0 * r.confidence.level,
            r.label_noise
        );
        let mut chart = ChartBuilder::on(root)
            .caption(caption, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, 0.0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(name)
            .y_desc("deviance 2 (L_max − L)")
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        let shade = RGBColor(187, 222, 251);
        for s in r.confidence.sets.value().into_iter().flatten() {
            chart
                .draw_series(std::iter::once(Rectangle::new([(s[0], 0.0), (s[1], y1)], shade.filled())))
                .map_err(err)?;
        }
        chart
            .draw_series(std::iter::once(Rectangle::new([(x0, 0.0), (x0, 0.0)], shade.filled())))
            .map_err(err)?
            .label(format!("{:.0} % confidence set", 100.0 * r.confidence.level))
            .legend(move |(x, y)| Rectangle::new([(x - 6, y - 5), (x + 6, y + 5)], shade.filled()));
        let blue = RGBColor(21, 101, 192);
        chart
            .draw_series(LineSeries::new(deviance.iter().map(|&(x, y)| (x, y.min(y1))), blue.stroke_width(2)))
            .map_err(err)?
            .label("profile deviance")
            .legend(move |(x, y)| PathElement::new(vec![(x - 10, y), (x + 10, y)], blue.stroke_width(2)));
        chart.draw_series(deviance.iter().map(|&(x, y)| Circle::new((x, y.min(y1)), 3, blue.filled()))).map_err(err)?;
        let grey = RGBColor(97, 97, 97);
        chart
            .draw_series(DashedLineSeries::new(vec![(x0, threshold), (x1, threshold)], 8, 5, grey.stroke_width(2)))
            .map_err(err)?
            .label(format!("chi²(1) {:.0} % = {threshold:.2}", 100.0 * r.confidence.level))
            .legend(move |(x, y)| PathElement::new(vec![(x - 10, y), (x + 10, y)], grey.stroke_width(2)));
        let red = RGBColor(198, 40, 40);
        let mu = estimate;
        chart
            .draw_series(std::iter::once(Cross::new((mu, 0.0), 7, red.stroke_width(3))))
            .map_err(err)?
            .label("estimate")
            .legend(move |(x, y)| Cross::new((x, y), 5, red.stroke_width(2)));
        draw_series_legend(&mut chart, 14)
    }
}
