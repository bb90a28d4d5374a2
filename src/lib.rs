//! powderbed: the packing of a freshly poured powder layer, by exact sequential deposition
//! of polydisperse spheres (Kovalev and Kovaleva, J. Appl. Mech. Tech. Phys. 2014; the
//! model, with every choice made, is `docs/model.md`).
//!
//! A job names the size distribution, the box and whether van der Waals adhesion acts;
//! spheres are dropped one at a time and each slides, in closed form, over the spheres it
//! meets until it rests on three of them or on the floor, or sticks. The result is every
//! sphere's centre and radius and the bed's porosity.
//!
//! # The library
//!
//! Read a job, admit it, run it, read its results:
//!
//! ```no_run
//! use powderbed::{Limits, NoObserver, admit_job, run_job};
//!
//! let json = br#"{"psd":{"kind":"monodisperse","diameter_um":10},
//!                 "box":{"x_um":200,"y_um":200},"particles":1000}"#;
//! let spec = admit_job(json, &Limits::for_this_machine())?;
//! let out = run_job(&spec, 42, None, &mut NoObserver)?;
//! println!("{} spheres, bulk porosity {:?}", out.packing.spheres.len(), out.summary.porosity_bulk);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The curated surface, re-exported here: the job ([`JobSpec`], [`Drop`], [`Limits`],
//! [`SpecError`], [`admit_job`]), the engine ([`deposit`], [`Observer`], [`Progress`],
//! [`NoObserver`], [`EngineError`], [`validate_packing`]), one job to its results
//! ([`run_job`], [`JobOutput`], [`JobError`], [`OutOfMemory`]), and the results ([`Packing`],
//! [`Sphere`], [`Boundary`], [`RestKind`], [`Analysis`], [`Summary`], [`packing_digest`]).
//!
//! The modules below stay `pub` for what they hold beyond it, which the integration tests
//! (`tests/it`, `tests/server`) and `examples/` use from outside: [`jobspec`], [`engine`],
//! [`packing`], [`psd`], [`math`], [`analysis`], [`export`], [`figures`], [`budget`], [`job`];
//! `cli` for the binary and `server` (feature `server`) for the binary and its tests.
//! `adhesion`, `digest`, `limits`, `memory`, `preview` (the service's, feature `server`) and
//! `rng` are private: the crate's own floors.
//!
//! # Floors
//!
//! Data flows one way, and so do the imports: a module uses only modules on the floors
//! below it (or earlier on its own floor). `layers.rs` checks it in every test run.
//!
//! | floor | modules | what they hold |
//! |---|---|---|
//! | leaf | `math`, `rng`, `digest`, `memory` | scalars, vectors, tolerances and `libm`; the job's PCG-64 and its draw order; FNV-1a; fallible allocation, [`OutOfMemory`], byte sizes, the machine's memory |
//! | model | [`packing`], [`psd`], `limits`, [`jobspec`], `adhesion` | the finished bed; size distributions; the deployment's [`Limits`]; the job's JSON, validated into a [`JobSpec`]; the van der Waals force law |
//! | engine | [`engine`] | the deposition, its neighbour grid, its invariant checker, spread layers |
//! | analysis | [`analysis`] | porosity (bulk, apparent, profiles, cube segments), surface, coordination, layers |
//! | export | [`export`] | CSV, JSON, VTK, LAMMPS dump, extended XYZ, streamed; atomic run directories and their reader |
//! | figures | [`figures`] | the paper's figures as layouts that tests inspect, drawn to SVG and PNG (feature `figures`) |
//! | budget | [`budget`] | a job's peak memory and work, estimated from the job alone, against its [`Limits`] |
//! | job | [`job`] | one job from specification to results, for the command line and the service alike |
//! | preview | `preview` | a job's problems, size curves and cost before it is submitted (the web form's) |
//! | cli | `cli` | the command line's subcommands (feature `cli`) |
//! | server | `server` | the HTTP service (feature `server`) |
//!
//! # Features
//!
//! - `figures` (default): drawing, with plotters, resvg and png. Without it [`figures`] holds
//!   only its memory estimate (`figures::peak_bytes`), which the budget needs in any build.
//! - `cli` (default; needs `figures`, since `powderbed figures` and `run --figures` draw):
//!   the command line, with clap and indicatif. The `powderbed` binary and the `it` test
//!   binary require it.
//! - `server` (default; needs `cli` and `figures`): the service, with no async, HTTP or
//!   database dependency without it. It parses its flags with clap and renders figures and
//!   exports by running the binary's `figures` and `export` commands in a child process.
//!
//! `cargo build --release --no-default-features --lib` builds the engine, the analysis and
//! the exports alone, without clap, indicatif, plotters or resvg.
//!
//! # Lints
//!
//! `Cargo.toml`'s `[lints]`: `unsafe_code` is denied (not forbidden): a kernel that needs it
//! (a prefetch intrinsic in the engine's inner loop, say) takes a targeted
//! `#[allow(unsafe_code)]` on the smallest item, with a `// SAFETY:` comment saying why it
//! holds. `missing_docs` warns on the public surface, the service's module included.

#[cfg(test)]
mod layers;

mod adhesion;
pub mod analysis;
pub mod budget;
#[cfg(feature = "cli")]
#[doc(hidden)]
pub mod cli;
mod digest;
pub mod engine;
pub mod export;
pub mod figures;
pub mod job;
pub mod jobspec;
mod limits;
pub mod math;
mod memory;
pub mod packing;
#[cfg(feature = "server")]
mod preview;
pub mod psd;
mod rng;
#[cfg(feature = "server")]
pub mod server;
pub mod study;

pub use analysis::Analysis;
pub use engine::{EngineError, NoObserver, Observer, Progress, deposit, validate_packing};
pub use export::Summary;
pub use job::{JobError, JobOutput, admit_job, run_job};
pub use jobspec::{Drop, JobSpec, SpecError};
pub use limits::Limits;
pub use memory::OutOfMemory;
pub use packing::{Boundary, Packing, RestKind, Sphere, packing_digest};
