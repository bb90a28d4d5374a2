//! The run summary: the headline figures of a job, small enough to list and compare.

use crate::analysis::{Analysis, BoxUm, RestCounts, SpreadSummary};
use crate::packing::Boundary;
use serde::{Deserialize, Serialize};

/// Headline figures of one run. Lengths in micrometres; field names are public JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The crate version that built the packing (`CARGO_PKG_VERSION`).
    pub engine_version: String,
    /// The generator seed the job ran with (as named or as drawn).
    pub seed: u64,
    /// Number of spheres.
    pub particles: u64,
    /// The lateral boundary.
    pub boundary: Boundary,
    /// The box, micrometres.
    pub box_um: BoxUm,
    /// Largest diameter, micrometres.
    pub d_max_um: f64,
    /// Smallest diameter, micrometres.
    pub d_min_um: f64,
    /// Number-weighted mean diameter (`D[1,0]`), micrometres.
    pub d_mean_number_um: f64,
    /// Volume-weighted mean diameter (`D[4,3]`), micrometres.
    pub d_mean_volume_um: f64,
    /// Bulk figures; `null` when the bulk slab is empty (a layer thinner than `4 d_max + 2 s_H`).
    pub packing_fraction_bulk: Option<f64>,
    /// `1 - phi` in the bulk slab.
    pub porosity_bulk: Option<f64>,
    /// The bulk slab `[z_lo, z_hi]`, micrometres.
    pub bulk_slab_um: Option<[f64; 2]>,
    /// Porosity of `0 <= z <= H`; `null` for an empty bed.
    pub porosity_apparent: Option<f64>,
    /// Mean surface height `H`, micrometres.
    pub surface_height_mean_um: f64,
    /// Surface roughness `s_H`, micrometres.
    pub surface_roughness_um: f64,
    /// Mean porosity of the paper's segment cubes; `null` when no whole cube fits.
    pub segments_mean_porosity: Option<f64>,
    /// Mean coordination number over all spheres.
    pub coordination_mean: f64,
    /// Mean coordination number in the bulk slab; `null` when it is empty.
    pub coordination_bulk: Option<f64>,
    /// Spheres of each rest kind.
    pub rest_counts: RestCounts,
    /// Wall-clock seconds of the deposition.
    pub elapsed_s: f64,
    /// Where the job's time went, wall-clock seconds by phase.
    pub timings_s: Timings,
    /// `particles / elapsed_s`; `null` when `elapsed_s` is not positive.
    pub spheres_per_s: Option<f64>,
    /// A spread bed's substrate in the machine's frame, micrometres: every `z` of the
    /// packing is measured from it (docs/model.md 7.2). Absent for a poured bed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub substrate_um: Option<f64>,
    /// A spread job's layers in brief (`layers.json` has them all). Absent for a poured bed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spread: Option<SpreadSummary>,
}

/// Wall-clock seconds of a job's phases.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Dropping the spheres (the engine).
    pub deposition: f64,
    /// Porosity, surface, profiles, segments, coordination.
    pub analysis: f64,
    /// Writing the result files (every file of the run directory but `summary.json`).
    pub write: f64,
}

impl Summary {
    /// The summary of an analysed run; `timings_s.write` is filled in by the writer.
    pub fn new(analysis: &Analysis, seed: u64, elapsed_s: f64, analysis_s: f64) -> Summary {
        let a = analysis;
        Summary {
            engine_version: env!("CARGO_PKG_VERSION").to_string(),
            seed,
            particles: a.particles,
            boundary: a.boundary,
            box_um: a.box_um,
            d_max_um: a.d_max_um,
            d_min_um: a.d_min_um,
            d_mean_number_um: a.sizes.d_mean_number_um,
            d_mean_volume_um: a.sizes.d_mean_volume_um,
            packing_fraction_bulk: a.packing_fraction_bulk,
            porosity_bulk: a.porosity_bulk,
            bulk_slab_um: a.bulk_slab_um,
            porosity_apparent: a.porosity_apparent,
            surface_height_mean_um: a.surface.height_mean_um,
            surface_roughness_um: a.surface.roughness_um,
            segments_mean_porosity: a.segments.mean_porosity,
            coordination_mean: a.coordination.coordination_mean,
            coordination_bulk: a.coordination.coordination_bulk,
            rest_counts: a.rest_counts,
            elapsed_s,
            timings_s: Timings { deposition: elapsed_s, analysis: analysis_s, write: 0.0 },
            spheres_per_s: (elapsed_s > 0.0).then(|| a.particles as f64 / elapsed_s),
            substrate_um: None,
            spread: None,
        }
    }
}
