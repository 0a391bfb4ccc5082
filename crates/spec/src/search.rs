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

/// Most strategies one search space may hold.
pub const MAX_STRATEGIES: usize = 100_000;

/// One searched parameter: `{"min": .., "max": .., "step": ..}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RangeDoc {
    /// First value.
    pub min: f64,
    /// Last value (inclusive when on the lattice).
    pub max: f64,
    /// Spacing.
    pub step: f64,
}

/// The strategy space: parameter name to range, in the document's order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SpaceDoc(pub Vec<(String, RangeDoc)>);

impl Serialize for SpaceDoc {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_map(self.0.iter().map(|(k, v)| (k, v)))
    }
}

impl<'de> Deserialize<'de> for SpaceDoc {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let entry = |before: &[(String, RangeDoc)], name: String, range| {
            if before.iter().any(|(n, _)| *n == name) {
                return Err(format!("duplicate parameter `{name}`"));
            }
            Ok((name, range))
        };
        ordered_entries(deserializer, "an object of parameter ranges", entry).map(SpaceDoc)
    }
}

/// Reads a JSON object as its entries in the document's order (which a map type would lose), each
/// made an item by `entry` from the items before it, its name and its value, or refused with a
/// message.
fn ordered_entries<'de, D, V, T>(
    deserializer: D,
    expecting: &'static str,
    entry: impl Fn(&[T], String, V) -> Result<T, String>,
) -> Result<Vec<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    V: Deserialize<'de>,
{
    struct Entries<F, V, T> {
        expecting: &'static str,
        entry: F,
        types: std::marker::PhantomData<fn(V) -> T>,
    }
    impl<'de, F, V, T> serde::de::Visitor<'de> for Entries<F, V, T>
    where
        F: Fn(&[T], String, V) -> Result<T, String>,
        V: Deserialize<'de>,
    {
        type Value = Vec<T>;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str(self.expecting)
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Vec<T>, A::Error> {
            let mut out = Vec::new();
            while let Some((name, value)) = map.next_entry::<String, V>()? {
                let item = (self.entry)(&out, name, value).map_err(serde::de::Error::custom)?;
                out.push(item);
            }
            Ok(out)
        }
    }
    deserializer.deserialize_map(Entries { expecting, entry, types: std::marker::PhantomData })
}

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

    /// Warnings for a searched angular rate beyond one turn a second (likely degrees per second).
    fn space_warnings(&self) -> Vec<super::FieldError> {
        let mut out = Vec::new();
        for (name, r) in self.space.0.iter().filter(|(name, _)| name.as_str() == "theta_dot") {
            for (end, v) in [("min", r.min), ("max", r.max)] {
                if v.abs() > super::PLAUSIBLE_RATE {
                    out.push(super::FieldError {
                        pointer: format!("/space/{name}/{end}"),
                        message: format!(
                            "{v} rad/s is {:.1} turns a second: the API takes rad/s ({v} deg/s would be {:.4} rad/s)",
                            v.abs() / std::f64::consts::TAU,
                            v.to_radians()
                        ),
                    });
                }
            }
        }
        out
    }

    /// Refuses a space whose slowest strategy moves the hand for longer than [`MAX_MOTION_SECONDS`],
    /// naming the searched parameter that makes it slow (or the fixed one).
    fn check_durations(&self, template: &MotionTemplate, space: &Space, errors: &mut Errors) {
        let slowest = (0..space.len())
            .filter_map(|i| template.instantiate(&space.params(i)).ok())
            .map(|m| m.end_time())
            .fold(0.0_f64, f64::max);
        if slowest <= MAX_MOTION_SECONDS {
            return;
        }
        let searched = |p: Param| space.dims.iter().any(|d| d.param == p);
        let pointer = match self.motion.kind {
            MotionKind::Chuck if searched(Param::LDot) => "/space/l_dot/max",
            MotionKind::Chuck if searched(Param::L0) => "/space/l0/max",
            MotionKind::Chuck => "/motion/l_dot",
            MotionKind::Linear if searched(Param::SpeedScale) => "/space/speed_scale/min",
            MotionKind::Linear if searched(Param::Approach) => "/space/approach/max",
            MotionKind::Linear => "/motion/duration",
        };
        errors.push(pointer, format!("the slowest strategy {}", super::scenario::too_long(slowest)));
    }

    fn space(&self, errors: &mut Errors) -> Option<Space> {
        if self.space.0.is_empty() {
            errors.push("/space", "needs at least one parameter");
            return None;
        }
        let mut dims = Vec::new();
        let mut ok = true;
        for (name, r) in &self.space.0 {
            let at = format!("/space/{}", name.replace('~', "~0").replace('/', "~1"));
            let Some(param) = Param::from_name(name) else {
                errors.push(at, "is not a searchable parameter (l0, l_dot, theta_dot, l_final, speed_scale, approach)");
                ok = false;
                continue;
            };
            let fits = match self.motion.kind {
                MotionKind::Chuck => param.is_chuck(),
                MotionKind::Linear => !param.is_chuck(),
            };
            if !fits {
                errors.push(
                    at,
                    format!("is not a parameter of a {} motion", if param.is_chuck() { "linear" } else { "chuck" }),
                );
                ok = false;
                continue;
            }
            let finite = [r.min, r.max, r.step].iter().all(|v| v.is_finite() && v.abs() <= 1e3);
            if !finite {
                errors.push(at, "min, max and step must be finite numbers within [-1000, 1000]");
                ok = false;
                continue;
            }
            match Dimension::new(param, r.min, r.max, r.step) {
                Some(d) if d.count <= 10_000 => dims.push(d),
                Some(_) => {
                    errors.push(format!("{at}/step"), "makes more than 10000 values");
                    ok = false;
                }
                None => {
                    errors.push(at, "needs min <= max and step > 0");
                    ok = false;
                }
            }
        }
        let space = Space { dims };
        if ok
            && space.dims.iter().try_fold(1usize, |acc, d| acc.checked_mul(d.count)).is_none_or(|n| n > MAX_STRATEGIES)
        {
            errors.push("/space", format!("holds more than {MAX_STRATEGIES} strategies"));
            return None;
        }
        ok.then_some(space)
    }

    fn template(
        &self,
        shape: Option<&Shape>,
        finger_radius: Option<f64>,
        space: Option<&Space>,
        errors: &mut Errors,
    ) -> Option<MotionTemplate> {
        let m = &self.motion;
        let searched = |p: Param| space.is_some_and(|s| s.dims.iter().any(|d| d.param == p));
        let fixed = |name: &str, p: Param, value: Option<f64>, errors: &mut Errors| -> Option<Option<f64>> {
            match value {
                Some(_) if searched(p) => {
                    errors
                        .push(format!("/motion/{name}"), format!("is searched in /space/{name}: give it in one place"));
                    None
                }
                Some(v) if !v.is_finite() => {
                    errors.push(format!("/motion/{name}"), "must be a finite number");
                    None
                }
                Some(v) => Some(Some(v)),
                None if searched(p) => Some(None),
                None => Some(None),
            }
        };
        match m.kind {
            MotionKind::Chuck => {
                let n = match m.fingers {
                    FingerList::Count(n) if (1..=MAX_FINGERS as u64).contains(&n) => Some(n as usize),
                    _ => {
                        errors.push("/motion/fingers", format!("must be a whole number in [1, {MAX_FINGERS}]"));
                        None
                    }
                };
                let l0 = fixed("l0", Param::L0, m.l0, errors);
                let l_dot = fixed("l_dot", Param::LDot, m.l_dot, errors);
                let theta_dot = fixed("theta_dot", Param::ThetaDot, m.theta_dot, errors);
                let l_final = fixed("l_final", Param::LFinal, m.l_final, errors);
                for (name, p, v) in
                    [("l0", Param::L0, &l0), ("l_dot", Param::LDot, &l_dot), ("theta_dot", Param::ThetaDot, &theta_dot)]
                {
                    if matches!(v, Some(None)) && !searched(p) {
                        errors.push(format!("/motion/{name}"), "is required: fix it here or search it in /space");
                    }
                }
                let default_final = match (shape, finger_radius) {
                    (Some(Shape::Disc { radius }), Some(rf)) => Some(radius + rf),
                    (Some(Shape::Polygon(_)), Some(rf)) => Some(rf),
                    _ => None,
                };
                let theta0 = match (&m.theta0, n) {
                    (Some(t), Some(n)) if t.len() == n && t.iter().all(|a| a.is_finite()) => Some(t.clone()),
                    (Some(_), Some(n)) => {
                        errors.push("/motion/theta0", format!("needs {n} finite angles"));
                        None
                    }
                    (None, Some(n)) => Some(Chuck::default_angles(n)),
                    _ => None,
                };
                Some(MotionTemplate::Chuck {
                    theta0: theta0?,
                    l0: l0?,
                    l_dot: l_dot?,
                    theta_dot: theta_dot?,
                    l_final: l_final?.or(default_final)?,
                })
            }
            MotionKind::Linear => {
                let fingers = match &m.fingers {
                    FingerList::List(list) if (1..=MAX_FINGERS).contains(&list.len()) => {
                        let ok = list.iter().all(|f| f.start.iter().chain(&f.velocity).all(|v| v.is_finite()));
                        if !ok {
                            errors.push("/motion/fingers", "every start and velocity must be finite");
                        }
                        ok.then(|| {
                            list.iter()
                                .map(|f| LinearFinger {
                                    start: Vec2::new(f.start[0], f.start[1]),
                                    velocity: Vec2::new(f.velocity[0], f.velocity[1]),
                                })
                                .collect::<Vec<_>>()
                        })
                    }
                    _ => {
                        errors.push("/motion/fingers", format!("needs 1 to {MAX_FINGERS} fingers"));
                        None
                    }
                };
                let duration = errors
                    .required("/motion/duration", m.duration, "for a linear motion")
                    .and_then(|d| errors.within("/motion/duration", d, 1e-6, MAX_MOTION_SECONDS));
                let speed_scale = fixed("speed_scale", Param::SpeedScale, m.speed_scale, errors);
                let approach = fixed("approach", Param::Approach, m.approach, errors);
                Some(MotionTemplate::Linear {
                    fingers: fingers?,
                    duration: duration?,
                    speed_scale: speed_scale?,
                    approach: approach?,
                })
            }
        }
    }
}

/// Parses and validates a SearchSpec document.
pub fn parse_search_spec(text: &[u8]) -> Result<SearchSpec, Invalid> {
    let doc: SearchSpecDoc = super::parse_document(text)?;
    doc.validate()
}

/// Parameter values as a JSON object in the space's order.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamsDoc(pub Vec<(&'static str, f64)>);

impl Serialize for ParamsDoc {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_map(self.0.iter().copied())
    }
}

/// Read back from a stored record (a unit's payload, a bench proposal): every name must be a
/// searchable parameter.
impl<'de> serde::Deserialize<'de> for ParamsDoc {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let entry = |_: &[_], name: String, value: f64| match Param::from_name(&name) {
            Some(param) => Ok((param.name(), value)),
            None => Err(format!("`{name}` is not a strategy parameter")),
        };
        ordered_entries(deserializer, "an object of strategy parameters", entry).map(ParamsDoc)
    }
}

impl ParamsDoc {
    /// The parameters of `strategy` in the space's order.
    pub fn of(search: &Search, strategy: usize) -> Self {
        ParamsDoc(search.strategies()[strategy].params.iter().map(|(p, v)| (p.name(), *v)).collect())
    }
}

/// One trial of a SearchResult.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct TrialDoc {
    /// 1-based trial number.
    pub index: usize,
    /// The strategy's parameters.
    #[schema(value_type = std::collections::BTreeMap<String, f64>)]
    pub params: ParamsDoc,
    /// Whether R_a ⊆ R_g.
    pub feasible: bool,
    /// The strategy's time T (s).
    pub time: f64,
    /// Failing R_a points found (a trial stops at the first).
    pub failed_points: usize,
    /// The failing points, `[x, y]` or `[x, y, theta]`.
    pub failures: Vec<Vec<f64>>,
    /// Grasp simulations (or physical grasps) of the trial.
    pub simulations: u64,
    /// Wall time (s).
    pub seconds: f64,
    /// `simulation` or `bench`.
    pub oracle: &'static str,
}

/// The optimum of a SearchResult.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct OptimumDoc {
    /// Its parameters.
    #[schema(value_type = std::collections::BTreeMap<String, f64>)]
    pub params: ParamsDoc,
    /// Its time T (s).
    pub time: f64,
    /// The measure of its whole R_g (m², or m²·rad), when ties were broken by it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robustness: Option<f64>,
}

/// A SearchResult: every trial, the optimum and its ties (docs/formats/search.md).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SearchResultDoc {
    /// The method.
    pub method: &'static str,
    /// The optimum, or null when no feasible strategy was found.
    pub optimum: Option<OptimumDoc>,
    /// Every trial, in order (left out of the API's search lists: its job's `trials` route pages them).
    #[schema(required = false)]
    pub trials: Vec<TrialDoc>,
    /// The parameters of every feasible strategy tied with the optimum's time.
    #[schema(value_type = Vec<std::collections::BTreeMap<String, f64>>)]
    pub ties: Vec<ParamsDoc>,
    /// 1-based index of the trial that evaluated the optimum.
    pub trials_to_optimum: Option<usize>,
    /// Grasp simulations in all (trials and tie-breaking regions).
    pub evaluations: u64,
    /// Strategies the geometric pre-check found infeasible without a trial.
    pub prechecked: usize,
    /// Strategies settled infeasible without a trial by a failed strategy along the same hand path.
    pub inferred: usize,
    /// Whether no untried strategy can beat the optimum.
    pub certified: bool,
    /// Strategies in the space.
    pub space_size: usize,
    /// The lattice step on which R_a ⊆ R_g was checked (m).
    pub grid_step: f64,
    /// R_a's lattice points at `grid_step`, checked in every feasible trial: the resolution to judge
    /// the result by.
    pub ra_points: usize,
    /// With `certify`: the time-step certificate of the optimum's R_g and its R_a coverage at the
    /// converged outcomes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub certificate: Option<SearchCertificateDoc>,
    /// Valid but implausible values of the spec, each at its pointer; absent when there are none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<super::FieldError>,
}

/// The certificate of a search's optimum (docs/formats/search.md): its whole R_g on the robustness
/// lattice (`grid_step` around the goal), its boundary and R_a certified.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct SearchCertificateDoc {
    /// The optimum's strategy parameters, which the certificate is about.
    #[schema(value_type = std::collections::BTreeMap<String, f64>)]
    pub params: ParamsDoc,
    /// Whether R_a ⊆ R_g at the converged outcomes.
    pub ra_covered: bool,
    /// The R_a points that fail at the converged outcomes, `[x, y]` or `[x, y, theta]`.
    pub ra_failures: Vec<Vec<f64>>,
    /// Permissible points of the optimum's R_g at the converged outcomes.
    pub permissible: usize,
    /// Lattice points of that R_g.
    pub total: usize,
    /// Simulations in all: the R_g at the nominal step and the certificate's.
    pub simulations: u64,
    /// The region's certificate.
    pub region: super::CertificateDoc,
}

/// A search run to its end by [`solve_search`].
#[derive(Debug)]
pub struct SolvedSearch {
    /// The search in its final state (its trials, its optimum).
    pub search: Search,
    /// Its result document, with the spec's warnings and the optimum's certificate.
    pub doc: SearchResultDoc,
    /// How long the certificate took by the caller's clock (s; 0 without `certify`).
    pub certify_seconds: f64,
}

/// Runs a prepared search of `spec` (from [`SearchSpec::search`]) to its end, certifies its
/// optimum when the spec asks for it, and makes its result document: the one use case behind
/// `grasplab search` and the Python package's `search`. `observe` sees the search after each trial.
pub fn solve_search(
    spec: &SearchSpec,
    mut search: Search,
    control: &grasplab_search::Control<'_>,
    clock: &(dyn Fn() -> f64 + Sync),
    observe: &mut dyn FnMut(&Search),
) -> Result<SolvedSearch, grasplab_search::Cancelled> {
    grasplab_search::search::run(&mut search, control, clock, observe)?;
    let certifying = clock();
    let certificate = if spec.certify { certify_optimum(spec, &search, control)? } else { None };
    let certify_seconds = if spec.certify { clock() - certifying } else { 0.0 };
    let doc = SearchResultDoc::new(&search).with_warnings(&spec.warnings).with_certificate(certificate);
    Ok(SolvedSearch { search, doc, certify_seconds })
}

/// Evaluates the optimum's R_g on its robustness lattice and certifies its time step with R_a's
/// points: the one use case behind `certify` in `grasplab search` and the service's certify unit.
/// `None` without an optimum.
pub fn certify_optimum(
    spec: &SearchSpec,
    search: &Search,
    control: &grasplab_search::Control<'_>,
) -> Result<Option<SearchCertificateDoc>, grasplab_search::Cancelled> {
    let Some(optimum) = search.outcome().optimum else { return Ok(None) };
    certify_strategy(spec, optimum, control).map(Some)
}

/// [`certify_optimum`] for the strategy of index `strategy` (which must be valid).
pub fn certify_strategy(
    spec: &SearchSpec,
    strategy: usize,
    control: &grasplab_search::Control<'_>,
) -> Result<SearchCertificateDoc, grasplab_search::Cancelled> {
    let problem = &spec.problem;
    let st = grasplab_search::search::build_strategy(problem, strategy);
    let scenario = st.scenario.as_ref().expect("a search's optimum is a valid strategy");
    let lattice = grasplab_search::search::robustness_lattice(problem, scenario);
    let region = grasplab_search::evaluate(scenario, &lattice, grasplab_search::Method::Full, control)?;
    let certified =
        grasplab_search::certify::certify(scenario, &region, &problem.ra_points, &super::CERTIFY_PARAMS, control)?;
    let coverage = certified.coverage(&problem.ra_points);
    let with_theta = problem.theta_step.is_some();
    Ok(SearchCertificateDoc {
        params: ParamsDoc(st.params.iter().map(|(p, v)| (p.name(), *v)).collect()),
        ra_covered: coverage.covered,
        ra_failures: coverage
            .failures
            .iter()
            .map(|(_, p, _)| if with_theta { vec![p.x, p.y, p.theta] } else { vec![p.x, p.y] })
            .collect(),
        permissible: certified.region.permissible(),
        total: lattice.len(),
        simulations: region.stats.simulated + certified.certificate.simulations,
        region: super::CertificateDoc::new(&certified.certificate, with_theta),
    })
}

impl SearchResultDoc {
    /// The document of a search's state.
    pub fn new(search: &Search) -> Self {
        let outcome: SearchOutcome = search.outcome();
        let problem = search.problem();
        let with_theta = problem.theta_step.is_some();
        let point = |p: usize| {
            let pose = problem.ra_points[p].1;
            if with_theta { vec![pose.x, pose.y, pose.theta] } else { vec![pose.x, pose.y] }
        };
        let trials = search
            .trials()
            .iter()
            .map(|t| TrialDoc {
                index: t.index,
                params: ParamsDoc::of(search, t.strategy),
                feasible: t.outcome.feasible,
                time: search.strategies()[t.strategy].time,
                failed_points: t.outcome.failed_points.len(),
                failures: t.outcome.failed_points.iter().map(|&p| point(p)).collect(),
                simulations: t.outcome.simulations,
                seconds: t.outcome.seconds,
                oracle: match t.outcome.oracle {
                    Oracle::Simulation => "simulation",
                    Oracle::Bench => "bench",
                },
            })
            .collect();
        SearchResultDoc {
            method: search.method().name(),
            optimum: outcome.optimum.map(|o| OptimumDoc {
                params: ParamsDoc::of(search, o),
                time: search.strategies()[o].time,
                robustness: search.robustness().get(&o).map(|r| r.0),
            }),
            trials,
            ties: outcome.ties.iter().map(|&s| ParamsDoc::of(search, s)).collect(),
            trials_to_optimum: outcome.trials_to_optimum,
            evaluations: outcome.evaluations,
            prechecked: outcome.prechecked,
            inferred: outcome.inferred,
            certified: outcome.certified,
            space_size: search.strategies().len(),
            grid_step: problem.step,
            ra_points: problem.ra_points.len(),
            certificate: None,
            warnings: Vec::new(),
        }
    }

    /// The document with its optimum's certificate, whose simulations count in `evaluations`.
    pub fn with_certificate(mut self, certificate: Option<SearchCertificateDoc>) -> Self {
        self.evaluations += certificate.as_ref().map_or(0, |c| c.simulations);
        self.certificate = certificate;
        self
    }

    /// The document with its spec's warnings.
    pub fn with_warnings(mut self, warnings: &[super::FieldError]) -> Self {
        self.warnings = warnings.to_vec();
        self
    }
}

impl super::Document for SearchSpecDoc {
    fn salvage(value: &serde_json::Value, errors: &mut Errors) {
        super::scenario::salvage_setup(value, super::scenario::SalvagedMotion::Template, errors);
        if let Some(ra) = value.get("ra").and_then(|v| <ErrorRegionDoc as serde::Deserialize>::deserialize(v).ok()) {
            ra.to_region("/ra", errors);
        }
    }
}
