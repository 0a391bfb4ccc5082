//! What a figure of a region draws besides its cells, in metres: the object's outline at its goal pose,
//! R_a's outline in an orientation layer, and the finger paths of the hand's motion. The plots and the
//! API (for the dashboard) share it, so both draw the same thing.

use grasplab_search::ErrorRegion;
use grasplab_sim::geometry::Pose;
use grasplab_sim::grasp::Scenario;
use grasplab_sim::shape::Shape;
use serde::Serialize;

/// Vertices of a circle's outline.
const CIRCLE_SEGMENTS: usize = 96;
/// Samples along each finger path.
pub const PATH_SAMPLES: usize = 200;

/// A closed circle outline (first point repeated at the end).
pub fn circle(centre: [f64; 2], radius: f64) -> Vec<[f64; 2]> {
    (0..=CIRCLE_SEGMENTS)
        .map(|k| {
            // k = N is k = 0 again, so that the outline closes exactly.
            let a = std::f64::consts::TAU * (k % CIRCLE_SEGMENTS) as f64 / CIRCLE_SEGMENTS as f64;
            [centre[0] + radius * a.cos(), centre[1] + radius * a.sin()]
        })
        .collect()
}

/// A shape's closed outline at `pose`.
pub fn shape_outline(shape: &Shape, pose: &Pose) -> Vec<[f64; 2]> {
    match shape {
        Shape::Disc { radius } => circle([pose.x, pose.y], *radius),
        Shape::Polygon(p) => {
            let mut pts: Vec<[f64; 2]> = p
                .vertices()
                .iter()
                .map(|v| {
                    let w = pose.transform_point(*v);
                    [w.x, w.y]
                })
                .collect();
            pts.push(pts[0]);
            pts
        }
    }
}

/// R_a's closed outline in the layer of orientation `theta` (none when the layer is outside its range).
pub fn ra_outline(ra: &ErrorRegion, theta: f64) -> Option<Vec<[f64; 2]>> {
    let tol = grasplab_search::ra::BOUNDARY_TOLERANCE;
    match ra {
        ErrorRegion::Disc { center, radius } => (theta.abs() <= tol).then(|| circle([center.x, center.y], *radius)),
        ErrorRegion::Polygon(p) => {
            (theta.abs() <= tol).then(|| shape_outline(&Shape::Polygon(p.clone()), &Pose::IDENTITY))
        }
        ErrorRegion::Box { x, y, theta: range } => {
            let inside = range.map_or(theta.abs() <= tol, |r| theta >= r[0] - tol && theta <= r[1] + tol);
            inside.then(|| vec![[x[0], y[0]], [x[1], y[0]], [x[1], y[1]], [x[0], y[1]], [x[0], y[0]]])
        }
    }
}

/// Each finger centre's path over the whole motion, `PATH_SAMPLES + 1` points from start to end.
pub fn finger_paths(scenario: &Scenario) -> Vec<Vec<[f64; 2]>> {
    let t_end = scenario.motion.end_time();
    (0..scenario.motion.finger_count())
        .map(|j| {
            (0..=PATH_SAMPLES)
                .map(|k| {
                    let p = scenario.motion.finger(j, t_end * k as f64 / PATH_SAMPLES as f64).0;
                    [p.x, p.y]
                })
                .collect()
        })
        .collect()
}

/// The hand and object of a figure, for clients that draw it themselves.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct GeometryDoc {
    /// The object's outline at the goal pose (m, closed).
    pub object: Vec<[f64; 2]>,
    /// The finger radius (m).
    pub finger_radius: f64,
    /// Each finger centre's path from start to end (m).
    pub finger_paths: Vec<Vec<[f64; 2]>>,
    /// The motion's duration (s).
    pub duration: f64,
    /// R_a's outline at theta = 0 (m, closed), if there is an R_a that reaches that layer.
    pub ra: Option<Vec<[f64; 2]>>,
}

impl GeometryDoc {
    /// The geometry of a scenario and its R_a.
    pub fn new(scenario: &Scenario, ra: Option<&ErrorRegion>) -> Self {
        GeometryDoc {
            object: shape_outline(scenario.object.shape(), &scenario.goal),
            finger_radius: scenario.finger_radius,
            finger_paths: finger_paths(scenario),
            duration: scenario.motion.end_time(),
            ra: ra.and_then(|r| ra_outline(r, 0.0)),
        }
    }
}
