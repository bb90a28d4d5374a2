-- Studies (issue 20): one request that runs a family of jobs. The request is stored
-- resolved (its seeds written in), so any replica re-plans the same study from it and from
-- its jobs; `status` uses the jobs' vocabulary.
CREATE TABLE studies (
    id UUID PRIMARY KEY,
    request BYTEA NOT NULL,
    status TEXT NOT NULL
        CHECK (status IN ('accepted', 'running', 'successful', 'failed', 'dismissed')),
    message TEXT,
    created TIMESTAMPTZ NOT NULL,
    updated TIMESTAMPTZ NOT NULL
);
-- A study's jobs: the study, and the planner's key of the point-seed (`{"point": p,
-- "seed_index": i}`). Unique together, so two replicas that plan the same job at once
-- insert it once (NULLs are distinct: the jobs of no study are not constrained).
ALTER TABLE jobs ADD COLUMN study_id UUID;
ALTER TABLE jobs ADD COLUMN study_key TEXT;
CREATE UNIQUE INDEX jobs_study_key ON jobs (study_id, study_key);
CREATE INDEX studies_unfinished ON studies (status) WHERE status IN ('accepted', 'running');
