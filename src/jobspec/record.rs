//! The job as given, for a run directory's `job.json`: a validated [`JobSpec`] turned back into
//! its wire form ([`JobRequest`]), with the seed it ran with, so that `powderbed export` and
//! `powderbed figures` can work on a finished run without rerunning it.
//!
//! The `psd` object is the one the job stated (kept by the distribution, see
//! `SizeDistribution::stated`), so it reads back to the same distribution bit for bit.
//! Adhesion is written with every parameter explicit (a job that said `true` records the
//! defaults it ran with), and so is `spread`; the analysis parameters as given.

use super::{
    AdhesionParams, AdhesionRequest, AnalysisRequest, BoxRequest, JobRequest, JobSpec,
    SpreadRequest,
};
use crate::jobspec::PsdRequest;
use crate::psd::{Basis, Bin, SizeDistribution};

/// Bins of the table that stands for a distribution built in code (no stated `psd`).
const FALLBACK_BINS: usize = 100;

impl JobSpec {
    /// This job in its wire form, with `seed` as its seed: `JobSpec::from_request` of the
    /// result gives back this spec (with `seed: Some(seed)`).
    pub fn to_request(&self, seed: u64) -> JobRequest {
        let analysis = self.analysis;
        let analysis = (analysis.bin_um.is_some()
            || analysis.segment_um.is_some()
            || analysis.profile_y_um.is_some())
        .then_some(AnalysisRequest {
            bin_um: analysis.bin_um,
            segment_um: analysis.segment_um,
            profile_y_um: analysis.profile_y_um,
        });
        JobRequest {
            psd: psd_request(&self.psd),
            bed: BoxRequest { x_um: self.lx_um, y_um: self.ly_um, z_um: self.layer_height_um },
            particles: self.particles,
            boundary: Some(self.boundary),
            adhesion: Some(match self.adhesion {
                None => AdhesionRequest::Enabled(false),
                Some(a) => AdhesionRequest::Params(AdhesionParams {
                    enabled: None,
                    hamaker_j: Some(a.hamaker_j),
                    gap_nm: Some(a.gap_nm),
                    density_kg_m3: Some(a.density_kg_m3),
                    bond_threshold: Some(a.bond_threshold),
                }),
            }),
            seed: Some(seed),
            analysis,
            drops: self.drops.clone(),
            // Every field explicit, as the job ran (a default `overfill_um` is the d_max of
            // its distribution).
            spread: self.spread.map(|sp| SpreadRequest {
                layer_um: sp.layer_um,
                layers: Some(u64::from(sp.layers)),
                first_gap_um: Some(sp.first_gap_um),
                strike: Some(sp.strike),
                melt: Some(sp.melt),
                solid_fraction: Some(sp.solid_fraction),
                overfill_um: Some(sp.overfill_um),
            }),
        }
    }
}

/// The stated `psd`; for a distribution built in code, a monodisperse request or a number
/// table of [`FALLBACK_BINS`] equal bins from its CDF (close to, not equal to, the original).
fn psd_request(d: &SizeDistribution) -> PsdRequest {
    if let Some(req) = d.stated().and_then(|v| serde_json::from_value(v.clone()).ok()) {
        return req;
    }
    if d.is_monodisperse() {
        return PsdRequest::Monodisperse { diameter_um: d.d_min(), basis: None };
    }
    let (lo, hi) = (d.d_min(), d.d_max());
    let w = (hi - lo) / FALLBACK_BINS as f64;
    let bins = (0..FALLBACK_BINS)
        .map(|k| {
            let a = lo + w * k as f64;
            let b = if k + 1 == FALLBACK_BINS { hi } else { a + w };
            Bin { min_um: a, max_um: b, fraction: d.number_cdf(b) - d.number_cdf(a) }
        })
        .collect();
    PsdRequest::Table { bins, basis: Some(Basis::Number) }
}
