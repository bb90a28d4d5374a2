//! Files derived from a finished job on first request, and cached beside its results: the
//! packing in the viewer formats (`packing.vtp`, `.dump`, `.xyz`) and the figures
//! (`figures/STEM.svg` and `.png`).
//!
//! A missing file is made by a child process of the same binary (`Settings::worker_exe`):
//! `powderbed export DIR --format F` or `powderbed figures DIR --only NAME [options]`,
//! exactly the commands a user runs, so the service's files are their bytes. The child
//! writes atomically (`export::write_atomic`), so a reader sees the whole file or none, and
//! a crash or out-of-memory ends only the child. One render at a time per target file (later
//! requests for the same file wait for it, then find it made), and at most
//! [`MAX_CONCURRENT_RENDERS`] at once in the process; a render that outlives
//! [`RENDER_TIMEOUT`] is killed. The files live in the job's directory, so a restart keeps
//! them and dismissing the job removes them.

use crate::server::error::ApiError;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, LazyLock, Mutex};
use std::time::Duration;
use tokio::sync::Semaphore;

/// Renders running at once (each a child process; the machine's cores are the workers').
pub const MAX_CONCURRENT_RENDERS: usize = 2;
/// Longest a render may take.
pub const RENDER_TIMEOUT: Duration = Duration::from_secs(300);

/// One lock per target file being made, and the process-wide bound on renders. Keyed by
/// the absolute target path, so services in one process (tests) never share an entry.
static LOCKS: LazyLock<Mutex<HashMap<PathBuf, Arc<tokio::sync::Mutex<()>>>>> =
    LazyLock::new(|| Mutex::new(HashMap::new()));
static SLOTS: Semaphore = Semaphore::const_new(MAX_CONCURRENT_RENDERS);

/// Makes sure `target` exists, running `exe args` (which must create it) when it does not.
/// Renders sharing a `key` (the SVG and PNG of one figure, made by one command) run one at
/// a time.
pub async fn ensure(
    exe: &Path,
    key: &Path,
    target: &Path,
    args: &[String],
) -> Result<(), ApiError> {
    if exists(target).await {
        return Ok(());
    }
    let lock = {
        let mut map = LOCKS.lock().unwrap_or_else(|e| e.into_inner());
        map.entry(key.to_path_buf()).or_default().clone()
    };
    let result = async {
        let _one = lock.lock().await;
        // Made by the render this request waited for.
        if exists(target).await {
            return Ok(());
        }
        let _slot = SLOTS
            .acquire()
            .await
            .map_err(|_| ApiError::RenderFailed("the renderer is shutting down".into()))?;
        run(exe, args).await?;
        if exists(target).await {
            Ok(())
        } else {
            Err(ApiError::RenderFailed(format!("the render did not write {}", name(target))))
        }
    }
    .await;
    let mut map = LOCKS.lock().unwrap_or_else(|e| e.into_inner());
    if map.get(key).is_some_and(|l| Arc::strong_count(l) <= 2) {
        map.remove(key);
    }
    drop(lock);
    result
}

async fn exists(p: &Path) -> bool {
    tokio::fs::metadata(p).await.is_ok_and(|m| m.is_file())
}

fn name(p: &Path) -> String {
    p.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned())
}

/// Runs the child to completion; its last line of stderr says why it failed.
async fn run(exe: &Path, args: &[String]) -> Result<(), ApiError> {
    let child = tokio::process::Command::new(exe)
        .args(args)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .kill_on_drop(true)
        .spawn()
        .map_err(|e| ApiError::RenderFailed(format!("cannot start the renderer: {e}")))?;
    let out = match tokio::time::timeout(RENDER_TIMEOUT, child.wait_with_output()).await {
        Ok(Ok(o)) => o,
        Ok(Err(e)) => return Err(ApiError::RenderFailed(format!("the renderer failed: {e}"))),
        Err(_) => {
            return Err(ApiError::RenderFailed(format!(
                "the render took longer than {} s",
                RENDER_TIMEOUT.as_secs()
            )));
        }
    };
    if out.status.success() {
        return Ok(());
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    let why = stderr.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("no message");
    tracing::warn!(status = %out.status, stderr = %stderr, "render failed");
    Err(ApiError::RenderFailed(format!("the renderer exited with {}: {why}", out.status)))
}
