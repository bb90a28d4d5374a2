//! Result files made on first request (the packing's viewer formats, the figures): a child
//! `powderbed export` or `powderbed figures` (`server::render`, which runs one per file at a
//! time) writes the file into the job's directory, where it stays; from then on it is a
//! stored file like the others (`stored_file`).

use super::stored_file::ready;
use crate::server::error::ApiError;
use crate::server::render;
use crate::server::state::AppState;
use std::path::{Path, PathBuf};
use uuid::Uuid;

/// Makes `target` of job `id` unless it exists, by the worker executable with `args`
/// (`key`: the name `render` serializes on); then, if it was new, records the job's grown
/// size and checks again that the job may be served (the quota may have taken this very
/// job).
pub(super) async fn made(
    st: &AppState,
    id: Uuid,
    key: &Path,
    target: &Path,
    args: &[String],
) -> Result<(), ApiError> {
    let had = tokio::fs::metadata(target).await.is_ok();
    render::ensure(&worker_exe(st)?, key, target, args).await?;
    if !had {
        crate::server::retention::grown(&st.workers, id).await;
        ready(st, id).await?;
    }
    Ok(())
}

fn worker_exe(st: &AppState) -> Result<PathBuf, ApiError> {
    st.settings
        .worker_exe()
        .map_err(|e| ApiError::Internal(format!("no executable to render with: {e}")))
}
