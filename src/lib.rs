//! powderbed: the packing of a freshly poured powder layer, by exact sequential deposition
//! of polydisperse spheres (Kovalev and Kovaleva, J. Appl. Mech. Tech. Phys. 2014; the
//! model, with every choice made, is `docs/model.md`).
//!
//! A job names the size distribution, the box and whether van der Waals adhesion acts;
//! spheres are dropped one at a time and each slides, in closed form, over the spheres it
//! meets until it rests on three of them or on the floor, or sticks. The result is every
//! sphere's centre and radius and the bed's porosity.
//!
//! Data flows one way: [`jobspec`] (wire format and validation) -> [`engine`] (deposition)
//! -> [`packing`] -> [`analysis`] -> [`export`]. [`job`] strings them together for the
//! command line ([`cli`]) and the HTTP service (`server`, behind the default `server`
//! feature; `--no-default-features` builds the engine alone, with no async, HTTP or database
//! dependency).
//!
//! A tour:
//! - [`math`]: scalar and vector types, the named tolerances, deterministic `libm` functions;
//! - [`rng`]: the job's portable random generator (PCG-64) and its draw order;
//! - [`psd`]: particle size distributions, sampled by number with one uniform draw;
//! - [`jobspec`]: the job's JSON, validated into a [`jobspec::JobSpec`] (every problem at once);
//! - [`adhesion`]: the van der Waals force law and Bond numbers;
//! - [`engine`]: the deposition itself, its neighbour grid and its invariant checker;
//! - [`packing`]: the finished bed;
//! - [`analysis`]: porosity (bulk, apparent, profiles, the paper's cube segments), surface,
//!   coordination;
//! - [`export`]: CSV, JSON and viewer-format writers (VTK, LAMMPS dump, extended XYZ),
//!   streamed, atomic result directories and their reader;
//! - [`figures`]: the paper's figures (size distribution, 3D view, section, profiles, surface,
//!   segments) as layouts that tests inspect, drawn to SVG and PNG;
//! - [`budget`]: a job's peak memory and work, estimated from the job alone, against the
//!   deployment's limits;
//! - [`machine`]: the memory the machine offers;
//! - [`digest`]: FNV-1a, the stable hash of ETags, asset versions and packing digests;
//! - [`job`]: one job from specification to results;
//! - [`preview`]: a job's problems, size curves and estimated cost before it is submitted
//!   (what the web page's form shows as the user types).

pub mod adhesion;
pub mod analysis;
pub mod budget;
pub mod cli;
pub mod digest;
pub mod engine;
pub mod export;
pub mod figures;
pub mod job;
pub mod jobspec;
pub mod machine;
pub mod math;
pub mod packing;
pub mod preview;
pub mod psd;
pub mod rng;
#[cfg(feature = "server")]
pub mod server;
pub mod study;

pub use engine::{EngineError, Observer, Progress, deposit, validate_packing};
pub use job::{JobOutput, run_job};
pub use jobspec::{Drop, JobSpec, Limits, SpecError};
pub use packing::{Boundary, Packing, RestKind, Sphere};
