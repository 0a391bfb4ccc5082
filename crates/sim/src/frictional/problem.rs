//! The frictional problem of one mode assignment: its rows, the twists that satisfy them (closed
//! form, Newton on an affine set, or the roots of a scalar equation on a line), and the consistency
//! check of a candidate's forces, cones, slips and gaps.

use super::*;

impl Problem<'_> {
    fn scale(&self, a: Twist) -> Twist {
        Twist::new(a.x, a.y, a.z * self.inv_length)
    }

    fn unscale(&self, q: Twist) -> Twist {
        Twist::new(q.x, q.y, q.z * self.inv_length)
    }

    fn evaluate(&self, q: Twist, skip: Option<usize>) -> Evaluation {
        let d = self.support.evaluate_world_without(self.theta, self.unscale(q), skip)?;
        let l = self.length;
        let g = Twist::new(d.gradient.x, d.gradient.y, d.gradient.z / l);
        let w = Matrix3::from_diagonal(&Twist::new(1.0, 1.0, 1.0 / l));
        Some((d.value, g, w * d.hessian * w))
    }

    /// `(D, ∇D)` alone (no Hessian is formed or scaled: the root finding and the checks need none).
    fn gradient(&self, q: Twist, skip: Option<usize>) -> Option<(f64, Twist)> {
        let (value, g) = self.support.value_gradient_world_without(self.theta, self.unscale(q), skip)?;
        Some((value, Twist::new(g.x, g.y, g.z * self.inv_length)))
    }

    /// The pivot rows of foot `k`: the velocity of the foot, scaled.
    fn pivot_rows(&self, k: usize) -> (Twist, Twist) {
        let d = rotation(self.theta) * self.support.feet()[k].0 / self.length;
        (Twist::new(1.0, 0.0, -d.y), Twist::new(0.0, 1.0, d.x))
    }

    fn rows(&self, modes: &Modes) -> Option<Rows> {
        let mut r = Rows {
            e: [Twist::zeros(); 3],
            c: [0.0; 3],
            w: [Twist::zeros(); 3],
            tags: [Generator::PivotX; 3],
            k: 0,
            sliding_friction: false,
        };
        let push = |r: &mut Rows, e: Twist, c: f64, w: Twist, tag: Generator| -> Option<()> {
            if r.k == 3 {
                return None;
            }
            r.e[r.k] = e;
            r.c[r.k] = c;
            r.w[r.k] = w;
            r.tags[r.k] = tag;
            r.k += 1;
            Some(())
        };
        for (i, contact) in self.contacts.iter().enumerate() {
            let an = self.scale(contact.normal);
            let at = self.scale(contact.tangent);
            match modes.modes[i] {
                ContactMode::Separating => {}
                ContactMode::Sticking => {
                    push(&mut r, an, contact.normal_speed, an, Generator::Normal(i as u8))?;
                    push(&mut r, at, contact.tangent_speed, at, Generator::Tangent(i as u8))?;
                }
                mode => {
                    let w = an - at * (mode.slip_sign() * contact.mu);
                    r.sliding_friction |= contact.mu > 0.0;
                    push(&mut r, an, contact.normal_speed, w, Generator::Normal(i as u8))?;
                }
            }
        }
        if let Some(k) = modes.pivot {
            let (px, py) = self.pivot_rows(k);
            push(&mut r, px, 0.0, px, Generator::PivotX)?;
            push(&mut r, py, 0.0, py, Generator::PivotY)?;
        }
        Some(r)
    }

    /// The minimum-norm point of `E q = c`, or `None` when the rows are dependent.
    fn particular(&self, r: &Rows, start: Twist) -> Option<Twist> {
        let residual: [f64; 3] = std::array::from_fn(|i| if i < r.k { r.c[i] - r.e[i].dot(&start) } else { 0.0 });
        let x = gram_solve(&r.e[..r.k], &residual[..r.k])?;
        Some((0..r.k).fold(start, |acc, i| acc + r.e[i] * x[i]))
    }

    /// Every twist that satisfies a mode's equations (before the inequality checks).
    /// With `first_root_only`, a two-row mode returns the root reached from `warm` when there is one
    /// (continuity); otherwise every root on its line. Into `buffers.twists`, with the disc cache and
    /// the continuity slope of `buffers`.
    fn twists(&self, r: &Rows, modes: &Modes, warm: Option<Twist>, first_root_only: bool, buffers: &mut Buffers) {
        let Buffers { disc_cache: cache, slope, twists: out, .. } = buffers;
        if r.k == 0 || r.c[..r.k].iter().all(|&c| c == 0.0) {
            return;
        }
        if r.k == 3 {
            let e = Matrix3::from_rows(&[r.e[0].transpose(), r.e[1].transpose(), r.e[2].transpose()]);
            if independent(&r.e) {
                out.extend(e.try_inverse().map(|inv| (inv * Vector3::new(r.c[0], r.c[1], r.c[2]), None)));
            }
            return;
        }
        if r.k == 2 {
            return self.line_roots(r, modes, warm, first_root_only, slope, out);
        }
        if !r.sliding_friction {
            let Some(q0) = self.particular(r, warm.unwrap_or_else(Twist::zeros)) else { return };
            out.extend(newton_on_affine(|q| self.evaluate(q, modes.pivot), &r.e[..r.k], q0).map(|m| (m.q, None)));
            return;
        }
        // One sliding contact, ∇D(q) ∥ w: the minimiser of D on w · q = 1, scaled onto a_n · q = b_n.
        let Some((q_hat, gradient)) = self.along_wrench(r.w[0], cache) else { return };
        let alpha = r.c[0] / r.e[0].dot(&q_hat);
        if alpha.is_finite() && alpha > 0.0 {
            // ∇D is homogeneous of degree 0: the same at q_hat alpha.
            out.push((q_hat * alpha, gradient));
        }
    }

    /// `argmin D(q) s.t. w · q = 1`; for a uniform disc from the cache of moment-to-force ratios, which
    /// also gives `∇D` there (rotated from the cached one: the disc's `∇D` turns with the twist).
    fn along_wrench(&self, w: Twist, cache: &mut Vec<(f64, Twist, Twist)>) -> Option<(Twist, Option<Twist>)> {
        let solve = |w: Twist| newton_on_affine(|q| self.evaluate(q, None), &[w], w / w.norm_squared()).map(|m| m.q);
        let Support::Disc(_) = self.support else { return solve(w).map(|q| (q, None)) };
        // D is invariant under rotations about the disc's centre: solve for the force along +x.
        let force = w.xy().norm();
        if force == 0.0 {
            return solve(w).map(|q| (q, None));
        }
        let ratio = w.z / force;
        // The ratio of one fingertip's cone edge is the same at every call but for rounding in the
        // moment arm: ratios this close share an answer (its sensitivity to the ratio is O(1)).
        let close = |cached: f64| (cached - ratio).abs() <= SAME_RATIO * (1.0 + ratio.abs());
        let (canonical, gradient) = match cache.iter().find(|(k, _, _)| close(*k)) {
            Some(&(_, q, g)) => (q, g),
            None => {
                let q = solve(Twist::new(1.0, 0.0, ratio))?;
                let (_, g) = self.gradient(q, None)?;
                if cache.len() == DISC_CACHE {
                    cache.remove(0);
                }
                cache.push((ratio, q, g));
                (q, g)
            }
        };
        let (c, s) = (w.x / force, w.y / force);
        let turn = |q: Twist| Twist::new(c * q.x - s * q.y, s * q.x + c * q.y, q.z);
        Some((turn(canonical) / force, Some(turn(gradient))))
    }

    /// The roots of `u · ∇D(q0 + s z) = 0` on the line `E q = c` of a two-row mode, `u ⊥ W`. Without
    /// sliding friction `u = z` and the function is the derivative of the convex `D` along the line:
    /// monotone, with one root, found by the secant method from `warm`.
    fn line_roots(
        &self,
        r: &Rows,
        modes: &Modes,
        warm: Option<Twist>,
        first_root_only: bool,
        slope: &mut Option<f64>,
        roots: &mut Vec<(Twist, Option<Twist>)>,
    ) {
        let Some(q0) = self.particular(r, Twist::zeros()) else { return };
        let z = r.e[0].cross(&r.e[1]);
        let u = r.w[0].cross(&r.w[1]);
        if z.norm() == 0.0 || u.norm() == 0.0 {
            return;
        }
        let (z, u) = (z.normalize(), u.normalize());
        let g0 = |s: f64| self.gradient(q0 + z * s, modes.pivot).map(|(_, grad)| (u.dot(&grad), grad.norm()));
        let scale = q0.norm().max(f64::MIN_POSITIVE);
        if first_root_only || !r.sliding_friction {
            let start = warm.map_or(0.0, |w| z.dot(&(w - q0)));
            // Continuity: the same mode as the last solve, whose slope along its line is a good guess.
            let hint = if first_root_only { slope.take() } else { None };
            if let Some((s, last_slope)) = secant(&g0, start, scale, hint) {
                if first_root_only {
                    *slope = Some(last_slope);
                }
                roots.push((q0 + z * s, None));
                return;
            }
        }
        // s = S tan(phi) maps the whole line onto (−pi/2, pi/2).
        let scale = q0.norm().max(f64::MIN_POSITIVE);
        let at = |phi: f64| g0(scale * phi.tan());
        let half = std::f64::consts::FRAC_PI_2;
        let mut previous: Option<(f64, f64)> = None;
        for j in 0..self.root_samples {
            let phi = -half + std::f64::consts::PI * (j as f64 + 0.5) / self.root_samples as f64;
            let Some((gs, norm)) = at(phi) else {
                previous = None;
                continue;
            };
            if gs.abs() <= STATIONARITY_TOLERANCE * norm {
                roots.push((q0 + z * (scale * phi.tan()), None));
            } else if let Some((phi_a, ga)) = previous.filter(|(_, ga)| ga.signum() != gs.signum() && *ga != 0.0) {
                if let Some(phi_root) = illinois(&at, phi_a, ga, phi, gs) {
                    roots.push((q0 + z * (scale * phi_root.tan()), None));
                }
            }
            previous = Some((phi, gs));
        }
    }

    /// The forces of a twist that satisfies a mode's equations, if the mode is consistent.
    /// `known` is `∇D(q)` when the twist's solver already has it.
    fn check(&self, r: &Rows, modes: &Modes, q: Twist, known: Option<Twist>) -> Option<Candidate> {
        let (value, grad) = match known {
            // D = q · ∇D (Euler), as the disc's own evaluation forms it.
            Some(g) => (q.dot(&g), g),
            None => self.gradient(q, modes.pivot)?,
        };
        // λ from W λ = ∇D in the least-squares sense, then the residual.
        let rhs: [f64; 3] = std::array::from_fn(|i| if i < r.k { r.w[i].dot(&grad) } else { 0.0 });
        let lambda = gram_solve(&r.w[..r.k], &rhs[..r.k])?;
        let fitted = (0..r.k).fold(Twist::zeros(), |acc, i| acc + r.w[i] * lambda[i]);
        if (grad - fitted).norm() > self.slack * EQUILIBRIUM_TOLERANCE * grad.norm().max(1e-300) {
            return None;
        }
        let force_scale = lambda[..r.k].iter().fold(1.0_f64, |a, l| a.max(l.abs()));
        let dual = self.slack * DUAL_TOLERANCE * force_scale;
        let primal = self.slack * PRIMAL_TOLERANCE * self.b_scale;
        let mut normal = [0.0; MAX_CONTACTS];
        let mut pivot_force = Vec2::zeros();
        for (i, tag) in r.tags[..r.k].iter().enumerate() {
            match *tag {
                Generator::Normal(c) => {
                    if lambda[i] < -dual {
                        return None;
                    }
                    normal[c as usize] = lambda[i].max(0.0);
                }
                Generator::Tangent(_) => {}
                Generator::PivotX => pivot_force.x = lambda[i],
                Generator::PivotY => pivot_force.y = lambda[i],
            }
        }
        let mut power = 0.0;
        for (i, tag) in r.tags[..r.k].iter().enumerate() {
            if let Generator::Tangent(c) = *tag {
                let c = c as usize;
                let contact = &self.contacts[c];
                if lambda[i].abs() > contact.mu * normal[c] + dual {
                    return None;
                }
                power += lambda[i] * contact.tangent_speed;
            }
        }
        if let Some(k) = modes.pivot {
            if pivot_force.norm() > self.support.feet()[k].1 * (1.0 + self.slack * DUAL_TOLERANCE) + dual {
                return None;
            }
        }
        for (i, contact) in self.contacts.iter().enumerate() {
            let q_unscaled = self.unscale(q);
            match modes.modes[i] {
                ContactMode::Separating => {
                    if contact.normal.dot(&q_unscaled) - contact.normal_speed < -primal {
                        return None;
                    }
                }
                ContactMode::Sticking => power += normal[i] * contact.normal_speed,
                mode => {
                    let slip = contact.tangent.dot(&q_unscaled) - contact.tangent_speed;
                    if contact.mu > 0.0 && mode.slip_sign() * slip < -primal {
                        return None;
                    }
                    power += normal[i] * (contact.normal_speed - mode.slip_sign() * contact.mu * contact.tangent_speed);
                }
            }
        }
        Some(Candidate { modes: *modes, q, lambda, tags: r.tags, k: r.k, value, power })
    }

    /// Appends the consistent solutions of `modes` to `buffers.found`.
    pub(super) fn solve_modes(&self, modes: &Modes, warm: Option<Twist>, first_root_only: bool, buffers: &mut Buffers) {
        let Some(r) = self.rows(modes) else { return };
        buffers.twists.clear();
        self.twists(&r, modes, warm, first_root_only, buffers);
        for &(q, known) in &buffers.twists {
            buffers.found.extend(self.check(&r, modes, q, known));
        }
    }

    /// Writes the solution of candidate `c` into `s` field by field (no temporary to copy).
    pub(super) fn write_solution(&self, c: &Candidate, ambiguous: bool, s: &mut FrictionalSolution) {
        let twist = self.unscale(c.q);
        s.twist = twist;
        s.normal_forces = [0.0; MAX_CONTACTS];
        s.tangent_forces = [0.0; MAX_CONTACTS];
        s.modes = c.modes.modes;
        s.pivot = c.modes.pivot;
        s.floor_dissipation = c.value;
        s.contact_dissipation = 0.0;
        s.ambiguous = ambiguous;
        for (i, tag) in c.tags[..c.k].iter().enumerate() {
            match *tag {
                Generator::Normal(j) => s.normal_forces[j as usize] = c.lambda[i].max(0.0),
                Generator::Tangent(j) => s.tangent_forces[j as usize] = c.lambda[i],
                _ => {}
            }
        }
        for (i, contact) in self.contacts.iter().enumerate() {
            let mode = c.modes.modes[i];
            if matches!(mode, ContactMode::SlidingPositive | ContactMode::SlidingNegative) {
                let slip = contact.tangent.dot(&twist) - contact.tangent_speed;
                s.tangent_forces[i] = -mode.slip_sign() * contact.mu * s.normal_forces[i];
                s.contact_dissipation += contact.mu * s.normal_forces[i] * slip.abs();
                // A frictionless contact is reported by its actual slip direction.
                if contact.mu == 0.0 && slip < 0.0 {
                    s.modes[i] = ContactMode::SlidingNegative;
                }
            }
        }
    }
}

/// Whether three rows are linearly independent (their unit Gram determinant is not tiny).
fn independent(rows: &[Twist; 3]) -> bool {
    let n: [Twist; 3] = std::array::from_fn(|i| rows[i].normalize());
    n[0].cross(&n[1]).dot(&n[2]).abs() > INDEPENDENCE_TOLERANCE.sqrt()
}

/// Solves `G x = rhs` for the Gram matrix of `rows` (one to three), `None` when they are dependent.
///
/// One and two rows are solved in closed form with the very operations (and roundings) of the 3 × 3
/// cofactor inverse of `G` padded with the identity, without forming the padding.
fn gram_solve(rows: &[Twist], rhs: &[f64]) -> Option<[f64; 3]> {
    let k = rows.len();
    if k == 1 {
        let g00 = rows[0].dot(&rows[0]);
        if g00.is_nan() || g00 <= INDEPENDENCE_TOLERANCE * g00 {
            return None;
        }
        return Some([(1.0 / g00) * rhs[0], 0.0, 0.0]);
    }
    if k == 2 {
        let (g00, g01, g11) = (rows[0].dot(&rows[0]), rows[0].dot(&rows[1]), rows[1].dot(&rows[1]));
        let det = g00 * g11 - g01 * g01;
        if det.is_nan() || det <= INDEPENDENCE_TOLERANCE * (g00 * g11) {
            return None;
        }
        let (i00, i01, i11) = (g11 / det, -g01 / det, g00 / det);
        return Some([i00 * rhs[0] + i01 * rhs[1], i01 * rhs[0] + i11 * rhs[1], 0.0]);
    }
    let mut g = Matrix3::identity();
    for a in 0..k {
        for b in 0..k {
            g[(a, b)] = rows[a].dot(&rows[b]);
        }
    }
    let diag: f64 = (0..k).map(|a| g[(a, a)]).product();
    let det = g.determinant();
    if det.is_nan() || det <= INDEPENDENCE_TOLERANCE * diag {
        return None;
    }
    let x =
        g.try_inverse()? * Vector3::new(rhs[0], rhs.get(1).copied().unwrap_or(0.0), rhs.get(2).copied().unwrap_or(0.0));
    Some([x[0], if k > 1 { x[1] } else { 0.0 }, if k > 2 { x[2] } else { 0.0 }])
}

/// The secant method on `g(s) = 0` from `start`, first stepping by `−g(start) / slope` for a `slope`
/// hint (a Newton step: continuity from the last solve) or else by `1e-3 scale`: the root and the last
/// secant slope once a step moves `s` by less than [`ROOT_STEP_TOLERANCE`] of the line's scale, or
/// once the error the step leaves is predicted to be ten times below that (the residual alone can be
/// small along a flat direction of `D` while `s` is still off), or `None` when it does not get there
/// within [`ROOT_ITERATIONS`] steps.
fn secant(g: &impl Fn(f64) -> Option<(f64, f64)>, start: f64, scale: f64, slope: Option<f64>) -> Option<(f64, f64)> {
    let (mut s0, (mut g0, _)) = (start, g(start)?);
    if g0 == 0.0 {
        return Some((s0, slope.unwrap_or(0.0)));
    }
    let newton = slope.map(|d| -g0 / d).filter(|step| step.is_finite() && *step != 0.0 && step.abs() <= 0.1 * scale);
    let mut s1 = start + newton.unwrap_or(1e-3 * scale);
    // The last two secant steps (not the first one).
    let mut steps: [Option<f64>; 2] = [None, None];
    for _ in 0..ROOT_ITERATIONS {
        let (g1, norm) = g(s1)?;
        let slope = (g1 - g0) / (s1 - s0);
        if g1 == 0.0 {
            return Some((s1, slope));
        }
        let change = g1 - g0;
        if change == 0.0 {
            return (g1.abs() <= STATIONARITY_TOLERANCE * norm).then_some((s1, slope));
        }
        let next = s1 - g1 * (s1 - s0) / change;
        if !next.is_finite() || (next - s1).abs() > 1e3 * scale {
            return None;
        }
        let step = (next - s1).abs();
        let tolerance = ROOT_STEP_TOLERANCE * (scale + s1.abs());
        if step <= tolerance {
            return Some((next, slope));
        }
        // The secant's error obeys e_(n+1) ~ C e_n e_(n-1); with the steps standing in for the errors
        // (superlinear convergence), what this step leaves is about step² / (the step two before). Once
        // that is ten times below the tolerance the next evaluation would only confirm it.
        if let [Some(before), Some(previous)] = steps {
            if step < previous && previous < before && 10.0 * step * step <= tolerance * before {
                return Some((next, slope));
            }
        }
        steps = [steps[1], Some(step)];
        (s0, g0, s1) = (s1, g1, next);
    }
    None
}

/// The Illinois method on `[a, b]` with `f(a) f(b) < 0`, where `f` returns `(value, |∇D|)`: a point
/// with `|value| <= STATIONARITY_TOLERANCE |∇D|` (or the bracket's midpoint once it stops
/// shrinking), or `None` when `f` fails.
fn illinois(f: &impl Fn(f64) -> Option<(f64, f64)>, a: f64, fa: f64, b: f64, fb: f64) -> Option<f64> {
    let mut bracket = Bracket::new(a, fa, b, fb);
    for _ in 0..100 {
        let c = bracket.next();
        let (fc, norm) = f(c)?;
        let (a, b) = (bracket.a, bracket.b);
        if fc.abs() <= STATIONARITY_TOLERANCE * norm || (b - a).abs() <= f64::EPSILON * (1.0 + a.abs()) {
            return Some(c);
        }
        bracket.narrow(c, fc, bracket.on_the_side_of_a(fc));
    }
    Some(bracket.midpoint())
}
