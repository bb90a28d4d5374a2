//! [`JobMemory`]: the memory a job may use, resolved once at start-up from the settings and
//! the address-space limit this process inherited.
//!
//! An operator may start the service under an address-space limit (`ulimit -v` in a shell,
//! `LimitAS=` in a systemd unit, `prlimit --as=`, a container runtime's rlimits). Every job's
//! process inherits it, and an unprivileged process can lower its hard limit but never raise
//! it. So the job memory the service admits (`max_job_memory_mb`) is lowered, where needed,
//! until the job's memory and its process's headroom fit under the inherited hard limit: a
//! job too large for it is refused with a 422 by the estimate, never started to fail with
//! "Operation not permitted".

use crate::jobspec::Limits;
use crate::server::settings::{
    ADDRESS_SPACE_HEADROOM_BYTES, ADDRESS_SPACE_PER_THREAD_BYTES, Settings,
};

/// The setting named in a refusal when the limit was lowered by the inherited one.
const LOWERED_SETTING: &str = "max_job_memory_mb, lowered to fit the inherited address-space \
                               limit";

/// The job memory of this service, its inherited limit applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JobMemory {
    /// Largest estimated peak memory of one job, bytes: what the estimate admits
    /// (`max_job_memory_mb` resolved, or less under an inherited limit).
    pub max_job_memory_bytes: u64,
    /// Address-space limit of each job's process, bytes (`job_address_space_mb`, or the job
    /// memory plus the process's headroom), never above the inherited hard limit.
    pub address_space_bytes: u64,
    /// The hard address-space limit (RLIMIT_AS) this process inherited, bytes; `None`:
    /// unlimited.
    pub inherited_address_space_bytes: Option<u64>,
    /// Whether `max_job_memory_bytes` is below the settings' because of the inherited limit.
    pub lowered: bool,
}

/// The hard address-space limit of this process, bytes; `None`: unlimited.
pub fn inherited_address_space() -> Option<u64> {
    rustix::process::getrlimit(rustix::process::Resource::As).maximum
}

impl JobMemory {
    /// Resolves `settings` under an inherited hard limit of `inherited` bytes. Fails, with
    /// the sentence to print, when the limit leaves less than the least job needs.
    pub fn resolve(settings: &Settings, inherited: Option<u64>) -> Result<Self, String> {
        let configured = settings.max_job_memory_bytes();
        let headroom = headroom_bytes(settings);
        let mut memory = Self {
            max_job_memory_bytes: configured,
            address_space_bytes: settings.job_address_space_bytes(),
            inherited_address_space_bytes: inherited,
            lowered: false,
        };
        let Some(hard) = inherited else {
            return Ok(memory);
        };
        if configured.saturating_add(headroom) > hard {
            memory.max_job_memory_bytes = hard.saturating_sub(headroom);
            memory.lowered = true;
        }
        // (A setting below the least job is refused by the start-up itself.)
        let least = crate::budget::least_peak_bytes();
        if memory.lowered && memory.max_job_memory_bytes < least {
            return Err(format!(
                "the inherited address-space limit of {} MB (ulimit -v, LimitAS=, prlimit --as) \
                 admits no job: a job's process needs about {} MB for the least job and {} MB \
                 of headroom; raise the limit to at least {} MB or remove it",
                hard / 1_000_000,
                least.div_ceil(1_000_000),
                headroom.div_ceil(1_000_000),
                (least + headroom).div_ceil(1_000_000)
            ));
        }
        memory.address_space_bytes = if settings.job_address_space_mb == 0 {
            memory.max_job_memory_bytes.saturating_add(headroom).min(hard)
        } else {
            memory.address_space_bytes.min(hard)
        };
        Ok(memory)
    }

    /// The limits every job is validated against: the settings', with this job memory.
    pub fn limits(&self, settings: &Settings) -> Limits {
        Limits {
            max_memory_bytes: self.max_job_memory_bytes,
            memory_setting: if self.lowered { LOWERED_SETTING } else { "max_job_memory_mb" },
            ..settings.limits()
        }
    }
}

/// What a job's process maps beyond its job's memory: the binary, stacks and arenas
/// ([`ADDRESS_SPACE_HEADROOM_BYTES`]) and the extra deposition threads'.
fn headroom_bytes(settings: &Settings) -> u64 {
    let threads = settings.job_threads().saturating_sub(1) as u64;
    ADDRESS_SPACE_HEADROOM_BYTES
        .saturating_add(threads.saturating_mul(ADDRESS_SPACE_PER_THREAD_BYTES))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(max_job_memory_mb: u64) -> Settings {
        let mut s = Settings::defaults();
        s.max_job_memory_mb = max_job_memory_mb;
        s.threads_per_job = 1;
        s
    }

    #[test]
    fn no_inherited_limit_keeps_the_settings() {
        let s = settings(2000);
        let m = JobMemory::resolve(&s, None).unwrap();
        assert_eq!(m.max_job_memory_bytes, 2_000_000_000);
        assert_eq!(m.address_space_bytes, 2_000_000_000 + ADDRESS_SPACE_HEADROOM_BYTES);
        assert!(!m.lowered);
        assert_eq!(m.limits(&s).memory_setting, "max_job_memory_mb");
    }

    #[test]
    fn a_roomy_inherited_limit_changes_nothing() {
        let s = settings(2000);
        let m = JobMemory::resolve(&s, Some(8_000_000_000)).unwrap();
        assert_eq!(m.max_job_memory_bytes, 2_000_000_000);
        assert!(!m.lowered);
        assert_eq!(m.inherited_address_space_bytes, Some(8_000_000_000));
    }

    #[test]
    fn a_low_inherited_limit_lowers_the_job_memory_to_fit_with_its_headroom() {
        // `ulimit -v 3000000` (KiB) under a 20 GB setting.
        let s = settings(20_000);
        let hard = 3_072_000_000;
        let m = JobMemory::resolve(&s, Some(hard)).unwrap();
        assert!(m.lowered);
        assert_eq!(m.max_job_memory_bytes, hard - ADDRESS_SPACE_HEADROOM_BYTES);
        assert_eq!(m.address_space_bytes, hard, "never above the inherited hard limit");
        let l = m.limits(&s);
        assert_eq!(l.max_memory_bytes, hard - ADDRESS_SPACE_HEADROOM_BYTES);
        assert!(l.memory_setting.contains("inherited"), "{}", l.memory_setting);
    }

    #[test]
    fn an_explicit_address_space_is_capped_by_the_inherited_limit() {
        let mut s = settings(200);
        s.job_address_space_mb = 5000;
        let m = JobMemory::resolve(&s, Some(3_000_000_000)).unwrap();
        assert!(!m.lowered, "200 MB and its headroom fit");
        assert_eq!(m.address_space_bytes, 3_000_000_000);
        s.job_address_space_mb = 60;
        assert_eq!(
            JobMemory::resolve(&s, Some(3_000_000_000)).unwrap().address_space_bytes,
            60e6 as u64
        );
    }

    #[test]
    fn a_limit_below_the_least_job_is_refused_with_what_to_raise_it_to() {
        let e = JobMemory::resolve(&settings(2000), Some(500_000_000)).unwrap_err();
        assert!(e.contains("inherited address-space limit of 500 MB"), "{e}");
        assert!(e.contains("raise the limit to at least"), "{e}");
    }
}
