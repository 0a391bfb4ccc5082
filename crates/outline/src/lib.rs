//! Part outlines from CAD drawings: the outer contour of a part drawn as SVG or DXF, as the
//! counter-clockwise polygon of at most a vertex cap that the simulator takes as an object.
//!
//! Layout:
//! - [`svg`] and [`dxf`] read a drawing (bytes in) into [`Piece`]s in metres: every curve is
//!   flattened into a polyline within a share ([`FLATTEN_SHARE`]) of the tolerance;
//! - [`outline`] chains open pieces end to end into closed contours, refuses open, self-crossing or
//!   separate outlines, takes the outer contour (holes inside it are counted, not kept), orients it
//!   counter-clockwise, simplifies it ([`simplify`]) within the rest of the tolerance and centres it
//!   on its area centroid;
//! - [`geometry`]: areas, centroids, containment and the crossing test.
//!
//! The crate reads no file, no clock and no environment: the caller passes the bytes and every
//! choice (tolerance, fallback unit, vertex cap, centring) in [`Options`].

pub mod dxf;
pub mod geometry;
pub mod simplify;
pub mod svg;

use geometry::{Point, centroid, contains, double_area, first_crossing, norm, sub};

/// The share of the tolerance spent on flattening curves; the rest bounds the simplification.
pub const FLATTEN_SHARE: f64 = 0.25;

/// Two ends of pieces closer than this fraction of the drawing's size are the same point: CAD
/// programs write the shared end of two entities from separate computations (an arc's end from its
/// angle, a line's from its coordinates), and SVG coordinates are single precision (about 6e-8
/// relative), so exact equality would leave most drawn outlines open.
pub const JOIN_RELATIVE: f64 = 1e-6;

/// Most points one flattened curve may have, so that a tolerance far below the drawing's precision
/// cannot exhaust memory.
pub const MAX_CURVE_POINTS: usize = 100_000;

/// A length unit of a drawing that does not say its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// Millimetres.
    Millimetre,
    /// Centimetres.
    Centimetre,
    /// Metres.
    Metre,
    /// Inches.
    Inch,
}

impl Unit {
    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            Unit::Millimetre => 1e-3,
            Unit::Centimetre => 1e-2,
            Unit::Metre => 1.0,
            Unit::Inch => 0.0254,
        }
    }

    /// The unit named `mm`, `cm`, `m` or `in`.
    pub fn from_name(name: &str) -> Option<Unit> {
        match name {
            "mm" => Some(Unit::Millimetre),
            "cm" => Some(Unit::Centimetre),
            "m" => Some(Unit::Metre),
            "in" => Some(Unit::Inch),
            _ => None,
        }
    }
}

/// How a drawing becomes an outline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Largest Hausdorff distance (m) between the drawn outer contour and the polygon (default 1e-4 m).
    pub tolerance: f64,
    /// The unit of a drawing that does not state one (default millimetres).
    pub units: Unit,
    /// Most vertices of the polygon (default 256, the simulator's cap).
    pub max_vertices: usize,
    /// Move the polygon so that its area centroid is the origin (default true).
    pub center: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options { tolerance: 1e-4, units: Unit::Millimetre, max_vertices: 256, center: true }
    }
}

/// A polyline of a drawing in metres, closed (its last point joins its first) or open.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    /// The points (m), y up.
    pub points: Vec<Point>,
    /// Whether the drawing closed it.
    pub closed: bool,
    /// Whether it was flattened from a curve (its points then lie within the flattening tolerance).
    pub curved: bool,
}

/// Where the scale of a drawing came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scale {
    /// The drawing states its unit (an SVG width in mm, cm, in, pt or pc; a DXF `$INSUNITS`).
    Drawing,
    /// The drawing states none; [`Options::units`] was used.
    Assumed(Unit),
}

/// A drawing's pieces and the scale they were read at.
#[derive(Debug, Clone, PartialEq)]
pub struct Drawing {
    /// The pieces (m).
    pub pieces: Vec<Piece>,
    /// Where metres came from.
    pub scale: Scale,
}

/// The outline of a part.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// The polygon (m), counter-clockwise, at most [`Options::max_vertices`] vertices.
    pub vertices: Vec<Point>,
    /// Upper bound (m) of the Hausdorff distance between the drawn outer contour and the polygon:
    /// the flattening tolerance when a curve was flattened, plus the simplification's bound.
    pub hausdorff: f64,
    /// The flattened outer contour (m) in the same frame, counter-clockwise: what was simplified.
    pub flattened: Vec<Point>,
    /// How many contours lie inside the outer one (holes; the polygon is the outer footprint).
    pub holes: usize,
    /// The area of the polygon (m²).
    pub area: f64,
    /// Where the polygon's origin lies in the drawing's frame (m): its area centroid when centred.
    pub origin: Point,
    /// Where the drawing's scale came from.
    pub scale: Scale,
}

/// Why a drawing gives no part outline. Messages are one line, lowercase, and place the problem
/// in millimetres of the drawing's frame.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OutlineError {
    /// The bytes are not a drawing of this format.
    #[error("{0}")]
    Unreadable(String),
    /// An option is out of range.
    #[error("{0}")]
    Option(String),
    /// The drawing holds an entity this reader does not flatten.
    #[error("the drawing holds {0}, which is not supported: convert it to polylines or arcs")]
    Unsupported(String),
    /// The drawing states a unit this reader does not know.
    #[error("the drawing's unit ({0}) is not supported: save it in mm, cm, m or inches")]
    UnsupportedUnit(String),
    /// Nothing to outline.
    #[error("the drawing holds no outline (no path, polyline, arc, circle or line)")]
    Empty,
    /// A contour does not close.
    #[error("the outline is open: a contour ends at {} without joining another", mm(*.0))]
    Open(Point),
    /// A contour crosses or touches itself.
    #[error("the outline crosses itself near {}", mm(*.0))]
    SelfIntersecting(Point),
    /// Two contours cross or touch.
    #[error("two contours of the outline cross near {}", mm(*.0))]
    Crossing(Point),
    /// More than one outer contour.
    #[error("the drawing holds {0} separate outlines; a part is one outer contour (holes inside it are allowed)")]
    Multiple(usize),
    /// A contour inside a hole: a second part, or an island.
    #[error("a contour near {} lies inside a hole of the outline; a part is one outer contour", mm(*.0))]
    Island(Point),
    /// The outline has no area.
    #[error("the outer contour encloses no area")]
    Degenerate,
    /// The tolerance asks for more vertices than the cap.
    #[error(
        "the outline needs {needed} vertices within {tolerance} m but at most {cap} are allowed; a tolerance of {fits:.7} m fits"
    )]
    TooManyVertices {
        /// Vertices needed within the tolerance.
        needed: usize,
        /// The cap.
        cap: usize,
        /// The tolerance asked for (m).
        tolerance: f64,
        /// A tolerance (m) whose polygon fits the cap.
        fits: f64,
    },
}

fn mm(p: Point) -> String {
    format!("({:.3}, {:.3}) mm", p[0] * 1e3, p[1] * 1e3)
}

/// Reads an SVG drawing and outlines it.
pub fn from_svg(bytes: &[u8], options: &Options) -> Result<Part, OutlineError> {
    check(options)?;
    outline(svg::read(bytes, options)?, options)
}

/// Reads a DXF drawing and outlines it.
pub fn from_dxf(bytes: &[u8], options: &Options) -> Result<Part, OutlineError> {
    check(options)?;
    outline(dxf::read(bytes, options)?, options)
}

/// Smallest accepted tolerance (m): below a micrometre a drawing's own precision is coarser.
pub const MIN_TOLERANCE: f64 = 1e-7;
/// Largest accepted tolerance (m).
pub const MAX_TOLERANCE: f64 = 0.01;

fn check(options: &Options) -> Result<(), OutlineError> {
    let t = options.tolerance;
    if !(t.is_finite() && (MIN_TOLERANCE..=MAX_TOLERANCE).contains(&t)) {
        return Err(OutlineError::Option(format!(
            "the tolerance must be a number in [{MIN_TOLERANCE}, {MAX_TOLERANCE}] m, not {t}"
        )));
    }
    if options.max_vertices < 3 {
        return Err(OutlineError::Option("the vertex cap must be at least 3".into()));
    }
    Ok(())
}

/// The flattening tolerance (m) of a drawing read with `options`.
pub fn flattening_tolerance(options: &Options) -> f64 {
    options.tolerance * FLATTEN_SHARE
}

/// The part outlined by a drawing's pieces.
pub fn outline(drawing: Drawing, options: &Options) -> Result<Part, OutlineError> {
    check(options)?;
    let Drawing { pieces, scale } = drawing;
    let pieces: Vec<Piece> = pieces.into_iter().filter(|p| !p.points.is_empty()).collect();
    let size = drawing_size(&pieces);
    if pieces.is_empty() || size <= 0.0 {
        return Err(OutlineError::Empty);
    }
    let join = JOIN_RELATIVE * size;
    let (mut contours, curved) = chain(pieces, join)?;
    for c in &mut contours {
        *c = clean(c, join);
    }
    contours.retain(|c| c.len() >= 3);
    // Crossings first: a symmetric bow tie has no signed area, and is a crossing, not a sliver.
    if let Some((c1, e1, c2, _)) = first_crossing(&contours) {
        let at = contours[c1][e1];
        return Err(if c1 == c2 { OutlineError::SelfIntersecting(at) } else { OutlineError::Crossing(at) });
    }
    contours.retain(|c| double_area(c).abs() > 0.0);
    if contours.is_empty() {
        return Err(OutlineError::Degenerate);
    }
    let outer = (0..contours.len())
        .max_by(|&i, &j| double_area(&contours[i]).abs().total_cmp(&double_area(&contours[j]).abs()))
        .unwrap_or(0);
    let mut holes = Vec::new();
    let mut separate = 1;
    for (i, c) in contours.iter().enumerate().filter(|(i, _)| *i != outer) {
        if contains(&contours[outer], c[0]) {
            holes.push(i);
        } else {
            separate += 1;
        }
    }
    if separate > 1 {
        return Err(OutlineError::Multiple(separate));
    }
    for &i in &holes {
        if holes.iter().any(|&h| h != i && contains(&contours[h], contours[i][0])) {
            return Err(OutlineError::Island(contours[i][0]));
        }
    }
    let mut flattened = contours.swap_remove(outer);
    if double_area(&flattened) < 0.0 {
        flattened.reverse();
    }
    let flatten_error = if curved { flattening_tolerance(options) } else { 0.0 };
    let budget = options.tolerance - flatten_error;
    let s = simplify::simplify_closed(&flattened, budget);
    if s.points.len() > options.max_vertices {
        return Err(OutlineError::TooManyVertices {
            needed: s.points.len(),
            cap: options.max_vertices,
            tolerance: options.tolerance,
            // The tolerance whose simplification share is the one that fits.
            fits: fitting_tolerance(&flattened, budget, size, options.max_vertices)
                / if curved { 1.0 - FLATTEN_SHARE } else { 1.0 },
        });
    }
    let area = 0.5 * double_area(&s.points);
    if s.points.len() < 3 || area <= 0.0 {
        return Err(OutlineError::Degenerate);
    }
    let origin = if options.center { centroid(&s.points) } else { [0.0, 0.0] };
    let shift = |p: &Point| sub(*p, origin);
    Ok(Part {
        vertices: s.points.iter().map(shift).collect(),
        hausdorff: flatten_error + s.hausdorff,
        flattened: flattened.iter().map(shift).collect(),
        holes: holes.len(),
        area,
        origin,
        scale,
    })
}

/// Bisections of the tolerance that finds one within the cap: 2^-40 of the drawing's size.
const FIT_BISECTIONS: usize = 40;

/// A simplification tolerance (m) whose polygon has at most `cap` vertices, within 2^-40 of the
/// drawing's size above the smallest one.
fn fitting_tolerance(points: &[Point], from: f64, size: f64, cap: usize) -> f64 {
    let (mut lo, mut hi) = (from, size);
    for _ in 0..FIT_BISECTIONS {
        let mid = 0.5 * (lo + hi);
        if simplify::simplify_closed(points, mid).points.len() <= cap {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// The diagonal of the pieces' bounding box (m).
fn drawing_size(pieces: &[Piece]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in pieces.iter().flat_map(|p| &p.points) {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if lo[0].is_finite() { norm(sub(hi, lo)) } else { 0.0 }
}

/// Closed contours from pieces: closed ones as they are, open ones joined end to end (reversed
/// where needed) until each closes; also whether any piece was a flattened curve.
fn chain(pieces: Vec<Piece>, join: f64) -> Result<(Vec<Vec<Point>>, bool), OutlineError> {
    let curved = pieces.iter().any(|p| p.curved);
    let near = |a: Point, b: Point| norm(sub(a, b)) <= join;
    let mut contours = Vec::new();
    let mut open: Vec<Vec<Point>> = Vec::new();
    for p in pieces {
        let (first, last) = (p.points[0], p.points[p.points.len() - 1]);
        if p.closed || (p.points.len() > 2 && near(first, last)) {
            contours.push(p.points);
        } else {
            open.push(p.points);
        }
    }
    while let Some(mut path) = open.pop() {
        loop {
            let end = path[path.len() - 1];
            if path.len() > 2 && near(end, path[0]) {
                contours.push(path);
                break;
            }
            let next = open.iter().position(|q| near(q[0], end) || near(q[q.len() - 1], end));
            let Some(k) = next else {
                return Err(OutlineError::Open(end));
            };
            let mut q = open.swap_remove(k);
            if !near(q[0], end) {
                q.reverse();
            }
            path.extend_from_slice(&q[1..]);
        }
    }
    Ok((contours, curved))
}

/// A contour without repeated points (within `join`), its closing point included.
fn clean(points: &[Point], join: f64) -> Vec<Point> {
    let mut out: Vec<Point> = Vec::with_capacity(points.len());
    for &p in points {
        if out.last().is_none_or(|&q| norm(sub(p, q)) > join) {
            out.push(p);
        }
    }
    while out.len() > 1 && norm(sub(out[0], out[out.len() - 1])) <= join {
        out.pop();
    }
    out
}

/// Points along the arc of centre `c` and radius `r` from angle `start` through `sweep` (rad,
/// counter-clockwise when positive), both ends included, no chord farther than `tolerance` from the
/// arc: a chord spanning `phi` lies `r (1 - cos(phi / 2))` inside it.
pub fn arc_points(c: Point, r: f64, start: f64, sweep: f64, tolerance: f64) -> Vec<Point> {
    let max_step = if tolerance >= r { std::f64::consts::FRAC_PI_2 } else { 2.0 * (1.0 - tolerance / r).acos() };
    let n = ((sweep.abs() / max_step).ceil() as usize).clamp(1, MAX_CURVE_POINTS);
    (0..=n)
        .map(|i| {
            let a = start + sweep * i as f64 / n as f64;
            [c[0] + r * a.cos(), c[1] + r * a.sin()]
        })
        .collect()
}

#[cfg(test)]
mod tests;
