//! One job on many cores: the scheduler that runs the serial engine's descents side by side
//! and keeps its result bit for bit.
//!
//! A descent is a pure function of the bed as it stands and of its drop (contract v3 keys a
//! drop's tie-break draws by its index), so the job runs in *batches*:
//! 1. the bed frozen, the next `B` drops (drawn in order, as the serial loop draws them)
//!    are descended on `T` threads against it, each descent recording the [`Region`] its
//!    grid queries read (its coordination query included);
//! 2. one thread commits them in drop order, exactly as the serial loop does (layer-height
//!    stop, progress and cancellation before each drop). A speculative descent is kept only
//!    if no sphere committed after its snapshot (earlier in the same batch) lies in a column
//!    one of its queries visited; otherwise it is computed again against the bed as it now
//!    stands (a *conflict*).
//!
//! **Why the kept descents are exact.** A grid query visits, on each level, the columns
//! that overlap its box grown by its reach and by the level's largest radius `R_k`, and in
//! each column the entries within its heights, in column order. A newer sphere changes what
//! a query sees only if it is put into one of those columns or raises an `R_k` (or fills an
//! empty level). The first is tested laterally, on the newer sphere's level, against the
//! column ranges of the union of the descent's query boxes ([`HGrid::visit_ranges`]: a superset
//! of the columns the queries visited, wrapped on a periodic bed); the second makes every
//! later descent of the batch a conflict. Heights are not tested: every descent starts with a fall from
//! infinitely high, whose query reads a column down from its top.
//!
//! **Threads.** `T - 1` workers live for the whole run (`std::thread::scope`); the calling
//! thread draws the drops, descends its share and commits. The bed sits in a `RwLock`: the
//! descents read it together, the commit writes it alone. A batch starts by bumping an
//! epoch, which workers wait for by spinning briefly, then yielding, then parking; the
//! drops are claimed one at a time from an atomic counter, so a slow descent holds up no
//! thread. `B` adapts to the conflicts: about one or two a batch (see `schedule`).

use super::descent::{Region, Settled, Sweep};
use super::grid::{ColumnId, HGrid};
use super::{
    Bed, DropSource, EngineError, Observer, Rules, Touching, coordination_reach, touching,
};
use crate::math::{Real, Vec3, floor_i64, min_image};
use crate::packing::Boundary;
use crate::rng::TieBreakRng;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, RwLock};
use std::thread;

/// Drops per thread in the first batch, and the bounds of the adapted batch.
const FIRST_BATCH_PER_THREAD: usize = 16;
const MIN_BATCH_PER_THREAD: usize = 1;
const MAX_BATCH_PER_THREAD: usize = 256;

/// The epoch that tells the workers to leave.
const QUIT: u64 = u64::MAX;

/// One drop of a batch: its index (the tie-break key) and `(radius, x0, y0)`.
#[derive(Clone, Copy, Debug)]
struct DropAt {
    index: u64,
    r: Real,
    x0: Real,
    y0: Real,
}

/// A descent computed against the frozen bed, with what it read.
#[derive(Clone, Debug)]
struct Speculation {
    settled: Settled,
    draws: u32,
    touching: Touching,
    region: Region,
}

/// The bed the descents read and the batch's drops.
struct Frozen {
    grid: HGrid,
    drops: Vec<DropAt>,
}

/// What the threads share.
struct Shared {
    frozen: RwLock<Frozen>,
    /// Bumped to start a batch; [`QUIT`] to end the run.
    epoch: AtomicU64,
    /// The next drop of the batch to claim.
    next: AtomicUsize,
    /// Descents of the batch finished.
    done: AtomicUsize,
    results: Mutex<Vec<(usize, Speculation)>>,
    /// A worker panicked: the batch will never finish.
    failed: AtomicBool,
}

/// The coarse tiles of the bed that a sphere committed in the current batch lies in: a
/// filter before the exact test, so that checking a descent costs a few tile reads instead
/// of one column-range test per sphere committed before it in the batch. Tiles are about
/// two largest diameters wide (at most about one per sphere of the job, so a small job on a
/// huge bed does not pay for its area).
struct Stamps {
    n: [usize; 2],
    /// Tiles per micrometre along x and y.
    inv: [Real; 2],
    periodic: bool,
    /// The batch each tile last had a sphere committed in (0: never).
    stamp: Vec<u32>,
    batch: u32,
}

impl Stamps {
    fn new(lx: Real, ly: Real, d_max: Real, periodic: bool, spheres: u64) -> Self {
        let most = spheres.clamp(1 << 12, 1 << 22) as f64;
        let mut side = 2.0 * d_max;
        let count = |side: Real| (lx / side).floor().max(1.0) * (ly / side).floor().max(1.0);
        while count(side) > most {
            side *= 2.0;
        }
        let n = [(lx / side).floor().max(1.0) as usize, (ly / side).floor().max(1.0) as usize];
        Self {
            n,
            inv: [n[0] as Real / lx, n[1] as Real / ly],
            periodic,
            stamp: vec![0; n[0] * n[1]],
            batch: 0,
        }
    }

    fn next_batch(&mut self) {
        self.batch = self.batch.wrapping_add(1);
        if self.batch == 0 {
            self.stamp.fill(0);
            self.batch = 1;
        }
    }

    fn tile(&self, x: Real, axis: usize) -> usize {
        ((x * self.inv[axis]).floor().max(0.0) as usize).min(self.n[axis] - 1)
    }

    /// Records a sphere committed at `(x, y)` (wrapped) in this batch.
    fn mark(&mut self, x: Real, y: Real) {
        let i = self.tile(y, 1) * self.n[0] + self.tile(x, 0);
        self.stamp[i] = self.batch;
    }

    /// Whether a sphere committed in this batch may lie within `margin` of `region`: then
    /// the exact test decides.
    fn may_hit(&self, region: &Region, margin: [Real; 2]) -> bool {
        if !region.is_finite() {
            return true;
        }
        let range = |axis: usize| {
            let eps = 1e-6 / self.inv[axis];
            let n = self.n[axis] as i64;
            let a = floor_i64((region.lo[axis] - margin[axis] - eps) * self.inv[axis]);
            let b = floor_i64((region.hi[axis] + margin[axis] + eps) * self.inv[axis]);
            if a > b || (self.periodic && b - a + 1 >= n) {
                (0, n - 1)
            } else if self.periodic {
                (a, b)
            } else {
                (a.max(0), b.min(n - 1))
            }
        };
        let ((xa, xb), (ya, yb)) = (range(0), range(1));
        // Wrapped once at the start of each range, then stepped (no division per tile).
        let [nx, ny] = self.n;
        let x0 = xa.rem_euclid(nx as i64) as usize;
        let mut ty = ya.rem_euclid(ny as i64) as usize;
        for _ in ya..=yb {
            let row = &self.stamp[ty * nx..(ty + 1) * nx];
            let mut tx = x0;
            for _ in xa..=xb {
                if row[tx] == self.batch {
                    return true;
                }
                tx += 1;
                if tx == nx {
                    tx = 0;
                }
            }
            ty += 1;
            if ty == ny {
                ty = 0;
            }
        }
        false
    }
}

/// The descent of `d` against `grid` and its coordination there, recording what they read.
fn speculate(rules: &Rules, grid: &HGrid, d: DropAt) -> Speculation {
    let sweep = Sweep::default();
    let mut ties = TieBreakRng::new(rules.seed, d.index);
    let settled = rules.world(grid, Some(&sweep)).descend(d.r, d.x0, d.y0, &mut ties);
    let (px, py) = rules.periods();
    let mut region = sweep.region();
    // The coordination query, at the image of the (wrapped) centre nearest the descent's
    // region, so that a descent across a periodic seam keeps a narrow region.
    let c = settled.center;
    let near = |x: Real, lo: Real, hi: Real, p: Real| {
        if lo <= hi { 0.5 * (lo + hi) + min_image(x - 0.5 * (lo + hi), p) } else { x }
    };
    let at = Vec3::new(
        near(c.x, region.lo[0], region.hi[0], px),
        near(c.y, region.lo[1], region.hi[1], py),
        c.z,
    );
    region = region.with(&at, &at, coordination_reach(d.r));
    let touching = touching(grid, c, d.r, (px, py));
    Speculation { settled, draws: ties.draws(), touching, region }
}

/// Claims and descends drops of the current batch until none is left.
fn descend_batch(shared: &Shared, rules: &Rules) {
    let frozen = shared.frozen.read().unwrap_or_else(|e| e.into_inner());
    let mut mine = Vec::new();
    loop {
        let i = shared.next.fetch_add(1, Ordering::Relaxed);
        let Some(&d) = frozen.drops.get(i) else { break };
        mine.push((i, speculate(rules, &frozen.grid, d)));
    }
    drop(frozen);
    let n = mine.len();
    shared.results.lock().unwrap_or_else(|e| e.into_inner()).extend(mine);
    shared.done.fetch_add(n, Ordering::Release);
}

/// Waits until `ready()`: spins for [`SPIN_FOR`] (a commit takes tens of microseconds, and
/// a thread that yields or sleeps on a busy machine comes back a time slice later, after
/// the batch is over), then yields until [`YIELD_FOR`], then parks (woken by `unpark`, or
/// after a millisecond to look again) if `may_park`.
fn wait_until(mut ready: impl FnMut() -> bool, may_park: bool) {
    let start = std::time::Instant::now();
    loop {
        for _ in 0..64 {
            if ready() {
                return;
            }
            std::hint::spin_loop();
        }
        let waited = start.elapsed();
        if waited < SPIN_FOR {
            continue;
        }
        if waited < YIELD_FOR || !may_park {
            thread::yield_now();
        } else {
            thread::park_timeout(std::time::Duration::from_millis(1));
        }
    }
}

/// How long a waiting thread spins, then yields, before it sleeps.
const SPIN_FOR: std::time::Duration = std::time::Duration::from_micros(200);
const YIELD_FOR: std::time::Duration = std::time::Duration::from_millis(2);

/// Marks the run as failed if a worker unwinds, so that the committing thread stops
/// waiting for it.
struct FailOnPanic<'a>(&'a AtomicBool);
impl Drop for FailOnPanic<'_> {
    fn drop(&mut self) {
        if thread::panicking() {
            self.0.store(true, Ordering::Release);
        }
    }
}

fn worker(shared: &Shared, rules: &Rules) {
    let _guard = FailOnPanic(&shared.failed);
    let mut seen = 0;
    loop {
        wait_until(|| shared.epoch.load(Ordering::Acquire) != seen, true);
        seen = shared.epoch.load(Ordering::Acquire);
        if seen == QUIT {
            return;
        }
        descend_batch(shared, rules);
    }
}

/// Tells the workers to leave when the run ends, however it ends.
struct Quit<'a, 'scope> {
    shared: &'a Shared,
    workers: &'a [thread::ScopedJoinHandle<'scope, ()>],
}
impl Drop for Quit<'_, '_> {
    fn drop(&mut self) {
        self.shared.epoch.store(QUIT, Ordering::Release);
        for w in self.workers {
            w.thread().unpark();
        }
    }
}

/// Runs the deposition loop of `deposit_on` on `threads` threads; returns the grid, and
/// counts the descents computed again in `bed.stats.recomputed`.
pub(super) fn deposit(
    rules: &Rules,
    source: &mut DropSource,
    bed: &mut Bed,
    grid: HGrid,
    threads: usize,
    observer: &mut dyn Observer,
) -> Result<HGrid, EngineError> {
    let shared = Shared {
        frozen: RwLock::new(Frozen { grid, drops: Vec::new() }),
        epoch: AtomicU64::new(0),
        next: AtomicUsize::new(0),
        done: AtomicUsize::new(0),
        results: Mutex::new(Vec::new()),
        failed: AtomicBool::new(false),
    };
    let outcome = thread::scope(|scope| {
        let workers: Vec<_> =
            (1..threads).map(|_| scope.spawn(|| worker(&shared, rules))).collect();
        let quit = Quit { shared: &shared, workers: &workers };
        let outcome = schedule(&shared, quit.workers, rules, source, bed, threads, observer);
        drop(quit);
        outcome
    });
    bed.stats.recomputed = outcome?;
    Ok(shared.frozen.into_inner().unwrap_or_else(|e| e.into_inner()).grid)
}

/// The batches, on the calling thread: draw, descend (with the workers), commit.
fn schedule(
    shared: &Shared,
    workers: &[thread::ScopedJoinHandle<'_, ()>],
    rules: &Rules,
    source: &mut DropSource,
    bed: &mut Bed,
    threads: usize,
    observer: &mut dyn Observer,
) -> Result<u64, EngineError> {
    let mut batch = FIRST_BATCH_PER_THREAD * threads;
    let mut drops: Vec<DropAt> = Vec::new();
    let mut slots: Vec<Option<Speculation>> = Vec::new();
    let mut marks: Vec<ColumnId> = Vec::new();
    let mut stamps = {
        let grid = &shared.frozen.read().unwrap_or_else(|e| e.into_inner()).grid;
        Stamps::new(
            rules.lx,
            rules.ly,
            grid.d_max(),
            rules.boundary == Boundary::Periodic,
            bed.limit,
        )
    };
    let mut conflicts = 0;
    // Recomputed descents per batch, a running average.
    let mut per_batch = 1.0;
    while bed.placed < bed.limit {
        let n = batch.min((bed.limit - bed.placed) as usize);
        drops.clear();
        for index in bed.placed..bed.placed + n as u64 {
            let (r, x0, y0) = source.next(index);
            drops.push(DropAt { index, r, x0, y0 });
        }
        {
            // Under the lock, so that a worker late for the last batch sees the new drops
            // with their counters or neither.
            let mut frozen = shared.frozen.write().unwrap_or_else(|e| e.into_inner());
            frozen.drops.clone_from(&drops);
            shared.next.store(0, Ordering::Relaxed);
            shared.done.store(0, Ordering::Relaxed);
        }
        shared.epoch.fetch_add(1, Ordering::AcqRel);
        for w in workers {
            w.thread().unpark();
        }
        descend_batch(shared, rules);
        wait_until(
            || shared.done.load(Ordering::Acquire) == n || shared.failed.load(Ordering::Acquire),
            false,
        );
        if shared.failed.load(Ordering::Acquire) {
            panic!("a deposition thread panicked");
        }
        slots.clear();
        slots.resize(n, None);
        for (i, s) in shared.results.lock().unwrap_or_else(|e| e.into_inner()).drain(..) {
            slots[i] = Some(s);
        }
        let mut frozen = shared.frozen.write().unwrap_or_else(|e| e.into_inner());
        let grid = &mut frozen.grid;
        marks.clear();
        stamps.next_batch();
        let margin = grid.visit_margin();
        // An `R_k` raised (or a level filled) during the batch: every later descent is stale.
        let mut stale = false;
        let mut recomputed = 0;
        for (d, slot) in drops.iter().zip(&mut slots) {
            if !bed.before_drop(observer)? {
                return Ok(conflicts + recomputed);
            }
            let s = slot.take().expect("every drop of the batch descended");
            let conflict = stale
                || (stamps.may_hit(&s.region, margin) && {
                    let visited = grid.visit_ranges(&s.region);
                    marks.iter().any(|m| visited.contains(m))
                });
            let s = if conflict {
                recomputed += 1;
                speculate(rules, grid, *d)
            } else {
                s
            };
            let c = s.settled.center;
            stale |= grid.raises_r_max(d.r);
            bed.commit(grid, d.r, &s.settled, s.draws, &s.touching)?;
            marks.push(grid.column_of(&c, d.r));
            stamps.mark(c.x, c.y);
        }
        drop(frozen);
        conflicts += recomputed;
        // A conflict costs a descent on one thread, a batch a synchronisation of all
        // (about a descent or two): the batch is best when it has about as many conflicts,
        // which grow as its square (pairs of drops). Kept between 1/2 and 3 a batch, on
        // average over the last few batches.
        per_batch += (recomputed as f64 - per_batch) / 4.0;
        if per_batch > 3.0 && batch > MIN_BATCH_PER_THREAD * threads {
            batch = (batch / 2).max(MIN_BATCH_PER_THREAD * threads);
            per_batch /= 4.0;
        } else if per_batch < 0.5 && batch < MAX_BATCH_PER_THREAD * threads {
            batch = (batch * 2).min(MAX_BATCH_PER_THREAD * threads);
            per_batch *= 4.0;
        }
    }
    Ok(conflicts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::lcg;

    #[test]
    fn the_stamps_never_filter_out_a_column_the_exact_test_would_report() {
        // Diameters 1 to 8 on periodic and walled beds; spheres committed in a batch and
        // regions anywhere (across the seams too): whenever `may_visit` reports a committed
        // sphere's column, the stamps report a hit; and most regions are filtered out.
        for periodic in [true, false] {
            let (lx, ly) = (400.0, 300.0);
            let mut g = HGrid::new(lx, ly, 1.0, 8.0, periodic, 1000);
            let mut st = 5u64;
            let sphere = |st: &mut u64| {
                let c = Vec3::new(lcg(st) * lx, lcg(st) * ly, lcg(st) * 10.0);
                (c, 0.5 + 3.5 * lcg(st) * lcg(st))
            };
            for id in 0..300 {
                let (c, r) = sphere(&mut st);
                g.insert(id, c, r).unwrap();
            }
            let mut stamps = Stamps::new(lx, ly, g.d_max(), periodic, 1000);
            let (mut hits, mut filtered) = (0, 0);
            for _ in 0..40 {
                stamps.next_batch();
                let margin = g.visit_margin();
                let marks: Vec<ColumnId> = (0..8)
                    .map(|_| {
                        let (c, r) = sphere(&mut st);
                        stamps.mark(c.x, c.y);
                        g.column_of(&c, r)
                    })
                    .collect();
                for _ in 0..50 {
                    let lo = Vec3::new(lcg(&mut st) * (lx + 20.0) - 10.0, lcg(&mut st) * ly, 0.0);
                    let hi = lo + Vec3::new(6.0 * lcg(&mut st), 6.0 * lcg(&mut st), 0.0);
                    let region = Region::EMPTY.with(&lo, &hi, 0.5 + 3.0 * lcg(&mut st));
                    let exact = marks.iter().any(|m| g.may_visit(&region, m));
                    let filter = stamps.may_hit(&region, margin);
                    assert!(filter || !exact, "{region:?} filtered out");
                    hits += exact as usize;
                    filtered += !filter as usize;
                }
            }
            assert!(hits > 20 && filtered > 1000, "{hits} {filtered}");
        }
    }
}
