//! Spreading layers (docs/model.md 7): for each layer, a pour until the surface stands above
//! the blade everywhere, the strike-off, and the releases of what lost its support; with
//! melting, each layer then leaves the bed as a flat solid and the next is poured on it.
//!
//! The pours are the deposition's own (`pour`, one drop sequence for the whole job, on any
//! number of threads); a release is a descent from rest where the sphere lies
//! ([`World::descend_from`]), one at a time, lowest first (ties: the lower drop index),
//! with tie-break draws keyed by the seed, the drop and its release count. Every step is
//! serial or committed in drop order, so the layers are the same bits on any thread count.
//!
//! Frames: a melted layer is poured on a fresh grid whose floor is its substrate, so its
//! spheres are computed and reported in the layer's own frame (`z` from the substrate); the
//! substrate's height in the machine's frame is [`LayerRaw::substrate_um`]. Without melting
//! the substrate is the floor and the frame is the bed's.

use super::bed::{Bed, Records, SPHERES, touching};
use super::deposition::pour;
use super::descent::{Rules, Settled};
use super::drops::{DropSource, Placing};
use super::grid::HGrid;
use super::memory;
use super::surface::SurfaceTracker;
use super::{EngineError, Observer, RunStats};
use crate::jobspec::{JobSpec, Strike};
use crate::math::{COORDINATION_GAP_REL, Real, Vec3, min_image};
use crate::packing::{Boundary, Packing, RestKind, SUPPORT_WALL0, Sphere};
use crate::rng::TieBreakRng;
use std::collections::BTreeSet;
use std::time::Instant;

/// A layer's pour drops at most this many times its estimated count (and 1000 more), so a
/// pour that never covers (it cannot happen with spheres that rest) still ends.
const LAYER_CAP_FACTOR: f64 = 10.0;
/// Releases of one sphere after which it is left where it is and counted as an anomaly (a
/// release moves a sphere down, so this is never reached; it bounds the loop regardless).
const MAX_RELEASES: u32 = 1000;
/// How often (in releases) the release loop checks for cancellation.
const RELEASES_PER_CHECK: u64 = 1000;

/// One layer as the engine leaves it, before it is measured (docs/model.md 7.2).
#[derive(Clone, Debug, PartialEq)]
pub struct LayerRaw {
    /// The layer, from 1.
    pub layer: u32,
    /// The blade's height `z_b(n)` in the machine's frame, micrometres.
    pub blade_um: f64,
    /// The substrate's height `z_s(n)` in the machine's frame (0 without melting).
    pub substrate_um: f64,
    /// `h_n`: `z_b - z_s` with melting; `g1` for the first layer and `t` after without.
    pub gap_um: f64,
    /// Spheres dropped, removed by the strike-off and released (a sphere released twice
    /// counts twice) in this layer.
    pub dropped: u64,
    pub removed: u64,
    pub released: u64,
    /// The layer's kept spheres, in drop order, in the frame of [`SpreadRun::packing`]
    /// for this layer (`z` from `substrate_um` with melting, from the floor without);
    /// `supports` are not meaningful here.
    pub kept: Vec<Sphere>,
    /// The diameters of the layer's drops, in drop order, micrometres.
    pub feed_um: Vec<f64>,
}

/// A spread job's result.
#[derive(Clone, Debug)]
pub struct SpreadRun {
    /// The final bed: with melting the last layer's kept spheres, `z` measured from its
    /// substrate (`packing.substrate_um`); without, every kept sphere, `z` from the floor.
    /// In drop order, each with its layer (`packing.layers`); supports are indices into it
    /// (a released sphere may rest on a later one).
    pub packing: Packing,
    /// Every layer spread, in order.
    pub layers: Vec<LayerRaw>,
    /// The final bed's substrate in the machine's frame, micrometres (0 without melting).
    pub substrate_um: f64,
    /// The job's `particles` ran out before the last layer was covered: the job ended
    /// early, after striking off and releasing the layer it was pouring.
    pub capped: bool,
    pub stats: RunStats,
    /// Wall-clock seconds of the pours and of the strike-offs with their releases, over
    /// all layers (`bench --case spread-904L`); not part of the result.
    pub pour_s: f64,
    pub release_s: f64,
}

/// What the release loop keeps of each drop.
#[derive(Clone, Copy, Debug, Default)]
struct DropState {
    /// Taken off by a strike-off, or melted away with its layer.
    gone: bool,
    /// The layer it was dropped in.
    layer: u32,
    /// Releases so far (the tie-break key of the next one is one more).
    releases: u32,
    /// The release step at which it came to rest, and at which it last moved (0: poured,
    /// never moved). A support `j` of sphere `i` still holds while `moved(j) <= rest(i)`.
    rest_step: u64,
    moved_step: u64,
}

/// Spreads `spec`'s layers (`spec.spread` must be set) with `seed` on `threads` threads.
/// Deterministic: the same bits on any machine and any thread count.
pub fn spread_on(
    spec: &JobSpec,
    seed: u64,
    threads: usize,
    observer: &mut dyn Observer,
) -> Result<SpreadRun, EngineError> {
    let sp = spec.spread.expect("a spread job");
    let (lx, ly) = (spec.lx_um, spec.ly_um);
    let (d_min, d_max) = (spec.psd.d_min(), spec.psd.d_max());
    let periodic = spec.boundary == Boundary::Periodic;
    let rules = Rules::of(spec, seed);
    let per_layer = spec.spread_layer_drops();
    let (total, _) = spec.planned_total(None);
    let cap = spec.particles.unwrap_or(u64::MAX);
    let mut source = DropSource::new(None, seed, Placing { spec, periodic });
    let room = total.min(1 << 26) as usize;
    let mut bed = Bed {
        records: Records::with_room(room)?,
        surface: SurfaceTracker::new(lx, ly, d_max, per_layer)?,
        stats: RunStats::default(),
        placed: 0,
        limit: 0,
        progress_total: total,
        total_is_estimate: true,
        stop_height: None,
        stop_covered: true,
    };
    let new_grid = |first: u64| {
        HGrid::new(lx, ly, d_min, d_max, periodic, per_layer).starting_at(first as u32)
    };
    let mut grid = new_grid(0);
    let mut state: Vec<DropState> = Vec::new();
    let mut layers = Vec::with_capacity(sp.layers as usize);
    let mut substrate = 0.0;
    let mut step = 0u64;
    let mut capped = false;
    let (mut pour_s, mut release_s) = (0.0, 0.0);
    for n in 1..=sp.layers {
        // The blade in this layer's frame (the substrate is its floor with melting).
        let blade = sp.blade_um(n) - substrate;
        bed.surface = SurfaceTracker::new(lx, ly, d_max, per_layer)?;
        for (s, st) in bed.records.spheres.iter().zip(&state) {
            if !st.gone {
                bed.surface.add(s.center.x, s.center.y, s.center.z, s.radius)?;
            }
        }
        bed.surface.set_cover(blade + sp.overfill_um);
        let first = bed.placed;
        let layer_cap = (per_layer as f64 * LAYER_CAP_FACTOR + 1000.0) as u64;
        bed.limit = cap.min(first.saturating_add(layer_cap));
        let poured = Instant::now();
        grid = pour(&rules, &mut source, &mut bed, grid, threads, observer)?;
        pour_s += poured.elapsed().as_secs_f64();
        let struck = Instant::now();
        capped = !bed.surface.covered() && bed.placed >= cap;
        memory::reserve(&mut state, (bed.placed - first) as usize, SPHERES)?;
        state.resize(bed.placed as usize, DropState { layer: n, ..DropState::default() });
        let feed_um =
            (first..bed.placed).map(|i| 2.0 * bed.records.spheres[i as usize].radius).collect();

        // The strike-off: only this layer's spheres reach above the blade.
        let mut removed = Vec::new();
        for i in first..bed.placed {
            let s = &bed.records.spheres[i as usize];
            let above = match sp.strike {
                Strike::Top => s.center.z + s.radius > blade,
                Strike::Centre => s.center.z > blade,
            };
            if above {
                grid.remove(i as u32, &s.center, s.radius);
                state[i as usize].gone = true;
                removed.push(i);
            }
        }
        let mut releases = Releases { rules: &rules, grid: &mut grid, state: &mut state, step };
        let released = releases.run(&mut bed, &removed, observer)?;
        step = releases.step;
        release_s += struck.elapsed().as_secs_f64();

        let kept: Vec<Sphere> = (first..bed.placed)
            .filter(|&i| !state[i as usize].gone)
            .map(|i| bed.records.spheres[i as usize])
            .collect();
        let gap = if sp.melt {
            blade
        } else if n == 1 {
            sp.first_gap_um
        } else {
            sp.layer_um
        };
        let solid: f64 = kept.iter().map(sphere_volume).sum::<f64>() / (lx * ly);
        layers.push(LayerRaw {
            layer: n,
            blade_um: sp.blade_um(n),
            substrate_um: substrate,
            gap_um: gap,
            dropped: bed.placed - first,
            removed: removed.len() as u64,
            released,
            kept,
            feed_um,
        });
        if capped || n == sp.layers {
            break;
        }
        if sp.melt {
            // The layer consolidates and leaves the bed: the next is poured on its solid.
            substrate += solid / sp.solid_fraction;
            for st in &mut state[first as usize..] {
                st.gone = true;
            }
            grid = new_grid(bed.placed);
        }
    }
    bed.report(observer);
    let Bed { records: Records { spheres, .. }, mut stats, .. } = bed;
    let mut packing = final_bed(spec, spheres, &state)?;
    stats.heap_bytes = packing.spheres.capacity() * std::mem::size_of::<Sphere>();
    let substrate_um = layers.last().map_or(0.0, |l| l.substrate_um);
    packing.substrate_um = substrate_um;
    #[cfg(any(debug_assertions, test))]
    if let Err(e) = super::validate_spread_packing(&packing, spec.adhesion.as_ref()) {
        panic!("engine bug, invariants broken (seed {seed}):\n{}", e.join("\n"));
    }
    Ok(SpreadRun { packing, layers, substrate_um, capped, stats, pour_s, release_s })
}

fn sphere_volume(s: &Sphere) -> f64 {
    std::f64::consts::PI * 4.0 / 3.0 * s.radius * s.radius * s.radius
}

/// The release loop of one layer (docs/model.md 7.2 step 5).
struct Releases<'a> {
    rules: &'a Rules,
    grid: &'a mut HGrid,
    state: &'a mut [DropState],
    /// Release steps so far in the job.
    step: u64,
}

/// An unsupported sphere waiting for its release: its height's bits (every centre is above
/// the floor, so they order as the heights), then its drop index.
type Waiting = (u64, u64);

impl Releases<'_> {
    /// Releases every sphere that lost its support when `removed` were taken off, lowest
    /// first, until none is left; returns the number of releases.
    fn run(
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

/// The final bed (docs/model.md 7.2): every sphere still in it, in drop order, with its
/// supports renumbered, its contacts counted afresh and its layer.
fn final_bed(
    spec: &JobSpec,
    spheres: Vec<Sphere>,
    state: &[DropState],
) -> Result<Packing, EngineError> {
    let mut index = vec![u32::MAX; spheres.len()];
    let mut kept = Vec::new();
    let mut layer_of = Vec::new();
    for (i, (s, st)) in spheres.iter().zip(state).enumerate() {
        if !st.gone {
            index[i] = kept.len() as u32;
            memory::reserve(&mut kept, 1, SPHERES)?;
            kept.push(*s);
            layer_of.push(st.layer);
        }
    }
    for s in &mut kept {
        for k in &mut s.supports {
            if *k < SUPPORT_WALL0 - 3 {
                *k = index[*k as usize];
            }
        }
        s.contacts = 0;
    }
    let (d_min, d_max) = (spec.psd.d_min(), spec.psd.d_max());
    let periodic = spec.boundary == Boundary::Periodic;
    let mut grid = HGrid::new(spec.lx_um, spec.ly_um, d_min, d_max, periodic, kept.len() as u64);
    let periods =
        if periodic { (spec.lx_um, spec.ly_um) } else { (Real::INFINITY, Real::INFINITY) };
    for i in 0..kept.len() {
        let (c, r) = (kept[i].center, kept[i].radius);
        let near = touching(&grid, c, r, periods);
        for &j in &near {
            kept[j as usize].contacts = kept[j as usize].contacts.saturating_add(1);
        }
        kept[i].contacts = near.len().min(u16::MAX as usize) as u16;
        grid.insert(i as u32, c, r)?;
    }
    let mut packing = Packing::new(spec.lx_um, spec.ly_um, spec.boundary, kept);
    packing.layers = layer_of;
    Ok(packing)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adhesion::BondModel;
    use crate::engine::NoObserver;
    use crate::jobspec::{Adhesion, Limits};
    use crate::packing::{NO_SUPPORT, SUPPORT_FLOOR};

    fn job(json: &str) -> JobSpec {
        JobSpec::from_json(json.as_bytes(), &Limits::default()).unwrap_or_else(|e| panic!("{e}"))
    }

    /// A small spread job of 8 to 16 um spheres in 80 x 80 um.
    fn small(boundary: &str, adhesion: bool, spread: &str) -> JobSpec {
        job(&format!(
            r#"{{"psd":{{"kind":"uniform","min_um":8,"max_um":16}},"box":{{"x_um":80,"y_um":80}},
            "boundary":"{boundary}","adhesion":{adhesion},"spread":{spread}}}"#
        ))
    }

    #[test]
    fn every_layer_keeps_the_invariants_and_stays_below_its_blade() {
        for boundary in ["periodic", "walls"] {
            for adhesion in [false, true] {
                for strike in ["top", "centre"] {
                    for melt in [true, false] {
                        for layers in 1..=3 {
                            let spread = format!(
                                r#"{{"layer_um":20,"layers":{layers},"strike":"{strike}","melt":{melt}}}"#
                            );
                            let spec = small(boundary, adhesion, &spread);
                            // The run validates its final bed (a test build does): after
                            // `layers` layers, every layer in turn.
                            let run = spread_on(&spec, 7, 1, &mut NoObserver).unwrap();
                            let what = format!("{boundary} {adhesion} {strike} {melt} {layers}");
                            assert_eq!(run.stats.anomalies, 0, "{what}");
                            assert_eq!(run.layers.len(), layers, "{what}");
                            let last = run.layers.last().unwrap();
                            for l in &run.layers {
                                assert!(l.dropped > 0 && l.removed > 0, "{what}: {l:?}");
                                assert_eq!(l.dropped, l.removed + l.kept.len() as u64, "{what}");
                            }
                            // Nothing above the blade of its layer, by the strike rule.
                            for (s, &n) in run.packing.spheres.iter().zip(&run.packing.layers) {
                                let blade = run.layers[n as usize - 1].blade_um - last.substrate_um;
                                let h = if strike == "top" {
                                    s.center.z + s.radius
                                } else {
                                    s.center.z
                                };
                                assert!(h <= blade, "{what}: {s:?} above {blade}");
                            }
                            if melt {
                                assert!(run.packing.layers.iter().all(|&n| n as usize == layers));
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_same_layers_on_any_thread_count() {
        let spec = small("periodic", true, r#"{"layer_um":20,"layers":3,"melt":false}"#);
        let one = spread_on(&spec, 3, 1, &mut NoObserver).unwrap();
        let two = spread_on(&spec, 3, 2, &mut NoObserver).unwrap();
        assert_eq!(one.packing.spheres, two.packing.spheres);
        assert_eq!(one.layers, two.layers);
        assert!(one.layers.iter().any(|l| l.released > 0), "the case releases spheres");
    }

    #[test]
    fn with_top_on_a_flat_plate_no_kept_sphere_is_larger_than_the_gap() {
        // A gap of 12 um for 8 to 16 um spheres: every larger sphere is struck off.
        let spec = small("periodic", false, r#"{"layer_um":12}"#);
        let run = spread_on(&spec, 5, 1, &mut NoObserver).unwrap();
        let l = &run.layers[0];
        assert!(!l.kept.is_empty());
        assert!(l.kept.iter().all(|s| 2.0 * s.radius <= 12.0), "{:?}", l.kept);
        assert!(l.feed_um.iter().any(|&d| d > 12.0), "the feed holds larger ones");
    }

    #[test]
    fn the_gap_follows_the_recurrence_with_melting() {
        let spec = small("periodic", true, r#"{"layer_um":20,"layers":4,"solid_fraction":0.9}"#);
        let run = spread_on(&spec, 11, 1, &mut NoObserver).unwrap();
        let area = 80.0 * 80.0;
        for w in run.layers.windows(2) {
            let solid = w[0].kept.iter().map(sphere_volume).sum::<f64>() / area;
            let phi = solid / w[0].gap_um;
            let expected = 20.0 + (1.0 - phi / 0.9) * w[0].gap_um;
            assert!(
                (w[1].gap_um - expected).abs() < 1e-9 * expected,
                "{} vs {expected}",
                w[1].gap_um
            );
            assert!((w[1].substrate_um - (w[0].substrate_um + solid / 0.9)).abs() < 1e-9);
        }
    }

    #[test]
    fn the_particles_cap_ends_the_job_early() {
        let mut spec = small("periodic", false, r#"{"layer_um":20,"layers":5}"#);
        spec.particles = Some(150);
        let run = spread_on(&spec, 1, 1, &mut NoObserver).unwrap();
        assert!(run.capped);
        assert_eq!(run.layers.iter().map(|l| l.dropped).sum::<u64>(), 150);
        assert!(run.layers.len() < 5);
    }

    /// A sphere of radius 1 um at `(x, y, z)`.
    fn ball(x: Real, y: Real, z: Real, rest: RestKind, supports: [u32; 3]) -> Sphere {
        Sphere { center: Vec3::new(x, y, z), radius: 1.0, rest, supports, contacts: 0 }
    }

    /// Takes `remove` out of the bed `spheres` (20 x 20 um, periodic) and runs the release
    /// loop; the bed after it, and the releases.
    fn release(
        spheres: Vec<Sphere>,
        remove: &[u64],
        adhesion: Option<Adhesion>,
    ) -> (Vec<Sphere>, u64) {
        let rules = Rules {
            lx: 20.0,
            ly: 20.0,
            boundary: Boundary::Periodic,
            adhesion: adhesion.map(|a| (BondModel::new(&a), a.bond_threshold)),
            seed: 1,
        };
        let n = spheres.len();
        let mut grid = HGrid::new(20.0, 20.0, 2.0, 2.0, true, n as u64);
        for (i, s) in spheres.iter().enumerate() {
            grid.insert(i as u32, s.center, s.radius).unwrap();
        }
        let mut state = vec![DropState { layer: 1, ..DropState::default() }; n];
        for &i in remove {
            let s = &spheres[i as usize];
            grid.remove(i as u32, &s.center, s.radius);
            state[i as usize].gone = true;
        }
        let mut bed = Bed {
            records: Records { spheres, contacts: vec![0; n] },
            surface: SurfaceTracker::new(20.0, 20.0, 2.0, 1).unwrap(),
            stats: RunStats::default(),
            placed: n as u64,
            limit: n as u64,
            progress_total: n as u64,
            total_is_estimate: false,
            stop_height: None,
            stop_covered: false,
        };
        let mut r = Releases { rules: &rules, grid: &mut grid, state: &mut state, step: 0 };
        let released = r.run(&mut bed, remove, &mut NoObserver).unwrap();
        (bed.records.spheres, released)
    }

    /// Three spheres on the floor around `(10, 10)`, each touching the next, and a fourth on
    /// top of them (resting on three).
    fn pyramid() -> Vec<Sphere> {
        let h = (3.0 as Real).sqrt();
        let f = |x, y| ball(x, y, 1.0, RestKind::Floor, [SUPPORT_FLOOR, NO_SUPPORT, NO_SUPPORT]);
        let top_z = 1.0 + (8.0 as Real / 3.0).sqrt();
        vec![
            f(9.0, 10.0 - h / 3.0),
            f(11.0, 10.0 - h / 3.0),
            f(10.0, 10.0 + 2.0 * h / 3.0),
            ball(10.0, 10.0, top_z, RestKind::Three, [0, 1, 2]),
        ]
    }

    #[test]
    fn a_sphere_whose_support_was_removed_is_released_and_rests_lower() {
        let before = pyramid();
        let (after, released) = release(before.clone(), &[2], None);
        assert_eq!(released, 1);
        let (old, new) = (before[3], after[3]);
        assert!(new.center.z < old.center.z, "{new:?}");
        assert_ne!(new.supports, old.supports);
        assert!(!new.supports.contains(&2), "{new:?}");
        // Its neighbours on the floor did not move.
        assert_eq!(&after[..2], &before[..2]);
    }

    #[test]
    fn a_stuck_sphere_keeps_its_place_while_its_remaining_contacts_hold_it() {
        // Two spheres on the floor, touching; a third stuck on both.
        let f = |x| ball(x, 10.0, 1.0, RestKind::Floor, [SUPPORT_FLOOR, NO_SUPPORT, NO_SUPPORT]);
        let stuck =
            ball(10.0, 10.0, 1.0 + (3.0 as Real).sqrt(), RestKind::Stuck, [0, 1, NO_SUPPORT]);
        let bed = vec![f(9.0), f(11.0), stuck];
        let a = Adhesion {
            hamaker_j: 1e-19,
            gap_nm: 100.0,
            density_kg_m3: 8000.0,
            bond_threshold: 1.0,
        };
        let bo = BondModel::new(&a).bond_number(1.0, 1.0);
        assert!(bo > 1.0, "one contact holds a 2 um sphere: Bo = {bo}");
        let (after, released) = release(bed.clone(), &[0], Some(a));
        assert_eq!((released, after[2]), (0, bed[2]), "held by its other contact");
        // When one contact cannot hold it, it goes.
        let weak = Adhesion { bond_threshold: 1.5 * bo, ..a };
        let (after, released) = release(bed.clone(), &[0], Some(weak));
        assert_eq!(released, 1);
        assert!(after[2].center.z < bed[2].center.z);
    }
}
