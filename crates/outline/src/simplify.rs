//! Douglas–Peucker simplification of a closed contour with a proven Hausdorff bound.
//!
//! Each kept chord replaces a run of the contour whose every vertex lies within `tolerance` of the
//! chord *segment* (not only of its line). Then the run and the chord are within that distance of
//! each other both ways: the distance to a segment is convex along an edge, so an edge of the run is
//! no farther than its ends; and the run, a path from one end of the chord to the other, passes
//! every point of the chord at the same abscissa along it, within the run's distance from the line.
//! So the largest vertex-to-chord distance of the removed vertices bounds the Hausdorff distance
//! between the contour and its simplification, and that is the bound reported.

use crate::geometry::{Point, first_crossing, norm, segment_distance, sub};

/// The simplified contour and the Hausdorff bound it achieves (same unit as the points).
#[derive(Debug, Clone, PartialEq)]
pub struct Simplified {
    /// The kept vertices, in the contour's order.
    pub points: Vec<Point>,
    /// Largest distance of a removed vertex from the chord that replaced it (0 when none was removed).
    pub hausdorff: f64,
}

/// Halvings of the tolerance tried when a simplification crosses itself: after this many the
/// tolerance is below a millionth of the one asked for, and the next try keeps every vertex.
const MAX_HALVINGS: usize = 20;

/// Simplifies a closed simple contour of at least three vertices within `tolerance`, keeping it
/// simple: when a coarser contour would cross itself, the tolerance is halved until it does not (at
/// the last resort every vertex is kept, and the contour was simple).
pub fn simplify_closed(points: &[Point], tolerance: f64) -> Simplified {
    let mut tol = tolerance;
    for _ in 0..MAX_HALVINGS {
        let s = douglas_peucker_closed(points, tol);
        if s.points.len() >= 3 && first_crossing(std::slice::from_ref(&s.points)).is_none() {
            return s;
        }
        tol /= 2.0;
    }
    Simplified { points: points.to_vec(), hausdorff: 0.0 }
}

/// Douglas–Peucker on a closed contour: split at the first vertex and the vertex farthest from it,
/// then simplify each half as an open path.
pub fn douglas_peucker_closed(points: &[Point], tolerance: f64) -> Simplified {
    let n = points.len();
    if n <= 3 {
        return Simplified { points: points.to_vec(), hausdorff: 0.0 };
    }
    let far = (1..n).max_by(|&i, &j| norm(sub(points[i], points[0])).total_cmp(&norm(sub(points[j], points[0]))));
    let far = far.unwrap_or(n / 2);
    let mut ring: Vec<Point> = points.to_vec();
    ring.push(points[0]);
    let mut keep = vec![false; n + 1];
    keep[0] = true;
    keep[far] = true;
    keep[n] = true;
    let mut bound: f64 = 0.0;
    for (lo, hi) in [(0, far), (far, n)] {
        bound = bound.max(mark(&ring, lo, hi, tolerance, &mut keep));
    }
    let kept: Vec<Point> = (0..n).filter(|&i| keep[i]).map(|i| points[i]).collect();
    Simplified { points: kept, hausdorff: bound }
}

/// Marks the vertices to keep between `lo` and `hi` (both kept); returns the largest distance of
/// a dropped vertex from its chord segment.
fn mark(points: &[Point], lo: usize, hi: usize, tolerance: f64, keep: &mut [bool]) -> f64 {
    let mut bound: f64 = 0.0;
    let mut stack = vec![(lo, hi)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (mut worst, mut at) = (-1.0, a + 1);
        for i in a + 1..b {
            let d = segment_distance(points[i], points[a], points[b]);
            if d > worst {
                (worst, at) = (d, i);
            }
        }
        if worst > tolerance {
            keep[at] = true;
            stack.push((a, at));
            stack.push((at, b));
        } else {
            bound = bound.max(worst);
        }
    }
    bound
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_with_points_along_its_edges_keeps_only_its_corners() {
        let mut square = Vec::new();
        for k in 0..4 {
            for i in 0..10 {
                let t = f64::from(i) / 10.0;
                square.push(match k {
                    0 => [t, 0.0],
                    1 => [1.0, t],
                    2 => [1.0 - t, 1.0],
                    _ => [0.0, 1.0 - t],
                });
            }
        }
        let s = simplify_closed(&square, 1e-9);
        assert_eq!(s.points, [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        assert!(s.hausdorff < 1e-12);
    }
}
