//! Figures in the paper's style, drawn with `plotters` to SVG or PNG: regions (Figs. 9 and 11),
//! searches (Figs. 16 and 17), bench verifications (Fig. 14) and calibration profiles. The command line and the HTTP service
//! both render through this module.

mod calibration;
mod region;
mod search;
mod verification;

pub use calibration::calibration_figure;
pub use region::{RegionFigure, region_figure};
pub use search::search_figure;
pub use verification::{BenchPoint, VerificationFigure, verification_figure};

use plotters::prelude::*;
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

/// Outcome colours: permissible green, interference grey, jammed orange, timeout red (escaped is the
/// white background).
pub(crate) fn outcome_colour(letter: char) -> Option<RGBColor> {
    match letter {
        'G' => Some(RGBColor(76, 175, 80)),
        'I' => Some(RGBColor(200, 200, 200)),
        'J' => Some(RGBColor(255, 167, 38)),
        'T' => Some(RGBColor(229, 57, 53)),
        _ => None,
    }
}
