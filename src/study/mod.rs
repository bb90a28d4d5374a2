//! Studies: one request that runs a family of jobs over one or two numeric fields of a job
//! (a grid), or searches one field for the value at which a measure meets a target (a fit),
//! and answers with a table, a plot and, for a fit, the value (issue 20; `docs/studies.md`).
//!
//! A study is read like a job (`spec`: every problem at once, each at its JSON pointer, as
//! [`crate::jobspec::SpecError`]); every point-seed it will run is an ordinary job JSON,
//! admitted with the same validation and the same budget as a job (`expand`) before anything
//! runs, and the study as a whole is held to [`StudyLimits::max_study_jobs`].
//!
//! Running is the caller's: [`plan::next_step`] is a pure function of the study and the
//! measures of the jobs finished so far, returning the jobs still to run or the finished
//! [`Table`] (and [`FitOutcome`]). Replaying the same results gives the same next jobs, so a
//! service that stores each job's [`JobKey`] and measures resumes after a restart from its
//! stored jobs alone; nothing here is async or spawns, and only `write` (a finished study's
//! files, shared by the command line and the service) touches the disk.
//!
//! Files: `field` (a varied field: its pointer into the job, the mixture's complement),
//! `axis` (values of an axis, linear or log), `measure` (the names a study can measure, from
//! `summary.json`), `spec` (the request, validated), `read` (its parts, read one at a time), `schema` (its JSON Schema), `expand` (a point-seed's job and its
//! admission), `plan` (the planner), `fit` (the bracketing root finder), `table` (rows,
//! CSV and JSON writers), `write` (the finished study's files).

mod axis;
mod expand;
mod field;
#[cfg(feature = "figures")]
mod figure;
mod fit;
mod measure;
mod plan;
mod read;
mod schema;
mod spec;
mod table;
#[cfg(test)]
mod tests;
#[cfg(feature = "figures")]
mod write;

pub use axis::{Axis, Scale};
pub use expand::{disk_bytes, point_job};
pub use field::Field;
#[cfg(feature = "figures")]
pub use figure::figure_layout;
pub use fit::{FIT_RESOLUTION, FitOutcome, FitSpec, Stop};
pub use measure::{DEFAULT_MEASURES, MEASURES, Measure, Measured};
pub use plan::{JobKey, PointJob, Results, Step, next_step};
pub use schema::study_json_schema;
pub use spec::{
    DEFAULT_MAX_FIT_EVALUATIONS, DEFAULT_MAX_STUDY_JOBS, Grid, SeedPolicy, Study, StudyKind,
    StudyLimits, parse_study,
};
pub use table::{Row, Table, mean_std};
#[cfg(feature = "figures")]
pub use write::write_results;
