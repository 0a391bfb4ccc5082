//! Object footprints: discs and simple polygons (convex or not), with the area moments the friction
//! model needs.

use crate::geometry::{Vec2, cross};

/// Most vertices a polygon may have.
pub const MAX_VERTICES: usize = 256;

/// Two polygon vertices closer than this (m) make a degenerate edge.
pub const MIN_EDGE_LENGTH: f64 = 1e-9;

/// A polygon whose area is below this fraction of its bounding box's squared diagonal is degenerate.
pub const MIN_RELATIVE_AREA: f64 = 1e-9;

/// Why a footprint is not a valid rigid-body shape.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShapeError {
    /// A size that must be a finite number > 0 is not.
    #[error("must be a finite number > 0")]
    NotPositive,
    /// The polygon has fewer than three vertices.
    #[error("a polygon needs at least 3 vertices")]
    TooFewVertices,
    /// The polygon has more vertices than its cap ([`MAX_VERTICES`] for a simulated shape).
    #[error("a polygon may have at most {0} vertices")]
    TooManyVertices(usize),
    /// A vertex coordinate is not finite.
    #[error("vertex {0} is not a pair of finite numbers")]
    NonFiniteVertex(usize),
    /// Two consecutive vertices coincide.
    #[error("vertices {0} and {1} coincide (edge shorter than 1e-9 m)")]
    DegenerateEdge(usize, usize),
    /// Two non-adjacent edges intersect, or adjacent edges fold back onto each other.
    #[error("edges {0} and {1} intersect: the polygon must be simple")]
    SelfIntersecting(usize, usize),
    /// The polygon encloses (almost) no area.
    #[error("the polygon has zero area")]
    ZeroArea,
    /// The vertices run clockwise.
    #[error("vertices must be given counter-clockwise")]
    Clockwise,
}

/// One polygon edge from `start` to `start + length * tangent`, with its outward unit normal.
#[derive(Debug, Clone, Copy)]
pub struct Edge {
    /// First vertex (object frame, m).
    pub start: Vec2,
    /// Unit vector along the edge.
    pub tangent: Vec2,
    /// Outward unit normal (to the right of the tangent for a counter-clockwise polygon).
    pub normal: Vec2,
    /// Edge length (m).
    pub length: f64,
}

/// A simple polygon given counter-clockwise in the object frame.
#[derive(Debug, Clone)]
pub struct Polygon {
    vertices: Vec<Vec2>,
    edges: Vec<Edge>,
    centroid: Vec2,
    area: f64,
    radius: f64,
    convex: bool,
}

impl Polygon {
    /// Validates `vertices` (counter-clockwise, simple, non-degenerate) into a polygon of at most
    /// [`MAX_VERTICES`] vertices, the cap of a shape the simulator pushes.
    pub fn new(vertices: Vec<Vec2>) -> Result<Self, ShapeError> {
        Self::with_vertex_cap(vertices, MAX_VERTICES)
    }

    /// As [`Polygon::new`] with another cap: a polygon only tested for containment (an error region
    /// sampled from a smooth outline) may have many more vertices than a simulated one. The simplicity
    /// check costs O(n²).
    pub fn with_vertex_cap(vertices: Vec<Vec2>, cap: usize) -> Result<Self, ShapeError> {
        let n = vertices.len();
        if n < 3 {
            return Err(ShapeError::TooFewVertices);
        }
        if n > cap {
            return Err(ShapeError::TooManyVertices(cap));
        }
        if let Some(i) = vertices.iter().position(|v| !(v.x.is_finite() && v.y.is_finite())) {
            return Err(ShapeError::NonFiniteVertex(i));
        }
        for i in 0..n {
            let j = (i + 1) % n;
            if (vertices[j] - vertices[i]).norm() < MIN_EDGE_LENGTH {
                return Err(ShapeError::DegenerateEdge(i, j));
            }
        }
        check_simple(&vertices)?;
        let signed_area = 0.5 * (0..n).map(|i| cross(vertices[i], vertices[(i + 1) % n])).sum::<f64>();
        let (min, max) = bounding_box(&vertices);
        let diagonal2 = (max - min).norm_squared();
        if signed_area.abs() <= MIN_RELATIVE_AREA * diagonal2 {
            return Err(ShapeError::ZeroArea);
        }
        if signed_area < 0.0 {
            return Err(ShapeError::Clockwise);
        }
        let centroid = Vec2::new(moment(&vertices, 1, 0) / signed_area, moment(&vertices, 0, 1) / signed_area);
        let edges = (0..n)
            .map(|i| {
                let start = vertices[i];
                let d = vertices[(i + 1) % n] - start;
                let length = d.norm();
                let tangent = d / length;
                Edge { start, tangent, normal: Vec2::new(tangent.y, -tangent.x), length }
            })
            .collect::<Vec<_>>();
        let convex = (0..n).all(|i| cross(edges[i].tangent, edges[(i + 1) % n].tangent) >= -1e-12);
        let radius = vertices.iter().map(|v| (v - centroid).norm()).fold(0.0, f64::max);
        Ok(Polygon { vertices, edges, centroid, area: signed_area, radius, convex })
    }

    /// The axis-aligned `width` × `height` rectangle centred on the object frame origin, with vertices
    /// V1..V4 counter-clockwise from the lower left (so that V1 → V2 runs along X_O, as in Fig. 6).
    pub fn rectangle(width: f64, height: f64) -> Result<Self, ShapeError> {
        if !(width.is_finite() && width > 0.0 && height.is_finite() && height > 0.0) {
            return Err(ShapeError::NotPositive);
        }
        let (a, b) = (0.5 * width, 0.5 * height);
        Polygon::new(vec![Vec2::new(-a, -b), Vec2::new(a, -b), Vec2::new(a, b), Vec2::new(-a, b)])
    }

    /// The vertices, counter-clockwise, in the object frame.
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }

    /// The edges, edge `i` running from vertex `i` to vertex `i + 1`.
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// The centroid (object frame): under uniform pressure, the centre of friction.
    pub fn centroid(&self) -> Vec2 {
        self.centroid
    }

    /// The enclosed area (m²).
    pub fn area(&self) -> f64 {
        self.area
    }

    /// The largest distance from the centroid to a vertex (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Whether every interior angle is at most pi.
    pub fn is_convex(&self) -> bool {
        self.convex
    }

    /// Whether `point` (object frame) lies strictly inside the polygon (crossing-number test).
    pub fn contains(&self, point: Vec2) -> bool {
        // Outside the circumscribed disc (with a margin far above the rounding of either test) no
        // edge can be crossed an odd number of times.
        if (point - self.centroid).norm_squared() > self.radius * self.radius * (1.0 + 1e-6) {
            return false;
        }
        let mut inside = false;
        // Each edge (a, b) once, starting with the closing one: the parity does not depend on the order.
        let mut a = self.vertices[self.vertices.len() - 1];
        for &b in &self.vertices {
            if (a.y > point.y) != (b.y > point.y) {
                let x = a.x + (point.y - a.y) / (b.y - a.y) * (b.x - a.x);
                if point.x < x {
                    inside = !inside;
                }
            }
            a = b;
        }
        inside
    }
}

/// A rigid footprint on the supporting surface.
#[derive(Debug, Clone)]
pub enum Shape {
    /// A disc of the given radius (m) centred on the object frame origin.
    Disc {
        /// Radius r_O (m).
        radius: f64,
    },
    /// A simple polygon in the object frame.
    Polygon(Polygon),
}

impl Shape {
    /// A disc of radius `radius` (m).
    pub fn disc(radius: f64) -> Result<Self, ShapeError> {
        if radius.is_finite() && radius > 0.0 { Ok(Shape::Disc { radius }) } else { Err(ShapeError::NotPositive) }
    }

    /// The centre of friction under uniform pressure, in the object frame.
    pub fn centroid(&self) -> Vec2 {
        match self {
            Shape::Disc { .. } => Vec2::zeros(),
            Shape::Polygon(p) => p.centroid(),
        }
    }

    /// The footprint area (m²).
    pub fn area(&self) -> f64 {
        match self {
            Shape::Disc { radius } => std::f64::consts::PI * radius * radius,
            Shape::Polygon(p) => p.area(),
        }
    }

    /// The radius of the smallest centroid-centred disc holding the footprint (m).
    pub fn radius(&self) -> f64 {
        match self {
            Shape::Disc { radius } => *radius,
            Shape::Polygon(p) => p.radius(),
        }
    }
}

/// The area moment `∫ x^p y^q dA` of a counter-clockwise polygon, exactly (Steger's formula, a
/// sum over edges of Green's theorem).
pub fn moment(vertices: &[Vec2], p: u32, q: u32) -> f64 {
    let n = vertices.len();
    let mut sum = 0.0;
    for i in 0..n {
        let a = vertices[if i == 0 { n - 1 } else { i - 1 }];
        let b = vertices[i];
        let mut inner = 0.0;
        for k in 0..=p {
            for l in 0..=q {
                inner += binomial(k + l, l)
                    * binomial(p + q - k - l, q - l)
                    * b.x.powi(k as i32)
                    * a.x.powi((p - k) as i32)
                    * b.y.powi(l as i32)
                    * a.y.powi((q - l) as i32);
            }
        }
        sum += cross(a, b) * inner;
    }
    sum / (f64::from((p + q + 2) * (p + q + 1)) * binomial(p + q, p))
}

fn binomial(n: u32, k: u32) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * f64::from(n - i) / f64::from(i + 1))
}

fn bounding_box(vertices: &[Vec2]) -> (Vec2, Vec2) {
    vertices
        .iter()
        .fold((Vec2::repeat(f64::INFINITY), Vec2::repeat(f64::NEG_INFINITY)), |(lo, hi), v| (lo.inf(v), hi.sup(v)))
}

/// Rejects polygons with intersecting non-adjacent edges or adjacent edges that fold back.
fn check_simple(vertices: &[Vec2]) -> Result<(), ShapeError> {
    let n = vertices.len();
    let seg = |i: usize| (vertices[i], vertices[(i + 1) % n]);
    for i in 0..n {
        // Adjacent edges may only share their common vertex: an angle of zero folds back.
        let (a0, a1) = seg(i);
        let (_, b1) = seg((i + 1) % n);
        let (u, w) = (a0 - a1, b1 - a1);
        if cross(u, w).abs() <= 1e-12 * u.norm() * w.norm() && u.dot(&w) > 0.0 {
            return Err(ShapeError::SelfIntersecting(i, (i + 1) % n));
        }
        for j in (i + 2)..n {
            if i == 0 && j == n - 1 {
                continue;
            }
            let (b0, b1) = seg(j);
            if segments_intersect(a0, a1, b0, b1) {
                return Err(ShapeError::SelfIntersecting(i, j));
            }
        }
    }
    Ok(())
}

fn segments_intersect(p0: Vec2, p1: Vec2, q0: Vec2, q1: Vec2) -> bool {
    let d1 = cross(p1 - p0, q0 - p0);
    let d2 = cross(p1 - p0, q1 - p0);
    let d3 = cross(q1 - q0, p0 - q0);
    let d4 = cross(q1 - q0, p1 - q0);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    let on = |a: Vec2, b: Vec2, p: Vec2, d: f64| {
        d == 0.0 && p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
    };
    on(p0, p1, q0, d1) || on(p0, p1, q1, d2) || on(q0, q1, p0, d3) || on(q0, q1, p1, d4)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    #[test]
    fn polygon_moments_of_a_rectangle_match_their_closed_forms() {
        let (a, b) = (0.06, 0.02);
        let r = Polygon::rectangle(a, b).unwrap();
        let vs = r.vertices();
        assert_relative_eq!(moment(vs, 0, 0), a * b, max_relative = 1e-14);
        assert_relative_eq!(moment(vs, 2, 0), a.powi(3) * b / 12.0, max_relative = 1e-13);
        assert_relative_eq!(moment(vs, 0, 2), a * b.powi(3) / 12.0, max_relative = 1e-13);
        assert_relative_eq!(moment(vs, 4, 0), a.powi(5) * b / 80.0, max_relative = 1e-13);
        assert_relative_eq!(moment(vs, 2, 2), a.powi(3) * b.powi(3) / 144.0, max_relative = 1e-13);
        assert!(moment(vs, 1, 1).abs() < 1e-20 && moment(vs, 3, 1).abs() < 1e-22);
    }

    #[test]
    fn the_centroid_of_an_l_shape_is_its_area_weighted_mean() {
        // Two unit squares side by side plus one on top of the left one.
        let l =
            Polygon::new(vec![v(0.0, 0.0), v(2.0, 0.0), v(2.0, 1.0), v(1.0, 1.0), v(1.0, 2.0), v(0.0, 2.0)]).unwrap();
        assert_relative_eq!(l.area(), 3.0, epsilon = 1e-14);
        assert_relative_eq!(l.centroid(), v(5.0 / 6.0, 5.0 / 6.0), epsilon = 1e-14);
        assert!(!l.is_convex());
        assert!(l.contains(v(0.5, 1.5)) && !l.contains(v(1.5, 1.5)));
    }

    #[test]
    fn invalid_polygons_are_rejected_with_the_reason() {
        assert_eq!(Polygon::new(vec![v(0.0, 0.0), v(1.0, 0.0)]).unwrap_err(), ShapeError::TooFewVertices);
        assert_eq!(
            Polygon::new(vec![v(0.0, 0.0), v(1.0, 0.0), v(1.0, 0.0), v(0.0, 1.0)]).unwrap_err(),
            ShapeError::DegenerateEdge(1, 2)
        );
        assert_eq!(
            Polygon::new(vec![v(0.0, 0.0), v(1.0, 1.0), v(1.0, 0.0), v(0.0, 1.0)]).unwrap_err(),
            ShapeError::SelfIntersecting(0, 2)
        );
        assert_eq!(
            Polygon::new(vec![v(0.0, 0.0), v(1.0, 0.0), v(2.0, 0.0)]).unwrap_err(),
            ShapeError::SelfIntersecting(1, 2)
        );
        assert_eq!(Polygon::new(vec![v(0.0, 0.0), v(1.0, 0.0), v(0.5, 1e-12)]).unwrap_err(), ShapeError::ZeroArea);
        assert_eq!(Polygon::new(vec![v(0.0, 0.0), v(0.0, 1.0), v(1.0, 0.0)]).unwrap_err(), ShapeError::Clockwise);
        assert_eq!(
            Polygon::new(vec![v(0.0, 0.0), v(f64::NAN, 0.0), v(0.0, 1.0)]).unwrap_err(),
            ShapeError::NonFiniteVertex(1)
        );
        assert_eq!(Polygon::rectangle(-1.0, 1.0).unwrap_err(), ShapeError::NotPositive);
    }
}
