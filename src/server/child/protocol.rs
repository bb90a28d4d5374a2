//! The messages between the service and a job's process: JSON, one per line.

use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The first line the service writes to the child's stdin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Order {
    /// The job as it was submitted (JSON text), validated again by the child.
    pub job: String,
    /// The effective seed.
    pub seed: u64,
    /// The empty directory to write the results into (`jobs/{id}.partial-{claim}`).
    pub out_dir: PathBuf,
    /// `RLIMIT_AS` for the child, bytes; 0: none.
    pub address_space_bytes: u64,
    /// The service's particle limit (the child validates the job against it).
    pub max_particles: u64,
    /// Threads of the deposition (`threads_per_job`); absent from an older service's order:
    /// one.
    #[serde(default = "one_thread")]
    pub threads: usize,
}

fn one_thread() -> usize {
    1
}

/// Written by the service after the order to ask the job to stop (it stops at the engine's
/// next check, at most 1,000 spheres later).
pub const CANCEL: &str = "cancel";

/// A line the child writes to its stdout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Report {
    /// The engine's progress (`engine::Progress`).
    Progress { placed: u64, total: u64, total_is_estimate: bool, mean_height_um: f64 },
    /// The results directory is written; the last line.
    Done { placed: u64 },
    /// Stopped on request; the last line.
    Cancelled { placed: u64 },
    /// The job could not finish (an allocation refused, a panic, a write error); the last line.
    Failed { reason: String },
}

/// Exit status of a child whose service went away (its stdin closed) before the job ended.
pub const EXIT_ORPHANED: u8 = 3;
/// Exit status of a child that could not read its order.
pub const EXIT_BAD_ORDER: u8 = 4;
