//! The CalibrationSpec document (fit the model to bench trials) and the CalibrationResult it gives.
//! The format is described in docs/formats/calibration.md.

use super::{BenchOutcomeDoc, Errors, Invalid, Setup, grasp_document, validate_trials};
use crate::verification::AgreementCounts;
use grasplab_search::calibration::{Calibration, Group, Observation, Parameter, Settings};
use serde::{Deserialize, Serialize};

/// Most bench trials one calibration takes (each is simulated some 60 times).
pub const MAX_TRIALS: usize = 20_000;
/// Most grid points of a profile.
pub const MAX_GRID: usize = 401;
/// Largest accepted bench coordinate (m): a bench pose is within reach of the hand; 50 and more look
/// like millimetres.
pub const MAX_BENCH_COORDINATE: f64 = 1.0;

/// A fitted parameter's range: `{"min": .., "max": .., "steps": ..}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FitRangeDoc {
    /// Smallest value considered.
    pub min: f64,
    /// Largest value considered.
    pub max: f64,
    /// Grid points of the profile over [min, max] (default 41).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
}

/// The parameter to fit and its range (exactly one): the fingertip friction mu_c (one value for every
/// finger), or the X or Y coordinate of the centre of pressure of a part on three feet (object frame,
/// m; the support must be `points` with three feet).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FitDoc {
    /// Fingertip friction mu_c.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub finger_friction: Option<FitRangeDoc>,
    /// X of the centre of pressure of three feet (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure_centre_x: Option<FitRangeDoc>,
    /// Y of the centre of pressure of three feet (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure_centre_y: Option<FitRangeDoc>,
}

/// A value per fittable parameter (only the fitted one is present).
macro_rules! by_parameter {
    ($(#[$doc:meta])* $name:ident, $t:ty) => {
        $(#[$doc])*
        #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
        pub struct $name {
            /// For a fingertip friction fit.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub finger_friction: Option<$t>,
            /// For a fit of the centre of pressure's X (m).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub pressure_centre_x: Option<$t>,
            /// For a fit of the centre of pressure's Y (m).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub pressure_centre_y: Option<$t>,
        }

        impl $name {
            /// `value` under `parameter`'s name.
            pub fn of(parameter: Parameter, value: $t) -> Self {
                let mut d = Self::default();
                match parameter {
                    Parameter::FingerFriction => d.finger_friction = Some(value),
                    Parameter::PressureCentre { axis: 0 } => d.pressure_centre_x = Some(value),
                    Parameter::PressureCentre { .. } => d.pressure_centre_y = Some(value),
                }
                d
            }

            /// The fitted parameter's value.
            pub fn value(&self) -> Option<&$t> {
                self.finger_friction.as_ref().or(self.pressure_centre_x.as_ref()).or(self.pressure_centre_y.as_ref())
            }
        }
    };
}

grasp_document! {
    /// A CalibrationSpec: a setup (object, fingers, motion, support; no lattice), the bench trials made
    /// with it and the parameters to fit.
    pub struct CalibrationSpecDoc {
        /// The fingers (their `friction` is the model "before" calibration; default 0).
        fingers,
        /// The grasping strategy the trials were made with.
        motion,
        /// The bench trials `{"x", "y", "theta"?, "success"}` (or `--bench FILE.csv`). A pose may repeat.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub bench: Option<Vec<BenchOutcomeDoc>>,
        /// What to fit.
        pub fit: FitDoc,
        /// Confidence level of the confidence set (default 0.95).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub level: Option<f64>,
        /// Cross-validation folds (default 5; 0 or 1 for none).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub folds: Option<usize>,
        /// Seed of the folds (default 1).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub seed: Option<u64>,
    }
}

/// A validated CalibrationSpec.
#[derive(Debug, Clone)]
pub struct CalibrationSpec {
    /// The setup with the model as given.
    pub setup: Setup,
    /// The trials, one group.
    pub groups: Vec<Group>,
    /// How to fit.
    pub settings: Settings,
}

impl CalibrationSpecDoc {
    /// Validates the document, with `csv_trials` (from `--bench FILE.csv`) standing in for `bench`.
    pub fn validate(&self, csv_trials: Option<&[BenchOutcomeDoc]>) -> Result<CalibrationSpec, Invalid> {
        let mut errors = Errors::default();
        let setup = self.setup().validate(&mut errors);
        let settings = validate_fit(&self.fit, self.level, self.folds, self.seed, &mut errors);
        let (docs, at) = match (csv_trials, &self.bench) {
            (Some(_), Some(_)) => {
                errors.push("/bench", "give the trials in the document or with --bench, not both");
                (None, "/bench")
            }
            (Some(csv), None) => (Some(csv), "/bench"),
            (None, Some(b)) => (Some(b.as_slice()), "/bench"),
            (None, None) => {
                errors.push("/bench", "is required (or --bench FILE.csv)");
                (None, "/bench")
            }
        };
        let trials = docs.and_then(|d| {
            if d.len() > MAX_TRIALS {
                errors.push(at, format!("must hold at most {MAX_TRIALS} trials"));
                return None;
            }
            errors.absorb(validate_trials(d, at))
        });
        if let Some(trials) = &trials {
            for (k, t) in trials.iter().enumerate() {
                for (name, v) in [("x", t.pose.x), ("y", t.pose.y)] {
                    if v.abs() > MAX_BENCH_COORDINATE {
                        errors.push(
                            format!("{at}/{k}/{name}"),
                            format!(
                                "must be at most {MAX_BENCH_COORDINATE} m from the origin: the document takes \
                                 metres, and {v} looks like millimetres"
                            ),
                        );
                    }
                }
            }
        }
        if let (Some(setup), Some(settings)) = (&setup, &settings) {
            check_admissible(settings, &setup.scenario, &mut errors);
        }
        let spec = setup.zip(settings).zip(trials).map(|((setup, settings), trials)| {
            let observations = trials.iter().map(|t| Observation { pose: t.pose, success: t.success }).collect();
            let groups = vec![Group { scenario: setup.scenario.clone(), observations }];
            CalibrationSpec { setup, groups, settings }
        });
        errors.finish(spec)
    }
}

/// Validates the fitted parameter, its range and the settings.
pub fn validate_fit(
    fit: &FitDoc,
    level: Option<f64>,
    folds: Option<usize>,
    seed: Option<u64>,
    errors: &mut Errors,
) -> Option<Settings> {
    let given: Vec<(Parameter, &FitRangeDoc, f64, f64)> = [
        (Parameter::FingerFriction, fit.finger_friction.as_ref(), 0.0, super::MAX_FINGER_FRICTION),
        (Parameter::PressureCentre { axis: 0 }, fit.pressure_centre_x.as_ref(), -super::MAX_SIZE, super::MAX_SIZE),
        (Parameter::PressureCentre { axis: 1 }, fit.pressure_centre_y.as_ref(), -super::MAX_SIZE, super::MAX_SIZE),
    ]
    .into_iter()
    .filter_map(|(p, r, lo, hi)| r.map(|r| (p, r, lo, hi)))
    .collect();
    let [(parameter, r, lo, hi)] = given[..] else {
        errors.push("/fit", "name exactly one parameter: finger_friction, pressure_centre_x or pressure_centre_y");
        return None;
    };
    let at = format!("/fit/{}", parameter.name());
    let min = errors.within(&format!("{at}/min"), r.min, lo, hi);
    let max = errors.within(&format!("{at}/max"), r.max, lo, hi);
    if let (Some(a), Some(b)) = (min, max) {
        if a >= b {
            errors.push(format!("{at}/max"), format!("must be greater than min ({a})"));
        }
    }
    let grid = r.steps.unwrap_or(41);
    if !(3..=MAX_GRID).contains(&grid) {
        errors.push(format!("{at}/steps"), format!("must be a whole number in [3, {MAX_GRID}]"));
    }
    let level = level.unwrap_or(0.95);
    if !(level > 0.5 && level < 0.9999) {
        errors.push("/level", "must be a number in (0.5, 0.9999)");
    }
    let folds = folds.unwrap_or(5);
    if folds > 20 {
        errors.push("/folds", "must be a whole number in [0, 20]");
    }
    let (min, max) = (min?, max?);
    (errors.is_empty()).then(|| Settings {
        parameter,
        min,
        max,
        grid,
        tolerance: (max - min) / 1000.0,
        level,
        folds,
        seed: seed.unwrap_or(1),
    })
}

/// Checks that the fitted range is one the setup's model can take (a centre of pressure inside the
/// three feet's triangle); errors under `/fit`.
fn check_admissible(settings: &Settings, scenario: &grasplab_sim::grasp::Scenario, errors: &mut Errors) {
    let at = format!("/fit/{}", settings.parameter.name());
    match settings.parameter.admissible(scenario) {
        None => errors.push(at, "needs a support of exactly three feet (support.pressure with three points)"),
        Some((lo, hi)) if settings.min < lo || settings.max > hi => errors.push(
            at,
            format!("must stay within [{lo}, {hi}], where the centre of pressure is inside the feet's triangle"),
        ),
        Some(_) => {}
    }
}

/// Parses and validates a CalibrationSpec (with trials from a CSV file when given).
pub fn parse_calibration_spec(text: &[u8], csv_trials: Option<&[BenchOutcomeDoc]>) -> Result<CalibrationSpec, Invalid> {
    let doc: CalibrationSpecDoc = super::parse(text)?;
    doc.validate(csv_trials)
}

by_parameter!(
    /// The fitted value: `{"finger_friction": mu}` (or `pressure_centre_x` / `pressure_centre_y`).
    ParametersDoc,
    f64
);
by_parameter!(
    /// The confidence interval `[lo, hi]` of the fitted parameter.
    IntervalDoc,
    [f64; 2]
);
by_parameter!(
    /// The confidence set as disjoint intervals.
    ConfidenceSetsDoc,
    Vec<[f64; 2]>
);
by_parameter!(
    /// Whether the trials identify the fitted parameter (false when the confidence set covers more
    /// than half of the fitted range).
    IdentifiedDoc,
    bool
);

/// The confidence set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ConfidenceDoc {
    /// `[lo, hi]`: the smallest and largest value of the set, under the parameter's name.
    #[serde(flatten)]
    pub interval: IntervalDoc,
    /// Its level.
    pub level: f64,
    /// The set as disjoint intervals (the likelihood is a step function of the parameter).
    pub sets: ConfidenceSetsDoc,
}

/// The model against the trials before and after calibration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct CalibrationAgreementDoc {
    /// The model as given (the document's fingertip friction).
    pub before: AgreementCounts,
    /// The model at the estimate.
    pub after: AgreementCounts,
}

/// Held-out accuracy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct CrossValidationDoc {
    /// Folds used.
    pub folds: usize,
    /// Accuracy on trials held out of the fit (null without folds).
    pub accuracy: Option<f64>,
}

/// One point of the profile likelihood.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ProfilePointDoc {
    /// The parameter's value, under its name.
    #[serde(flatten)]
    pub value: ParametersDoc,
    /// The profile log-likelihood (label noise maximised out).
    pub log_likelihood: f64,
    /// Trials the model mispredicts at this mu_c.
    pub mismatches: u64,
    /// Trials compared.
    pub compared: u64,
    /// The label noise that explains them best.
    pub label_noise: f64,
    /// Whether mu_c is in the confidence set.
    pub in_confidence_set: bool,
}

/// The CalibrationResult.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct CalibrationResultDoc {
    /// The estimate.
    pub parameters: ParametersDoc,
    /// The confidence set by profile likelihood.
    pub confidence: ConfidenceDoc,
    /// The fitted probability that a bench outcome differs from the model's verdict.
    pub label_noise: f64,
    /// Whether the trials pin each parameter down.
    pub identified: IdentifiedDoc,
    /// Agreement with the trials before and after.
    pub agreement: CalibrationAgreementDoc,
    /// Cross-validated accuracy.
    pub cross_validation: CrossValidationDoc,
    /// The profile, increasing in mu_c.
    pub profile: Vec<ProfilePointDoc>,
    /// Trials given.
    pub trials: u64,
    /// Poses given both as a success and as a failure.
    pub contradictory: u64,
    /// Grasp simulations run.
    pub simulations: u64,
}

impl CalibrationResultDoc {
    /// The fitted fingertip friction mu_c, or the message for a reference to it when the calibration
    /// fitted a centre of pressure (which describes the part, not the fingertips).
    pub fn fitted_friction(&self) -> Result<f64, String> {
        self.parameters.finger_friction.ok_or_else(|| {
            "names a calibration of a centre of pressure, which belongs to the part: give it as a part's \
             calibration_id"
                .into()
        })
    }

    /// The document of a calibration of `parameter` over `trials` trials.
    pub fn new(c: &Calibration, parameter: Parameter, trials: usize) -> Self {
        CalibrationResultDoc {
            parameters: ParametersDoc::of(parameter, c.estimate),
            confidence: ConfidenceDoc {
                interval: IntervalDoc::of(parameter, [c.confidence.0, c.confidence.1]),
                level: c.level,
                sets: ConfidenceSetsDoc::of(parameter, c.confidence_set.iter().map(|&(a, b)| [a, b]).collect()),
            },
            label_noise: c.label_noise,
            identified: IdentifiedDoc::of(parameter, c.identified),
            agreement: CalibrationAgreementDoc { before: c.before.into(), after: c.after.into() },
            cross_validation: CrossValidationDoc { folds: c.folds, accuracy: c.cross_validated_accuracy },
            profile: c
                .profile
                .iter()
                .map(|p| ProfilePointDoc {
                    value: ParametersDoc::of(parameter, p.value),
                    log_likelihood: p.log_likelihood,
                    mismatches: p.mismatches,
                    compared: p.compared,
                    label_noise: p.label_noise,
                    in_confidence_set: p.in_confidence_set,
                })
                .collect(),
            trials: trials as u64,
            contradictory: c.contradictory,
            simulations: c.simulations,
        }
    }
}

/// A calibration job as stored: one CalibrationSpec per group of trials (a POSTed CalibrationSpec is
/// one group; each verification named by a POST is one, with its region's setup), fitted jointly with
/// the first group's `fit`, `level`, `folds` and `seed`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CalibrationJobDoc {
    /// The groups of trials with their setups.
    pub groups: Vec<CalibrationSpecDoc>,
    /// The verifications the groups came from, if any.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub verification_ids: Vec<String>,
}

/// A validated calibration job.
#[derive(Debug, Clone)]
pub struct CalibrationJobSpec {
    /// Every group of trials.
    pub groups: Vec<Group>,
    /// How to fit.
    pub settings: Settings,
}

impl CalibrationJobDoc {
    /// Validates every group; pointers are under `/groups/k` for all but a single group.
    pub fn validate(&self) -> Result<CalibrationJobSpec, Invalid> {
        let mut errors = Errors::default();
        let mut groups = Vec::new();
        let mut settings = None;
        if self.groups.is_empty() {
            errors.push("/groups", "must hold at least one group of trials");
        }
        let trials: usize = self.groups.iter().map(|g| g.bench.as_ref().map_or(0, Vec::len)).sum();
        if trials > MAX_TRIALS {
            errors.push("/groups", format!("must hold at most {MAX_TRIALS} trials in all"));
        }
        for (k, g) in self.groups.iter().enumerate() {
            match g.validate(None) {
                Ok(spec) => {
                    settings.get_or_insert(spec.settings);
                    groups.extend(spec.groups);
                }
                Err(Invalid(list)) => {
                    for e in list {
                        let pointer =
                            if self.groups.len() == 1 { e.pointer } else { format!("/groups/{k}{}", e.pointer) };
                        errors.push(pointer, e.message);
                    }
                }
            }
        }
        errors.finish(settings.map(|settings| CalibrationJobSpec { groups, settings }))
    }
}

impl CalibrationJobSpec {
    /// Parses and validates a stored calibration job.
    pub fn parse(text: &[u8]) -> Result<CalibrationJobSpec, Invalid> {
        let doc: CalibrationJobDoc = super::parse(text)?;
        doc.validate()
    }
}

/// What a completed calibration lends to a design: its part (a fitted centre of pressure) or its
/// fingertips (a fitted friction). The lead group's setup is the one the fit describes.
impl CalibrationJobDoc {
    /// The part the trials were made with, as a document or a design's part takes it (their
    /// `calibration_id`): the first group's object on its
    /// support, the support's three feet loaded so that their centre of pressure is the fitted one.
    /// `Err` is the message for the reference's pointer: a fitted fingertip friction describes the
    /// fingertips, not the part.
    pub fn calibrated_part(
        &self,
        result: &CalibrationResultDoc,
    ) -> Result<(super::ObjectDoc, super::SupportDoc), String> {
        let group = self.groups.first().ok_or("names a calibration without trials")?;
        let (axis, value) = match (result.parameters.pressure_centre_x, result.parameters.pressure_centre_y) {
            (Some(x), _) => (0, x),
            (None, Some(y)) => (1, y),
            (None, None) => {
                return Err("names a calibration of the fingertip friction, which belongs to the hand: store it \
                            as a hand (POST /api/calibrations/{id}/apply), or in a design give it as an entry \
                            {\"calibration_id\": ..} of /hands/friction"
                    .into());
            }
        };
        let mut support = group.support.clone().unwrap_or_default();
        let points = support.pressure.as_mut().and_then(|p| p.points.as_mut()).filter(|p| p.len() == 3);
        let Some(points) = points else {
            return Err("names a calibration whose support is not three feet".into());
        };
        let feet: Vec<grasplab_sim::Vec2> = points.iter().map(|&[x, y, _]| grasplab_sim::Vec2::new(x, y)).collect();
        let total: f64 = points.iter().map(|p| p[2]).sum();
        let mut centre = points
            .iter()
            .fold(grasplab_sim::Vec2::zeros(), |c, &[x, y, w]| c + grasplab_sim::Vec2::new(x, y) * (w / total));
        centre[axis] = value;
        let loads = grasplab_search::calibration::three_feet_loads(&feet, centre)
            .ok_or("names a calibration whose fitted centre of pressure is outside its feet")?;
        for (point, load) in points.iter_mut().zip(loads) {
            point[2] = load;
        }
        Ok((group.object.clone(), support))
    }
}
