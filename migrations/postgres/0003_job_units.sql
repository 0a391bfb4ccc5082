-- Work units (issue 8): the pieces a job is cut into so that many worker processes, on many machines,
-- can share one job. A region's lattice is cut into ranges of points (`points`, then one `finish`
-- that puts the grid together; an adaptive region is one `region` unit), and a search hands out one
-- unit per trial (`trial`) or tie-breaking R_g (`robustness`) as it asks for them. The SQLite twin
-- in ../sqlite must stay equivalent.
--
-- A worker claims a queued unit by setting lease_owner and lease_expires (ms since the epoch) and
-- incrementing `attempt`, and keeps the lease fresh while it runs; a reaper returns units whose lease
-- expired to the queue. `attempt` is the fencing token: a result is stored only by the claim that
-- still holds it (`WHERE id = .. AND attempt = .. AND status = 'running'`, in the transaction that
-- stores the trial or grid), so a unit rescued from a dead worker is never stored twice.
CREATE TABLE job_units (
    id             TEXT PRIMARY KEY,
    job_id         TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    kind           TEXT NOT NULL,       -- points | finish | region | trial | robustness
    seq            BIGINT NOT NULL,     -- points: the range's number; trial, robustness: the strategy
    payload        TEXT NOT NULL,       -- JSON: what to compute
    status         TEXT NOT NULL,       -- queued | running | done | cancelled
    attempt        BIGINT NOT NULL DEFAULT 0,
    lease_owner    TEXT,
    lease_expires  BIGINT,
    interrupt      BIGINT NOT NULL DEFAULT 0,   -- stop and drop (a search switched to bench trials)
    result         TEXT,                -- points: JSON outcome letters and counts
    simulations    BIGINT NOT NULL DEFAULT 0,
    created_at     TEXT NOT NULL,
    updated_at     TEXT NOT NULL,
    UNIQUE (job_id, kind, seq)
);
CREATE INDEX job_units_queued ON job_units (created_at, job_id, seq) WHERE status = 'queued';
CREATE INDEX job_units_running ON job_units (lease_expires) WHERE status = 'running';
CREATE INDEX job_units_job ON job_units (job_id, status);
