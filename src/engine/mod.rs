//! The deposition engine (docs/model.md 2-4): drops spheres one at a time and moves each, in
//! closed form, event to event, until it rests or sticks.
//!
//! - `grid`: the hierarchical neighbour grid, its levels' columns stored by `columns`
//!   densely or sparsely (memory that follows the spheres, not the box);
//! - `memory`: fallible allocation ([`EngineError::OutOfMemory`]);
//! - `contact`: contacts and the choice of motion (docs/model.md 3.1);
//! - `path`: arcs, free fall and their event functions (docs/model.md 3.2);
//! - `descent`: one sphere's descent, event to event: the choice of the next motion;
//!   `fall` and `arc_events` the two kinds of path segment;
//! - `surface`: the running mean surface height (the layer-height stop);
//! - `footprint`: the peak memory of these structures, estimated from the job alone;
//! - `validate`: the invariant checker; every test deposition and every deposition of a
//!   debug build (`debug_assertions`) runs it;
//! - `rk4_check` (tests only): the closed-form paths against RK4 integration of the paper's
//!   equations.

mod arc_events;
mod columns;
mod contact;
mod descent;
mod fall;
mod footprint;
mod grid;
mod memory;
mod path;
#[cfg(test)]
mod rk4_check;
mod surface;
mod validate;

pub use footprint::{EngineFootprint, footprint};
pub use validate::validate_packing;

use crate::adhesion::BondModel;
use crate::math::{COORDINATION_GAP_REL, Real, min_image};
use crate::packing::Boundary;
use crate::packing::{Packing, Sphere};
use crate::rng::{DropRng, TieBreakRng};
use crate::spec::{Drop, JobSpec};
use descent::World;
use grid::HGrid;
use surface::SurfaceTracker;

/// A progress report, sent at least every 1,000 spheres and once at the end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Spheres placed so far.
    pub placed: u64,
    /// The job's total, `JobSpec::planned_total`: the same in every report of a run. Exact
    /// when it names a count (or gives drops); an estimate from the layer height otherwise
    /// (`total_is_estimate`), which the spheres placed may pass.
    pub total: u64,
    pub total_is_estimate: bool,
    /// Current mean surface height, micrometres (docs/model.md 5).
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
    /// One of the engine's large structures could not be allocated: `what` ("the neighbour
    /// grid", "the sphere list", "the surface height map") would have needed about `bytes`
    /// (`u64::MAX`: more than can be counted).
    #[error("{what} needs {}", memory::amount(*bytes))]
    OutOfMemory { what: &'static str, bytes: u64 },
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
}

/// What the sphere list's allocations are reported as.
const SPHERES: &str = "the sphere list";

/// How often (in spheres) progress is reported and cancellation checked.
pub const PROGRESS_EVERY: u64 = 1000;

/// Layer-height jobs stop after this many times their estimated count at the latest, so a
/// bed that never reaches its height (say, every sphere sticking) still ends.
const HEIGHT_JOB_CAP_FACTOR: u64 = 10;

/// Runs the job: drops spheres (sampled with `seed`, or the explicit `drops` in order) until
/// the job's count or layer height is reached. Deterministic: the same spec, seed and drops
/// give a bit-identical packing on any machine.
pub fn deposit(
    spec: &JobSpec,
    seed: u64,
    drops: Option<&[Drop]>,
    observer: &mut dyn Observer,
) -> Result<Packing, EngineError> {
    deposit_with_stats(spec, seed, drops, observer).map(|(p, _)| p)
}

/// [`deposit`], also returning the run's statistics.
pub fn deposit_with_stats(
    spec: &JobSpec,
    seed: u64,
    drops: Option<&[Drop]>,
    observer: &mut dyn Observer,
) -> Result<(Packing, RunStats), EngineError> {
    let drops = drops.or(spec.drops.as_deref());
    let (lx, ly) = (spec.lx_um, spec.ly_um);
    let (mut d_min, mut d_max) = (spec.psd.d_min(), spec.psd.d_max());
    if let Some(ds) = drops {
        for d in ds {
            d_min = d_min.min(d.diameter_um);
            d_max = d_max.max(d.diameter_um);
        }
    }
    let periodic = spec.boundary == Boundary::Periodic;
    let estimate = spec.estimated_spheres().max(1);
    let limit = match (drops, spec.particles) {
        (Some(ds), _) => ds.len() as u64,
        (None, Some(n)) => n,
        (None, None) => estimate.saturating_mul(HEIGHT_JOB_CAP_FACTOR),
    };
    // The job's total, decided in one place: the same from submission to the end, even
    // when the spheres placed pass an estimate.
    let (progress_total, total_is_estimate) = spec.planned_total(drops);
    let adhesion = spec.adhesion.map(|a| (BondModel::new(&a), a.bond_threshold));
    let mut rng = DropRng::new(seed);
    // The memory of the grid and the surface follows the spheres the job will place.
    let expected = drops.map_or(estimate, |ds| ds.len() as u64);
    let mut grid = HGrid::new(lx, ly, d_min, d_max, periodic, expected);
    let mut surface = SurfaceTracker::new(lx, ly, d_max, expected)?;
    let mut spheres: Vec<Sphere> = Vec::new();
    memory::reserve_exact(
        &mut spheres,
        limit.min(estimate.saturating_mul(2)).min(1 << 26) as usize,
        SPHERES,
    )?;
    let mut stats = RunStats::default();
    let (px, py) = if periodic { (lx, ly) } else { (Real::INFINITY, Real::INFINITY) };
    let mut placed: u64 = 0;
    let report = |placed: u64, surface: &SurfaceTracker, observer: &mut dyn Observer| {
        observer.on_progress(&Progress {
            placed,
            total: progress_total,
            total_is_estimate,
            mean_height_um: surface.mean(),
        });
    };
    while placed < limit {
        if let Some(h) = spec.layer_height_um
            && drops.is_none()
            && surface.mean() >= h
        {
            break;
        }
        if placed.is_multiple_of(PROGRESS_EVERY) && placed > 0 {
            report(placed, &surface, observer);
            if observer.is_cancelled() {
                return Err(EngineError::Cancelled { placed });
            }
        }
        let (d, x0, y0) = match drops {
            Some(ds) => {
                let d = ds[placed as usize];
                (d.diameter_um, d.x_um, d.y_um)
            }
            None => {
                let d = spec.psd.sample(rng.uniform());
                let (ux, uy) = (rng.uniform(), rng.uniform());
                if periodic {
                    (d, ux * lx, uy * ly)
                } else {
                    let r = d / 2.0;
                    (d, r + ux * (lx - d), r + uy * (ly - d))
                }
            }
        };
        let r = d / 2.0;
        let mut ties = TieBreakRng::new(seed, placed);
        let settled = World { grid: &grid, lx, ly, boundary: spec.boundary, adhesion }
            .descend(r, x0, y0, &mut ties);
        stats.events += settled.events as u64;
        stats.anomalies += settled.anomaly as u64;
        stats.tie_breaks += ties.draws() as u64;
        let id = spheres.len() as u32;
        let c = settled.center;
        // Coordination: every pair is counted once, when its later sphere is placed.
        let mut touching: smallvec::SmallVec<[u32; 16]> = smallvec::SmallVec::new();
        grid.for_each_near_box(c, c, r * (1.0 + 2.0 * COORDINATION_GAP_REL), |e, plain| {
            let (dx, dy) = if plain {
                (e.x - c.x, e.y - c.y)
            } else {
                (min_image(e.x - c.x, px), min_image(e.y - c.y, py))
            };
            let dz = e.z - c.z;
            let gap = (dx * dx + dy * dy + dz * dz).sqrt() - (e.r + r);
            if gap < COORDINATION_GAP_REL * 2.0 * e.r.min(r) {
                touching.push(e.id);
            }
        });
        for &j in &touching {
            let s = &mut spheres[j as usize];
            s.contacts = s.contacts.saturating_add(1);
        }
        let contacts = touching.len().min(u16::MAX as usize) as u16;
        memory::reserve(&mut spheres, 1, SPHERES)?;
        spheres.push(Sphere {
            center: c,
            radius: r,
            rest: settled.rest,
            supports: settled.supports,
            contacts,
        });
        grid.insert(id, c, r)?;
        surface.add(c.x, c.y, c.z, r)?;
        placed += 1;
    }
    report(placed, &surface, observer);
    stats.heap_bytes = spheres.capacity() * std::mem::size_of::<Sphere>()
        + grid.heap_bytes()
        + surface.heap_bytes();
    // Freed before the checker builds its own grid, so that a debug build peaks no higher.
    drop(grid);
    drop(surface);
    let packing = Packing { lx, ly, boundary: spec.boundary, spheres };
    #[cfg(debug_assertions)]
    if let Err(e) = validate_packing(&packing, spec.adhesion.as_ref()) {
        // A broken invariant is an engine bug, never the input's fault.
        panic!("engine bug, invariants broken (seed {seed}):\n{}", e.join("\n"));
    }
    Ok((packing, stats))
}
