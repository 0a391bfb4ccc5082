//! SearchSpec and SearchResult (docs/formats/search.md): the optimal robust grasping strategy.

use super::{ErrorRegionDoc, Errors, FingerList, Invalid, MotionKind, Setup, grasp_document};
use grasplab_search::ErrorRegion;
use grasplab_search::search::{MethodKind, Oracle, Problem, Search, SearchOutcome, robustness_lattice};
use grasplab_search::strategy::{Dimension, MotionTemplate, Param, Space};
use grasplab_sim::geometry::Vec2;
use grasplab_sim::motion::{Chuck, LinearFinger, MAX_FINGERS};
use grasplab_sim::shape::Shape;
use serde::{Deserialize, Serialize};

use super::MAX_MOTION_SECONDS;

mod result;
mod solve;
mod space;

pub use result::*;
pub use solve::*;
pub use space::*;

/// The search method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum MethodDoc {
    /// The project's active search (default).
    #[default]
    Active,
    /// Eq. (10) of the seed paper.
    Noda,
    /// Every strategy.
    Exhaustive,
    /// A seeded random order.
    Random,
}

impl From<MethodDoc> for MethodKind {
    fn from(m: MethodDoc) -> Self {
        match m {
            MethodDoc::Active => MethodKind::Active,
            MethodDoc::Noda => MethodKind::Noda,
            MethodDoc::Exhaustive => MethodKind::Exhaustive,
            MethodDoc::Random => MethodKind::Random,
        }
    }
}

grasp_document! {
    /// A SearchSpec: the setup, R_a and the strategy space to search (docs/formats/search.md).
    pub struct SearchSpecDoc {
        /// The fingers.
        fingers,
        /// The motion, with the searched parameters left out.
        motion,
        /// The error region to absorb.
        pub ra: ErrorRegionDoc,
        /// The lattice step on which R_a ⊆ R_g is checked (m).
        pub grid_step: f64,
        /// The orientation step for an R_a with an orientation range (rad).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub theta_step: Option<f64>,
        /// The strategy space: parameter name to `{min, max, step}`, in the document's order.
        #[schema(value_type = std::collections::BTreeMap<String, RangeDoc>)]
        pub space: SpaceDoc,
        /// The search method (default `active`).
        #[serde(default)]
        pub method: MethodDoc,
        /// Seed of the random method (default 1).
        #[serde(default = "default_seed")]
        pub seed: u64,
        /// Most trials to run (default: the size of the space).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub max_trials: Option<usize>,
        /// Require R_a ⊆ R_g under every model of this set (e.g. a calibration's confidence set).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub model_set: Option<super::ModelSetDoc>,
        /// Certify the time step of the optimum's R_g and of its R_a coverage (the result's
        /// `certificate`; default false).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub certify: Option<bool>,
    }
}

fn default_seed() -> u64 {
    1
}

/// A validated SearchSpec.
#[derive(Debug, Clone)]
pub struct SearchSpec {
    /// The problem for the search crate.
    pub problem: Problem,
    /// R_a.
    pub ra: ErrorRegion,
    /// The method.
    pub method: MethodKind,
    /// The random seed.
    pub seed: u64,
    /// The trial budget.
    pub max_trials: usize,
    /// `mu m g` (N).
    pub force_unit: f64,
    /// Valid but implausible values (an angular rate that looks like degrees per second), reported
    /// in the result.
    pub warnings: Vec<super::FieldError>,
    /// Whether to certify the time step of the optimum's R_g and of its R_a coverage.
    pub certify: bool,
}

impl SearchSpec {
    /// The largest robustness lattice of the space's strategies ([`robustness_lattice`]: the R_g that
    /// breaks a tie, and the optimum's R_g the API serves) and the reach that makes it: computed
    /// for every strategy without simulating any, since `l0` (or a linear finger's start) sets it.
    pub fn largest_robustness_lattice(&self) -> (usize, f64) {
        let p = &self.problem;
        (0..p.space.len())
            .filter_map(|i| p.template.instantiate(&p.space.params(i)).ok())
            .map(|motion| {
                let scenario = grasplab_sim::grasp::Scenario { motion, ..p.scenario.clone() };
                let reach = grasplab_search::strategy::reach_radius(&scenario);
                // A reach beyond any lattice is too large before its axes are built.
                let points = if reach.is_finite() && reach / p.step < 1e9 {
                    robustness_lattice(p, &scenario).len()
                } else {
                    usize::MAX
                };
                (points, reach)
            })
            .fold((0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
    }

    /// How many tied strategies a search may measure the R_g of: the strategies differing only in
    /// `theta_dot`, which leaves a chuck's time T unchanged (every other parameter moves T).
    pub fn tie_bound(&self) -> usize {
        self.problem.space.dims.iter().filter(|d| d.param == Param::ThetaDot).map(|d| d.count).product()
    }

    /// The simulations the search can run: every trial on every R_a point under each model, the
    /// R_g of each strategy that can tie, and the optimum's R_g.
    pub fn cost(&self) -> u64 {
        let p = &self.problem;
        let trials = self.max_trials.min(p.space.len()) as u64;
        let models = p.models.len().max(1) as u64;
        let per_trial = (p.ra_points.len().max(1) as u64).saturating_mul(models);
        let regions = (self.tie_bound() as u64 + 1).saturating_mul(self.largest_robustness_lattice().0 as u64);
        trials.saturating_mul(per_trial).saturating_add(regions)
    }

    /// A fresh search over this spec.
    pub fn search(&self) -> Search {
        Search::new(self.problem.clone(), self.method, self.seed, self.max_trials)
    }
}

impl SearchSpecDoc {
    /// Validates the document.
    pub fn validate(&self) -> Result<SearchSpec, Invalid> {
        let mut errors = Errors::default();
        let shape = self.object.to_shape("/object", &mut Errors::default());
        let finger_radius = Some(self.fingers.radius).filter(|r| r.is_finite() && *r > 0.0);
        let space = self.space(&mut errors);
        let template = self.template(shape.as_ref(), finger_radius, space.as_ref(), &mut errors);
        // The shared fields are validated with the first valid strategy's motion standing in.
        let stand_in = match (&template, &space) {
            (Some(t), Some(s)) => {
                let motion = (0..s.len()).find_map(|i| t.instantiate(&s.params(i)).ok());
                if motion.is_none() {
                    errors.push("/space", "no strategy of the space makes a valid motion");
                }
                motion
            }
            _ => None,
        };
        if let (Some(t), Some(s)) = (&template, &space) {
            self.check_durations(t, s, &mut errors);
        }
        let setup = stand_in.and_then(|m| self.setup().validate_motion(m, &mut errors));
        let ra = self.ra.to_region("/ra", &mut errors);
        let step = errors.within("/grid_step", self.grid_step, super::MIN_STEP, 0.1);
        let theta_step = match (ra.as_ref().is_some_and(ErrorRegion::has_orientation), self.theta_step) {
            (true, None) => {
                errors.push("/theta_step", "is required for an R_a with an orientation range");
                None
            }
            (false, Some(_)) => {
                errors.push("/theta_step", "applies only to an R_a with an orientation range");
                None
            }
            (_, ts) => Some(ts.and_then(|ts| errors.within("/theta_step", ts, super::MIN_THETA_STEP, 1.0))),
        };
        let max_trials = match self.max_trials {
            Some(0) => {
                errors.push("/max_trials", "must be at least 1");
                None
            }
            Some(n) => Some(n),
            None => space.as_ref().map(Space::len),
        };
        let result = (|| {
            let (setup, ra, step, theta_step) = (setup?, ra?, step?, theta_step?);
            let ra_theta = match &ra {
                ErrorRegion::Box { theta, .. } => *theta,
                _ => None,
            };
            // Counted (and the count bounded) before any point is listed.
            super::region::count_ra_points(&ra, step, theta_step, "/grid_step", &mut errors)?;
            let ra_points = ra.lattice_points(step, theta_step);
            Some((setup, ra, step, theta_step, ra_theta, ra_points))
        })();
        let models = match &self.model_set {
            Some(m) => m.frictions("/model_set", &mut errors),
            None => Some(Vec::new()),
        };
        let certify = self.certify.unwrap_or(false);
        super::region::check_certify_model_set(certify, self.model_set.is_some(), &mut errors);
        let spec = (|| {
            let (setup, ra, step, theta_step, ra_theta, ra_points): (Setup, _, _, _, _, _) = result?;
            Some(SearchSpec {
                problem: Problem {
                    scenario: setup.scenario,
                    template: template?,
                    space: space?,
                    ra_points,
                    step,
                    theta_step,
                    ra_theta,
                    models: models?,
                },
                ra,
                method: self.method.into(),
                seed: self.seed,
                max_trials: max_trials?,
                force_unit: setup.force_unit,
                warnings: [setup.warnings, self.space_warnings()].concat(),
                certify,
            })
        })();
        if let Some(spec) = &spec {
            let (points, reach) = spec.largest_robustness_lattice();
            if points > super::MAX_LATTICE_POINTS {
                errors.push(
                    "/grid_step",
                    format!(
                        "a strategy's whole R_g (what breaks a tie, and the optimum's R_g) is counted on the square of \
                         half-size {reach} m about the goal (its fingers' reach): {points} lattice points at this \
                         step; at most {} are allowed (use a coarser grid_step, or a smaller l0 or finger start)",
                        super::MAX_LATTICE_POINTS
                    ),
                );
            }
        }
        errors.finish(spec)
    }
}

/// Parses and validates a SearchSpec document.
pub fn parse_search_spec(text: &[u8]) -> Result<SearchSpec, Invalid> {
    let doc: SearchSpecDoc = super::parse_document(text)?;
    doc.validate()
}

impl super::Document for SearchSpecDoc {
    fn salvage(value: &serde_json::Value, errors: &mut Errors) {
        super::scenario::salvage_setup(value, super::scenario::SalvagedMotion::Template, errors);
        if let Some(ra) = value.get("ra").and_then(|v| <ErrorRegionDoc as serde::Deserialize>::deserialize(v).ok()) {
            ra.to_region("/ra", errors);
        }
    }
}
