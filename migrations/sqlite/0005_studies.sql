-- Studies (issue 20): one request that runs a family of jobs. The request is stored
-- resolved (its seeds written in), so a restart re-plans the same study from it and from
-- its jobs; `status` uses the jobs' vocabulary.
CREATE TABLE IF NOT EXISTS studies (
    id TEXT PRIMARY KEY,
    request BLOB NOT NULL,
    status TEXT NOT NULL,
    message TEXT,
    created TEXT NOT NULL,
    updated TEXT NOT NULL
);
-- A study's jobs: the study, and the planner's key of the point-seed (`{"point": p,
-- "seed_index": i}`). Unique together, so two planners (a restart, two replicas) that plan
-- the same job insert it once.
ALTER TABLE jobs ADD COLUMN study_id TEXT;
ALTER TABLE jobs ADD COLUMN study_key TEXT;
CREATE UNIQUE INDEX IF NOT EXISTS jobs_study_key ON jobs (study_id, study_key);
CREATE INDEX IF NOT EXISTS studies_unfinished ON studies (status) WHERE status IN ('accepted', 'running');
