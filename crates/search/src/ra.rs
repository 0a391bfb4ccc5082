//! The initial pose error region R_a to absorb, and its lattice points.

use grasplab_sim::geometry::{Pose, Vec2, cross};
use grasplab_sim::shape::Polygon;

/// A point within this distance (m, or rad for orientation) of R_a's boundary belongs to R_a.
pub const BOUNDARY_TOLERANCE: f64 = 1e-12;

/// R_a: a disc or polygon of positions (orientation 0), or a box in (x, y[, theta]).
#[derive(Debug, Clone)]
pub enum ErrorRegion {
    /// The disc of `radius` about `center` (m).
    Disc {
        /// Centre (m).
        center: Vec2,
        /// Radius (m).
        radius: f64,
    },
    /// A simple polygon of positions (m).
    Polygon(Polygon),
    /// `x ∈ [x0, x1]`, `y ∈ [y0, y1]` and, when given, `theta ∈ [t0, t1]` (otherwise theta = 0).
    Box {
        /// X range (m).
        x: [f64; 2],
        /// Y range (m).
        y: [f64; 2],
        /// Orientation range (rad).
        theta: Option<[f64; 2]>,
    },
}

impl ErrorRegion {
    /// Whether R_a spans orientations.
    pub fn has_orientation(&self) -> bool {
        matches!(self, ErrorRegion::Box { theta: Some(_), .. })
    }

    /// Whether the pose lies in R_a or on its boundary (within [`BOUNDARY_TOLERANCE`]).
    pub fn contains(&self, pose: Pose) -> bool {
        let p = pose.translation();
        let tol = BOUNDARY_TOLERANCE;
        match self {
            ErrorRegion::Disc { center, radius } => pose.theta.abs() <= tol && (p - center).norm() <= radius + tol,
            ErrorRegion::Polygon(polygon) => {
                pose.theta.abs() <= tol && (polygon.contains(p) || distance_to_boundary(polygon, p) <= tol)
            }
            ErrorRegion::Box { x, y, theta } => {
                let inside = |v: f64, r: &[f64; 2]| v >= r[0] - tol && v <= r[1] + tol;
                inside(p.x, x)
                    && inside(p.y, y)
                    && theta.as_ref().map_or(pose.theta.abs() <= tol, |t| inside(pose.theta, t))
            }
        }
    }

    /// A point of R_a from which its other points are measured when ordering them.
    fn centre(&self) -> Pose {
        match self {
            ErrorRegion::Disc { center, .. } => Pose::new(center.x, center.y, 0.0),
            ErrorRegion::Polygon(p) => Pose::new(p.centroid().x, p.centroid().y, 0.0),
            ErrorRegion::Box { x, y, theta } => {
                Pose::new(0.5 * (x[0] + x[1]), 0.5 * (y[0] + y[1]), theta.map_or(0.0, |t| 0.5 * (t[0] + t[1])))
            }
        }
    }

    /// The half extents used to normalise distances from the centre (m, m, rad).
    fn scale(&self) -> (f64, f64, f64) {
        match self {
            ErrorRegion::Disc { radius, .. } => (*radius, *radius, 1.0),
            ErrorRegion::Polygon(p) => (p.radius(), p.radius(), 1.0),
            ErrorRegion::Box { x, y, theta } => (
                (0.5 * (x[1] - x[0])).max(f64::MIN_POSITIVE),
                (0.5 * (y[1] - y[0])).max(f64::MIN_POSITIVE),
                theta.map_or(1.0, |t| (0.5 * (t[1] - t[0])).max(f64::MIN_POSITIVE)),
            ),
        }
    }

    /// The bounds of R_a in (x, y) and theta that its lattice points are searched within.
    fn bounds(&self) -> (Vec2, Vec2, f64, f64) {
        match self {
            ErrorRegion::Disc { center, radius } => {
                (center - Vec2::repeat(*radius), center + Vec2::repeat(*radius), 0.0, 0.0)
            }
            ErrorRegion::Polygon(p) => {
                let (lo, hi) = p
                    .vertices()
                    .iter()
                    .fold((Vec2::repeat(f64::INFINITY), Vec2::repeat(f64::NEG_INFINITY)), |(lo, hi), v| {
                        (lo.inf(v), hi.sup(v))
                    });
                (lo, hi, 0.0, 0.0)
            }
            ErrorRegion::Box { x, y, theta } => {
                let t = theta.unwrap_or([0.0, 0.0]);
                (Vec2::new(x[0], y[0]), Vec2::new(x[1], y[1]), t[0], t[1])
            }
        }
    }

    /// The whole-number index ranges along x, y and theta that hold every lattice point of R_a (one
    /// index of margin on each side), or `None` when an index does not fit the lattice's range.
    fn index_ranges(&self, step: f64, theta_step: Option<f64>) -> Option<[(i64, i64); 3]> {
        let (min, max, tmin, tmax) = self.bounds();
        let range = |lo: f64, hi: f64, s: f64| {
            let a = ((lo - BOUNDARY_TOLERANCE) / s).floor() - 1.0;
            let b = ((hi + BOUNDARY_TOLERANCE) / s).ceil() + 1.0;
            (a.abs() < MAX_INDEX && b.abs() < MAX_INDEX).then_some((a as i64, b as i64))
        };
        let theta = match (self.has_orientation(), theta_step) {
            (true, Some(ts)) => range(tmin, tmax, ts)?,
            _ => (0, 0),
        };
        Some([range(min.x, max.x, step)?, range(min.y, max.y, step)?, theta])
    }

    /// How many candidate cells finding R_a's lattice points visits: the cells of its bounding box at
    /// `step` (and `theta_step`), saturating. Known without visiting any, so that a caller can refuse
    /// an R_a too large to enumerate before any work is done.
    pub fn box_cells(&self, step: f64, theta_step: Option<f64>) -> u64 {
        let Some(ranges) = self.index_ranges(step, theta_step) else { return u64::MAX };
        ranges.iter().fold(1u64, |n, (a, b)| n.saturating_mul((b - a + 1) as u64))
    }

    /// The work of finding R_a's lattice points, in edge tests: [`Self::box_cells`] times the
    /// polygon's vertices (one for a disc or a box), saturating.
    pub fn scan_work(&self, step: f64, theta_step: Option<f64>) -> u64 {
        let per_cell = match self {
            ErrorRegion::Polygon(p) => p.vertices().len() as u64,
            _ => 1,
        };
        self.box_cells(step, theta_step).saturating_mul(per_cell)
    }

    /// Calls `visit` with each lattice point of R_a (`(a, b, c)` and its pose) in index order, without
    /// storing any, until it returns `false`. Callers bound [`Self::box_cells`] first.
    pub fn visit_lattice_points(
        &self,
        step: f64,
        theta_step: Option<f64>,
        mut visit: impl FnMut([i64; 3], Pose) -> bool,
    ) {
        let Some([xs, ys, cs]) = self.index_ranges(step, theta_step) else { return };
        let ts = theta_step.unwrap_or(1.0);
        for c in cs.0..=cs.1 {
            for b in ys.0..=ys.1 {
                for a in xs.0..=xs.1 {
                    let pose = Pose::new(a as f64 * step, b as f64 * step, c as f64 * ts);
                    if self.contains(pose) && !visit([a, b, c], pose) {
                        return;
                    }
                }
            }
        }
    }

    /// How many lattice points R_a holds, counted without storing them; `None` once there are more
    /// than `limit` (the count stops there).
    pub fn count_lattice_points(&self, step: f64, theta_step: Option<f64>, limit: usize) -> Option<usize> {
        let mut n = 0usize;
        self.visit_lattice_points(step, theta_step, |_, _| {
            n += 1;
            n <= limit
        });
        (n <= limit).then_some(n)
    }

    /// The lattice points of R_a — `(a, b, c)` with pose `(a·step, b·step, c·theta_step)` — ordered with
    /// the likeliest failures first: outermost (relative to R_a's size) first, then by index, so that a
    /// check that stops at its first failure usually stops early.
    pub fn lattice_points(&self, step: f64, theta_step: Option<f64>) -> Vec<([i64; 3], Pose)> {
        let centre = self.centre();
        let (sx, sy, st) = self.scale();
        let mut points = Vec::new();
        self.visit_lattice_points(step, theta_step, |index, pose| {
            let d = ((pose.x - centre.x) / sx).powi(2)
                + ((pose.y - centre.y) / sy).powi(2)
                + ((pose.theta - centre.theta) / st).powi(2);
            points.push((d, index, pose));
            true
        });
        points.sort_by(|p, q| q.0.total_cmp(&p.0).then(p.1.cmp(&q.1)));
        points.into_iter().map(|(_, idx, pose)| (idx, pose)).collect()
    }
}

/// Lattice indices beyond this magnitude are refused (no lattice point is that far out at a step a
/// document may give, and the index must convert to `i64` exactly).
const MAX_INDEX: f64 = 1e15;

fn distance_to_boundary(polygon: &Polygon, p: Vec2) -> f64 {
    polygon
        .edges()
        .iter()
        .map(|e| {
            let t = (p - e.start).dot(&e.tangent).clamp(0.0, e.length);
            let d = p - (e.start + e.tangent * t);
            // cross() keeps this exact for points on the edge line.
            if t > 0.0 && t < e.length { cross(e.tangent, p - e.start).abs() } else { d.norm() }
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_ra_disc_of_radius_10_mm_has_1257_points_at_half_millimetre_steps() {
        // pi × 20² ≈ 1256.6: the lattice points within 10 mm of the origin (boundary included).
        let ra = ErrorRegion::Disc { center: Vec2::zeros(), radius: 0.01 };
        let points = ra.lattice_points(0.0005, None);
        assert_eq!(points.len(), 1257);
        // Outermost first: the four axis points at exactly 10 mm lead.
        assert!((points[0].1.translation().norm() - 0.01).abs() < 1e-15);
        assert_eq!(points.last().unwrap().0, [0, 0, 0]);
    }

    #[test]
    fn a_box_with_an_orientation_range_spans_every_theta_layer() {
        let ra = ErrorRegion::Box { x: [-0.001, 0.001], y: [0.0, 0.001], theta: Some([-0.02, 0.02]) };
        let step = 0.001;
        let theta_step = 0.01;
        assert_eq!(ra.lattice_points(step, Some(theta_step)).len(), 3 * 2 * 5);
    }

    #[test]
    fn counting_r_a_points_agrees_with_listing_them_and_stops_past_its_limit() {
        let ra = ErrorRegion::Disc { center: Vec2::new(0.0003, -0.0002), radius: 0.01 };
        let n = ra.lattice_points(0.0005, None).len();
        assert_eq!(ra.count_lattice_points(0.0005, None, n), Some(n));
        assert_eq!(ra.count_lattice_points(0.0005, None, n - 1), None);
        // The bounding box is known without visiting it: a 10 m disc at 0.5 mm spans indices -20,000
        // to 20,000 on each axis (40,001 cells), and the box pads each end by at most two cells for
        // the boundary tolerance, so it counts about 1.6e9 cells.
        let huge = ErrorRegion::Disc { center: Vec2::zeros(), radius: 10.0 };
        let cells = huge.box_cells(0.0005, None);
        assert!((40_001 * 40_001..=40_005 * 40_005).contains(&cells), "{cells}");
    }
}
