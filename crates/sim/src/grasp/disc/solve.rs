//! The disc path's contact model: the contacts of a contact set and the disc's velocity, the
//! pushing solver's minimum-norm point for rotation-free constraints.

use super::*;
use crate::pushing::{DUAL_TOLERANCE, INDEPENDENCE_TOLERANCE, PRIMAL_TOLERANCE};
use nalgebra::Matrix2;

/// `Solver::planar_small` on one contact: its single active set is the only candidate, whatever the
/// warm start. (Apart, so that the commonest evaluation stays inline when the rest does not.)
#[inline(always)]
fn single_contact(c: &DiscContact) -> Option<(Centre, u32, Multipliers)> {
    let g = c.normal.norm_squared();
    if c.b <= 0.0 || g == 0.0 {
        return None;
    }
    let lambda = c.b / g;
    Some((c.normal * lambda, 1, [(0, lambda), (1, 0.0)]))
}

impl DiscRun<'_> {
    /// The contacts of the fingers in `mode` at `t`, of phase `phase` (as `contacts_at` and `finger_contacts` make them),
    /// checking that each normal is rotation-free to the solver.
    /// Returns whether some finger pushes (a NaN speed counts, as in the solver), for the velocity.
    #[inline(always)]
    pub(super) fn collect(&mut self, c: &Centre, t: f64, phase: Phase, mode: u32) -> Result<bool, NotRotationFree> {
        let centre = *c;
        let mut count = 0;
        let mut pushes = false;
        // The fingers of `mode` in increasing order (every bit of a mode is a finger of the hand).
        let mut rest = mode;
        while rest != 0 {
            let j = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            let (p, v) = self.motion.finger_at_phase(j, t, phase);
            let d = centre - p;
            let dist = d.norm();
            let gap = dist - self.radius - self.finger_radius;
            let normal = if dist > 0.0 { d / dist } else { Vec2::x() };
            // The contact point's arm about the centre, as the general path forms it.
            let arm = (centre - normal * self.radius) - centre;
            if crate::geometry::cross(arm, normal).abs() > ROTATION_FREE_TOLERANCE * self.length {
                return Err(NotRotationFree);
            }
            let b = normal.dot(&v);
            self.contacts[count] = DiscContact { finger: j, normal, gap, b };
            count += 1;
            pushes |= b > 0.0 || b.is_nan();
        }
        self.count = count;
        Ok(pushes)
    }

    /// The disc's velocity at `t`, of phase `phase`, with the current contact set: the pushing solver's answer for rotation-free
    /// constraints (see `Solver::solve`: its closed form for one or two contacts, its Euclidean
    /// minimum-norm point otherwise), with the same warm start.
    #[inline(always)]
    pub(super) fn velocity(
        &mut self,
        c: &Centre,
        t: f64,
        phase: Phase,
    ) -> Result<Result<Centre, Squeezed>, NotRotationFree> {
        let pushes = self.collect(c, t, phase, self.mode)?;
        self.evaluations += 1;
        let cs = &self.contacts[..self.count];
        if !pushes {
            self.pushing_fingers = 0;
            return Ok(Ok(Centre::zeros()));
        }
        if let [c] = cs {
            // The commonest evaluation, without the multiplier list: one force, on that finger.
            let Some((v, mask, [(_, lambda), _])) = single_contact(c) else { return Ok(Err(Squeezed)) };
            self.warm_mask = mask;
            self.pushing_fingers = if lambda > 0.0 { 1 << c.finger } else { 0 };
            return Ok(Ok(v));
        }
        let solved = match cs {
            [_, _] => self.planar_small(),
            _ => self.min_norm_point(),
        };
        let Some((v, mask, multipliers)) = solved else { return Ok(Err(Squeezed)) };
        self.warm_mask = mask;
        // A force is its multiplier over |v| >= 0: positive exactly when the multiplier is.
        let mut pushing = 0;
        for &(i, l) in &multipliers {
            if l > 0.0 {
                pushing |= 1 << self.contacts[i].finger;
            }
        }
        self.pushing_fingers = pushing;
        Ok(Ok(v))
    }

    /// `Solver::planar_small`: the candidate active sets of one or two constraints, the warm one first,
    /// then `{0}`, `{1}`, `{0, 1}`. Returns the velocity, the active set and the multipliers by contact
    /// position.
    fn planar_small(&self) -> Option<(Centre, u32, Multipliers)> {
        let cs = &self.contacts[..self.count];
        if let [c] = cs {
            return single_contact(c);
        }
        let two = cs.len() == 2;
        // The largest |b|, which a single contact does without.
        let b_scale = cs.iter().map(|c| c.b.abs()).fold(0.0, f64::max);
        let tol = PRIMAL_TOLERANCE * b_scale;
        let single = |i: usize| -> Option<(Centre, [f64; 2])> {
            let n = cs[i].normal;
            let g = n.norm_squared();
            if cs[i].b <= 0.0 || g == 0.0 {
                return None;
            }
            let lambda = cs[i].b / g;
            let v = n * lambda;
            if two && cs[1 - i].normal.dot(&v) < cs[1 - i].b - tol {
                return None;
            }
            let mut l = [0.0; 2];
            l[i] = lambda;
            Some((v, l))
        };
        let pair = || -> Option<(Centre, [f64; 2])> {
            let (n0, n1) = (cs[0].normal, cs[1].normal);
            let g = Matrix2::new(n0.dot(&n0), n0.dot(&n1), n0.dot(&n1), n1.dot(&n1));
            if g.determinant() <= INDEPENDENCE_TOLERANCE * g[(0, 0)] * g[(1, 1)] {
                return None;
            }
            let l = g.try_inverse()? * Vector2::new(cs[0].b, cs[1].b);
            let scale = l.abs().max().max(1e-300);
            if l.iter().any(|&x| x < -DUAL_TOLERANCE * scale) {
                return None;
            }
            Some((n0 * l[0] + n1 * l[1], [l[0].max(0.0), l[1].max(0.0)]))
        };
        let candidate = |mask: u32| match mask {
            1 => single(0),
            2 if two => single(1),
            3 if two => pair(),
            _ => None,
        };
        // A failed candidate fails again: the warm set is not tried twice.
        let warm = self.warm_mask;
        let found = candidate(warm)
            .map(|c| (warm, c))
            .or_else(|| [1, 2, 3].into_iter().filter(|&m| m != warm).find_map(|m| candidate(m).map(|c| (m, c))));
        let (mask, (v, l)) = found?;
        Some((v, mask, [(0, l[0]), (1, l[1])]))
    }

    /// The pushing solver's `min_norm_point` on rotation-free rows: active sets of one or two
    /// constraints (the hint first, then by size and mask), the first that satisfies the KKT
    /// conditions. Three rows in the plane are dependent, so no set of three is ever accepted.
    fn min_norm_point(&self) -> Option<(Centre, u32, Multipliers)> {
        let cs = &self.contacts[..self.count];
        let m = cs.len();
        let b_scale = cs.iter().map(|c| c.b.abs()).fold(0.0, f64::max);
        let tol = PRIMAL_TOLERANCE * b_scale;
        let check = |mask: u32| -> Option<(Centre, Multipliers)> {
            let (i0, i1) = match mask.count_ones() {
                1 => (mask.trailing_zeros() as usize, None),
                2 => {
                    let i0 = mask.trailing_zeros() as usize;
                    (i0, Some((mask & !(1 << i0)).trailing_zeros() as usize))
                }
                _ => return None,
            };
            let (l0, l1) = match i1 {
                None => {
                    let g = cs[i0].normal.norm_squared();
                    if g.is_nan() || g <= 0.0 {
                        return None;
                    }
                    (cs[i0].b / g, 0.0)
                }
                Some(i1) => {
                    let (r0, r1) = (cs[i0].normal, cs[i1].normal);
                    let g = Matrix2::new(r0.dot(&r0), r0.dot(&r1), r0.dot(&r1), r1.dot(&r1));
                    if g.determinant() <= INDEPENDENCE_TOLERANCE * g[(0, 0)] * g[(1, 1)] {
                        return None;
                    }
                    let x = g.try_inverse()? * Vector2::new(cs[i0].b, cs[i1].b);
                    (x[0], x[1])
                }
            };
            let lambda_scale =
                [l0, l1][..mask.count_ones() as usize].iter().fold(1e-300_f64, |acc, l| acc.max(l.abs()));
            if [l0, l1][..mask.count_ones() as usize].iter().any(|&l| l < -DUAL_TOLERANCE * lambda_scale) {
                return None;
            }
            let mut q = Centre::zeros() + cs[i0].normal * l0;
            if let Some(i1) = i1 {
                q += cs[i1].normal * l1;
            }
            if !(0..m).all(|j| mask & (1 << j) != 0 || cs[j].b - cs[j].normal.dot(&q) <= tol) {
                return None;
            }
            Some((q, [(i0, l0.max(0.0)), (i1.unwrap_or(i0), if i1.is_some() { l1.max(0.0) } else { 0.0 })]))
        };
        let hint = self.warm_mask;
        if hint != 0 && hint < (1 << m) {
            if let Some((q, l)) = check(hint) {
                return Some((q, hint, l));
            }
        }
        for size in 1..=2u32 {
            for mask in 1u32..(1 << m) {
                if mask.count_ones() == size && mask != hint {
                    if let Some((q, l)) = check(mask) {
                        return Some((q, mask, l));
                    }
                }
            }
        }
        None
    }
}
