//! The wire format of a job: what a client sends (JSON), parsed with serde and checked by
//! `validate.rs` into a `JobSpec`. Every object denies unknown fields; every optional field
//! is omitted when serialising, so a request echoes back as it came (with its defaults
//! still implicit). `schema.rs` describes the same format as JSON Schema.

use super::{Boundary, Drop, Strike};
use crate::psd::{Basis, Bin, CurvePoint};
use serde::{Deserialize, Deserializer, Serialize};

/// A job as sent by a client.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobRequest {
    /// The particle size distribution.
    pub psd: PsdRequest,
    /// The domain (`"box"` on the wire).
    #[serde(rename = "box")]
    pub bed: BoxRequest,
    /// Number of spheres to drop; at least one of this, `box.z_um` and `drops` is required.
    #[serde(default, deserialize_with = "integer", skip_serializing_if = "Option::is_none")]
    pub particles: Option<u64>,
    /// Lateral boundary; default periodic.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boundary: Option<Boundary>,
    /// Adhesion: absent, `null` or `false` for none, `true` for the defaults, or an object.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adhesion: Option<AdhesionRequest>,
    /// Seed of the job's generator; absent: the service draws one and records it.
    #[serde(default, deserialize_with = "integer", skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Analysis parameters, each optional.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub analysis: Option<AnalysisRequest>,
    /// Explicit drops, in order, instead of sampling (the command line's `--drops`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drops: Option<Vec<Drop>>,
    /// Spread layers with a recoater instead of one poured bed (docs/model.md 7).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spread: Option<SpreadRequest>,
}

/// `spread`: the layers a recoater spreads (docs/model.md 7.1), micrometres; each absent
/// field takes its default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpreadRequest {
    /// `t`, the platform step per layer.
    pub layer_um: f64,
    /// `k`, the number of layers (default 1).
    #[serde(default, deserialize_with = "integer", skip_serializing_if = "Option::is_none")]
    pub layers: Option<u64>,
    /// The first layer's gap above the floor (default `layer_um`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_gap_um: Option<f64>,
    /// `top` (default) or `centre`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strike: Option<Strike>,
    /// Consolidate each layer before the next (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub melt: Option<bool>,
    /// The consolidated layer's density relative to the solid, in (0, 1] (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solid_fraction: Option<f64>,
    /// How far above the blade the pour reaches everywhere (default d_max).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub overfill_um: Option<f64>,
}

/// An optional `u64` written as JSON Schema's `integer`: `10` or `10.0` (an integral
/// number), as the schema, which the shape check enforces first, allows.
fn integer<'de, D: Deserializer<'de>>(de: D) -> Result<Option<u64>, D::Error> {
    use serde::de::Error;
    let Some(n) = Option::<serde_json::Number>::deserialize(de)? else { return Ok(None) };
    if let Some(u) = n.as_u64() {
        return Ok(Some(u));
    }
    match n.as_f64() {
        // Below 2^64 and integral: exact as a u64.
        Some(f) if f.fract() == 0.0 && (0.0..1.8446744073709552e19).contains(&f) => {
            Ok(Some(f as u64))
        }
        _ => Err(D::Error::custom(format!("expected a non-negative integer, not {n}"))),
    }
}

/// A size distribution, tagged by `kind`. Sizes in micrometres; `basis` (default volume)
/// says what the fractions, percentiles or density count (ignored by `monodisperse`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum PsdRequest {
    /// Every sphere the same size.
    Monodisperse {
        /// The diameter, micrometres.
        diameter_um: f64,
        /// What the fractions, percentiles or density count (default volume).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        basis: Option<Basis>,
    },
    /// Uniform in diameter between two bounds.
    Uniform {
        /// Smallest diameter, micrometres.
        min_um: f64,
        /// Largest diameter, micrometres.
        max_um: f64,
        /// What the fractions, percentiles or density count (default volume).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        basis: Option<Basis>,
    },
    /// Normal in diameter, truncated.
    Normal {
        /// Mean of the untruncated normal, micrometres.
        mean_um: f64,
        /// Its standard deviation, micrometres.
        std_um: f64,
        /// Lower truncation, micrometres.
        min_um: f64,
        /// Upper truncation, micrometres.
        max_um: f64,
        /// What the fractions, percentiles or density count (default volume).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        basis: Option<Basis>,
    },
    /// Lognormal in diameter, truncated.
    Lognormal {
        /// Median of the untruncated lognormal, micrometres.
        median_um: f64,
        /// Standard deviation of `ln d`.
        sigma: f64,
        /// Lower truncation, micrometres (defaulted when absent).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        min_um: Option<f64>,
        /// Upper truncation, micrometres (defaulted when absent).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max_um: Option<f64>,
        /// What the fractions, percentiles or density count (default volume).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        basis: Option<Basis>,
    },
    /// A lognormal fitted to three percentiles.
    Percentiles {
        /// Diameter at 10 %, micrometres.
        d10_um: f64,
        /// Diameter at 50 %, micrometres.
        d50_um: f64,
        /// Diameter at 90 %, micrometres.
        d90_um: f64,
        /// Lower truncation, micrometres (defaulted when absent).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        min_um: Option<f64>,
        /// Upper truncation, micrometres (defaulted when absent).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max_um: Option<f64>,
        /// What the fractions, percentiles or density count (default volume).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        basis: Option<Basis>,
    },
    /// A table of bins and their fractions.
    Table {
        /// The bins, by increasing diameter.
        bins: Vec<Bin>,
        /// What the fractions, percentiles or density count (default volume).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        basis: Option<Basis>,
    },
    /// A cumulative curve, piecewise linear.
    Cumulative {
        /// The curve's points, by increasing diameter.
        points: Vec<CurvePoint>,
        /// What the fractions, percentiles or density count (default volume).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        basis: Option<Basis>,
    },
    /// A blend: each component any other kind, its fraction on the mixture's `basis`.
    Mixture {
        /// The components, at least one, at most `psd::MAX_MIXTURE_COMPONENTS`.
        components: Vec<MixtureComponent>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        /// What the fractions are fractions of; `volume` when absent.
        basis: Option<Basis>,
    },
}

/// One component of a `mixture`: its fraction of the blend on the mixture's basis, in
/// `[0, 1]` (the fractions sum to 1), and its own distribution (not a mixture).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixtureComponent {
    /// The component's share on the mixture's basis, in `[0, 1]`; the shares sum to 1 within 1e-6.
    pub fraction: f64,
    /// The component's own distribution: any kind but `mixture`.
    pub psd: PsdRequest,
}

impl PsdRequest {
    /// Every `kind`, in the order of the enum.
    pub const KINDS: [&'static str; 8] = [
        "monodisperse",
        "uniform",
        "normal",
        "lognormal",
        "percentiles",
        "table",
        "cumulative",
        "mixture",
    ];

    /// The basis the request states, or the default (volume).
    pub fn basis(&self) -> Basis {
        match self {
            PsdRequest::Monodisperse { basis, .. }
            | PsdRequest::Uniform { basis, .. }
            | PsdRequest::Normal { basis, .. }
            | PsdRequest::Lognormal { basis, .. }
            | PsdRequest::Percentiles { basis, .. }
            | PsdRequest::Table { basis, .. }
            | PsdRequest::Cumulative { basis, .. }
            | PsdRequest::Mixture { basis, .. } => basis.unwrap_or_default(),
        }
    }
}

/// The domain, micrometres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxRequest {
    /// Domain size along x, micrometres.
    pub x_um: f64,
    /// Domain size along y, micrometres.
    pub y_um: f64,
    /// Layer height to fill (stop when the mean surface height reaches it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z_um: Option<f64>,
}

/// `adhesion`: a flag or an object of optional parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum AdhesionRequest {
    /// `true`: adhesion with every default; `false`: none.
    Enabled(bool),
    /// An object of parameters, each optional.
    Params(AdhesionParams),
}

/// Adhesion parameters; each absent one takes its default (`jobspec::DEFAULT_*`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdhesionParams {
    /// Default true: an object switches adhesion on unless it says otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub enabled: Option<bool>,
    /// Hamaker constant, J.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hamaker_j: Option<f64>,
    /// Surface gap of the force law, nanometres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap_nm: Option<f64>,
    /// Particle density, kg/m^3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_kg_m3: Option<f64>,
    /// Sum of Bond numbers at which a sphere sticks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bond_threshold: Option<f64>,
}

/// Written by hand rather than `untagged` so that a mistake inside the object is reported
/// as itself (an unknown field, a wrong type) instead of "matched no variant".
impl<'de> Deserialize<'de> for AdhesionRequest {
    fn deserialize<D: Deserializer<'de>>(de: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = AdhesionRequest;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("true, false or an object of adhesion parameters")
            }
            fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<Self::Value, E> {
                Ok(AdhesionRequest::Enabled(v))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<Self::Value, A::Error> {
                let de = serde::de::value::MapAccessDeserializer::new(map);
                AdhesionParams::deserialize(de).map(AdhesionRequest::Params)
            }
        }
        de.deserialize_any(Visitor)
    }
}

/// Analysis parameters, micrometres; each absent one takes the bed's default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisRequest {
    /// Profile bin width, micrometres (default `d_max / 4`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bin_um: Option<f64>,
    /// Segment cube edge, micrometres (default `4 d_max`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segment_um: Option<f64>,
    /// The `y` of the reported row of segments, micrometres (default `Ly / 2`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile_y_um: Option<f64>,
}
