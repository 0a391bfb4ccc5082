//! The Scenario document (one grasp simulation) and its parts, shared by RegionSpec and SearchSpec.

use super::{Errors, FieldError, Invalid};
use grasplab_sim::friction::{MAX_SUPPORT_POINTS, Support};
use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{FingerFriction, Object, Scenario, Tolerance};
use grasplab_sim::motion::{Chuck, Linear, LinearFinger, MAX_FINGERS, Motion, MotionError};
use grasplab_sim::shape::{MAX_VERTICES, Polygon, Shape, ShapeError};
use serde::{Deserialize, Serialize};

mod motion;
mod object;
mod support;

pub use motion::*;
pub use object::*;
pub use support::*;

/// Smallest accepted nominal time step (s).
pub const MIN_DT: f64 = 1e-7;
/// Largest accepted nominal time step (s).
pub const MAX_DT: f64 = 1.0;
/// Largest accepted size (m): the tool is for hand-sized parts.
pub const MAX_SIZE: f64 = 10.0;
/// Largest accepted fingertip friction coefficient (rubber on rubber is about 1 to 2).
pub const MAX_FINGER_FRICTION: f64 = 5.0;
/// A support point may lie this far (m) outside the footprint (rounding of a point on its boundary).
const FOOTPRINT_SLACK: f64 = 1e-9;
/// Smallest accepted size (m) of a radius, width, height or distance: a micrometre. Below it a size
/// is a slip (1e-320 is "finite and > 0" but no part), and the solver's tolerances, which are
/// fractions of the part's size, would underflow.
pub const MIN_SIZE: f64 = 1e-6;
/// Longest accepted motion of a hand (s). The paper's grasps last seconds; a hand that closes for
/// hours (a slip such as `l_dot = -1e-9`) would make one simulation, and its trajectory, cost hours.
pub const MAX_MOTION_SECONDS: f64 = 600.0;

/// The error of a motion lasting `seconds`, longer than [`MAX_MOTION_SECONDS`].
pub fn too_long(seconds: f64) -> String {
    format!("makes the hand move for {seconds:.6} s; at most {MAX_MOTION_SECONDS} s is allowed")
}

/// Checks a finger radius at `pointer` as every grasp document does (a stored hand too).
pub fn finger_size(errors: &mut Errors, pointer: &str, value: f64) -> Option<f64> {
    size(errors, pointer, value)
}

/// The fields every document that describes a grasp shares, borrowed from it for validation.
#[derive(Debug, Clone, Copy)]
pub struct SetupRef<'a> {
    /// The object.
    pub object: &'a ObjectDoc,
    /// Floor friction and load.
    pub support: Option<&'a SupportDoc>,
    /// The fingers.
    pub fingers: &'a FingersDoc,
    /// The grasping strategy.
    pub motion: &'a MotionDoc,
    /// The planned grasp pose.
    pub goal_pose: Option<&'a PoseDoc>,
    /// The success tolerance.
    pub tolerance: Option<&'a ToleranceDoc>,
    /// Nominal time step.
    pub dt: Option<f64>,
}

/// A validated setup: a scenario whose initial pose is still to be chosen.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The scenario, with the initial pose at the origin.
    pub scenario: Scenario,
    /// `mu m g` (N), the unit of the reported contact forces.
    pub force_unit: f64,
    /// The fingertips' label (`fingers.tip`), if any.
    pub fingertip: Option<String>,
    /// Valid but implausible values (an angular rate that looks like degrees per second), reported
    /// in the results.
    pub warnings: Vec<FieldError>,
}

impl SetupRef<'_> {
    /// Validates the shared fields, with `motion` standing in for the document's own motion (a search
    /// fills in its parameters); pointers are relative to the document root.
    pub fn validate_with(&self, motion: &MotionDoc, errors: &mut Errors) -> Option<Setup> {
        self.assemble(|shape, rf, errors| motion.to_motion("/motion", shape, rf, errors), errors)
    }

    /// Validates the shared fields with the document's own motion.
    pub fn validate(&self, errors: &mut Errors) -> Option<Setup> {
        self.validate_with(self.motion, errors)
    }

    /// Validates the shared fields around an already built `motion` (a search's stand-in strategy).
    pub fn validate_motion(&self, motion: grasplab_sim::motion::Motion, errors: &mut Errors) -> Option<Setup> {
        self.assemble(|_, _, _| Some(motion), errors)
    }

    /// Validates every shared field, the motion by `motion` (given the footprint and finger radius).
    fn assemble(
        &self,
        motion: impl FnOnce(Option<&Shape>, Option<f64>, &mut Errors) -> Option<Motion>,
        errors: &mut Errors,
    ) -> Option<Setup> {
        let parts = SetupParts {
            object: Some(self.object),
            support: self.support,
            fingers: Some(self.fingers),
            motion: Some(self.motion),
            goal_pose: self.goal_pose,
            tolerance: self.tolerance,
            dt: self.dt,
        };
        parts.assemble(motion, errors)
    }
}

/// The shared fields of a document that did not deserialise as a whole: those that did, each on
/// its own. Validating them finds the value errors beside the structural ones (a document missing
/// `initial_pose` with a negative finger radius hears of both).
#[derive(Debug, Clone, Copy)]
struct SetupParts<'a> {
    object: Option<&'a ObjectDoc>,
    support: Option<&'a SupportDoc>,
    fingers: Option<&'a FingersDoc>,
    motion: Option<&'a MotionDoc>,
    goal_pose: Option<&'a PoseDoc>,
    tolerance: Option<&'a ToleranceDoc>,
    dt: Option<f64>,
}

impl SetupParts<'_> {
    /// Validates every field that is there; a field left out stays unchecked (its absence is the
    /// structural error), and so do the checks that need it.
    fn assemble(
        &self,
        motion: impl FnOnce(Option<&Shape>, Option<f64>, &mut Errors) -> Option<Motion>,
        errors: &mut Errors,
    ) -> Option<Setup> {
        let shape = self.object.and_then(|o| o.to_shape("/object", errors));
        let support_doc = self.support.cloned().unwrap_or_default();
        let force_unit = support_doc.friction_force("/support", errors);
        let support = match (&support_doc.pressure, &shape) {
            (Some(p), Some(shape)) => p.to_support("/support/pressure", shape, errors),
            (None, Some(shape)) => Some(Support::uniform(shape)),
            (_, None) => None,
        };
        let rf = self.fingers.and_then(|f| size(errors, "/fingers/radius", f.radius));
        let motion = motion(shape.as_ref(), rf, errors);
        let fingers = motion.as_ref().map(Motion::finger_count);
        let friction = self.fingers.and_then(|f| f.to_friction("/fingers", fingers, errors));
        let goal = self.goal_pose.map_or(Some(Pose::IDENTITY), |g| g.to_pose("/goal_pose", errors));
        let tolerance = self.tolerance.map_or(Some(Tolerance::default()), |t| {
            let position = errors.positive("/tolerance/position", t.position);
            let angle = errors.positive("/tolerance/angle", t.angle);
            Some(Tolerance { position: position?, angle: angle? })
        });
        let dt = errors.within("/dt", self.dt.unwrap_or(1e-3), MIN_DT, MAX_DT);
        let scenario = Scenario {
            object: Object::with_support(shape?, support?),
            finger_radius: rf?,
            finger_friction: friction?,
            motion: motion?,
            initial_pose: Pose::IDENTITY,
            goal: goal?,
            tolerance: tolerance?,
            dt: dt?,
        };
        scenario.validate().ok()?;
        let mut warnings = errors.hints().to_vec();
        warnings.extend(angle_warnings(self.motion?, "/motion"));
        if let Some(g) = self.goal_pose.filter(|g| g.theta.abs() > PLAUSIBLE_ANGLE) {
            warnings.push(angle_warning("/goal_pose/theta", g.theta));
        }
        Some(Setup { scenario, force_unit: force_unit?, fingertip: self.fingers?.tip.clone(), warnings })
    }
}

/// How a salvaged document's motion is checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SalvagedMotion {
    /// The motion is complete (a Scenario's, a RegionSpec's): validate it.
    Complete,
    /// The motion leaves out the searched parameters (a SearchSpec's): leave it to the full validation.
    Template,
}

/// Records the value errors of the shared fields of a grasp document `value` that did not
/// deserialise as a whole: each field that deserialises on its own is validated as the document's
/// validation would (the structural errors themselves come from the schema walk).
pub(crate) fn salvage_setup(value: &serde_json::Value, motion_kind: SalvagedMotion, errors: &mut Errors) {
    fn field<T: serde::de::DeserializeOwned>(value: &serde_json::Value, name: &str) -> Option<T> {
        value.get(name).and_then(|v| T::deserialize(v).ok())
    }
    let (object, support, fingers, motion, goal_pose, tolerance) = (
        field::<ObjectDoc>(value, "object"),
        field::<SupportDoc>(value, "support"),
        field::<FingersDoc>(value, "fingers"),
        field::<MotionDoc>(value, "motion"),
        field::<PoseDoc>(value, "goal_pose"),
        field::<ToleranceDoc>(value, "tolerance"),
    );
    let parts = SetupParts {
        object: object.as_ref(),
        support: support.as_ref(),
        fingers: fingers.as_ref(),
        motion: motion.as_ref(),
        goal_pose: goal_pose.as_ref(),
        tolerance: tolerance.as_ref(),
        dt: field::<f64>(value, "dt"),
    };
    let _ = parts.assemble(
        |shape, rf, errors| match (motion_kind, &motion) {
            (SalvagedMotion::Complete, Some(m)) => m.to_motion("/motion", shape, rf, errors),
            _ => None,
        },
        errors,
    );
}

/// Declares a document that describes a grasp: the struct with the fields every such document
/// shares, their types, serde attributes and docs written once here, and its `setup()`. A call gives
/// the docs of `fingers` and `motion` (each document says what they mean to it) and the document's
/// own fields, which follow the shared ones; fields in `before goal_pose { .. }` stand between
/// `motion` and `goal_pose` instead. The order matters: serde lists the fields in it when it refuses
/// an unknown one, and the schema lists the required ones in it.
///
/// The shared fields are declared, not flattened from a struct of their own: serde refuses
/// `deny_unknown_fields` beside `flatten`, and the schema would change.
macro_rules! grasp_document {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $(#[$fingers:meta])+
            fingers,
            $(#[$motion:meta])+
            motion,
            $(before goal_pose { $($(#[$before_meta:meta])* pub $before:ident: $before_ty:ty,)* })?
            $($(#[$own_meta:meta])* pub $own:ident: $own_ty:ty,)*
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, utoipa::ToSchema)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            /// The object.
            pub object: $crate::ObjectDoc,
            /// Floor friction and load (optional).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub support: Option<$crate::SupportDoc>,
            $(#[$fingers])+
            pub fingers: $crate::FingersDoc,
            $(#[$motion])+
            pub motion: $crate::MotionDoc,
            $($($(#[$before_meta])* pub $before: $before_ty,)*)?
            /// The planned grasp pose (default: the world origin, theta 0).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub goal_pose: Option<$crate::PoseDoc>,
            /// The success tolerance.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub tolerance: Option<$crate::ToleranceDoc>,
            /// Nominal time step (default: 1e-3 s).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub dt: Option<f64>,
            $($(#[$own_meta])* pub $own: $own_ty,)*
        }

        impl $name {
            /// The fields shared with every document that describes a grasp.
            pub fn setup(&self) -> $crate::SetupRef<'_> {
                $crate::SetupRef {
                    object: &self.object,
                    support: self.support.as_ref(),
                    fingers: &self.fingers,
                    motion: &self.motion,
                    goal_pose: self.goal_pose.as_ref(),
                    tolerance: self.tolerance.as_ref(),
                    dt: self.dt,
                }
            }
        }
    };
}
pub(crate) use grasp_document;

grasp_document! {
    /// A Scenario document: one grasp simulation (docs/formats/scenario.md).
    pub struct ScenarioDoc {
        /// The fingers.
        fingers,
        /// The grasping strategy.
        motion,
        before goal_pose {
            /// The object frame's pose at t = 0.
            pub initial_pose: PoseDoc,
        }
    }
}

impl ScenarioDoc {
    /// Validates the document into a simulator scenario and the force unit (N).
    pub fn validate(&self) -> Result<Setup, Invalid> {
        let mut errors = Errors::default();
        let setup = self.setup().validate(&mut errors);
        let pose = self.initial_pose.to_pose("/initial_pose", &mut errors);
        let setup = setup.zip(pose).map(|(mut s, p)| {
            s.scenario.initial_pose = p;
            if p.theta.abs() > PLAUSIBLE_ANGLE {
                s.warnings.push(angle_warning("/initial_pose/theta", p.theta));
            }
            s
        });
        errors.finish(setup)
    }
}

impl super::Document for ScenarioDoc {
    fn salvage(value: &serde_json::Value, errors: &mut Errors) {
        salvage_setup(value, SalvagedMotion::Complete, errors);
        if let Some(pose) = value.get("initial_pose").and_then(|v| PoseDoc::deserialize(v).ok()) {
            pose.to_pose("/initial_pose", errors);
        }
    }
}

/// Parses and validates a Scenario document.
pub fn parse_scenario(text: &[u8]) -> Result<Setup, Invalid> {
    let doc: ScenarioDoc = super::parse_document(text)?;
    doc.validate()
}

impl From<FieldError> for Invalid {
    fn from(e: FieldError) -> Self {
        Invalid(vec![e])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_subnormal_size_is_refused_with_the_lower_bound() {
        // Regression: 1e-320 passed as "a finite number > 0".
        for v in [1e-320, 1e-9] {
            let mut errors = Errors::default();
            assert_eq!(size(&mut errors, "/object/radius", v), None);
            let e = errors.into_vec();
            assert_eq!(e[0].pointer, "/object/radius");
            assert!(e[0].message.contains("at least 0.000001 m") || e[0].message.contains("1e-6"), "{e:?}");
        }
        let mut errors = Errors::default();
        assert_eq!(size(&mut errors, "/object/radius", 1e-6), Some(1e-6));
    }
}
