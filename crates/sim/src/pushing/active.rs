//! The active-set machinery of the pushing problem: candidate active sets and their KKT checks, the
//! minimum-norm point of rotation-free rows, the reduced problems on an active set (Newton on the
//! affine set), and the pivots about a foot of a point support.

use super::*;

/// What a candidate of [`Solver::solve`] assumes about the optimum.
#[derive(Clone, Copy)]
pub(super) enum Kind {
    /// `D` is smooth there and these constraints hold with equality.
    Smooth(u32),
    /// As `Smooth`, with Newton's method started at this twist.
    SmoothFrom(u32, Twist),
    /// This foot of a point support stands still there.
    Pivot(usize),
}

#[derive(Clone, Copy)]
pub(super) struct Candidate {
    pub(super) q: Twist,
    pub(super) value: f64,
    pub(super) forces: [f64; MAX_CONTACTS],
    pub(super) mask: u32,
    /// The foot that stands still, for a pivot candidate.
    pub(super) pivot: Option<usize>,
    /// `<= 0` when the KKT conditions hold within tolerance, else how far they fail.
    pub(super) kkt_violation: f64,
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
pub(super) fn min_norm_point(p: &Scaled<'_>, hint: u32) -> Option<(Twist, u32, [f64; MAX_CONTACTS])> {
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
pub(super) fn solve_reduced(p: &Scaled<'_>, mask: u32, start: Twist) -> Option<Candidate> {
    let (idx, k) = indices(mask);
    if k == 0 || k > 3 {
        return None;
    }
    let idx = &idx[..k];
    if idx.iter().all(|&i| p.b[i] <= 0.0) {
        // Power balance D(q*) = Σ f_i b_i > 0 needs a pushing finger among the active ones.
        return None;
    }
    // The minimiser with `D` and `∇D` there: Newton's last evaluation, which is at that very point.
    let Minimiser { q, value, gradient: g } = if k == 3 {
        let a =
            Matrix3::from_rows(&[p.rows[idx[0]].transpose(), p.rows[idx[1]].transpose(), p.rows[idx[2]].transpose()]);
        let g = a * a.transpose();
        if g.determinant() <= INDEPENDENCE_TOLERANCE * g[(0, 0)] * g[(1, 1)] * g[(2, 2)] {
            return None;
        }
        let q = a.try_inverse()? * Twist::new(p.b[idx[0]], p.b[idx[1]], p.b[idx[2]]);
        let (value, gradient) = p.value_gradient(q)?;
        Minimiser { q, value, gradient }
    } else {
        // Project the start onto the affine set, then Newton in its null space.
        let residual = gather(idx, |i| p.b[i] - p.rows[i].dot(&start));
        let corr = gram_solve(&p.rows, idx, &residual)?;
        let q0 = idx.iter().zip(&corr).fold(start, |acc, (&i, &c)| acc + p.rows[i] * c);
        let mut m = newton(p, idx, q0)?;
        if !p.support.is_smooth() {
            // Next to a foot's kink D's curvature jumps by orders of magnitude over a short distance,
            // and a damped Newton method creeps there: it resumes from where it stopped while that
            // still moves it, up to FEET_NEWTON_RESTARTS times.
            for _ in 0..FEET_NEWTON_RESTARTS {
                let reduced = reduced_gradient(&p.rows, idx, m.gradient);
                if reduced <= FEET_EQUILIBRIUM_TOLERANCE * m.gradient.norm() {
                    break;
                }
                let next = newton(p, idx, m.q)?;
                if next.q == m.q {
                    break;
                }
                m = next;
            }
        }
        m
    };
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
    if !p.support.is_smooth() {
        // Next to a foot's kink the reduced Newton method can stop short of stationarity: the forces
        // must balance ∇D itself, not only in the least-squares sense.
        let fitted = idx.iter().zip(&f).fold(Twist::zeros(), |acc, (&i, &fi)| acc + p.rows[i] * fi);
        violation = violation.max((g - fitted).norm() / g.norm().max(f64::MIN_POSITIVE) - FEET_EQUILIBRIUM_TOLERANCE);
    }
    let tol = PRIMAL_TOLERANCE * p.b_scale;
    for j in 0..p.m {
        if mask & (1 << j) == 0 {
            violation = violation.max((p.violation(q, j) - tol) / p.b_scale.max(f64::MIN_POSITIVE));
        }
    }
    Some(Candidate { q, value, forces, mask, pivot: None, kkt_violation: violation })
}

/// Where to start the smooth candidate next to foot `k`'s kink when the pivot about it fails only
/// because the foot would need more than its weight `w` to stay still (with one constraint held):
/// with `p` the foot force the pivot would need, every direction `e` in the held constraint's plane
/// with `B e ∥ p` lowers `D` at the kink at the rate `(w − |p|) |B e|`, so the optimum lies that way.
/// The start moves the foot by the fraction `(|p| − w) / |p|` of the twist's size along it.
pub(super) fn off_kink(p: &Scaled<'_>, k: usize) -> Option<(u32, Twist)> {
    let c = solve_pivot(p, k)?;
    if c.mask.count_ones() != 1 || c.kkt_violation <= 0.0 {
        return None;
    }
    let i = c.mask.trailing_zeros() as usize;
    let g = gradient_without_foot(p, c.q, k)?;
    kink_start(p, k, i, c.q, c.forces[i], g).map(|from| (c.mask, from))
}

/// [`off_kink`] on constraint `i`'s plane alone, whatever the other constraints say of the pivot: the
/// twist turning about foot `k` that holds constraint `i`, with the force `f_i` that balances the
/// moment about the foot. Damped Newton on that plane can stop at foot `k`'s kink when the smooth
/// optimum lies just off it and the pivot itself violates another constraint (so that [`off_kink`]
/// has no pivot to start from): this start is on the optimum's side of the kink.
pub(super) fn off_kink_on(p: &Scaled<'_>, k: usize, i: usize) -> Option<Twist> {
    let (_, c) = pivot_axis(p, k);
    let alpha = p.rows[i].dot(&c);
    if alpha == 0.0 || p.b[i] <= 0.0 {
        return None;
    }
    let q = c * (p.b[i] / alpha);
    let g = gradient_without_foot(p, q, k)?;
    let f = g.dot(&c) / alpha;
    if f < 0.0 {
        return None;
    }
    kink_start(p, k, i, q, f, g)
}

/// Foot `k` relative to the centre of friction (world frame, divided by the footprint radius) and the
/// scaled twist `c = [d_y, −d_x, 1]` of a unit turn about it.
fn pivot_axis(p: &Scaled<'_>, k: usize) -> (crate::geometry::Vec2, Twist) {
    let d = crate::geometry::rotation(p.theta) * p.support.feet()[k].0 / p.length;
    (d, Twist::new(d.y, -d.x, 1.0))
}

/// `∇D` at the scaled twist `q` of every foot but `k` (in scaled coordinates).
fn gradient_without_foot(p: &Scaled<'_>, q: Twist, k: usize) -> Option<Twist> {
    let dis = p.support.gradient_world_without(p.theta, p.unscale(q), Some(k))?;
    Some(Twist::new(dis.gradient.x, dis.gradient.y, dis.gradient.z / p.length))
}

/// The start next to foot `k`'s kink from the pivot `q` about it that holds constraint `i` with force
/// `f_i`, where the other feet's gradient is `g` (see [`off_kink`]), or `None` when the foot's weight
/// can hold the pivot.
fn kink_start(p: &Scaled<'_>, k: usize, i: usize, q: Twist, f_i: f64, g: Twist) -> Option<Twist> {
    let weight = p.support.feet()[k].1;
    let force = (p.rows[i] * f_i - g).xy();
    if force.norm() <= weight {
        return None;
    }
    let (d, _) = pivot_axis(p, k);
    let m = Matrix3::from_rows(&[
        p.rows[i].transpose(),
        Twist::new(1.0, 0.0, -d.y).transpose(),
        Twist::new(0.0, 1.0, d.x).transpose(),
    ]);
    let dir = force.normalize();
    let e = m.try_inverse()? * Twist::new(0.0, dir.x, dir.y);
    let size = q.norm() * (force.norm() - weight) / force.norm();
    // B e = the unit direction: the foot's velocity becomes `size` along it.
    Some(q + e * size)
}

/// The candidate that foot `k` of a point support stands still: the object turns about the foot,
/// `q~ = s c` with `c = [d_y / L, −d_x / L, 1]` (`d` the foot relative to the centre of friction, world
/// frame), where `D(s c) = |s| D(c)` is least at the feasible `s` nearest 0. It is the optimum when
/// forces `f >= 0` on the constraints held there and a force `p` at the foot with `|p| <= w_k` balance
/// the other feet's `∇D`: `Σ f_i a_i − ∇D_(−k) = Bᵀ p` (`B` the foot's velocity map, whose image is
/// the plane `⊥ c`). The best such `f` is found exactly over the held constraints' supports of one to
/// three (Carathéodory in that plane), so a degenerate corner is not missed.
pub(super) fn solve_pivot(p: &Scaled<'_>, k: usize) -> Option<Candidate> {
    let weight = p.support.feet()[k].1;
    let (_, c) = pivot_axis(p, k);
    let tol = PRIMAL_TOLERANCE * p.b_scale;
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut alpha = [0.0; MAX_CONTACTS];
    for ((a, row), &b) in alpha.iter_mut().zip(&p.rows).zip(&p.b).take(p.m) {
        *a = row.dot(&c);
        if *a > 0.0 {
            lo = lo.max(b / *a);
        } else if *a < 0.0 {
            hi = hi.min(b / *a);
        } else if b > tol {
            return None;
        }
    }
    let s = if lo > 0.0 {
        lo
    } else if hi < 0.0 {
        hi
    } else {
        return None;
    };
    if lo > hi && (lo - hi) * alpha.iter().take(p.m).fold(0.0_f64, |a, x| a.max(x.abs())) > tol {
        return None;
    }
    let q = c * s;
    let (value, g) = {
        p.evaluations.set(p.evaluations.get() + 1);
        let dis = p.support.gradient_world_without(p.theta, p.unscale(q), Some(k))?;
        (dis.value, Twist::new(dis.gradient.x, dis.gradient.y, dis.gradient.z / p.length))
    };
    let mut held = [0usize; 3];
    let mut n_held = 0;
    let mut violation = f64::NEG_INFINITY;
    for j in 0..p.m {
        let slack = p.rows[j].dot(&q) - p.b[j];
        if slack <= tol {
            if n_held == 3 {
                // More than three constraints through one point of the pivot line: Carathéodory
                // needs only three of them; the first three held are those tried.
                continue;
            }
            held[n_held] = j;
            n_held += 1;
        }
        violation = violation.max((-slack - tol) / p.b_scale.max(f64::MIN_POSITIVE));
    }
    // The forces must satisfy Σ f_i alpha_i = g · c (the moment balance about the foot); among those,
    // the least |P(Σ f_i a_i − g)| (P the force part) is the foot's least force.
    let e = g.dot(&c);
    let foot_force = |f: &[f64; 3]| {
        let r = (0..n_held).fold(-g, |acc, i| acc + p.rows[held[i]] * f[i]);
        r.xy().norm()
    };
    let mut best: Option<(f64, [f64; 3])> = None;
    let mut consider = |f: [f64; 3]| {
        if f.iter().all(|&x| x >= 0.0) {
            let force = foot_force(&f);
            if best.is_none_or(|(b, _)| force < b) {
                best = Some((force, f));
            }
        }
    };
    for i in 0..n_held {
        let a = alpha[held[i]];
        if a != 0.0 {
            let mut f = [0.0; 3];
            f[i] = e / a;
            consider(f);
        }
    }
    for i in 0..n_held {
        for j in i + 1..n_held {
            // f_i = t, f_j = (e − t alpha_i) / alpha_j: the force residual is affine in t.
            let (ai, aj) = (alpha[held[i]], alpha[held[j]]);
            if aj == 0.0 {
                continue;
            }
            let base = (p.rows[held[j]] * (e / aj) - g).xy();
            let dir = (p.rows[held[i]] - p.rows[held[j]] * (ai / aj)).xy();
            let dd = dir.norm_squared();
            if dd == 0.0 {
                continue;
            }
            let t = -base.dot(&dir) / dd;
            let mut f = [0.0; 3];
            f[i] = t;
            f[j] = (e - t * ai) / aj;
            consider(f);
        }
    }
    if n_held == 3 {
        // A zero foot force: P(Σ f_i a_i) = P g and Σ f_i alpha_i = e.
        let m = Matrix3::from_rows(&[
            Twist::new(p.rows[held[0]].x, p.rows[held[1]].x, p.rows[held[2]].x).transpose(),
            Twist::new(p.rows[held[0]].y, p.rows[held[1]].y, p.rows[held[2]].y).transpose(),
            Twist::new(alpha[held[0]], alpha[held[1]], alpha[held[2]]).transpose(),
        ]);
        if let Some(inv) = m.try_inverse() {
            let f = inv * Twist::new(g.x, g.y, e);
            consider([f[0], f[1], f[2]]);
        }
    }
    let (force, f) = best?;
    violation = violation.max(force / weight - 1.0 - DUAL_TOLERANCE);
    let mut forces = [0.0; MAX_CONTACTS];
    let mut mask = 0;
    for i in 0..n_held {
        forces[held[i]] = f[i];
        mask |= 1 << held[i];
    }
    Some(Candidate { q, value, forces, mask, pivot: Some(k), kkt_violation: violation })
}

/// The norm of `g`'s part orthogonal to the rows `idx` (one to three): `D`'s gradient on their affine
/// set, zero at its minimiser.
fn reduced_gradient(rows: &[Twist], idx: &[usize], g: Twist) -> f64 {
    let rhs = gather(idx, |i| rows[i].dot(&g));
    let Some(f) = gram_solve(rows, idx, &rhs) else { return f64::INFINITY };
    let fitted = idx.iter().zip(&f).fold(Twist::zeros(), |acc, (&i, &fi)| acc + rows[i] * fi);
    (g - fitted).norm()
}

/// Damped Newton on `D(q0 + Z y)` where the columns of Z span the null space of the rows `idx`.
fn newton(p: &Scaled<'_>, idx: &[usize], q0: Twist) -> Option<Minimiser> {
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

/// Where [`newton_on_affine`] stopped, with the evaluation it last made there, so that a caller who
/// needs `D` or `∇D` at the minimiser (for its multipliers) does not evaluate the floor again.
pub(crate) struct Minimiser {
    pub q: Twist,
    pub value: f64,
    pub gradient: Twist,
}

/// Damped Newton on `D(q0 + Z y)`, where the columns of Z span the null space of `rows` (one or two)
/// and `q0` lies on the affine set: the minimiser of a convex `D` on it.
pub(crate) fn newton_on_affine(evaluate: impl Fn(Twist) -> Evaluation, rows: &[Twist], q0: Twist) -> Option<Minimiser> {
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
            return Some(Minimiser { q, value, gradient: g });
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
            let Some((v, gt, ht)) = evaluate(trial) else { return Some(Minimiser { q, value, gradient: g }) };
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
            None => return Some(Minimiser { q, value, gradient: g }),
        }
    }
    Some(Minimiser { q, value, gradient: g })
}
