//! # grasplab-sim
//!
//! The physics core of grasplab: quasi-static planar pushing of a rigid object on a frictional floor
//! by frictionless circular fingers, and the multi-finger grasp simulation built on it, as in section
//! III of Noda et al., "Derivation of Optimal Robust Grasping Strategy under Initial Object Pose Errors".
//!
//! Layout:
//! - [`geometry`]: poses, twists, the 2-D cross products of eqs. (2) and (6);
//! - [`shape`]: discs and simple polygons (convex or not) with their area moments;
//! - [`friction`]: the exact uniform-pressure friction wrench of eqs. (5) and (8) as the gradient of the
//!   dissipation rate, in closed form;
//! - [`contact`]: finger–object contacts, edge and vertex, with the normals of eq. (2);
//! - [`pushing`]: the pushing operation problem, eqs. (1) and (9) with complementarity;
//! - [`frictional`]: the same problem with Coulomb friction at the fingertips, by mode enumeration
//!   (frictionless fingertips on any support are handed to [`pushing`]), and the certificates that
//!   prove a wedge;
//! - [`exact`]: exact arithmetic on `f64` values (dyadic rationals), in which certificates are checked;
//! - [`motion`]: the chuck and straight-line finger motions;
//! - [`grasp`]: the event-driven, error-controlled grasp simulation and its outcomes.
//!
//! The crate is pure: no I/O, clock, environment or global state, so it is deterministic and cheap to
//! call from many threads. It does not parse JSON (the application validates documents into these
//! types) and does not know about lattices or searches (`grasplab-search` does).
//!
//! ```
//! use grasplab_sim::{grasp, motion::{Chuck, Motion}, shape::Shape, geometry::Pose};
//! // Fig. 4: a disc of radius 10 mm, three fingers of radius 5 mm on a rotating chuck.
//! let object = grasp::Object::new(Shape::disc(0.01).unwrap());
//! let chuck = Chuck::new(3, 0.03, -1.875e-3, std::f64::consts::FRAC_PI_4, 0.015).unwrap();
//! let scenario = grasp::Scenario::new(object, 0.005, Motion::Chuck(chuck), Pose::new(0.009, 0.01, 0.0)).unwrap();
//! let result = grasp::simulate(&scenario);
//! assert_eq!(result.outcome, grasp::Outcome::Grasped);
//! assert!(result.final_pose.translation().norm() < 1e-4);
//! ```

pub mod contact;
mod elliptic;
pub mod exact;
pub mod friction;
pub mod frictional;
pub mod geometry;
pub mod grasp;
mod illinois;
pub mod motion;
pub mod pushing;
pub mod shape;

pub use geometry::{Pose, Twist, Vec2};
pub use grasp::{Object, Outcome, Params, Scenario, SimResult, Tolerance, simulate, simulate_at};
