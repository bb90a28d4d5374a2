-- Each start of a job is recorded before it runs: a job whose process keeps dying is
-- retried at most `max_attempts` times, then failed.
ALTER TABLE jobs ADD COLUMN attempts INTEGER NOT NULL DEFAULT 0;
