//! powderbed: exact sequential deposition of polydisperse spheres (WIP skeleton).
pub mod math;
pub mod packing;
pub mod psd;
pub mod rng;
pub mod spec;
pub mod adhesion;
pub mod engine;
pub mod analysis;
pub mod export;
pub mod job;
pub mod cli;
#[cfg(feature = "server")]
pub mod server;
