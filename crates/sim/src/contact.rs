//! Contacts between circular fingers and the object: distances, contact points and the outward
//! normals `n_Ci` of eq. (2) (the finger contour's outward normal, pointing into the object).

use crate::geometry::{Pose, Vec2, cross};
use crate::shape::{MAX_VERTICES, Polygon, Shape};

/// Two contact points of one finger closer than this (m) are the same contact (a vertex reached from
/// both of its edges).
const SAME_POINT: f64 = 1e-12;

/// A finger–object contact, or a near-contact within the query's reach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Index of the finger (0-based).
    pub finger: usize,
    /// The closest point of the object's boundary (world frame, m).
    pub point: Vec2,
    /// Unit outward normal of the finger contour at the contact (world frame): the direction of the
    /// force the finger applies to the object.
    pub normal: Vec2,
    /// Signed distance between the finger contour and the object (m); negative when they overlap.
    pub gap: f64,
}

impl Contact {
    /// The constraint row `a_i` of eq. (2) with the moment taken about `reference` (world frame).
    pub fn wrench(&self, reference: Vec2) -> [f64; 3] {
        [self.normal.x, self.normal.y, cross(self.point - reference, self.normal)]
    }
}

/// Appends to `out` the contacts of the finger of radius `finger_radius` centred at `finger_world`
/// whose gap is at most `reach`. A finger touching a convex object has one contact; one in a notch of
/// a non-convex polygon may have two.
///
/// With `reach = None` the finger is taken to be in contact whatever its gap: its closest contact is
/// returned, with any other within `slack` of it (the contact set of a finger held in contact
/// during an integration step, whose gap drifts by the step's truncation error).
pub fn finger_contacts(
    shape: &Shape,
    pose: &Pose,
    finger: usize,
    finger_world: Vec2,
    finger_radius: f64,
    reach: Reach,
    out: &mut Vec<Contact>,
) {
    match shape {
        Shape::Disc { radius } => {
            let centre = pose.translation();
            let d = centre - finger_world;
            let dist = d.norm();
            let gap = dist - radius - finger_radius;
            if reach.admits(gap, gap) {
                let normal = if dist > 0.0 { d / dist } else { Vec2::x() };
                out.push(Contact { finger, point: centre - normal * *radius, normal, gap });
            }
        }
        Shape::Polygon(polygon) => polygon_contacts(polygon, pose, finger, finger_world, finger_radius, reach, out),
    }
}

/// Which contacts of a finger [`finger_contacts`] returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reach {
    /// Every contact whose gap is at most this (m).
    Within(f64),
    /// The closest contact and any other whose gap exceeds the closest one's by at most this (m).
    Closest(f64),
}

impl Reach {
    fn admits(self, gap: f64, min_gap: f64) -> bool {
        match self {
            Reach::Within(r) => gap <= r,
            Reach::Closest(slack) => gap <= min_gap + slack,
        }
    }
}

/// The smallest gap (m) between the finger and the object; negative when they overlap.
pub fn finger_gap(shape: &Shape, pose: &Pose, finger_world: Vec2, finger_radius: f64) -> f64 {
    match shape {
        Shape::Disc { radius } => (pose.translation() - finger_world).norm() - radius - finger_radius,
        Shape::Polygon(polygon) => {
            let p = pose.inverse_transform_point(finger_world);
            let dist = polygon
                .edges()
                .iter()
                .map(|e| {
                    let t = (p - e.start).dot(&e.tangent).clamp(0.0, e.length);
                    (p - (e.start + e.tangent * t)).norm_squared()
                })
                .fold(f64::INFINITY, f64::min)
                .sqrt();
            let signed = if polygon.contains(p) { -dist } else { dist };
            signed - finger_radius
        }
    }
}

/// A set of polygon edges (by index), for telling a finger's current contacts from new ones.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EdgeSet([u64; MAX_VERTICES / 64]);

impl EdgeSet {
    /// Adds edge `i`.
    pub fn insert(&mut self, i: usize) {
        self.0[i / 64] |= 1 << (i % 64);
    }
    /// Whether edge `i` is in the set.
    pub fn contains(&self, i: usize) -> bool {
        self.0[i / 64] & (1 << (i % 64)) != 0
    }
}

/// The polygon edges whose gap to the finger is within `slack` of its smallest gap (empty for a disc):
/// the features a finger in contact currently touches.
pub fn touched_edges(shape: &Shape, pose: &Pose, finger_world: Vec2, finger_radius: f64, slack: f64) -> EdgeSet {
    touched_edges_and_other_gap(shape, pose, finger_world, finger_radius, slack).0
}

/// [`touched_edges`] with the [`gap_to_other_edges`] of the edges it found, from one measurement of
/// each edge: the same numbers as the two calls.
pub fn touched_edges_and_other_gap(
    shape: &Shape,
    pose: &Pose,
    finger_world: Vec2,
    finger_radius: f64,
    slack: f64,
) -> (EdgeSet, f64) {
    let mut set = EdgeSet::default();
    let mut other = f64::INFINITY;
    if let Shape::Polygon(polygon) = shape {
        let p = pose.inverse_transform_point(finger_world);
        let edges = polygon.edges();
        let mut kept = [0.0; KEPT_EDGE_DISTANCES];
        let mut more = Vec::new();
        let dists: &mut [f64] = if edges.len() <= KEPT_EDGE_DISTANCES {
            &mut kept[..edges.len()]
        } else {
            more.resize(edges.len(), 0.0);
            &mut more
        };
        for (d, e) in dists.iter_mut().zip(edges) {
            *d = segment_distance(p, e);
        }
        let min = dists.iter().copied().fold(f64::INFINITY, f64::min);
        for (i, d) in dists.iter().enumerate() {
            if d - finger_radius <= (min - finger_radius).max(0.0) + slack {
                set.insert(i);
            } else {
                other = other.min(d - finger_radius);
            }
        }
    }
    (set, other)
}

/// The smallest gap between a finger outside the object and the polygon edges not in `touched`
/// (infinite for a disc, whose one feature a finger in contact always touches).
pub fn gap_to_other_edges(
    shape: &Shape,
    pose: &Pose,
    finger_world: Vec2,
    finger_radius: f64,
    touched: &EdgeSet,
) -> f64 {
    match shape {
        Shape::Disc { .. } => f64::INFINITY,
        Shape::Polygon(polygon) => {
            let p = pose.inverse_transform_point(finger_world);
            polygon
                .edges()
                .iter()
                .enumerate()
                .filter(|(i, _)| !touched.contains(*i))
                .map(|(_, e)| segment_distance(p, e) - finger_radius)
                .fold(f64::INFINITY, f64::min)
        }
    }
}

fn segment_distance(p: Vec2, e: &crate::shape::Edge) -> f64 {
    let t = (p - e.start).dot(&e.tangent).clamp(0.0, e.length);
    (p - (e.start + e.tangent * t)).norm()
}

/// The time within which a gap `g` opening at `rate` (m/s) under the curvature bound `a` (m/s², see
/// [`free_flight`]) cannot close: the smallest positive root of `g + rate s − (a/2) s²`.
#[inline]
fn free_flight_step(g: f64, rate: f64, a: f64) -> f64 {
    if g <= 0.0 {
        0.0
    } else if a > 0.0 {
        (rate + (rate * rate + 2.0 * a * g).sqrt()) / a
    } else if rate < 0.0 {
        -g / rate
    } else {
        f64::INFINITY
    }
}

/// The bound `A = speed² / dist_min + accel` on the curvature of every gap of a finger to `shape`
/// (see [`free_flight`]); the same for every finger of a hand at one instant.
#[inline]
pub(crate) fn free_flight_curvature(shape: &Shape, speed_bound: f64, accel_bound: f64, finger_radius: f64) -> f64 {
    let dist_min = match shape {
        Shape::Disc { radius } => radius + finger_radius,
        Shape::Polygon(_) => finger_radius,
    };
    speed_bound * speed_bound / dist_min + accel_bound
}

/// [`free_flight`] of a finger to a disc of `radius` centred at `centre`, under the curvature bound
/// `a` of [`free_flight_curvature`].
#[inline]
pub(crate) fn free_flight_disc(
    centre: Vec2,
    radius: f64,
    finger_world: Vec2,
    velocity: Vec2,
    finger_radius: f64,
    a: f64,
) -> (f64, f64) {
    let d = finger_world - centre;
    let dist = d.norm();
    let g = dist - radius - finger_radius;
    (g, free_flight_step(g, d.dot(&velocity) / dist, a))
}

/// Second-order conservative advancement for a finger passing a static object: the finger's current
/// gap and a time `s` within which it cannot reach the object, for a finger centre at `finger_world`
/// moving at `velocity` whose speed stays below `speed_bound` and acceleration below `accel_bound`.
///
/// Each boundary feature's gap `g(t)` (distance to the disc or to one polygon edge, minus r_F) has
/// `g' = −n · v` and `g'' <= |v|²/dist + |a|` while the finger is outside, where the distance `dist`
/// from the finger centre to the feature is at least `r_O + r_F` for a disc and `r_F` for an edge; so
/// `g(t + s) >= g + g' s − (A/2) s²` with `A = speed²/dist_min + accel`, and the smallest positive root
/// of that parabola is safe. Near a contact the step approaches `g/|g'|` (Newton) and the remaining gap
/// shrinks quadratically.
pub fn free_flight(
    shape: &Shape,
    pose: &Pose,
    finger_world: Vec2,
    velocity: Vec2,
    speed_bound: f64,
    accel_bound: f64,
    finger_radius: f64,
) -> (f64, f64) {
    let a = free_flight_curvature(shape, speed_bound, accel_bound, finger_radius);
    match shape {
        Shape::Disc { radius } => {
            free_flight_disc(pose.translation(), *radius, finger_world, velocity, finger_radius, a)
        }
        Shape::Polygon(polygon) => {
            let p = pose.inverse_transform_point(finger_world);
            let v = crate::geometry::rotation(pose.theta).transpose() * velocity;
            let mut gap = f64::INFINITY;
            let mut step = f64::INFINITY;
            for e in polygon.edges() {
                let t = (p - e.start).dot(&e.tangent).clamp(0.0, e.length);
                let d = p - (e.start + e.tangent * t);
                let dist = d.norm();
                let g = dist - finger_radius;
                gap = gap.min(g);
                step = step.min(free_flight_step(g, d.dot(&v) / dist, a));
            }
            if polygon.contains(p) {
                return (-gap - 2.0 * finger_radius, 0.0);
            }
            (gap, step)
        }
    }
}

/// Polygons with at most this many edges keep each edge's distance to a finger between two passes
/// over the edges on the stack; larger ones compute it again or allocate.
const KEPT_EDGE_DISTANCES: usize = 16;

fn polygon_contacts(
    polygon: &Polygon,
    pose: &Pose,
    finger: usize,
    finger_world: Vec2,
    finger_radius: f64,
    reach: Reach,
    out: &mut Vec<Contact>,
) {
    let r = crate::geometry::rotation(pose.theta);
    let p = r.transpose() * (finger_world - pose.translation());
    let edges = polygon.edges();
    let closest_on = |edge: &crate::shape::Edge| {
        let t = (p - edge.start).dot(&edge.tangent).clamp(0.0, edge.length);
        let closest = edge.start + edge.tangent * t;
        let d = closest - p;
        (closest, d, d.norm())
    };
    let mut kept = [0.0; KEPT_EDGE_DISTANCES];
    let reuse = edges.len() <= KEPT_EDGE_DISTANCES && matches!(reach, Reach::Closest(_));
    let min_dist = match reach {
        Reach::Closest(_) => {
            let mut min = f64::INFINITY;
            for (i, edge) in edges.iter().enumerate() {
                let dist = closest_on(edge).2;
                min = min.min(dist);
                if reuse {
                    kept[i] = dist;
                }
            }
            min
        }
        Reach::Within(_) => 0.0,
    };
    let first = out.len();
    let mut inside: Option<bool> = None;
    for (i, edge) in edges.iter().enumerate() {
        let dist = if reuse { kept[i] } else { closest_on(edge).2 };
        // Cheap rejection before the point-in-polygon test, which only matters for overlaps.
        if !reach.admits(dist - finger_radius, min_dist - finger_radius) {
            continue;
        }
        let (closest, d, dist) = closest_on(edge);
        let is_inside = *inside.get_or_insert_with(|| polygon.contains(p));
        let (gap, normal_body) = if is_inside {
            (-dist - finger_radius, if dist > 0.0 { -d / dist } else { edge.normal })
        } else {
            (dist - finger_radius, if dist > 0.0 { d / dist } else { -edge.normal })
        };
        let min_gap = if is_inside { -min_dist - finger_radius } else { min_dist - finger_radius };
        if !reach.admits(gap, min_gap) {
            continue;
        }
        let point = r * closest + pose.translation();
        if out[first..].iter().any(|c| (c.point - point).norm() < SAME_POINT) {
            continue;
        }
        let normal = r * normal_body;
        out.push(Contact { finger, point, normal, gap });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn a_finger_at_a_rectangle_corner_has_one_vertex_contact_with_a_radial_normal() {
        let rect = Shape::Polygon(Polygon::rectangle(0.06, 0.02).unwrap());
        let mut out = Vec::new();
        let finger = Vec2::new(0.03 + 0.003, 0.01 + 0.004); // 5 mm from the corner (0.03, 0.01)
        finger_contacts(&rect, &Pose::IDENTITY, 0, finger, 0.005, Reach::Within(1e-9), &mut out);
        assert_eq!(out.len(), 1);
        assert_relative_eq!(out[0].gap, 0.0, epsilon = 1e-15);
        assert_relative_eq!(out[0].normal, Vec2::new(-0.6, -0.8), epsilon = 1e-12);
        assert_relative_eq!(out[0].point, Vec2::new(0.03, 0.01), epsilon = 1e-15);
    }

    #[test]
    fn a_finger_in_a_notch_touches_both_of_its_edges() {
        // A U shape whose slot is exactly one finger (diameter 2) wide; the finger rests on its floor.
        let u = Polygon::new(
            [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (3.0, 4.0), (3.0, 1.0), (1.0, 1.0), (1.0, 4.0), (0.0, 4.0)]
                .map(|(x, y)| Vec2::new(x, y))
                .to_vec(),
        )
        .unwrap();
        let mut out = Vec::new();
        finger_contacts(
            &Shape::Polygon(u),
            &Pose::IDENTITY,
            2,
            Vec2::new(2.0, 2.0),
            1.0,
            Reach::Within(1e-9),
            &mut out,
        );
        assert_eq!(out.len(), 3, "{out:?}");
        let normals: Vec<Vec2> = out.iter().map(|c| c.normal).collect();
        assert!(normals.contains(&Vec2::new(1.0, 0.0)) && normals.contains(&Vec2::new(-1.0, 0.0)));
        assert!(normals.contains(&Vec2::new(0.0, -1.0)));
    }

    #[test]
    fn gaps_are_negative_for_overlap_and_agree_with_contacts() {
        let rect = Shape::Polygon(Polygon::rectangle(0.06, 0.02).unwrap());
        let pose = Pose::new(0.01, 0.0, 0.3);
        for finger in [Vec2::new(0.05, 0.03), Vec2::new(0.045, 0.0), Vec2::new(0.0, -0.02)] {
            let gap = finger_gap(&rect, &pose, finger, 0.005);
            let mut out = Vec::new();
            finger_contacts(&rect, &pose, 0, finger, 0.005, Reach::Within(1.0), &mut out);
            let min = out.iter().map(|c| c.gap).fold(f64::INFINITY, f64::min);
            assert_relative_eq!(gap, min, epsilon = 1e-15);
        }
        // A finger centred on the rectangle overlaps it by the half height plus its radius.
        assert_relative_eq!(finger_gap(&rect, &pose, Vec2::new(0.01, 0.0), 0.005), -0.015, epsilon = 1e-15);
    }
}
