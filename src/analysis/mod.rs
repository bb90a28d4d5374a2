//! Bed analysis (docs/model.md 5): the surface, bulk and apparent porosity, porosity profiles along
//! z and x, the paper's segment grid, coordination numbers and rest kinds of a [`Packing`].
//!
//! [`analyse`] is the one entry point; it returns an [`Analysis`], a plain serialisable value
//! whose field names are part of the public JSON. Every pass is linear: each sphere touches
//! only the columns, bins and cubes it overlaps, so the cost is `O(N + bins + cells)`.
//!
//! Files, one idea each: `slab_volume` (a ball between two parallel planes, the exact kernel),
//! `ball_cut` (a ball cut by an x slab and a z plane, for the x profile), `surface`, `bulk`,
//! `bins` (profile bin edges), `profile_z`, `profile_x`, `segments`, `contacts`, `sizes`, and
//! `footprint` (the memory and work of an analysis, estimated before the bed exists).
//!
//! Degenerate beds never panic: an empty bed has `H = 0`, no bulk, empty profiles and grid.

mod ball_cut;
mod bins;
mod bulk;
mod contacts;
mod footprint;
mod layers;
mod profile_x;
mod profile_z;
mod segments;
mod sizes;
mod slab_volume;
mod surface;
#[cfg(test)]
mod tests;

pub use ball_cut::sphere_slab_below_volume;
pub use bins::{XBin, ZBin};
pub use contacts::Coordination;
pub use footprint::{AnalysisFootprint, footprint};
pub use layers::{
    LAYER_COLUMNS, LayerRow, SpreadSummary, measure_layers, summarise_layers, volume_percentiles,
};
pub use segments::Segments;
pub use sizes::Sizes;
pub use slab_volume::{ball_volume, cap_volume, sphere_slab_volume};
pub use surface::Surface;

use crate::jobspec::AnalysisParams;
use crate::math::Real;
use crate::memory::OutOfMemory;
use crate::packing::{Boundary, Packing, RestKind};
use serde::{Deserialize, Serialize};

/// A profile's last bin is dropped when it is narrower than this fraction of the bin width:
/// such a bin is an artefact of round-off in `extent / bin` (e.g. `10 / 0.1`), holds no
/// material worth a figure and would divide by a near-zero volume.
pub const BIN_SLIVER_REL: Real = 1e-9;

/// Default profile bin width, as a fraction of `d_max` (docs/model.md 5: `d_max / 4`).
pub const DEFAULT_BIN_PER_DMAX: Real = 0.25;
/// Default segment cube edge, as a multiple of `d_max` (docs/model.md 5: `4 d_max`).
pub const DEFAULT_SEGMENT_PER_DMAX: Real = 4.0;

/// Lateral size of the domain, micrometres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoxUm {
    /// Along x.
    pub x: f64,
    /// Along y.
    pub y: f64,
}

/// Number of spheres of each rest kind (docs/model.md 3, 5).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RestCounts {
    /// Resting on the floor.
    pub floor: u64,
    /// On three supports (spheres or walls).
    pub three: u64,
    /// Stuck by adhesion.
    pub stuck: u64,
    /// On two supports, held by adhesion.
    pub two: u64,
    /// At the bottom of one sphere, held by adhesion.
    pub hang: u64,
}

impl RestCounts {
    /// Counts in [`RestKind::ALL`] order, as [`Packing::rest_counts`] returns them.
    pub fn from_array(c: [u64; 5]) -> Self {
        let at = |k: RestKind| c[k as usize];
        RestCounts {
            floor: at(RestKind::Floor),
            three: at(RestKind::Three),
            stuck: at(RestKind::Stuck),
            two: at(RestKind::Two),
            hang: at(RestKind::Hang),
        }
    }
}

/// Everything docs/model.md 5 reports about a bed. Lengths in micrometres; porosity and packing
/// fraction are dimensionless in `[0, 1]` (a bin can exceed this range only through round-off).
#[derive(Clone, Debug, Serialize)]
pub struct Analysis {
    /// Number of spheres.
    pub particles: u64,
    /// The lateral boundary of the bed.
    pub boundary: Boundary,
    /// The box, micrometres.
    pub box_um: BoxUm,
    /// Largest and smallest diameter (0 for an empty bed).
    pub d_max_um: f64,
    /// Smallest diameter (0 for an empty bed).
    pub d_min_um: f64,
    /// Number- and volume-weighted mean diameters.
    #[serde(flatten)]
    pub sizes: Sizes,
    /// Column surface: its mean height `H` and roughness `s_H`.
    pub surface: Surface,
    /// The bulk slab `[2 d_max, H - 2 d_max - 2 s_H]`; `None` when it is empty.
    pub bulk_slab_um: Option<[f64; 2]>,
    /// `1 - phi` in the bulk slab from exact sphere-slab volumes; `None` when the slab is empty.
    pub porosity_bulk: Option<f64>,
    /// `phi = 1 - porosity_bulk` in the bulk slab; `None` when the slab is empty.
    pub packing_fraction_bulk: Option<f64>,
    /// `1 - phi` over `0 <= z <= H`, exact volumes; `None` when `H = 0` (empty bed).
    pub porosity_apparent: Option<f64>,
    /// The profile bin width actually used.
    pub bin_um: f64,
    /// Porosity in z bins from 0 up to the top of the highest sphere; the last bin may be
    /// narrower (its true edges are reported).
    pub profile_z: Vec<ZBin>,
    /// Porosity in x bins over `[0, Lx)`, each bin the box `x_lo..x_hi` by `0..Ly` by `0..H`.
    pub profile_x: Vec<XBin>,
    /// The paper's cube grid.
    pub segments: Segments,
    /// Coordination numbers from the engine's `contacts` counts.
    #[serde(flatten)]
    pub coordination: Coordination,
    /// Spheres of each rest kind.
    pub rest_counts: RestCounts,
}

/// Analyses a bed (docs/model.md 5). Parameters left `None` take the defaults above; a bin width or
/// segment edge that is not positive and finite yields empty profiles or an empty grid.
/// Every array whose size the job decides (columns, bins, cubes) is allocated fallibly:
/// [`OutOfMemory`] instead of an abort when the machine refuses it.
pub fn try_analyse(packing: &Packing, params: &AnalysisParams) -> Result<Analysis, OutOfMemory> {
    let spheres = &packing.spheres;
    let area = packing.lx * packing.ly;
    // Three passes over the spheres, each computing every figure that depends only on the
    // ones before it; each figure adds its terms in sphere order, as one pass of its own would.
    // 1. Sizes, the top of the bed, rest kinds.
    let mut sums = sizes::SizeSums::default();
    let mut top = 0.0f64;
    let mut rest = [0u64; 5];
    for s in spheres {
        sums.add(s.radius);
        top = top.max(s.center.z + s.radius);
        rest[s.rest as usize] += 1;
    }
    let sizes = sums.finish();
    let d_max = sizes.d_max;
    let bin = params.bin_um.unwrap_or(DEFAULT_BIN_PER_DMAX * d_max);
    let edge = params.segment_um.unwrap_or(DEFAULT_SEGMENT_PER_DMAX * d_max);
    let profile_y = params.profile_y_um.unwrap_or(packing.ly / 2.0);

    // 2. The surface (it needs `d_max`) and the z profile (the top).
    let mut columns = surface::SurfaceColumns::new(packing, d_max)?;
    let mut pz = profile_z::ProfileZ::new(bin, top, area)?;
    for s in spheres {
        columns.add(s);
        pz.add(s);
    }
    let surface = columns.finish();
    let h = surface.height_mean_um;
    let slab = bulk::bulk_slab(d_max, h, surface.roughness_um);

    // 3. Everything measured against the surface: bulk and apparent fractions, the x
    //    profile, the segment cubes, coordination in the bulk.
    let mut bulk = slab.map(|[lo, hi]| bulk::SlabSolid::new(lo, hi));
    let mut apparent = (h > 0.0).then(|| bulk::SlabSolid::new(0.0, h));
    let mut px = profile_x::ProfileX::new(packing, bin, h)?;
    let mut cubes = segments::SegmentCubes::new(packing, edge, h)?;
    let mut coordination = contacts::CoordinationCounts::new(slab);
    for s in spheres {
        if let Some(b) = &mut bulk {
            b.add(s);
        }
        if let Some(a) = &mut apparent {
            a.add(s);
        }
        px.add(s);
        cubes.add(s);
        coordination.add(s);
    }
    let phi_bulk = bulk.map(|b| b.fraction(area));
    let phi_apparent = apparent.map(|a| a.fraction(area));

    Ok(Analysis {
        particles: spheres.len() as u64,
        boundary: packing.boundary,
        box_um: BoxUm { x: packing.lx, y: packing.ly },
        d_max_um: d_max,
        d_min_um: sizes.d_min,
        sizes,
        surface,
        bulk_slab_um: slab,
        porosity_bulk: phi_bulk.map(|p| 1.0 - p),
        packing_fraction_bulk: phi_bulk,
        porosity_apparent: phi_apparent.map(|p| 1.0 - p),
        bin_um: bin,
        profile_z: pz.finish()?,
        profile_x: px.finish()?,
        segments: cubes.finish(profile_y),
        coordination: coordination.finish(),
        rest_counts: RestCounts::from_array(rest),
    })
}

/// [`try_analyse`] for beds known to fit (tests, examples, the benchmark).
///
/// Panics when an allocation is refused.
pub fn analyse(packing: &Packing, params: &AnalysisParams) -> Analysis {
    try_analyse(packing, params).unwrap_or_else(|e| panic!("{e}"))
}
