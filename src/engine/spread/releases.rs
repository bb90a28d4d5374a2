//! The release loop of one spread layer (docs/model.md 7.2 step 5): every sphere that lost
//! its support when the strike-off took spheres away descends again from where it lies,
//! lowest first (ties: the lower drop index), with tie-break draws keyed by the seed, the
//! drop and its release count; what it leaves unsupported is queued in turn.

use super::DropState;
use crate::engine::bed::{Bed, touching};
use crate::engine::descent::{Rules, Settled};
use crate::engine::grid::HGrid;
use crate::engine::{EngineError, Observer};
use crate::math::{COORDINATION_GAP_REL, Real, Vec3, min_image};
use crate::packing::{RestKind, SUPPORT_WALL0, Sphere};
use crate::rng::TieBreakRng;
use std::collections::BTreeSet;

/// Releases of one sphere after which it is left where it is and counted as an anomaly (a
/// release moves a sphere down, so this is never reached; it bounds the loop regardless).
const MAX_RELEASES: u32 = 1000;
/// How often (in releases) the release loop checks for cancellation.
const RELEASES_PER_CHECK: u64 = 1000;

/// The release loop of one layer (docs/model.md 7.2 step 5).
pub(super) struct Releases<'a> {
    pub(super) rules: &'a Rules,
    pub(super) grid: &'a mut HGrid,
    pub(super) state: &'a mut [DropState],
    /// Release steps so far in the job.
    pub(super) step: u64,
}

/// An unsupported sphere waiting for its release: its height's bits (every centre is above
/// the floor, so they order as the heights), then its drop index.
type Waiting = (u64, u64);

impl Releases<'_> {
    /// Releases every sphere that lost its support when `removed` were taken off, lowest
    /// first, until none is left; returns the number of releases.
    pub(super) fn run(
        &mut self,
        bed: &mut Bed,
        removed: &[u64],
        observer: &mut dyn Observer,
    ) -> Result<u64, EngineError> {
        let mut waiting: BTreeSet<Waiting> = BTreeSet::new();
        for &i in removed {
            let s = bed.records.spheres[i as usize];
            self.queue_neighbours(&bed.records.spheres, s.center, s.radius, &mut waiting);
        }
        let mut released = 0;
        while let Some((_, i)) = waiting.pop_first() {
            let spheres = &bed.records.spheres;
            if self.state[i as usize].gone || self.supported(spheres, i) {
                continue;
            }
            if released > 0 && released % RELEASES_PER_CHECK == 0 && observer.is_cancelled() {
                return Err(EngineError::Cancelled { placed: bed.placed });
            }
            let old = spheres[i as usize];
            if self.state[i as usize].releases >= MAX_RELEASES {
                // Cut short, as a descent out of events is (never seen; a bug if it is).
                bed.stats.anomalies += 1;
                continue;
            }
            self.grid.remove(i as u32, &old.center, old.radius);
            self.step += 1;
            let st = &mut self.state[i as usize];
            st.releases += 1;
            st.rest_step = self.step;
            let mut ties = TieBreakRng::for_release(self.rules.seed, i, st.releases);
            let settled: Settled =
                self.rules.world(self.grid, None).descend_from(old.radius, old.center, &mut ties);
            // A release only moves a sphere down (docs/model.md 8): what the loop's end and
            // the blade's rule rest on, checked by every test and debug build.
            #[cfg(any(debug_assertions, test))]
            assert!(
                settled.center.z <= old.center.z + 1e-9 * old.radius,
                "release {} of drop {i} rose from {:?} to {:?}",
                self.state[i as usize].releases,
                old.center,
                settled.center
            );
            bed.stats.events += u64::from(settled.events);
            bed.stats.anomalies += u64::from(settled.anomaly);
            bed.stats.tie_breaks += u64::from(ties.draws());
            let s = &mut bed.records.spheres[i as usize];
            s.center = settled.center;
            s.rest = settled.rest;
            s.supports = settled.supports;
            self.grid.reinsert(i as u32, settled.center, old.radius)?;
            released += 1;
            // A sphere that comes to rest where it was (on other supports) did not move: what
            // rests on it still holds. Two spheres that rest on each other would otherwise
            // release each other for ever.
            if settled.center != old.center {
                self.state[i as usize].moved_step = self.step;
                self.queue_neighbours(&bed.records.spheres, old.center, old.radius, &mut waiting);
            }
        }
        Ok(released)
    }

    /// Queues every sphere touching a sphere of radius `r` at `c` that no longer holds.
    fn queue_neighbours(
        &self,
        spheres: &[Sphere],
        c: Vec3,
        r: Real,
        waiting: &mut BTreeSet<Waiting>,
    ) {
        let (px, py) = self.rules.periods();
        self.grid.for_each_near_box(c, c, r * (1.0 + 4.0 * COORDINATION_GAP_REL), |e, _| {
            let (dx, dy) = (min_image(e.x - c.x, px), min_image(e.y - c.y, py));
            let dz = e.z - c.z;
            let d = (dx * dx + dy * dy + dz * dz).sqrt();
            if d - (e.r + r) < COORDINATION_GAP_REL * 2.0 * e.r.min(r)
                && !self.supported(spheres, u64::from(e.id))
            {
                waiting.insert((e.z.to_bits(), u64::from(e.id)));
            }
        });
    }

    /// Whether sphere `i`'s rest still holds with the spheres that remain (docs/model.md
    /// 7.2 step 5): on the floor always; on three supports, or balanced on two or one
    /// (`two`, `hang`), while every support is there where it was when `i` came to rest;
    /// stuck while the Bond numbers of the spheres it touches reach the threshold.
    fn supported(&self, spheres: &[Sphere], i: u64) -> bool {
        let s = &spheres[i as usize];
        let me = &self.state[i as usize];
        match s.rest {
            RestKind::Floor => true,
            RestKind::Three | RestKind::Two | RestKind::Hang => s.supports.iter().all(|&k| {
                k >= SUPPORT_WALL0 - 3 || {
                    let j = &self.state[k as usize];
                    !j.gone && j.moved_step <= me.rest_step
                }
            }),
            RestKind::Stuck => {
                let Some((model, threshold)) = self.rules.adhesion else { return false };
                let held = touching(self.grid, s.center, s.radius, self.rules.periods());
                let bonds: Real = held
                    .iter()
                    .filter(|&&j| u64::from(j) != i)
                    .map(|&j| model.bond_number(s.radius, spheres[j as usize].radius))
                    .sum();
                bonds >= threshold
            }
        }
    }
}
