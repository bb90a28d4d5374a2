//! `powderbed figures DIR [--only NAMES] [options]`: draws the figures of a finished run
//! directory into `DIR/figures/` as `NAME.svg` and `NAME.png`, from its `packing.csv`,
//! `summary.json`, `job.json` and (a spread run's) `layers.json`, without rerunning the job.
//! A poured run has every figure but `layers`. Non-default options are part
//! of the file name (`Options::file_stem`), so every drawing has a name of its own.
//!
//! Exit status: 0 on success, 2 for a bad option, a spread figure of a poured run or a
//! directory that is not a run directory, 1 when a figure cannot be drawn or written.

use crate::analysis::analyse;
use crate::export::{RunDir, read_run_dir, write_atomic};
use crate::figures::{self, Figure, Input, Options, ViewColor};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The options every command that draws figures takes.
#[derive(Clone, Debug, clap::Args)]
pub struct FigureArgs {
    /// Colouring of `view`: diameter, rest (rest kind) or height (of the centre).
    #[arg(long, default_value = "diameter", value_parser = parse_color)]
    pub color: ViewColor,
    /// Azimuth of `view`, degrees about z (0: looking along +y).
    #[arg(long, default_value_t = figures::DEFAULT_AZIMUTH_DEG, allow_negative_numbers = true)]
    pub azimuth: f64,
    /// Elevation of `view` above the horizon, degrees in [0, 90].
    #[arg(long, default_value_t = figures::DEFAULT_ELEVATION_DEG)]
    pub elevation: f64,
    /// Plane `y` of `section`, micrometres (default: the job's `profile_y`, else Ly / 2).
    #[arg(long)]
    pub section_y: Option<f64>,
}

impl FigureArgs {
    pub fn options(&self) -> Options {
        Options {
            color: self.color,
            azimuth_deg: self.azimuth,
            elevation_deg: self.elevation,
            section_y_um: self.section_y,
        }
    }
}

fn parse_color(s: &str) -> Result<ViewColor, String> {
    ViewColor::from_name(s).ok_or_else(|| format!("must be diameter, rest or height, not `{s}`"))
}

fn parse_figure(s: &str) -> Result<Figure, String> {
    Figure::from_name(s)
        .ok_or_else(|| format!("unknown figure `{s}`; figures: {}", Figure::names()))
}

/// `powderbed figures DIR`.
#[derive(Clone, Debug, clap::Args)]
pub struct FiguresArgs {
    /// A run directory (written by `powderbed run` or the service).
    pub dir: PathBuf,
    /// Draw only these figures (comma-separated; default: all).
    #[arg(long, value_delimiter = ',', value_parser = parse_figure)]
    pub only: Vec<Figure>,
    #[command(flatten)]
    pub figure: FigureArgs,
}

/// The directory figures are written to: `DIR/figures`.
pub fn figures_dir(run_dir: &Path) -> PathBuf {
    run_dir.join("figures")
}

/// Draws `list` of `input` with `opts` into `DIR/figures/` (created if missing, but never
/// `DIR` itself: a run directory removed meanwhile stays removed), each file written
/// atomically. Returns the files written.
pub fn write_figures(
    run_dir: &Path,
    input: &Input<'_>,
    list: &[Figure],
    opts: &Options,
) -> Result<Vec<PathBuf>, String> {
    let out = figures_dir(run_dir);
    match std::fs::create_dir(&out) {
        Err(e) if e.kind() != io::ErrorKind::AlreadyExists => {
            return Err(format!("cannot create {}: {e}", out.display()));
        }
        _ => {}
    }
    let mut written = Vec::new();
    for &fig in list {
        let img = figures::render(fig, input, opts).map_err(|e| format!("{}: {e}", fig.name()))?;
        let stem = opts.file_stem(fig);
        for (ext, bytes) in [("svg", img.svg.as_bytes()), ("png", img.png.as_slice())] {
            let path = out.join(format!("{stem}.{ext}"));
            write_atomic(&path, |w| w.write_all(bytes))
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            written.push(path);
        }
    }
    Ok(written)
}

/// Reads a run directory for `export` and `figures`; the message says what is wrong.
pub fn load(dir: &Path) -> Result<RunDir, String> {
    read_run_dir(dir).map_err(|e| format!("{} is not a readable run directory: {e}", dir.display()))
}

/// Runs the command; see the module doc for exit statuses.
pub fn figures(a: FiguresArgs) -> ExitCode {
    let run = match load(&a.dir) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("powderbed figures: {e}");
            return ExitCode::from(2);
        }
    };
    let opts = a.figure.options();
    if let Err(e) = opts.validate(run.packing.ly) {
        eprintln!("powderbed figures: {e}");
        return ExitCode::from(2);
    }
    let params = run.job.as_ref().map(|j| j.analysis).unwrap_or_default();
    let analysis = analyse(&run.packing, &params);
    let spread = run.layers.is_some();
    if let Some(f) = a.only.iter().find(|f| f.spread_only() && !spread) {
        eprintln!(
            "powderbed figures: `{}` is drawn for spread runs only, and {} is a poured run (no layers.json); its figures: {}",
            f.name(),
            a.dir.display(),
            Figure::of_bed(false).iter().map(|f| f.name()).collect::<Vec<_>>().join(", ")
        );
        return ExitCode::from(2);
    }
    let list = if a.only.is_empty() { Figure::of_bed(spread) } else { a.only.clone() };
    let input = Input {
        packing: &run.packing,
        analysis: &analysis,
        job: run.job.as_ref(),
        layers: run.layers.as_deref(),
    };
    match write_figures(&a.dir, &input, &list, &opts) {
        Ok(files) => {
            let peak =
                crate::memory::peak_rss_bytes().map_or("n/a".into(), crate::memory::human_bytes);
            eprintln!(
                "{} files, peak memory {peak} -> {}",
                files.len(),
                figures_dir(&a.dir).display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("powderbed figures: {e}");
            ExitCode::FAILURE
        }
    }
}
