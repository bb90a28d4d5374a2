-- The job table, which is also the queue shared by every replica.
--
-- A worker claims the oldest accepted job (`seq` order) with FOR UPDATE SKIP LOCKED and holds
-- it under a lease: `lease_token` names the claim, `replica` the process that holds it,
-- `lease_until` (the database's clock, so replicas' clocks never matter) is renewed every
-- second with the job's progress. A running job whose lease has expired is a dead attempt:
-- any replica puts it back (or fails it after max_attempts).
CREATE TABLE jobs (
    seq BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    id UUID NOT NULL UNIQUE,
    idempotency_key TEXT UNIQUE,
    spec BYTEA NOT NULL,
    seed BIGINT NOT NULL,
    status TEXT NOT NULL
        CHECK (status IN ('accepted', 'running', 'successful', 'failed', 'dismissed')),
    message TEXT,
    placed BIGINT NOT NULL,
    total BIGINT NOT NULL,
    total_is_estimate BOOLEAN NOT NULL,
    created TIMESTAMPTZ NOT NULL,
    started TIMESTAMPTZ,
    finished TIMESTAMPTZ,
    updated TIMESTAMPTZ NOT NULL,
    version BIGINT NOT NULL,
    attempts INTEGER NOT NULL DEFAULT 0,
    replica TEXT,
    lease_token UUID,
    lease_until TIMESTAMPTZ,
    mean_height_um DOUBLE PRECISION,
    spheres_per_s DOUBLE PRECISION
);
-- The queue: accepted jobs in submission order (what a claim scans).
CREATE INDEX jobs_queue ON jobs (seq) WHERE status = 'accepted';
-- Running jobs (what the reaper scans for expired leases).
CREATE INDEX jobs_running ON jobs (lease_until) WHERE status = 'running';
-- Listing by status, newest first.
CREATE INDEX jobs_by_status ON jobs (status, seq);
