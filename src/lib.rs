//! powderbed: exact sequential deposition of polydisperse spheres (WIP skeleton).
pub mod adhesion;
pub mod analysis;
pub mod cli;
pub mod engine;
pub mod export;
pub mod math;
pub mod packing;
pub mod psd;
pub mod rng;
#[cfg(feature = "server")]
pub mod server;
pub mod spec;
