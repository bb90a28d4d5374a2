//! `GET /jobs/{id}/results/packing?f=f32&max=N`: a bed of more than `N` spheres as every
//! k-th sphere (`k = ceil(spheres / N)`, so at most `N` of them, spread evenly over the drop
//! order and so over the bed), streamed from the stored `packing.f32` with a rewritten
//! header (`spheres`, `stride`). Deterministic, so it has a strong `ETag` (the stored file's,
//! with the stride) and a `Content-Length`, as every result file; a bed of at most `N`
//! spheres is the stored file itself.
//!
//! The records are read in blocks by `spawn_blocking` (positioned reads of the stored file,
//! which never changes once written), never on the async runtime.

use super::stored_file::{file_tag, missing, respond};
use crate::export::{F32_RECORD_BYTES, F32Header, ResultFile};
use crate::server::error::ApiError;
use crate::server::state::AppState;
use axum::body::{Body, Bytes};
use axum::http::HeaderMap;
use axum::response::Response;
use std::os::unix::fs::FileExt;
use std::sync::Arc;
use uuid::Uuid;

/// Records sent per chunk of the body (about 64 KiB).
const RECORDS_PER_CHUNK: u64 = 3276;
/// Largest contiguous read for one chunk; sparser subsets read record by record.
const MAX_BLOCK_BYTES: u64 = 4 << 20;
/// Largest header read (a header is a few hundred bytes).
const MAX_HEADER_BYTES: usize = 64 * 1024;

/// Serves at most `max` spheres of the job's stored `packing.f32` (which exists); `None`
/// when the bed has no more than `max` (the stored file is the answer).
pub(super) async fn serve_f32_subset(
    st: &AppState,
    id: Uuid,
    max: u64,
    headers: &HeaderMap,
) -> Result<Option<Response>, ApiError> {
    let path = st.data.file(id, ResultFile::PackingF32);
    let opened = {
        let path = path.clone();
        tokio::task::spawn_blocking(move || -> std::io::Result<_> {
            let f = std::fs::File::open(&path)?;
            let meta = f.metadata()?;
            let mut head = vec![0u8; (meta.len() as usize).min(MAX_HEADER_BYTES)];
            f.read_exact_at(&mut head, 0)?;
            Ok((f, meta, head))
        })
        .await
        .map_err(|e| ApiError::Internal(format!("reading packing.f32: {e}")))?
        .map_err(|e| missing(id, e))?
    };
    let (file, meta, head) = opened;
    let (hdr, data_at) = F32Header::parse(&head)
        .ok_or_else(|| ApiError::Internal(format!("packing.f32 of {id} has no valid header")))?;
    let stride = hdr.spheres.div_ceil(max).max(1);
    if stride == 1 {
        return Ok(None);
    }
    let count = hdr.spheres.div_ceil(stride);
    let sub = F32Header { spheres: count, stride: hdr.stride * stride, ..hdr };
    let head = sub.to_bytes();
    let len = head.len() as u64 + count * F32_RECORD_BYTES as u64;

    let name = ResultFile::PackingF32.name();
    let tag = file_tag(id, name, &meta, &[&stride.to_le_bytes()], headers);

    let disposition = format!("attachment; filename=\"{id}.f32\"");
    let media_type = ResultFile::PackingF32.media_type();
    Ok(Some(respond(headers, &tag, media_type, &disposition, || {
        let reader = Records { file: Arc::new(file), data_at: data_at as u64, stride, count };
        let first = futures_util::stream::once(async move { Ok(Bytes::from(head)) });
        let rest = futures_util::stream::unfold((reader, 0u64), |(r, next)| async move {
            if next >= r.count {
                return None;
            }
            let n = RECORDS_PER_CHUNK.min(r.count - next);
            let r2 = r.clone();
            let chunk = tokio::task::spawn_blocking(move || r2.read(next, n))
                .await
                .unwrap_or_else(|e| Err(std::io::Error::other(e.to_string())));
            Some((chunk.map(Bytes::from), (r, next + n)))
        });
        // Fused: the body may be polled once more after its end.
        let stream = futures_util::StreamExt::fuse(futures_util::StreamExt::chain(first, rest));
        (Body::from_stream(stream), len)
    })))
}

/// Every `stride`-th record of a stored file, from `data_at`.
#[derive(Clone)]
struct Records {
    file: Arc<std::fs::File>,
    data_at: u64,
    stride: u64,
    count: u64,
}

impl Records {
    /// The subset's records `first .. first + n`.
    fn read(&self, first: u64, n: u64) -> std::io::Result<Vec<u8>> {
        let rec = F32_RECORD_BYTES as u64;
        let mut out = Vec::with_capacity((n * rec) as usize);
        let span = (n - 1) * self.stride * rec + rec;
        let at = self.data_at + first * self.stride * rec;
        if span <= MAX_BLOCK_BYTES {
            let mut block = vec![0u8; span as usize];
            self.file.read_exact_at(&mut block, at)?;
            for k in 0..n {
                let o = (k * self.stride * rec) as usize;
                out.extend_from_slice(&block[o..o + F32_RECORD_BYTES]);
            }
        } else {
            let mut one = [0u8; F32_RECORD_BYTES];
            for k in 0..n {
                self.file.read_exact_at(&mut one, at + k * self.stride * rec)?;
                out.extend_from_slice(&one);
            }
        }
        Ok(out)
    }
}
