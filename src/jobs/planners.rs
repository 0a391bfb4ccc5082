//! The planners a process keeps between plans of a job (a search's canonical search, a design's
//! ask/tell state), by job id: rebuilding one from the database costs its preparation (every
//! strategy's time, and for polygons a simulation each), so the recently used are kept.

use super::Plan;
use super::lifecycle::{Held, Transition};
use crate::db::DbError;
use crate::db::units::{self, NewUnit};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Jobs whose planner this process keeps between plans (the least recently used beyond are dropped,
/// and rebuilt from the database when needed).
const PLANNERS_KEPT: usize = 16;

/// A job's planner, kept between plans, behind an async lock held while it plans.
pub(super) type Slot<P> = Arc<tokio::sync::Mutex<Option<P>>>;

/// A job's progress as stored: units done, of, simulations, the best so far (JSON).
pub(super) type Progress = (i64, i64, i64, Option<String>);

/// What a plan of a job that hands out one question at a time (a search, a design) decided.
pub(super) enum Decision {
    /// Every useful question is out: wait for an answer.
    Wait,
    /// The job is over: its result and the result's summary for lists (JSON).
    Done(String, String),
    /// A bench proposal (JSON): the job waits for people.
    Propose(String),
    /// A question to hand out.
    Unit(NewUnit),
}

/// Writes what a plan decided, inside the transaction that holds the job's lock: the job starts
/// (if it is queued), its progress is `progress` when that changed, and then the decision's
/// transition (a unit claimed for `owner`, the job completed, or a proposal awaited). Returns the
/// plan and whether the job ended.
pub(super) async fn write(
    held: &mut Held,
    progress: Option<&Progress>,
    decision: Decision,
    owner: &str,
    lease_ms: i64,
) -> Result<(Plan, bool), DbError> {
    held.apply(Transition::Start).await?;
    if let Some((done, total, simulations, best)) = progress {
        held.set_progress(*done, *total, *simulations, best.as_deref()).await?;
    }
    Ok(match decision {
        Decision::Wait => (Plan::Nothing, false),
        Decision::Done(result, summary) => {
            let ended = held.apply(Transition::Complete { result: &result, summary: Some(&summary) }).await?;
            (Plan::Nothing, ended)
        }
        Decision::Propose(proposal) => {
            held.apply(Transition::AwaitBench { proposal: &proposal }).await?;
            (Plan::Nothing, false)
        }
        Decision::Unit(unit) => {
            let backend = held.backend();
            let id = held.job_id().to_string();
            match units::insert_claimed(held.tx(), backend, &id, &unit, owner, lease_ms).await? {
                Some(claimed) => (Plan::Unit(claimed), false),
                None => (Plan::Nothing, false),
            }
        }
    })
}

/// The planners of this process, by job id, with when each was last used.
pub(super) struct Planners<P> {
    slots: Mutex<HashMap<String, (Slot<P>, Instant)>>,
}

impl<P> Default for Planners<P> {
    fn default() -> Self {
        Planners { slots: Mutex::new(HashMap::new()) }
    }
}

impl<P> Planners<P> {
    /// The slot of job `id`'s planner (empty until a plan fills it).
    pub(super) fn slot(&self, id: &str) -> Slot<P> {
        let mut slots = self.slots.lock().expect("planner slots");
        let now = Instant::now();
        let slot = slots.entry(id.to_string()).or_insert_with(|| (Arc::default(), now));
        slot.1 = now;
        let found = slot.0.clone();
        while slots.len() > PLANNERS_KEPT {
            let oldest = slots
                .iter()
                .filter(|(k, (s, _))| k.as_str() != id && Arc::strong_count(s) == 1)
                .min_by_key(|(_, (_, used))| *used)
                .map(|(k, _)| k.clone());
            match oldest {
                Some(k) => slots.remove(&k),
                None => break,
            };
        }
        found
    }

    /// Drops job `id`'s planner (its job ended, or the planner may disagree with the database).
    pub(super) fn forget(&self, id: &str) {
        self.slots.lock().expect("planner slots").remove(id);
    }
}
