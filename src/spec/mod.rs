//! The job specification: the wire format (`JobRequest`, serde) and the validated domain
//! value (`JobSpec`) the engine runs. Validation returns every problem at once, each with a
//! JSON pointer to its field.

mod request;
mod validate;

pub use request::*;
pub use validate::{FieldError, Limits, ValidationErrors};

use crate::psd::SizeDistribution;
use serde::{Deserialize, Serialize};

/// Lateral boundary of the bed (MODEL.md 1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Boundary {
    /// The bed repeats in x and y (minimum image).
    #[default]
    Periodic,
    /// Four frictionless, non-adhesive vertical planes at `x = 0, Lx`, `y = 0, Ly`.
    Walls,
}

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
