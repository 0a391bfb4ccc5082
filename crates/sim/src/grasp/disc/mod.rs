//! The specialised path of a uniformly loaded disc pushed by frictionless fingers.
//!
//! Every contact normal of such a disc passes through its centre, and the dissipation is even in the
//! angular velocity, so the disc only translates (section III-B): each pushing problem is the
//! minimum-norm velocity `argmin |v|` subject to `n_i · v >= b_i`, a point of a polygon in the plane
//! that the pushing solver finds among active sets of one or two contacts (three unit normals in the
//! plane are never independent). No friction integral, no Newton iteration, no heap allocation.
//!
//! The path takes the same steps as the general integrator of [`super::integrator`] and
//! [`super::events`] — the same Dormand–Prince steps and error control, the same travel cap, onset
//! samples, Illinois location and secant refinement, the same free-flight advancement on the fingers'
//! analytic paths, the same projection and the same solver warm start — with every quantity computed
//! by the same operations in the same order, so that its results are those of the general path to
//! rounding (bit for bit on the paper's examples), steps and evaluations included. What it drops is
//! only generality: polygons, rotation, fingertip friction, point supports and observers, each of
//! which sends a run to the general path ([`applies`]). Should a contact normal ever miss the centre
//! by more than the pushing solver's rotation-free tolerance (a disc far from the origin, where the
//! rounding of its contact point grows), the run is left to the general path too.
//!
//! The contacts and the velocity solve are in `solve`; the steps, events and projection here.
//!
//! # Why the same steps
//!
//! The general path's result is its error-controlled trajectory, accurate to the local tolerance
//! (`dt × LOCAL_ERROR_RATE`, 1e-9 m at dt = 1e-3 s) and no better. Any other step sequence (a closed
//! form for the two-contact phases, where the centre is the intersection of two circles about the
//! fingers, or integration in the hand's turning frame) would land within that tolerance of it but
//! not within the 1e-12 m this path promises. So the saving is in the cost of each step: a single
//! contact's velocity in closed form, one hand phase per instant shared by every finger, the phases of
//! a step's stages (and of its onset samples) computed together, no phase at all for a hand that does
//! not turn, no candidate active set solved twice, the step-start gaps of the travel cap reused by
//! the onset checks, the contacts of a step's last evaluation reused by the census and the projection
//! at its end, and no onset samples for a finger whose gaps at the step's two ends, with the
//! step's bounds on speed and curvature, leave no room for a sample to penetrate.

use super::*;
use crate::contact::{free_flight_curvature, free_flight_disc};
use nalgebra::Vector2;

mod phase;
mod solve;

use phase::Phase;

/// The disc's centre (the integrated state; its orientation never changes).
type Centre = Vector2<f64>;

/// An instant of a step for onset checks: its time, the disc's centre and the hand's phase.
type CentreInstant = (f64, Centre, Phase);

/// Whether a scenario takes the disc path: a disc under uniform pressure with frictionless fingertips.
pub(super) fn applies(s: &Scenario) -> bool {
    matches!(s.object.shape, Shape::Disc { .. })
        && matches!(s.object.support, Support::Disc(_))
        && s.finger_friction.is_frictionless()
}

/// Runs the scenario from `initial_pose` on the disc path, or `None` when it meets a case it does not
/// reproduce (a contact normal that is not rotation-free to the solver), for the general path to run.
pub(super) fn run(s: &Scenario, params: &Params, initial_pose: Pose) -> Option<SimResult> {
    let Shape::Disc { radius } = s.object.shape else { return None };
    DiscRun::new(s, params, radius).run_from(initial_pose).ok()
}

/// A contact normal missed the disc's centre: the run belongs to the general path.
struct NotRotationFree;

/// The multipliers of a pushing solution's active contacts, `(position in the contact list, value)`;
/// a contact listed twice has the value 0 the second time.
type Multipliers = [(usize, f64); 2];

/// One contact of a finger in the contact set.
#[derive(Clone, Copy, Default)]
struct DiscContact {
    finger: usize,
    normal: Vec2,
    gap: f64,
    /// The finger's normal velocity `n · v_F` (m/s).
    b: f64,
}

struct DiscRun<'a> {
    s: &'a Scenario,
    params: &'a Params,
    motion: &'a Motion,
    radius: f64,
    finger_radius: f64,
    fingers: usize,
    tol: f64,
    reach: f64,
    t_end: f64,
    /// The object radius, the general path's characteristic length.
    length: f64,
    speed_bound: f64,
    /// Whether the hand does not turn (a chuck at theta_dot = 0, or a linear hand).
    still: bool,
    /// The gaps `travel_cap` computed at the step's start, of the fingers outside the contact set, and
    /// the bits of that start's time and centre, and that contact set.
    start_gaps: [f64; MAX_FINGERS],
    start_gaps_at: (u64, u64, u64, u32),
    contacts: [DiscContact; MAX_FINGERS],
    count: usize,
    mode: u32,
    pushing_fingers: u32,
    /// The pushing solver's warm active set (bits are positions in the contact list).
    warm_mask: u32,
    evaluations: u64,
    steps: u64,
    /// The hand's phase, memoised as in the general integrator.
    phase: PhaseMemo,
    /// The phase at the end of the last Dormand–Prince step tried, where its last evaluation collected
    /// the contacts.
    end_phase: Phase,
}

impl<'a> DiscRun<'a> {
    fn new(s: &'a Scenario, params: &'a Params, radius: f64) -> Self {
        let tol = s.dt * LOCAL_ERROR_RATE;
        DiscRun {
            s,
            params,
            motion: &s.motion,
            radius,
            finger_radius: s.finger_radius,
            fingers: s.motion.finger_count(),
            tol,
            reach: CONTACT_REACH_FACTOR * tol,
            t_end: s.motion.end_time(),
            // The general path's `radius + |centre of friction − centroid|`, both zero for a disc.
            length: radius + (Vec2::zeros() - Vec2::zeros()).norm(),
            speed_bound: s.motion.speed_bound(),
            still: s.motion.angular_rate() == 0.0,
            start_gaps: [0.0; MAX_FINGERS],
            // NaN bits no time has: nothing kept yet.
            start_gaps_at: (f64::NAN.to_bits(), 0, 0, 0),
            contacts: [DiscContact::default(); MAX_FINGERS],
            count: 0,
            mode: 0,
            pushing_fingers: 0,
            warm_mask: 0,
            evaluations: 0,
            steps: 0,
            phase: PhaseMemo::default(),
            end_phase: (0.0, 1.0),
        }
    }

    #[inline]
    fn finger(&self, j: usize, t: f64) -> (Vec2, Vec2) {
        self.motion.finger_at_phase(j, t, self.phase_at(t))
    }

    /// The gap of a finger centred at `p` to the disc centred at `c` (as `finger_gap` computes it).
    #[inline]
    fn gap_between(&self, c: &Centre, p: Vec2) -> f64 {
        (c - p).norm() - self.radius - self.finger_radius
    }

    fn gap(&self, j: usize, c: &Centre, t: f64) -> f64 {
        let p = self.finger(j, t).0;
        self.gap_between(c, p)
    }

    /// The gap of finger `j` at `t`, of phase `phase`, to the disc centred at `c`.
    #[inline]
    fn gap_at_phase(&self, j: usize, c: &Centre, t: f64, phase: Phase) -> f64 {
        self.gap_between(c, self.motion.finger_at_phase(j, t, phase).0)
    }

    fn mode_at(&self, c: &Centre, t: f64) -> u32 {
        // One look-up of the phase for every finger (`gap` would make one per finger).
        self.mode_keeping(c, t, self.phase_at(t), 0)
    }

    /// [`Self::mode_at`] at `t` of phase `phase`, taking the gaps of the fingers of `kept` from the
    /// contacts, which the caller knows were collected there for a contact set holding `kept`.
    fn mode_keeping(&self, c: &Centre, t: f64, phase: Phase, kept: u32) -> u32 {
        (0..self.fingers).fold(0, |m, j| {
            let gap = if kept & (1 << j) != 0 {
                // The contacts are in increasing finger order: this one follows those of lower fingers.
                self.contacts[(kept & ((1 << j) - 1)).count_ones() as usize].gap
            } else {
                self.gap_at_phase(j, c, t, phase)
            };
            if gap <= self.reach { m | (1 << j) } else { m }
        })
    }

    fn run_from(mut self, initial_pose: Pose) -> Result<SimResult, NotRotationFree> {
        let theta = initial_pose.theta;
        let start = initial_pose.transform_point(Vec2::zeros());
        let mut y = Centre::new(start.x, start.y);
        let n = self.fingers;
        if (0..n).any(|j| self.gap(j, &y, 0.0) < -INTERFERENCE_TOLERANCE) {
            return Ok(self.result(Outcome::Interference, 0.0, &y, theta));
        }
        self.mode = self.mode_at(&y, 0.0);
        let mut t = 0.0;
        let min_step = MIN_STEP_FRACTION * self.t_end.max(self.s.dt);
        let mut h = self.s.dt;
        let mut k1: Option<Centre> = None;
        let end = loop {
            if t >= self.t_end {
                break End::Finished;
            }
            if self.steps >= self.params.max_steps {
                break End::Timeout;
            }
            if self.mode == 0 {
                match self.next_contact_static(&y, t) {
                    FreeFlight::Clear => {
                        t = self.t_end;
                        break End::Finished;
                    }
                    FreeFlight::Paused(tc) => {
                        t = tc;
                        self.steps += 1;
                    }
                    FreeFlight::Touch(tc, j) => {
                        t = tc;
                        self.mode = self.mode_at(&y, t) | (1 << j);
                        k1 = None;
                        self.steps += 1;
                    }
                }
                continue;
            }
            self.anchor_phase(t);
            let f1 = match k1 {
                Some(k) => k,
                None => match self.velocity(&y, t, self.phase_at(t))? {
                    Ok(q) => q,
                    Err(Squeezed) => break End::Blocked,
                },
            };
            let cap = self.travel_cap(&y, t, &f1);
            let mut h_try = h.min(cap).min(self.t_end - t);
            let mut event: Option<usize> = None;
            let mut located = 0u32;
            let mut refinements = 0;
            let mut rejected = false;
            let step = loop {
                if h_try < min_step {
                    break None;
                }
                match self.dp5(&y, t, h_try, f1)? {
                    Err(Squeezed) => h_try *= 0.25,
                    Ok((y5, err, f7)) => {
                        if err > 1.0 {
                            rejected = true;
                            h_try *= (0.9 * err.powf(-0.2)).max(0.1);
                            continue;
                        }
                        if let Some((tau, j)) = self.onset_within(&y, &f1, &y5, &f7, t, h_try, located) {
                            h_try = tau;
                            event = Some(j);
                            located |= 1 << j;
                            refinements = 0;
                            continue;
                        }
                        if let Some(j) = event.filter(|j| self.mode & (1 << j) == 0) {
                            let g_end = self.gap(j, &y5, t + h_try);
                            if g_end.abs() > self.tol && refinements < MAX_ONSET_REFINEMENTS {
                                let g_start = self.gap(j, &y, t);
                                let next = h_try * g_start / (g_start - g_end);
                                if next.is_finite() && next > 0.0 && next < h_try * 1.5 {
                                    h_try = next;
                                    refinements += 1;
                                    continue;
                                }
                            }
                        }
                        let growth = if rejected { 1.0 } else { MAX_GROWTH };
                        h = h_try * if err > 0.0 { (0.9 * err.powf(-0.2)).clamp(0.2, growth) } else { growth };
                        break Some((y5, f7));
                    }
                }
            };
            let Some((y5, f7)) = step else {
                break End::Blocked;
            };
            let step_end = t + h_try;
            t = if (self.t_end - step_end).abs() <= min_step { self.t_end } else { step_end };
            y = y5;
            self.steps += 1;
            // The step's last evaluation collected the contact set's contacts at its end, where the
            // census and the projection below look, unless the end was moved to the motion's or its
            // phase is now another (the anchor moved since): then they are collected again.
            let phase = self.phase_at(t);
            let same_phase =
                (phase.0.to_bits(), phase.1.to_bits()) == (self.end_phase.0.to_bits(), self.end_phase.1.to_bits());
            let kept = if t.to_bits() == step_end.to_bits() && same_phase { self.mode } else { 0 };
            let event_mask = event.map_or(0, |j| 1 << j);
            let touching = self.mode_keeping(&y, t, phase, kept);
            let within = self.mode | touching | event_mask;
            let projected = self.project(&mut y, t, within, event, kept == within)?;
            // A projection that did not move the centre leaves the fingers touching as they were.
            let mode = if projected { self.mode_at(&y, t) } else { touching } | event_mask;
            k1 = if projected || mode != self.mode { None } else { Some(f7) };
            self.mode = mode;
        };
        let outcome = self.classify(&y, t, end, theta);
        Ok(self.result(outcome, t.min(self.t_end), &y, theta))
    }

    fn result(&self, outcome: Outcome, time: f64, y: &Centre, theta: f64) -> SimResult {
        SimResult {
            outcome,
            time,
            final_pose: Pose::new(y.x, y.y, theta),
            steps: self.steps,
            evaluations: self.evaluations,
            ambiguous: 0,
            wedged: false,
            // Uniform support has no feet to pivot on, so no singular instant to cross.
            singular_crossings: 0,
            unproved_wedge: false,
        }
    }

    fn classify(&self, y: &Centre, t: f64, end: End, theta: f64) -> Outcome {
        if end == End::Timeout {
            return Outcome::Timeout;
        }
        let pose = Pose::new(y.x, y.y, theta);
        let tol = self.s.tolerance;
        let position_ok = (pose.translation() - self.s.goal.translation()).norm() <= tol.position;
        let held = (0..self.fingers).all(|j| self.gap(j, y, t.min(self.t_end)) <= tol.position);
        if position_ok && held {
            Outcome::Grasped
        } else if end == End::Blocked {
            Outcome::Jammed
        } else {
            Outcome::Escaped
        }
    }

    /// The general integrator's `dp5` on the disc's centre (its orientation rate is zero).
    #[allow(clippy::type_complexity)]
    fn dp5(
        &mut self,
        y: &Centre,
        t: f64,
        h: f64,
        k1: Centre,
    ) -> Result<Result<(Centre, f64, Centre), Squeezed>, NotRotationFree> {
        const C2: f64 = 1.0 / 5.0;
        const C3: f64 = 3.0 / 10.0;
        const C4: f64 = 4.0 / 5.0;
        const C5: f64 = 8.0 / 9.0;
        const A21: f64 = 1.0 / 5.0;
        const A31: f64 = 3.0 / 40.0;
        const A32: f64 = 9.0 / 40.0;
        const A41: f64 = 44.0 / 45.0;
        const A42: f64 = -56.0 / 15.0;
        const A43: f64 = 32.0 / 9.0;
        const A51: f64 = 19372.0 / 6561.0;
        const A52: f64 = -25360.0 / 2187.0;
        const A53: f64 = 64448.0 / 6561.0;
        const A54: f64 = -212.0 / 729.0;
        const A61: f64 = 9017.0 / 3168.0;
        const A62: f64 = -355.0 / 33.0;
        const A63: f64 = 46732.0 / 5247.0;
        const A64: f64 = 49.0 / 176.0;
        const A65: f64 = -5103.0 / 18656.0;
        const B1: f64 = 35.0 / 384.0;
        const B3: f64 = 500.0 / 1113.0;
        const B4: f64 = 125.0 / 192.0;
        const B5: f64 = -2187.0 / 6784.0;
        const B6: f64 = 11.0 / 84.0;
        const E1: f64 = 71.0 / 57600.0;
        const E3: f64 = -71.0 / 16695.0;
        const E4: f64 = 71.0 / 1920.0;
        const E5: f64 = -17253.0 / 339200.0;
        const E6: f64 = 22.0 / 525.0;
        const E7: f64 = -1.0 / 40.0;
        // The stages' instants, and their phases together when none moves the anchor (else each is
        // taken at its evaluation, as the general integrator does).
        let ts = [t + C2 * h, t + C3 * h, t + C4 * h, t + C5 * h, t + h];
        let phases = self.phases(&ts);
        macro_rules! eval {
            ($y:expr, $i:expr) => {{
                let phase = match &phases {
                    Some(p) => p[$i],
                    None => self.phase_at(ts[$i]),
                };
                match self.velocity(&$y, ts[$i], phase)? {
                    Ok(q) => q,
                    Err(e) => return Ok(Err(e)),
                }
            }};
        }
        let k2 = eval!(y + k1 * (h * A21), 0);
        let k3 = eval!(y + (k1 * A31 + k2 * A32) * h, 1);
        let k4 = eval!(y + (k1 * A41 + k2 * A42 + k3 * A43) * h, 2);
        let k5 = eval!(y + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h, 3);
        let k6 = eval!(y + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h, 4);
        let y5 = y + (k1 * B1 + k3 * B3 + k4 * B4 + k5 * B5 + k6 * B6) * h;
        // The last evaluation, at the step's end: its phase is kept with the contacts it collects.
        let end_phase = match &phases {
            Some(p) => p[4],
            None => self.phase_at(ts[4]),
        };
        self.end_phase = end_phase;
        let k7 = match self.velocity(&y5, ts[4], end_phase)? {
            Ok(q) => q,
            Err(e) => return Ok(Err(e)),
        };
        let e = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
        let err = e.x.abs().max(e.y.abs()).max(0.0 * self.length) / self.tol;
        Ok(Ok((y5, err, k7)))
    }

    /// The general integrator's `travel_cap`. It keeps the gaps it computes, at the step's start on
    /// the anchor's phase, for the step's onset checks.
    fn travel_cap(&mut self, y: &Centre, t: f64, q: &Centre) -> f64 {
        let relative_speed = self.speed_bound + q.norm() + 0.0 * self.length;
        let allowance = ONSET_SAMPLES as f64 * TRAVEL_FRACTION * self.finger_radius.min(self.length);
        let phase = self.phase_at(t);
        let mut cap = f64::INFINITY;
        for j in 0..self.fingers {
            if self.mode & (1 << j) == 0 {
                let gap = self.gap_at_phase(j, y, t, phase);
                self.start_gaps[j] = gap;
                cap = cap.min((gap.max(0.0) + allowance) / relative_speed);
            }
        }
        self.start_gaps_at = (t.to_bits(), y.x.to_bits(), y.y.to_bits(), self.mode);
        cap
    }

    /// Finger `j`'s gap (outside the contact set) to the disc centred at `y` at the step's start `t`,
    /// as the onset checks take it (at the phase `phase_at(t)`): the one `travel_cap` kept, while the
    /// anchor is still at `t` (where `phase_at(t)` is the anchor's own phase).
    fn start_gap(&self, j: usize, y: &Centre, t: f64) -> f64 {
        let t_bits = t.to_bits();
        let kept = self.start_gaps_at == (t_bits, y.x.to_bits(), y.y.to_bits(), self.mode);
        if kept && (self.still || self.phase.anchor().0 == t_bits) { self.start_gaps[j] } else { self.gap(j, y, t) }
    }

    /// The general path's `onset_within` for a convex object: fingers outside the contact set only.
    #[allow(clippy::too_many_arguments)]
    fn onset_within(
        &self,
        y0: &Centre,
        f0: &Centre,
        y1: &Centre,
        f1: &Centre,
        t: f64,
        h: f64,
        skip: u32,
    ) -> Option<(f64, usize)> {
        let penetration = self.reach;
        let mut earliest: Option<(f64, usize)> = None;
        let (f0_norm, f1_norm) = (f0.norm(), f1.norm());
        let reach_speed = self.speed_bound + f0_norm.max(f1_norm) + 0.0 * self.length;
        let mut samples: Option<[CentreInstant; ONSET_SAMPLES]> = None;
        let at = |tau: f64, y: &Centre| (t + tau, *y, self.phase_at(t + tau));
        for j in 0..self.fingers {
            if skip & (1 << j) != 0 || self.mode & (1 << j) != 0 {
                continue;
            }
            let gap = |(tt, c, phase): &CentreInstant| {
                let p = self.motion.finger_at_phase(j, *tt, *phase).0;
                self.gap_between(c, p)
            };
            // `t + 0.0` is `t` (t >= 0 is never -0).
            let g0 = self.start_gap(j, y0, t);
            if g0 > reach_speed * h {
                continue;
            }
            // No sample can be deeper than `penetration` when the gaps at the step's two ends leave no
            // room for it (then the samples below would find none, so they are not formed). The gap
            // `g = |w| − R` of `w = y − p` (the Hermite centre less the finger, both smooth on the
            // step: the hand's paths have no kink before its end) has `|g'| <= |w'|` and
            // `g'' <= |w''| + |w'|² / |w|`. The Hermite basis bounds `|y'|` by 1.5 |Δy| / h + |f0| +
            // |f1| and `|y''|` by 6 |Δy| / h² + 4 (|f0| + |f1|) / h on [0, 1]; the motion bounds the
            // finger's. So `g` stays above the chord of its two ends less `G h² / 8`, and above their
            // Lipschitz cones, whichever is higher. The last sample's gap is `g1`, at the phase the
            // step has already taken (unless it would move the anchor, which the samples must do
            // first); the margin is far above the gaps' rounding (about 1e-17 m near the origin).
            if let Some(phase) = self.phase_near(t + h) {
                let g1 = gap(&(t + h, *y1, phase));
                let (dy, f_sum) = ((y1 - y0).norm(), f0_norm + f1_norm);
                let speed = self.speed_bound + 1.5 * dy / h + f_sum;
                let cone_floor = 0.5 * (g0 + g1 - speed * h);
                let contact = self.radius + self.finger_radius;
                let closest = contact + cone_floor;
                let chord_floor = if closest > 0.0 {
                    let curvature = self.motion.acceleration_bound_after(t)
                        + 6.0 * dy / (h * h)
                        + 4.0 * f_sum / h
                        + speed * speed / closest;
                    g0.min(g1) - curvature * h * h / 8.0
                } else {
                    f64::NEG_INFINITY
                };
                let margin = 1e-9 * (g0.abs() + g1.abs() + speed * h);
                if cone_floor.max(chord_floor) > -penetration + margin {
                    continue;
                }
            }
            let samples = samples.get_or_insert_with(|| {
                // The samples' offsets, and their phases together when none moves the anchor. (Plain
                // loops: the compiler keeps the closure of `array::from_fn` out of line.)
                let mut taus = [h; ONSET_SAMPLES];
                for (i, tau) in taus[..ONSET_SAMPLES - 1].iter_mut().enumerate() {
                    *tau = h * ((i + 1) as f64 / ONSET_SAMPLES as f64);
                }
                let phases = self.phases(&taus.map(|tau| t + tau));
                let mut samples = [(0.0, *y1, (0.0, 1.0)); ONSET_SAMPLES];
                for (i, sample) in samples.iter_mut().enumerate() {
                    let k = i + 1;
                    let s = k as f64 / ONSET_SAMPLES as f64;
                    let y = if k == ONSET_SAMPLES { *y1 } else { hermite(y0, f0, y1, f1, h, s) };
                    *sample = match &phases {
                        Some(p) => (t + taus[i], y, p[i]),
                        None => at(taus[i], &y),
                    };
                }
                samples
            });
            let Some(k) = samples.iter().position(|s| gap(s) < -penetration) else {
                continue;
            };
            let (hi, g_hi) = (h * (k + 1) as f64 / ONSET_SAMPLES as f64, gap(&samples[k]));
            let gap_at = |tau: f64| gap(&at(tau, &hermite(y0, f0, y1, f1, h, tau / h)));
            let tau = super::events::illinois(gap_at, 0.0, g0, hi, g_hi, self.tol, h * 1e-12);
            if earliest.is_none_or(|(e, _)| tau < e) {
                earliest = Some((tau, j));
            }
        }
        earliest
    }

    /// The general path's `next_contact_static`: conservative advancement of the fingers to the disc
    /// at rest.
    fn next_contact_static(&self, y: &Centre, t0: f64) -> FreeFlight {
        let mut t = t0;
        for _ in 0..MAX_FREE_ITERATIONS {
            let (speed, accel) = (self.motion.speed_bound_after(t), self.motion.acceleration_bound_after(t));
            // `free_flight` on the disc, with the fingers' common curvature bound formed once.
            let a = free_flight_curvature(&self.s.object.shape, speed, accel, self.finger_radius);
            let mut step = f64::INFINITY;
            let phase = self.phase_at(t);
            for j in 0..self.fingers {
                let (p, v) = self.motion.finger_at_phase(j, t, phase);
                let (gap, safe) = free_flight_disc(*y, self.radius, p, v, self.finger_radius, a);
                if gap <= self.reach {
                    return FreeFlight::Touch(t, j);
                }
                step = step.min(safe);
            }
            if t >= self.t_end {
                return FreeFlight::Clear;
            }
            t = (t + step).min(self.t_end);
        }
        FreeFlight::Paused(t)
    }

    /// The general integrator's `project` for rotation-free rows; `collected` says the contacts are
    /// already those of `mode` at `y` and `t`.
    fn project(
        &mut self,
        y: &mut Centre,
        t: f64,
        mode: u32,
        event: Option<usize>,
        collected: bool,
    ) -> Result<bool, NotRotationFree> {
        if !collected {
            self.collect(y, t, self.phase_at(t), mode)?;
        }
        let mut rows: [(Vector3<f64>, f64); 3] = [(Vector3::zeros(), 0.0); 3];
        let mut k = 0;
        let mut worst: f64 = 0.0;
        for c in &self.contacts[..self.count] {
            let pushing = self.pushing_fingers & (1 << c.finger) != 0;
            if c.gap < 0.0 || pushing || Some(c.finger) == event {
                let row = Vector3::new(c.normal.x, c.normal.y, 0.0 / self.length);
                if k < 3 && rows[..k].iter().all(|(r, _)| r.normalize().dot(&row.normalize()).abs() < 1.0 - 1e-9) {
                    rows[k] = (row, -c.gap);
                    k += 1;
                    worst = worst.max(c.gap.abs());
                }
            }
        }
        if k == 0 || worst <= self.tol {
            return Ok(false);
        }
        let mut g = Matrix3::identity();
        for a in 0..k {
            for b in 0..k {
                g[(a, b)] = rows[a].0.dot(&rows[b].0);
            }
        }
        let Some(inv) = g.fixed_view::<3, 3>(0, 0).into_owned().try_inverse() else { return Ok(false) };
        let rhs = Vector3::from_fn(|i, _| if i < k { rows[i].1 } else { 0.0 });
        let lambda = inv * rhs;
        let mut delta = Vector3::zeros();
        for (i, (row, _)) in rows[..k].iter().enumerate() {
            delta += row * lambda[i];
        }
        y.x += delta.x;
        y.y += delta.y;
        Ok(true)
    }
}

/// The general path's Hermite interpolation on the disc's centre.
#[inline]
fn hermite(y0: &Centre, f0: &Centre, y1: &Centre, f1: &Centre, h: f64, s: f64) -> Centre {
    let s2 = s * s;
    let s3 = s2 * s;
    y0 * (2.0 * s3 - 3.0 * s2 + 1.0)
        + f0 * (h * (s3 - 2.0 * s2 + s))
        + y1 * (-2.0 * s3 + 3.0 * s2)
        + f1 * (h * (s3 - s2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::Chuck;

    #[test]
    fn fig4_runs_on_the_disc_path_itself_and_does_not_fall_back() {
        let chuck = Chuck::new(3, 0.03, -1.875e-3, std::f64::consts::FRAC_PI_4, 0.015).unwrap();
        let object = Object::new(Shape::disc(0.01).unwrap());
        let s = Scenario::new(object, 0.005, Motion::Chuck(chuck), Pose::new(0.009, 0.01, 0.0)).unwrap();
        assert!(applies(&s));
        let fast = run(&s, &Params::default(), s.initial_pose).expect("the disc path runs Fig. 4");
        let general = Integrator::new(&s, &Params::general()).run_from(s.initial_pose, &mut NoObserver);
        assert_eq!(fast, general);
    }
}
