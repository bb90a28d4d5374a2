//! The deposition loop: sets up the bed for a job, then runs its drops one after another
//! ([`deposit_on`] with one thread) or on many threads (`parallel`), and hands back the
//! packing and the run's statistics.

use super::bed::{Bed, Records, touching};
use super::descent::Rules;
use super::drops::{DropSource, Placing};
use super::grid::HGrid;
use super::surface::SurfaceTracker;
#[cfg(any(debug_assertions, test))]
use super::validate::validate_packing;
use super::{EngineError, Observer, RunStats, parallel};
use crate::jobspec::{Drop, JobSpec};
use crate::packing::Boundary;
use crate::packing::{Packing, Sphere};
use crate::rng::TieBreakRng;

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
    deposit_on(spec, seed, drops, 1, observer)
}

/// [`deposit_with_stats`] on `threads` threads (`parallel`): descents computed
/// speculatively side by side, committed in drop order. The packing, the statistics, the
/// progress reports and the point of cancellation are those of one thread, bit for bit;
/// `threads <= 1` runs the serial loop.
pub fn deposit_on(
    spec: &JobSpec,
    seed: u64,
    drops: Option<&[Drop]>,
    threads: usize,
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
    let rules = Rules::of(spec, seed);
    let placing = Placing { spec, periodic };
    let mut source = DropSource::new(drops, seed, placing);
    // The memory of the grid and the surface follows the spheres the job will place.
    let expected = drops.map_or(estimate, |ds| ds.len() as u64);
    let mut grid = HGrid::new(lx, ly, d_min, d_max, periodic, expected);
    let room = limit.min(estimate.saturating_mul(2)).min(1 << 26) as usize;
    let mut bed = Bed {
        records: Records::with_room(room)?,
        surface: SurfaceTracker::new(lx, ly, d_max, expected)?,
        stats: RunStats::default(),
        placed: 0,
        limit,
        progress_total,
        total_is_estimate,
        stop_height: if drops.is_none() { spec.layer_height_um } else { None },
        stop_covered: false,
    };
    grid = pour(&rules, &mut source, &mut bed, grid, threads, observer)?;
    bed.report(observer);
    let Bed { records: Records { mut spheres, contacts }, surface, mut stats, .. } = bed;
    stats.heap_bytes = spheres.capacity() * std::mem::size_of::<Sphere>()
        + contacts.capacity() * std::mem::size_of::<u16>()
        + grid.heap_bytes()
        + surface.heap_bytes();
    for (s, &n) in spheres.iter_mut().zip(&contacts) {
        s.contacts = n;
    }
    // Freed before the checker builds its own grid, so that a debug build peaks no higher.
    drop(contacts);
    drop(grid);
    drop(surface);
    let packing = Packing::new(lx, ly, spec.boundary, spheres);
    // Debug builds and the crate's own unit tests (which the test command builds with the
    // release profile) check every deposition.
    #[cfg(any(debug_assertions, test))]
    if let Err(e) = validate_packing(&packing, spec.adhesion.as_ref()) {
        // A broken invariant is an engine bug, never the input's fault.
        panic!("engine bug, invariants broken (seed {seed}):\n{}", e.join("\n"));
    }
    Ok((packing, stats))
}

/// Drops spheres onto `grid` until `bed` says stop (its limit, its layer height or its
/// cover), on `threads` threads (`parallel`) or on this one; returns the grid. A spread
/// layer's pour (`spread`) is one of these.
pub(super) fn pour(
    rules: &Rules,
    source: &mut DropSource,
    bed: &mut Bed,
    mut grid: HGrid,
    threads: usize,
    observer: &mut dyn Observer,
) -> Result<HGrid, EngineError> {
    if threads > 1 {
        return parallel::deposit(rules, source, bed, grid, threads, observer);
    }
    while bed.placed < bed.limit {
        if !bed.before_drop(observer)? {
            break;
        }
        let (r, x0, y0) = source.next(bed.placed);
        let mut ties = TieBreakRng::new(rules.seed, bed.placed);
        let settled = rules.world(&grid, None).descend(r, x0, y0, &mut ties);
        let touching = touching(&grid, settled.center, r, rules.periods());
        bed.records.record(r, &settled, &touching)?;
        let at = grid.column_of(&settled.center, r);
        bed.place(&mut grid, at, r, &settled, ties.draws())?;
    }
    Ok(grid)
}
