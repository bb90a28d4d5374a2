//! `powderbed run JOB.json --out DIR [--drops FILE] [--format csv,vtp,lammps,xyz] [--figures]`.

use crate::budget::Footprint;
use crate::engine::{Observer, Progress};
use crate::export::{ResultFile, write_packing_file, write_run_dir};
use crate::figures::Figure;
use crate::job::{admit_job, run_job_on};
use crate::jobspec::{
    FieldError, Limits, ValidationErrors, job_for_drops, parse_json, read_drops_csv,
};
use crate::rng::fresh_seed;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

/// `powderbed run JOB.json --out DIR`.
#[derive(Clone, Debug, clap::Args)]
pub struct RunArgs {
    /// The job specification (JSON).
    pub job: PathBuf,
    /// Output directory (created if missing): packing.csv, job.json, summary.json,
    /// porosity.json, porosity_z.csv, porosity_x.csv; a spread job's layers.csv and
    /// layers.json.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Explicit drops (CSV header `diameter_um,x_um,y_um`) instead of sampling.
    #[arg(long)]
    pub drops: Option<PathBuf>,
    /// More formats of the packing (comma-separated: csv, json, vtp, lammps, xyz, f32); CSV is
    /// always written.
    #[arg(long, value_delimiter = ',', value_parser = super::parse_format)]
    pub format: Vec<ResultFile>,
    /// Also draw every figure into DIR/figures/ (NAME.svg and NAME.png).
    #[arg(long)]
    pub figures: bool,
    #[command(flatten)]
    pub figure: super::FigureArgs,
    /// Largest number of spheres a job may need.
    #[arg(long, default_value_t = Limits::default().max_particles)]
    pub max_particles: u64,
    /// Largest estimated peak memory of the job, megabytes (10^6 bytes); default: three
    /// quarters of the machine's memory. A job over it is refused before it runs.
    #[arg(long, value_name = "MB")]
    pub max_memory_mb: Option<u64>,
    /// Threads of the deposition (default: every core). The result does not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<std::num::NonZeroUsize>,
}

/// The threads a run uses: `requested`, or every core the process may use.
pub fn threads_or_all(requested: Option<std::num::NonZeroUsize>) -> usize {
    requested
        .or_else(|| std::thread::available_parallelism().ok())
        .map_or(1, std::num::NonZeroUsize::get)
}

impl RunArgs {
    /// The limits this run admits its job against.
    pub fn limits(&self) -> Limits {
        Limits::from_flags(self.max_particles, self.max_memory_mb, self.figures)
    }
}

struct Bar(Option<ProgressBar>);

impl Observer for Bar {
    fn on_progress(&mut self, p: &Progress) {
        if let Some(b) = &self.0 {
            b.set_length(p.total);
            b.set_position(p.placed);
            b.set_message(format!("mean height {:.1} um", p.mean_height_um));
        }
    }
}

fn usage_error(msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("powderbed run: {msg}");
    ExitCode::from(2)
}

/// A job's `particles`, if it gives one, must be its number of drops (as for drops the
/// job carries itself).
fn check_count(particles: Option<u64>, drops: usize) -> Result<(), ValidationErrors> {
    match particles {
        Some(n) if n != drops as u64 => Err(ValidationErrors(vec![FieldError {
            pointer: "/particles".into(),
            detail: format!("must equal the number of drops ({drops}), or be left out"),
        }])),
        _ => Ok(()),
    }
}

/// Runs the command; see the module doc for exit statuses.
pub fn run(a: RunArgs) -> ExitCode {
    let limits = a.limits();
    let bytes = match std::fs::read(&a.job) {
        Ok(b) => b,
        Err(e) => return usage_error(format_args!("cannot read {}: {e}", a.job.display())),
    };
    // With a drops file the job needs no count or height of its own (its drops stop it);
    // its memory is checked below, with the drops.
    let admitted = match &a.drops {
        None => admit_job(&bytes, &limits),
        Some(_) => parse_json(&bytes)
            .and_then(|v| job_for_drops(&v, &limits).map_err(crate::jobspec::SpecError::Invalid)),
    };
    let spec = match admitted {
        Ok(s) => s,
        Err(e) => return usage_error(format_args!("{}:\n{e}", a.job.display())),
    };
    let drops = match &a.drops {
        None => None,
        Some(path) if spec.drops.is_some() => {
            return usage_error(format_args!(
                "{} carries its own drops; leave out --drops {}",
                a.job.display(),
                path.display()
            ));
        }
        Some(path) => {
            let file = match std::fs::File::open(path) {
                Ok(f) => f,
                Err(e) => return usage_error(format_args!("cannot read {}: {e}", path.display())),
            };
            match read_drops_csv(file, &spec, &limits).and_then(|d| {
                check_count(spec.particles, d.len())?;
                Footprint::of(&spec, Some(&d)).check(&limits)?;
                Ok(d)
            }) {
                Ok(d) => Some(d),
                Err(e) => return usage_error(format_args!("{}:\n{e}", path.display())),
            }
        }
    };
    let seed = spec.seed.unwrap_or_else(fresh_seed);
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = ProgressBar::new(0);
        b.set_style(
            ProgressStyle::with_template(
                "{bar:40} {pos}/{len} spheres {per_sec} {msg} (eta {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    });
    let mut obs = Bar(bar);
    let threads = threads_or_all(a.threads);
    let out = match run_job_on(&spec, seed, drops.as_deref(), threads, &mut obs) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("powderbed run: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Some(b) = &obs.0 {
        b.finish_and_clear();
    }
    if let Err(e) = std::fs::create_dir_all(&a.out).and_then(|()| {
        write_run_dir(
            &a.out,
            &out.job,
            &out.packing,
            &out.analysis,
            &out.summary,
            out.layers.as_deref(),
        )
    }) {
        eprintln!("powderbed run: cannot write {}: {e}", a.out.display());
        return ExitCode::FAILURE;
    }
    for f in &a.format {
        if let Err(e) = write_packing_file(&a.out, *f, &out.packing) {
            eprintln!("powderbed run: cannot write {}: {e}", a.out.join(f.name()).display());
            return ExitCode::FAILURE;
        }
    }
    if a.figures {
        let opts = a.figure.options();
        if let Err(e) = opts.validate(out.packing.ly) {
            return usage_error(e);
        }
        let input = crate::figures::Input {
            packing: &out.packing,
            analysis: &out.analysis,
            job: Some(&spec),
            layers: out.layers.as_deref(),
        };
        let list = Figure::of_bed(out.layers.is_some());
        if let Err(e) = super::write_figures(&a.out, &input, &list, &opts) {
            eprintln!("powderbed run: {e}");
            return ExitCode::FAILURE;
        }
    }
    let s = &out.summary;
    let fmt = |v: Option<f64>| v.map_or("n/a".to_string(), |x| format!("{x:.4}"));
    let peak = crate::memory::peak_rss_bytes().map_or("n/a".into(), crate::memory::human_bytes);
    eprintln!(
        "{} spheres, seed {}, bulk porosity {}, apparent porosity {}, surface {:.2} +- {:.2} um, {:.0} spheres/s, peak memory {peak} -> {}",
        s.particles,
        seed,
        fmt(s.porosity_bulk),
        fmt(s.porosity_apparent),
        s.surface_height_mean_um,
        s.surface_roughness_um,
        s.spheres_per_s.unwrap_or(0.0),
        a.out.display()
    );
    if let (Some(rows), Some(sp)) = (&out.layers, &s.spread) {
        for r in rows {
            eprintln!(
                "  layer {}: gap {:.2} um, phi {:.4}, {} kept of {} dropped",
                r.layer, r.gap_um, r.phi, r.kept, r.dropped
            );
        }
        let limit = sp.gap_limit_um.map_or("n/a".to_string(), |g| format!("{g:.2} um"));
        eprintln!(
            "{} layers{}, phi of the last {:.4}, last gap {:.2} um, limit {limit}",
            sp.layers,
            if sp.capped { " (particles ran out)" } else { "" },
            sp.phi_last,
            sp.gap_last_um
        );
    }
    if out.stats.anomalies > 0 {
        eprintln!(
            "powderbed run: warning: {} descents ended without a valid motion",
            out.stats.anomalies
        );
    }
    ExitCode::SUCCESS
}
