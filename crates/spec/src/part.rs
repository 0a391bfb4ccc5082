//! Part outlines from CAD drawings (docs/formats/part.md): a drawing's bytes to an `object`
//! document, with the report of how the outline was made. `grasplab part` and the service's
//! drawing uploads (`POST /api/objects`, `POST /api/objects/preview`) both call [`outline_part`].

use super::{Errors, ObjectDoc, ShapeKind};
use grasplab_outline::{Options, OutlineError, Scale, Unit};
use serde::{Deserialize, Serialize};

/// The drawing formats a part outline is read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DrawingFormat {
    /// SVG (`image/svg+xml`, `.svg`).
    Svg,
    /// DXF (`application/dxf`, `image/vnd.dxf`, `.dxf`).
    Dxf,
}

impl DrawingFormat {
    /// The format a file's extension names (`.svg`, `.dxf`, any case).
    pub fn from_extension(ext: &str) -> Option<Self> {
        match ext.to_ascii_lowercase().as_str() {
            "svg" => Some(DrawingFormat::Svg),
            "dxf" => Some(DrawingFormat::Dxf),
            _ => None,
        }
    }

    /// The format a media type's essence names.
    pub fn from_media_type(essence: &str) -> Option<Self> {
        match essence {
            "image/svg+xml" => Some(DrawingFormat::Svg),
            "application/dxf" | "image/vnd.dxf" | "image/x-dxf" | "application/x-dxf" => Some(DrawingFormat::Dxf),
            _ => None,
        }
    }
}

/// `?units=&tolerance=&center=` of a drawing upload, and the options of `grasplab part`.
#[derive(Debug, Clone, Default, Deserialize, utoipa::IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct OutlineQuery {
    /// The unit of a drawing that does not state one: `mm` (default), `cm`, `m` or `in`.
    pub units: Option<String>,
    /// Largest Hausdorff distance between the drawn outline and the polygon (m, default 0.0001).
    #[param(minimum = 1e-7, maximum = 0.01)]
    pub tolerance: Option<f64>,
    /// Centre the polygon on its area centroid (default true).
    pub center: Option<bool>,
    /// A name for the stored object (default empty).
    pub name: Option<String>,
}

impl OutlineQuery {
    /// The outline options, or the field errors of the query (pointers `/units`, `/tolerance`).
    pub fn options(&self) -> Result<Options, super::Invalid> {
        let mut errors = Errors::default();
        let mut options = Options { center: self.center.unwrap_or(true), ..Options::default() };
        if let Some(u) = &self.units {
            match Unit::from_name(u) {
                Some(u) => options.units = u,
                None => errors.push("/units", "must be one of `mm`, `cm`, `m`, `in`"),
            }
        }
        let (min, max) = (grasplab_outline::MIN_TOLERANCE, grasplab_outline::MAX_TOLERANCE);
        if let Some(t) = self.tolerance.and_then(|t| errors.within("/tolerance", t, min, max)) {
            options.tolerance = t;
        }
        errors.finish(Some(options))
    }
}

/// How a part's outline was made from its drawing.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct OutlineReportDoc {
    /// Upper bound of the Hausdorff distance between the drawn outer contour and the polygon (m).
    pub hausdorff: f64,
    /// The tolerance asked for (m).
    pub tolerance: f64,
    /// Vertices of the polygon.
    pub vertices: usize,
    /// Contours inside the outer one (holes). The polygon is the outer footprint: the floor pressure
    /// is taken as uniform over it, holes included.
    pub holes: usize,
    /// The polygon's area (m²).
    pub area: f64,
    /// The drawing's unit: `mm`, `cm`, `m`, `in`, or `drawing` when the drawing stated its own.
    pub units: String,
    /// Where the polygon's origin (its area centroid, unless not centred) lies in the drawing (m, y up).
    pub origin: [f64; 2],
}

/// A drawing outlined: the object document, its report and the flattened outline it simplifies.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct PartDoc {
    /// The `object` document (a polygon, m, counter-clockwise).
    pub object: ObjectDoc,
    /// How it was made.
    pub outline: OutlineReportDoc,
    /// The flattened outer contour before simplification, in the object's frame (m).
    pub flattened: Vec<[f64; 2]>,
}

/// Printed coordinates are rounded to 1/this of a metre: a nanometre, far below any drawing's
/// precision and the simulator's contact tolerances, and it keeps the document readable.
const COORDINATES_PER_METRE: f64 = 1e9;

fn rounded(p: [f64; 2]) -> [f64; 2] {
    // Dividing by the whole number gives the double nearest the decimal, which prints short.
    let r = |v: f64| (v * COORDINATES_PER_METRE).round() / COORDINATES_PER_METRE;
    let (x, y) = (r(p[0]), r(p[1]));
    // -0 prints as "-0.0".
    [x + 0.0, y + 0.0]
}

/// Outlines a drawing: its outer contour as an `object` polygon validated as a Scenario's object
/// would be, or why it has none (one line).
pub fn outline_part(bytes: &[u8], format: DrawingFormat, options: &Options) -> Result<PartDoc, OutlineError> {
    let part = match format {
        DrawingFormat::Svg => grasplab_outline::from_svg(bytes, options)?,
        DrawingFormat::Dxf => grasplab_outline::from_dxf(bytes, options)?,
    };
    let vertices: Vec<[f64; 2]> = part.vertices.iter().copied().map(rounded).collect();
    let object =
        ObjectDoc { shape: ShapeKind::Polygon, radius: None, width: None, height: None, vertices: Some(vertices) };
    let mut errors = Errors::default();
    if object.to_shape("/object", &mut errors).is_none() {
        let first = errors.into_vec().into_iter().next().map_or_else(String::new, |e| e.message);
        return Err(OutlineError::Unreadable(format!("the outline is not a valid object: {first}")));
    }
    let units = match part.scale {
        Scale::Drawing => "drawing",
        Scale::Assumed(Unit::Millimetre) => "mm",
        Scale::Assumed(Unit::Centimetre) => "cm",
        Scale::Assumed(Unit::Metre) => "m",
        Scale::Assumed(Unit::Inch) => "in",
    };
    Ok(PartDoc {
        outline: OutlineReportDoc {
            hausdorff: part.hausdorff,
            tolerance: options.tolerance,
            vertices: part.vertices.len(),
            holes: part.holes,
            area: part.area,
            units: units.to_string(),
            origin: part.origin,
        },
        object,
        flattened: part.flattened.into_iter().map(rounded).collect(),
    })
}
