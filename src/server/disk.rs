//! The results volume's free space, and the floor under it (`min_free_disk_mb`).
//!
//! A job is refused before it runs, not after: a submission whose estimated results
//! (`budget::Footprint::disk_bytes`) do not fit, or that arrives while the volume is below
//! its floor, is a 507 ([`DiskGuard::refuse`]); no worker claims a job while the volume is
//! below the floor ([`DiskGuard::short`]), so queued jobs wait for space instead of failing
//! one after another. The free space is what an unprivileged writer may use (`f_bavail`:
//! the blocks reserved for root do not count), read with `statvfs` on every check (a system
//! call of microseconds).

use crate::memory::human_bytes;
use std::io;
use std::path::{Path, PathBuf};

/// Bytes of `path`'s file system that an unprivileged process may still write.
pub fn free_bytes(path: &Path) -> io::Result<u64> {
    let st = rustix::fs::statvfs(path)?;
    Ok(st.f_bavail.saturating_mul(st.f_frsize))
}

/// Bytes of the files under `dir` (allocated, as the file system counts them: what removing
/// them frees); 0 if it does not exist.
pub fn dir_bytes(dir: &Path) -> io::Result<u64> {
    use std::os::unix::fs::MetadataExt;
    let mut total = 0u64;
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        let entries = match std::fs::read_dir(&d) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => continue,
            r => r?,
        };
        for e in entries {
            let e = e?;
            let meta = e.metadata()?;
            if meta.is_dir() {
                todo.push(e.path());
            } else {
                // `st_blocks` is in 512-byte units whatever the block size.
                total = total.saturating_add(meta.blocks().saturating_mul(512));
            }
        }
    }
    Ok(total)
}

/// The floor under the results volume's free space.
#[derive(Clone, Debug)]
pub struct DiskGuard {
    /// The data directory (its file system is the results volume).
    pub dir: PathBuf,
    /// `min_free_disk_mb` in bytes.
    pub min_free_bytes: u64,
}

impl DiskGuard {
    /// Why the volume is below its floor (free space, floor), or `None` when it is not. A
    /// free space that cannot be read counts as enough: the writes will tell.
    pub fn short(&self) -> Option<String> {
        let free = free_bytes(&self.dir).ok()?;
        (free < self.min_free_bytes).then(|| {
            format!(
                "free disk {} below min_free_disk_mb {} (the results volume of {})",
                human_bytes(free),
                human_bytes(self.min_free_bytes),
                self.dir.display()
            )
        })
    }

    /// Why a job whose results take about `need` bytes cannot be accepted now, or `None`.
    pub fn refuse(&self, need: u64) -> Option<String> {
        self.refuse_for(need, "the job's")
    }

    /// [`Self::refuse`] for results of `whose` (`the job's`, `the study's jobs'`).
    pub fn refuse_for(&self, need: u64, whose: &str) -> Option<String> {
        if let Some(why) = self.short() {
            return Some(why);
        }
        let free = free_bytes(&self.dir).ok()?;
        (free < need).then(|| {
            format!(
                "free disk {} below {whose} estimated results of {}",
                human_bytes(free),
                human_bytes(need)
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_space_is_read_and_files_are_counted_by_their_blocks() {
        let tmp = tempfile::tempdir().unwrap();
        assert!(free_bytes(tmp.path()).unwrap() > 0);
        std::fs::create_dir_all(tmp.path().join("a/b")).unwrap();
        std::fs::write(tmp.path().join("a/b/x"), vec![7u8; 100_000]).unwrap();
        std::fs::write(tmp.path().join("y"), vec![7u8; 5_000]).unwrap();
        let n = dir_bytes(tmp.path()).unwrap();
        assert!((105_000..=120_000).contains(&n), "{n}");
        assert_eq!(dir_bytes(&tmp.path().join("missing")).unwrap(), 0);
        let guard = DiskGuard { dir: tmp.path().into(), min_free_bytes: u64::MAX };
        assert!(guard.short().unwrap().contains("min_free_disk_mb"));
        let guard = DiskGuard { dir: tmp.path().into(), min_free_bytes: 0 };
        assert_eq!(guard.short(), None);
        assert!(guard.refuse(u64::MAX).unwrap().contains("estimated results"));
        assert_eq!(guard.refuse(1), None);
    }
}
