-- grasplab's schema (PostgreSQL). The SQLite twin in ../sqlite must stay equivalent: same tables,
-- columns and constraints; only column types differ (BYTEA/BLOB). Never edit an applied migration:
-- add a new one.

-- Stored specifications that documents may reference by id: objects, hands (fingers and motion),
-- error regions R_a, scenarios and strategy spaces. `spec` is the validated JSON document.
CREATE TABLE specs (
    id          TEXT PRIMARY KEY,
    kind        TEXT NOT NULL,          -- object | hand | error_region | scenario | space
    name        TEXT NOT NULL,
    spec        TEXT NOT NULL,
    created_at  TEXT NOT NULL           -- RFC 3339, UTC
);
CREATE INDEX specs_kind_created ON specs (kind, created_at);

-- Synchronous single-grasp simulations, kept for comparison.
CREATE TABLE simulations (
    id          TEXT PRIMARY KEY,
    spec        TEXT NOT NULL,
    result      TEXT NOT NULL,
    outcome     TEXT NOT NULL,
    created_at  TEXT NOT NULL
);
CREATE INDEX simulations_created ON simulations (created_at);

-- Region and search jobs: the queue. A worker claims a job by setting lease_owner and
-- lease_expires (milliseconds since the epoch) and keeps the lease fresh while it runs; an expired
-- lease makes the job claimable again. `awaiting` holds a search's proposal while it waits for
-- bench outcomes (such a job is not claimable).
CREATE TABLE jobs (
    id               TEXT PRIMARY KEY,
    kind             TEXT NOT NULL,     -- region | search
    name             TEXT NOT NULL,
    status           TEXT NOT NULL,     -- queued | running | completed | failed | cancelled
    spec             TEXT NOT NULL,
    oracle           TEXT NOT NULL,     -- simulation | bench (searches)
    created_at       TEXT NOT NULL,
    updated_at       TEXT NOT NULL,
    started_at       TEXT,
    finished_at      TEXT,
    lease_owner      TEXT,
    lease_expires    BIGINT,
    attempts         BIGINT NOT NULL DEFAULT 0,
    cancel_requested BIGINT NOT NULL DEFAULT 0,
    interrupt        BIGINT NOT NULL DEFAULT 0,   -- stop and queue again (oracle switch, shutdown)
    awaiting         TEXT,
    progress_done    BIGINT NOT NULL DEFAULT 0,
    progress_total   BIGINT NOT NULL DEFAULT 0,
    simulations      BIGINT NOT NULL DEFAULT 0,
    best             TEXT,
    result           TEXT,
    error            TEXT,
    idempotency_key  TEXT UNIQUE
);
CREATE INDEX jobs_claim ON jobs (status, created_at);
CREATE INDEX jobs_kind_created ON jobs (kind, created_at);

-- Every trial of every search, once: (job, index) and (job, strategy) are unique, so a job resumed
-- after a crash cannot store a trial twice.
CREATE TABLE trials (
    job_id         TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    trial_index    BIGINT NOT NULL,
    strategy       BIGINT NOT NULL,
    params         TEXT NOT NULL,
    feasible       BIGINT NOT NULL,
    time           DOUBLE PRECISION NOT NULL,
    failed_points  TEXT NOT NULL,       -- JSON array of R_a point indices
    simulations    BIGINT NOT NULL,
    seconds        DOUBLE PRECISION NOT NULL,
    oracle         TEXT NOT NULL,
    created_at     TEXT NOT NULL,
    PRIMARY KEY (job_id, trial_index),
    UNIQUE (job_id, strategy)
);

-- Every R_g grid: a region job's, and each tied strategy's whole region that broke a search's tie.
-- `cells` holds one outcome letter per lattice point, deflate-compressed when `encoding` says so.
CREATE TABLE grids (
    id           TEXT PRIMARY KEY,
    job_id       TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    strategy     BIGINT NOT NULL,       -- -1 for a region job's own grid
    lattice      TEXT NOT NULL,         -- JSON: x/y(/theta) axes
    encoding     TEXT NOT NULL,         -- letters | deflate
    cells        BYTEA NOT NULL,
    permissible  BIGINT NOT NULL,
    measure      DOUBLE PRECISION NOT NULL,
    simulations  BIGINT NOT NULL,
    created_at   TEXT NOT NULL,
    UNIQUE (job_id, strategy)
);

-- Bench verifications (Fig. 14): physical outcomes on a lattice compared with a region job's R_g.
CREATE TABLE verifications (
    id           TEXT PRIMARY KEY,
    region_id    TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    name         TEXT NOT NULL,
    outcomes     TEXT NOT NULL,         -- JSON array, with the simulated outcome of each point
    agreement    TEXT NOT NULL,         -- JSON confusion matrix, accuracy, IoU
    created_at   TEXT NOT NULL
);
CREATE INDEX verifications_created ON verifications (created_at);
