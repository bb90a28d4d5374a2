//! What a job would be, before it is submitted: its problems (exactly those a submission
//! would be refused for, each with its JSON pointer), its size distribution's number and
//! volume curves, and the estimate of its size, memory and run time. The web page's form
//! asks for this as the user types (`POST /processes/deposition/preview`), so the page holds
//! no second copy of the model: the curves come from [`crate::psd`], the estimate from
//! [`crate::budget::Footprint`], the problems from [`crate::job::admit_job`]'s checks.
//!
//! Cheap by construction: one parse, the distribution tabulated (twice: alone, so its curves
//! show while other fields are still wrong, and in the job), the footprint's closed forms.

use crate::budget::Footprint;
use crate::jobspec::{FieldError, JobSpec, Limits, PsdRequest, SpecError};
use crate::psd::SizeDistribution;
use serde::Serialize;

/// Spheres per second of a whole job (deposition, analysis and files) on one worker, used to
/// turn the estimated work into seconds: the service's measured 1,000,000-sphere job took
/// 9.5 s on the 2-core development machine (docs/service.md, "Measured"), rounded down.
/// Beds of very unequal sizes run slower (docs/performance.md: 32,000 spheres/s at a size
/// ratio of 20), so the estimate is a guide, not a promise.
pub const REFERENCE_SPHERES_PER_S: f64 = 100_000.0;
/// Points of each curve, evenly spaced in diameter from `d_min` to `d_max`.
pub const CURVE_POINTS: usize = 121;

/// The preview of one job.
#[derive(Clone, Debug, Serialize)]
pub struct Preview {
    /// No problems: `POST /jobs` would accept the job (queue and shutdown aside).
    pub valid: bool,
    /// Every problem, as a 422 (or, for JSON of the wrong shape, a 400) would list it.
    pub problems: Vec<FieldError>,
    /// The size distribution, when `psd` is valid on its own.
    pub psd: Option<PsdCurves>,
    /// Size, memory and time, when the job is valid apart from the memory and work limits.
    pub estimate: Option<Estimate>,
}

/// Cumulative curves of a distribution on both bases, in percent.
#[derive(Clone, Debug, Serialize)]
pub struct PsdCurves {
    /// Smallest and largest diameter a draw can give, micrometres.
    pub d_min_um: f64,
    pub d_max_um: f64,
    /// Number-weighted mean diameter, micrometres.
    pub mean_diameter_um: f64,
    /// The diameters of the curves' points, micrometres (`CURVE_POINTS`, increasing).
    pub d_um: Vec<f64>,
    /// Percent of the spheres, by number, at or below each diameter.
    pub number_pct: Vec<f64>,
    /// Percent of the volume (the mass) in spheres at or below each diameter.
    pub volume_pct: Vec<f64>,
    pub number: Quantiles,
    pub volume: Quantiles,
}

/// d10, d50, d90 on one basis, micrometres.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Quantiles {
    pub d10_um: f64,
    pub d50_um: f64,
    pub d90_um: f64,
}

/// The job's size and cost, estimated from the job alone (`budget`).
#[derive(Clone, Debug, Serialize)]
pub struct Estimate {
    /// Spheres the job will drop (the status document's `total`).
    pub spheres: u64,
    /// Whether `spheres` is estimated (a layer height) rather than counted.
    pub spheres_is_estimate: bool,
    /// Upper bound of the peak memory of the job's processes, bytes, and the limit.
    pub peak_memory_bytes: u64,
    pub memory_limit_bytes: u64,
    /// The work in sphere depositions (the spheres and the profiles' cost).
    pub work_spheres: f64,
    /// `work_spheres / reference_spheres_per_s`.
    pub seconds: f64,
    pub reference_spheres_per_s: f64,
}

/// The preview of the job in `bytes`; `Err` only when `bytes` are not JSON at all (the
/// service's 400, as for a submission).
pub fn preview(bytes: &[u8], limits: &Limits) -> Result<Preview, SpecError> {
    let value: serde_json::Value = serde_json::from_slice(bytes)
        .map_err(|e| SpecError::Malformed { pointer: String::new(), message: e.to_string() })?;
    let psd = value
        .get("psd")
        .and_then(|v| serde_json::from_value::<PsdRequest>(v.clone()).ok())
        .and_then(|r| r.to_distribution().ok())
        .map(|d| curves(&d));
    let (problems, estimate) = match JobSpec::from_json(bytes, limits) {
        Ok(spec) => {
            let fp = Footprint::of(&spec, spec.drops.as_deref());
            let problems = fp.check(limits).err().map_or_else(Vec::new, |e| e.0);
            let spheres = spec.estimated_spheres();
            let work = fp.work_spheres();
            let estimate = Estimate {
                spheres,
                spheres_is_estimate: spec.particles != Some(spheres),
                peak_memory_bytes: fp.peak_bytes(limits.figures),
                memory_limit_bytes: limits.max_memory_bytes,
                work_spheres: work,
                seconds: work / REFERENCE_SPHERES_PER_S,
                reference_spheres_per_s: REFERENCE_SPHERES_PER_S,
            };
            (problems, Some(estimate))
        }
        Err(SpecError::Malformed { pointer, message }) => {
            (vec![FieldError { pointer, detail: message }], None)
        }
        Err(SpecError::Invalid(v)) => (v.0, None),
    };
    Ok(Preview { valid: problems.is_empty(), problems, psd, estimate })
}

/// The curves and quantiles of `d`.
pub fn curves(d: &SizeDistribution) -> PsdCurves {
    let (mut lo, mut hi) = (d.d_min(), d.d_max());
    if hi <= lo {
        // Monodisperse: one step, in the middle of a +-10% window (as the `psd` figure).
        (lo, hi) = (lo * 0.9, lo * 1.1);
    }
    let n = CURVE_POINTS - 1;
    let d_um: Vec<f64> =
        (0..=n).map(|k| if k == n { hi } else { lo + (hi - lo) * k as f64 / n as f64 }).collect();
    let pct = |v: f64| (100.0 * v).clamp(0.0, 100.0);
    PsdCurves {
        d_min_um: d.d_min(),
        d_max_um: d.d_max(),
        mean_diameter_um: d.mean_diameter_um(),
        number_pct: d_um.iter().map(|x| pct(d.number_cdf(*x))).collect(),
        volume_pct: d_um.iter().map(|x| pct(d.volume_cdf(*x))).collect(),
        d_um,
        number: Quantiles {
            d10_um: d.quantile(0.1),
            d50_um: d.quantile(0.5),
            d90_um: d.quantile(0.9),
        },
        volume: Quantiles {
            d10_um: volume_quantile(d, 0.1),
            d50_um: volume_quantile(d, 0.5),
            d90_um: volume_quantile(d, 0.9),
        },
    }
}

/// The diameter below which the fraction `p` of the volume lies, by bisection of the
/// (nondecreasing) volume CDF over `[d_min, d_max]` to 1e-12 of the range.
fn volume_quantile(d: &SizeDistribution, p: f64) -> f64 {
    let (mut lo, mut hi) = (d.d_min(), d.d_max());
    if hi <= lo {
        return lo;
    }
    for _ in 0..48 {
        let mid = 0.5 * (lo + hi);
        if d.volume_cdf(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    const PRESET: &str = include_str!("../configs/jobs/paper-904L-16um.json");

    #[test]
    fn a_preset_is_valid_with_its_curves_and_an_estimate() {
        let p = preview(PRESET.as_bytes(), &Limits::default()).unwrap();
        assert!(p.valid, "{:?}", p.problems);
        let c = p.psd.expect("curves");
        assert_eq!(c.d_um.len(), CURVE_POINTS);
        assert_eq!((c.d_um[0], c.d_um[CURVE_POINTS - 1]), (1.0, 16.0));
        assert_eq!(c.number_pct[CURVE_POINTS - 1], 100.0);
        assert!(c.number_pct.windows(2).all(|w| w[0] <= w[1]));
        let spec = JobSpec::from_json(PRESET.as_bytes(), &Limits::default()).unwrap();
        // The quantiles are the distribution's (the cut at 16 um pulls the volume median
        // below the untruncated 7.9); by number the spheres are smaller.
        approx::assert_abs_diff_eq!(spec.psd.volume_cdf(c.volume.d50_um), 0.5, epsilon = 1e-9);
        approx::assert_abs_diff_eq!(spec.psd.number_cdf(c.number.d90_um), 0.9, epsilon = 1e-9);
        assert!(c.volume.d50_um < 7.9 && c.volume.d50_um > 7.0, "{}", c.volume.d50_um);
        assert!(c.number.d50_um < c.volume.d50_um);
        let e = p.estimate.expect("estimate");
        assert_eq!(e.spheres, spec.estimated_spheres());
        assert!(e.spheres_is_estimate, "a layer-height job");
        assert_eq!(e.seconds, e.work_spheres / REFERENCE_SPHERES_PER_S);
        assert!(e.peak_memory_bytes > 0 && e.peak_memory_bytes < e.memory_limit_bytes);
    }

    #[test]
    fn problems_name_their_fields_and_the_curves_survive_a_bad_box() {
        let job = r#"{"psd":{"kind":"uniform","min_um":5,"max_um":10},"box":{"x_um":-1,"y_um":200},"particles":10}"#;
        let p = preview(job.as_bytes(), &Limits::default()).unwrap();
        assert!(!p.valid);
        assert_eq!(
            p.problems.iter().map(|e| e.pointer.as_str()).collect::<Vec<_>>(),
            ["/box/x_um"]
        );
        assert!(p.psd.is_some() && p.estimate.is_none());
        // The wrong shape is a problem with its pointer too, not an error of the preview.
        let job = r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":200,"y_um":200},"particles":10,"colour":1}"#;
        let p = preview(job.as_bytes(), &Limits::default()).unwrap();
        assert_eq!(p.problems[0].pointer, "/colour");
        assert!(p.psd.is_some());
        // Bounds in the wrong order: no curves.
        let job = r#"{"psd":{"kind":"uniform","min_um":10,"max_um":5},"box":{"x_um":200,"y_um":200},"particles":10}"#;
        let p = preview(job.as_bytes(), &Limits::default()).unwrap();
        assert_eq!(p.problems[0].pointer, "/psd/min_um");
        assert!(p.psd.is_none());
        assert!(preview(b"{not json", &Limits::default()).is_err());
    }

    #[test]
    fn a_job_over_the_memory_limit_is_a_problem_with_an_estimate() {
        let job = r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":2000,"y_um":2000},"particles":1000000}"#;
        let limits = Limits { max_memory_bytes: 50_000_000, ..Limits::default() };
        let p = preview(job.as_bytes(), &limits).unwrap();
        assert_eq!(p.problems[0].pointer, "/particles");
        let e = p.estimate.unwrap();
        assert!(e.peak_memory_bytes > e.memory_limit_bytes);
        assert_eq!(e.spheres, 1_000_000);
        assert!(!e.spheres_is_estimate);
    }
}
