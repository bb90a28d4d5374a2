//! Validation of a `JobRequest` into a `JobSpec` (STUB; the spec helper replaces this).

/// One problem with the job, located by a JSON pointer (RFC 6901).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct FieldError {
    pub pointer: String,
    pub detail: String,
}

/// Every problem found in a job.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("invalid job specification")]
pub struct ValidationErrors(pub Vec<FieldError>);

/// Limits that depend on the deployment, not the job.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Largest number of spheres a job may drop or be estimated to need (default 5,000,000).
    pub max_particles: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Self { max_particles: 5_000_000 }
    }
}
