//! The contact model of a grasp: where the fingers are, which of them touch the object, and the
//! object's velocity that the pushing problem gives for a contact set.
//!
//! Nothing here changes the run: [`ContactModel::velocity`] reads the scenario and writes only what
//! its caller hands it, the solvers (whose warm starts are the one piece of state a solve carries to
//! the next; a caller that must not disturb a run solves with a clone of them) and [`Scratch`]
//! buffers, which hold nothing between calls. The hand's phase is memoised (see
//! [`ContactModel::phase_at`]) from an anchor that the stepper sets once per step.

use super::*;

/// The solvers of the pushing problem, whose warm starts carry from one solve to the next.
#[derive(Clone, Default)]
pub(super) struct Solvers {
    /// The convex programme of frictionless fingertips (any support).
    pub(super) pushing: Solver,
    /// Mode enumeration for fingertip friction.
    pub(super) frictional: FrictionalSolver,
}

impl Solvers {
    /// Solvers for a run, whose frictional solver leaves a suspected wedge's proof to the run's end
    /// (a failed step is retried at ever shorter lengths; only the state it stops at is proved).
    pub(super) fn deferring_proofs() -> Self {
        let mut solvers = Solvers::default();
        solvers.frictional.defer_proofs = true;
        solvers
    }
}

/// Buffers a velocity evaluation fills: the last call's contacts, the centres and velocities of the
/// fingers whose contacts they are, and the problem built from them (no allocation per call).
pub(super) struct Scratch {
    pub(super) contacts: Vec<Contact>,
    pub(super) velocities: Vec<(usize, Vec2, Vec2)>,
    constraints: Vec<Constraint>,
    frictional_contacts: Vec<FingerContact>,
    /// The last frictional solution (a solution is a few hundred bytes: it is written in place).
    pub(super) frictional: FrictionalSolution,
    /// The last frictionless solution's forces, by contact of [`Scratch::contacts`] (in place too:
    /// only an observer reads them).
    pub(super) forces: [f64; MAX_CONTACTS],
}

/// What one velocity evaluation found besides the twist.
#[derive(Clone, Copy)]
pub(super) struct Velocity {
    /// The object's twist at the centre of friction (= dy/dt).
    pub(super) twist: Twist,
    /// The foot of a point support that stands still, if any.
    pub(super) pivot: Option<usize>,
    /// Fingers whose force is positive (bit j for finger j).
    pub(super) pushing: u32,
}

pub(super) struct ContactModel<'a> {
    pub(super) s: &'a Scenario,
    /// Centre of friction in the object frame (the centroid under uniform pressure).
    pub(super) centroid: Vec2,
    /// A finger whose gap is at most this (m) is within reach.
    pub(super) reach: f64,
    /// Whether the frictional solver is needed (friction at some fingertip; frictionless fingertips on
    /// any support are the convex programme of [`crate::pushing`]).
    pub(super) frictional: bool,
    /// The hand's phase, memoised.
    phase: PhaseMemo,
}

/// The hand's phase memo: the anchor, the last instant whose phase was computed in full, and the
/// phase at the last instant asked for (many queries share an instant), each `(t bits, sin, cos)`.
/// The disc path keeps one too, so that both paths compute every phase by the same operations.
#[derive(Debug)]
pub(super) struct PhaseMemo {
    anchor: std::cell::Cell<(u64, f64, f64)>,
    last: std::cell::Cell<(u64, f64, f64)>,
}

impl Default for PhaseMemo {
    fn default() -> Self {
        PhaseMemo {
            anchor: std::cell::Cell::new((0.0f64.to_bits(), 0.0, 1.0)),
            last: std::cell::Cell::new((f64::NAN.to_bits(), 0.0, 1.0)),
        }
    }
}

impl PhaseMemo {
    /// The hand's phase at `t`: rotated from the anchor by the small angle between them, so that the
    /// many instants of one step cost one sine and cosine in all; an instant farther away is computed
    /// in full and becomes the anchor.
    #[inline]
    pub(super) fn at(&self, motion: &Motion, t: f64) -> (f64, f64) {
        let p = match self.near(motion, t) {
            Some(p) => p,
            None => {
                let p = motion.phase(t);
                self.anchor.set((t.to_bits(), p.0, p.1));
                p
            }
        };
        self.last.set((t.to_bits(), p.0, p.1));
        p
    }

    /// The phase [`Self::at`] gives at `t`, or `None` where it would move the anchor (an instant
    /// farther from it than the small angle), leaving the memo as it was.
    #[inline]
    pub(super) fn near(&self, motion: &Motion, t: f64) -> Option<(f64, f64)> {
        let (last_bits, ls, lc) = self.last.get();
        if last_bits == t.to_bits() {
            return Some((ls, lc));
        }
        let (bits, s, c) = self.anchor.get();
        let delta = motion.angular_rate() * (t - f64::from_bits(bits));
        if bits == t.to_bits() {
            Some((s, c))
        } else if delta.abs() <= SMALL_PHASE {
            let (sd, cd) = small_sin_cos(delta);
            Some((s * cd + c * sd, c * cd - s * sd))
        } else {
            None
        }
    }

    /// Computes the phase at `t` in full and makes it the anchor (once per step).
    pub(super) fn anchor_at(&self, motion: &Motion, t: f64) {
        let p = motion.phase(t);
        self.anchor.set((t.to_bits(), p.0, p.1));
        self.last.set((t.to_bits(), p.0, p.1));
    }

    /// The anchor, `(t bits, sin, cos)`.
    pub(super) fn anchor(&self) -> (u64, f64, f64) {
        self.anchor.get()
    }

    /// Records `p` as the phase at the last instant asked for, `t`.
    pub(super) fn set_last(&self, t: f64, p: (f64, f64)) {
        self.last.set((t.to_bits(), p.0, p.1));
    }
}

impl Default for Scratch {
    fn default() -> Self {
        Scratch {
            contacts: Vec::with_capacity(MAX_CONTACTS),
            velocities: Vec::with_capacity(MAX_FINGERS),
            constraints: Vec::with_capacity(MAX_CONTACTS),
            // Allocated on first use: frictionless runs never touch it.
            frictional_contacts: Vec::new(),
            frictional: FrictionalSolution::AT_REST,
            forces: [0.0; MAX_CONTACTS],
        }
    }
}

impl<'a> ContactModel<'a> {
    pub(super) fn new(s: &'a Scenario, reach: f64) -> Self {
        ContactModel {
            s,
            centroid: s.object.support.centre_of_friction(),
            reach,
            frictional: !s.finger_friction.is_frictionless(),
            phase: PhaseMemo::default(),
        }
    }

    pub(super) fn fingers(&self) -> usize {
        self.s.motion.finger_count()
    }

    /// Centre and velocity of finger `j` at `t`, sharing the hand's phase between calls at one instant.
    pub(super) fn finger(&self, j: usize, t: f64) -> (Vec2, Vec2) {
        self.s.motion.finger_at_phase(j, t, self.phase_at(t))
    }

    /// The hand's phase at `t` (see [`PhaseMemo::at`]).
    pub(super) fn phase_at(&self, t: f64) -> (f64, f64) {
        if let Motion::Linear(_) = self.s.motion {
            // A linear hand does not turn: its phase is the identity at every instant, as the memo's
            // rotation by a zero angle would give it.
            return (0.0, 1.0);
        }
        self.phase.at(&self.s.motion, t)
    }

    /// Computes the phase at `t` in full and makes it the anchor (once per step).
    pub(super) fn anchor_phase(&self, t: f64) {
        self.phase.anchor_at(&self.s.motion, t);
    }

    pub(super) fn pose_of(&self, y: &State) -> Pose {
        if self.centroid == Vec2::zeros() {
            return Pose::new(y.x, y.y, y.z);
        }
        let c = rotation(y.z) * self.centroid;
        Pose::new(y.x - c.x, y.y - c.y, y.z)
    }

    pub(super) fn state_of(&self, pose: &Pose) -> State {
        let c = pose.transform_point(self.centroid);
        State::new(c.x, c.y, pose.theta)
    }

    pub(super) fn gap(&self, j: usize, y: &State, t: f64) -> f64 {
        let p = self.finger(j, t).0;
        finger_gap(&self.s.object.shape, &self.pose_of(y), p, self.s.finger_radius)
    }

    /// The fingers within reach of the object.
    pub(super) fn mode_at(&self, y: &State, t: f64) -> u32 {
        (0..self.fingers()).fold(0, |m, j| if self.gap(j, y, t) <= self.reach { m | (1 << j) } else { m })
    }

    /// The contacts of the fingers in `mode` at `(t, y)` into `contacts`, and those fingers' centres
    /// and velocities into `velocities`.
    pub(super) fn contacts_at(
        &self,
        y: &State,
        t: f64,
        mode: u32,
        contacts: &mut Vec<Contact>,
        velocities: &mut Vec<(usize, Vec2, Vec2)>,
    ) {
        contacts.clear();
        velocities.clear();
        let pose = self.pose_of(y);
        for j in 0..self.fingers() {
            if mode & (1 << j) != 0 {
                let (p, v) = self.finger(j, t);
                velocities.push((j, p, v));
                finger_contacts(
                    &self.s.object.shape,
                    &pose,
                    j,
                    p,
                    self.s.finger_radius,
                    Reach::Closest(self.reach),
                    contacts,
                );
            }
        }
        contacts.truncate(MAX_CONTACTS);
    }

    /// The object's velocity at `(t, y)` with the fingers of `mode` in contact: the pushing problem's
    /// solution, frictional when some fingertip has friction.
    pub(super) fn velocity(
        &self,
        y: &State,
        t: f64,
        mode: u32,
        solvers: &mut Solvers,
        scratch: &mut Scratch,
    ) -> Result<Velocity, Blocked> {
        let Scratch { contacts, velocities, constraints, frictional_contacts, frictional, forces } = scratch;
        self.contacts_at(y, t, mode, contacts, velocities);
        let pushing_of = |forces: &[f64]| {
            contacts.iter().zip(forces).fold(0, |m, (c, &f)| if f > 0.0 { m | (1 << c.finger) } else { m })
        };
        if self.frictional {
            self.frictional_contacts_of(y, contacts, velocities, frictional_contacts);
            solvers.frictional.solve_into(frictional_contacts, &self.s.object.support, y.z, frictional)?;
            return Ok(Velocity {
                twist: frictional.twist,
                pivot: frictional.pivot,
                pushing: pushing_of(&frictional.normal_forces),
            });
        }
        constraints.clear();
        let cof = Vec2::new(y.x, y.y);
        for c in contacts.iter() {
            let w = c.wrench(cof);
            let v_f = velocities.iter().find(|(j, _, _)| *j == c.finger).map_or(Vec2::zeros(), |(_, _, v)| *v);
            constraints.push(Constraint { a: Twist::new(w[0], w[1], w[2]), b: c.normal.dot(&v_f) });
        }
        let solution =
            solvers.pushing.solve(constraints, &self.s.object.support, y.z).map_err(|Squeezed| Blocked::Squeezed)?;
        *forces = solution.forces;
        Ok(Velocity { twist: solution.twist, pivot: solution.pivot, pushing: pushing_of(&solution.forces) })
    }

    /// The frictional problem's contacts built from `contacts` (see [`ContactModel::contacts_at`]) at
    /// the centre of friction of `y`, into `out`.
    fn frictional_contacts_of(
        &self,
        y: &State,
        contacts: &[Contact],
        velocities: &[(usize, Vec2, Vec2)],
        out: &mut Vec<FingerContact>,
    ) {
        out.clear();
        let cof = Vec2::new(y.x, y.y);
        // Chuck fingers are fixed to the hand: their surfaces also turn at the hand's rate.
        let finger_spin = self.s.motion.angular_rate();
        let mut per_finger = [0usize; MAX_FINGERS];
        for c in contacts {
            let (centre, v_f) = velocities
                .iter()
                .find(|(j, _, _)| *j == c.finger)
                .map_or((Vec2::zeros(), Vec2::zeros()), |(_, p, v)| (*p, *v));
            let surface = v_f + perp(c.point - centre) * finger_spin;
            let tangent = perp(c.normal);
            let arm = c.point - cof;
            let order = per_finger[c.finger];
            per_finger[c.finger] += 1;
            out.push(FingerContact {
                id: c.finger * MAX_CONTACTS + order,
                normal: Twist::new(c.normal.x, c.normal.y, crate::geometry::cross(arm, c.normal)),
                tangent: Twist::new(tangent.x, tangent.y, crate::geometry::cross(arm, tangent)),
                normal_speed: c.normal.dot(&surface),
                tangent_speed: tangent.dot(&surface),
                mu: self.s.finger_friction.of(c.finger),
            });
        }
    }
}

/// The coefficients of [`small_sin_cos`]: 1/((2k)(2k+1)) and 1/((2k−1)(2k)) for k = 1..=8, the nested
/// (Horner) forms of the sine and cosine series.
pub(super) const SMALL_SIN: [f64; 8] =
    [1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0, 1.0 / 72.0, 1.0 / 110.0, 1.0 / 156.0, 1.0 / 210.0, 1.0 / 272.0];
pub(super) const SMALL_COS: [f64; 8] =
    [1.0 / 2.0, 1.0 / 12.0, 1.0 / 30.0, 1.0 / 56.0, 1.0 / 90.0, 1.0 / 132.0, 1.0 / 182.0, 1.0 / 240.0];

/// `(sin d, cos d)` for `|d| <= SMALL_PHASE` by their Taylor series to order 17 and 16 (truncation
/// below 1e-19).
pub(super) fn small_sin_cos(d: f64) -> (f64, f64) {
    let d2 = d * d;
    let mut s = 1.0;
    let mut c = 1.0;
    for k in (0..8).rev() {
        s = 1.0 - d2 * SMALL_SIN[k] * s;
        c = 1.0 - d2 * SMALL_COS[k] * c;
    }
    (d * s, c)
}
