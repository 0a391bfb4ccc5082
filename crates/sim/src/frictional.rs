//! The pushing operation problem with frictional fingertips and point supports: the object twist `q`
//! and contact forces when each finger–object contact obeys Coulomb's law with coefficient `mu_c`,
//! and when the floor's pressure sits on feet.
//!
//! A contact force is `f_n n + f_t t` (`t = J n`) with `f_n >= 0` and `|f_t| <= mu_c f_n`; each contact
//! either separates (no force, `a_n · q >= b_n`), sticks (no relative motion: `a_n · q = b_n` and
//! `a_t · q = b_t`, force anywhere in the cone) or slides (`a_n · q = b_n`, slip
//! `s = a_t · q − b_t != 0`, force on the cone edge `f_t = −mu_c f_n sign(s)`). With the floor's exact
//! friction wrench `∇D(q)` this is a nonlinear complementarity problem. It is no longer the convex
//! programme of [`crate::pushing`]: a sliding contact's force leaves its constraint's normal (the
//! friction law is non-associated), so it may have several consistent solutions or none.
//!
//! # How it is solved
//!
//! By mode enumeration. An assignment of modes (and, for a point support, of at most one foot that
//! stands still: a pivot, whose floor force is a free 2-vector of norm at most its weight) gives `k`
//! equality rows `E q = c` and `k` force generators `W`, and the conditions `E q = c`,
//! `∇D(q) = W λ`. For `k <= 3`:
//! - `k = 3`: `q = E⁻¹ c`, then `λ = W⁻¹ ∇D(q)`;
//! - no sliding friction (`W = E`): the convex minimisation of `D` on `E q = c`, by Newton;
//! - one sliding contact (`k = 1`): `∇D(q) ∥ w` is the convex problem `min D s.t. w · q = 1`, scaled
//!   onto `a_n · q = b_n` (a uniform disc's answer depends only on the wrench's moment-to-force ratio,
//!   so it is cached);
//! - two rows with sliding friction (`k = 2`): a scalar equation along the line `E q = c`, whose roots
//!   are bracketed on a compactified parameter and refined by the Illinois method (Newton from the
//!   previous step's root first).
//!
//! A candidate is consistent when every force, cone, slip direction and separating gap checks out
//! within the tolerances of [`crate::pushing`].
//!
//! # Which solution
//!
//! Quasi-static rigid bodies with Coulomb friction can be ambiguous or inconsistent (Mason and Wang,
//! 1988; Erdmann, 1994). The resolution here is, in order:
//! 1. **continuity**: the previous call's mode is kept while it stays consistent (the mode reached
//!    continuously, as in the time-stepping schemes of Stewart and Trinkle, 1996);
//! 2. otherwise every mode is tried and, among the consistent solutions, the one of **least power**
//!    delivered by the hand (Peshkin and Sanderson's minimum power principle, which for `mu_c = 0` is
//!    the convex programme's unique optimum) is taken, and the call is reported as ambiguous when
//!    several distinct twists were consistent;
//! 3. when none is consistent, the claim that the fingers' friction cones lock the object is checked
//!    before it is made: the frictionless problem at the same state must admit a motion (else the
//!    object is squeezed, [`Blocked::Squeezed`]), and a second, cold enumeration of every mode with
//!    every consistency tolerance `CONFIRM_SLACK` (100) times looser and a four times finer root
//!    search must find nothing either. Only then is the object **wedged** ([`Blocked::Wedged`]); a
//!    mode the confirmation finds (a state on the boundary between modes, where the strict checks fail
//!    by rounding) is the solution.
//!
//! Frictionless contacts (every `mu_c = 0`) skip all of this: their problem is the convex programme of
//! [`crate::pushing`] on any support, solved exactly there (pivots about a point support's feet
//! included), and it is never wedged.
//!
//! Every quantity is rate independent: scaling all contact speeds scales `q` and leaves the forces.

use crate::friction::Support;
use crate::geometry::{Twist, Vec2, rotation};
use crate::illinois::Bracket;
use crate::pushing::{
    self, Constraint, DUAL_TOLERANCE, Evaluation, MAX_CONTACTS, PRIMAL_TOLERANCE, STATIONARITY_TOLERANCE,
    newton_on_affine,
};
use nalgebra::{Matrix3, Vector3};

/// A candidate's forces satisfy `∇D = W λ` when the residual is below this fraction of `|∇D|`.
pub const EQUILIBRIUM_TOLERANCE: f64 = 1e-8;
/// Points at which the scalar equation of a two-row mode is sampled to bracket its roots.
const ROOT_SAMPLES: usize = 16;
/// How much looser than the strict checks the confirming enumeration of a suspected wedge is (every
/// consistency tolerance times this), and how many times more finely it samples a two-row mode's
/// line for roots: a state on the boundary between modes (a force exactly on its cone's edge, a
/// foot carrying exactly the others' weight) has candidates that fail the strict checks by rounding,
/// and they pass these; a true wedge fails every mode by a margin of order one.
const CONFIRM_SLACK: f64 = 100.0;
/// See [`CONFIRM_SLACK`].
const CONFIRM_ROOT_REFINEMENT: usize = 4;
/// Secant iterations on the scalar equation from the previous root before bracketing instead.
const ROOT_ITERATIONS: usize = 20;
/// A secant step shorter than this fraction of the line's scale has converged.
const ROOT_STEP_TOLERANCE: f64 = 1e-13;
/// Rows whose Gram determinant (of unit rows) is below this are linearly dependent.
const INDEPENDENCE_TOLERANCE: f64 = 1e-12;
/// Two consistent twists closer than this (relative to the larger) are one solution.
const SAME_SOLUTION: f64 = 1e-7;
/// Cached answers of the disc's one-sliding-contact problem.
const DISC_CACHE: usize = 8;
/// Moment-to-force ratios (scaled, dimensionless) closer than this share a cached answer.
const SAME_RATIO: f64 = 1e-13;

/// One finger–object contact of the frictional problem (world frame, moments about the centre of
/// friction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerContact {
    /// The caller's key of this contact (e.g. the finger), by which the previous call's mode is found.
    pub id: usize,
    /// `a_n = [n; (x_C − x_O) × n]`, `n` into the object.
    pub normal: Twist,
    /// `a_t = [t; (x_C − x_O) × t]` with `t = J n`.
    pub tangent: Twist,
    /// `b_n`: the fingertip surface's velocity at the contact along `n` (m/s).
    pub normal_speed: f64,
    /// `b_t`: the fingertip surface's velocity at the contact along `t` (m/s).
    pub tangent_speed: f64,
    /// The Coulomb coefficient `mu_c >= 0` between fingertip and object.
    pub mu: f64,
}

impl FingerContact {
    /// The frictionless constraint of this contact.
    pub fn constraint(&self) -> Constraint {
        Constraint { a: self.normal, b: self.normal_speed }
    }
}

/// What a contact does in a solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum ContactMode {
    /// No force; the finger may move away.
    #[default]
    Separating,
    /// No relative motion at the contact; the force anywhere in the friction cone.
    Sticking,
    /// The object slips along `+t` relative to the fingertip (friction along `−t`).
    SlidingPositive,
    /// The object slips along `−t` relative to the fingertip (friction along `+t`).
    SlidingNegative,
}

impl ContactMode {
    /// The lowercase name used in JSON.
    pub fn name(self) -> &'static str {
        match self {
            ContactMode::Separating => "separating",
            ContactMode::Sticking => "sticking",
            ContactMode::SlidingPositive | ContactMode::SlidingNegative => "sliding",
        }
    }

    fn slip_sign(self) -> f64 {
        match self {
            ContactMode::SlidingNegative => -1.0,
            _ => 1.0,
        }
    }
}

/// A mode assignment: every contact's mode and at most one pivoting foot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Modes {
    modes: [ContactMode; MAX_CONTACTS],
    pivot: Option<usize>,
}

/// The solution of one frictional pushing problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionalSolution {
    /// The object twist (world frame, at the centre of friction).
    pub twist: Twist,
    /// Normal force magnitudes `f_n` in units of `mu N`, one per contact.
    pub normal_forces: [f64; MAX_CONTACTS],
    /// Tangential forces `f_t` (along `t = J n`) in units of `mu N`.
    pub tangent_forces: [f64; MAX_CONTACTS],
    /// Each contact's mode; sliding and sticking contacts carry force.
    pub modes: [ContactMode; MAX_CONTACTS],
    /// The foot of a point support that stands still (the object pivots about it), if any.
    pub pivot: Option<usize>,
    /// The floor's dissipation rate `D(q)` in units of `mu N` (m/s).
    pub floor_dissipation: f64,
    /// The power dissipated by sliding at the fingertips, `Σ mu_c f_n |s|` (units of `mu N` m/s).
    pub contact_dissipation: f64,
    /// Whether several distinct consistent solutions were found (the least-power one was taken).
    pub ambiguous: bool,
}

impl FrictionalSolution {
    /// The object at rest with every contact separating (what no pushing finger gives).
    pub const AT_REST: FrictionalSolution = FrictionalSolution {
        twist: Twist::new(0.0, 0.0, 0.0),
        normal_forces: [0.0; MAX_CONTACTS],
        tangent_forces: [0.0; MAX_CONTACTS],
        modes: [ContactMode::Separating; MAX_CONTACTS],
        pivot: None,
        floor_dissipation: 0.0,
        contact_dissipation: 0.0,
        ambiguous: false,
    };
}

/// Why the hand cannot move as commanded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Blocked {
    /// Even frictionless contacts would admit no motion: the object is squeezed.
    #[error("the contacts admit no object motion: the object is squeezed")]
    Squeezed,
    /// Frictionless contacts would let the object move, but no consistent frictional mode exists: the
    /// friction cones lock it (wedging).
    #[error("the friction cones lock the object: it is wedged")]
    Wedged,
}

/// The last solution's modes by contact id, its pivot foot and its scaled twist.
type WarmStart = (Vec<(usize, ContactMode)>, Option<usize>, Twist);

/// A reusable frictional solver that remembers the last mode and twist (continuity).
#[derive(Debug, Clone, Default)]
pub struct FrictionalSolver {
    /// The last solution's modes by contact id, its pivot and its (scaled) twist.
    warm: Option<WarmStart>,
    buffers: Buffers,
    /// The convex programme's solver, for contacts that are all frictionless.
    frictionless: pushing::Solver,
    /// Calls that had to enumerate every mode.
    pub enumerations: u64,
    /// Calls that found several consistent solutions.
    pub ambiguous: u64,
    /// Calls whose strict enumeration found no mode although the frictionless problem moves the
    /// object, so that the confirming enumeration ran.
    pub confirmations: u64,
    /// Confirmations that found a consistent mode after all (the state sat on a boundary between
    /// modes): solved, not wedged.
    pub unconfirmed: u64,
}

/// Storage reused between calls (no allocation per solve).
#[derive(Debug, Clone, Default)]
struct Buffers {
    /// `(moment-to-force ratio, minimiser for a unit force along +x, ∇D there)` of a uniform disc.
    disc_cache: Vec<(f64, Twist, Twist)>,
    /// A mode's twists, each with `∇D` there when it is already known (scaled coordinates).
    twists: Vec<(Twist, Option<Twist>)>,
    /// The secant slope `dg/ds` at the last continuity solve's root of a two-row mode: the next
    /// continuity solve of that mode takes its first step as a Newton step with it.
    slope: Option<f64>,
    found: Vec<Candidate>,
    /// The frictionless constraints of the contacts.
    constraints: Vec<Constraint>,
}

/// The problem in scaled coordinates `q~ = [v, omega L]` (as in [`crate::pushing`]).
struct Problem<'a> {
    contacts: &'a [FingerContact],
    support: &'a Support,
    theta: f64,
    length: f64,
    /// `1 / length`: every evaluation scales by it twice, and a product does not wait like a division.
    inv_length: f64,
    b_scale: f64,
    /// The factor on every consistency tolerance (1, or [`CONFIRM_SLACK`] when confirming a wedge).
    slack: f64,
    /// Samples of a two-row mode's line when its roots are bracketed.
    root_samples: usize,
}

/// What a multiplier is; contacts by index (`u8`: a candidate stays small enough to copy inline).
#[derive(Debug, Clone, Copy)]
enum Generator {
    Normal(u8),
    Tangent(u8),
    PivotX,
    PivotY,
}

/// A mode's rows: `E q = c` and the generators `W`, at most three.
struct Rows {
    e: [Twist; 3],
    c: [f64; 3],
    w: [Twist; 3],
    tags: [Generator; 3],
    k: usize,
    sliding_friction: bool,
}

#[derive(Debug, Clone, Copy)]
struct Candidate {
    modes: Modes,
    q: Twist,
    lambda: [f64; 3],
    /// What each multiplier of `lambda` is (the first `k`).
    tags: [Generator; 3],
    k: usize,
    value: f64,
    power: f64,
}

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
            out.extend(newton_on_affine(|q| self.evaluate(q, modes.pivot), &r.e[..r.k], q0).map(|q| (q, None)));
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
        let solve = |w: Twist| newton_on_affine(|q| self.evaluate(q, None), &[w], w / w.norm_squared());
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
    fn solve_modes(&self, modes: &Modes, warm: Option<Twist>, first_root_only: bool, buffers: &mut Buffers) {
        let Some(r) = self.rows(modes) else { return };
        buffers.twists.clear();
        self.twists(&r, modes, warm, first_root_only, buffers);
        for &(q, known) in &buffers.twists {
            buffers.found.extend(self.check(&r, modes, q, known));
        }
    }

    /// Writes the solution of candidate `c` into `s` field by field (no temporary to copy).
    fn write_solution(&self, c: &Candidate, ambiguous: bool, s: &mut FrictionalSolution) {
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

impl FrictionalSolver {
    /// A solver with no warm start.
    pub fn new() -> Self {
        FrictionalSolver::default()
    }

    /// Forgets the warm start (use between unrelated problems).
    pub fn reset(&mut self) {
        self.warm = None;
        self.frictionless.reset();
    }

    /// Solves the frictional pushing problem for `contacts` on an object whose friction is `support`,
    /// rotated by `theta` in the world.
    pub fn solve(
        &mut self,
        contacts: &[FingerContact],
        support: &Support,
        theta: f64,
    ) -> Result<FrictionalSolution, Blocked> {
        let mut out = FrictionalSolution::AT_REST;
        self.solve_into(contacts, support, theta, &mut out).map(|()| out)
    }

    /// [`FrictionalSolver::solve`] writing the solution into `out` (a solution is a few hundred bytes:
    /// a caller that solves in a loop keeps one instead of moving each through a `Result`). `out` is
    /// left as it was when the hand is blocked.
    pub fn solve_into(
        &mut self,
        contacts: &[FingerContact],
        support: &Support,
        theta: f64,
        out: &mut FrictionalSolution,
    ) -> Result<(), Blocked> {
        assert!(contacts.len() <= MAX_CONTACTS, "at most {MAX_CONTACTS} contacts per solve");
        if contacts.iter().all(|c| c.mu == 0.0) {
            return self.solve_frictionless(contacts, support, theta, out);
        }
        let problem = Problem {
            contacts,
            support,
            theta,
            length: support.radius(),
            inv_length: 1.0 / support.radius(),
            b_scale: contacts.iter().map(|c| c.normal_speed.abs().max(c.tangent_speed.abs())).fold(0.0, f64::max),
            slack: 1.0,
            root_samples: ROOT_SAMPLES,
        };
        if contacts.iter().all(|c| c.normal_speed <= 0.0) {
            // No finger pushes: standing still is consistent with every contact separating.
            self.warm = None;
            *out = FrictionalSolution::AT_REST;
            return Ok(());
        }
        let warm_twist = self.warm.as_ref().map(|w| w.2);
        if let Some((previous, pivot, q)) = &self.warm {
            let mut modes = Modes { modes: [ContactMode::Separating; MAX_CONTACTS], pivot: *pivot };
            for (m, c) in modes.modes.iter_mut().zip(contacts) {
                *m = previous.iter().find(|(id, _)| *id == c.id).map_or(ContactMode::Separating, |p| p.1);
            }
            self.buffers.found.clear();
            problem.solve_modes(&modes, Some(*q), true, &mut self.buffers);
            if let Some(c) = self.buffers.found.first().copied() {
                self.remember(contacts, &c);
                problem.write_solution(&c, false, out);
                return Ok(());
            }
        }
        self.enumerations += 1;
        self.enumerate_all(&problem, warm_twist);
        if self.buffers.found.is_empty() {
            self.warm = None;
            // A wedge is a claim that needs proof: the frictionless problem at this state moves the
            // object (else the contacts squeeze it, friction or not), and the confirming enumeration,
            // cold and with every tolerance [`CONFIRM_SLACK`] times looser, finds no mode either.
            let frictionless: Vec<Constraint> = contacts.iter().map(FingerContact::constraint).collect();
            if pushing::Solver::new().solve(&frictionless, support, theta).is_err() {
                return Err(Blocked::Squeezed);
            }
            self.confirmations += 1;
            let confirming =
                Problem { slack: CONFIRM_SLACK, root_samples: CONFIRM_ROOT_REFINEMENT * ROOT_SAMPLES, ..problem };
            self.enumerate_all(&confirming, None);
            if self.buffers.found.is_empty() {
                return Err(Blocked::Wedged);
            }
            self.unconfirmed += 1;
        }
        let found = &self.buffers.found;
        let Some(best) = found.iter().copied().min_by(|a, b| a.power.total_cmp(&b.power)) else {
            unreachable!("candidates were found")
        };
        let scale = best.q.norm();
        let ambiguous = found.iter().any(|c| (c.q - best.q).norm() > SAME_SOLUTION * scale.max(c.q.norm()));
        if ambiguous {
            self.ambiguous += 1;
        }
        self.remember(contacts, &best);
        problem.write_solution(&best, ambiguous, out);
        Ok(())
    }

    /// Frictionless contacts on any support: the convex programme of [`crate::pushing`], solved
    /// exactly (pivots about a point support's feet included), so a failure means infeasible
    /// constraints (a squeeze) and never a wedge.
    fn solve_frictionless(
        &mut self,
        contacts: &[FingerContact],
        support: &Support,
        theta: f64,
        out: &mut FrictionalSolution,
    ) -> Result<(), Blocked> {
        self.warm = None;
        let constraints = &mut self.buffers.constraints;
        constraints.clear();
        constraints.extend(contacts.iter().map(FingerContact::constraint));
        let solution = self.frictionless.solve(constraints, support, theta).map_err(|_| Blocked::Squeezed)?;
        *out = FrictionalSolution::AT_REST;
        out.twist = solution.twist;
        out.pivot = solution.pivot;
        out.floor_dissipation = solution.dissipation;
        for (i, contact) in contacts.iter().enumerate() {
            let force = solution.forces[i];
            out.normal_forces[i] = force;
            out.modes[i] = if force <= 0.0 {
                ContactMode::Separating
            } else if contact.tangent.dot(&solution.twist) - contact.tangent_speed < 0.0 {
                ContactMode::SlidingNegative
            } else {
                ContactMode::SlidingPositive
            };
        }
        Ok(())
    }

    /// Every mode of `problem` (with each pivot a point support allows), its consistent solutions into
    /// `buffers.found`.
    fn enumerate_all(&mut self, problem: &Problem, warm_twist: Option<Twist>) {
        // The next continuity solve may be of another mode than the last one.
        self.buffers.slope = None;
        self.buffers.found.clear();
        let contacts = problem.contacts;
        let mut modes = Modes { modes: [ContactMode::Separating; MAX_CONTACTS], pivot: None };
        let pivots = problem.support.feet().len();
        for pivot in std::iter::once(None).chain((0..pivots).map(Some)) {
            modes.pivot = pivot;
            let budget = if pivot.is_some() { 1 } else { 3 };
            let buffers = &mut self.buffers;
            enumerate(contacts, 0, budget, &mut modes, &mut |m| problem.solve_modes(m, warm_twist, false, buffers));
        }
    }

    fn remember(&mut self, contacts: &[FingerContact], c: &Candidate) {
        let (mut modes, _, _) = self.warm.take().unwrap_or_default();
        modes.clear();
        modes.extend(contacts.iter().zip(&c.modes.modes).map(|(contact, m)| (contact.id, *m)));
        self.warm = Some((modes, c.modes.pivot, c.q));
    }
}

/// Calls `visit` with every mode assignment of `contacts[i..]` that adds at most `budget` rows and at
/// least one force-carrying contact overall.
fn enumerate(contacts: &[FingerContact], i: usize, budget: usize, modes: &mut Modes, visit: &mut impl FnMut(&Modes)) {
    if i == contacts.len() {
        if modes.modes[..i].iter().any(|m| *m != ContactMode::Separating) {
            visit(modes);
        }
        return;
    }
    let options: &[(ContactMode, usize)] = if contacts[i].mu > 0.0 {
        &[
            (ContactMode::Separating, 0),
            (ContactMode::SlidingPositive, 1),
            (ContactMode::SlidingNegative, 1),
            (ContactMode::Sticking, 2),
        ]
    } else {
        &[(ContactMode::Separating, 0), (ContactMode::SlidingPositive, 1)]
    };
    for &(mode, rows) in options {
        if rows <= budget {
            modes.modes[i] = mode;
            enumerate(contacts, i + 1, budget - rows, modes, visit);
        }
    }
    modes.modes[i] = ContactMode::Separating;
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
