-- The store is the queue: a worker claims the oldest accepted job under a lease (named by a
-- token, held by a replica, renewed every second until `lease_until`, unix milliseconds),
-- and saves the job's progress with each renewal.
ALTER TABLE jobs ADD COLUMN replica TEXT;
ALTER TABLE jobs ADD COLUMN lease_token TEXT;
ALTER TABLE jobs ADD COLUMN lease_until INTEGER;
ALTER TABLE jobs ADD COLUMN mean_height_um REAL;
ALTER TABLE jobs ADD COLUMN spheres_per_s REAL;
