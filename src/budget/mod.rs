//! The memory and work a job needs, estimated from the job alone before it runs, and the
//! check against the deployment's [`Limits`].
//!
//! A job's peak memory does not scale with its sphere count alone: the surface columns and
//! the neighbour grid's cells scale with the box area over the diameters squared, the
//! profiles with the height over the bin width, the segment cubes with the volume over the
//! cube edge cubed. [`Footprint::of`] sizes every structure of the two processes a job runs
//! in (the job itself: deposition, then analysis and the files; and the rendering of its
//! figures: the packing read back, analysed again, drawn) from the engine's, the analysis's
//! and the figures' own estimates (`engine::footprint`, `analysis::footprint`,
//! `figures::peak_bytes`), each an upper bound. [`Footprint::check`] refuses a job whose
//! peak exceeds `max_memory_bytes`, or whose analysis would do more work than depositing
//! `max_particles` spheres, naming the field that drives the excess.
//!
//! The bed's height is bounded before it exists: a count job of `n` spheres of mean volume
//! `v` over the area `A` is at most `n v / (phi_min A) + 3 d_max` high, with `phi_min`
//! [`PHI_MIN_ADHESIVE`] or [`PHI_MIN`]; a layer-height job stops near its height,
//! `1.1 z + 2 d_max` bounds its top, and it places at most [`HEIGHT_JOB_SPHERES`] times its
//! estimated count.
//!
//! Each structure follows the choice the run makes (dense or sparse by cells per sphere; the
//! segment cubes only under the mean surface, which a sparse bed keeps near 0), and the
//! default bins and cubes the packing's likely largest sphere ([`SMALL_DRAWS_CHANCE`]). A
//! refusal says when the field that drives it took its default, and what to set.
//! [`Footprint::disk_bytes`] bounds the results directory (`export::size`).
//!
//! A spread job (docs/model.md 8) drops about `JobSpec::spread_layer_drops` a layer, and its
//! engine keeps a record of every drop, struck off or melted: its spheres are the layers'
//! estimated drops (`JobSpec::planned_total`) times [`HEIGHT_JOB_SPHERES`], at most its
//! `particles`. Its final bed is no higher than `g1 + (k - 1) t + d_max`: without melting the
//! blade of the last layer stands there (a centre strike leaves half a sphere above it), and
//! with melting the last gap `h_k = t + (1 - phi/rho_s) h_{k-1} <= t + h_{k-1}` is no deeper.
//!
//! Files, one idea each: `bed` (the bed's count and height, bounded before it exists),
//! `parts` (every structure of the two processes, sized from the engine's, the analysis's
//! and the figures' estimates), `footprint` (the estimate and its peaks), `check` (the
//! refusal against [`Limits`], naming its field), `wording` (numbers for the sentences).
//! [`Limits`] itself is a plain value one floor down (`crate::limits`), because the job
//! specification checks its counts against it too; it is re-exported here.

mod bed;
mod check;
mod footprint;
mod parts;
#[cfg(test)]
mod tests;
mod wording;

pub use crate::limits::Limits;
pub use bed::{HEIGHT_JOB_SPHERES, PHI_MIN, PHI_MIN_ADHESIVE, SMALL_DRAWS_CHANCE};
pub use footprint::{BASELINE_BYTES, CROSSINGS_PER_SPHERE, Footprint, least_peak_bytes};
pub use parts::{Part, Phase};
