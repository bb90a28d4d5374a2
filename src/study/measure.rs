//! What a study measures: headline figures of `summary.json` (`export::Summary`), by the
//! names that file gives them. Timings are left out (they are not a property of the bed, and
//! a study must equal its jobs run one by one, to the bit).

use crate::export::Summary;

/// A figure of a job's summary that a study can average over its seeds.
#[derive(Clone, Copy, Debug)]
pub struct Measure {
    /// Its name in `summary.json` (`spread.phi_last` for a field of the summary's `spread`).
    pub name: &'static str,
    /// Its value in a summary; `None` when the summary has it `null` or absent.
    pub get: fn(&Summary) -> Option<f64>,
}

/// Every measure, in `summary.json`'s order.
pub const MEASURES: [Measure; 18] = [
    Measure { name: "particles", get: |s| Some(s.particles as f64) },
    Measure { name: "d_max_um", get: |s| Some(s.d_max_um) },
    Measure { name: "d_min_um", get: |s| Some(s.d_min_um) },
    Measure { name: "d_mean_number_um", get: |s| Some(s.d_mean_number_um) },
    Measure { name: "d_mean_volume_um", get: |s| Some(s.d_mean_volume_um) },
    Measure { name: "packing_fraction_bulk", get: |s| s.packing_fraction_bulk },
    Measure { name: "porosity_bulk", get: |s| s.porosity_bulk },
    Measure { name: "porosity_apparent", get: |s| s.porosity_apparent },
    Measure { name: "surface_height_mean_um", get: |s| Some(s.surface_height_mean_um) },
    Measure { name: "surface_roughness_um", get: |s| Some(s.surface_roughness_um) },
    Measure { name: "segments_mean_porosity", get: |s| s.segments_mean_porosity },
    Measure { name: "coordination_mean", get: |s| Some(s.coordination_mean) },
    Measure { name: "coordination_bulk", get: |s| s.coordination_bulk },
    Measure { name: "substrate_um", get: |s| s.substrate_um },
    Measure { name: "spread.phi_last", get: |s| s.spread.as_ref().map(|p| p.phi_last) },
    Measure { name: "spread.gap_last_um", get: |s| s.spread.as_ref().map(|p| p.gap_last_um) },
    Measure {
        name: "spread.gap_limit_um",
        get: |s| s.spread.as_ref().and_then(|p| p.gap_limit_um),
    },
    Measure {
        name: "spread.layers_to_95pct",
        get: |s| s.spread.as_ref().and_then(|p| p.layers_to_95pct).map(f64::from),
    },
];

/// The measures of a study that names none: the porosities, the coordination, the surface
/// height and its roughness.
pub const DEFAULT_MEASURES: [&str; 6] = [
    "porosity_bulk",
    "porosity_apparent",
    "segments_mean_porosity",
    "coordination_mean",
    "surface_height_mean_um",
    "surface_roughness_um",
];

impl Measure {
    /// The measure named `name`.
    pub fn named(name: &str) -> Option<Measure> {
        MEASURES.into_iter().find(|m| m.name == name)
    }

    /// Every name, comma-separated (for messages).
    pub fn names() -> String {
        MEASURES.map(|m| m.name).join(", ")
    }
}

/// One job's values of a study's measures, in the study's order (`Study::measures`): what
/// the planner needs of a finished job, and what a service stores beside it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Measured(pub Vec<Option<f64>>);

impl Measured {
    /// The values of `measures` in `summary`.
    pub fn of(summary: &Summary, measures: &[Measure]) -> Measured {
        Measured(measures.iter().map(|m| (m.get)(summary)).collect())
    }
}
