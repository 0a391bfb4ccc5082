//! Calibration of the model from bench trials: the fingertip friction `mu_c` that explains physical
//! grasp outcomes best, how sure that is, and how well the calibrated model predicts trials it was
//! not fitted to (the loop the paper's Fig. 14 (b) leaves open).
//!
//! # The observation model
//!
//! The simulator's verdict `g_i(mu)` on bench pose `i` is deterministic; a bench outcome flips it with
//! probability `eps` (label noise: trials near the boundary of R_g flip, people mistype). So
//! `P(success_i) = eps + (1 − 2 eps) g_i(mu)` and, with `k(mu)` mismatches among the `n` compared
//! poses, the log-likelihood `k ln eps + (n − k) ln(1 − eps)` is maximised by `eps = k / n` (at most
//! 1/2): the profile log-likelihood of `mu` is `L(mu) = n h(k(mu) / n)` with `h(p) = p ln p +
//! (1 − p) ln(1 − p)`. Poses the simulation excludes (a finger overlapping the part at t = 0) carry no
//! information and are left out, as the paper leaves them out of Fig. 14.
//!
//! # The confidence set
//!
//! By profile likelihood (Wilks): `{mu : 2 (L_max − L(mu)) <= chi²_1(level)}`, with `eps` profiled
//! out. `k(mu)` is a step function of `mu`, so the set is a union of intervals: it is found on a grid
//! over the fitted range, and every edge between a grid point inside and one outside is refined by
//! bisection to [`Settings::tolerance`]. When the outcomes do not depend on `mu` (all successes far
//! inside R_g, say) the set is the whole range: a wide interval, reported as not identified, never a
//! false precision.
//!
//! The estimate is the midpoint of the maximum-likelihood interval around the best grid point (any
//! `mu` in it explains the trials equally well). Cross-validation fits on all folds but one (on the
//! grid) and predicts the held-out trials.
//!
//! Several groups of trials (for example verifications of the same fingertips at different
//! strategies) are fitted jointly: their mismatches add up under one `mu` and one `eps`.

use crate::agreement::{Confusion, Verdict};
use crate::region::{Cancelled, Control};
use grasplab_sim::geometry::{Pose, Vec2};
use grasplab_sim::grasp::{FingerFriction, Outcome, Params, Scenario, simulate_at_with};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rayon::prelude::*;

/// Whether a profile point belongs to a set, given the best log-likelihood.
type Membership<'a> = dyn Fn(&ProfilePoint, f64) -> bool + 'a;

/// One physical grasp trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// The part's initial pose.
    pub pose: Pose,
    /// Whether the grasp succeeded on the bench.
    pub success: bool,
}

/// Trials made with one setup (object, fingers, motion, support).
#[derive(Debug, Clone)]
pub struct Group {
    /// The setup; its fingertip friction is what the calibration varies.
    pub scenario: Scenario,
    /// The trials.
    pub observations: Vec<Observation>,
}

/// The model parameter a calibration fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Parameter {
    /// The fingertip friction mu_c, the same for every finger.
    #[default]
    FingerFriction,
    /// The X (`axis` 0) or Y (`axis` 1) coordinate, in the object frame, of the centre of pressure of a
    /// part on exactly three feet: where its weight rests decides the feet's loads (statics: the loads
    /// sum to the weight and their moments put the centre of pressure there), so an uncertain centre
    /// of mass is one parameter per axis. The other coordinate stays as given.
    PressureCentre {
        /// 0 for X, 1 for Y.
        axis: usize,
    },
}

impl Parameter {
    /// The JSON name of the parameter.
    pub fn name(self) -> &'static str {
        match self {
            Parameter::FingerFriction => "finger_friction",
            Parameter::PressureCentre { axis: 0 } => "pressure_centre_x",
            Parameter::PressureCentre { .. } => "pressure_centre_y",
        }
    }

    /// `scenario` with the parameter at `value`, or `None` when no model has it (a centre of pressure
    /// outside the feet's triangle, or a support that is not three feet).
    pub fn apply(self, scenario: &Scenario, value: f64) -> Option<Scenario> {
        match self {
            Parameter::FingerFriction => Some(with_friction(scenario, value)),
            Parameter::PressureCentre { axis } => {
                let (cof, p) = three_feet(scenario)?;
                let mut centre = cof;
                centre[axis.min(1)] = value;
                let loads = three_feet_loads(&p, centre)?;
                let points: Vec<(Vec2, f64)> = p.iter().copied().zip(loads).collect();
                let support = grasplab_sim::friction::Support::points(scenario.object.shape(), &points).ok()?;
                let object = grasplab_sim::grasp::Object::with_support(scenario.object.shape().clone(), support);
                Some(Scenario { object, ..scenario.clone() })
            }
        }
    }

    /// The values the parameter can take on `scenario`: any mu_c >= 0; for a centre of pressure the
    /// extent of the feet's triangle along the axis (at the other coordinate as given).
    pub fn admissible(self, scenario: &Scenario) -> Option<(f64, f64)> {
        match self {
            Parameter::FingerFriction => Some((0.0, f64::INFINITY)),
            Parameter::PressureCentre { axis } => {
                let (cof, p) = three_feet(scenario)?;
                // The triangle's chord through the given centre along the axis.
                let (a, o) = (axis.min(1), 1 - axis.min(1));
                let level = cof[o];
                let mut hits = Vec::new();
                for k in 0..3 {
                    let (u, v) = (p[k], p[(k + 1) % 3]);
                    let rise = v[o] - u[o];
                    if (u[o] - level) * (v[o] - level) <= 0.0 && rise != 0.0 {
                        let t = (level - u[o]) / rise;
                        hits.push(u[a] + t * (v[a] - u[a]));
                    }
                }
                let lo = hits.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = hits.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                (lo < hi).then_some((lo, hi))
            }
        }
    }
}

/// The centre of friction of `scenario`'s support and its three feet (object frame), or `None` for a
/// support that is not three feet.
fn three_feet(scenario: &Scenario) -> Option<(Vec2, [Vec2; 3])> {
    let support = scenario.object.support();
    let feet = support.feet();
    if feet.len() != 3 {
        return None;
    }
    let cof = support.centre_of_friction();
    Some((cof, std::array::from_fn(|k| cof + feet[k].0)))
}

/// The loads (summing to 1) of three feet `p` whose centre of pressure is `centre`: the barycentric
/// coordinates of `centre` in their triangle; `None` outside it or for collinear feet.
pub fn three_feet_loads(p: &[Vec2], centre: Vec2) -> Option<[f64; 3]> {
    let area = |a: Vec2, b: Vec2, c: Vec2| (b - a).perp(&(c - a));
    let whole = area(p[0], p[1], p[2]);
    if whole.abs() <= f64::EPSILON * (p[1] - p[0]).norm() * (p[2] - p[0]).norm() {
        return None;
    }
    let w = [area(centre, p[1], p[2]) / whole, area(p[0], centre, p[2]) / whole, area(p[0], p[1], centre) / whole];
    // A foot carrying (next to) nothing makes no point support: keep a sliver on it.
    w.iter().all(|&x| x > -1e-12).then(|| w.map(|x| x.max(1e-9)))
}

/// How to calibrate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// The parameter fitted (default: the fingertip friction).
    pub parameter: Parameter,
    /// Smallest value considered (default 0).
    pub min: f64,
    /// Largest value considered (default 1).
    pub max: f64,
    /// Grid points over `[min, max]` for the profile (default 41).
    pub grid: usize,
    /// Width to which the confidence set's edges are refined (default `(max − min) / 1000`).
    pub tolerance: f64,
    /// Confidence level (default 0.95).
    pub level: f64,
    /// Cross-validation folds (default 5; fewer when there are fewer trials).
    pub folds: usize,
    /// Seed of the folds' shuffle (default 1).
    pub seed: u64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            parameter: Parameter::FingerFriction,
            min: 0.0,
            max: 1.0,
            grid: 41,
            tolerance: 1e-3,
            level: 0.95,
            folds: 5,
            seed: 1,
        }
    }
}

/// A confidence set covering more than this fraction of the fitted range does not identify `mu_c`.
pub const UNIDENTIFIED_FRACTION: f64 = 0.5;
/// Most bisection steps per refined edge.
const MAX_BISECTIONS: usize = 30;

/// The profile at one value of `mu_c`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfilePoint {
    /// `mu_c`.
    pub value: f64,
    /// Trials the model predicts wrongly.
    pub mismatches: u64,
    /// Trials compared (the rest are excluded by the simulation).
    pub compared: u64,
    /// The label noise `k / n` that maximises the likelihood here (at most 1/2).
    pub label_noise: f64,
    /// The profile log-likelihood `L(mu)`.
    pub log_likelihood: f64,
    /// Whether this value is in the confidence set.
    pub in_confidence_set: bool,
}

/// What a calibration found.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The estimate of `mu_c`.
    pub estimate: f64,
    /// The smallest and largest `mu_c` of the confidence set.
    pub confidence: (f64, f64),
    /// The confidence set as disjoint intervals, increasing.
    pub confidence_set: Vec<(f64, f64)>,
    /// Its level.
    pub level: f64,
    /// The label noise at the estimate.
    pub label_noise: f64,
    /// Whether the trials identify `mu_c` (the confidence set covers at most
    /// [`UNIDENTIFIED_FRACTION`] of the range).
    pub identified: bool,
    /// The profile, increasing in `mu_c` (grid and refinement points).
    pub profile: Vec<ProfilePoint>,
    /// The model as given against the trials.
    pub before: Confusion,
    /// The model at the estimate against the trials.
    pub after: Confusion,
    /// Held-out accuracy of the model fitted on the other folds.
    pub cross_validated_accuracy: Option<f64>,
    /// Folds used.
    pub folds: usize,
    /// Poses observed both as a success and as a failure (at least one of each is a mismatch).
    pub contradictory: u64,
    /// Grasp simulations run.
    pub simulations: u64,
}

/// Why a calibration cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// The range or settings are unusable.
    #[error("{0}")]
    Settings(&'static str),
    /// No trial can be compared (none given, or the simulation excludes every one).
    #[error("no bench trial can be compared with the simulation")]
    NoTrials,
    /// Cancelled.
    #[error("cancelled")]
    Cancelled,
}

impl From<Cancelled> for CalibrationError {
    fn from(_: Cancelled) -> Self {
        CalibrationError::Cancelled
    }
}

/// `n h(k / n)`, the profile log-likelihood of `k` mismatches among `n` (label noise at most 1/2).
pub fn profile_log_likelihood(mismatches: u64, compared: u64) -> f64 {
    if compared == 0 {
        return 0.0;
    }
    let n = compared as f64;
    let p = (mismatches as f64 / n).min(0.5);
    let term = |x: f64| if x > 0.0 { x * x.ln() } else { 0.0 };
    n * (term(p) + term(1.0 - p))
}

/// The `level` quantile of the chi-squared distribution with one degree of freedom: the `x` with
/// `erf(sqrt(x / 2)) = level`, by bisection (to 1e-12).
pub fn chi_squared_1_quantile(level: f64) -> f64 {
    let (mut lo, mut hi) = (0.0_f64, 100.0_f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if libm::erf((mid / 2.0).sqrt()) < level {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-12 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// A group's scenario with fingertip friction `mu` on every finger.
pub fn with_friction(scenario: &Scenario, mu: f64) -> Scenario {
    Scenario { finger_friction: FingerFriction::uniform(mu), ..scenario.clone() }
}

/// The simulated verdict on every trial of every group (in order), with `scenario_of` choosing each
/// group's model (`None`: no model at that value, every trial excluded).
fn predict(
    groups: &[Group],
    scenario_of: impl Fn(&Scenario) -> Option<Scenario> + Sync,
    control: &Control<'_>,
) -> Result<Vec<Verdict>, Cancelled> {
    let mut out = Vec::new();
    for g in groups {
        if control.cancelled() {
            return Err(Cancelled);
        }
        let Some(s) = scenario_of(&g.scenario) else {
            out.extend(g.observations.iter().map(|_| Verdict::Excluded));
            continue;
        };
        // Only the outcome counts here: a wedge's proof would not change it.
        let params = Params::outcome_only();
        out.par_extend(g.observations.par_iter().map(|o| match simulate_at_with(&s, &params, o.pose).outcome {
            Outcome::Interference => Verdict::Excluded,
            outcome => Verdict::of(outcome == Outcome::Grasped),
        }));
    }
    Ok(out)
}

fn confusion(predicted: &[Verdict], observed: &[Verdict], take: impl Fn(usize) -> bool) -> Confusion {
    let mut c = Confusion::default();
    for (i, (p, o)) in predicted.iter().zip(observed).enumerate() {
        if take(i) {
            c.add(*p, *o);
        }
    }
    c
}

fn point(value: f64, c: &Confusion) -> ProfilePoint {
    let compared = c.true_positive + c.false_positive + c.true_negative + c.false_negative;
    let mismatches = c.false_positive + c.false_negative;
    ProfilePoint {
        value,
        mismatches,
        compared,
        label_noise: if compared == 0 { 0.0 } else { (mismatches as f64 / compared as f64).min(0.5) },
        log_likelihood: profile_log_likelihood(mismatches, compared),
        in_confidence_set: false,
    }
}

/// Calibrates the fingertip friction of `groups` from their trials.
pub fn calibrate(
    groups: &[Group],
    settings: &Settings,
    control: &Control<'_>,
) -> Result<Calibration, CalibrationError> {
    let s = settings;
    if !(s.min.is_finite() && s.max.is_finite() && s.max > s.min) {
        return Err(CalibrationError::Settings("the range must satisfy min < max"));
    }
    for g in groups {
        let Some((lo, hi)) = s.parameter.admissible(&g.scenario) else {
            return Err(CalibrationError::Settings("the parameter does not apply to this setup"));
        };
        if s.min < lo || s.max > hi {
            return Err(CalibrationError::Settings("the range leaves the values the parameter can take"));
        }
    }
    if s.grid < 3 || !(s.level > 0.0 && s.level < 1.0) || s.tolerance.is_nan() || s.tolerance <= 0.0 {
        return Err(CalibrationError::Settings("need at least 3 grid points, 0 < level < 1 and a tolerance > 0"));
    }
    let observed: Vec<Verdict> =
        groups.iter().flat_map(|g| g.observations.iter().map(|o| Verdict::of(o.success))).collect();
    let trials = observed.len();
    let contradictory = count_contradictory(groups);
    let mut simulations = 0u64;
    let total_steps = (s.grid + 2) as u64;
    let mut step = 0u64;
    let mut advance = |simulations: &mut u64| {
        *simulations += trials as u64;
        step += 1;
        (control.progress)(step.min(total_steps), total_steps);
    };

    // The grid profile, keeping every verdict for cross-validation.
    let values: Vec<f64> = (0..s.grid).map(|i| s.min + (s.max - s.min) * i as f64 / (s.grid - 1) as f64).collect();
    let mut verdicts: Vec<Vec<Verdict>> = Vec::with_capacity(s.grid);
    for &mu in &values {
        verdicts.push(predict(groups, |sc| s.parameter.apply(sc, mu), control)?);
        advance(&mut simulations);
    }
    let mut profile: Vec<ProfilePoint> =
        values.iter().zip(&verdicts).map(|(&mu, v)| point(mu, &confusion(v, &observed, |_| true))).collect();
    if profile.iter().all(|p| p.compared == 0) {
        return Err(CalibrationError::NoTrials);
    }
    let threshold = chi_squared_1_quantile(s.level) / 2.0;

    // Refine every edge of the confidence set and of the maximum-likelihood set by bisection.
    let evaluate = |mu: f64, simulations: &mut u64| -> Result<ProfilePoint, Cancelled> {
        let v = predict(groups, |sc| s.parameter.apply(sc, mu), control)?;
        *simulations += trials as u64;
        Ok(point(mu, &confusion(&v, &observed, |_| true)))
    };
    let best_grid = profile.iter().map(|p| p.log_likelihood).fold(f64::NEG_INFINITY, f64::max);
    let inside = |p: &ProfilePoint, l_max: f64| l_max - p.log_likelihood <= threshold;
    let optimal = |p: &ProfilePoint, l_max: f64| l_max - p.log_likelihood <= 1e-9 * l_max.abs().max(1.0);
    let tests: [&Membership<'_>; 2] = [&inside, &optimal];
    for test in tests {
        let mut i = 0;
        while i + 1 < profile.len() {
            let (a, b) = (profile[i], profile[i + 1]);
            if test(&a, best_grid) != test(&b, best_grid) && b.value - a.value > s.tolerance {
                let (mut lo, mut hi) = (a, b);
                let mut added = Vec::new();
                for _ in 0..MAX_BISECTIONS {
                    if hi.value - lo.value <= s.tolerance {
                        break;
                    }
                    let mid = evaluate(0.5 * (lo.value + hi.value), &mut simulations)?;
                    added.push(mid);
                    if test(&mid, best_grid) == test(&lo, best_grid) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                profile.extend(added);
                profile.sort_by(|x, y| x.value.total_cmp(&y.value));
                // Skip past the refined edge.
                i = profile.iter().position(|p| p.value >= hi.value).unwrap_or(profile.len());
                continue;
            }
            i += 1;
        }
    }
    (control.progress)(step + 1, total_steps);
    // Refinement can find a better value than the grid's best: the sets are relative to the best seen.
    let l_max = profile.iter().map(|p| p.log_likelihood).fold(f64::NEG_INFINITY, f64::max);
    for p in &mut profile {
        p.in_confidence_set = inside(p, l_max);
    }
    let confidence_set = intervals(&profile, |p| p.in_confidence_set);
    let optimum_set = intervals(&profile, |p| optimal(p, l_max));
    // The maximum-likelihood interval holding the best point; its midpoint is the estimate.
    let best = profile.iter().copied().max_by(|a, b| a.log_likelihood.total_cmp(&b.log_likelihood)).expect("a profile");
    let (a, b) = optimum_set
        .iter()
        .copied()
        .find(|(a, b)| *a <= best.value && best.value <= *b)
        .unwrap_or((best.value, best.value));
    let estimate = 0.5 * (a + b);
    let confidence =
        (confidence_set.first().map_or(estimate, |c| c.0), confidence_set.last().map_or(estimate, |c| c.1));

    // Agreement before (the model as given) and after (at the estimate).
    let before_verdicts = predict(groups, |sc| Some(sc.clone()), control)?;
    let after_verdicts = predict(groups, |sc| s.parameter.apply(sc, estimate), control)?;
    simulations += 2 * trials as u64;
    let before = confusion(&before_verdicts, &observed, |_| true);
    let after = confusion(&after_verdicts, &observed, |_| true);
    let label_noise = point(estimate, &after).label_noise;

    let (cross_validated_accuracy, folds) = cross_validate(&verdicts, &observed, s);
    let covered: f64 = confidence_set.iter().map(|(a, b)| b - a).sum();
    Ok(Calibration {
        estimate,
        confidence,
        confidence_set,
        level: s.level,
        label_noise,
        identified: covered <= UNIDENTIFIED_FRACTION * (s.max - s.min),
        profile,
        before,
        after,
        cross_validated_accuracy,
        folds,
        contradictory,
        simulations,
    })
}

/// Maximal runs of consecutive profile points satisfying `member`, each reaching halfway to the
/// neighbouring points outside it (the set's true edge lies between them, refined to the tolerance):
/// a run of one point is then an interval too.
fn intervals(profile: &[ProfilePoint], member: impl Fn(&ProfilePoint) -> bool) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut start: Option<usize> = None;
    let edge = |i: usize, j: usize| 0.5 * (profile[i].value + profile[j].value);
    for (i, p) in profile.iter().enumerate() {
        match (member(p), start) {
            (true, None) => start = Some(i),
            (false, Some(a)) => {
                let lo = if a > 0 { edge(a - 1, a) } else { profile[a].value };
                out.push((lo, edge(i - 1, i)));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(a) = start {
        let lo = if a > 0 { edge(a - 1, a) } else { profile[a].value };
        out.push((lo, profile[profile.len() - 1].value));
    }
    out
}

/// K-fold cross-validation on the grid verdicts: each fold's trials are predicted at the grid value
/// fitted to the others (the middle of its maximum-likelihood run). `None` with fewer than two folds.
fn cross_validate(verdicts: &[Vec<Verdict>], observed: &[Verdict], s: &Settings) -> (Option<f64>, usize) {
    let n = observed.len();
    let folds = s.folds.min(n);
    if folds < 2 {
        return (None, folds);
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(s.seed));
    let mut fold_of = vec![0usize; n];
    for (rank, &i) in order.iter().enumerate() {
        fold_of[i] = rank % folds;
    }
    let (mut right, mut compared) = (0u64, 0u64);
    for f in 0..folds {
        let likelihoods: Vec<f64> = verdicts
            .iter()
            .map(|v| {
                let p = point(0.0, &confusion(v, observed, |i| fold_of[i] != f));
                p.log_likelihood
            })
            .collect();
        let best = likelihoods.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let argmax: Vec<usize> =
            (0..likelihoods.len()).filter(|&j| likelihoods[j] >= best - 1e-9 * best.abs().max(1.0)).collect();
        let chosen = argmax[argmax.len() / 2];
        let held = confusion(&verdicts[chosen], observed, |i| fold_of[i] == f);
        right += held.true_positive + held.true_negative;
        compared += held.true_positive + held.true_negative + held.false_positive + held.false_negative;
    }
    ((compared > 0).then(|| right as f64 / compared as f64), folds)
}

/// Poses (within one group, equal to the last bit) observed both ways.
fn count_contradictory(groups: &[Group]) -> u64 {
    let mut count = 0;
    for g in groups {
        let mut seen: std::collections::HashMap<[u64; 3], (bool, bool)> = std::collections::HashMap::new();
        for o in &g.observations {
            let key = [o.pose.x.to_bits(), o.pose.y.to_bits(), o.pose.theta.to_bits()];
            let e = seen.entry(key).or_default();
            if o.success {
                e.0 = true;
            } else {
                e.1 = true;
            }
        }
        count += seen.values().filter(|(s, f)| *s && *f).count() as u64;
    }
    count
}
