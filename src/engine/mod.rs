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
//! - `parallel`: the scheduler of one job on many threads: descents computed speculatively
//!   against the bed as it stands, committed in drop order, the few whose region a newer
//!   sphere entered computed again;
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
mod parallel;
mod path;
#[cfg(test)]
mod rk4_check;
mod spread;
mod surface;
mod validate;

pub use footprint::{EngineFootprint, footprint};
pub use spread::{LayerRaw, SpreadRun, spread_on};
pub use validate::{validate_packing, validate_spread_packing};

use crate::adhesion::BondModel;
use crate::math::{COORDINATION_GAP_REL, Real, Vec3, min_image};
use crate::packing::Boundary;
use crate::packing::{Packing, Sphere};
use crate::rng::{DropRng, TieBreakRng};
use crate::spec::{Drop, JobSpec};
use descent::{Settled, Sweep, World};
use grid::{ColumnId, HGrid};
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
    /// Speculative descents computed again because a sphere placed after their snapshot
    /// entered the region they read (`parallel`; 0 on one thread). The only figure that
    /// depends on the number of threads: not part of the result.
    pub recomputed: u64,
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
    let rules = Rules {
        lx,
        ly,
        boundary: spec.boundary,
        adhesion: spec.adhesion.map(|a| (BondModel::new(&a), a.bond_threshold)),
        seed,
    };
    let placing = Placing { spec, periodic };
    let mut source = DropSource::new(drops, seed, placing);
    // The memory of the grid and the surface follows the spheres the job will place.
    let expected = drops.map_or(estimate, |ds| ds.len() as u64);
    let mut grid = HGrid::new(lx, ly, d_min, d_max, periodic, expected);
    let room = limit.min(estimate.saturating_mul(2)).min(1 << 26) as usize;
    let mut records = Records::default();
    memory::reserve_exact(&mut records.spheres, room, SPHERES)?;
    memory::reserve_exact(&mut records.contacts, room, SPHERES)?;
    let mut bed = Bed {
        records,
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
/// cover), on `threads` threads (`parallel`) or on this one; returns the grid.
fn pour(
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

/// The job's rules, as every descent reads them; shared by the threads of `parallel`.
#[derive(Clone, Copy, Debug)]
struct Rules {
    lx: Real,
    ly: Real,
    boundary: Boundary,
    /// Adhesion model and sticking threshold; `None` without adhesion.
    adhesion: Option<(BondModel, Real)>,
    /// The job's seed (the tie-break draws of drop `i` are keyed by `(seed, i)`).
    seed: u64,
}

impl Rules {
    /// The bed as `grid` holds it, for one descent; `sweep` records its queries.
    #[inline]
    fn world<'a>(&self, grid: &'a HGrid, sweep: Option<&'a Sweep>) -> World<'a> {
        let (lx, ly, boundary, adhesion) = (self.lx, self.ly, self.boundary, self.adhesion);
        World { grid, lx, ly, boundary, adhesion, sweep }
    }

    /// The periods along x and y (infinite between walls).
    fn periods(&self) -> (Real, Real) {
        match self.boundary {
            Boundary::Periodic => (self.lx, self.ly),
            Boundary::Walls => (Real::INFINITY, Real::INFINITY),
        }
    }
}

/// The drops in order: the explicit list, or three draws each from the drop generator.
struct DropSource<'a> {
    drops: Option<&'a [Drop]>,
    rng: DropRng,
    placing: Placing<'a>,
    /// Drops drawn ahead and not yet taken, with their indices, in order: a pour on many
    /// threads draws a batch ahead and may stop within it (a spread layer's cover), and the
    /// next pour takes up the same drops (docs/model.md 7.2: one drop sequence a job).
    ahead: std::collections::VecDeque<(u64, Drawn)>,
}

/// A drop as drawn, in order: the explicit drop, or its three uniform draws (diameter,
/// `x0`, `y0`) before [`Placing::place`] reads them off the job (a pure function, so that
/// the threads of `parallel` can do it).
#[derive(Clone, Copy, Debug)]
enum Drawn {
    Given(Drop),
    Uniform([Real; 3]),
}

/// What turns a drawn drop into its radius and position.
#[derive(Clone, Copy, Debug)]
struct Placing<'a> {
    spec: &'a JobSpec,
    periodic: bool,
}

impl Placing<'_> {
    /// `(radius, x0, y0)` of the drawn drop `d`.
    #[inline]
    fn place(&self, d: Drawn) -> (Real, Real, Real) {
        let (d, x0, y0) = match d {
            Drawn::Given(d) => (d.diameter_um, d.x_um, d.y_um),
            Drawn::Uniform([ud, ux, uy]) => {
                let (lx, ly) = (self.spec.lx_um, self.spec.ly_um);
                let d = self.spec.psd.sample(ud);
                if self.periodic {
                    (d, ux * lx, uy * ly)
                } else {
                    let r = d / 2.0;
                    (d, r + ux * (lx - d), r + uy * (ly - d))
                }
            }
        };
        (d / 2.0, x0, y0)
    }
}

impl<'a> DropSource<'a> {
    fn new(drops: Option<&'a [Drop]>, seed: u64, placing: Placing<'a>) -> Self {
        Self { drops, rng: DropRng::new(seed), placing, ahead: Default::default() }
    }

    /// Draws drop `index` (the drops must be drawn in order).
    #[inline]
    fn draw(&mut self, index: u64) -> Drawn {
        if let Some(&(first, _)) = self.ahead.front()
            && let Some(&(i, d)) = index.checked_sub(first).and_then(|k| self.ahead.get(k as usize))
        {
            debug_assert_eq!(i, index);
            return d;
        }
        let d = match self.drops {
            Some(ds) => Drawn::Given(ds[index as usize]),
            None => Drawn::Uniform([self.rng.uniform(), self.rng.uniform(), self.rng.uniform()]),
        };
        self.ahead.push_back((index, d));
        d
    }

    /// Forgets the drops drawn ahead before `index`: they have been placed.
    #[inline]
    fn placed_before(&mut self, index: u64) {
        while self.ahead.front().is_some_and(|&(i, _)| i < index) {
            self.ahead.pop_front();
        }
    }

    /// Drop `index` (the drops must be taken in order) as `(radius, x0, y0)`.
    #[inline]
    fn next(&mut self, index: u64) -> (Real, Real, Real) {
        self.placed_before(index);
        let d = self.draw(index);
        self.placing.place(d)
    }
}

/// A small deterministic generator of the engine's tests' points, uniform in `[0, 1)`.
#[cfg(test)]
fn lcg(state: &mut u64) -> Real {
    *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*state >> 11) as Real / (1u64 << 53) as Real
}

/// The spheres already touching a sphere of radius `r` at `c` (its coordination, counted
/// when it is placed: every pair once, at its later sphere).
type Touching = smallvec::SmallVec<[u32; 16]>;

/// The spheres of `grid` within the coordination gap of a sphere of radius `r` at `c`.
#[inline]
fn touching(grid: &HGrid, c: Vec3, r: Real, (px, py): (Real, Real)) -> Touching {
    let mut touching = Touching::new();
    grid.for_each_near_box(c, c, coordination_reach(r), |e, plain| {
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
    touching
}

/// The reach of the coordination query of a sphere of radius `r`.
#[inline]
fn coordination_reach(r: Real) -> Real {
    r * (1.0 + 2.0 * COORDINATION_GAP_REL)
}

/// The spheres placed, in drop order, and their contact counts: what a commit records
/// beyond the bed the descents read (on many threads, a worker records a batch while the
/// next one descends, `parallel`).
#[derive(Debug, Default)]
struct Records {
    /// The spheres placed; their `contacts` are filled in at the end.
    spheres: Vec<Sphere>,
    /// The contact count of each sphere, kept apart from the records while the bed grows: a
    /// commit bumps the counts of the spheres it touches, which were placed at random times
    /// (2 bytes each in a compact array instead of a 48-byte record each, which would
    /// mostly miss the cache).
    contacts: Vec<u16>,
}

impl Records {
    /// Records the next sphere (radius `r`) where its descent `settled` ended, touching
    /// `touching` (earlier spheres, whose counts go up by one).
    #[inline]
    fn record(&mut self, r: Real, settled: &Settled, touching: &[u32]) -> Result<(), EngineError> {
        for &j in touching {
            let n = &mut self.contacts[j as usize];
            *n = n.saturating_add(1);
        }
        memory::reserve(&mut self.spheres, 1, SPHERES)?;
        memory::reserve(&mut self.contacts, 1, SPHERES)?;
        self.contacts.push(touching.len().min(u16::MAX as usize) as u16);
        self.spheres.push(Sphere {
            center: settled.center,
            radius: r,
            rest: settled.rest,
            supports: settled.supports,
            contacts: 0,
        });
        Ok(())
    }
}

/// The deposition's state beside the grid: the records, the surface, the counts.
struct Bed {
    records: Records,
    surface: SurfaceTracker,
    stats: RunStats,
    /// Spheres placed so far (the index of the next drop).
    placed: u64,
    /// Drops at most.
    limit: u64,
    progress_total: u64,
    total_is_estimate: bool,
    /// The layer height that stops the job (`None`: a count or explicit drops do).
    stop_height: Option<Real>,
    /// A spread layer's pour stops when every surface column reaches the surface's cover
    /// target (docs/model.md 7.2).
    stop_covered: bool,
}

impl Bed {
    /// Before drop `placed`: `false` when the layer height is reached; every
    /// [`PROGRESS_EVERY`] spheres a progress report and the cancellation check.
    #[inline]
    fn before_drop(&self, observer: &mut dyn Observer) -> Result<bool, EngineError> {
        if let Some(h) = self.stop_height
            && self.surface.mean() >= h
        {
            return Ok(false);
        }
        if self.stop_covered && self.surface.covered() {
            return Ok(false);
        }
        if self.placed.is_multiple_of(PROGRESS_EVERY) && self.placed > 0 {
            self.report(observer);
            if observer.is_cancelled() {
                return Err(EngineError::Cancelled { placed: self.placed });
            }
        }
        Ok(true)
    }

    fn report(&self, observer: &mut dyn Observer) {
        observer.on_progress(&Progress {
            placed: self.placed,
            total: self.progress_total,
            total_is_estimate: self.total_is_estimate,
            mean_height_um: self.surface.mean(),
        });
    }

    /// Places the next sphere (radius `r`) where its descent `settled` ended, in the grid
    /// (column `at`, its [`HGrid::column_of`]) and the surface; `draws` is the descent's count of tie-break draws. Its record is
    /// [`Records::record`]'s.
    #[inline]
    fn place(
        &mut self,
        grid: &mut HGrid,
        at: ColumnId,
        r: Real,
        settled: &Settled,
        draws: u32,
    ) -> Result<(), EngineError> {
        self.stats.events += settled.events as u64;
        self.stats.anomalies += settled.anomaly as u64;
        self.stats.tie_breaks += draws as u64;
        let c = settled.center;
        grid.insert_at(at, self.placed as u32, c, r)?;
        self.surface.add(c.x, c.y, c.z, r)?;
        self.placed += 1;
        Ok(())
    }
}
