//! What the machine offers a job: its memory, read once from the operating system; and
//! fallible allocation of the large arrays whose size a job decides ([`try_zeroed`]), so that
//! a job asking for more than the machine has fails with a reason instead of aborting.

use std::sync::OnceLock;

/// Memory assumed when the operating system does not say (not Linux, no `/proc`).
const FALLBACK_MEMORY_BYTES: u64 = 4 << 30;
/// The share of the machine's memory that jobs may plan to use; the rest is headroom for
/// the operating system, the service itself and the estimate's own error.
pub const JOB_MEMORY_SHARE: f64 = 0.75;

/// The memory this process may use, bytes: the machine's `MemTotal`, or the control group's
/// limit when that is lower (a container).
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

/// The default memory limit of one job when `workers` jobs run at once:
/// [`JOB_MEMORY_SHARE`] of [`memory_bytes`], divided among them.
pub fn default_job_memory_bytes(workers: usize) -> u64 {
    (memory_bytes() as f64 * JOB_MEMORY_SHARE / workers.max(1) as f64) as u64
}

/// This process's peak resident memory so far (`VmHWM`), bytes; `None` off Linux.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// An allocation the machine refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("out of memory: {what} needs {}", crate::budget::human_bytes(*.bytes))]
pub struct OutOfMemory {
    /// What was being allocated ("the z profile's bins").
    pub what: &'static str,
    /// Its size, bytes.
    pub bytes: u64,
}

/// A vector of `n` default values, or [`OutOfMemory`] when the allocator refuses it.
pub fn try_zeroed<T: Clone + Default>(n: usize, what: &'static str) -> Result<Vec<T>, OutOfMemory> {
    let mut v = try_with_capacity(n, what)?;
    v.resize(n, T::default());
    Ok(v)
}

/// An empty vector with room for exactly `n` values, or [`OutOfMemory`].
pub fn try_with_capacity<T>(n: usize, what: &'static str) -> Result<Vec<T>, OutOfMemory> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| OutOfMemory {
        what,
        bytes: (n as u64).saturating_mul(std::mem::size_of::<T>() as u64),
    })?;
    Ok(v)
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

    #[test]
    fn a_refused_allocation_is_an_error_not_an_abort() {
        let e = try_zeroed::<f64>(usize::MAX / 4, "a test array").unwrap_err();
        assert_eq!(e.what, "a test array");
        assert!(e.to_string().starts_with("out of memory: a test array needs"), "{e}");
        assert_eq!(try_zeroed::<f64>(3, "small").unwrap(), vec![0.0; 3]);
    }
}
