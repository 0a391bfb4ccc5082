//! The planners a process keeps between plans of a job (a search's canonical search, a design's
//! ask/tell state), by job id: rebuilding one from the database costs its preparation (every
//! strategy's time, and for polygons a simulation each), so the recently used are kept.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Jobs whose planner this process keeps between plans (the least recently used beyond are dropped,
/// and rebuilt from the database when needed).
const PLANNERS_KEPT: usize = 16;

/// A job's planner, kept between plans, behind an async lock held while it plans.
pub(super) type Slot<P> = Arc<tokio::sync::Mutex<Option<P>>>;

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
