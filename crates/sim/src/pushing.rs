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
//! All twists here are in the world frame with the reference point at the centre of friction.

use crate::friction::Support;
use crate::geometry::Twist;
use nalgebra::{Matrix2, Matrix3, Vector2};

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
}

/// The contacts admit no motion of the object: the fingers squeeze it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the contacts admit no object motion: the object is squeezed")]
pub struct Squeezed;

/// A reusable solver that remembers the last active set and twist to warm-start the next call.
#[derive(Debug, Clone, Default)]
pub struct Solver {
    warm_mask: u32,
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
        let w = Matrix3::from_diagonal(&Twist::new(1.0, 1.0, 1.0 / l));
        Some((d.value, g, w * d.hessian * w))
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
        self.warm_twist = None;
    }

    /// Solves the pushing operation problem for `constraints` on an object whose friction is
    /// `support`, rotated by `theta` in the world.
    pub fn solve(&mut self, constraints: &[Constraint], support: &Support, theta: f64) -> Result<Solution, Squeezed> {
        assert!(constraints.len() <= MAX_CONTACTS, "at most {MAX_CONTACTS} contacts per solve");
        let m = constraints.len();
        let mut solution = Solution { twist: Twist::zeros(), forces: [0.0; MAX_CONTACTS], active: 0, dissipation: 0.0 };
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
        let (euclid_q, euclid_mask, lambda) = min_norm_point(&scaled, self.warm_mask).ok_or(Squeezed)?;
        if rotation_free {
            // min |v| has the same minimiser as min |v|²/2; its multipliers scale by 1/|v|.
            let speed = euclid_q.norm();
            for (force, l) in solution.forces.iter_mut().zip(&lambda).take(m) {
                *force = l / speed;
            }
            solution.twist = scaled.unscale(euclid_q);
            solution.active = euclid_mask;
            solution.dissipation = speed;
            self.warm_mask = euclid_mask;
            self.warm_twist = Some(euclid_q);
            return Ok(solution);
        }
        let start = self.warm_twist.unwrap_or(euclid_q);
        let mut best: Option<(f64, Candidate)> = None;
        let mut try_mask = |mask: u32, solver: &mut Solver| -> Option<Candidate> {
            solver.candidates_tried += 1;
            let candidate = solve_reduced(&scaled, mask, start)?;
            if candidate.kkt_violation <= 0.0 {
                return Some(candidate);
            }
            if best.as_ref().is_none_or(|(v, _)| candidate.kkt_violation < *v) {
                best = Some((candidate.kkt_violation, candidate));
            }
            None
        };
        let mut found = None;
        for mask in [self.warm_mask, euclid_mask] {
            if mask != 0 && mask < (1 << m) && found.is_none() {
                found = try_mask(mask, self);
            }
        }
        if found.is_none() {
            'sizes: for size in 1..=3u32 {
                for mask in 1u32..(1 << m) {
                    if mask.count_ones() != size || mask == self.warm_mask || mask == euclid_mask {
                        continue;
                    }
                    if let Some(c) = try_mask(mask, self) {
                        found = Some(c);
                        break 'sizes;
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
        self.warm_mask = candidate.mask;
        self.warm_twist = Some(candidate.q);
        Ok(solution)
    }
}

#[derive(Clone, Copy)]
struct Candidate {
    q: Twist,
    value: f64,
    forces: [f64; MAX_CONTACTS],
    mask: u32,
    /// `<= 0` when the KKT conditions hold within tolerance, else how far they fail.
    kkt_violation: f64,
}

fn indices(mask: u32) -> ([usize; 3], usize) {
    let mut idx = [0; 3];
    let mut k = 0;
    for i in 0..MAX_CONTACTS {
        if mask & (1 << i) != 0 {
            if k == 3 {
                return (idx, 4);
            }
            idx[k] = i;
            k += 1;
        }
    }
    (idx, k)
}

/// `[f(idx[0]), f(idx[1]), ..]` padded with zeros to three entries.
fn gather(idx: &[usize], f: impl Fn(usize) -> f64) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (o, &i) in out.iter_mut().zip(idx) {
        *o = f(i);
    }
    out
}

/// Solves `G λ = rhs` for the k × k Gram matrix of rows `idx` of `rows`, returning `None` when they
/// are linearly dependent.
fn gram_solve(rows: &[Twist], idx: &[usize], rhs: &[f64]) -> Option<[f64; 3]> {
    match idx.len() {
        1 => {
            let g = rows[idx[0]].norm_squared();
            (g > 0.0).then(|| [rhs[0] / g, 0.0, 0.0])
        }
        2 => {
            let (r0, r1) = (rows[idx[0]], rows[idx[1]]);
            let g = Matrix2::new(r0.dot(&r0), r0.dot(&r1), r0.dot(&r1), r1.dot(&r1));
            if g.determinant() <= INDEPENDENCE_TOLERANCE * g[(0, 0)] * g[(1, 1)] {
                return None;
            }
            let x = g.try_inverse()? * Vector2::new(rhs[0], rhs[1]);
            Some([x[0], x[1], 0.0])
        }
        3 => {
            let a = Matrix3::from_rows(&[rows[idx[0]].transpose(), rows[idx[1]].transpose(), rows[idx[2]].transpose()]);
            let g = a * a.transpose();
            if g.determinant() <= INDEPENDENCE_TOLERANCE * g[(0, 0)] * g[(1, 1)] * g[(2, 2)] {
                return None;
            }
            let x = g.try_inverse()? * Twist::new(rhs[0], rhs[1], rhs[2]);
            Some([x[0], x[1], x[2]])
        }
        _ => None,
    }
}

/// The Euclidean minimum-norm point `argmin |q|² s.t. a_i · q >= b_i` with its active set and
/// multipliers, or `None` when the constraints are infeasible. The `hint` active set is tried first.
fn min_norm_point(p: &Scaled<'_>, hint: u32) -> Option<(Twist, u32, [f64; MAX_CONTACTS])> {
    let m = p.m;
    let check = |mask: u32| -> Option<(Twist, [f64; MAX_CONTACTS])> {
        let (idx, k) = indices(mask);
        if k == 0 || k > 3 {
            return None;
        }
        let idx = &idx[..k];
        let rhs = gather(idx, |i| p.b[i]);
        let lambda = gram_solve(&p.rows, idx, &rhs)?;
        let lambda_scale = lambda[..k].iter().fold(1e-300_f64, |acc, l| acc.max(l.abs()));
        if lambda[..k].iter().any(|&l| l < -DUAL_TOLERANCE * lambda_scale) {
            return None;
        }
        let q = idx.iter().zip(&lambda).fold(Twist::zeros(), |acc, (&i, &l)| acc + p.rows[i] * l);
        if !p.feasible_except(q, mask) {
            return None;
        }
        let mut full = [0.0; MAX_CONTACTS];
        for (&i, &l) in idx.iter().zip(&lambda) {
            full[i] = l.max(0.0);
        }
        Some((q, full))
    };
    if hint != 0 && hint < (1 << m) {
        if let Some((q, l)) = check(hint) {
            return Some((q, hint, l));
        }
    }
    for size in 1..=3u32 {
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

/// Minimises `D` on the affine set `a_i · q = b_i (i in mask)` and checks the full KKT conditions.
fn solve_reduced(p: &Scaled<'_>, mask: u32, start: Twist) -> Option<Candidate> {
    let (idx, k) = indices(mask);
    if k == 0 || k > 3 {
        return None;
    }
    let idx = &idx[..k];
    if idx.iter().all(|&i| p.b[i] <= 0.0) {
        // Power balance D(q*) = Σ f_i b_i > 0 needs a pushing finger among the active ones.
        return None;
    }
    let q = if k == 3 {
        let a =
            Matrix3::from_rows(&[p.rows[idx[0]].transpose(), p.rows[idx[1]].transpose(), p.rows[idx[2]].transpose()]);
        let g = a * a.transpose();
        if g.determinant() <= INDEPENDENCE_TOLERANCE * g[(0, 0)] * g[(1, 1)] * g[(2, 2)] {
            return None;
        }
        a.try_inverse()? * Twist::new(p.b[idx[0]], p.b[idx[1]], p.b[idx[2]])
    } else {
        // Project the start onto the affine set, then Newton in its null space.
        let residual = gather(idx, |i| p.b[i] - p.rows[i].dot(&start));
        let corr = gram_solve(&p.rows, idx, &residual)?;
        let q0 = idx.iter().zip(&corr).fold(start, |acc, (&i, &c)| acc + p.rows[i] * c);
        newton(p, idx, q0)?
    };
    let (value, g, _) = p.evaluate(q)?;
    // Multipliers: Aᵀ f = ∇D in the least-squares sense (exact at a stationary point).
    let rhs = gather(idx, |i| p.rows[i].dot(&g));
    let f = gram_solve(&p.rows, idx, &rhs)?;
    let mut forces = [0.0; MAX_CONTACTS];
    let f_scale = f[..k].iter().fold(1.0_f64, |acc, x| acc.max(x.abs()));
    let mut violation = f64::NEG_INFINITY;
    for (&i, &fi) in idx.iter().zip(&f) {
        forces[i] = fi.max(0.0);
        violation = violation.max(-fi / f_scale - DUAL_TOLERANCE);
    }
    let tol = PRIMAL_TOLERANCE * p.b_scale;
    for j in 0..p.m {
        if mask & (1 << j) == 0 {
            violation = violation.max((p.violation(q, j) - tol) / p.b_scale.max(f64::MIN_POSITIVE));
        }
    }
    Some(Candidate { q, value, forces, mask, kkt_violation: violation })
}

/// Damped Newton on `D(q0 + Z y)` where the columns of Z span the null space of the rows `idx`.
fn newton(p: &Scaled<'_>, idx: &[usize], q0: Twist) -> Option<Twist> {
    let rows = gather_rows(&p.rows, idx);
    newton_on_affine(|q| p.evaluate(q), &rows[..idx.len()], q0)
}

fn gather_rows(rows: &[Twist], idx: &[usize]) -> [Twist; 3] {
    let mut out = [Twist::zeros(); 3];
    for (o, &i) in out.iter_mut().zip(idx) {
        *o = rows[i];
    }
    out
}

/// A dissipation evaluation `(D, ∇D, ∇²D)` in scaled coordinates, `None` at `q = 0`.
pub(crate) type Evaluation = Option<(f64, Twist, Matrix3<f64>)>;

/// Damped Newton on `D(q0 + Z y)`, where the columns of Z span the null space of `rows` (one or two)
/// and `q0` lies on the affine set: the minimiser of a convex `D` on it.
pub(crate) fn newton_on_affine(evaluate: impl Fn(Twist) -> Evaluation, rows: &[Twist], q0: Twist) -> Option<Twist> {
    let z: [Twist; 2] = match rows.len() {
        1 => {
            let a = rows[0].normalize();
            let pick = if a.x.abs() < 0.6 { Twist::x() } else { Twist::y() };
            let z1 = a.cross(&pick).normalize();
            [z1, a.cross(&z1)]
        }
        2 => [rows[0].cross(&rows[1]).normalize(), Twist::zeros()],
        _ => return None,
    };
    let dims = 3 - rows.len();
    let mut q = q0;
    let (mut value, mut g, mut h) = evaluate(q)?;
    for _ in 0..MAX_NEWTON_ITERATIONS {
        let gz = Vector2::new(z[0].dot(&g), z[1].dot(&g));
        if gz.norm() <= STATIONARITY_TOLERANCE * g.norm().max(1e-300) {
            return Some(q);
        }
        let hz = |i: usize, j: usize| z[i].dot(&(h * z[j]));
        let step_y = if dims == 1 {
            let c = hz(0, 0);
            Vector2::new(if c > 0.0 { -gz[0] / c } else { -gz[0] * q.norm() / g.norm() }, 0.0)
        } else {
            let hm = Matrix2::new(hz(0, 0), hz(0, 1), hz(1, 0), hz(1, 1));
            match hm.cholesky() {
                Some(ch) => -ch.solve(&gz),
                None => -gz * (q.norm() / g.norm()),
            }
        };
        let step = z[0] * step_y[0] + z[1] * step_y[1];
        let slope = gz.dot(&step_y);
        if -slope <= NEWTON_FULL_STEP * value {
            // The predicted decrease is below the rounding of D itself, so no line search can verify
            // it; this close to the minimiser the full Newton step converges quadratically.
            let trial = q + step;
            let Some((v, gt, ht)) = evaluate(trial) else { return Some(q) };
            q = trial;
            value = v;
            g = gt;
            h = ht;
            continue;
        }
        let mut t = 1.0;
        let mut accepted = None;
        for _ in 0..40 {
            let trial = q + step * t;
            if let Some((v, gt, ht)) = evaluate(trial) {
                if v <= value + 1e-4 * t * slope {
                    accepted = Some((trial, v, gt, ht));
                    break;
                }
            }
            t *= 0.5;
        }
        match accepted {
            Some((qn, v, gn, hn)) => {
                q = qn;
                value = v;
                g = gn;
                h = hn;
            }
            // No decrease is possible at this precision: q is as stationary as rounding allows.
            None => return Some(q),
        }
    }
    Some(q)
}
