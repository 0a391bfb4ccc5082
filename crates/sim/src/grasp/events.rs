//! Contact events: the next contact of a free phase (conservative advancement on the analytic finger
//! paths), and a contact's onset inside an integration step (gaps sampled on the step's dense
//! output, the crossing located by the Illinois method).

use super::*;
use crate::illinois::Bracket;

impl Integrator<'_> {
    /// The earliest time within the step at which a finger outside the contact set reaches the object,
    /// as `(tau, finger)` with `tau` measured from the step's start.
    /// For a finger in the contact set, only the polygon edges it did not touch at the step's start
    /// count: a finger sliding into a notch, or one on an edge that the turning object brings another
    /// edge onto, meets a second edge.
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
        let penetration = self.reach;
        let mut earliest: Option<(f64, usize)> = None;
        let reach_speed =
            self.s.motion.speed_bound() + f0.xy().norm().max(f1.xy().norm()) + f0.z.abs().max(f1.z.abs()) * self.length;
        let disc = matches!(self.s.object.shape, Shape::Disc { .. });
        // The sample instants along the step, shared by every finger: time, pose and hand phase. The last
        // is the step's end, taken from the step itself rather than the interpolant.
        let mut samples: Option<[Instant; ONSET_SAMPLES]> = None;
        let at = |tau: f64, y: &State| (t + tau, self.pose_of(y), self.model.phase_at(t + tau));
        for j in 0..self.fingers() {
            let in_mode = self.mode & (1 << j) != 0;
            if skip & (1 << j) != 0 || (in_mode && disc) {
                // A finger on a disc only ever touches it at its closest point.
                continue;
            }
            let shape = &self.s.object.shape;
            let r_f = self.s.finger_radius;
            let touched = if in_mode {
                touched_edges(shape, &self.pose_of(y0), self.finger(j, t).0, r_f, self.reach)
            } else {
                EdgeSet::default()
            };
            let gap = |(tt, pose, phase): &Instant| {
                let p = self.s.motion.finger_at_phase(j, *tt, *phase).0;
                if in_mode {
                    gap_to_other_edges(shape, pose, p, r_f, &touched)
                } else {
                    finger_gap(shape, pose, p, r_f)
                }
            };
            let g0 = gap(&at(0.0, y0));
            // A finger that cannot cover its gap within the step needs no look; one that can is checked
            // at ONSET_SAMPLES points along the step, so that a brief graze past a corner is seen.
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
            let Some(k) = samples.iter().position(|s| gap(s) < -penetration) else {
                continue;
            };
            let (hi, g_hi) = (h * (k + 1) as f64 / ONSET_SAMPLES as f64, gap(&samples[k]));
            let gap_at = |tau: f64| gap(&at(tau, &hermite(y0, f0, y1, f1, h, tau / h)));
            let tau = illinois(gap_at, 0.0, g0, hi, g_hi, self.tol, h * 1e-12);
            if earliest.is_none_or(|(e, _)| tau < e) {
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
