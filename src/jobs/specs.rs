//! Each job's validated spec, parsed once per process and shared by its units: a region's ranges of
//! lattice points and a search's trials read the same stored text, which never changes once the job
//! is stored (only its oracle, status and progress do).

use super::{Failure, Jobs};
use crate::db::Db;
use crate::db::jobs::{self as jobs_db, Job, JobKind};
use crate::spec::{
    CalibrationJobSpec, DesignSpec, Invalid, RegionSpec, SearchSpec, parse_design_spec, parse_region_spec,
    parse_search_spec,
};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// Specs kept at once; the least recently used goes first.
const SPECS_KEPT: usize = 32;

/// A kind of job whose validated spec is kept once parsed: its parser and its cache in [`Jobs`].
pub(crate) trait KeptSpec: Sized + Send + Sync + 'static {
    /// The jobs whose spec this is.
    const KIND: JobKind;
    /// Parses and validates a stored spec.
    fn parse(text: &[u8]) -> Result<Self, Invalid>;
    /// Where [`Jobs`] keeps them.
    fn cache(jobs: &Jobs) -> &SpecCache<Self>;
}

impl KeptSpec for RegionSpec {
    const KIND: JobKind = JobKind::Region;
    fn parse(text: &[u8]) -> Result<Self, Invalid> {
        parse_region_spec(text)
    }
    fn cache(jobs: &Jobs) -> &SpecCache<Self> {
        &jobs.inner.region_specs
    }
}

impl KeptSpec for SearchSpec {
    const KIND: JobKind = JobKind::Search;
    fn parse(text: &[u8]) -> Result<Self, Invalid> {
        parse_search_spec(text)
    }
    fn cache(jobs: &Jobs) -> &SpecCache<Self> {
        &jobs.inner.search_specs
    }
}

impl KeptSpec for CalibrationJobSpec {
    const KIND: JobKind = JobKind::Calibration;
    fn parse(text: &[u8]) -> Result<Self, Invalid> {
        CalibrationJobSpec::parse(text)
    }
    fn cache(jobs: &Jobs) -> &SpecCache<Self> {
        &jobs.inner.calibration_specs
    }
}

impl KeptSpec for DesignSpec {
    const KIND: JobKind = JobKind::Design;
    fn parse(text: &[u8]) -> Result<Self, Invalid> {
        parse_design_spec(text)
    }
    fn cache(jobs: &Jobs) -> &SpecCache<Self> {
        &jobs.inner.design_specs
    }
}

impl Jobs {
    /// The validated spec of a loaded job, parsed once per process: the handlers that read a job's
    /// spec (its plots, geometry, replays, trials and bench proposals) share what its units parsed.
    pub(crate) async fn spec<T: KeptSpec>(&self, job: &Job) -> Result<Arc<T>, Invalid> {
        T::cache(self).get(&job.id, || async { T::parse(job.spec.as_bytes()) }).await
    }

    /// The validated spec of the job a unit belongs to, read from the database only when not kept.
    pub(super) async fn unit_spec<T: KeptSpec>(&self, db: &Db, job_id: &str) -> Result<Arc<T>, Failure> {
        T::cache(self)
            .get(job_id, || async {
                let job = jobs_db::get(db, T::KIND, job_id).await?.ok_or(Failure::Job("the job vanished".into()))?;
                T::parse(job.spec.as_bytes()).map_err(|e| Failure::Job(format!("the stored spec is invalid: {e}")))
            })
            .await
    }
}

/// The parsed specs of recent jobs, by job id.
#[derive(Debug)]
pub(crate) struct SpecCache<T> {
    specs: Mutex<HashMap<String, (Arc<T>, u64)>>,
    /// A use counter: the stamp of each entry's last use.
    clock: std::sync::atomic::AtomicU64,
}

impl<T> Default for SpecCache<T> {
    fn default() -> Self {
        SpecCache { specs: Mutex::new(HashMap::new()), clock: std::sync::atomic::AtomicU64::new(0) }
    }
}

impl<T> SpecCache<T> {
    /// The spec of job `id`, parsed by `parse` from its stored text the first time (the lock is not
    /// held while it parses: two units of a new job may both parse it, and either result is the same).
    pub(super) async fn get<E, F>(&self, id: &str, parse: impl FnOnce() -> F) -> Result<Arc<T>, E>
    where
        F: Future<Output = Result<T, E>>,
    {
        let stamp = self.clock.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        if let Some((spec, used)) = self.specs.lock().expect("spec cache").get_mut(id) {
            *used = stamp;
            return Ok(spec.clone());
        }
        let spec = Arc::new(parse().await?);
        let mut specs = self.specs.lock().expect("spec cache");
        specs.insert(id.to_string(), (spec.clone(), stamp));
        while specs.len() > SPECS_KEPT {
            let Some(oldest) = specs.iter().min_by_key(|(_, (_, used))| *used).map(|(k, _)| k.clone()) else { break };
            specs.remove(&oldest);
        }
        Ok(spec)
    }

    /// How many specs are kept.
    #[cfg(test)]
    fn len(&self) -> usize {
        self.specs.lock().expect("spec cache").len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[tokio::test]
    async fn a_spec_is_parsed_once_per_job_and_the_least_recently_used_goes_first() {
        let cache = SpecCache::<String>::default();
        let parses = AtomicUsize::new(0);
        let parse = |id: String| {
            parses.fetch_add(1, Ordering::Relaxed);
            async move { Ok::<_, ()>(format!("spec of {id}")) }
        };
        for _ in 0..3 {
            assert_eq!(*cache.get("a", || parse("a".into())).await.unwrap(), "spec of a");
        }
        assert_eq!(parses.load(Ordering::Relaxed), 1, "parsed once, used three times");
        for k in 0..SPECS_KEPT {
            cache.get(&format!("j{k}"), || parse(format!("j{k}"))).await.unwrap();
        }
        assert_eq!(cache.len(), SPECS_KEPT);
        // "a" was used least recently: it went, and comes back by parsing again.
        cache.get("a", || parse("a".into())).await.unwrap();
        assert_eq!(parses.load(Ordering::Relaxed), SPECS_KEPT + 2);
        // A failed parse keeps nothing.
        assert!(cache.get("bad", || async { Err::<String, _>("corrupt") }).await.is_err());
        assert_eq!(cache.len(), SPECS_KEPT);
    }
}
