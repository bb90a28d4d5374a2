//! The schedule of a run on many threads: the workers and the batches (the drops drawn in
//! order, descended side by side against the frozen bed, committed in drop order with the
//! conflicts computed again), and the batch size adapted to the conflicts (see the module
//! doc of `parallel`).

use super::conflicts::{Mark, Stamps, Tiles, reaches};
use super::speculation::{DropAt, Speculation, speculate};
use crate::engine::bed::{Bed, Records};
use crate::engine::descent::Rules;
use crate::engine::drops::{DropSource, Placing};
use crate::engine::grid::HGrid;
use crate::engine::{EngineError, Observer};
use crate::packing::Boundary;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock, RwLock};
use std::thread;

/// Drops per thread in the first batch, and the bounds of the adapted batch.
const FIRST_BATCH_PER_THREAD: usize = 16;
const MIN_BATCH_PER_THREAD: usize = 1;
const MAX_BATCH_PER_THREAD: usize = 256;

/// The epoch that tells the workers to leave.
const QUIT: u64 = u64::MAX;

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
pub(in crate::engine) fn deposit(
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
