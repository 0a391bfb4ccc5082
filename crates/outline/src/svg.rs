//! SVG drawings: `usvg` parses and normalises the document (shapes become paths, arcs become
//! cubics, every transform is resolved) and `kurbo` flattens the curves.
//!
//! Scale: when the root `<svg>` gives its `width` in an absolute unit (`mm`, `cm`, `in`, `pt`, `pc`,
//! `Q`), as CAD programs write it, the drawing is read at that physical size (usvg's user space is
//! CSS pixels, 96 to the inch). Otherwise one user unit of the outermost coordinate system is one
//! [`Options::units`]. SVG's y axis points down; the pieces are mirrored to y up, so that the part is
//! seen as drawn and counter-clockwise keeps its meaning.

use crate::{Drawing, Options, OutlineError, Piece, Scale, flattening_tolerance};
use kurbo::{PathEl, Point as KPoint};

/// Metres per CSS pixel (96 px to the inch).
const METRES_PER_PX: f64 = 0.0254 / 96.0;

/// Most points of one flattened path: a tolerance far below the drawing's precision must not
/// exhaust memory.
const MAX_PATH_POINTS: usize = 1_000_000;

/// Units of an SVG length that fix its physical size.
const ABSOLUTE_UNITS: [&str; 6] = ["mm", "cm", "in", "pt", "pc", "Q"];

/// The pieces of every path of an SVG document.
pub fn read(bytes: &[u8], options: &Options) -> Result<Drawing, OutlineError> {
    let text = std::str::from_utf8(bytes).map_err(|_| OutlineError::Unreadable("the SVG is not UTF-8 text".into()))?;
    let root = usvg::roxmltree::Document::parse(text)
        .map_err(|e| OutlineError::Unreadable(format!("not a readable SVG: {e}")))?;
    let width = root.root_element().attribute("width").unwrap_or("").trim().to_string();
    let physical = ABSOLUTE_UNITS.iter().any(|u| width.ends_with(u));
    let (metres, scale) = if physical {
        (METRES_PER_PX, Scale::Drawing)
    } else {
        (options.units.metres(), Scale::Assumed(options.units))
    };
    let tree = usvg::Tree::from_str(text, &usvg::Options::default())
        .map_err(|e| OutlineError::Unreadable(format!("not a readable SVG: {e}")))?;
    let mut pieces = Vec::new();
    let tolerance = flattening_tolerance(options) / metres;
    collect(tree.root(), metres, tolerance, &mut pieces)?;
    Ok(Drawing { pieces, scale })
}

fn collect(group: &usvg::Group, metres: f64, tolerance: f64, out: &mut Vec<Piece>) -> Result<(), OutlineError> {
    for node in group.children() {
        match node {
            usvg::Node::Group(g) => collect(g, metres, tolerance, out)?,
            usvg::Node::Path(p) => path_pieces(p, metres, tolerance, out)?,
            _ => {}
        }
    }
    Ok(())
}

fn path_pieces(path: &usvg::Path, metres: f64, tolerance: f64, out: &mut Vec<Piece>) -> Result<(), OutlineError> {
    use usvg::tiny_skia_path::PathSegment;
    let ts = path.abs_transform();
    let map = |p: usvg::tiny_skia_path::Point| {
        let (x, y) = (f64::from(p.x), f64::from(p.y));
        KPoint::new(
            f64::from(ts.sx) * x + f64::from(ts.kx) * y + f64::from(ts.tx),
            f64::from(ts.ky) * x + f64::from(ts.sy) * y + f64::from(ts.ty),
        )
    };
    let mut elements = Vec::new();
    let mut curved = Vec::new();
    for segment in path.data().segments() {
        match segment {
            PathSegment::MoveTo(p) => {
                elements.push(PathEl::MoveTo(map(p)));
                curved.push(false);
            }
            PathSegment::LineTo(p) => elements.push(PathEl::LineTo(map(p))),
            PathSegment::QuadTo(a, p) => {
                elements.push(PathEl::QuadTo(map(a), map(p)));
                if let Some(c) = curved.last_mut() {
                    *c = true;
                }
            }
            PathSegment::CubicTo(a, b, p) => {
                elements.push(PathEl::CurveTo(map(a), map(b), map(p)));
                if let Some(c) = curved.last_mut() {
                    *c = true;
                }
            }
            PathSegment::Close => elements.push(PathEl::ClosePath),
        }
    }
    let mut subpath = 0;
    let mut current: Option<Piece> = None;
    let mut overflow = false;
    kurbo::flatten(elements, tolerance, |el| match el {
        PathEl::MoveTo(p) => {
            out.extend(current.take());
            current = Some(Piece {
                points: vec![[p.x * metres, -p.y * metres]],
                closed: false,
                curved: curved.get(subpath).copied().unwrap_or(false),
            });
            subpath += 1;
        }
        PathEl::LineTo(p) => {
            if let Some(c) = current.as_mut() {
                if c.points.len() >= MAX_PATH_POINTS {
                    overflow = true;
                } else {
                    c.points.push([p.x * metres, -p.y * metres]);
                }
            }
        }
        PathEl::ClosePath => {
            if let Some(mut c) = current.take() {
                c.closed = true;
                out.push(c);
            }
        }
        _ => {}
    });
    out.extend(current);
    if overflow {
        return Err(OutlineError::Option(
            "the tolerance is too fine for this drawing: flattening it needs more than a million points".into(),
        ));
    }
    Ok(())
}
