//! The deployment's limits on a job ([`Limits`]): how many spheres it may drop, how much
//! memory its processes may plan to use, and whether its figures count. A plain value below
//! the job specification (which checks the counts against it) and the budget (which checks
//! the memory and the work, `budget::Footprint::check`); the service builds it from its
//! settings, the command line from its flags.
//!
//! [`Limits::default`] is pure: the limits of a machine whose memory is unknown
//! ([`memory::FALLBACK_MEMORY_BYTES`], one job at a time). [`Limits::for_this_machine`]
//! reads this machine's memory (`/proc`, once).

use crate::memory;

/// Limits that depend on the deployment, not the job.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Largest number of spheres a job may drop or be estimated to need (default
    /// [`DEFAULT_MAX_PARTICLES`]). It also bounds the analysis's work (`crate::budget`).
    pub max_particles: u64,
    /// Largest estimated peak memory of one job, bytes (`crate::budget`; default
    /// [`memory::job_memory_bytes`] of [`memory::FALLBACK_MEMORY_BYTES`] for one job at a
    /// time, 3 GiB; [`Limits::for_this_machine`]: of this machine's memory).
    pub max_memory_bytes: u64,
    /// The setting that sets `max_memory_bytes`, named when a job is refused for it
    /// (`max_job_memory_mb` in the service, `--max-memory-mb` on the command line).
    pub memory_setting: &'static str,
    /// Whether the job's figures may be rendered, so that their process counts against
    /// `max_memory_bytes` too (the service: always; the command line: with `--figures`).
    pub figures: bool,
}

/// The default of [`Limits::max_particles`].
pub const DEFAULT_MAX_PARTICLES: u64 = 5_000_000;

impl Limits {
    /// The default limits with the memory of one job at a time on this machine
    /// ([`memory::default_job_memory_bytes`]: reads `/proc` once).
    pub fn for_this_machine() -> Self {
        Limits { max_memory_bytes: memory::default_job_memory_bytes(1), ..Limits::default() }
    }

    /// The limits of a command-line run: `max_particles`, and `max_memory_mb` megabytes
    /// (10^6 bytes; `None`: [`Limits::for_this_machine`]'s), named `--max-memory-mb` in a
    /// refusal; `figures` when the run renders them.
    pub fn from_flags(max_particles: u64, max_memory_mb: Option<u64>, figures: bool) -> Self {
        let max_memory_bytes = match max_memory_mb {
            Some(mb) => mb * 1_000_000,
            None => memory::default_job_memory_bytes(1),
        };
        Limits { max_particles, max_memory_bytes, memory_setting: "--max-memory-mb", figures }
    }
}

impl Default for Limits {
    /// Pure: the limits of one job at a time on a machine of
    /// [`memory::FALLBACK_MEMORY_BYTES`] (nothing is read from the operating system).
    fn default() -> Self {
        Self {
            max_particles: DEFAULT_MAX_PARTICLES,
            max_memory_bytes: memory::job_memory_bytes(memory::FALLBACK_MEMORY_BYTES, 1),
            memory_setting: "max_job_memory_mb",
            figures: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_an_unknown_machine_and_this_machine_is_read() {
        assert_eq!(Limits::default().max_memory_bytes, 3 << 30);
        assert_eq!(
            Limits::for_this_machine().max_memory_bytes,
            memory::default_job_memory_bytes(1)
        );
        let flags = Limits::from_flags(10, Some(50), false);
        assert_eq!((flags.max_particles, flags.max_memory_bytes), (10, 50_000_000));
        assert_eq!(flags.memory_setting, "--max-memory-mb");
        assert_eq!(
            Limits::from_flags(10, None, true).max_memory_bytes,
            Limits::for_this_machine().max_memory_bytes
        );
    }
}
