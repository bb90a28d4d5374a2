//! The bed a job will build, bounded before it exists: how many spheres (and which field
//! says so), how high, and the least its largest sphere can be (what the default bins and
//! cubes follow).

use super::footprint::saturate;
use crate::jobspec::{Drop, JobSpec};
use crate::packing::BedGeometry;

/// The loosest bed a job can build: ballistic deposition (every sphere sticks where it first
/// touches) settles at a packing fraction near 0.15 (docs/model.md 6); with margin.
pub const PHI_MIN_ADHESIVE: f64 = 0.1;
/// The loosest bed without adhesion: sequential deposition settles near 0.58 in the bulk; a
/// layer a few spheres thick, walls and the rough top lower its mean, never below this.
pub const PHI_MIN: f64 = 0.3;
/// A layer-height job places at most this many times its estimated count (estimated at a
/// packing fraction of 0.6; random close packing is 0.64, and a looser bed needs fewer).
pub const HEIGHT_JOB_SPHERES: f64 = 1.25;
/// The packing's largest diameter is at least the diameter below which all of `n` draws
/// fall with this chance: the default bin width and cube edge follow the largest sphere, and
/// the estimate sizes them for this one rather than for `d_min` (which a job of many spheres
/// reaches as its largest only by a miracle, and which made sparse beds of fine powders look
/// a million times too large).
pub const SMALL_DRAWS_CHANCE: f64 = 1e-9;
/// The densest a bed can settle (random close packing, with margin): a layer-height job
/// places at least its count at this fraction over the loosest bed's.
const PHI_MAX: f64 = 0.64;

/// The bed of a job, bounded.
pub(super) struct BoundedBed {
    /// The box, the sizes, the sphere count and the height bound.
    pub bed: BedGeometry,
    /// The field the sphere count comes from (`/particles`, `/drops`, `/spread/layers` or
    /// `/box/z_um`).
    pub count_pointer: &'static str,
    /// The least the packing's largest diameter can be, micrometres, in `[d_min, d_max]`.
    pub d_least: f64,
}

/// The bed `spec` builds, run with `drops` if given (they fix the count and may hold
/// smaller diameters than the distribution).
pub(super) fn bounded_bed(spec: &JobSpec, drops: Option<&[Drop]>) -> BoundedBed {
    let (mut d_min, mut d_max) = (spec.psd.d_min(), spec.psd.d_max());
    let mut mean_volume = spec.psd.mean_volume_um3();
    let estimate = spec.estimated_spheres();
    let phi_min = if spec.adhesion.is_some() { PHI_MIN_ADHESIVE } else { PHI_MIN };
    let (spheres, count_pointer) = match (drops, spec.particles) {
        (Some(ds), _) => {
            for d in ds {
                d_min = d_min.min(d.diameter_um);
                d_max = d_max.max(d.diameter_um);
            }
            mean_volume = d_max * d_max * d_max * std::f64::consts::PI / 6.0;
            (ds.len() as u64, "/drops")
        }
        (None, Some(n)) if n <= estimate => (n, "/particles"),
        (None, cap) if spec.spread.is_some() => {
            let n = saturate(estimate as f64 * HEIGHT_JOB_SPHERES);
            (cap.map_or(n, |cap| n.min(cap)), "/spread/layers")
        }
        _ => (saturate(estimate as f64 * HEIGHT_JOB_SPHERES), "/box/z_um"),
    };
    let least_count = match count_pointer {
        "/box/z_um" => estimate as f64 * phi_min / PHI_MAX,
        _ => spheres as f64,
    };
    let d_least = d_max_least(spec, drops, least_count).clamp(d_min, d_max);
    let area = spec.lx_um * spec.ly_um;
    let from_count = spheres as f64 * mean_volume / (phi_min * area) + 3.0 * d_max;
    let height_um = match (spec.spread, spec.layer_height_um) {
        (Some(sp), _) => {
            let top = sp.first_gap_um + f64::from(sp.layers.saturating_sub(1)) * sp.layer_um;
            from_count.min(top + d_max)
        }
        (None, Some(z)) if drops.is_none() => from_count.min(1.1 * z + 2.0 * d_max),
        _ => from_count,
    };
    let bed = BedGeometry {
        lx: spec.lx_um,
        ly: spec.ly_um,
        d_min,
        d_max,
        boundary: spec.boundary,
        spheres,
        height_um,
    };
    BoundedBed { bed, count_pointer, d_least }
}

/// The least the largest diameter of a job's packing can be (with [`SMALL_DRAWS_CHANCE`]),
/// micrometres: the largest drop with drops, else the distribution's quantile at
/// `SMALL_DRAWS_CHANCE^(1 / n)` for at least `n` draws.
fn d_max_least(spec: &JobSpec, drops: Option<&[Drop]>, n: f64) -> f64 {
    match drops {
        Some(ds) => ds.iter().map(|d| d.diameter_um).fold(spec.psd.d_min(), f64::max),
        None => spec.psd.quantile(SMALL_DRAWS_CHANCE.powf(1.0 / n.max(1.0))),
    }
}
