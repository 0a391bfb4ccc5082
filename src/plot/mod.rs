//! Figures in the paper's style, drawn with `plotters` to SVG or PNG: regions (Figs. 9 and 11),
//! searches (Figs. 16 and 17), hand designs, bench verifications (Fig. 14) and calibration profiles. The command line and the HTTP service
//! both render through this module.

mod calibration;
mod design;
mod region;
mod search;
mod verification;

pub use calibration::calibration_figure;
pub use design::{design_figure, design_figure_of};
pub use region::{RegionFigure, region_figure};
pub use search::search_figure;
pub use verification::{BenchPoint, VerificationFigure, verification_figure};

use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::Once;

/// The font every figure uses, embedded so that figures look the same on any machine (DejaVu Sans,
/// Bitstream Vera licence: `assets/fonts/LICENSE-DejaVu.txt`).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold, FontStyle::Italic, FontStyle::Oblique] {
            // The embedded font is a valid TrueType file; registering it cannot fail.
            let _ = plotters::style::register_font("sans-serif", style, FONT);
        }
    });
}

/// An image format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Scalable vector graphics.
    Svg,
    /// Portable network graphics.
    Png,
}

impl Format {
    /// The format a file name's extension asks for.
    pub fn from_path(path: &std::path::Path) -> Option<Self> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "svg" => Some(Format::Svg),
            "png" => Some(Format::Png),
            _ => None,
        }
    }

    /// The media type.
    pub fn content_type(self) -> &'static str {
        match self {
            Format::Svg => "image/svg+xml",
            Format::Png => "image/png",
        }
    }
}

/// A figure failed to draw.
#[derive(Debug, thiserror::Error)]
#[error("drawing the figure failed: {0}")]
pub struct PlotError(String);

pub(crate) fn err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError(format!("{e:?}"))
}

/// A figure that can draw itself on any plotters backend.
pub(crate) trait Figure {
    /// Its size in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws it on `root` (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, plotters::coord::Shift>) -> Result<(), PlotError>;
}

/// Renders `figure` into the chosen format.
pub(crate) fn render(figure: &impl Figure, format: Format) -> Result<Vec<u8>, PlotError> {
    register_font();
    let size = figure.size();
    match format {
        Format::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
                root.fill(&WHITE).map_err(err)?;
                figure.draw(&root)?;
                root.present().map_err(err)?;
            }
            Ok(text.into_bytes())
        }
        Format::Png => {
            let mut buf = vec![255u8; size.0 as usize * size.1 as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
                root.fill(&WHITE).map_err(err)?;
                figure.draw(&root)?;
                root.present().map_err(err)?;
            }
            let mut out = Vec::new();
            {
                let mut encoder = png::Encoder::new(&mut out, size.0, size.1);
                encoder.set_color(png::ColorType::Rgb);
                encoder.set_depth(png::BitDepth::Eight);
                let mut writer = encoder.write_header().map_err(err)?;
                writer.write_image_data(&buf).map_err(err)?;
            }
            Ok(out)
        }
    }
}

/// Outcome colours, the dashboard's (`web-ui/src/plots.ts`): permissible green, escaped near-white,
/// interference grey, jammed orange, timeout purple.
pub(crate) fn outcome_colour(letter: char) -> Option<RGBColor> {
    match letter {
        'G' => Some(RGBColor(0x66, 0xbb, 0x6a)),
        'E' => Some(RGBColor(0xec, 0xef, 0xf1)),
        'I' => Some(RGBColor(0x9e, 0x9e, 0x9e)),
        'J' => Some(RGBColor(0xff, 0xa7, 0x26)),
        'T' => Some(RGBColor(0xab, 0x47, 0xbc)),
        _ => None,
    }
}

/// The outcome letters with their names, in legend order.
pub(crate) const OUTCOMES: [(char, &str); 5] =
    [('G', "grasped (R_g)"), ('E', "escaped"), ('I', "interference at t = 0"), ('J', "jammed"), ('T', "timeout")];

/// R_a, dashed, in the dashboard's pink: apart from the object's dark outline and the fingers' blue.
pub(crate) const RA_PINK: RGBColor = RGBColor(0xd8, 0x1b, 0x60);
/// Failing R_a points and failed trials.
pub(crate) const FAIL_RED: RGBColor = RGBColor(0xc6, 0x28, 0x28);
/// Feasible trials.
pub(crate) const OK_GREEN: RGBColor = RGBColor(0x2e, 0x7d, 0x32);
/// The fingers (centres and contours).
pub(crate) const FINGER_BLUE: RGBColor = RGBColor(0x0d, 0x47, 0xa1);
/// The fingers' paths.
pub(crate) const PATH_BLUE: RGBColor = RGBColor(0x15, 0x65, 0xc0);
/// The object's outline.
pub(crate) const OBJECT_GREY: RGBColor = RGBColor(0x37, 0x47, 0x4f);

/// How a legend entry's sample is drawn.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Sample {
    /// A filled square.
    Fill(RGBColor),
    /// A line of a width, dashed or solid.
    Line(RGBColor, u32, bool),
    /// A filled dot.
    Dot(RGBColor),
    /// An open dot.
    Ring(RGBColor),
    /// A cross.
    Cross(RGBColor),
}

/// Draws a framed legend at `origin` (pixels) of `area`: one row per entry.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    origin: (i32, i32),
    entries: &[(Sample, String)],
    font: u32,
) -> Result<(), PlotError> {
    let row = (font as f64 * 1.7) as i32;
    let width = 50 + entries.iter().map(|(_, l)| l.chars().count()).max().unwrap_or(0) as i32 * (font as i32 * 6 / 10);
    let (x0, y0) = origin;
    let height = row * entries.len() as i32 + 10;
    area.draw(&Rectangle::new([(x0, y0), (x0 + width, y0 + height)], WHITE.filled())).map_err(err)?;
    area.draw(&Rectangle::new([(x0, y0), (x0 + width, y0 + height)], BLACK.stroke_width(1))).map_err(err)?;
    let style = TextStyle::from(("sans-serif", font).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    for (k, (sample, label)) in entries.iter().enumerate() {
        let y = y0 + 5 + row * k as i32 + row / 2;
        let (a, b) = (x0 + 8, x0 + 36);
        let c = (a + b) / 2;
        match *sample {
            Sample::Fill(colour) => {
                area.draw(&Rectangle::new([(a + 4, y - 7), (b - 4, y + 7)], colour.filled())).map_err(err)?;
                area.draw(&Rectangle::new([(a + 4, y - 7), (b - 4, y + 7)], RGBColor(190, 190, 190))).map_err(err)?;
            }
            Sample::Line(colour, w, false) => {
                area.draw(&PathElement::new(vec![(a, y), (b, y)], colour.stroke_width(w))).map_err(err)?;
            }
            Sample::Line(colour, w, true) => {
                area.draw(&DashedPathElement::new(vec![(a, y), (b, y)], 6, 4, colour.stroke_width(w))).map_err(err)?;
            }
            Sample::Dot(colour) => area.draw(&Circle::new((c, y), 4, colour.filled())).map_err(err)?,
            Sample::Ring(colour) => area.draw(&Circle::new((c, y), 4, colour.stroke_width(2))).map_err(err)?,
            Sample::Cross(colour) => area.draw(&Cross::new((c, y), 4, colour.stroke_width(2))).map_err(err)?,
        }
        area.draw(&Text::new(label.clone(), (b + 8, y), style.clone())).map_err(err)?;
    }
    Ok(())
}

/// Draws a title and a subtitle at the top of `root` and returns the area below them.
/// The legend of a chart's labelled series, boxed in its upper right corner, in every figure's style.
pub(crate) fn draw_series_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    font_size: u32,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", font_size))
        .draw()
        .map_err(err)
}

pub(crate) fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    subtitle: &str,
) -> Result<DrawingArea<DB, plotters::coord::Shift>, PlotError> {
    let area = root.titled(title, ("sans-serif", 24)).map_err(err)?;
    if subtitle.is_empty() {
        return Ok(area);
    }
    area.titled(subtitle, ("sans-serif", 17)).map_err(err)
}

/// The strategy a motion follows, with units: the chuck's l0, l_dot and theta_dot, or a linear hand.
pub(crate) fn strategy_text(motion: &grasplab_sim::motion::Motion) -> String {
    use grasplab_sim::motion::Motion;
    match motion {
        Motion::Chuck(c) => format!(
            "chuck: l0 = {:.1} mm, l_dot = {:.3} mm/s, theta_dot = {:.1} deg/s",
            c.l0() * 1000.0,
            c.l_dot() * 1000.0,
            c.theta_dot().to_degrees()
        ),
        Motion::Linear(l) => format!("linear hand, {} fingers", l.fingers().len()),
    }
}

/// A figure's subtitle: the strategy, its time T and the measure of its R_g.
pub(crate) fn strategy_subtitle(motion: &grasplab_sim::motion::Motion, measure: Option<(f64, bool)>) -> String {
    let mut s = format!("{}; T = {:.2} s", strategy_text(motion), motion.end_time());
    match measure {
        Some((m, false)) => s.push_str(&format!("; area of R_g = {m:.3e} m²")),
        Some((m, true)) => s.push_str(&format!("; volume of R_g = {m:.3e} m²·rad")),
        None => {}
    }
    s
}
