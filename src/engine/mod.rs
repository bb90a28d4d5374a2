//! The deposition engine (docs/model.md 2-4): drops spheres one at a time and moves each, in
//! closed form, event to event, until it rests or sticks.
//!
//! This file is the engine's table of contents and its vocabulary: the public types that
//! every layer may name ([`EngineError`], [`Progress`], [`Observer`], [`RunStats`],
//! [`PROGRESS_EVERY`]). The files, by layer: a file imports only from lower layers (and
//! this vocabulary); one idea a file, split by operation as parry splits its BVH.
//!
//! | layer | file | what it holds | what it gives the layers above |
//! |---|---|---|---|
//! | 0 | `cell_hash` | the hasher of the sparse structures' cell keys | `CellHash` |
//! | 1 | `contact` | contacts and the choice of motion (docs/model.md 3.1) | `Contact`, `Obstacle`, `choose_motion` |
//! | 1 | `path` | arcs, free fall and their event functions (docs/model.md 3.2) | `Arc`, `Trig`, `fall_hit_height` |
//! | 1 | `query_record` | a speculative descent's grid queries, as it records them | `Query`, `QueryBox`, `Region`, `Sweep` |
//! | 1 | `surface` | the running mean surface height (the layer-height stop) | `SurfaceTracker` |
//! | 1 | `drops` | the drops in order, drawn and placed | `DropSource`, `Drawn`, `Placing` |
//! | 2 | `grid/` | the neighbour grid: `columns` (dense or sparse), `layout`, `queries`, `visits` | `HGrid`, `Entry`, `ColumnId`, `VisitRanges` |
//! | 3 | `descent` | one sphere's descent, event to event: the choice of the next motion | `World`, `Rules`, `Settled` |
//! | 3 | `fall`, `arc_events` | the two kinds of path segment, as methods of `World` | (methods the loop calls) |
//! | 3 | `footprint` | the peak memory of these structures, estimated from the job alone | [`footprint`], [`EngineFootprint`] |
//! | 3 | `validate` | the invariant checker, run by every test deposition and every debug build's | [`validate_packing`], [`validate_spread_packing`] |
//! | 4 | `bed` | the state beside the grid (records, surface, counts) and the coordination query | `Bed`, `Records`, `touching` |
//! | 5 | `parallel/` | one job on many threads: `schedule`, `speculation`, `conflicts` | `parallel::deposit` |
//! | 6 | `deposition` | the entry points: the serial loop, or `parallel`; a pour | [`deposit`], [`deposit_with_stats`], [`deposit_on`], `pour` |
//! | 7 | `spread` | spread layers (docs/model.md 8): pours, strike-offs, releases, melting | [`spread_on`], [`SpreadRun`], [`LayerRaw`] |
//! | tests | `rk4_check` | the closed-form paths against RK4 integration of the paper's equations | |
//!
//! `parallel` computes descents speculatively against the bed as it stands, commits them in
//! drop order and computes again the few whose region a newer sphere entered. Fallible
//! allocation is the crate's leaf (`crate::memory`: `reserve*`, `map_bytes`), whose
//! [`OutOfMemory`] this file's [`EngineError`] carries. One knot is left: `descent`'s loop
//! calls the methods that `fall` and `arc_events` add to `World` (one type's operations in
//! three files, not an import).

mod arc_events;
mod bed;
mod cell_hash;
mod contact;
mod deposition;
mod descent;
mod drops;
mod fall;
mod footprint;
mod grid;
mod parallel;
mod path;
mod query_record;
#[cfg(test)]
mod rk4_check;
mod spread;
mod surface;
mod validate;

pub use deposition::{deposit, deposit_on, deposit_with_stats};
pub use footprint::{EngineFootprint, footprint};
pub use spread::{LayerRaw, SpreadRun, spread_on};
pub use validate::{validate_packing, validate_spread_packing};

#[cfg(test)]
use crate::math::Real;
use crate::memory::OutOfMemory;

/// A progress report, sent at least every 1,000 spheres and once at the end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Spheres placed so far.
    pub placed: u64,
    /// The job's total, `JobSpec::planned_total`: the same in every report of a run. Exact
    /// when it names a count (or gives drops); an estimate from the layer height otherwise
    /// (`total_is_estimate`), which the spheres placed may pass.
    pub total: u64,
    /// Whether `total` is an estimate (from the layer height) rather than a count.
    pub total_is_estimate: bool,
    /// Current mean surface height, micrometres (docs/model.md 5).
    pub mean_height_um: f64,
}

/// Receives progress and answers whether to stop. Checked at least every 1,000 spheres.
pub trait Observer {
    /// Called with each progress report (by default, ignored).
    fn on_progress(&mut self, _progress: &Progress) {}
    /// Whether the run should stop; checked at least every [`PROGRESS_EVERY`] spheres (by default, never).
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
    /// The observer asked to stop.
    #[error("cancelled after {placed} spheres")]
    Cancelled {
        /// Spheres placed before the stop.
        placed: u64,
    },
    /// One of the engine's large structures could not be allocated: `what` ("the neighbour
    /// grid", "the sphere list", "the surface height map") would have needed about `bytes`
    /// (`u64::MAX`: more than can be counted).
    #[error("{} needs {}", .0.what, crate::memory::amount(.0.bytes))]
    OutOfMemory(#[from] OutOfMemory),
}

/// Statistics of a deposition that are not part of the packing.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunStats {
    /// Path segments over all spheres.
    pub events: u64,
    /// Descents that ended without a valid motion (should be 0; see `descent`).
    pub anomalies: u64,
    /// Tie-break draws over all spheres (dead-on-top landings and balances on top of two
    /// supports, docs/model.md 2 and 3.2).
    pub tie_breaks: u64,
    /// Heap bytes of the engine's structures at the end (spheres, grid, surface columns).
    pub heap_bytes: usize,
    /// Speculative descents computed again because a sphere placed after their snapshot
    /// entered the region they read (`parallel`; 0 on one thread). The only figure that
    /// depends on the number of threads: not part of the result.
    pub recomputed: u64,
}

/// How often (in spheres) progress is reported and cancellation checked.
pub const PROGRESS_EVERY: u64 = 1000;

/// A small deterministic generator of the engine's tests' points, uniform in `[0, 1)`.
#[cfg(test)]
fn lcg(state: &mut u64) -> Real {
    *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*state >> 11) as Real / (1u64 << 53) as Real
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::memory::reserve_exact;

    #[test]
    fn an_impossible_request_is_an_error_not_an_abort() {
        // More bytes than the address space: `try_reserve` refuses (capacity overflow).
        let mut v: Vec<u64> = Vec::new();
        let e = EngineError::from(
            reserve_exact(&mut v, usize::MAX / 16, "the neighbour grid").unwrap_err(),
        );
        assert_eq!(
            e,
            EngineError::OutOfMemory(OutOfMemory {
                what: "the neighbour grid",
                bytes: (usize::MAX / 16) as u64 * std::mem::size_of::<u64>() as u64
            })
        );
        assert_eq!(e.to_string(), "the neighbour grid needs more than 1 EB");
        assert!(v.capacity() == 0);
    }
}
