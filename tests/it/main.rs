//! Black-box tests of the engine, the analysis and the command line, through the public
//! API. One binary; its modules:
//! - `support`: building jobs from JSON and running them;
//! - `validation`: the reference figures of docs/model.md 6 (packing fraction, coordination,
//!   rest kinds, ballistic deposition) with the invariant checker on every bed;
//! - `degenerate`: hand-built drops for the event solvers' degenerate cases;
//! - `determinism`: same seed, same bytes; other seed, other packing;
//! - `digest`: seven small beds pinned bit for bit by a hash of their packings;
//! - `fuzz`: thousands of random and mutated jobs through admission and a capped run;
//! - `memory`: memory that follows the spheres (a 10 cm bed), and `OutOfMemory`;
//! - `observer`: progress reports and cooperative cancellation;
//! - `threads`: one job on many threads, bit-identical to one thread (packings, statistics,
//!   progress, cancellation) over many seeds, boundaries, distributions and adhesion;
//! - `robustness`: the rarer paths (strong adhesion, walls, broad distributions);
//! - `formats`: VTK, LAMMPS dump and extended XYZ read back by independent readers;
//! - `figures`: every figure as SVG and PNG, the section's geometry, `figures`/`export` of a
//!   run directory;
//! - `figures_spread`: the `layers` figure, the section's blades, the struck layer's surface,
//!   `powderbed figures` of spread and poured run directories;
//! - `cli`: `powderbed run` end to end, and its exit status 2 on bad input;
//! - `study`: `powderbed study` end to end (a study equals its jobs; fits; bad studies);
//! - `budget`: jobs over the memory budget exit 2 naming their field; the estimate against
//!   the measured peak of real runs.

mod budget;
mod cli;
mod degenerate;
mod determinism;
mod digest;
mod figures;
mod figures_spread;
mod formats;
mod fuzz;
mod memory;
mod observer;
mod robustness;
mod study;
mod support;
mod threads;
mod validation;
