//! The job specification: the wire format (`JobRequest`, serde, in `request.rs`), its JSON
//! Schema (`schema.rs`), and the validated domain value (`JobSpec`) the engine runs.
//! Validation (`validate.rs`) returns every problem at once, each with a JSON pointer to its
//! field; `drops.rs` reads an explicit list of drops from CSV the same way.
//!
//! Entry points: `JobSpec::from_json` (bytes to spec: `SpecError::Malformed` for bad JSON or
//! shape, `SpecError::Invalid` for bad values) and `JobSpec::from_request` (an already
//! parsed request).
//!
//! Defaults: boundary periodic; adhesion off unless asked for, then `DEFAULT_HAMAKER_J`,
//! `DEFAULT_GAP_NM`, `DEFAULT_DENSITY_KG_M3`, `DEFAULT_BOND_THRESHOLD`; psd basis volume;
//! analysis parameters left to the analysis (`None`).

mod drops;
mod error;
mod record;
mod request;
mod schema;
#[cfg(test)]
pub(crate) mod tests;
mod validate;

pub use drops::{DROPS_HEADER, Drop, MAX_REPORTED_PROBLEMS, read_drops_csv};
pub use error::SpecError;
pub use request::*;
pub use schema::job_json_schema;
pub use validate::{DEFAULT_MAX_PARTICLES, FieldError, Limits, ValidationErrors};

pub use crate::packing::Boundary;
use crate::psd::SizeDistribution;
use serde::{Deserialize, Serialize};

/// Default Hamaker constant, J (paper: 1e-20 to 1e-18).
pub const DEFAULT_HAMAKER_J: f64 = 1e-19;
/// Default surface gap of the force law, nanometres: calibrated against the seed paper's
/// table at `DEFAULT_HAMAKER_J` (the gap that brings the 904L and Co212-F presets closest to the
/// paper's computed porosities, 53% and 42%); the sweep, its score and every assumption are in
/// `docs/validation.md`.
pub const DEFAULT_GAP_NM: f64 = 100.0;
/// Default particle density, kg/m^3 (a steel or nickel alloy).
pub const DEFAULT_DENSITY_KG_M3: f64 = 8000.0;
/// Default sum of Bond numbers at which a sphere sticks.
pub const DEFAULT_BOND_THRESHOLD: f64 = 1.0;
/// Solid fraction assumed when estimating the spheres a layer height needs. Sequential
/// deposition without friction settles near 0.58 and random close packing is 0.64; the
/// estimate only sizes limits and progress bars, so a round value between them serves.
pub const PACKING_FRACTION_ESTIMATE: f64 = 0.6;

/// Van der Waals adhesion parameters, SI except where the name says otherwise.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adhesion {
    /// Hamaker constant, J (paper: 1e-20 to 1e-18).
    pub hamaker_j: f64,
    /// Surface gap `h` in the force law, nanometres (paper: 1 to 100).
    pub gap_nm: f64,
    /// Particle density, kg/m^3 (mass of the falling sphere).
    pub density_kg_m3: f64,
    /// A sphere sticks when the sum of the Bond numbers of its contacts reaches this.
    pub bond_threshold: f64,
}

/// Analysis parameters; `None` takes the documented default for the bed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AnalysisParams {
    /// Profile bin width, micrometres (default `d_max / 4`).
    pub bin_um: Option<f64>,
    /// Segment cube edge, micrometres (default `4 d_max`).
    pub segment_um: Option<f64>,
    /// The `y` of the row of segments whose x-profile is reported (default `Ly / 2`).
    pub profile_y_um: Option<f64>,
}

/// A validated job: every field in range, every size positive and finite.
#[derive(Clone, Debug)]
pub struct JobSpec {
    /// The size distribution, sampled by number.
    pub psd: SizeDistribution,
    /// Domain size along x and y, micrometres; periodic: each `> 4 d_max`.
    pub lx_um: f64,
    pub ly_um: f64,
    /// Stop when the mean surface height reaches this (micrometres), if given.
    pub layer_height_um: Option<f64>,
    /// Stop after this many spheres, if given. At least one of the two stops is set.
    pub particles: Option<u64>,
    pub boundary: Boundary,
    /// `None`: no adhesion.
    pub adhesion: Option<Adhesion>,
    /// The seed the job named; `None` means draw one and record it.
    pub seed: Option<u64>,
    pub analysis: AnalysisParams,
}

impl JobSpec {
    /// Parses and validates a job sent as JSON.
    pub fn from_json(bytes: &[u8], limits: &Limits) -> Result<JobSpec, SpecError> {
        let mut de = serde_json::Deserializer::from_slice(bytes);
        let req: JobRequest =
            serde_path_to_error::deserialize(&mut de).map_err(SpecError::malformed)?;
        // serde_json leaves trailing characters to `end`.
        de.end()
            .map_err(|e| SpecError::Malformed { pointer: String::new(), message: e.to_string() })?;
        JobSpec::from_request(&req, limits).map_err(SpecError::Invalid)
    }

    /// The number of spheres the job will drop: `particles` if given; otherwise the count
    /// that fills `Lx Ly z` at solid fraction `PACKING_FRACTION_ESTIMATE`,
    /// `ceil(0.6 Lx Ly z / mean_volume)`; the smaller of the two when both are given (the job
    /// stops at whichever comes first). At least 1; saturates at `u64::MAX`.
    pub fn estimated_spheres(&self) -> u64 {
        estimate_spheres(&self.psd, self.lx_um, self.ly_um, self.layer_height_um, self.particles).0
    }
}

/// `estimated_spheres` for parts of a spec, and whether the count (rather than the height)
/// gave it.
pub(crate) fn estimate_spheres(
    psd: &SizeDistribution,
    lx: f64,
    ly: f64,
    z: Option<f64>,
    particles: Option<u64>,
) -> (u64, bool) {
    let from_height = z.map(|z| {
        let n = (PACKING_FRACTION_ESTIMATE * lx * ly * z / psd.mean_volume_um3()).ceil();
        // `as` saturates: an overflowing or NaN estimate becomes u64::MAX or 0.
        if n.is_nan() { u64::MAX } else { (n as u64).max(1) }
    });
    match (particles, from_height) {
        (Some(n), Some(h)) if h < n => (h, false),
        (Some(n), _) => (n, true),
        (None, Some(h)) => (h, false),
        (None, None) => (1, true),
    }
}
