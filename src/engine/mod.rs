//! The deposition engine (MODEL.md 2-4): drops spheres one at a time and moves each, in
//! closed form, event to event, until it rests or sticks.
//! (WIP: the public interface below is fixed; the kernels are being written.)

use crate::packing::Packing;
use crate::spec::JobSpec;

/// One explicit drop (MODEL.md 2): diameter and drop point, micrometres.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Drop {
    pub diameter_um: f64,
    pub x_um: f64,
    pub y_um: f64,
}

/// A progress report, sent at least every 1,000 spheres and once at the end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Spheres placed so far.
    pub placed: u64,
    /// Spheres the job will drop: exact when it names a count (or gives drops), an estimate
    /// from the layer height otherwise (`total_is_estimate`).
    pub total: u64,
    pub total_is_estimate: bool,
    /// Current mean surface height, micrometres (MODEL.md 5).
    pub mean_height_um: f64,
}

/// Receives progress and answers whether to stop. Checked at least every 1,000 spheres.
pub trait Observer {
    fn on_progress(&mut self, _progress: &Progress) {}
    fn is_cancelled(&self) -> bool {
        false
    }
}

/// An observer that ignores progress and never cancels.
pub struct NoObserver;
impl Observer for NoObserver {}

/// Why a deposition did not finish.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EngineError {
    #[error("cancelled after {placed} spheres")]
    Cancelled { placed: u64 },
}

/// Runs the job: drops spheres (sampled with `seed`, or the explicit `drops` in order) until
/// the job's count or layer height is reached. Deterministic: the same spec, seed and drops
/// give a bit-identical packing on any machine.
pub fn deposit(
    spec: &JobSpec,
    seed: u64,
    drops: Option<&[Drop]>,
    observer: &mut dyn Observer,
) -> Result<Packing, EngineError> {
    let _ = (seed, drops, observer);
    Ok(Packing { lx: spec.lx_um, ly: spec.ly_um, boundary: spec.boundary, spheres: Vec::new() })
}
