//! Plane geometry of closed contours: area, centroid, containment, and the crossing test that
//! decides whether a contour is simple.

/// A point of the plane `[x, y]`.
pub type Point = [f64; 2];

/// Twice the signed area of a closed contour (positive when counter-clockwise).
pub fn double_area(points: &[Point]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let (a, b) = (points[i], points[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum()
}

/// The area centroid of a closed contour of non-zero area. The moments are taken about the first
/// vertex, so that a contour far from the origin keeps its digits.
pub fn centroid(points: &[Point]) -> Point {
    let o = points[0];
    let n = points.len();
    let (mut a2, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (p, q) = (sub(points[i], o), sub(points[(i + 1) % n], o));
        let cross = p[0] * q[1] - q[0] * p[1];
        a2 += cross;
        cx += (p[0] + q[0]) * cross;
        cy += (p[1] + q[1]) * cross;
    }
    [o[0] + cx / (3.0 * a2), o[1] + cy / (3.0 * a2)]
}

/// Whether `p` lies inside the closed contour (even-odd rule; a point on the boundary may go either way).
pub fn contains(points: &[Point], p: Point) -> bool {
    let n = points.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (points[i], points[(i + 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// The distance from `p` to the segment `a`–`b`.
pub fn segment_distance(p: Point, a: Point, b: Point) -> f64 {
    let ab = sub(b, a);
    let ap = sub(p, a);
    let len2 = dot(ab, ab);
    let t = if len2 > 0.0 { (dot(ap, ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    norm(sub(ap, [ab[0] * t, ab[1] * t]))
}

/// The distance from `p` to the closed contour's boundary.
pub fn boundary_distance(points: &[Point], p: Point) -> f64 {
    let n = points.len();
    (0..n).map(|i| segment_distance(p, points[i], points[(i + 1) % n])).fold(f64::INFINITY, f64::min)
}

/// `a - b`.
pub fn sub(a: Point, b: Point) -> Point {
    [a[0] - b[0], a[1] - b[1]]
}

fn dot(a: Point, b: Point) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// The length of `a`.
pub fn norm(a: Point) -> f64 {
    a[0].hypot(a[1])
}

fn orient(a: Point, b: Point, c: Point) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

fn on_segment(a: Point, b: Point, p: Point) -> bool {
    p[0] >= a[0].min(b[0]) && p[0] <= a[0].max(b[0]) && p[1] >= a[1].min(b[1]) && p[1] <= a[1].max(b[1])
}

/// Whether the closed segments `a`–`b` and `c`–`d` share a point (a touch counts).
pub fn segments_meet(a: Point, b: Point, c: Point, d: Point) -> bool {
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    (d1 == 0.0 && on_segment(c, d, a))
        || (d2 == 0.0 && on_segment(c, d, b))
        || (d3 == 0.0 && on_segment(a, b, c))
        || (d4 == 0.0 && on_segment(a, b, d))
}

/// The first place where closed contours meet themselves or each other: `(contour, edge, contour,
/// edge)` of two edges that share a point, other than the common vertex of two consecutive edges
/// of one contour. Edges are swept in order of their leftmost x, so that only edges whose x ranges
/// overlap are compared.
pub fn first_crossing(contours: &[Vec<Point>]) -> Option<(usize, usize, usize, usize)> {
    struct Edge {
        contour: usize,
        index: usize,
        a: Point,
        b: Point,
        lo: f64,
        hi: f64,
    }
    let mut edges: Vec<Edge> = Vec::new();
    for (c, points) in contours.iter().enumerate() {
        let n = points.len();
        for i in 0..n {
            let (a, b) = (points[i], points[(i + 1) % n]);
            edges.push(Edge { contour: c, index: i, a, b, lo: a[0].min(b[0]), hi: a[0].max(b[0]) });
        }
    }
    edges.sort_by(|e, f| e.lo.total_cmp(&f.lo));
    let mut active: Vec<usize> = Vec::new();
    for (k, e) in edges.iter().enumerate() {
        active.retain(|&j| edges[j].hi >= e.lo);
        for &j in &active {
            let f = &edges[j];
            if f.contour == e.contour {
                let n = contours[e.contour].len();
                let (i, m) = (e.index, f.index);
                if (i + 1) % n == m || (m + 1) % n == i {
                    // Consecutive edges share their common vertex; they cross only if they fold back
                    // onto each other, which the removal of repeated and collinear points rules out
                    // except for a spike, caught as zero-area folding below.
                    // The later edge starts where the earlier one ends.
                    let folds = if (i + 1) % n == m { folds_back(e.a, e.b, f.b) } else { folds_back(f.a, f.b, e.b) };
                    if folds {
                        return Some((f.contour, m.min(i), e.contour, m.max(i)));
                    }
                    continue;
                }
            }
            if segments_meet(e.a, e.b, f.a, f.b) {
                let (first, second) = if (f.contour, f.index) < (e.contour, e.index) { (f, e) } else { (e, f) };
                return Some((first.contour, first.index, second.contour, second.index));
            }
        }
        active.push(k);
    }
    None
}

/// Whether the path `p` -> `shared` -> `q` turns straight back on itself: consecutive edges that
/// overlap along a line.
fn folds_back(p: Point, shared: Point, q: Point) -> bool {
    let (u, v) = (sub(p, shared), sub(q, shared));
    orient(shared, p, q) == 0.0 && dot(u, v) > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unit_square_has_area_one_and_its_centre_as_centroid() {
        let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert!((double_area(&square) - 2.0).abs() < 1e-15);
        let c = centroid(&square);
        assert!((c[0] - 0.5).abs() < 1e-15 && (c[1] - 0.5).abs() < 1e-15);
        assert!(contains(&square, [0.5, 0.25]) && !contains(&square, [1.5, 0.5]));
    }

    #[test]
    fn a_bow_tie_crosses_itself_and_a_square_does_not() {
        let bow = vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert_eq!(first_crossing(&[bow]), Some((0, 0, 0, 2)));
        let square = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert_eq!(first_crossing(&[square]), None);
    }
}
