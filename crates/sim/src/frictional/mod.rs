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
//! within the tolerances of [`crate::pushing`]. The rows, twists and checks of one mode are in `problem`.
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
//!    search must find nothing either (a mode the confirmation finds, at a state on the boundary
//!    between modes where the strict checks fail by rounding, is the solution). Then a
//!    [`WedgeCertificate`] is built: a proof, checked in exact arithmetic, that no mode has a
//!    solution (see `certificate`). Only with it is the object **wedged** ([`Blocked::Wedged`]);
//!    without it the solve fails as [`Blocked::Unproved`], which is never reported as a wedge.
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

mod certificate;
mod problem;

pub use certificate::{Cover, MAX_LEAVES, MAX_MODES, ModeProof, RELAXATION, WedgeCertificate};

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
    /// friction cones lock it (wedging), as a [`WedgeCertificate`] proves.
    #[error("the friction cones lock the object: it is wedged")]
    Wedged,
    /// Frictionless contacts would let the object move and neither enumeration found a consistent
    /// mode, but no certificate proves that none exists (or, with
    /// [`FrictionalSolver::defer_proofs`], none was attempted yet: see
    /// [`FrictionalSolver::prove_last`]). Not a wedge.
    #[error("no consistent contact mode was found, and none was proved not to exist")]
    Unproved,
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
    /// Wedges proved by a [`WedgeCertificate`].
    pub certified: u64,
    /// Suspected wedges (no mode found by either enumeration) that no certificate proved.
    pub unproved: u64,
    /// Whether a suspected wedge is left unproved ([`Blocked::Unproved`]) for
    /// [`FrictionalSolver::prove_last`] instead of proved at once (default: false). A stepper that
    /// retries a failed step at ever shorter lengths proves only the state it finally stops at.
    pub defer_proofs: bool,
    /// The contacts and angle of the last suspected wedge whose proof was deferred.
    suspect: Option<(Vec<FingerContact>, f64)>,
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
                if self.defer_proofs {
                    self.suspect = Some((contacts.to_vec(), theta));
                    return Err(Blocked::Unproved);
                }
                return Err(self.prove(contacts, support, theta));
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

    /// Proves the last suspected wedge whose proof was deferred ([`FrictionalSolver::defer_proofs`]),
    /// on the `support` it was solved on: whether a [`WedgeCertificate`] proves it (`false` when there
    /// was none to prove).
    pub fn prove_last(&mut self, support: &Support) -> bool {
        let Some((contacts, theta)) = self.suspect.take() else { return false };
        self.prove(&contacts, support, theta) == Blocked::Wedged
    }

    /// The verdict on a suspected wedge: [`Blocked::Wedged`] with a certificate, else
    /// [`Blocked::Unproved`].
    fn prove(&mut self, contacts: &[FingerContact], support: &Support, theta: f64) -> Blocked {
        if WedgeCertificate::prove(contacts, support, theta).is_some() {
            self.certified += 1;
            Blocked::Wedged
        } else {
            self.unproved += 1;
            Blocked::Unproved
        }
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
