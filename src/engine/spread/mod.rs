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
//!
//! Files: this one, the layer loop (pour, strike-off, melting) and its results; `releases`,
//! the release loop of one layer and the rule of what still holds; `final_bed`, the spheres
//! left at the end, renumbered and counted afresh.

mod final_bed;
mod releases;
#[cfg(test)]
mod tests;

use super::bed::{Bed, Records, SPHERES};
use super::deposition::pour;
use super::descent::Rules;
use super::drops::{DropSource, Placing};
use super::grid::HGrid;
use super::surface::SurfaceTracker;
use super::{EngineError, Observer, RunStats};
use crate::jobspec::{JobSpec, Strike};
use crate::memory;
use crate::packing::{Boundary, Packing, Sphere};
use final_bed::final_bed;
use releases::Releases;
use std::time::Instant;

/// A layer's pour drops at most this many times its estimated count (and 1000 more), so a
/// pour that never covers (it cannot happen with spheres that rest) still ends.
const LAYER_CAP_FACTOR: f64 = 10.0;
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
    /// Spheres the strike-off removed.
    pub removed: u64,
    /// Releases (a sphere released twice counts twice).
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
    /// Statistics of the pours and releases (not part of the result).
    pub stats: RunStats,
    /// Wall-clock seconds of the pours and of the strike-offs with their releases, over
    /// all layers (`bench --case spread-904L`); not part of the result.
    pub pour_s: f64,
    /// Wall-clock seconds of the strike-offs and their releases.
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

/// The volume of a sphere, cubic micrometres.
fn sphere_volume(s: &Sphere) -> f64 {
    std::f64::consts::PI * 4.0 / 3.0 * s.radius * s.radius * s.radius
}
