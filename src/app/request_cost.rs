//! The longest a request's own simulation may be estimated to take. A request answers within
//! `--request-timeout-seconds` and stops its computation when it times out; a simulation whose worst
//! case is far beyond that (a 256-gon turned by eight frictional fingers on 64 feet: about 247 s)
//! is refused before it starts, with its estimate, instead of holding a compute permit until the
//! request times out.

use super::AppError;
use crate::spec::cost::SimulationCost;
use grasplab_sim::grasp::Scenario;

/// The most seconds a request's simulation may be estimated to take (`--max-simulation-seconds`),
/// each simulation by its worst case ([`SimulationCost`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationBudget(pub f64);

impl SimulationBudget {
    /// Refuses `scenario`, at `pointer`, when its worst case exceeds the budget; `what` names the
    /// simulation (`the simulation`, `a pose off the lattice`).
    pub fn check(self, pointer: &str, what: &str, scenario: &Scenario) -> Result<(), AppError> {
        let cost = SimulationCost::of(scenario);
        if cost.seconds() > self.0 {
            return Err(AppError::field(
                pointer,
                format!("{what} could take {cost}; at most {} s is allowed (--max-simulation-seconds)", self.0),
            ));
        }
        Ok(())
    }
}
