-- A unit whose worker died while running it (its process was killed or aborted: the lease expired, or
-- an embedded server restarted with it running) is queued again and counts one more crash. A unit that
-- kills every process that runs it (one that asks for more memory than there is) would otherwise be
-- retried forever: once `crashes` reaches the limit (`MAX_UNIT_CRASHES` in src/db/units.rs) its job is
-- failed instead. A worker that stops cleanly and gives its unit back does not count a crash. The twin
-- in the other backend's folder must stay equivalent.
ALTER TABLE job_units ADD COLUMN crashes BIGINT NOT NULL DEFAULT 0;
