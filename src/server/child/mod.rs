//! Every job runs in a child process of the same binary (`powderbed job-worker`), so that
//! nothing a job does (an allocation the machine refuses, a panic, a runaway loop, the
//! kernel's out-of-memory killer) can take the service, its other jobs or its connections
//! down with it.
//!
//! - [`protocol`]: what crosses the pipes: one [`protocol::Order`] line on the child's stdin
//!   (the job, its seed, where to write, its limits), then `cancel` lines; [`protocol::Report`]
//!   lines on its stdout (progress, then one outcome). End of stdin tells the child that the
//!   service is gone: it exits at once, so no orphan outlives a killed service.
//! - [`worker_main`]: the child: sets its address-space limit (`RLIMIT_AS`) before the job
//!   allocates anything, runs the job with the library's `job::run_job`, writes the results
//!   directory and reports.
//! - [`supervise`]: the parent's side, in a worker thread: starts the child, relays its
//!   progress to the job's observer, asks it to stop when the job is dismissed or the service
//!   shuts down (and kills it if it does not), kills it past `max_job_seconds`, and turns an
//!   exit without an outcome (a signal, an abort) into the reason the job failed.

pub mod protocol;
pub mod supervise;
pub mod worker_main;
