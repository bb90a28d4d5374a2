//! The job specification: the wire format (`JobRequest`, serde, in `request.rs`), its JSON
//! Schema (`schema.rs`), and the validated domain value (`JobSpec`) the engine runs.
//! A job is read in three steps, each reporting every problem at once with a JSON pointer
//! to its field: JSON (`SpecError::Malformed` when it is not), its shape against the
//! schema (`shape.rs`: unknown, missing or mistyped fields, the simple ranges), and its
//! values (`validate.rs`: the rules across fields); the last two are `SpecError::Invalid`.
//! `drops.rs` reads an explicit list of drops from CSV the same way.
//!
//! Entry points: `JobSpec::from_json` (bytes to spec), `JobSpec::from_value` (parsed JSON)
//! and `JobSpec::from_request` (an already deserialised request, values only).
//!
//! Defaults: boundary periodic; adhesion off unless asked for, then `DEFAULT_HAMAKER_J`,
//! `DEFAULT_GAP_NM`, `DEFAULT_DENSITY_KG_M3`, `DEFAULT_BOND_THRESHOLD`; psd basis volume;
//! analysis parameters left to the analysis (`None`).

mod drops;
mod error;
#[cfg(test)]
mod mixture_tests;
mod record;
mod request;
mod schema;
mod shape;
#[cfg(test)]
pub(crate) mod tests;
mod validate;

/// The deployment's limits, which validation checks the counts against (`crate::limits`).
pub use crate::limits::{DEFAULT_MAX_PARTICLES, Limits};
pub use drops::{DROPS_HEADER, Drop, MAX_REPORTED_PROBLEMS, job_for_drops, read_drops_csv};
pub use error::SpecError;
pub use request::*;
pub use schema::job_json_schema;
pub use shape::check_shape;
pub use validate::{FieldError, ValidationErrors};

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

/// How the blade strikes off a spread layer (docs/model.md 7.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Strike {
    /// Every sphere whose top `z + r` is above the blade is removed (the default).
    #[default]
    Top,
    /// Every sphere whose centre is above the blade is removed (rain-and-rake models).
    Centre,
}

impl Strike {
    /// The name used in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Strike::Top => "top",
            Strike::Centre => "centre",
        }
    }
}

/// A spread job's layers (docs/model.md 7), every default resolved. Lengths in
/// micrometres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spread {
    /// `t`, the platform step per layer: `> 0`.
    pub layer_um: f64,
    /// `k`, the number of layers: `>= 1`.
    pub layers: u32,
    /// `g1`, the first layer's gap above the floor: `> 0` (default `t`).
    pub first_gap_um: f64,
    /// Which spheres the blade takes off.
    pub strike: Strike,
    /// Consolidate each layer before the next (default `true`).
    pub melt: bool,
    /// `rho_s`, the consolidated layer's density relative to the solid, in `(0, 1]`.
    pub solid_fraction: f64,
    /// How far above the blade the pour must reach everywhere: `>= 0` (default `d_max`).
    pub overfill_um: f64,
}

impl Spread {
    /// The blade's height in layer `n` (from 1), in the bed's frame: `g1 + (n - 1) t`.
    pub fn blade_um(&self, n: u32) -> f64 {
        self.first_gap_um + f64::from(n - 1) * self.layer_um
    }
}

/// A validated job: every field in range, every size positive and finite.
#[derive(Clone, Debug)]
pub struct JobSpec {
    /// The size distribution, sampled by number.
    pub psd: SizeDistribution,
    /// Domain size along x and y, micrometres; periodic: each `> 4 d_max`.
    pub lx_um: f64,
    /// Domain size along y, micrometres.
    pub ly_um: f64,
    /// Stop when the mean surface height reaches this (micrometres), if given.
    pub layer_height_um: Option<f64>,
    /// Stop after this many spheres, if given. At least one of the two stops is set.
    pub particles: Option<u64>,
    /// The lateral boundary.
    pub boundary: Boundary,
    /// `None`: no adhesion.
    pub adhesion: Option<Adhesion>,
    /// The seed the job named; `None` means draw one and record it.
    pub seed: Option<u64>,
    /// The analysis's parameters.
    pub analysis: AnalysisParams,
    /// Explicit drops the job carries, in order (each checked against the distribution's
    /// `d_max` and the box); `None`: sample from `psd`. They fix the sphere count.
    pub drops: Option<Vec<Drop>>,
    /// Spread layers instead of one poured bed (docs/model.md 7); then `layer_height_um` and
    /// `drops` are `None`, and `particles`, if given, caps the drops of the whole job.
    pub spread: Option<Spread>,
}

impl JobSpec {
    /// Parses and validates a job sent as JSON: `Malformed` if it is not JSON, else every
    /// problem of its shape and values (`from_value`).
    pub fn from_json(bytes: &[u8], limits: &Limits) -> Result<JobSpec, SpecError> {
        let value = parse_json(bytes)?;
        JobSpec::from_value(&value, limits).map_err(SpecError::Invalid)
    }

    /// Validates a parsed job: its shape against the job's JSON Schema (`check_shape`), and
    /// its values (`from_request`) whenever it can be deserialised, so that a wrong type in
    /// one field and a bad value in another are reported together. A value problem at a
    /// pointer the shape check already named is left out (the same range, said once).
    pub fn from_value(
        value: &serde_json::Value,
        limits: &Limits,
    ) -> Result<JobSpec, ValidationErrors> {
        let mut problems = check_shape(value);
        match serde_path_to_error::deserialize::<_, JobRequest>(value) {
            Ok(req) => match JobSpec::from_request(&req, limits) {
                Ok(spec) if problems.is_empty() => return Ok(spec),
                Ok(_) => {}
                Err(e) => {
                    for f in e.0 {
                        if !problems.iter().any(|p| p.pointer == f.pointer) {
                            problems.push(f);
                        }
                    }
                }
            },
            // The schema is looser than serde nowhere it allows (`tests`), so a failure here
            // comes with shape problems; if it ever did not, serde's is the problem.
            Err(e) if problems.is_empty() => {
                let (pointer, detail) = error::located(&e);
                problems.push(FieldError { pointer, detail });
            }
            Err(_) => {}
        }
        Err(ValidationErrors::capped(problems))
    }

    /// The number of spheres the job will drop: `particles` if given; otherwise the count
    /// that fills `Lx Ly z` at solid fraction `PACKING_FRACTION_ESTIMATE`,
    /// `ceil(0.6 Lx Ly z / mean_volume)`; the smaller of the two when both are given (the job
    /// stops at whichever comes first); the number of drops when it has drops. At least 1;
    /// saturates at `u64::MAX`.
    pub fn estimated_spheres(&self) -> u64 {
        self.planned_total(None).0
    }

    /// The total a job's progress counts towards, and whether it is an estimate: with
    /// drops (`drops`, else the job's own), their number, exact; else
    /// [`JobSpec::estimated_spheres`], an estimate when the layer height gives it (a height
    /// job, or a count larger than the height is expected to need). The one place the total
    /// is decided: the service records it at submission and the engine reports it.
    pub fn planned_total(&self, drops: Option<&[Drop]>) -> (u64, bool) {
        if let Some(d) = drops.or(self.drops.as_deref()) {
            return ((d.len() as u64).max(1), false);
        }
        if let Some(sp) = self.spread {
            let n = self.spread_layer_drops().saturating_mul(u64::from(sp.layers));
            return (self.particles.map_or(n, |cap| n.min(cap)).max(1), true);
        }
        let (n, from_count) = estimate_spheres(
            &self.psd,
            self.lx_um,
            self.ly_um,
            self.layer_height_um,
            self.particles,
        );
        (n, !from_count)
    }
}

impl JobSpec {
    /// The drops one spread layer needs, about (`1` for a poured job): the gap it fills
    /// (towards `t rho_s / phi` with melting), the overfill and a diameter, at a packing
    /// fraction of [`SPREAD_PHI_ESTIMATE`]. It sizes the engine's structures, the progress
    /// total and the memory budget; the pour itself stops by its rule, not by this.
    pub fn spread_layer_drops(&self) -> u64 {
        let Some(sp) = self.spread else { return 1 };
        let d_max = self.psd.d_max();
        let gap = if sp.melt {
            (sp.layer_um * sp.solid_fraction / SPREAD_PHI_ESTIMATE).max(sp.first_gap_um)
        } else {
            sp.layer_um.max(sp.first_gap_um)
        };
        let depth = gap + sp.overfill_um + d_max;
        let n = SPREAD_PHI_ESTIMATE * self.lx_um * self.ly_um * depth / self.psd.mean_volume_um3();
        if n.is_finite() { (n.ceil() as u64).max(1) } else { u64::MAX }
    }
}

/// The packing fraction that the estimate of a spread layer's drops assumes: a struck layer
/// is looser than a poured bed (docs/model.md 7.3), and the overfill looser still.
pub const SPREAD_PHI_ESTIMATE: f64 = 0.5;

/// The first step of reading a job: its bytes as JSON (`SpecError::Malformed` if they are
/// not: a syntax error, a truncated document, a number out of range, trailing characters).
pub fn parse_json(bytes: &[u8]) -> Result<serde_json::Value, SpecError> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value: serde_json::Value =
        serde_path_to_error::deserialize(&mut de).map_err(SpecError::malformed)?;
    // serde_json leaves trailing characters to `end`.
    de.end()
        .map_err(|e| SpecError::Malformed { pointer: String::new(), message: e.to_string() })?;
    Ok(value)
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
