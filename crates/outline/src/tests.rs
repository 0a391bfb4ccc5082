use super::*;
use crate::geometry::{boundary_distance, segment_distance};
use proptest::prelude::*;

fn lines(points: &[Point]) -> Vec<Piece> {
    let n = points.len();
    (0..n).map(|i| Piece { points: vec![points[i], points[(i + 1) % n]], closed: false, curved: false }).collect()
}

fn drawing(pieces: Vec<Piece>) -> Drawing {
    Drawing { pieces, scale: Scale::Drawing }
}

fn closed(points: &[Point]) -> Piece {
    Piece { points: points.to_vec(), closed: true, curved: false }
}

fn square(x: f64, y: f64, side: f64) -> Vec<Point> {
    vec![[x, y], [x + side, y], [x + side, y + side], [x, y + side]]
}

#[test]
fn four_lines_drawn_in_any_order_and_direction_make_a_centred_counter_clockwise_square() {
    let mut pieces = lines(&square(0.01, 0.02, 0.02));
    pieces.swap(0, 2);
    pieces[1].points.reverse();
    pieces[3].points.reverse();
    let part = outline(drawing(pieces), &Options::default()).unwrap();
    assert_eq!(part.vertices.len(), 4);
    assert!(double_area(&part.vertices) > 0.0, "counter-clockwise");
    let c = centroid(&part.vertices);
    assert!(c[0].abs() < 1e-15 && c[1].abs() < 1e-15, "{c:?}");
    assert!((part.area - 4e-4).abs() < 1e-15);
    assert!((part.origin[0] - 0.02).abs() < 1e-15 && (part.origin[1] - 0.03).abs() < 1e-15);
    assert!(part.hausdorff < 1e-15, "straight lines need no flattening: {}", part.hausdorff);
}

#[test]
fn a_clockwise_contour_is_turned_counter_clockwise_and_kept_in_place_without_centring() {
    let mut points = square(0.0, 0.0, 0.01);
    points.reverse();
    let options = Options { center: false, ..Options::default() };
    let part = outline(drawing(vec![closed(&points)]), &options).unwrap();
    assert!(double_area(&part.vertices) > 0.0);
    assert!(part.vertices.contains(&[0.01, 0.01]));
    assert!(part.origin[0].abs() < 1e-15 && part.origin[1].abs() < 1e-15, "{:?}", part.origin);
}

#[test]
fn a_missing_line_is_an_open_outline_at_the_dangling_end() {
    let mut pieces = lines(&square(0.0, 0.0, 0.01));
    pieces.pop();
    let e = outline(drawing(pieces), &Options::default()).unwrap_err();
    assert!(matches!(e, OutlineError::Open(_)), "{e}");
    assert!(e.to_string().starts_with("the outline is open"), "{e}");
}

#[test]
fn a_bow_tie_crosses_itself() {
    let bow = [[0.0, 0.0], [0.01, 0.01], [0.01, 0.0], [0.0, 0.01]];
    let e = outline(drawing(vec![closed(&bow)]), &Options::default()).unwrap_err();
    assert!(matches!(e, OutlineError::SelfIntersecting(_)), "{e}");
}

#[test]
fn two_separate_squares_are_two_outlines_and_overlapping_ones_cross() {
    let two = vec![closed(&square(0.0, 0.0, 0.01)), closed(&square(0.02, 0.0, 0.01))];
    assert_eq!(outline(drawing(two), &Options::default()).unwrap_err(), OutlineError::Multiple(2));
    let overlapping = vec![closed(&square(0.0, 0.0, 0.01)), closed(&square(0.005, 0.005, 0.01))];
    let e = outline(drawing(overlapping), &Options::default()).unwrap_err();
    assert!(matches!(e, OutlineError::Crossing(_)), "{e}");
}

#[test]
fn a_hole_is_counted_and_the_polygon_is_the_outer_footprint() {
    let pieces = vec![closed(&square(0.0, 0.0, 0.03)), closed(&square(0.01, 0.01, 0.01))];
    let part = outline(drawing(pieces), &Options::default()).unwrap();
    assert_eq!(part.holes, 1);
    assert_eq!(part.vertices.len(), 4);
    assert!((part.area - 9e-4).abs() < 1e-15, "the outer footprint's area, not minus the hole");
    let island =
        vec![closed(&square(0.0, 0.0, 0.05)), closed(&square(0.01, 0.01, 0.03)), closed(&square(0.02, 0.02, 0.01))];
    let e = outline(drawing(island), &Options::default()).unwrap_err();
    assert!(matches!(e, OutlineError::Island(_)), "{e}");
}

#[test]
fn a_fine_circle_that_needs_more_vertices_than_the_cap_names_a_tolerance_that_fits() {
    let points = arc_points([0.0, 0.0], 0.05, 0.0, std::f64::consts::TAU, 1e-8);
    let piece = Piece { points: points[..points.len() - 1].to_vec(), closed: true, curved: true };
    let options = Options { tolerance: 1e-6, ..Options::default() };
    let e = outline(drawing(vec![piece.clone()]), &options).unwrap_err();
    let OutlineError::TooManyVertices { needed, cap, fits, .. } = e else { panic!("{e}") };
    assert!(needed > cap, "{needed}");
    let part = outline(drawing(vec![piece]), &Options { tolerance: fits * 1.001, ..options }).unwrap();
    assert!(part.vertices.len() <= 256);
}

#[test]
fn an_svg_rounded_rectangle_of_cubic_beziers_in_millimetres_is_read_at_its_physical_size() {
    let svg = br#"<svg xmlns="http://www.w3.org/2000/svg" width="40mm" height="20mm" viewBox="0 0 40 20">
        <path d="M 5 0 L 35 0 C 37.8 0 40 2.2 40 5 L 40 15 C 40 17.8 37.8 20 35 20 L 5 20
                 C 2.2 20 0 17.8 0 15 L 0 5 C 0 2.2 2.2 0 5 0 Z" fill="none" stroke="black"/>
    </svg>"#;
    let part = from_svg(svg, &Options::default()).unwrap();
    assert_eq!(part.scale, Scale::Drawing);
    assert!(part.vertices.len() > 8 && part.vertices.len() <= 256, "{}", part.vertices.len());
    assert!(part.hausdorff <= 1e-4 && part.hausdorff > 0.0, "{}", part.hausdorff);
    let xs = part.vertices.iter().map(|p| p[0]);
    let width = xs.clone().fold(f64::NEG_INFINITY, f64::max) - xs.fold(f64::INFINITY, f64::min);
    assert!((width - 0.04).abs() < 1e-5, "{width}");
    assert!(double_area(&part.vertices) > 0.0);
}

#[test]
fn an_svg_without_an_absolute_width_takes_the_given_units_and_y_points_up() {
    let svg = br#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10">
        <path d="M 0 0 L 10 0 L 0 10 Z"/></svg>"#;
    let options = Options { units: Unit::Centimetre, center: false, ..Options::default() };
    let part = from_svg(svg, &options).unwrap();
    assert_eq!(part.scale, Scale::Assumed(Unit::Centimetre));
    assert_eq!(part.vertices.len(), 3);
    // The corner at SVG (0, 10) (down the page) is at y = -0.1 m.
    assert!(part.vertices.iter().any(|p| (p[0]).abs() < 1e-9 && (p[1] + 0.1).abs() < 1e-6), "{:?}", part.vertices);
}

/// A wobbly star: a simple polygon of `n` vertices around the origin.
fn star(radii: &[f64]) -> Vec<Point> {
    let n = radii.len();
    radii
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            [r * a.cos(), r * a.sin()]
        })
        .collect()
}

/// Points sampled on each edge when the Hausdorff distance is measured.
const SAMPLES_PER_EDGE: usize = 8;

/// The symmetric Hausdorff distance between two closed contours, measured on
/// [`SAMPLES_PER_EDGE`] points of every edge of both (an estimate from below).
fn sampled_hausdorff(a: &[Point], b: &[Point]) -> f64 {
    let directed = |from: &[Point], to: &[Point]| {
        let n = from.len();
        let mut worst: f64 = 0.0;
        for i in 0..n {
            let (p, q) = (from[i], from[(i + 1) % n]);
            let k = SAMPLES_PER_EDGE;
            for j in 0..k {
                let t = j as f64 / k as f64;
                worst = worst.max(boundary_distance(to, [p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t]));
            }
        }
        worst
    };
    directed(a, b).max(directed(b, a))
}

proptest! {
    #[test]
    fn the_simplification_stays_within_its_reported_bound_and_the_tolerance(
        radii in prop::collection::vec(0.02..0.03f64, 20..400),
        tolerance in 1e-5..2e-3f64,
    ) {
        let contour = star(&radii);
        let s = simplify::simplify_closed(&contour, tolerance);
        prop_assert!(s.hausdorff <= tolerance, "{} > {tolerance}", s.hausdorff);
        prop_assert!(s.points.len() >= 3);
        prop_assert!(first_crossing(std::slice::from_ref(&s.points)).is_none(), "the simplification stays simple");
        let measured = sampled_hausdorff(&contour, &s.points);
        prop_assert!(measured <= s.hausdorff + 1e-12, "measured {measured} > bound {}", s.hausdorff);
    }

    #[test]
    fn an_outlined_star_is_centred_counter_clockwise_and_within_the_tolerance_of_the_drawing(
        radii in prop::collection::vec(0.02..0.03f64, 20..400),
        tolerance in 1e-5..2e-3f64,
        shift in prop::array::uniform2(-0.1..0.1f64),
    ) {
        let drawn: Vec<Point> = star(&radii).into_iter().rev().map(|p| [p[0] + shift[0], p[1] + shift[1]]).collect();
        // A noisy star may need every vertex: the cap is not what this property is about.
        let options = Options { tolerance, max_vertices: radii.len(), ..Options::default() };
        let part = outline(drawing(vec![closed(&drawn)]), &options).unwrap();
        prop_assert!(part.hausdorff <= tolerance);
        prop_assert!(double_area(&part.vertices) > 0.0);
        let c = centroid(&part.vertices);
        prop_assert!(c[0].abs() < 1e-12 && c[1].abs() < 1e-12, "{c:?}");
        let back: Vec<Point> = part.vertices.iter().map(|p| [p[0] + part.origin[0], p[1] + part.origin[1]]).collect();
        let measured = sampled_hausdorff(&drawn, &back);
        prop_assert!(measured <= part.hausdorff + 1e-12, "measured {measured} > bound {}", part.hausdorff);
    }

    #[test]
    fn a_flattened_arc_lies_within_the_tolerance_of_the_circle(
        r in 1e-3..1.0f64, start in -7.0..7.0f64, sweep in -7.0..7.0f64, tolerance in 1e-7..1e-3f64,
    ) {
        let points = arc_points([0.0, 0.0], r, start, sweep, tolerance);
        for w in points.windows(2) {
            let mid = [(w[0][0] + w[1][0]) / 2.0, (w[0][1] + w[1][1]) / 2.0];
            // The chord's midpoint is its farthest point from the arc.
            prop_assert!(r - norm(mid) <= tolerance * (1.0 + 1e-9));
            prop_assert!(segment_distance([0.0, 0.0], w[0], w[1]) >= r - tolerance * (1.0 + 1e-9));
        }
    }
}
