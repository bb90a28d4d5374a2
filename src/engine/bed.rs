//! The deposition's state beside the grid: the spheres placed and their contact counts
//! ([`Records`]), the surface and the run's counts ([`Bed`]), and the coordination query that
//! a commit records ([`touching`]). The serial loop and the threads of `parallel` commit
//! through it alike.

use super::descent::Settled;
use super::grid::{ColumnId, HGrid};
use super::surface::SurfaceTracker;
use super::{EngineError, Observer, PROGRESS_EVERY, Progress, RunStats};
use crate::math::{COORDINATION_GAP_REL, Real, Vec3, min_image};
use crate::memory;
use crate::packing::Sphere;

/// What the sphere list's allocations are reported as.
pub(super) const SPHERES: &str = "the sphere list";

/// The spheres already touching a sphere of radius `r` at `c` (its coordination, counted
/// when it is placed: every pair once, at its later sphere).
pub(super) type Touching = smallvec::SmallVec<[u32; 16]>;

/// The spheres of `grid` within the coordination gap of a sphere of radius `r` at `c`.
#[inline]
pub(super) fn touching(grid: &HGrid, c: Vec3, r: Real, (px, py): (Real, Real)) -> Touching {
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
pub(super) fn coordination_reach(r: Real) -> Real {
    r * (1.0 + 2.0 * COORDINATION_GAP_REL)
}

/// The spheres placed, in drop order, and their contact counts: what a commit records
/// beyond the bed the descents read (on many threads, a worker records a batch while the
/// next one descends, `parallel`).
#[derive(Debug, Default)]
pub(super) struct Records {
    /// The spheres placed; their `contacts` are filled in at the end.
    pub(super) spheres: Vec<Sphere>,
    /// The contact count of each sphere, kept apart from the records while the bed grows: a
    /// commit bumps the counts of the spheres it touches, which were placed at random times
    /// (2 bytes each in a compact array instead of a 48-byte record each, which would
    /// mostly miss the cache).
    pub(super) contacts: Vec<u16>,
}

impl Records {
    /// Empty records with room for `room` spheres (more grow as they come).
    pub(super) fn with_room(room: usize) -> Result<Self, EngineError> {
        let mut records = Records::default();
        memory::reserve_exact(&mut records.spheres, room, SPHERES)?;
        memory::reserve_exact(&mut records.contacts, room, SPHERES)?;
        Ok(records)
    }

    /// Records the next sphere (radius `r`) where its descent `settled` ended, touching
    /// `touching` (earlier spheres, whose counts go up by one).
    #[inline]
    pub(super) fn record(
        &mut self,
        r: Real,
        settled: &Settled,
        touching: &[u32],
    ) -> Result<(), EngineError> {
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
pub(super) struct Bed {
    pub(super) records: Records,
    pub(super) surface: SurfaceTracker,
    pub(super) stats: RunStats,
    /// Spheres placed so far (the index of the next drop).
    pub(super) placed: u64,
    /// Drops at most.
    pub(super) limit: u64,
    pub(super) progress_total: u64,
    pub(super) total_is_estimate: bool,
    /// The layer height that stops the job (`None`: a count or explicit drops do).
    pub(super) stop_height: Option<Real>,
    /// A spread layer's pour stops when every surface column reaches the surface's cover
    /// target (docs/model.md 8).
    pub(super) stop_covered: bool,
}

impl Bed {
    /// Before drop `placed`: `false` when the layer height is reached; every
    /// [`PROGRESS_EVERY`] spheres a progress report and the cancellation check.
    #[inline]
    pub(super) fn before_drop(&self, observer: &mut dyn Observer) -> Result<bool, EngineError> {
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

    pub(super) fn report(&self, observer: &mut dyn Observer) {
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
    pub(super) fn place(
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
