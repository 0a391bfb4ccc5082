//! The pushing operation problem of section III-B: given the contacts and the fingers' velocities,
//! the object twist `q = [v_O, omega_O]` and contact forces `f` with
//!
//! - eq. (1) on the contacts that push, `a_i · q = b_i` when `f_i > 0`, and `a_i · q >= b_i` on all
//!   (a finger cannot pass through the object; it may separate from it),
//! - eq. (9) `Aᵀ f = −[f_S; m_S] = ∇D(q)`, `f >= 0`,
//!
//! which are exactly the KKT conditions of the convex programme (Peshkin and Sanderson)
//!
//! ```text
//!     minimise D(q) = ∫ mu p ||v_P|| dA   subject to   a_i · q >= b_i  (i = 1..n_c).
//! ```
//!
//! `D` is a norm (convex, positively homogeneous, strictly convex level sets), so the solution is
//! unique when the constraints are feasible, and infeasible constraints mean the object is squeezed:
//! the hand cannot move as commanded (the grasp is reached, or a jam).
//!
//! The solver enumerates active sets of at most three linearly independent constraints (by
//! Carathéodory's theorem one of them carries the optimum), warm-started from the previous call's,
//! and solves each reduced problem exactly: three constraints fix `q`; one or two leave a 2-D or 1-D
//! smooth convex problem that a damped Newton method solves with the closed-form Hessian. Two cases
//! need no Newton iteration: `q = 0` when no finger pushes, and the rotation-free case where every
//! contact normal passes through the centre of friction (then `omega = 0`, since by Jensen's inequality
//! `D(v, omega) >= D(v, 0)` about the centroid, and the problem is the minimum-norm point of a polygon).
//!
//! On a point support (feet) `D(q) = Σ_k w_k |v_k(q)|` has a kink wherever a foot stands still, and the
//! optimum may sit on one: the object pivots about that foot, which then carries any force up to its
//! weight. The solver adds one candidate per foot (the pivot, solved in closed form with its force
//! checked exactly, see `solve_pivot`), starts the smooth candidates just off a kink where a pivot
//! fails only for want of weight, and accepts a smooth candidate there only when its forces balance
//! `∇D` itself. With those candidates the enumeration covers every optimum, so feasible constraints
//! always give a solution: frictionless fingers on feet are never wedged.
//!
//! All twists here are in the world frame with the reference point at the centre of friction.

use crate::friction::Support;
use crate::geometry::Twist;
use nalgebra::{Matrix2, Matrix3, Vector2};

mod active;
use active::*;
pub(crate) use active::{Evaluation, newton_on_affine};

/// The largest number of simultaneous contacts one solve accepts.
pub const MAX_CONTACTS: usize = 16;

/// A constraint is satisfied if `a · q >= b − PRIMAL_TOLERANCE · max|b|`.
pub const PRIMAL_TOLERANCE: f64 = 1e-10;
/// A multiplier is non-negative if `f >= −DUAL_TOLERANCE · max(1, max|f|)` (f normalised by mu N).
pub const DUAL_TOLERANCE: f64 = 1e-9;
/// Newton stops when the reduced gradient (dimensionless, |∇D| ~ 1) is below this.
pub const STATIONARITY_TOLERANCE: f64 = 1e-12;
/// Every contact normal "passes through the centre of friction" when its moment arm is below this
/// fraction of the footprint radius.
pub const ROTATION_FREE_TOLERANCE: f64 = 1e-12;
/// Constraints whose Gram determinant (of unit rows) is below this are linearly dependent.
pub(crate) const INDEPENDENCE_TOLERANCE: f64 = 1e-12;
/// Below this predicted relative decrease of D, Newton steps are taken in full (no line search).
const NEWTON_FULL_STEP: f64 = 1e-10;
/// On a point support, a candidate's forces balance `∇D` when the residual is below this fraction of
/// `|∇D|` (the reduced Newton method can stall next to a foot's kink, where `∇D` jumps).
pub const FEET_EQUILIBRIUM_TOLERANCE: f64 = 1e-8;
/// Times the reduced Newton method resumes on a point support while it has not reached
/// [`FEET_EQUILIBRIUM_TOLERANCE`] (each run is at most [`MAX_NEWTON_ITERATIONS`] iterations).
const FEET_NEWTON_RESTARTS: usize = 20;
/// Iteration cap of the reduced Newton method (it converges in a handful from a warm start).
const MAX_NEWTON_ITERATIONS: usize = 60;

/// One contact constraint `a · q >= b` (eq. (2): `a_i = [n; (x_C − x_O) × n]`, `b_i = n · v_F`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constraint {
    /// The row `a_i` (world frame, moment about the centre of friction, in m).
    pub a: Twist,
    /// The finger's normal velocity `b_i` (m/s).
    pub b: f64,
}

/// The solution of one pushing operation problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution {
    /// The object twist (world frame, at the centre of friction).
    pub twist: Twist,
    /// Contact force magnitudes `f_i` in units of `mu N`, one per constraint (the rest zero).
    pub forces: [f64; MAX_CONTACTS],
    /// Bit i set when constraint i is held with equality in the chosen active set.
    pub active: u32,
    /// The dissipation rate `D(q)` in units of `mu N` (m/s); equals `Σ f_i b_i` (power balance).
    pub dissipation: f64,
    /// The foot of a point support that stands still at the optimum (the object pivots about it),
    /// if any; always `None` under uniform pressure.
    pub pivot: Option<usize>,
}

/// The contacts admit no motion of the object: the fingers squeeze it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the contacts admit no object motion: the object is squeezed")]
pub struct Squeezed;

/// A reusable solver that remembers the last active set and twist to warm-start the next call.
#[derive(Debug, Clone, Default)]
pub struct Solver {
    warm_mask: u32,
    /// The last solution's pivot foot (a point support's foot standing still), tried first.
    warm_pivot: Option<usize>,
    warm_twist: Option<Twist>,
    /// Reduced problems solved so far (each a candidate active set), for profiling.
    pub candidates_tried: u64,
    /// Evaluations of the dissipation and its derivatives so far, for profiling.
    pub dissipation_evaluations: u64,
}

impl Solver {
    /// [`Solver::solve`] for one or two rotation-free constraints: `argmin |v|` subject to
    /// `n_i · v >= b_i`, trying the warm active set first.
    fn planar_small(&mut self, cs: &[Constraint], mut solution: Solution) -> Result<Solution, Squeezed> {
        let normal = |c: &Constraint| Vector2::new(c.a.x, c.a.y);
        let n = [normal(&cs[0]), cs.get(1).map_or(Vector2::zeros(), normal)];
        let tol = PRIMAL_TOLERANCE * cs.iter().map(|c| c.b.abs()).fold(0.0, f64::max);
        let feasible =
            |v: &Vector2<f64>, skip: u32| (0..cs.len()).all(|j| skip & (1 << j) != 0 || n[j].dot(v) >= cs[j].b - tol);
        // A candidate active set's point and multipliers (v = Σ λ_i n_i), if it satisfies the KKT conditions.
        let candidate = |mask: u32| -> Option<(Vector2<f64>, [f64; 2])> {
            match mask {
                1 | 2 => {
                    let i = (mask >> 1) as usize;
                    let g = n[i].norm_squared();
                    if cs[i].b <= 0.0 || g == 0.0 {
                        return None;
                    }
                    let lambda = cs[i].b / g;
                    let v = n[i] * lambda;
                    let mut l = [0.0; 2];
                    l[i] = lambda;
                    feasible(&v, mask).then_some((v, l))
                }
                3 if cs.len() == 2 => {
                    let g = Matrix2::new(n[0].dot(&n[0]), n[0].dot(&n[1]), n[0].dot(&n[1]), n[1].dot(&n[1]));
                    if g.determinant() <= INDEPENDENCE_TOLERANCE * g[(0, 0)] * g[(1, 1)] {
                        return None;
                    }
                    let l = g.try_inverse()? * Vector2::new(cs[0].b, cs[1].b);
                    let scale = l.abs().max().max(1e-300);
                    if l.iter().any(|&x| x < -DUAL_TOLERANCE * scale) {
                        return None;
                    }
                    Some((n[0] * l[0] + n[1] * l[1], [l[0].max(0.0), l[1].max(0.0)]))
                }
                _ => None,
            }
        };
        let masks: &[u32] = if cs.len() == 1 { &[1] } else { &[1, 2, 3] };
        let warm = [self.warm_mask].into_iter().filter(|w| masks.contains(w));
        let (mask, (v, lambda)) =
            warm.chain(masks.iter().copied()).find_map(|mask| candidate(mask).map(|c| (mask, c))).ok_or(Squeezed)?;
        let speed = v.norm();
        solution.forces[0] = lambda[0] / speed;
        if cs.len() == 2 {
            solution.forces[1] = lambda[1] / speed;
        }
        solution.twist = Twist::new(v.x, v.y, 0.0);
        solution.active = mask;
        solution.dissipation = speed;
        self.warm_mask = mask;
        self.warm_pivot = None;
        self.warm_twist = Some(solution.twist);
        Ok(solution)
    }
}

/// The problem in scaled coordinates `q~ = [v, omega L]`, `a~ = [n, arm / L]` (L the footprint radius),
/// where every quantity is O(1) relative to the speeds involved.
struct Scaled<'a> {
    rows: [Twist; MAX_CONTACTS],
    b: [f64; MAX_CONTACTS],
    m: usize,
    length: f64,
    theta: f64,
    support: &'a Support,
    b_scale: f64,
    evaluations: std::cell::Cell<u64>,
}

impl Scaled<'_> {
    fn unscale(&self, q: Twist) -> Twist {
        Twist::new(q.x, q.y, q.z / self.length)
    }

    /// `(D, ∇D, ∇²D)` in scaled coordinates; `None` at `q = 0`.
    fn evaluate(&self, q: Twist) -> Option<(f64, Twist, Matrix3<f64>)> {
        self.evaluations.set(self.evaluations.get() + 1);
        let d = self.support.evaluate_world(self.theta, self.unscale(q))?;
        let l = self.length;
        let g = Twist::new(d.gradient.x, d.gradient.y, d.gradient.z / l);
        // W H W with W = diag(1, 1, 1/L), entry by entry: (W_ii H_ij) W_jj, as the full products
        // compute it less their exact zeros.
        let w = [1.0, 1.0, 1.0 / l];
        let h = Matrix3::from_fn(|i, j| w[i] * d.hessian[(i, j)] * w[j]);
        Some((d.value, g, h))
    }

    /// `(D, ∇D)` in scaled coordinates, the same numbers as [`Scaled::evaluate`] without the Hessian;
    /// `None` at `q = 0`.
    fn value_gradient(&self, q: Twist) -> Option<(f64, Twist)> {
        if let Support::Disc(_) = self.support {
            // A disc's gradient-only path takes D by Euler's relation, not by the same operations.
            return self.evaluate(q).map(|(value, g, _)| (value, g));
        }
        self.evaluations.set(self.evaluations.get() + 1);
        let (value, g) = self.support.value_gradient_world_without(self.theta, self.unscale(q), None)?;
        Some((value, Twist::new(g.x, g.y, g.z / self.length)))
    }

    fn violation(&self, q: Twist, j: usize) -> f64 {
        self.b[j] - self.rows[j].dot(&q)
    }

    fn feasible_except(&self, q: Twist, mask: u32) -> bool {
        let tol = PRIMAL_TOLERANCE * self.b_scale;
        (0..self.m).all(|j| mask & (1 << j) != 0 || self.violation(q, j) <= tol)
    }
}

impl Solver {
    /// A solver with no warm start.
    pub fn new() -> Self {
        Solver::default()
    }

    /// Forgets the warm start (use between unrelated problems).
    pub fn reset(&mut self) {
        self.warm_mask = 0;
        self.warm_pivot = None;
        self.warm_twist = None;
    }

    /// Solves the pushing operation problem for `constraints` on an object whose friction is
    /// `support`, rotated by `theta` in the world.
    pub fn solve(&mut self, constraints: &[Constraint], support: &Support, theta: f64) -> Result<Solution, Squeezed> {
        assert!(constraints.len() <= MAX_CONTACTS, "at most {MAX_CONTACTS} contacts per solve");
        let m = constraints.len();
        let mut solution =
            Solution { twist: Twist::zeros(), forces: [0.0; MAX_CONTACTS], active: 0, dissipation: 0.0, pivot: None };
        if constraints.iter().all(|c| c.b <= 0.0) {
            // No finger pushes: standing still satisfies every constraint at zero dissipation.
            return Ok(solution);
        }
        let length = support.radius();
        let rotation_free = constraints.iter().all(|c| c.a.z.abs() <= ROTATION_FREE_TOLERANCE * length);
        if rotation_free && m <= 2 {
            // The common case of a disc pushed by one or two fingers: the planar minimum-norm point in
            // closed form, without the general machinery.
            return self.planar_small(constraints, solution);
        }
        let mut scaled = Scaled {
            rows: [Twist::zeros(); MAX_CONTACTS],
            b: [0.0; MAX_CONTACTS],
            m,
            length,
            theta,
            support,
            b_scale: constraints.iter().map(|c| c.b.abs()).fold(0.0, f64::max),
            evaluations: std::cell::Cell::new(0),
        };
        for (i, c) in constraints.iter().enumerate() {
            let z = if rotation_free { 0.0 } else { c.a.z / length };
            scaled.rows[i] = Twist::new(c.a.x, c.a.y, z);
            scaled.b[i] = c.b;
        }
        if rotation_free {
            let (euclid_q, euclid_mask, lambda) = min_norm_point(&scaled, self.warm_mask).ok_or(Squeezed)?;
            // min |v| has the same minimiser as min |v|²/2; its multipliers scale by 1/|v|.
            let speed = euclid_q.norm();
            for (force, l) in solution.forces.iter_mut().zip(&lambda).take(m) {
                *force = l / speed;
            }
            solution.twist = scaled.unscale(euclid_q);
            solution.active = euclid_mask;
            solution.dissipation = speed;
            self.warm_mask = euclid_mask;
            self.warm_pivot = None;
            self.warm_twist = Some(euclid_q);
            return Ok(solution);
        }
        // The Euclidean minimum-norm point (the start without a warm one, and the second active set
        // tried) is formed only when it is needed: a warm start's active set usually holds again.
        // When it is infeasible the constraints admit no motion.
        let warm_mask = self.warm_mask;
        let euclid = std::cell::OnceCell::new();
        let euclid_of = || *euclid.get_or_init(|| min_norm_point(&scaled, warm_mask).map(|(q, mask, _)| (q, mask)));
        let start = match self.warm_twist {
            Some(q) => q,
            None => euclid_of().ok_or(Squeezed)?.0,
        };
        let mut best: Option<(f64, Candidate)> = None;
        // A candidate is either the minimiser of D on an active set (smooth at the optimum) or, on a
        // point support, a pivot about one foot (the optimum at that foot's kink).
        let mut try_candidate = |kind: Kind, solver: &mut Solver| -> Option<Candidate> {
            solver.candidates_tried += 1;
            let candidate = match kind {
                Kind::Smooth(mask) => solve_reduced(&scaled, mask, start)?,
                Kind::SmoothFrom(mask, from) => solve_reduced(&scaled, mask, from)?,
                Kind::Pivot(k) => solve_pivot(&scaled, k)?,
            };
            if candidate.kkt_violation <= 0.0 {
                return Some(candidate);
            }
            if best.as_ref().is_none_or(|(v, _)| candidate.kkt_violation < *v) {
                best = Some((candidate.kkt_violation, candidate));
            }
            None
        };
        let feet = support.feet().len();
        let warm_pivot = self.warm_pivot.filter(|&k| k < feet);
        let mut found = None;
        if let Some(k) = warm_pivot {
            found = try_candidate(Kind::Pivot(k), self);
        }
        if warm_mask != 0 && warm_mask < (1 << m) && found.is_none() {
            found = try_candidate(Kind::Smooth(warm_mask), self);
        }
        let euclid_mask = if found.is_some() { 0 } else { euclid_of().ok_or(Squeezed)?.1 };
        if euclid_mask != 0 && euclid_mask < (1 << m) {
            found = try_candidate(Kind::Smooth(euclid_mask), self);
        }
        if found.is_none() {
            'sizes: for size in 1..=3u32 {
                for mask in 1u32..(1 << m) {
                    if mask.count_ones() != size || mask == self.warm_mask || mask == euclid_mask {
                        continue;
                    }
                    if let Some(c) = try_candidate(Kind::Smooth(mask), self) {
                        found = Some(c);
                        break 'sizes;
                    }
                }
                if size == 1 {
                    // A pivot holds one or more constraints with equality: after the single ones.
                    for k in (0..feet).filter(|&k| Some(k) != warm_pivot) {
                        if let Some(c) = try_candidate(Kind::Pivot(k), self) {
                            found = Some(c);
                            break 'sizes;
                        }
                        // A foot that would need more than its weight to stay still slides: the
                        // optimum is smooth, just off its kink, where Newton started elsewhere may
                        // not get. Start it there.
                        if let Some((mask, from)) = off_kink(&scaled, k) {
                            if let Some(c) = try_candidate(Kind::SmoothFrom(mask, from), self) {
                                found = Some(c);
                                break 'sizes;
                            }
                        }
                    }
                }
            }
        }
        if found.is_none() {
            // Newton on one constraint's plane can stall at a foot's kink whose pivot another
            // constraint rules out, so that no pivot gave it a start off the kink: start it there.
            'kinks: for k in 0..feet {
                for i in 0..m {
                    if let Some(from) = off_kink_on(&scaled, k, i) {
                        if let Some(c) = try_candidate(Kind::SmoothFrom(1 << i, from), self) {
                            found = Some(c);
                            break 'kinks;
                        }
                    }
                }
            }
        }
        self.dissipation_evaluations += scaled.evaluations.get();
        // Rounding can leave every candidate a hair outside the tolerances: take the closest one.
        let candidate = found.or_else(|| best.map(|(_, c)| c)).ok_or(Squeezed)?;
        solution.twist = scaled.unscale(candidate.q);
        solution.forces = candidate.forces;
        solution.active = candidate.mask;
        solution.dissipation = candidate.value;
        solution.pivot = candidate.pivot;
        self.warm_mask = candidate.mask;
        self.warm_pivot = candidate.pivot;
        self.warm_twist = Some(candidate.q);
        Ok(solution)
    }
}
