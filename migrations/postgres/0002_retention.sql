-- Retention: the bytes of a successful job's results directory (what `max_results_mb`
-- counts), and when and why its result files were removed (`retention_hours` or the
-- quota); the row, its status document, stays.
ALTER TABLE jobs ADD COLUMN results_bytes BIGINT;
ALTER TABLE jobs ADD COLUMN expired TIMESTAMPTZ;
ALTER TABLE jobs ADD COLUMN expired_reason TEXT;
-- What the sweep scans: the successful jobs whose files are still there, by age.
CREATE INDEX jobs_kept ON jobs (finished) WHERE status = 'successful' AND expired IS NULL;
