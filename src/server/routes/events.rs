//! `GET /jobs/{id}/events`: Server-Sent Events.
//!
//! A `status` event with the full document first and on every change of state, `progress`
//! events at most four per second in between, then the terminal event (`successful`,
//! `failed` or `dismissed`) and the end of the stream. `id:` is the job's version. Progress
//! is state, so a reconnect (with `Last-Event-ID`) simply starts again from a fresh
//! snapshot. Streams end when the service shuts down.
//!
//! A stream reads the job's live channel in the hub: fed by the worker if the job runs on
//! this replica, else by a follower that reads the store once a second (the job waits in the
//! queue or runs on another replica). If the job leaves this replica without ending (its
//! lease was lost), the stream follows it wherever it runs next.

use crate::server::error::ApiError;
use crate::server::model::Snapshot;
use crate::server::state::{AppState, parse_id};
use axum::extract::{Path, State};
use axum::http::{HeaderValue, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use std::convert::Infallible;
use std::time::Duration;
use tokio::sync::mpsc;
use tokio::time::Instant;
use tokio_stream::wrappers::ReceiverStream;
use uuid::Uuid;

/// Least interval between two `progress` events.
const PROGRESS_EVERY: Duration = Duration::from_millis(250);
/// Keep-alive comment interval.
const KEEP_ALIVE: Duration = Duration::from_secs(15);

type Tx = mpsc::Sender<Result<Event, Infallible>>;

/// `GET /jobs/{id}/events`.
pub async fn events(
    State(st): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let id = parse_id(&id)?;
    let first = st.snapshot(id).await?;
    let (tx, out) = mpsc::channel(16);
    tokio::spawn(pump(st.clone(), id, first, tx));
    let sse = Sse::new(ReceiverStream::new(out)).keep_alive(KeepAlive::new().interval(KEEP_ALIVE));
    let mut resp = sse.into_response();
    let h = resp.headers_mut();
    h.insert("x-accel-buffering", HeaderValue::from_static("no"));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache, no-transform"));
    Ok(resp)
}

fn event(kind: &str, snap: &Snapshot, data: &serde_json::Value) -> Event {
    Event::default().event(kind).id(snap.rec.version.to_string()).data(data.to_string())
}

/// Sends the status event, and the terminal one if the job has ended. True: stream over.
async fn send_status(tx: &Tx, snap: &Snapshot, first: bool) -> bool {
    let doc = snap.status_doc();
    let mut ev = event("status", snap, &doc);
    if first {
        ev = ev.retry(Duration::from_secs(2));
    }
    if tx.send(Ok(ev)).await.is_err() {
        return true;
    }
    if snap.rec.status.is_terminal() {
        let _ = tx.send(Ok(event(snap.rec.status.as_str(), snap, &doc))).await;
        return true;
    }
    false
}

async fn pump(st: AppState, id: Uuid, first: Snapshot, tx: Tx) {
    if send_status(&tx, &first, true).await {
        return;
    }
    let mut last = first;
    let mut last_progress = Instant::now() - PROGRESS_EVERY;
    loop {
        // The live channel: the job's if it runs here, else a follower of the store. A
        // change between our read and the subscription is in the channel's current value.
        let mut rx = st.follow(last.clone()).tx.subscribe();
        loop {
            let cur = rx.borrow_and_update().clone();
            if cur.rec.version > last.rec.version || cur.rec.status != last.rec.status {
                if cur.rec.status != last.rec.status {
                    if send_status(&tx, &cur, false).await {
                        return;
                    }
                } else {
                    let due = last_progress + PROGRESS_EVERY;
                    if Instant::now() < due {
                        tokio::select! {
                            _ = tokio::time::sleep_until(due) => continue,
                            _ = st.shutdown.cancelled() => return,
                            _ = tx.closed() => return,
                        }
                    }
                    let ev = event("progress", &cur, &cur.progress_doc());
                    if tx.send(Ok(ev)).await.is_err() {
                        return;
                    }
                    last_progress = Instant::now();
                }
                last = cur;
            }
            tokio::select! {
                r = rx.changed() => if r.is_err() { break },
                _ = st.shutdown.cancelled() => return,
                _ = tx.closed() => return,
            }
        }
        // The job left the hub without a last word here: the store has it. If it has not
        // ended (it is queued again, or runs elsewhere), follow it on.
        match st.snapshot(id).await {
            Ok(s) => {
                if (s.rec.status != last.rec.status || s.rec.version > last.rec.version)
                    && send_status(&tx, &s, false).await
                {
                    return;
                }
                if s.rec.status.is_terminal() {
                    return;
                }
                last = s;
            }
            Err(_) => return,
        }
    }
}
