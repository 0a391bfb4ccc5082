//! Contact events: the next contact of a free phase (conservative advancement on the analytic finger
//! paths); a contact's onset inside an integration step (gaps sampled on the step's dense output,
//! the crossing located by the Illinois method); and, as its own mechanism, the onset of a finger
//! already in contact on another polygon edge (the root of its distance to the edges it did not
//! touch).

use super::*;
use crate::illinois::Bracket;

impl Integrator<'_> {
    /// The earliest time within the step at which a finger outside the contact set reaches the object,
    /// as `(tau, finger)` with `tau` measured from the step's start (the root of its gap).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn onset_within(
        &self,
        y0: &State,
        f0: &Twist,
        y1: &State,
        f1: &Twist,
        t: f64,
        h: f64,
        skip: u32,
    ) -> Option<(f64, usize)> {
        let shape = &self.s.object.shape;
        let r_f = self.s.finger_radius;
        let out_of_contact = (0..self.fingers()).filter(|j| self.mode & (1 << j) == 0);
        self.first_crossing(out_of_contact, skip, (y0, f0, y1, f1), t, h, None, |j, (tt, pose, phase)| {
            finger_gap(shape, pose, self.s.motion.finger_at_phase(j, *tt, *phase).0, r_f)
        })
    }

    /// The earliest time within the step at which a finger in the contact set reaches a polygon edge
    /// it did not touch at the step's start, as `(tau, finger)`: a finger sliding along one edge into a
    /// notch's corner meets the next edge, or the turning object swings an adjacent edge onto it. Its
    /// own contact keeps its gap at zero, so the event is the root of the finger's signed distance to
    /// the *other* edges (`gap_to_other_edges`), bracketed on the step's samples and located by the
    /// Illinois method like an onset from free flight; the stepper then corrects it on the integrated
    /// state ([`Integrator::edge_gap`]). A disc has one feature: never for a disc.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn edge_onset_within(
        &self,
        y0: &State,
        f0: &Twist,
        y1: &State,
        f1: &Twist,
        t: f64,
        h: f64,
        skip: u32,
    ) -> Option<(f64, usize)> {
        if !self.polygon() {
            return None;
        }
        let in_contact = (0..self.fingers()).filter(|j| self.mode & (1 << j) != 0);
        let shape = &self.s.object.shape;
        let r_f = self.s.finger_radius;
        // Each finger's touched edges and its gap to the others at the step's start, together.
        let mut touched = [EdgeSet::default(); MAX_FINGERS];
        let mut start_gaps = [f64::INFINITY; MAX_FINGERS];
        let pose0 = self.pose_of(y0);
        for j in in_contact.clone() {
            (touched[j], start_gaps[j]) =
                touched_edges_and_other_gap(shape, &pose0, self.finger(j, t).0, r_f, self.reach);
        }
        self.first_crossing(in_contact, skip, (y0, f0, y1, f1), t, h, Some(&start_gaps), |j, (tt, pose, phase)| {
            gap_to_other_edges(shape, pose, self.s.motion.finger_at_phase(j, *tt, *phase).0, r_f, &touched[j])
        })
    }

    /// The polygon edges finger `j` touches at `(t, y)`.
    pub(super) fn touched_at(&self, j: usize, y: &State, t: f64) -> EdgeSet {
        touched_edges(&self.s.object.shape, &self.pose_of(y), self.finger(j, t).0, self.s.finger_radius, self.reach)
    }

    /// Finger `j`'s signed distance at `(t, y)` to the polygon edges in none of `touched`.
    pub(super) fn edge_gap(&self, j: usize, y: &State, t: f64, touched: &EdgeSet) -> f64 {
        gap_to_other_edges(&self.s.object.shape, &self.pose_of(y), self.finger(j, t).0, self.s.finger_radius, touched)
    }

    /// The earliest crossing below `−reach` of `gap(j, instant)` within the step, over `fingers` (less
    /// those in `skip`), as `(tau, finger)`, with each finger's gap at the step's start taken from
    /// `start_gaps` when given (as `gap` gives it there): a finger that cannot cover its gap within the step needs no
    /// look; one that can is sampled at `ONSET_SAMPLES` points of the step's cubic Hermite dense output
    /// (the last the step's end, taken from the step itself), so that a brief graze past a corner is
    /// seen, and the first sign change is located by the Illinois method. Ties go to the lower finger.
    #[allow(clippy::too_many_arguments)]
    fn first_crossing(
        &self,
        fingers: impl Iterator<Item = usize>,
        skip: u32,
        (y0, f0, y1, f1): (&State, &Twist, &State, &Twist),
        t: f64,
        h: f64,
        start_gaps: Option<&[f64; MAX_FINGERS]>,
        gap: impl Fn(usize, &Instant) -> f64,
    ) -> Option<(f64, usize)> {
        let penetration = self.reach;
        let mut earliest: Option<(f64, usize)> = None;
        let reach_speed =
            self.s.motion.speed_bound() + f0.xy().norm().max(f1.xy().norm()) + f0.z.abs().max(f1.z.abs()) * self.length;
        // The sample instants along the step, shared by every finger: time, pose and hand phase.
        let mut samples: Option<[Instant; ONSET_SAMPLES]> = None;
        let at = |tau: f64, y: &State| (t + tau, self.pose_of(y), self.model.phase_at(t + tau));
        for j in fingers.filter(|j| skip & (1 << j) == 0) {
            let g0 = start_gaps.map_or_else(|| gap(j, &at(0.0, y0)), |gaps| gaps[j]);
            if g0 > reach_speed * h {
                continue;
            }
            let samples = samples.get_or_insert_with(|| {
                std::array::from_fn(|i| {
                    let k = i + 1;
                    let s = k as f64 / ONSET_SAMPLES as f64;
                    if k == ONSET_SAMPLES { at(h, y1) } else { at(h * s, &hermite(y0, f0, y1, f1, h, s)) }
                })
            });
            let Some(k) = samples.iter().position(|s| gap(j, s) < -penetration) else {
                continue;
            };
            let (hi, g_hi) = (h * (k + 1) as f64 / ONSET_SAMPLES as f64, gap(j, &samples[k]));
            let gap_at = |tau: f64| gap(j, &at(tau, &hermite(y0, f0, y1, f1, h, tau / h)));
            let tau = illinois(gap_at, 0.0, g0, hi, g_hi, self.tol, h * 1e-12);
            if earliest.is_none_or(|(e, f)| tau.total_cmp(&e).then(j.cmp(&f)).is_lt()) {
                earliest = Some((tau, j));
            }
        }
        earliest
    }

    /// With the object at rest, the first time after `t0` (up to the end of the motion) at which a
    /// finger comes within reach, and which finger ([`free_flight`] advancement: never overshoots).
    pub(super) fn next_contact_static(&self, y: &State, t0: f64) -> FreeFlight {
        let pose = self.pose_of(y);
        let motion = &self.s.motion;
        let mut t = t0;
        for _ in 0..MAX_FREE_ITERATIONS {
            let (speed, accel) = (motion.speed_bound_after(t), motion.acceleration_bound_after(t));
            let mut step = f64::INFINITY;
            for j in 0..self.fingers() {
                let (p, v) = self.finger(j, t);
                let (gap, safe) = free_flight(&self.s.object.shape, &pose, p, v, speed, accel, self.s.finger_radius);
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
}

/// Cubic Hermite interpolation of the state at fraction `s` of a step of length `h`.
pub(super) fn hermite(y0: &State, f0: &Twist, y1: &State, f1: &Twist, h: f64, s: f64) -> State {
    let s2 = s * s;
    let s3 = s2 * s;
    y0 * (2.0 * s3 - 3.0 * s2 + 1.0)
        + f0 * (h * (s3 - 2.0 * s2 + s))
        + y1 * (-2.0 * s3 + 3.0 * s2)
        + f1 * (h * (s3 - s2))
}

/// The Illinois variant of regula falsi on a bracket `[a, b]` with `fa > 0 > fb`: returns a point where
/// `|f| <= tol`, or the bracket's upper end once it is narrower than `x_tol`.
pub(super) fn illinois(mut f: impl FnMut(f64) -> f64, a: f64, fa: f64, b: f64, fb: f64, tol: f64, x_tol: f64) -> f64 {
    let mut bracket = Bracket::new(a, fa, b, fb);
    for _ in 0..100 {
        if bracket.b - bracket.a <= x_tol {
            break;
        }
        let c = bracket.next();
        let fc = f(c);
        if fc.abs() <= tol {
            return c;
        }
        bracket.narrow(c, fc, fc > 0.0);
    }
    bracket.b
}
