//! One job on many cores: the scheduler that runs the serial engine's descents side by side
//! and keeps its result bit for bit.
//!
//! A descent is a pure function of the bed as it stands and of its drop (contract v3 keys a
//! drop's tie-break draws by its index), so the job runs in *batches*:
//! 1. the bed frozen, the next `B` drops (drawn in order, as the serial loop draws them)
//!    are descended on `T` threads against it, each descent recording its grid queries
//!    ([`Query`]: box, reach) and the [`Region`] they span (its coordination query
//!    included);
//! 2. one thread commits them in drop order, exactly as the serial loop does (layer-height
//!    stop, progress and cancellation before each drop). A speculative descent is kept only
//!    if no sphere committed after its snapshot (earlier in the same batch) lies in a column
//!    one of its queries visited within the reach of one of them; otherwise it is computed
//!    again against the bed as it now stands (a *conflict*).
//!
//! **Why the kept descents are exact.** A grid query visits, on each level, the columns
//! that overlap its box grown by its reach and by the level's largest radius `R_k`, and in
//! each column the entries within its heights; its closure drops at once, without any
//! effect, a sphere farther from the box than the two radii (the arcs, `arc_events`), than
//! the two radii and the contact prefilter (the falls, `fall`: their box is the line from
//! the start down to the landing point; a sphere met below it cannot raise the landing, and
//! the query visits every sphere its closure could keep wherever its bands fall, so that a
//! farther sphere cannot change what it finds: `HGrid::for_each_below_line`), or than the
//! two radii and the coordination gap (`touching`). A newer sphere can change a
//! descent only if it is put into a column a query visits and within its reach, or raises
//! an `R_k` (or fills an empty level). The column is tested laterally, on the newer
//! sphere's level, against the column ranges of the union of the descent's query boxes
//! ([`HGrid::visit_ranges`]: a superset of the columns the queries visited, wrapped on a
//! periodic bed), then the reach of each query ([`reaches`], with a margin); a raised
//! `R_k` makes every later descent of the batch a conflict.
//!
//! **Threads.** `T - 1` workers live for the whole run (`std::thread::scope`); the calling
//! thread draws the drops, descends its share and commits. The bed sits in a `RwLock`: the
//! descents read it together, the commit writes it alone. The commit keeps only what the
//! next descents read or the loop's checks need (the grid, the surface, the statistics);
//! the sphere records and their neighbours' contact counts are written by the first worker
//! of the next batch while the others descend ([`Recording`]); each descent reads its drop's
//! diameter off the distribution and brings the conflict test's inputs worked out (its
//! tiles, its columns, its own column). A batch starts by bumping an epoch, which workers
//! wait for by spinning briefly, then yielding, then parking; the drops are claimed one at
//! a time from an atomic counter, so a slow descent holds up no thread. `B` adapts to the
//! conflicts: about one or two a batch (see `schedule`).

use super::descent::{Queries, Query, QueryBox, Region, Settled, Sweep};
use super::grid::{ColumnId, HGrid, VisitRanges};
use super::{
    Bed, Drawn, DropSource, EngineError, Observer, Placing, Records, Rules, Touching,
    coordination_reach, touching,
};
use crate::math::{COORDINATION_GAP_REL, Real, Vec3, floor_i64, max2, min_image};
use crate::packing::Boundary;
use crate::rng::TieBreakRng;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock, RwLock};
use std::thread;

/// Drops per thread in the first batch, and the bounds of the adapted batch.
const FIRST_BATCH_PER_THREAD: usize = 16;
const MIN_BATCH_PER_THREAD: usize = 1;
const MAX_BATCH_PER_THREAD: usize = 256;

/// The epoch that tells the workers to leave.
const QUIT: u64 = u64::MAX;

/// One drop of a batch: its index (the tie-break key) and its draws (read off the job by
/// the thread that descends it).
#[derive(Clone, Copy, Debug)]
struct DropAt {
    index: u64,
    drawn: Drawn,
}

/// A descent computed against the frozen bed, with what it read as the conflict test reads
/// it (the tiles and the grid's columns its region may cover, its queries), worked out by
/// the thread that descended.
#[derive(Clone, Debug)]
struct Speculation {
    /// The falling radius.
    r: Real,
    settled: Settled,
    /// Where the sphere goes in the grid.
    column: ColumnId,
    draws: u32,
    touching: Touching,
    tiles: TileRect,
    visited: VisitRanges,
    /// Its grid queries, for the exact test of a sphere in a visited column.
    queries: Queries,
}

/// The bed the descents read, the batch's drops and their descents.
struct Frozen {
    grid: HGrid,
    drops: Vec<DropAt>,
    /// The descent of each drop, set by the thread that claimed it.
    slots: Vec<OnceLock<Speculation>>,
    /// The last batch's descents as committed, for [`Recording`].
    last: Vec<OnceLock<Speculation>>,
    /// The tiles of the stamps.
    tiles: Tiles,
}

/// What the threads share.
struct Shared<'a> {
    placing: Placing<'a>,
    frozen: RwLock<Frozen>,
    /// Bumped to start a batch; [`QUIT`] to end the run.
    epoch: AtomicU64,
    /// The next drop of the batch to claim.
    next: AtomicUsize,
    /// Descents of the batch finished.
    done: AtomicUsize,
    records: Mutex<Recording>,
    /// A worker panicked: the batch will never finish.
    failed: AtomicBool,
}

/// The sphere records of the committed descents, kept off the committing thread: the first
/// worker to start a batch records the last batch's descents (its records and the contact
/// counts of their neighbours: memory the descents do not read) while the others descend.
struct Recording {
    records: Records,
    /// The descents of [`Frozen::last`] not recorded yet (a prefix).
    todo: usize,
    /// Recording ran out of memory: the run fails at the next commit.
    error: Option<EngineError>,
}

impl Recording {
    /// Records the descents of `last` still to be recorded, in drop order.
    fn catch_up(&mut self, last: &[OnceLock<Speculation>]) {
        for slot in &last[..std::mem::take(&mut self.todo)] {
            let s = slot.get().expect("every committed drop has its descent");
            if self.error.is_none()
                && let Err(e) = self.records.record(s.r, &s.settled, &s.touching)
            {
                self.error = Some(e);
            }
        }
    }
}

/// The coarse tiles of the bed: about two largest diameters wide (at most about one per
/// sphere of the job, so a small job on a huge bed does not pay for its area). The
/// [`Stamps`] list the spheres committed in the current batch by tile, so that checking a
/// descent reads a few tiles and the spheres in them, not every sphere of the batch.
#[derive(Clone, Copy, Debug)]
struct Tiles {
    n: [usize; 2],
    /// Tiles per micrometre along x and y.
    inv: [Real; 2],
    periodic: bool,
}

/// The tiles a region grown by a margin overlaps, `[a, b]` along each axis (unwrapped on a
/// periodic bed); `None` for every tile.
#[derive(Clone, Copy, Debug)]
struct TileRect(Option<[(i64, i64); 2]>);

impl Tiles {
    fn new(lx: Real, ly: Real, d_max: Real, periodic: bool, spheres: u64) -> Self {
        let most = spheres.clamp(1 << 12, 1 << 22) as f64;
        let mut side = 2.0 * d_max;
        let count = |side: Real| (lx / side).floor().max(1.0) * (ly / side).floor().max(1.0);
        while count(side) > most {
            side *= 2.0;
        }
        let n = [(lx / side).floor().max(1.0) as usize, (ly / side).floor().max(1.0) as usize];
        Self { n, inv: [n[0] as Real / lx, n[1] as Real / ly], periodic }
    }

    fn tile(&self, x: Real, axis: usize) -> usize {
        ((x * self.inv[axis]).floor().max(0.0) as usize).min(self.n[axis] - 1)
    }

    /// The tiles within `margin` of `region` (a region without a query: all).
    fn rect(&self, region: &Region, margin: [Real; 2]) -> TileRect {
        if !region.is_finite() {
            return TileRect(None);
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
        TileRect(Some([range(0), range(1)]))
    }
}

/// A sphere committed in the current batch, as the conflict test reads it: its column,
/// centre (wrapped) and radius.
#[derive(Clone, Copy, Debug)]
struct Mark {
    column: ColumnId,
    center: Vec3,
    r: Real,
    /// The previous mark of its tile in this batch ([`NO_MARK`]: none).
    next: u32,
}

const NO_MARK: u32 = u32::MAX;

/// The spheres committed in the current batch, listed by tile.
struct Stamps {
    tiles: Tiles,
    /// Per tile (`iy * nx + ix`): the batch that last had a sphere committed in it (0:
    /// never), and its latest mark in that batch.
    stamp: Vec<(u32, u32)>,
    batch: u32,
    marks: Vec<Mark>,
}

impl Stamps {
    fn new(tiles: Tiles) -> Self {
        let stamp = vec![(0, NO_MARK); tiles.n[0] * tiles.n[1]];
        Self { tiles, stamp, batch: 0, marks: Vec::new() }
    }

    fn next_batch(&mut self) {
        self.marks.clear();
        self.batch = self.batch.wrapping_add(1);
        if self.batch == 0 {
            self.stamp.fill((0, NO_MARK));
            self.batch = 1;
        }
    }

    /// Records a sphere committed in this batch in `column`, centred at `center` (wrapped),
    /// of radius `r`.
    fn mark(&mut self, column: ColumnId, center: Vec3, r: Real) {
        let t = &self.tiles;
        let i = t.tile(center.y, 1) * t.n[0] + t.tile(center.x, 0);
        let (batch, head) = self.stamp[i];
        let next = if batch == self.batch { head } else { NO_MARK };
        self.stamp[i] = (self.batch, self.marks.len() as u32);
        self.marks.push(Mark { column, center, r, next });
    }

    /// Whether `hit` holds for a sphere committed in this batch in a tile of `rect` (for
    /// any of them, when `rect` is every tile); only those are read.
    fn any_near(&self, rect: &TileRect, mut hit: impl FnMut(&Mark) -> bool) -> bool {
        let Some([(xa, xb), (ya, yb)]) = rect.0 else { return self.marks.iter().any(hit) };
        // Wrapped once at the start of each range, then stepped (no division per tile).
        let [nx, ny] = self.tiles.n;
        let x0 = xa.rem_euclid(nx as i64) as usize;
        let mut ty = ya.rem_euclid(ny as i64) as usize;
        for _ in ya..=yb {
            let row = &self.stamp[ty * nx..(ty + 1) * nx];
            let mut tx = x0;
            for _ in xa..=xb {
                let (batch, mut k) = row[tx];
                if batch == self.batch {
                    while k != NO_MARK {
                        let m = &self.marks[k as usize];
                        if hit(m) {
                            return true;
                        }
                        k = m.next;
                    }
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

/// The descent of `d` against `grid` and its coordination there, recording what they read
/// (as the conflict test reads it, on `tiles`).
fn speculate(
    rules: &Rules,
    placing: &Placing,
    grid: &HGrid,
    tiles: &Tiles,
    d: DropAt,
) -> Speculation {
    let sweep = Sweep::default();
    let mut ties = TieBreakRng::new(rules.seed, d.index);
    let (r, x0, y0) = placing.place(d.drawn);
    let settled = rules.world(grid, Some(&sweep)).descend(r, x0, y0, &mut ties);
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
    region = region.with(&at, &at, coordination_reach(r));
    let touching = touching(grid, c, r, (px, py));
    let tiles = tiles.rect(&region, grid.visit_margin());
    let visited = grid.visit_ranges(&region);
    let column = grid.column_of(&c, r);
    let mut queries = sweep.into_queries();
    // `touching` counts a sphere at a gap below `2 COORDINATION_GAP_REL min(R, r)`, so
    // within `(R + r) (1 + 2 COORDINATION_GAP_REL)` of `c`.
    let coordination = Query { lo: at, hi: at, reach: r, rel: 2.0 * COORDINATION_GAP_REL };
    queries.push(QueryBox::of(&coordination));
    Speculation { r, settled, column, draws: ties.draws(), touching, tiles, visited, queries }
}

/// Relative slack of [`reaches`] over the queries' own tests, against the last bits of
/// their arithmetic (the images and distances are computed another way here).
const REACH_SLACK: Real = 1e-6;

/// Whether a sphere of radius `big_r` centred at `c` (wrapped) lies where one of `queries`
/// of a descent of falling radius `r` could have seen it ([`Query`]), on a bed of periods
/// `(px, py)` (infinite between walls). A query too wide for the minimum image to be the
/// only image near it, or any NaN, counts as reached.
fn reaches(queries: &[QueryBox], r: Real, c: &Vec3, big_r: Real, (px, py): (Real, Real)) -> bool {
    queries.iter().any(|q| {
        let (lo, hi, rel) = q.bounds();
        let lim = (big_r + r) * (1.0 + rel) * (1.0 + REACH_SLACK);
        let (hx, hy) = (0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1]));
        if !(hx + lim < 0.25 * px && hy + lim < 0.25 * py) {
            return true;
        }
        let dx = max2(min_image(c.x - 0.5 * (lo[0] + hi[0]), px).abs() - hx, 0.0);
        let dy = max2(min_image(c.y - 0.5 * (lo[1] + hi[1]), py).abs() - hy, 0.0);
        let dz = max2(max2(lo[2] - c.z, c.z - hi[2]), 0.0);
        let d2 = dx * dx + dy * dy + dz * dz;
        d2 <= lim * lim || d2.is_nan()
    })
}

/// Claims and descends drops of the current batch until none is left; first records the
/// last batch if `records` and no other thread has.
fn descend_batch(shared: &Shared, rules: &Rules, records: bool) {
    let frozen = shared.frozen.read().unwrap_or_else(|e| e.into_inner());
    if records && let Ok(mut rec) = shared.records.try_lock() {
        rec.catch_up(&frozen.last);
    }
    let mut n = 0;
    loop {
        let i = shared.next.fetch_add(1, Ordering::Relaxed);
        let Some(&d) = frozen.drops.get(i) else { break };
        // Each index is claimed once, so its slot is empty.
        frozen.slots[i]
            .get_or_init(|| speculate(rules, &shared.placing, &frozen.grid, &frozen.tiles, d));
        n += 1;
    }
    drop(frozen);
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
        descend_batch(shared, rules, true);
    }
}

/// Tells the workers to leave when the run ends, however it ends.
struct Quit<'a, 'scope> {
    shared: &'a Shared<'a>,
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
    let periodic = rules.boundary == Boundary::Periodic;
    let tiles = Tiles::new(rules.lx, rules.ly, grid.d_max(), periodic, bed.limit);
    let frozen = Frozen { grid, drops: Vec::new(), slots: Vec::new(), last: Vec::new(), tiles };
    let records = Recording { records: std::mem::take(&mut bed.records), todo: 0, error: None };
    let shared = Shared {
        placing: source.placing,
        frozen: RwLock::new(frozen),
        epoch: AtomicU64::new(0),
        next: AtomicUsize::new(0),
        done: AtomicUsize::new(0),
        records: Mutex::new(records),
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
    bed.records = shared.records.into_inner().unwrap_or_else(|e| e.into_inner()).records;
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
    let periods = rules.periods();
    let mut stamps = Stamps::new(shared.frozen.read().unwrap_or_else(|e| e.into_inner()).tiles);
    let mut conflicts = 0;
    // Recomputed descents per batch, a running average.
    let mut per_batch = 1.0;
    while bed.placed < bed.limit {
        let n = batch.min((bed.limit - bed.placed) as usize);
        {
            // Under the lock, so that a worker late for the last batch sees the new drops
            // with their counters or neither.
            let mut frozen = shared.frozen.write().unwrap_or_else(|e| e.into_inner());
            frozen.drops.clear();
            source.placed_before(bed.placed);
            for index in bed.placed..bed.placed + n as u64 {
                frozen.drops.push(DropAt { index, drawn: source.draw(index) });
            }
            frozen.slots.clear();
            frozen.slots.resize_with(n, OnceLock::new);
            shared.next.store(0, Ordering::Relaxed);
            shared.done.store(0, Ordering::Relaxed);
        }
        shared.epoch.fetch_add(1, Ordering::AcqRel);
        for w in workers {
            w.thread().unpark();
        }
        descend_batch(shared, rules, false);
        wait_until(
            || shared.done.load(Ordering::Acquire) == n || shared.failed.load(Ordering::Acquire),
            false,
        );
        if shared.failed.load(Ordering::Acquire) {
            panic!("a deposition thread panicked");
        }
        let mut frozen = shared.frozen.write().unwrap_or_else(|e| e.into_inner());
        let Frozen { grid, drops, slots, last, tiles } = &mut *frozen;
        // The last batch's records, if no worker got to them.
        let mut rec = shared.records.lock().unwrap_or_else(|e| e.into_inner());
        rec.catch_up(last);
        if let Some(e) = rec.error.take() {
            return Err(e);
        }
        stamps.next_batch();
        // An `R_k` raised (or a level filled) during the batch: every later descent is stale.
        let mut stale = false;
        let mut recomputed = 0;
        let mut committed = 0;
        for (d, slot) in drops.iter().zip(slots.iter_mut()) {
            if !bed.before_drop(observer)? {
                break;
            }
            let s = slot.get().expect("every drop of the batch descended");
            let reached = |m: &Mark| {
                s.visited.contains(&m.column) && reaches(&s.queries, s.r, &m.center, m.r, periods)
            };
            if stale || stamps.any_near(&s.tiles, reached) {
                recomputed += 1;
                *slot = OnceLock::from(speculate(rules, &shared.placing, grid, tiles, *d));
            }
            let s = slot.get().expect("just descended");
            let c = s.settled.center;
            stale |= grid.raises_r_max(&s.column, s.r);
            bed.place(grid, s.column, s.r, &s.settled, s.draws)?;
            stamps.mark(s.column, c, s.r);
            committed += 1;
        }
        conflicts += recomputed;
        // This batch is recorded by the first worker of the next (or below, at the end).
        std::mem::swap(slots, last);
        rec.todo = committed;
        if committed < n {
            // The layer height is reached.
            break;
        }
        drop(rec);
        drop(frozen);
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
    let frozen = shared.frozen.read().unwrap_or_else(|e| e.into_inner());
    let mut rec = shared.records.lock().unwrap_or_else(|e| e.into_inner());
    rec.catch_up(&frozen.last);
    match rec.error.take() {
        Some(e) => Err(e),
        None => Ok(conflicts),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::lcg;

    #[test]
    fn a_sphere_reaches_a_query_within_the_sum_of_radii_of_its_box() {
        let q = Query {
            lo: Vec3::new(0.0, 0.0, 0.0),
            hi: Vec3::new(1.0, 0.0, 0.0),
            reach: 0.5,
            rel: 0.0,
        };
        let walls = (Real::INFINITY, Real::INFINITY);
        let at = |x: Real, y: Real, z: Real| Vec3::new(x, y, z);
        let reached =
            |q: &Query, c: Vec3, p: (Real, Real)| reaches(&[QueryBox::of(q)], q.reach, &c, 0.5, p);
        // A sphere of radius 0.5 at distance 1 from the box touches its reach; a little
        // farther, along any axis, it does not.
        assert!(reached(&q, at(2.0, 0.0, 0.0), walls));
        assert!(!reached(&q, at(2.001, 0.0, 0.0), walls));
        assert!(!reached(&q, at(0.5, 0.7, 0.8), walls));
        assert!(reached(&q, at(0.5, 0.6, 0.8), walls));
        // `rel` widens the reach: (0.5 + 0.5) (1 + 0.01).
        assert!(reached(&Query { rel: 0.01, ..q }, at(2.009, 0.0, 0.0), walls));
        assert!(!reached(&Query { rel: 0.01, ..q }, at(2.011, 0.0, 0.0), walls));
        // Across the seam of a periodic bed (x = 9.5 is 0.5 from the box) but not between
        // walls.
        assert!(reached(&q, at(9.5, 0.0, 0.0), (10.0, 10.0)));
        assert!(!reached(&q, at(9.5, 0.0, 0.0), walls));
        // A fall from infinitely high reaches everything above its landing point.
        let fall = Query { hi: Vec3::new(0.0, 0.0, Real::INFINITY), ..q };
        assert!(reached(&fall, at(0.0, 0.5, 1e9), walls));
        assert!(!reached(&fall, at(0.0, 0.5, -1.0), walls));
        // A query wider than a quarter period, a NaN centre: reached, to be safe.
        assert!(reached(&q, at(2.0, 2.0, 0.0), (4.0, 40.0)));
        assert!(reached(&q, at(Real::NAN, 0.0, 0.0), walls));
        assert!(!reaches(&[], 0.5, &at(0.0, 0.0, 0.0), 0.5, walls));
    }

    #[test]
    fn a_query_box_holds_its_query() {
        let mut st = 3u64;
        let mut q = |scale: Real| {
            let lo = Vec3::new(lcg(&mut st), lcg(&mut st), lcg(&mut st)) * scale;
            let hi = lo + Vec3::new(lcg(&mut st), lcg(&mut st), lcg(&mut st)) * 30.0;
            Query { lo: lo - Vec3::repeat(scale / 2.0), hi, reach: 1.0, rel: 1e-6 * lcg(&mut st) }
        };
        for scale in [1.0, 5000.0, 1e7] {
            for _ in 0..1000 {
                let q = q(scale);
                let (lo, hi, rel) = QueryBox::of(&q).bounds();
                for k in 0..3 {
                    assert!(lo[k] <= q.lo[k] && hi[k] >= q.hi[k], "{q:?}");
                    // Within a few f32 ulps.
                    assert!(q.lo[k] - lo[k] <= 4e-7 * q.lo[k].abs().max(1e-30));
                    assert!(hi[k] - q.hi[k] <= 4e-7 * q.hi[k].abs().max(1e-30));
                }
                assert!((rel - q.rel).abs() <= 1e-7 * q.rel);
            }
        }
        let fall = Query {
            lo: Vec3::zeros(),
            hi: Vec3::new(0.0, 0.0, Real::INFINITY),
            reach: 1.0,
            rel: 0.0,
        };
        assert_eq!(QueryBox::of(&fall).bounds().1, [0.0, 0.0, Real::INFINITY]);
    }

    #[test]
    fn the_stamps_never_filter_out_a_column_the_exact_test_would_report() {
        // Diameters 1 to 8 on periodic and walled beds; spheres committed in a batch and
        // regions anywhere (across the seams too): the spheres of the tiles near a region
        // include every committed sphere whose column `may_visit` reports for it; and most
        // regions have none near.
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
            let tiles = Tiles::new(lx, ly, g.d_max(), periodic, 1000);
            let mut stamps = Stamps::new(tiles);
            let (mut hits, mut filtered) = (0, 0);
            for _ in 0..40 {
                stamps.next_batch();
                let margin = g.visit_margin();
                for _ in 0..8 {
                    let (c, r) = sphere(&mut st);
                    stamps.mark(g.column_of(&c, r), c, r);
                }
                for _ in 0..50 {
                    let lo = Vec3::new(lcg(&mut st) * (lx + 20.0) - 10.0, lcg(&mut st) * ly, 0.0);
                    let hi = lo + Vec3::new(6.0 * lcg(&mut st), 6.0 * lcg(&mut st), 0.0);
                    let region = Region::EMPTY.with(&lo, &hi, 0.5 + 3.0 * lcg(&mut st));
                    let visits = |m: &Mark| g.may_visit(&region, &m.column);
                    let exact = stamps.marks.iter().any(visits);
                    let rect = tiles.rect(&region, margin);
                    assert_eq!(stamps.any_near(&rect, visits), exact, "{region:?}");
                    let near = stamps.any_near(&rect, |_| true);
                    hits += exact as usize;
                    filtered += !near as usize;
                }
            }
            assert!(hits > 20 && filtered > 1000, "{hits} {filtered}");
        }
    }
}
