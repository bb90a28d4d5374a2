//! Black-box tests of the HTTP service against a real server: in-process on port 0 with a
//! temporary data directory (`support`), and the built binary as a child process (`binary`).
//!
//! Modules:
//! - `lifecycle`: POST -> poll -> results; CSV/JSON/porosity equal the library's run
//!   directory for the same spec and seed; listing; OGC discovery and execute.
//! - `errors`: every error status with its problem+json body; queue-full 503; panics.
//! - `drops`: explicit drops in the job or uploaded as CSV, the same bytes as `powderbed run
//!   --drops`; bad drops refused at their pointers.
//! - `events`: the SSE sequence and `Last-Event-ID` resumption.
//! - `cancel`: DELETE of queued, running and finished jobs.
//! - `caching`: idempotent POST, ETag/304 on status and results, gzip.
//! - `auth`: bearer tokens.
//! - `openapi`: the router's routes equal the spec's paths; the spec is served.
//! - `recovery`: shutdown requeues, restart finishes; unwritable data directory.
//! - `binary`: the real binary: start, SIGTERM, kill -9 mid-job and restart; served files
//!   equal `powderbed run`'s; `powderbed health`; the settings file at its default path; a
//!   burst of 503s logged at WARN, counted.
//! - `inherited_limit`: the binary under `prlimit --as` (an inherited address-space limit):
//!   the job memory lowered to fit and reported in `/ready`, a normal job successful, a larger
//!   one refused with a 422 at its field, one out of memory in its process failed alone; a
//!   limit too low for any job stops the start.
//! - `limits`: jobs over the memory or work limit refused naming their field; a job out of
//!   memory, past `max_job_seconds` or dismissed ends alone in its own process.
//! - `load`: 50 concurrent clients polling while jobs run.
//! - `figures`: viewer formats and figures made on first request, equal to the CLI's,
//!   cached across a restart; their problem documents.
//! - `page`: the web page over HTTP: negotiation, versioned assets, the preview, the binary
//!   packing and its subsets, what tokens leave open.
//! - `browser`: the page in headless Chromium over WebDriver (`support::browser`): the 904L
//!   preset from the form to its figures and 3D view, a wrong field, cancel, tokens; no
//!   console errors. Skipped, loudly, without the Debian chromium and chromium-driver.
//! - `browser_study`: a study from the page in the same browser: the form's study mode over a
//!   preset's field, a refused study at its field, the study page's progress per point, its
//!   table (equal to `study.json`), plot and job links; Cancel dismisses every point.
//! - `spread`: a spread job's layers as JSON and as the CLI's `layers.csv` (`results/layers`),
//!   the summary's `spread`; a poured job's layers 404; a spread job with a height 422.
//! - `replicas`: several processes of the built binary sharing one PostgreSQL queue (a
//!   throwaway cluster the test starts, `support::postgres`) and one data directory: jobs
//!   round-robin, SIGKILL mid-job, lease expiry, cancel and events across replicas, a
//!   poisoned job, the database restarted. Skipped, loudly, without the Debian package.
//! - `storage`: below `min_free_disk_mb` a job is a 507 and `/ready` says why; a queued job
//!   waits for space; a disk that fills mid-run (a small tmpfs) fails that job alone.
//! - `studies`: a study's table equals its jobs (and the library's runs of them), a fit out
//!   of reach says so, a bad study is a 422 at its pointers, DELETE dismisses every point, a
//!   restart mid-study ends with the same rows.
//! - `retention`: `retention_hours` and `max_results_mb` on SQLite and on two PostgreSQL
//!   replicas: the oldest results go first, 410 afterwards, the status documents kept.

mod support;

#[path = "server/auth.rs"]
mod auth;
#[path = "server/binary.rs"]
mod binary;
#[path = "server/browser.rs"]
mod browser;
#[path = "server/browser_study.rs"]
mod browser_study;
#[path = "server/caching.rs"]
mod caching;
#[path = "server/cancel.rs"]
mod cancel;
#[path = "server/drops.rs"]
mod drops;
#[path = "server/errors.rs"]
mod errors;
#[path = "server/events.rs"]
mod events;
#[path = "server/figures.rs"]
mod figures;
#[path = "server/inherited_limit.rs"]
mod inherited_limit;
#[path = "server/lifecycle.rs"]
mod lifecycle;
#[path = "server/limits.rs"]
mod limits;
#[path = "server/load.rs"]
mod load;
#[path = "server/ogc_study.rs"]
mod ogc_study;
#[path = "server/openapi.rs"]
mod openapi;
#[path = "server/page.rs"]
mod page;
#[path = "server/recovery.rs"]
mod recovery;
#[path = "server/replicas.rs"]
mod replicas;
#[path = "server/retention.rs"]
mod retention;
#[path = "server/spread.rs"]
mod spread;
#[path = "server/storage.rs"]
mod storage;
#[path = "server/studies.rs"]
mod studies;
