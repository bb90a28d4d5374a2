//! Validation of a `JobRequest` into a `JobSpec`: every problem found at once, each located
//! by a JSON pointer to its field (RFC 6901), so a client can fix them all in one go.

use super::drops::{DropBed, check_drop};
use super::request::{AdhesionRequest, JobRequest, MixtureComponent, PsdRequest, SpreadRequest};
use super::schema::MAX_LAYERS;
use super::{
    Adhesion, AnalysisParams, Boundary, DEFAULT_BOND_THRESHOLD, DEFAULT_DENSITY_KG_M3,
    DEFAULT_GAP_NM, DEFAULT_HAMAKER_J, JobSpec, Spread, estimate_spheres,
};
use crate::limits::Limits;
use crate::math::Brief;
use crate::psd::{Basis, ParamError, SizeDistribution, mixture_problems};

/// One problem with the job, located by a JSON pointer (RFC 6901).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct FieldError {
    /// The field, as a JSON pointer (RFC 6901); empty for the whole job.
    pub pointer: String,
    /// What is wrong with it, a sentence.
    pub detail: String,
}

/// Every problem found in a job. Displays one problem per line as `/pointer: sentence`
/// (a problem with the whole job shows the sentence alone).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}", render(.0))]
pub struct ValidationErrors(pub Vec<FieldError>);

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.pointer.is_empty() {
            f.write_str(&self.detail)
        } else {
            write!(f, "{}: {}", self.pointer, self.detail)
        }
    }
}

fn render(errors: &[FieldError]) -> String {
    let lines: Vec<String> = errors.iter().map(ToString::to_string).collect();
    lines.join("\n")
}

impl ValidationErrors {
    /// `problems` in the order of the job's fields (psd, box, particles, boundary, adhesion,
    /// seed, analysis, drops; elements by index), at most `MAX_REPORTED_PROBLEMS` of them
    /// and a last line counting the rest.
    pub fn capped(mut problems: Vec<FieldError>) -> ValidationErrors {
        problems.sort_by_cached_key(|e| order_key(&e.pointer));
        let max = super::drops::MAX_REPORTED_PROBLEMS;
        if problems.len() > max {
            let rest = problems.split_off(max);
            let field = rest[0].pointer.split('/').take(2).collect::<Vec<_>>().join("/");
            problems.push(FieldError {
                pointer: field,
                detail: format!("and {} more problems not listed", rest.len()),
            });
        }
        ValidationErrors(problems)
    }

    /// Whether some problem is at exactly `pointer`.
    pub fn has(&self, pointer: &str) -> bool {
        self.0.iter().any(|e| e.pointer == pointer)
    }
    /// The pointers, in the order found.
    pub fn pointers(&self) -> Vec<&str> {
        self.0.iter().map(|e| e.pointer.as_str()).collect()
    }
}

/// Sort key of a pointer: its top-level field by the order of the job's fields, then each
/// segment, indices by number.
fn order_key(pointer: &str) -> Vec<(usize, u64, String)> {
    const FIELDS: [&str; 9] =
        ["psd", "box", "particles", "boundary", "adhesion", "seed", "analysis", "drops", "spread"];
    pointer
        .split('/')
        .skip(1)
        .enumerate()
        .map(|(depth, seg)| {
            let rank = if depth == 0 {
                FIELDS.iter().position(|f| *f == seg).unwrap_or(FIELDS.len())
            } else {
                0
            };
            let index = seg.parse::<u64>().unwrap_or(u64::MAX);
            (rank, index, seg.to_string())
        })
        .collect()
}

/// Collects problems.
#[derive(Default)]
pub(crate) struct Problems(pub Vec<FieldError>);

impl Problems {
    pub fn push(&mut self, pointer: impl Into<String>, detail: impl Into<String>) {
        self.0.push(FieldError { pointer: pointer.into(), detail: detail.into() });
    }
    /// Checks `v > 0` and finite.
    pub fn positive(&mut self, pointer: &str, v: f64) -> bool {
        self.check(pointer, v, v > 0.0, "must be positive")
    }
    /// Problems so far.
    pub fn len(&self) -> usize {
        self.0.len()
    }
    fn check(&mut self, pointer: &str, v: f64, ok: bool, what: &str) -> bool {
        if !v.is_finite() {
            self.push(pointer, "must be a finite number");
            false
        } else if !ok {
            self.push(pointer, format!("{what} (got {})", Brief(v)));
            false
        } else {
            true
        }
    }
    pub fn into_result<T>(self, value: impl FnOnce() -> T) -> Result<T, ValidationErrors> {
        if self.0.is_empty() { Ok(value()) } else { Err(ValidationErrors(self.0)) }
    }
}

fn psd(req: &PsdRequest, p: &mut Problems) -> Option<SizeDistribution> {
    distribution(req)
        .map_err(|errs: Vec<ParamError>| {
            for e in errs {
                let pointer = if e.field.is_empty() {
                    "/psd".to_string()
                } else {
                    format!("/psd/{}", e.field)
                };
                p.push(pointer, e.detail);
            }
        })
        .ok()
}

/// The distribution of a `psd` object, or its problems with fields relative to it (a
/// mixture's components' under `components/K/psd/`), each kept with the JSON it was stated in
/// so the run directory can record the job as given (`JobSpec::to_request`).
fn distribution(req: &PsdRequest) -> Result<SizeDistribution, Vec<ParamError>> {
    let basis = req.basis();
    let r = match *req {
        PsdRequest::Monodisperse { diameter_um, .. } => {
            SizeDistribution::try_monodisperse(diameter_um)
        }
        PsdRequest::Uniform { min_um, max_um, .. } => {
            SizeDistribution::uniform(min_um, max_um, basis)
        }
        PsdRequest::Normal { mean_um, std_um, min_um, max_um, .. } => {
            SizeDistribution::normal(mean_um, std_um, min_um, max_um, basis)
        }
        PsdRequest::Lognormal { median_um, sigma, min_um, max_um, .. } => {
            SizeDistribution::lognormal(median_um, sigma, min_um, max_um, basis)
        }
        PsdRequest::Percentiles { d10_um, d50_um, d90_um, min_um, max_um, .. } => {
            SizeDistribution::percentiles(d10_um, d50_um, d90_um, min_um, max_um, basis)
        }
        PsdRequest::Table { ref bins, .. } => SizeDistribution::table(bins, basis),
        PsdRequest::Cumulative { ref points, .. } => SizeDistribution::cumulative(points, basis),
        PsdRequest::Mixture { ref components, .. } => mixture(components, basis),
    };
    r.map(|d| match serde_json::to_value(req) {
        Ok(v) => d.with_stated(v),
        Err(_) => d,
    })
}

/// A mixture: every component's problems (under `components/K/psd/`) and the fractions'
/// together, in the order of the components.
fn mixture(
    components: &[MixtureComponent],
    basis: Basis,
) -> Result<SizeDistribution, Vec<ParamError>> {
    let mut errs = Vec::new();
    let mut built = Vec::with_capacity(components.len());
    for (k, c) in components.iter().enumerate() {
        match distribution(&c.psd) {
            Ok(d) => built.push((c.fraction, d)),
            Err(es) => errs.extend(es.into_iter().map(|e| ParamError {
                field: if e.field.is_empty() {
                    format!("components/{k}/psd")
                } else {
                    format!("components/{k}/psd/{}", e.field)
                },
                detail: e.detail,
            })),
        }
    }
    if errs.is_empty() {
        return SizeDistribution::mixture(built, basis);
    }
    let fractions: Vec<f64> = components.iter().map(|c| c.fraction).collect();
    let nested: Vec<bool> =
        components.iter().map(|c| matches!(c.psd, PsdRequest::Mixture { .. })).collect();
    errs.extend(mixture_problems(&fractions, &nested));
    // In the order of the components, the mixture's own problems last.
    let component = |e: &ParamError| {
        e.field
            .strip_prefix("components/")
            .and_then(|r| r.split('/').next())
            .and_then(|k| k.parse::<usize>().ok())
            .unwrap_or(usize::MAX)
    };
    errs.sort_by_key(component);
    Err(errs)
}

fn adhesion(req: Option<&AdhesionRequest>, p: &mut Problems) -> Option<Adhesion> {
    let defaults = Adhesion {
        hamaker_j: DEFAULT_HAMAKER_J,
        gap_nm: DEFAULT_GAP_NM,
        density_kg_m3: DEFAULT_DENSITY_KG_M3,
        bond_threshold: DEFAULT_BOND_THRESHOLD,
    };
    let params = match req? {
        AdhesionRequest::Enabled(false) => return None,
        AdhesionRequest::Enabled(true) => return Some(defaults),
        AdhesionRequest::Params(params) => params,
    };
    let a = Adhesion {
        hamaker_j: params.hamaker_j.unwrap_or(defaults.hamaker_j),
        gap_nm: params.gap_nm.unwrap_or(defaults.gap_nm),
        density_kg_m3: params.density_kg_m3.unwrap_or(defaults.density_kg_m3),
        bond_threshold: params.bond_threshold.unwrap_or(defaults.bond_threshold),
    };
    // Checked even when disabled: a wrong value is wrong either way.
    p.positive("/adhesion/hamaker_j", a.hamaker_j);
    p.positive("/adhesion/gap_nm", a.gap_nm);
    p.positive("/adhesion/density_kg_m3", a.density_kg_m3);
    p.check(
        "/adhesion/bond_threshold",
        a.bond_threshold,
        a.bond_threshold >= 0.0,
        "must not be negative",
    );
    params.enabled.unwrap_or(true).then_some(a)
}

impl JobSpec {
    /// Checks every field of `req` and builds the spec, or returns every problem found.
    pub fn from_request(req: &JobRequest, limits: &Limits) -> Result<JobSpec, ValidationErrors> {
        let mut p = Problems::default();
        let dist = psd(&req.psd, &mut p);
        let boundary = req.boundary.unwrap_or_default();
        let b = &req.bed;
        let sides = [("/box/x_um", b.x_um), ("/box/y_um", b.y_um)];
        let mut side_ok = [true; 2];
        for (k, (ptr, l)) in sides.into_iter().enumerate() {
            side_ok[k] = p.positive(ptr, l);
            if let Some(d) = &dist
                && l.is_finite()
                && l > 0.0
            {
                let d_max = d.d_max();
                match boundary {
                    Boundary::Periodic if l <= 4.0 * d_max => p.push(
                        ptr,
                        format!(
                            "must exceed 4 d_max = {} um for a periodic bed",
                            Brief(4.0 * d_max)
                        ),
                    ),
                    Boundary::Walls if l <= d_max => p.push(
                        ptr,
                        format!("must exceed d_max = {} um for a walled bed", Brief(d_max)),
                    ),
                    _ => {}
                }
            }
        }
        let z_ok = b.z_um.is_none_or(|z| p.positive("/box/z_um", z));
        let spread = req.spread.as_ref().and_then(|s| spread(s, req, dist.as_ref(), &mut p));
        match (req.particles, &req.drops) {
            (Some(0), _) => p.push("/particles", "must be at least 1"),
            (None, None) if b.z_um.is_none() && req.spread.is_none() => p.push(
                "/particles",
                "give particles, box.z_um, drops or spread: the job needs a rule to stop",
            ),
            (Some(n), Some(ds)) if n != ds.len() as u64 => p.push(
                "/particles",
                format!("must equal the number of drops ({}), or be left out", ds.len()),
            ),
            _ => {}
        }
        let adhesion = adhesion(req.adhesion.as_ref(), &mut p);
        let a = req.analysis.unwrap_or_default();
        let analysis = AnalysisParams {
            bin_um: a.bin_um,
            segment_um: a.segment_um,
            profile_y_um: a.profile_y_um,
        };
        if let Some(v) = a.bin_um {
            p.positive("/analysis/bin_um", v);
        }
        if let Some(v) = a.segment_um {
            p.positive("/analysis/segment_um", v);
        }
        if let Some(y) = a.profile_y_um {
            let inside = y >= 0.0 && (!side_ok[1] || y <= b.y_um);
            p.check(
                "/analysis/profile_y_um",
                y,
                inside,
                &format!("must lie in [0, box.y_um = {}]", Brief(b.y_um)),
            );
        }
        if let Some(ds) = &req.drops {
            if ds.is_empty() {
                p.push("/drops", "must have at least 1 element (has 0)");
            } else if ds.len() as u64 > limits.max_particles {
                p.push(
                    "/drops",
                    format!(
                        "has {} drops, more than the limit of {}",
                        ds.len(),
                        limits.max_particles
                    ),
                );
            } else if let Some(d) = &dist
                && side_ok == [true; 2]
            {
                let bed = DropBed { d_max: d.d_max(), lx: b.x_um, ly: b.y_um, boundary };
                for (row, x) in ds.iter().enumerate() {
                    check_drop(
                        row,
                        [Some(x.diameter_um), Some(x.x_um), Some(x.y_um)],
                        &bed,
                        &mut p,
                    );
                }
            }
        } else if let Some(sp) = spread
            && let Some(d) = &dist
            && side_ok == [true; 2]
        {
            let probe = JobSpec {
                psd: d.clone(),
                lx_um: b.x_um,
                ly_um: b.y_um,
                layer_height_um: None,
                particles: req.particles,
                boundary,
                adhesion,
                seed: None,
                analysis,
                drops: None,
                spread: Some(sp),
            };
            let (n, _) = probe.planned_total(None);
            if n > limits.max_particles {
                let ptr = if req.particles.is_some() { "/particles" } else { "/spread/layers" };
                p.push(
                    ptr,
                    format!(
                        "the layers need about {n} drops, more than the limit of {}",
                        limits.max_particles
                    ),
                );
            }
        } else if let Some(d) = &dist
            && side_ok == [true; 2]
            && z_ok
            && req.particles != Some(0)
            && (req.particles.is_some() || b.z_um.is_some())
        {
            let (n, from_count) = estimate_spheres(d, b.x_um, b.y_um, b.z_um, req.particles);
            if n > limits.max_particles {
                let (ptr, what) = if from_count {
                    ("/particles", "the job drops")
                } else {
                    ("/box/z_um", "filling this height needs about")
                };
                p.push(
                    ptr,
                    format!("{what} {n} spheres, more than the limit of {}", limits.max_particles),
                );
            }
        }
        p.into_result(|| JobSpec {
            psd: dist.expect("no problems, so the distribution was built"),
            lx_um: b.x_um,
            ly_um: b.y_um,
            layer_height_um: b.z_um,
            particles: req.particles,
            boundary,
            adhesion,
            seed: req.seed,
            analysis,
            drops: req.drops.clone(),
            spread,
        })
    }
}

/// The `spread` object's values, its defaults resolved (`None` after a problem): the rules
/// across fields are that a spread job has neither `box.z_um` nor `drops`.
fn spread(
    s: &SpreadRequest,
    req: &JobRequest,
    dist: Option<&SizeDistribution>,
    p: &mut Problems,
) -> Option<Spread> {
    let before = p.len();
    if req.bed.z_um.is_some() {
        p.push(
            "/box/z_um",
            "a spread job's height follows from its layers: leave z_um out (spread.layer_um, spread.layers)",
        );
    }
    if req.drops.is_some() {
        p.push("/drops", "a spread job draws its drops from psd: leave drops out");
    }
    p.positive("/spread/layer_um", s.layer_um);
    let layers = s.layers.unwrap_or(1);
    if layers == 0 || layers > MAX_LAYERS {
        p.push("/spread/layers", format!("must be between 1 and {MAX_LAYERS}"));
    }
    let first_gap_um = s.first_gap_um.unwrap_or(s.layer_um);
    if s.first_gap_um.is_some() {
        p.positive("/spread/first_gap_um", first_gap_um);
    }
    let solid_fraction = s.solid_fraction.unwrap_or(1.0);
    p.check(
        "/spread/solid_fraction",
        solid_fraction,
        solid_fraction > 0.0 && solid_fraction <= 1.0,
        "must lie in (0, 1]",
    );
    if let Some(o) = s.overfill_um {
        p.check("/spread/overfill_um", o, o >= 0.0 && o.is_finite(), "must be at least 0");
    }
    let d_max = dist?.d_max();
    (p.len() == before).then(|| Spread {
        layer_um: s.layer_um,
        layers: layers as u32,
        first_gap_um,
        strike: s.strike.unwrap_or_default(),
        melt: s.melt.unwrap_or(true),
        solid_fraction,
        overfill_um: s.overfill_um.unwrap_or(d_max),
    })
}

impl PsdRequest {
    /// The distribution alone, or its problems (pointers under `/psd`): what the page's
    /// preview draws while other fields of the job are still wrong.
    pub fn to_distribution(&self) -> Result<SizeDistribution, ValidationErrors> {
        let mut p = Problems::default();
        let d = psd(self, &mut p);
        p.into_result(|| d.expect("no problems, so the distribution was built"))
    }
}
