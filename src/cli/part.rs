//! `grasplab part FILE.svg|FILE.dxf [--tolerance M] [--units mm] [--no-center]`: the outer contour of
//! a part drawn in CAD as an `object` document on stdout; how it was made on stderr.

use super::{Failure, log, print_json, read_document};
use crate::spec::{DrawingFormat, OutlineQuery, outline_part};
use std::path::PathBuf;

/// Arguments of `part`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The drawing: an SVG or DXF file (`-` for standard input, with `--format`).
    pub drawing: PathBuf,
    /// Largest Hausdorff distance between the drawn outline and the printed polygon (m).
    #[arg(long, default_value_t = 1e-4)]
    pub tolerance: f64,
    /// The unit of a drawing that does not state its own: mm, cm, m or in.
    #[arg(long, default_value = "mm")]
    pub units: String,
    /// Keep the drawing's origin instead of centring the polygon on its area centroid.
    #[arg(long)]
    pub no_center: bool,
    /// The drawing's format when its name has no .svg or .dxf extension (svg or dxf).
    #[arg(long)]
    pub format: Option<String>,
}

/// Runs `part`.
pub fn run(args: &Args) -> Result<(), Failure> {
    let format = args
        .format
        .as_deref()
        .or_else(|| args.drawing.extension().and_then(|e| e.to_str()))
        .and_then(DrawingFormat::from_extension)
        .ok_or_else(|| {
            Failure::Drawing(format!("{}: a drawing must be .svg or .dxf (or say --format)", args.drawing.display()))
        })?;
    let query = OutlineQuery {
        units: Some(args.units.clone()),
        tolerance: Some(args.tolerance),
        center: Some(!args.no_center),
        name: None,
    };
    let options = query.options().map_err(|e| {
        // The query's pointers name the command line's options.
        let first = &e.0[0];
        Failure::Drawing(format!("--{}: {}", first.pointer.trim_start_matches('/'), first.message))
    })?;
    let bytes = read_document(&args.drawing)?;
    let part = outline_part(&bytes, format, &options)
        .map_err(|e| Failure::Drawing(format!("{}: {e}", args.drawing.display())))?;
    print_json(&part.object)?;
    let o = &part.outline;
    let holes = match o.holes {
        0 => String::new(),
        n => format!(
            ", {n} hole{} inside the outline (the polygon is the outer footprint; the floor pressure is taken as uniform over it)",
            if n == 1 { "" } else { "s" }
        ),
    };
    let units = if o.units == "drawing" { "the drawing's own".to_string() } else { o.units.clone() };
    log(&format!(
        "part: {} vertices within {:.7} m of the drawing (Hausdorff bound; tolerance {} m), area {:.9} m², units {units}{holes}",
        o.vertices, o.hausdorff, o.tolerance, o.area
    ));
    Ok(())
}
