//! What an [`Observer`] sees of a run: the pose, the fingers and the contact forces at each step and
//! event, and samples between them. Every force reported is solved afresh by the contact model with a
//! copy of the run's solvers, so that observing a run cannot change it.

use super::integrator::dp5;
use super::*;

impl Integrator<'_> {
    pub(super) fn finger_positions(&self, t: f64) -> Vec<Vec2> {
        (0..self.fingers()).map(|j| self.finger(j, t.min(self.t_end)).0).collect()
    }

    /// Reports the state `(t, y)` with the contact set of the run and the forces there.
    pub(super) fn observe(&self, observer: &mut impl Observer, t: f64, y: &State) {
        if !observer.enabled() {
            return;
        }
        self.observe_with(observer, t, y, self.mode, &self.solvers);
    }

    /// Reports `(t, y)` with the contact set `mode`, its forces solved with a copy of `solvers`.
    fn observe_with(&self, observer: &mut impl Observer, t: f64, y: &State, mode: u32, solvers: &Solvers) {
        let fingers = self.finger_positions(t);
        let mut scratch = Scratch::default();
        let solved = self.model.velocity(y, t, mode, &mut solvers.clone(), &mut scratch).ok();
        let frictional = self.model.frictional;
        let forces: Vec<ContactForce> = scratch
            .contacts
            .iter()
            .enumerate()
            .map(|(i, c)| {
                if frictional {
                    let s = solved.map(|_| &scratch.frictional);
                    ContactForce {
                        contact: *c,
                        force: s.map_or(0.0, |s| s.normal_forces[i]),
                        tangent_force: s.map_or(0.0, |s| s.tangent_forces[i]),
                        mode: s.map_or(ContactMode::Separating, |s| s.modes[i]),
                    }
                } else {
                    let force = solved.map_or(0.0, |_| scratch.forces[i]);
                    let mode = if force > 0.0 { ContactMode::SlidingPositive } else { ContactMode::Separating };
                    ContactForce { contact: *c, force, tangent_force: 0.0, mode }
                }
            })
            .collect();
        observer.record(t, self.pose_of(y), &fingers, &forces);
    }

    pub(super) fn observe_static(&self, observer: &mut impl Observer, t0: f64, t1: f64, interval: f64, y: &State) {
        let mut t = t0 + interval;
        while t < t1 {
            observer.record(t, self.pose_of(y), &self.finger_positions(t), &[]);
            t += interval;
        }
    }

    /// Samples inside an accepted step taken with the contact set `mode`, each by its own
    /// Dormand–Prince step from the step's start: more faithful than an interpolant, but not
    /// error-controlled themselves, so where a contact switches inside the step a sample may overlap
    /// the object by up to ~1e-6 m that the step's end does not.
    pub(super) fn observe_dense(
        &self,
        observer: &mut impl Observer,
        (t0, y0, f0): (f64, &State, &Twist),
        t1: f64,
        interval: f64,
        mode: u32,
    ) {
        let mut solvers = self.solvers.clone();
        let mut scratch = Scratch::default();
        let mut t = t0 + interval;
        while t < t1 {
            let velocity = |y: &State, t: f64| {
                self.model.velocity(y, t, mode, &mut solvers, &mut scratch).map(|v| v.twist).map_err(|_| Squeezed)
            };
            if let Ok((y, _, _)) = dp5(y0, t0, t - t0, *f0, self.length, self.tol, velocity) {
                self.observe_with(observer, t, &y, mode, &solvers);
            }
            t += interval;
        }
    }
}
