//! What the machine offers a job: its memory, read once from the operating system (`/proc`
//! and the control group), and this process's peak resident memory. The only reads of
//! `/proc` in the crate's library; nothing calls them implicitly (`Limits::default` is pure,
//! `Limits::for_this_machine` reads).

use std::sync::OnceLock;

/// Memory assumed when the operating system does not say (not Linux, no `/proc`), bytes:
/// 4 GiB.
pub const FALLBACK_MEMORY_BYTES: u64 = 4 << 30;
/// The share of the machine's memory that jobs may plan to use; the rest is headroom for
/// the operating system, the service itself and the estimate's own error.
pub const JOB_MEMORY_SHARE: f64 = 0.75;

/// The memory this process may use, bytes: the machine's `MemTotal`, or the control group's
/// limit when that is lower (a container); [`FALLBACK_MEMORY_BYTES`] when neither is known.
pub fn memory_bytes() -> u64 {
    static MEMORY: OnceLock<u64> = OnceLock::new();
    *MEMORY.get_or_init(|| {
        let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| mem_total(&s));
        let cgroup = ["/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"]
            .iter()
            .find_map(|p| std::fs::read_to_string(p).ok()?.trim().parse::<u64>().ok());
        match (total, cgroup) {
            (Some(t), Some(c)) => t.min(c),
            (Some(t), None) => t,
            (None, Some(c)) => c,
            (None, None) => FALLBACK_MEMORY_BYTES,
        }
    })
}

/// The memory limit of one job when `workers` jobs run at once on a machine of
/// `machine_bytes`: [`JOB_MEMORY_SHARE`] of it, divided among them. Pure.
pub fn job_memory_bytes(machine_bytes: u64, workers: usize) -> u64 {
    (machine_bytes as f64 * JOB_MEMORY_SHARE / workers.max(1) as f64) as u64
}

/// The default memory limit of one job when `workers` jobs run at once on this machine:
/// [`job_memory_bytes`] of [`memory_bytes`].
pub fn default_job_memory_bytes(workers: usize) -> u64 {
    job_memory_bytes(memory_bytes(), workers)
}

/// This process's peak resident memory so far (`VmHWM`), bytes; `None` off Linux.
#[cfg(feature = "cli")]
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// `MemTotal` of a `/proc/meminfo` text, in bytes.
fn mem_total(meminfo: &str) -> Option<u64> {
    let line = meminfo.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_mem_total_in_kibibytes() {
        assert_eq!(
            mem_total("MemTotal:       24576000 kB\nMemFree: 1 kB\n"),
            Some(24576000 * 1024)
        );
        assert_eq!(mem_total("nothing here"), None);
        assert!(memory_bytes() > 0);
        assert!(default_job_memory_bytes(2) < default_job_memory_bytes(1));
    }
}
