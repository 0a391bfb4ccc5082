//! The hand's phase on the disc path: the general integrator's `phase_at`, and the phases of several
//! instants of one step at once.
//!
//! The phase at `t` is a function of the anchor and `t` alone (the last phase is only a copy of one of
//! its values), as long as `t` is close enough to the anchor for the small-angle rotation: only an
//! instant farther away moves the anchor. So the instants of a step may be computed in any order, and
//! together, when none of them is that far; the series of each is then evaluated by the same
//! operations, side by side, which lets the processor overlap them (each alone is a chain of 16
//! dependent multiplications and subtractions).

use super::super::model::{SMALL_COS, SMALL_SIN};
use super::*;

/// The hand's phase `(sin, cos)` of its rotation at an instant.
pub(super) type Phase = (f64, f64);

impl DiscRun<'_> {
    /// The hand's phase at `t`, as the general integrator's.
    pub(super) fn phase_at(&self, t: f64) -> Phase {
        if self.still {
            // A hand that does not turn has the phase (0, 1) at every instant, to the last bit.
            return (0.0, 1.0);
        }
        self.phase.at(self.motion, t)
    }

    /// The phase [`Self::phase_at`] gives at `t`, or `None` where it would move the anchor.
    pub(super) fn phase_near(&self, t: f64) -> Option<Phase> {
        if self.still {
            return Some((0.0, 1.0));
        }
        self.phase.near(self.motion, t)
    }

    pub(super) fn anchor_phase(&self, t: f64) {
        self.phase.anchor_at(self.motion, t);
    }

    /// The phases [`Self::phase_at`] gives at the instants `ts`, or `None` (having changed nothing)
    /// when one of them would move the anchor, for the caller to take them one by one in order. The
    /// last instant's phase becomes the last phase, as if the calls had been made.
    pub(super) fn phases<const N: usize>(&self, ts: &[f64; N]) -> Option<[Phase; N]> {
        if self.still {
            return Some([(0.0, 1.0); N]);
        }
        let (bits, s, c) = self.phase.anchor();
        let anchor = f64::from_bits(bits);
        let rate = self.motion.angular_rate();
        let delta = ts.map(|t| rate * (t - anchor));
        // `phase_at` moves the anchor for any instant but the anchor's own that is not within the
        // small angle (a NaN angle included: it is not within). Every instant is tested (the instants
        // of a step almost never fail, so stopping at the first would save nothing).
        let far = ts.iter().zip(&delta).fold(false, |far, (t, d)| {
            let within = d.abs() <= SMALL_PHASE;
            far | (t.to_bits() != bits && !within)
        });
        if far {
            return None;
        }
        // `small_sin_cos` of every angle, the series side by side.
        let series = small_sin_cos_lanes(&delta);
        // (A plain loop: the compiler keeps the closure of `array::from_fn` out of line.)
        let mut out = [(s, c); N];
        for (i, p) in out.iter_mut().enumerate() {
            if ts[i].to_bits() != bits {
                let (sd, cd) = series[i];
                *p = (s * cd + c * sd, c * cd - s * sd);
            }
        }
        if let (Some(t), Some(p)) = (ts.last(), out.last()) {
            self.phase.set_last(*t, *p);
        }
        Some(out)
    }
}

/// The model's `small_sin_cos` of each angle, by the same operations on the same coefficients, the
/// series side by side. Out of line, one copy per lane count (a step's five stages, its eight onset
/// samples), so that the compiler pairs the series in vector registers wherever it is called
/// (inlined into a Dormand–Prince step, it computed five one by one at twice the instructions each)
/// and computes no lane nobody reads.
#[inline(never)]
fn small_sin_cos_lanes<const N: usize>(d: &[f64; N]) -> [Phase; N] {
    let d2 = d.map(|d| d * d);
    let (mut sn, mut cs) = ([1.0; N], [1.0; N]);
    for k in (0..8).rev() {
        for i in 0..N {
            sn[i] = 1.0 - d2[i] * SMALL_SIN[k] * sn[i];
            cs[i] = 1.0 - d2[i] * SMALL_COS[k] * cs[i];
        }
    }
    let mut out = [(0.0, 1.0); N];
    for (i, p) in out.iter_mut().enumerate() {
        *p = (d[i] * sn[i], cs[i]);
    }
    out
}
