//! The stepper of a grasp: Dormand–Prince 5(4) steps of the pose under the contact model's velocity
//! ([`super::model`]), with error control and the travel bounds of the module docs, the projection
//! onto the active contacts, and the run's outcome. Contact onsets are located in [`super::events`];
//! what observers see is in [`super::observe`].

use super::*;

impl<'a> Integrator<'a> {
    pub(super) fn new(s: &'a Scenario, params: &'a Params) -> Self {
        let tol = s.dt * LOCAL_ERROR_RATE;
        let reach = CONTACT_REACH_FACTOR * tol;
        Integrator {
            s,
            params,
            model: ContactModel::new(s, reach),
            solvers: Solvers::deferring_proofs(),
            scratch: Scratch::default(),
            last_block: None,
            wedged: false,
            unproved_wedge: false,
            pivot: None,
            singular_crossings: 0,
            mode: 0,
            centroid: s.object.support.centre_of_friction(),
            // The farthest point of the footprint from the centre of friction is at most this far.
            length: s.object.shape.radius()
                + (s.object.support.centre_of_friction() - s.object.shape.centroid()).norm(),
            tol,
            reach,
            t_end: s.motion.end_time(),
            evaluations: 0,
            steps: 0,
            pushing_fingers: 0,
            convex: match s.object.shape() {
                Shape::Disc { .. } => true,
                Shape::Polygon(p) => p.is_convex(),
            },
        }
    }

    pub(super) fn fingers(&self) -> usize {
        self.model.fingers()
    }

    pub(super) fn finger(&self, j: usize, t: f64) -> (Vec2, Vec2) {
        self.model.finger(j, t)
    }

    pub(super) fn pose_of(&self, y: &State) -> Pose {
        self.model.pose_of(y)
    }

    pub(super) fn gap(&self, j: usize, y: &State, t: f64) -> f64 {
        self.model.gap(j, y, t)
    }

    pub(super) fn mode_at(&self, y: &State, t: f64) -> u32 {
        self.model.mode_at(y, t)
    }

    /// The object's twist at the centre of friction (= dy/dt) with the current contact set: the
    /// contact model's answer, with the run's solvers, which the run keeps (its pivot, its pushing
    /// fingers, why a solve failed).
    pub(super) fn velocity(&mut self, y: &State, t: f64) -> Result<Twist, Squeezed> {
        self.evaluations += 1;
        match self.model.velocity(y, t, self.mode, &mut self.solvers, &mut self.scratch) {
            Ok(v) => {
                self.pivot = v.pivot;
                self.pushing_fingers = v.pushing;
                Ok(v.twist)
            }
            Err(blocked) => {
                self.last_block = Some(blocked);
                Err(Squeezed)
            }
        }
    }

    pub(super) fn run_from(mut self, initial_pose: Pose, observer: &mut impl Observer) -> SimResult {
        let mut y = self.model.state_of(&initial_pose);
        let n = self.fingers();
        if (0..n).any(|j| self.gap(j, &y, 0.0) < -INTERFERENCE_TOLERANCE) {
            return self.result(Outcome::Interference, 0.0, &y);
        }
        self.mode = self.mode_at(&y, 0.0);
        let mut t = 0.0;
        self.observe(observer, t, &y);
        let min_step = MIN_STEP_FRACTION * self.t_end.max(self.s.dt);
        let mut h = self.s.dt;
        let mut k1: Option<Twist> = None;
        let interval = if observer.enabled() { observer.sample_interval() } else { None };
        let end = loop {
            if t >= self.t_end {
                break End::Finished;
            }
            // The run's limits are checked here, once per step and nowhere else.
            if self.steps >= self.params.max_steps || observer.should_stop() {
                break End::Timeout;
            }
            if self.mode == 0 {
                let next = self.next_contact_static(&y, t);
                let until = match next {
                    FreeFlight::Touch(tc, _) | FreeFlight::Paused(tc) => tc,
                    FreeFlight::Clear => self.t_end,
                };
                if let Some(dt_sample) = interval {
                    self.observe_static(observer, t, until, dt_sample, &y);
                }
                t = until;
                match next {
                    FreeFlight::Clear => break End::Finished,
                    // A long free phase counts as steps, one per pause, so the step limit bounds it.
                    FreeFlight::Paused(_) => self.steps += 1,
                    FreeFlight::Touch(_, j) => {
                        self.steps += 1;
                        self.mode = self.mode_at(&y, t) | (1 << j);
                        k1 = None;
                        self.observe(observer, t, &y);
                    }
                }
                continue;
            }
            self.model.anchor_phase(t);
            // Why a solve failed is kept for the step that failed it alone.
            self.last_block = None;
            let f1 = match k1 {
                Some(k) => k,
                None => match self.velocity(&y, t) {
                    Ok(q) => q,
                    Err(Squeezed) => {
                        // The failed solve was at this very state: its verdict is the run's.
                        self.wedged = self.blocked_verdict();
                        break End::Blocked;
                    }
                },
            };
            let pivot_start = self.pivot.map(|k| (k, self.pivot_moments(&y, t, k)));
            let cap = self.travel_cap(&y, t, &f1);
            let mut h_try = h.min(cap).min(self.t_end - t);
            let mut event: Option<usize> = None;
            let mut located = 0u32;
            let mut refinements = 0;
            let mut rejected = false;
            // On a polygon the accepted step's end is projected and its contact set found inside the
            // loop; the step's close needs the same at the same instant and keeps them.
            let mut settled: Option<Settled> = None;
            let step = loop {
                if h_try < min_step {
                    break None;
                }
                match dp5(&y, t, h_try, f1, self.length, self.tol, |y, t| self.velocity(y, t)) {
                    Err(Squeezed) => h_try *= 0.25,
                    Ok((y5, err, f7)) => {
                        if err > 1.0 {
                            rejected = true;
                            h_try *= (0.9 * err.powf(-0.2)).max(0.1);
                            continue;
                        }
                        if !self.within_travel(&y, &y5, t, h_try) {
                            rejected = true;
                            h_try *= 0.5;
                            continue;
                        }
                        // Retaking a step up to one finger's onset can reveal another finger's earlier
                        // one: check again, leaving out the fingers already located.
                        let free = self.onset_within(&y, &f1, &y5, &f7, t, h_try, located);
                        let edge = self.edge_onset_within(&y, &f1, &y5, &f7, t, h_try, located);
                        let onset = match (free, edge) {
                            (Some(a), Some(b)) => {
                                Some(if b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)).is_lt() { b } else { a })
                            }
                            (a, b) => a.or(b),
                        };
                        if let Some((tau, j)) = onset {
                            h_try = tau;
                            event = Some(j);
                            located |= 1 << j;
                            refinements = 0;
                            continue;
                        }
                        // The onset was located on the step's interpolant: correct it on the integrated
                        // state by secant steps until the finger's gap closes to the local tolerance.
                        // A finger in contact meeting another edge is corrected the same way on its
                        // distance to the edges it did not touch at the step's start.
                        if let Some(j) = event {
                            let in_contact = self.mode & (1 << j) != 0;
                            let touched = if in_contact { self.touched_at(j, &y, t) } else { EdgeSet::default() };
                            let gap = |s: &Self, y: &State, t: f64| {
                                if in_contact { s.edge_gap(j, y, t, &touched) } else { s.gap(j, y, t) }
                            };
                            let g_end = gap(&self, &y5, t + h_try);
                            if g_end.abs() > self.tol && refinements < MAX_ONSET_REFINEMENTS {
                                let g_start = gap(&self, &y, t);
                                let next = h_try * g_start / (g_start - g_end);
                                if next.is_finite() && next > 0.0 && next < h_try * 1.5 {
                                    h_try = next;
                                    refinements += 1;
                                    continue;
                                }
                            }
                        }
                        // On a polygon the step's end must also lie close to the active contacts: a
                        // projection that has to move the pose by more than a slide's allowance means
                        // a contact switched inside the step (a finger passed a corner, another edge
                        // swung onto it) where the step's own velocity did not follow: retake it shorter.
                        if self.polygon() {
                            let event_mask = event.map_or(0, |j| 1 << j);
                            let within = self.mode | self.mode_at(&y5, t + h_try) | event_mask;
                            let mut projected = y5;
                            let moved = self.project(&mut projected, t + h_try, within, event);
                            // A projection that cannot close an overlap (two fingers squeezing the
                            // object from opposite sides) means the hand moved too far into a jam:
                            // shorter steps approach the instant it blocks. Nor may it push a finger
                            // that was clear into the object (closing a finger's gaps at a notch's
                            // corner is ill-conditioned: a drift of 1e-8 m moved the pose by 6e-6 m):
                            // every finger is checked, in the contact set or not. The same gaps give
                            // the contact set of the projected pose (as `mode_at` finds it).
                            let mut overlap = false;
                            let mut mode_after = 0;
                            for j in 0..self.fingers() {
                                let gap = self.gap(j, &projected, t + h_try);
                                overlap |= gap < -self.reach;
                                if gap <= self.reach {
                                    mode_after |= 1 << j;
                                }
                            }
                            settled = Some(Settled { t: t + h_try, projected, moved, mode: mode_after });
                            if overlap
                                || moved && self.displacement(&y5, &projected) > self.slide() * MAX_PROJECTION_FRACTION
                            {
                                rejected = true;
                                event = None;
                                located = 0;
                                refinements = 0;
                                h_try *= 0.5;
                                continue;
                            }
                        }
                        // Grow by at most MAX_GROWTH, and not at all right after a rejection (contact
                        // switches make the error jump; growing fast past them costs rejected steps).
                        let growth = if rejected { 1.0 } else { MAX_GROWTH };
                        h = h_try * if err > 0.0 { (0.9 * err.powf(-0.2)).clamp(0.2, growth) } else { growth };
                        break Some((y5, f7));
                    }
                }
            };
            let Some((y5, f7)) = step else {
                // The hand cannot advance even by a vanishing step: the contacts block it. The last
                // failed solve was a stage of that vanishing step, at this state to rounding: its
                // verdict (a wedge only when a certificate proves one) is the run's.
                self.wedged = self.blocked_verdict();
                break End::Blocked;
            };
            if let Some((k, before)) = pivot_start {
                // A push line that passed through the still foot: the instant where pivoting about it
                // would take an unbounded rate, crossed by this step (the solution left the pivot).
                let after = self.pivot_moments(&y5, t + h_try, k);
                if before.iter().zip(&after).any(|(a, b)| a.is_some_and(|a| b.is_some_and(|b| a * b < 0.0))) {
                    self.singular_crossings += 1;
                }
            }
            let t_prev = t;
            let y_prev = y;
            t = if (self.t_end - (t + h_try)).abs() <= min_step { self.t_end } else { t + h_try };
            y = y5;
            self.steps += 1;
            // Every finger now within reach (or just located) is in contact: close their gaps, then
            // settle the contact set on the projected pose.
            let event_mask = event.map_or(0, |j| 1 << j);
            let (projected, mode) = match settled {
                // The loop projected this very state at this very instant (a step's end that was
                // not moved onto the end of the motion).
                Some(done) if done.t.to_bits() == t.to_bits() => {
                    y = done.projected;
                    (done.moved, done.mode | event_mask)
                }
                _ => {
                    let within = self.mode | self.mode_at(&y, t) | event_mask;
                    let projected = self.project(&mut y, t, within, event);
                    (projected, self.mode_at(&y, t) | event_mask)
                }
            };
            k1 = if projected || mode != self.mode { None } else { Some(f7) };
            let previous_mode = self.mode;
            self.mode = mode;
            if let Some(dt_sample) = interval {
                self.observe_dense(observer, (t_prev, &y_prev, &f1), t, dt_sample, previous_mode);
            }
            self.observe(observer, t, &y);
        };
        let outcome = self.classify(&y, t, end);
        self.result(outcome, t.min(self.t_end), &y)
    }

    pub(super) fn result(&self, outcome: Outcome, time: f64, y: &State) -> SimResult {
        SimResult {
            outcome,
            time,
            final_pose: self.pose_of(y),
            steps: self.steps,
            evaluations: self.evaluations,
            ambiguous: self.solvers.frictional.ambiguous,
            singular_crossings: self.singular_crossings,
            wedged: outcome == Outcome::Jammed && self.wedged,
            unproved_wedge: outcome == Outcome::Jammed && self.unproved_wedge,
        }
    }

    /// Whether the run, blocked, is wedged: the last failed solve proved it, or it suspected a wedge
    /// (no consistent mode) whose deferred proof now succeeds. A suspicion without proof is recorded
    /// as `unproved_wedge`.
    fn blocked_verdict(&mut self) -> bool {
        match self.last_block {
            Some(Blocked::Wedged) => true,
            Some(Blocked::Unproved) => {
                let proved = self.params.prove_wedges && self.solvers.frictional.prove_last(&self.s.object.support);
                self.unproved_wedge = !proved;
                proved
            }
            _ => false,
        }
    }

    pub(super) fn classify(&self, y: &State, t: f64, end: End) -> Outcome {
        if end == End::Timeout {
            return Outcome::Timeout;
        }
        let pose = self.pose_of(y);
        let goal = self.s.goal;
        let tol = self.s.tolerance;
        let position_ok = (pose.translation() - goal.translation()).norm() <= tol.position;
        let angle_ok =
            matches!(self.s.object.shape, Shape::Disc { .. }) || wrap_angle(pose.theta - goal.theta).abs() <= tol.angle;
        let held = (0..self.fingers()).all(|j| self.gap(j, y, t.min(self.t_end)) <= tol.position);
        if position_ok && angle_ok && held {
            Outcome::Grasped
        } else if end == End::Blocked {
            Outcome::Jammed
        } else {
            Outcome::Escaped
        }
    }

    /// The longest step that keeps every finger's motion relative to the object within what the onset
    /// checks and the error control can follow, from the velocity `q` at the step's start:
    /// - a finger outside the contact set travels at most its gap plus [`ONSET_SAMPLES`] ×
    ///   [`TRAVEL_FRACTION`] × min(r_F, r_O) (a quarter of the smaller radius between two onset samples;
    ///   one sample on a non-convex part, where a finger in contact can also slide into a notch);
    /// - on a polygon, a finger in the contact set travels at most its distance to the nearest vertex
    ///   plus [`TRAVEL_FRACTION`] × min(r_F, r_O), so that it cannot slide past a corner in one step;
    /// - the object turns by at most [`MAX_TURN`].
    ///
    /// A disc has no corner, and frictionless fingers on a uniform disc never turn it: its steps are
    /// bounded by the fingers out of contact alone.
    pub(super) fn travel_cap(&self, y: &State, t: f64, q: &Twist) -> f64 {
        let relative_speed = self.s.motion.speed_bound() + q.xy().norm() + q.z.abs() * self.length;
        let samples = if self.convex { ONSET_SAMPLES as f64 } else { 1.0 };
        let allowance = samples * TRAVEL_FRACTION * self.s.finger_radius.min(self.length);
        let mut cap = (0..self.fingers())
            .filter(|j| self.mode & (1 << j) == 0)
            .map(|j| (self.gap(j, y, t).max(0.0) + allowance) / relative_speed)
            .fold(f64::INFINITY, f64::min);
        if let Shape::Polygon(_) = self.s.object.shape {
            let slide = TRAVEL_FRACTION * self.s.finger_radius.min(self.length);
            let pose = self.pose_of(y);
            for j in (0..self.fingers()).filter(|j| self.mode & (1 << j) != 0) {
                cap = cap.min((self.corner_distance(j, &pose, t) + slide) / relative_speed);
            }
        }
        if q.z != 0.0 {
            cap = cap.min(MAX_TURN / q.z.abs());
        }
        cap
    }

    /// Whether the object is a polygon (it has corners).
    pub(super) fn polygon(&self) -> bool {
        matches!(self.s.object.shape, Shape::Polygon(_))
    }

    /// How far a finger in contact may slide relative to the object past its nearest corner in one
    /// step: [`TRAVEL_FRACTION`] × min(r_F, r_O).
    pub(super) fn slide(&self) -> f64 {
        TRAVEL_FRACTION * self.s.finger_radius.min(self.length)
    }

    /// The largest distance any point of the object within `length` of the centre of friction moves
    /// between the states `a` and `b`.
    pub(super) fn displacement(&self, a: &State, b: &State) -> f64 {
        (Vec2::new(b.x - a.x, b.y - a.y)).norm() + (b.z - a.z).abs() * self.length
    }

    /// A lower bound on how far finger `j`'s contact point is from the polygon's nearest vertex: the
    /// distance from the finger's centre to the vertex less r_F (0 for a disc, which has none).
    pub(super) fn corner_distance(&self, j: usize, pose: &Pose, t: f64) -> f64 {
        let Shape::Polygon(polygon) = &self.s.object.shape else { return f64::INFINITY };
        let p = pose.inverse_transform_point(self.finger(j, t).0);
        let nearest = polygon.vertices().iter().map(|v| (p - v).norm()).fold(f64::INFINITY, f64::min);
        (nearest - self.s.finger_radius).max(0.0)
    }

    /// Whether an accepted step from `(t, y)` to `(t + h, y1)` kept within the bounds of
    /// [`Integrator::travel_cap`] on a polygon (with [`STEP_TRAVEL_SLACK`] for the velocity's change over
    /// the step, which the cap taken at the start cannot see): every finger in the contact set moved
    /// relative to the object by at most its distance to the nearest vertex plus [`TRAVEL_FRACTION`] ×
    /// min(r_F, r_O), and the object turned by at most [`MAX_TURN`].
    pub(super) fn within_travel(&self, y: &State, y1: &State, t: f64, h: f64) -> bool {
        if !matches!(self.s.object.shape, Shape::Polygon(_)) {
            return true;
        }
        if (y1.z - y.z).abs() > STEP_TRAVEL_SLACK * MAX_TURN {
            return false;
        }
        let slide = TRAVEL_FRACTION * self.s.finger_radius.min(self.length);
        let (pose0, pose1) = (self.pose_of(y), self.pose_of(y1));
        (0..self.fingers()).filter(|j| self.mode & (1 << j) != 0).all(|j| {
            let start = pose0.inverse_transform_point(self.finger(j, t).0);
            let end = pose1.inverse_transform_point(self.finger(j, t + h).0);
            (end - start).norm() <= STEP_TRAVEL_SLACK * (self.corner_distance(j, &pose0, t) + slide)
        })
    }

    /// The moment about foot `k` of each finger's closest contact normal (by finger; `None` for the
    /// fingers outside the contact set): its sign says on which side of the foot the push line passes.
    pub(super) fn pivot_moments(&self, y: &State, t: f64, k: usize) -> [Option<f64>; MAX_FINGERS] {
        let pose = self.pose_of(y);
        let foot = pose.transform_point(self.centroid + self.s.object.support.feet()[k].0);
        let mut out = [None; MAX_FINGERS];
        let mut contacts = Vec::with_capacity(2);
        for (j, slot) in out.iter_mut().enumerate().take(self.fingers()) {
            if self.mode & (1 << j) != 0 {
                contacts.clear();
                let p = self.finger(j, t).0;
                finger_contacts(
                    &self.s.object.shape,
                    &pose,
                    j,
                    p,
                    self.s.finger_radius,
                    Reach::Closest(0.0),
                    &mut contacts,
                );
                *slot = contacts.first().map(|c| crate::geometry::cross(c.point - foot, c.normal));
            }
        }
        out
    }

    /// Moves the pose the least distance that closes the gaps of the contacts that push (and of the
    /// contact just made), so that penetration and separation drift cannot accumulate. Returns whether
    /// the pose changed.
    pub(super) fn project(&mut self, y: &mut State, t: f64, mode: u32, event: Option<usize>) -> bool {
        let Scratch { contacts, velocities, .. } = &mut self.scratch;
        self.model.contacts_at(y, t, mode, contacts, velocities);
        let contacts = &self.scratch.contacts;
        let pushing_fingers = self.pushing_fingers;
        let cof = Vec2::new(y.x, y.y);
        let mut kept = [(Vector3::zeros(), 0.0); 3];
        let mut k = 0;
        let mut worst: f64 = 0.0;
        // At most three rows are kept: on a polygon, where a finger at a corner brings two contacts
        // and more than three can be active, the deepest overlaps are taken first, so that none is
        // left in the object.
        let mut order = [0usize; MAX_CONTACTS];
        let order = &mut order[..contacts.len()];
        for (i, o) in order.iter_mut().enumerate() {
            *o = i;
        }
        if self.polygon() {
            order.sort_by(|&a, &b| contacts[a].gap.total_cmp(&contacts[b].gap));
        }
        for c in order.iter().map(|&i| &contacts[i]) {
            let pushing = pushing_fingers & (1 << c.finger) != 0;
            if c.gap < 0.0 || pushing || Some(c.finger) == event {
                let w = c.wrench(cof);
                // A normal through the centre of friction cannot turn the object (see `pushing`).
                let arm = if w[2].abs() <= ROTATION_FREE_TOLERANCE * self.length { 0.0 } else { w[2] };
                let row = Vector3::new(w[0], w[1], arm / self.length);
                if k < 3 && kept[..k].iter().all(|(r, _)| r.normalize().dot(&row.normalize()).abs() < 1.0 - 1e-9) {
                    kept[k] = (row, -c.gap);
                    k += 1;
                    worst = worst.max(c.gap.abs());
                }
            }
        }
        let rows = &kept[..k];
        if rows.is_empty() || worst <= self.tol {
            return false;
        }
        let mut g = Matrix3::identity();
        for a in 0..k {
            for b in 0..k {
                g[(a, b)] = rows[a].0.dot(&rows[b].0);
            }
        }
        let Some(inv) = g.fixed_view::<3, 3>(0, 0).into_owned().try_inverse() else { return false };
        let rhs = Vector3::from_fn(|i, _| if i < k { rows[i].1 } else { 0.0 });
        let lambda = inv * rhs;
        let mut delta = Vector3::zeros();
        for (i, (row, _)) in rows.iter().enumerate() {
            delta += row * lambda[i];
        }
        y.x += delta.x;
        y.y += delta.y;
        y.z += delta.z / self.length;
        true
    }
}

/// One Dormand–Prince 5(4) step of `dy/dt = velocity(y, t)`: the 5th-order solution, its error
/// estimate relative to the local tolerance `tol` (angles weighed by `length`), and the derivative
/// at its end (first-same-as-last).
pub(super) fn dp5(
    y: &State,
    t: f64,
    h: f64,
    k1: Twist,
    length: f64,
    tol: f64,
    mut velocity: impl FnMut(&State, f64) -> Result<Twist, Squeezed>,
) -> Result<(State, f64, Twist), Squeezed> {
    const C2: f64 = 1.0 / 5.0;
    const C3: f64 = 3.0 / 10.0;
    const C4: f64 = 4.0 / 5.0;
    const C5: f64 = 8.0 / 9.0;
    const A21: f64 = 1.0 / 5.0;
    const A31: f64 = 3.0 / 40.0;
    const A32: f64 = 9.0 / 40.0;
    const A41: f64 = 44.0 / 45.0;
    const A42: f64 = -56.0 / 15.0;
    const A43: f64 = 32.0 / 9.0;
    const A51: f64 = 19372.0 / 6561.0;
    const A52: f64 = -25360.0 / 2187.0;
    const A53: f64 = 64448.0 / 6561.0;
    const A54: f64 = -212.0 / 729.0;
    const A61: f64 = 9017.0 / 3168.0;
    const A62: f64 = -355.0 / 33.0;
    const A63: f64 = 46732.0 / 5247.0;
    const A64: f64 = 49.0 / 176.0;
    const A65: f64 = -5103.0 / 18656.0;
    const B1: f64 = 35.0 / 384.0;
    const B3: f64 = 500.0 / 1113.0;
    const B4: f64 = 125.0 / 192.0;
    const B5: f64 = -2187.0 / 6784.0;
    const B6: f64 = 11.0 / 84.0;
    const E1: f64 = 71.0 / 57600.0;
    const E3: f64 = -71.0 / 16695.0;
    const E4: f64 = 71.0 / 1920.0;
    const E5: f64 = -17253.0 / 339200.0;
    const E6: f64 = 22.0 / 525.0;
    const E7: f64 = -1.0 / 40.0;
    let k2 = velocity(&(y + k1 * (h * A21)), t + C2 * h)?;
    let k3 = velocity(&(y + (k1 * A31 + k2 * A32) * h), t + C3 * h)?;
    let k4 = velocity(&(y + (k1 * A41 + k2 * A42 + k3 * A43) * h), t + C4 * h)?;
    let k5 = velocity(&(y + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h), t + C5 * h)?;
    let k6 = velocity(&(y + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h), t + h)?;
    let y5 = y + (k1 * B1 + k3 * B3 + k4 * B4 + k5 * B5 + k6 * B6) * h;
    let k7 = velocity(&y5, t + h)?;
    let e = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
    let err = e.x.abs().max(e.y.abs()).max(e.z.abs() * length) / tol;
    Ok((y5, err, k7))
}

/// A polygon step's end as the step loop settled it: the instant, the pose projected onto the
/// contacts, whether the projection moved it, and the fingers within reach there.
#[derive(Clone, Copy)]
struct Settled {
    t: f64,
    projected: State,
    moved: bool,
    mode: u32,
}
