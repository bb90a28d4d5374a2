//! The data directory: `powderbed.sqlite3` and one results directory per finished job.
//!
//! `jobs/{id}/` is exactly what `powderbed run JOB.json --out DIR` writes (plus
//! `packing.json`). It is written as `jobs/{id}.partial/` and renamed into place, and the
//! parent directory is fsynced, so a results directory either is complete or does not exist.

pub use crate::export::ResultFile;
use std::io;
use std::path::{Path, PathBuf};
use uuid::Uuid;

/// Paths under the data directory.
#[derive(Clone, Debug)]
pub struct DataDir {
    root: PathBuf,
}

impl DataDir {
    /// Creates the directory tree if needed and checks that it is writable.
    pub fn open(root: &Path) -> io::Result<Self> {
        std::fs::create_dir_all(root.join("jobs"))?;
        let probe = root.join(".write-probe");
        std::fs::write(&probe, b"ok")?;
        std::fs::remove_file(&probe)?;
        Ok(Self { root: root.to_path_buf() })
    }

    pub fn database(&self) -> PathBuf {
        self.root.join("powderbed.sqlite3")
    }

    pub fn job_dir(&self, id: Uuid) -> PathBuf {
        self.root.join("jobs").join(id.to_string())
    }

    pub fn partial_dir(&self, id: Uuid) -> PathBuf {
        self.root.join("jobs").join(format!("{id}.partial"))
    }

    pub fn file(&self, id: Uuid, f: ResultFile) -> PathBuf {
        self.job_dir(id).join(f.name())
    }

    /// An empty `jobs/{id}.partial/` to write results into.
    pub fn fresh_partial(&self, id: Uuid) -> io::Result<PathBuf> {
        let p = self.partial_dir(id);
        remove_dir_if_exists(&p)?;
        std::fs::create_dir_all(&p)?;
        Ok(p)
    }

    /// Renames the partial directory into place (replacing an older copy left by a crash
    /// between this rename and the store update) and makes the rename durable.
    pub fn publish(&self, id: Uuid) -> io::Result<()> {
        let dest = self.job_dir(id);
        remove_dir_if_exists(&dest)?;
        std::fs::rename(self.partial_dir(id), &dest)?;
        std::fs::File::open(self.root.join("jobs"))?.sync_all()
    }

    /// Removes a job's results (finished or partial).
    pub fn remove(&self, id: Uuid) -> io::Result<()> {
        remove_dir_if_exists(&self.partial_dir(id))?;
        remove_dir_if_exists(&self.job_dir(id))
    }

    /// Removes every `*.partial` directory (left by a crash mid-write).
    pub fn sweep_partials(&self) -> io::Result<usize> {
        let mut n = 0;
        for e in std::fs::read_dir(self.root.join("jobs"))? {
            let p = e?.path();
            if p.extension().is_some_and(|x| x == "partial") {
                remove_dir_if_exists(&p)?;
                n += 1;
            }
        }
        Ok(n)
    }
}

fn remove_dir_if_exists(p: &Path) -> io::Result<()> {
    match std::fs::remove_dir_all(p) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
        r => r,
    }
}
