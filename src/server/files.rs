//! The data directory: `powderbed.sqlite3` (with the default store) and one results
//! directory per finished job. With PostgreSQL, every replica mounts the same one.
//!
//! `jobs/{id}/` is exactly what `powderbed run JOB.json --out DIR` writes (plus
//! `packing.json`). Each attempt writes it as `jobs/{id}.partial-{claim}/` (the claim token:
//! unique per attempt, so two attempts of a job, say a replica that lost its lease and the
//! one that took over, never write into one directory) and renames it into place, and the
//! parent directory is fsynced, so a results directory either is complete or does not exist.
//! Only the partial directories of dead claims are ever swept: on a shared volume the others
//! are being written by live replicas.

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

    pub fn job_dir(&self, id: Uuid) -> PathBuf {
        self.root.join("jobs").join(id.to_string())
    }

    /// A study's results: `study.csv`, `study.json`, `fit.json`, `figures/study.svg|png`
    /// (`study_driver`).
    pub fn study_dir(&self, id: Uuid) -> PathBuf {
        self.root.join("studies").join(id.to_string())
    }

    /// Where the attempt `claim` of job `id` writes its results.
    pub fn partial_dir(&self, id: Uuid, claim: Uuid) -> PathBuf {
        self.root.join("jobs").join(format!("{id}.partial-{}", claim.simple()))
    }

    pub fn file(&self, id: Uuid, f: ResultFile) -> PathBuf {
        self.job_dir(id).join(f.name())
    }

    /// An empty partial directory for the attempt `claim` of job `id`.
    pub fn fresh_partial(&self, id: Uuid, claim: Uuid) -> io::Result<PathBuf> {
        let p = self.partial_dir(id, claim);
        remove_dir_if_exists(&p)?;
        std::fs::create_dir_all(&p)?;
        Ok(p)
    }

    /// Renames the attempt's partial directory into place (replacing an older copy left by
    /// a crash between this rename and the store update) and makes the rename durable.
    pub fn publish(&self, id: Uuid, claim: Uuid) -> io::Result<()> {
        let dest = self.job_dir(id);
        remove_dir_if_exists(&dest)?;
        std::fs::rename(self.partial_dir(id, claim), &dest)?;
        std::fs::File::open(self.root.join("jobs"))?.sync_all()
    }

    /// Removes the partial results of the attempt `claim` of job `id`.
    pub fn remove_partial(&self, id: Uuid, claim: Uuid) -> io::Result<()> {
        remove_dir_if_exists(&self.partial_dir(id, claim))
    }

    /// Removes a job's published results.
    pub fn remove(&self, id: Uuid) -> io::Result<()> {
        remove_dir_if_exists(&self.job_dir(id))
    }

    /// [`DataDir::remove`] from async code: in a blocking thread, so that removing the
    /// directory of a large job never holds a runtime thread.
    pub async fn remove_off_runtime(&self, id: Uuid) -> io::Result<()> {
        let data = self.clone();
        tokio::task::spawn_blocking(move || data.remove(id)).await.map_err(io::Error::other)?
    }

    /// [`DataDir::remove_partial`] from async code, in a blocking thread.
    pub async fn remove_partial_off_runtime(&self, id: Uuid, claim: Uuid) -> io::Result<()> {
        let data = self.clone();
        tokio::task::spawn_blocking(move || data.remove_partial(id, claim))
            .await
            .map_err(io::Error::other)?
    }

    /// Removes every partial directory whose attempt is not among the `live` claims (job,
    /// claim token): left by a crash mid-write, on this machine or another replica. The
    /// directory is listed before the store is asked for `live` (by the caller), and an
    /// attempt's claim is stored before its directory is made, so a directory being written
    /// is never taken for a dead one. Directories of the form before claim tokens
    /// (`{id}.partial`) are always dead.
    pub fn sweep_partials(&self, listed: Vec<PathBuf>, live: &[(Uuid, Uuid)]) -> io::Result<usize> {
        let mut n = 0;
        for p in listed {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            let alive = parse_partial(name).is_some_and(|claim| live.contains(&claim));
            if !alive {
                remove_dir_if_exists(&p)?;
                n += 1;
            }
        }
        Ok(n)
    }

    /// Every partial directory now (the first half of [`DataDir::sweep_partials`]).
    pub fn list_partials(&self) -> io::Result<Vec<PathBuf>> {
        let mut out = Vec::new();
        for e in std::fs::read_dir(self.root.join("jobs"))? {
            let p = e?.path();
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if name.contains(".partial") {
                out.push(p);
            }
        }
        Ok(out)
    }
}

/// The (job, claim) of a partial directory's name `{id}.partial-{claim}`.
fn parse_partial(name: &str) -> Option<(Uuid, Uuid)> {
    let (id, claim) = name.split_once(".partial-")?;
    Some((Uuid::parse_str(id).ok()?, Uuid::parse_str(claim).ok()?))
}

fn remove_dir_if_exists(p: &Path) -> io::Result<()> {
    match std::fs::remove_dir_all(p) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
        r => r,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_dead_attempts_partial_directories_are_swept() {
        let tmp = tempfile::tempdir().unwrap();
        let data = DataDir::open(tmp.path()).unwrap();
        let (job, live, dead) = (Uuid::now_v7(), Uuid::now_v7(), Uuid::now_v7());
        let a = data.fresh_partial(job, live).unwrap();
        let b = data.fresh_partial(job, dead).unwrap();
        let legacy = tmp.path().join("jobs").join(format!("{job}.partial"));
        std::fs::create_dir_all(&legacy).unwrap();
        std::fs::create_dir_all(data.job_dir(Uuid::now_v7())).unwrap();
        let listed = data.list_partials().unwrap();
        assert_eq!(listed.len(), 3);
        assert_eq!(data.sweep_partials(listed, &[(job, live)]).unwrap(), 2);
        assert!(a.is_dir() && !b.exists() && !legacy.exists());
        data.publish(job, live).unwrap();
        assert!(data.job_dir(job).is_dir() && !a.exists());
    }
}
