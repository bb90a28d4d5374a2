//! The service's only door into the library: parse a job, run it, write its results.
//!
//! Every call the service makes into `spec`, `engine`, `analysis` and `export` goes through
//! here, so the rest of the service never depends on how those modules spell things.
//!
//! SHIM: `JobSpec::from_json`, `job_json_schema`, `analysis::analyse` and
//! `export::write_run_dir` are not on main yet. Until they land, the functions marked
//! `SHIM` below stand in for them with a minimal monodisperse-only parser and a plain
//! writer of the run-directory files. Replace each body by the one-line library call when
//! it lands; the signatures here stay.

use crate::engine::{self, EngineError, Observer};
use crate::packing::Packing;
use crate::psd::SizeDistribution;
use crate::spec::{AnalysisParams, Boundary, FieldError, JobSpec, Limits};
use serde_json::{Value, json};
use std::io::Write;
use std::path::Path;

/// Why a request body is not a job.
#[derive(Debug)]
pub enum SpecProblem {
    /// Not JSON at all (400).
    Malformed(String),
    /// JSON, but not a valid job (422); every problem with its pointer.
    Invalid(Vec<FieldError>),
}

impl std::fmt::Display for SpecProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SpecProblem::Malformed(m) => write!(f, "malformed JSON: {m}"),
            SpecProblem::Invalid(errs) => {
                let parts: Vec<String> = errs
                    .iter()
                    .map(|e| format!("{}: {}", e.pointer, e.detail))
                    .collect();
                write!(f, "invalid job: {}", parts.join("; "))
            }
        }
    }
}

/// Parses and validates a job from its JSON bytes.
pub fn parse_job(bytes: &[u8], limits: &Limits) -> Result<JobSpec, SpecProblem> {
    // SHIM: becomes `JobSpec::from_json(bytes, limits)` with its `SpecError` mapped.
    let v: Value =
        serde_json::from_slice(bytes).map_err(|e| SpecProblem::Malformed(e.to_string()))?;
    let mut errs = Vec::new();
    let mut err = |p: &str, d: &str| {
        errs.push(FieldError {
            pointer: p.to_string(),
            detail: d.to_string(),
        });
    };
    let Some(obj) = v.as_object() else {
        return Err(SpecProblem::Invalid(vec![FieldError {
            pointer: String::new(),
            detail: "a job is a JSON object".into(),
        }]));
    };
    let pos = |x: Option<&Value>| {
        x.and_then(Value::as_f64)
            .filter(|x| x.is_finite() && *x > 0.0)
    };
    let d = match obj.get("psd") {
        Some(p) if p.get("kind").and_then(Value::as_str) == Some("monodisperse") => {
            pos(p.get("diameter_um")).or_else(|| {
                err("/psd/diameter_um", "must be a positive number");
                None
            })
        }
        Some(_) => {
            err("/psd/kind", "unsupported size distribution");
            None
        }
        None => {
            err("/psd", "is required");
            None
        }
    };
    let lx = pos(v.pointer("/box/x_um"));
    if lx.is_none() {
        err("/box/x_um", "must be a positive number");
    }
    let ly = pos(v.pointer("/box/y_um"));
    if ly.is_none() {
        err("/box/y_um", "must be a positive number");
    }
    let particles = match obj.get("particles") {
        None | Some(Value::Null) => None,
        Some(p) => match p.as_u64() {
            Some(n) if n >= 1 && n <= limits.max_particles => Some(n),
            _ => {
                err(
                    "/particles",
                    &format!("must be an integer in 1..={}", limits.max_particles),
                );
                None
            }
        },
    };
    let layer = match obj.get("layer_height_um") {
        None | Some(Value::Null) => None,
        p => {
            let h = pos(p);
            if h.is_none() {
                err("/layer_height_um", "must be a positive number");
            }
            h
        }
    };
    if particles.is_none() && layer.is_none() && !obj.contains_key("particles") {
        err("", "give `particles` or `layer_height_um`");
    }
    let seed = match obj.get("seed") {
        None | Some(Value::Null) => None,
        Some(s) => match s.as_u64() {
            Some(s) => Some(s),
            None => {
                err("/seed", "must be a non-negative integer");
                None
            }
        },
    };
    if !errs.is_empty() {
        return Err(SpecProblem::Invalid(errs));
    }
    let (d, lx, ly) = (d.unwrap_or(1.0), lx.unwrap_or(1.0), ly.unwrap_or(1.0));
    Ok(JobSpec {
        psd: SizeDistribution::monodisperse(d),
        lx_um: lx,
        ly_um: ly,
        layer_height_um: layer,
        particles,
        boundary: Boundary::Periodic,
        adhesion: None,
        seed,
        analysis: AnalysisParams::default(),
    })
}

/// The number of spheres the job will drop and whether that is an estimate.
pub fn estimated_total(spec: &JobSpec) -> (u64, bool) {
    // SHIM: becomes `spec.estimated_spheres()`.
    match (spec.particles, spec.layer_height_um) {
        (Some(n), _) => (n, false),
        (None, Some(h)) => {
            let v = spec.lx_um * spec.ly_um * h * 0.6 / spec.psd.mean_volume_um3();
            (v.ceil().max(1.0) as u64, true)
        }
        (None, None) => (0, true),
    }
}

/// JSON Schema of a job, for `/processes/deposition`.
pub fn job_schema() -> Value {
    // SHIM: becomes `crate::spec::job_json_schema()`.
    json!({
        "type": "object",
        "required": ["psd", "box"],
        "properties": {
            "psd": {"type": "object", "required": ["kind"], "properties": {
                "kind": {"type": "string", "enum": ["monodisperse"]},
                "diameter_um": {"type": "number", "exclusiveMinimum": 0}
            }},
            "box": {"type": "object", "required": ["x_um", "y_um"], "properties": {
                "x_um": {"type": "number", "exclusiveMinimum": 0},
                "y_um": {"type": "number", "exclusiveMinimum": 0}
            }},
            "particles": {"type": "integer", "minimum": 1},
            "layer_height_um": {"type": "number", "exclusiveMinimum": 0},
            "seed": {"type": "integer", "minimum": 0}
        }
    })
}

/// Runs the deposition (the real engine).
pub fn deposit(
    spec: &JobSpec,
    seed: u64,
    observer: &mut dyn Observer,
) -> Result<Packing, EngineError> {
    engine::deposit(spec, seed, None, observer)
}

/// Writes the run directory `dir` (created by the caller): exactly the files
/// `powderbed run JOB.json --out DIR` writes, plus `packing.json`.
pub fn write_results(
    dir: &Path,
    spec: &JobSpec,
    packing: &Packing,
    seed: u64,
    elapsed_s: f64,
) -> std::io::Result<()> {
    // SHIM: becomes
    //   let analysis = crate::analysis::analyse(packing, &spec.analysis);
    //   let summary = crate::export::Summary::new(&analysis, seed, elapsed_s);
    //   crate::export::write_run_dir(dir, packing, &analysis, &summary)?;
    //   crate::export::write_atomic(&dir.join("packing.json"), |w| write_packing_json(packing, w))
    let _ = spec;
    write_atomic(&dir.join("packing.csv"), |w| {
        writeln!(
            w,
            "id,x_um,y_um,z_um,diameter_um,rest,support1,support2,support3,contacts"
        )?;
        for (i, s) in packing.spheres.iter().enumerate() {
            writeln!(
                w,
                "{i},{},{},{},{},{},{},{},{},{}",
                s.center.x,
                s.center.y,
                s.center.z,
                2.0 * s.radius,
                s.rest.as_str(),
                s.supports[0],
                s.supports[1],
                s.supports[2],
                s.contacts
            )?;
        }
        Ok(())
    })?;
    write_atomic(&dir.join("packing.json"), |w| {
        write!(
            w,
            "{{\"lx_um\":{},\"ly_um\":{},\"spheres\":[",
            packing.lx, packing.ly
        )?;
        for (i, s) in packing.spheres.iter().enumerate() {
            if i > 0 {
                w.write_all(b",")?;
            }
            write!(
                w,
                "{{\"id\":{i},\"x_um\":{},\"y_um\":{},\"z_um\":{},\"diameter_um\":{},\"rest\":\"{}\"}}",
                s.center.x,
                s.center.y,
                s.center.z,
                2.0 * s.radius,
                s.rest.as_str()
            )?;
        }
        w.write_all(b"]}")
    })?;
    let summary = json!({"seed": seed, "spheres": packing.spheres.len(), "elapsed_s": elapsed_s});
    write_atomic(&dir.join("summary.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, &summary).map_err(std::io::Error::other)
    })?;
    write_atomic(&dir.join("porosity.json"), |w| {
        w.write_all(b"{\"z\":[],\"x\":[]}")
    })?;
    write_atomic(&dir.join("porosity_z.csv"), |w| {
        w.write_all(b"z_um,porosity\n")
    })?;
    write_atomic(&dir.join("porosity_x.csv"), |w| {
        w.write_all(b"x_um,porosity\n")
    })?;
    Ok(())
}

/// Write to `path.tmp`, fsync, rename over `path`.
fn write_atomic(
    path: &Path,
    f: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    // SHIM: becomes `crate::export::write_atomic`.
    let tmp = path.with_extension("tmp");
    let file = std::fs::File::create(&tmp)?;
    let mut w = std::io::BufWriter::new(file);
    f(&mut w)?;
    let file = w.into_inner().map_err(|e| e.into_error())?;
    file.sync_all()?;
    std::fs::rename(&tmp, path)
}
