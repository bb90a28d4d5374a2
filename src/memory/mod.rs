//! Memory, in one leaf that every layer may import (it imports nothing from the crate):
//!
//! - `alloc`: fallible allocation of the large structures whose size a job decides (the
//!   engine's sphere list, grid and surface columns; the analysis's bins and cubes):
//!   [`try_zeroed`], [`try_with_capacity`], [`reserve`], [`reserve_exact`],
//!   [`reserve_entry`], each failing with [`OutOfMemory`] instead of aborting the process;
//!   [`map_bytes`] counts what a hash map holds;
//! - `size`: byte sizes for a person, [`human_bytes`] (`80 GB`) and [`amount`]
//!   (`about 80 GB`): the crate's one byte-size printer;
//! - `machine`: what the machine offers, read from `/proc` (and the control group) once:
//!   [`default_job_memory_bytes`], [`peak_rss_bytes`].
//!
//! Sizes are bytes in `u64`, saturating: `u64::MAX` is a request past any machine, and prints
//! as `more than 1 EB`.

mod alloc;
mod machine;
mod size;

pub use alloc::{
    OutOfMemory, map_bytes, reserve, reserve_entry, reserve_exact, try_with_capacity, try_zeroed,
};
/// The command line's measure of a run (feature `cli`).
#[cfg(feature = "cli")]
pub use machine::peak_rss_bytes;
pub use machine::{FALLBACK_MEMORY_BYTES, default_job_memory_bytes, job_memory_bytes};
pub use size::{amount, human_bytes};
