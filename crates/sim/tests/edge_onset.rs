//! Event location for a finger already in contact that reaches another edge of a polygon within a
//! step: the stepper locates the onset on the finger's distance to the edges it did not touch, so it
//! lands on the step boundary with the second edge within tolerance, and no finger enters the part.

use grasplab_sim::contact::finger_gap;
use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{ContactForce, Object, Observer, Params, Scenario, simulate_observed};
use grasplab_sim::motion::{Linear, LinearFinger, Motion};
use grasplab_sim::shape::{Polygon, Shape};

/// An L-shaped part: a 40 × 10 mm bar along x and a 10 × 40 mm bar along y, meeting at the notch
/// corner (10, 10) mm. The top face of the horizontal bar (y = 10 mm, x from 10 to 40 mm) ends at the
/// inner face of the vertical bar (x = 10 mm).
fn l_part() -> Polygon {
    let v = [(0.0, 0.0), (0.04, 0.0), (0.04, 0.01), (0.01, 0.01), (0.01, 0.04), (0.0, 0.04)];
    Polygon::new(v.iter().map(|&(x, y)| Vec2::new(x, y)).collect()).unwrap()
}

/// Distance from a point to a segment.
fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let t = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
    (p - (a + (b - a) * t)).norm()
}

/// Per step: the time, the finger's gap to the top face of the horizontal bar and to the inner face
/// of the vertical bar (part frame), and its gap to the whole part.
struct Faces {
    shape: Shape,
    radius: f64,
    records: Vec<(f64, f64, f64, f64)>,
}

impl Observer for Faces {
    fn record(&mut self, t: f64, pose: Pose, fingers: &[Vec2], _: &[ContactForce]) {
        let p = pose.inverse_transform_point(fingers[0]);
        let top = segment_distance(p, Vec2::new(0.04, 0.01), Vec2::new(0.01, 0.01)) - self.radius;
        let inner = segment_distance(p, Vec2::new(0.01, 0.01), Vec2::new(0.01, 0.04)) - self.radius;
        self.records.push((t, top, inner, finger_gap(&self.shape, &pose, fingers[0], self.radius)));
    }
}

#[test]
fn a_finger_sliding_along_an_edge_into_a_notch_corner_meets_the_next_edge_at_a_located_onset() {
    // One finger of radius 5 mm comes down onto the top face 1 mm above it, then pushes the part down
    // while sliding left along that face into the notch, where the inner face of the vertical bar
    // stops it: an onset on a second edge of a finger already in contact.
    let radius = 0.005;
    let finger = LinearFinger { start: Vec2::new(0.032, 0.016), velocity: Vec2::new(-0.006, -0.001) };
    let hand = Motion::Linear(Linear::new(vec![finger], 5.0).unwrap());
    let shape = Shape::Polygon(l_part());
    let s = Scenario::new(Object::new(shape.clone()), radius, hand, Pose::IDENTITY).unwrap();
    let mut faces = Faces { shape, radius, records: Vec::new() };
    let r = simulate_observed(&s, &Params::default(), &mut faces);
    // The contact tolerance (10 local tolerances: 1e-8 m at dt = 1e-3 s).
    let reach = 1e-8;
    let records = &faces.records;
    let onset = records.iter().position(|&(_, top, inner, _)| top <= reach && inner <= reach);
    let Some(k) = onset else { panic!("the finger never reached the inner face: {r:?}, {records:?}") };
    let (t_onset, top, inner, _) = records[k];
    // The step before it had the finger on the top face alone, clear of the inner face.
    assert!(records[..k].iter().any(|&(_, top, inner, _)| top <= reach && inner > reach), "{records:?}");
    assert!(k > 0 && records[k - 1].2 > reach, "the step before the onset: {:?}", records[k - 1]);
    // The onset is located: the step ends with the finger on both faces within the tolerance, neither
    // short of the inner face nor past it.
    assert!(inner.abs() <= reach && top.abs() <= reach, "at t = {t_onset}: top {top:e}, inner {inner:e}");
    // No step leaves the finger inside the part.
    let deepest = records.iter().map(|r| r.3).fold(f64::INFINITY, f64::min);
    assert!(deepest >= -2.0 * reach, "deepest {deepest:e}");
    assert!(t_onset > 1.0 && t_onset < 5.0, "{t_onset}");
    // And it is located in time: a run at dt = 1e-5 s (contact tolerance 1e-10 m) meets the inner face
    // at an instant within two contact tolerances' travel of this one, the finger closing on that face
    // at about 6 mm/s. (Left to the corner-distance step bound and the projection, without the
    // locator, the onset landed 7.5e-6 s late.)
    let mut fine = s.clone();
    fine.dt = 1e-5;
    let mut reference = Faces { shape: faces.shape.clone(), radius, records: Vec::new() };
    let _ = simulate_observed(&fine, &Params::default(), &mut reference);
    let fine_reach = reach * 1e-2;
    let t_reference = reference
        .records
        .iter()
        .find(|&&(_, top, inner, _)| top <= fine_reach && inner <= fine_reach)
        .map(|r| r.0)
        .expect("the fine run reaches the inner face");
    assert!((t_onset - t_reference).abs() <= 2.0 * reach / 0.006, "onset {t_onset} s, reference {t_reference} s");
}
