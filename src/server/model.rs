//! The job as the service sees it: its status, its stored record, and the OGC status
//! document (`statusInfo`) built from a record and its live progress.

use serde::Serialize;
use serde_json::{Value, json};
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;
use uuid::Uuid;

/// The process of one job: a bed deposited, analysed and written.
pub const PROCESS_ID: &str = "deposition";

/// The process of a study: a family of `deposition` jobs over a field of a job, or a fit
/// (`routes::studies`).
pub const STUDY_PROCESS_ID: &str = "study";

/// OGC API - Processes 1.0 job status.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JobStatus {
    /// Stored and queued; no worker has claimed it.
    Accepted,
    /// A worker holds its lease and runs it.
    Running,
    /// Finished; its results are published.
    Successful,
    /// Ended with an error (`message` says which); no results.
    Failed,
    /// Cancelled by `DELETE` (or with its study) before it finished.
    Dismissed,
}

impl JobStatus {
    /// Every status, in the order of the lifecycle.
    pub const ALL: [JobStatus; 5] = [
        JobStatus::Accepted,
        JobStatus::Running,
        JobStatus::Successful,
        JobStatus::Failed,
        JobStatus::Dismissed,
    ];

    /// The name in the API and the store (`accepted`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            JobStatus::Accepted => "accepted",
            JobStatus::Running => "running",
            JobStatus::Successful => "successful",
            JobStatus::Failed => "failed",
            JobStatus::Dismissed => "dismissed",
        }
    }

    /// Parses a stored or requested status; `succeeded` (the 2.0 draft's spelling) is
    /// accepted as `successful`.
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "accepted" => JobStatus::Accepted,
            "running" => JobStatus::Running,
            "successful" | "succeeded" => JobStatus::Successful,
            "failed" => JobStatus::Failed,
            "dismissed" => JobStatus::Dismissed,
            _ => return None,
        })
    }

    /// No further change will happen.
    pub fn is_terminal(self) -> bool {
        matches!(self, JobStatus::Successful | JobStatus::Failed | JobStatus::Dismissed)
    }
}

/// A stored job, without its specification (kept apart: it can be 64 KiB).
#[derive(Clone, Debug, PartialEq)]
pub struct JobRecord {
    /// The job's id (a UUID v7: ordered by creation).
    pub id: Uuid,
    /// Where it is in its lifecycle.
    pub status: JobStatus,
    /// Human-readable state; for a failed job, the error.
    pub message: Option<String>,
    /// The effective seed (named by the job or drawn at submission).
    pub seed: u64,
    /// Spheres placed so far (the last progress stored).
    pub placed: u64,
    /// Spheres the job will drop: its count, or the layer height's estimate.
    pub total: u64,
    /// Whether `total` is an estimate (a job stopped by its layer height).
    pub total_is_estimate: bool,
    /// When it was accepted.
    pub created: OffsetDateTime,
    /// When its current (last) run started; `None` before the first.
    pub started: Option<OffsetDateTime>,
    /// When it ended, whichever way; `None` while unfinished.
    pub finished: Option<OffsetDateTime>,
    /// When the record last changed.
    pub updated: OffsetDateTime,
    /// Bumped on every change of the status document; the weak ETag and the SSE `id:`.
    pub version: u64,
    /// Times the job was started (each start is recorded before the job runs).
    pub attempts: u32,
    /// Bytes of its published results directory when it finished (successful jobs): what
    /// the `max_results_mb` quota counts.
    pub results_bytes: Option<u64>,
    /// When the retention policy removed its result files (the record stays).
    pub expired: Option<OffsetDateTime>,
    /// Why they were removed (the setting and its value), for the 410 of its results.
    pub expired_reason: Option<String>,
}

impl JobRecord {
    /// A new job, accepted at `at`, that will drop `total` spheres (an estimate if
    /// `total_is_estimate`) with `seed`.
    pub fn accepted(
        id: Uuid,
        seed: u64,
        total: u64,
        total_is_estimate: bool,
        at: OffsetDateTime,
    ) -> Self {
        JobRecord {
            id,
            status: JobStatus::Accepted,
            message: None,
            seed,
            placed: 0,
            total,
            total_is_estimate,
            created: at,
            started: None,
            finished: None,
            updated: at,
            version: 1,
            attempts: 0,
            results_bytes: None,
            expired: None,
            expired_reason: None,
        }
    }
}

/// A record plus what only the running worker knows.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// The stored record (with the live `placed` of a job running here).
    pub rec: JobRecord,
    /// Current mean surface height, micrometres (running jobs only).
    pub mean_height_um: Option<f64>,
    /// Placement rate since this run started, spheres per second.
    pub spheres_per_s: Option<f64>,
}

impl Snapshot {
    /// The snapshot of a record alone: nothing live.
    pub fn of(rec: JobRecord) -> Self {
        Self { rec, mean_height_um: None, spheres_per_s: None }
    }

    /// Percent done, 0-100 (100 only once successful).
    pub fn progress(&self) -> u8 {
        let r = &self.rec;
        match r.status {
            JobStatus::Successful => 100,
            _ if r.total == 0 => 0,
            _ => ((r.placed.min(r.total) * 100) / r.total).min(99) as u8,
        }
    }

    /// Seconds left at the current rate, if running and the rate is known.
    pub fn eta_s(&self) -> Option<f64> {
        let rate = self.spheres_per_s.filter(|r| *r > 0.0)?;
        (self.rec.status == JobStatus::Running)
            .then(|| (self.rec.total.saturating_sub(self.rec.placed)) as f64 / rate)
    }

    /// The OGC `statusInfo` document.
    pub fn status_doc(&self) -> Value {
        let r = &self.rec;
        let base = format!("/jobs/{}", r.id);
        json!({
            "jobID": r.id.to_string(),
            "processID": PROCESS_ID,
            "type": "process",
            "status": r.status.as_str(),
            "message": r.message.clone().unwrap_or_else(|| default_message(r.status).into()),
            "progress": self.progress(),
            "placed": r.placed,
            "total": r.total,
            "total_is_estimate": r.total_is_estimate,
            "mean_height_um": self.mean_height_um,
            "spheres_per_s": self.spheres_per_s,
            "created": rfc3339(r.created),
            "started": r.started.map(rfc3339),
            "finished": r.finished.map(rfc3339),
            "updated": rfc3339(r.updated),
            "eta_s": self.eta_s(),
            "seed": r.seed,
            "attempts": r.attempts,
            "expired": r.expired.map(rfc3339),
            "links": [
                {"href": base, "rel": "self", "type": "application/json", "title": "this job"},
                {"href": format!("{base}/events"), "rel": "events",
                 "type": "text/event-stream", "title": "status and progress events"},
                {"href": format!("{base}/results"), "rel": "results",
                 "type": "application/json", "title": "results"},
                {"href": format!("{base}/results"),
                 "rel": "http://www.opengis.net/def/rel/ogc/1.0/results",
                 "type": "application/json", "title": "results"},
            ],
        })
    }

    /// The payload of an SSE `progress` event.
    pub fn progress_doc(&self) -> Value {
        json!({
            "placed": self.rec.placed,
            "total": self.rec.total,
            "progress": self.progress(),
            "mean_height_um": self.mean_height_um,
            "spheres_per_s": self.spheres_per_s,
            "eta_s": self.eta_s(),
        })
    }
}

fn default_message(s: JobStatus) -> &'static str {
    match s {
        JobStatus::Accepted => "queued",
        JobStatus::Running => "depositing",
        JobStatus::Successful => "done",
        JobStatus::Failed => "failed",
        JobStatus::Dismissed => "dismissed",
    }
}

/// Now, to the millisecond (what the documents show).
pub fn now() -> OffsetDateTime {
    let t = OffsetDateTime::now_utc();
    t.replace_millisecond(t.millisecond()).unwrap_or(t)
}

/// RFC 3339, UTC.
pub fn rfc3339(t: OffsetDateTime) -> String {
    t.format(&Rfc3339).unwrap_or_default()
}

/// Parses what [`rfc3339`] wrote.
pub fn parse_rfc3339(s: &str) -> Option<OffsetDateTime> {
    OffsetDateTime::parse(s, &Rfc3339).ok()
}
