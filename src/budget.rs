//! The memory and work a job needs, estimated from the job alone before it runs, and the
//! check against the deployment's [`Limits`].
//!
//! A job's peak memory does not scale with its sphere count alone: the surface columns and
//! the neighbour grid's cells scale with the box area over the diameters squared, the
//! profiles with the height over the bin width, the segment cubes with the volume over the
//! cube edge cubed. [`Footprint::of`] sizes every structure of the two processes a job runs
//! in (the job itself: deposition, then analysis and the files; and the rendering of its
//! figures: the packing read back, analysed again, drawn) from the engine's, the analysis's
//! and the figures' own estimates (`engine::footprint`, `analysis::footprint`,
//! `figures::peak_bytes`), each an upper bound. [`Footprint::check`] refuses a job whose
//! peak exceeds `max_memory_bytes`, or whose analysis would do more work than depositing
//! `max_particles` spheres, naming the field that drives the excess.
//!
//! The bed's height is bounded before it exists: a count job of `n` spheres of mean volume
//! `v` over the area `A` is at most `n v / (phi_min A) + 3 d_max` high, with `phi_min`
//! [`PHI_MIN_ADHESIVE`] or [`PHI_MIN`]; a layer-height job stops near its height,
//! `1.1 z + 2 d_max` bounds its top, and it places at most [`HEIGHT_JOB_SPHERES`] times its
//! estimated count.
//!
//! Each structure follows the choice the run makes (dense or sparse by cells per sphere; the
//! segment cubes only under the mean surface, which a sparse bed keeps near 0), and the
//! default bins and cubes the packing's likely largest sphere ([`SMALL_DRAWS_CHANCE`]). A
//! refusal says when the field that drives it took its default, and what to set.
//! [`Footprint::disk_bytes`] bounds the results directory (`export::size`).
//!
//! A spread job (docs/model.md 8) drops about `JobSpec::spread_layer_drops` a layer, and its
//! engine keeps a record of every drop, struck off or melted: its spheres are the layers'
//! estimated drops (`JobSpec::planned_total`) times [`HEIGHT_JOB_SPHERES`], at most its
//! `particles`. Its final bed is no higher than `g1 + (k - 1) t + d_max`: without melting the
//! blade of the last layer stands there (a centre strike leaves half a sphere above it), and
//! with melting the last gap `h_k = t + (1 - phi/rho_s) h_{k-1} <= t + h_{k-1}` is no deeper.

use crate::analysis::{self, AnalysisFootprint};
use crate::engine::{self, EngineFootprint};
use crate::jobspec::{Drop, FieldError, JobSpec, Limits, ValidationErrors};
use crate::packing::{BedGeometry, Sphere};

/// Resident memory of the process before any job structure: the binary, the allocator, the
/// standard library's buffers, measured on a one-sphere job (`tests/it/budget.rs`), rounded up.
pub const BASELINE_BYTES: u64 = 16 << 20;
/// Buffers of the result writers (the packing CSV is written in chunks of about 0.5 MB).
const WRITE_BUFFER_BYTES: u64 = 4 << 20;
/// The loosest bed a job can build: ballistic deposition (every sphere sticks where it first
/// touches) settles at a packing fraction near 0.15 (docs/model.md 6); with margin.
pub const PHI_MIN_ADHESIVE: f64 = 0.1;
/// The loosest bed without adhesion: sequential deposition settles near 0.58 in the bulk; a
/// layer a few spheres thick, walls and the rough top lower its mean, never below this.
pub const PHI_MIN: f64 = 0.3;
/// A layer-height job places at most this many times its estimated count (estimated at a
/// packing fraction of 0.6; random close packing is 0.64, and a looser bed needs fewer).
pub const HEIGHT_JOB_SPHERES: f64 = 1.25;
/// Sphere-bin crossings of the profiles that cost about as much as depositing one sphere
/// (an exact slab volume is tens of nanoseconds, a descent a few microseconds).
pub const CROSSINGS_PER_SPHERE: f64 = 100.0;

/// Which process holds a structure, and when.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// The job's process, during the deposition.
    Deposition,
    /// The job's process, after the deposition (the grid is freed): analysis and files.
    Analysis,
    /// The job's process throughout (the spheres).
    Job,
    /// The process that renders the figures from the result files.
    Figures,
}

/// One structure of the estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    pub phase: Phase,
    /// What it is, for a person ("the neighbour grid's cells").
    pub what: String,
    /// The job field that drives its size (a JSON pointer).
    pub pointer: &'static str,
    /// An upper bound of its peak heap, bytes.
    pub bytes: u64,
    /// The default the field took when the job left it out (`4 d_max = 8 um`), for the
    /// message; `None` when the job set it.
    pub default: Option<String>,
    /// What to set instead, for the message (`set a larger segment_um or a smaller box`);
    /// empty for a part no field drives.
    pub remedy: &'static str,
}

/// The estimate of one job.
#[derive(Clone, Debug, PartialEq)]
pub struct Footprint {
    pub bed: BedGeometry,
    pub parts: Vec<Part>,
    /// Sphere-bin crossings of the profiles.
    pub crossings: f64,
    /// The field the sphere count comes from (`/particles` or `/box/z_um`).
    count_pointer: &'static str,
    /// The analysis's estimate (the bin width, the cube edge and the mean surface height it
    /// assumed, which the disk figure also follows).
    pub analysis: AnalysisFootprint,
    /// Upper bounds of the result files, bytes.
    pub files: crate::export::ResultSizes,
}

/// Bytes as a person reads them, in the largest unit (powers of ten) that keeps a digit
/// before the point, to two significant figures below ten: `80 GB`, `1.5 MB`, `512 B`. A
/// size of an exabyte or more (past any machine; a saturated count is one) prints as
/// `more than 1 EB`. The one byte-size printer of the crate.
pub fn human_bytes(b: u64) -> String {
    const UNITS: [&str; 6] = ["B", "kB", "MB", "GB", "TB", "PB"];
    if b >= EXABYTE {
        return "more than 1 EB".to_string();
    }
    let mut x = b as f64;
    let mut u = 0;
    while x >= 1000.0 && u + 1 < UNITS.len() {
        x /= 1000.0;
        u += 1;
    }
    if x < 10.0 && u > 0 { format!("{x:.1} {}", UNITS[u]) } else { format!("{x:.0} {}", UNITS[u]) }
}

/// 10^18 bytes: more memory or disk than any machine has.
const EXABYTE: u64 = 1_000_000_000_000_000_000;

/// How much something needs, for a sentence: "about 80 GB", or "more than 1 EB".
pub fn amount(b: u64) -> String {
    if b >= EXABYTE { human_bytes(b) } else { format!("about {}", human_bytes(b)) }
}

/// The least memory any job needs, bytes: a job of one sphere and its figures. A limit below
/// it admits nothing (the service refuses to start with one).
pub fn least_peak_bytes() -> u64 {
    let empty = BedGeometry {
        lx: 1.0,
        ly: 1.0,
        d_min: 1.0,
        d_max: 1.0,
        boundary: crate::packing::Boundary::Periodic,
        spheres: 0,
        height_um: 0.0,
    };
    BASELINE_BYTES + WRITE_BUFFER_BYTES.max(crate::figures::peak_bytes(&empty))
}

fn saturate(x: f64) -> u64 {
    if x.is_finite() && x < u64::MAX as f64 { x.max(0.0).ceil() as u64 } else { u64::MAX }
}

/// The number `x` for a sentence: `1e5` stays short, `250` stays whole.
fn num(x: f64) -> String {
    if x != 0.0 && (x.abs() >= 1e5 || x.abs() < 1e-2) { format!("{x:e}") } else { format!("{x}") }
}

/// The packing's largest diameter is at least the diameter below which all of `n` draws
/// fall with this chance: the default bin width and cube edge follow the largest sphere, and
/// the estimate sizes them for this one rather than for `d_min` (which a job of many spheres
/// reaches as its largest only by a miracle, and which made sparse beds of fine powders look
/// a million times too large).
pub const SMALL_DRAWS_CHANCE: f64 = 1e-9;
/// The densest a bed can settle (random close packing, with margin): a layer-height job
/// places at least its count at this fraction over the loosest bed's.
const PHI_MAX: f64 = 0.64;

/// The least the largest diameter of a job's packing can be (with [`SMALL_DRAWS_CHANCE`]),
/// micrometres: the largest drop with drops, else the distribution's quantile at
/// `SMALL_DRAWS_CHANCE^(1 / n)` for at least `n` draws.
fn d_max_least(spec: &JobSpec, drops: Option<&[Drop]>, n: f64) -> f64 {
    match drops {
        Some(ds) => ds.iter().map(|d| d.diameter_um).fold(spec.psd.d_min(), f64::max),
        None => spec.psd.quantile(SMALL_DRAWS_CHANCE.powf(1.0 / n.max(1.0))),
    }
}

/// What a default value of an analysis field was, for a sentence (`None` when the job set it).
fn default_note(set: Option<f64>, rule: &str, value: f64) -> Option<String> {
    match set {
        Some(_) => None,
        None => Some(format!("{rule} = {} um", num(round3(value)))),
    }
}

/// `x` to three significant figures (a diameter the estimate derived, for a sentence).
fn round3(x: f64) -> f64 {
    if x > 0.0 && x.is_finite() {
        let scale = 10f64.powf(2.0 - x.log10().floor());
        (x * scale).round() / scale
    } else {
        x
    }
}

impl Footprint {
    /// The estimate for `spec`, run with `drops` if given (they fix the count and may hold
    /// smaller diameters than the distribution).
    pub fn of(spec: &JobSpec, drops: Option<&[Drop]>) -> Footprint {
        let (mut d_min, mut d_max) = (spec.psd.d_min(), spec.psd.d_max());
        let mut mean_volume = spec.psd.mean_volume_um3();
        let estimate = spec.estimated_spheres();
        let phi_min = if spec.adhesion.is_some() { PHI_MIN_ADHESIVE } else { PHI_MIN };
        let (spheres, count_pointer) = match (drops, spec.particles) {
            (Some(ds), _) => {
                for d in ds {
                    d_min = d_min.min(d.diameter_um);
                    d_max = d_max.max(d.diameter_um);
                }
                mean_volume = d_max * d_max * d_max * std::f64::consts::PI / 6.0;
                (ds.len() as u64, "/drops")
            }
            (None, Some(n)) if n <= estimate => (n, "/particles"),
            (None, cap) if spec.spread.is_some() => {
                let n = saturate(estimate as f64 * HEIGHT_JOB_SPHERES);
                (cap.map_or(n, |cap| n.min(cap)), "/spread/layers")
            }
            _ => (saturate(estimate as f64 * HEIGHT_JOB_SPHERES), "/box/z_um"),
        };
        let least_count = match count_pointer {
            "/box/z_um" => estimate as f64 * phi_min / PHI_MAX,
            _ => spheres as f64,
        };
        let d_least = d_max_least(spec, drops, least_count).clamp(d_min, d_max);
        let area = spec.lx_um * spec.ly_um;
        let from_count = spheres as f64 * mean_volume / (phi_min * area) + 3.0 * d_max;
        let height_um = match (spec.spread, spec.layer_height_um) {
            (Some(sp), _) => {
                let top = sp.first_gap_um + f64::from(sp.layers.saturating_sub(1)) * sp.layer_um;
                from_count.min(top + d_max)
            }
            (None, Some(z)) if drops.is_none() => from_count.min(1.1 * z + 2.0 * d_max),
            _ => from_count,
        };
        let bed = BedGeometry {
            lx: spec.lx_um,
            ly: spec.ly_um,
            d_min,
            d_max,
            boundary: spec.boundary,
            spheres,
            height_um,
        };
        let e: EngineFootprint = engine::footprint(&bed);
        let a: AnalysisFootprint = analysis::footprint(&bed, &spec.analysis, d_least);
        let sides = format!("{} x {} um", num(bed.lx), num(bed.ly));
        let bin_default = default_note(spec.analysis.bin_um, "d_max / 4", a.bin_um);
        let edge_default = default_note(spec.analysis.segment_um, "4 d_max", a.segment_um);
        let count_remedy = match count_pointer {
            "/box/z_um" => "set a lower layer or a smaller box",
            "/drops" => "drop fewer spheres",
            _ => "set fewer particles",
        };
        let box_remedy = "set a smaller box";
        let part = |phase, what: String, pointer, bytes| Part {
            phase,
            what,
            pointer,
            bytes,
            default: None,
            remedy: "",
        };
        let packing_bytes = spheres.saturating_mul(std::mem::size_of::<Sphere>() as u64);
        let parts = vec![
            Part {
                remedy: count_remedy,
                ..part(Phase::Job, format!("{spheres} spheres"), count_pointer, e.spheres)
            },
            Part {
                remedy: box_remedy,
                ..part(
                    Phase::Deposition,
                    format!("the neighbour grid's cells ({sides} for {} um spheres)", num(d_min)),
                    "/box/x_um",
                    e.grid,
                )
            },
            Part {
                remedy: count_remedy,
                ..part(
                    Phase::Deposition,
                    format!("the neighbour grid's copies of the {spheres} spheres"),
                    count_pointer,
                    e.grid_entries,
                )
            },
            Part {
                remedy: box_remedy,
                ..part(
                    Phase::Deposition,
                    format!(
                        "the running surface's columns ({sides} for {} um spheres)",
                        num(d_max)
                    ),
                    "/box/x_um",
                    e.surface,
                )
            },
            Part {
                remedy: box_remedy,
                ..part(
                    Phase::Analysis,
                    format!("surface columns ({sides} for {} um spheres)", num(round3(d_least))),
                    "/box/x_um",
                    saturate(a.surface),
                )
            },
            Part {
                default: bin_default.clone(),
                remedy: "set a larger bin_um",
                ..part(
                    Phase::Analysis,
                    format!("the z profile's bins (a bed up to {} um high)", num(height_um.ceil())),
                    "/analysis/bin_um",
                    saturate(a.profile_z),
                )
            },
            Part {
                default: bin_default,
                remedy: "set a larger bin_um",
                ..part(
                    Phase::Analysis,
                    format!("the x profile's bins ({} um wide)", num(bed.lx)),
                    "/analysis/bin_um",
                    saturate(a.profile_x),
                )
            },
            Part {
                default: edge_default,
                remedy: "set a larger segment_um or a smaller box",
                ..part(
                    Phase::Analysis,
                    format!(
                        "the segment cubes (under a mean surface up to {} um high)",
                        num(round3(a.height_mean_um))
                    ),
                    "/analysis/segment_um",
                    saturate(a.segments),
                )
            },
            part(Phase::Analysis, "the writers' buffers".into(), "", WRITE_BUFFER_BYTES),
            Part {
                remedy: count_remedy,
                ..part(
                    Phase::Figures,
                    format!("{spheres} spheres read back"),
                    count_pointer,
                    packing_bytes,
                )
            },
            Part {
                remedy: count_remedy,
                ..part(
                    Phase::Figures,
                    format!("the figures' rasters and per-sphere lists ({spheres} spheres)"),
                    count_pointer,
                    crate::figures::peak_bytes(&bed),
                )
            },
        ];
        // job.json is the request with its seed, pretty: printed here with the widest seed.
        let job_json = serde_json::to_vec_pretty(&spec.to_request(u64::MAX)).map_or(0, |v| v.len());
        let files = crate::export::result_sizes(&bed, &a, job_json as f64 + 1.0);
        Footprint { bed, parts, crossings: a.crossings, count_pointer, analysis: a, files }
    }

    fn sum(&self, phases: &[Phase]) -> u64 {
        self.parts
            .iter()
            .filter(|p| phases.contains(&p.phase))
            .fold(0u64, |acc, p| acc.saturating_add(p.bytes))
    }

    /// Peak resident memory of the job's process, bytes: the baseline, the spheres, and the
    /// larger of the deposition's and the analysis's structures.
    pub fn job_peak_bytes(&self) -> u64 {
        let phases = self.sum(&[Phase::Deposition]).max(self.sum(&[Phase::Analysis]));
        BASELINE_BYTES.saturating_add(self.sum(&[Phase::Job])).saturating_add(phases)
    }

    /// Peak resident memory of the process that renders the figures, bytes: it reads the
    /// packing back, analyses it again and draws one figure at a time.
    pub fn figures_peak_bytes(&self) -> u64 {
        // The result writers' buffers are the job's process's alone.
        let analysis = self.sum(&[Phase::Analysis]).saturating_sub(WRITE_BUFFER_BYTES);
        BASELINE_BYTES.saturating_add(self.sum(&[Phase::Figures])).saturating_add(analysis)
    }

    /// The larger of the two processes' peaks (the job's alone without `figures`): what
    /// `max_memory_bytes` bounds.
    pub fn peak_bytes(&self, figures: bool) -> u64 {
        if figures {
            self.job_peak_bytes().max(self.figures_peak_bytes())
        } else {
            self.job_peak_bytes()
        }
    }

    /// An upper bound of the bytes the job's results directory holds: packing.csv, job.json,
    /// summary.json and the porosity files, and with `figures` also what the service makes on
    /// request (the packing's other formats: json, vtp, lammps, xyz, f32; every figure as SVG
    /// and PNG). See `export::size`.
    pub fn disk_bytes(&self, figures: bool) -> u64 {
        let f = &self.files;
        saturate(if figures { f.run_dir + f.formats + f.figures } else { f.run_dir })
    }

    /// The job's work in sphere depositions: the spheres, and the profiles' crossings at
    /// [`CROSSINGS_PER_SPHERE`].
    pub fn work_spheres(&self) -> f64 {
        self.bed.spheres as f64 + self.crossings / CROSSINGS_PER_SPHERE
    }

    /// The largest part of the process that peaks.
    fn largest(&self, figures: bool) -> &Part {
        let job = !figures || self.job_peak_bytes() >= self.figures_peak_bytes();
        let dep = self.sum(&[Phase::Deposition]) >= self.sum(&[Phase::Analysis]);
        let in_peak = |p: &&Part| match p.phase {
            Phase::Job => job,
            Phase::Deposition => job && dep,
            Phase::Analysis => !job || !dep,
            Phase::Figures => !job,
        };
        self.parts.iter().filter(in_peak).max_by_key(|p| p.bytes).expect("every process has parts")
    }

    /// Refuses the job when its peak memory exceeds `limits.max_memory_bytes` (the problem
    /// names the field that drives the largest structure) or when its analysis would cost
    /// more than depositing `limits.max_particles` spheres.
    pub fn check(&self, limits: &Limits) -> Result<(), ValidationErrors> {
        let mut problems = Vec::new();
        let peak = self.peak_bytes(limits.figures);
        if peak > limits.max_memory_bytes {
            let p = self.largest(limits.figures);
            let pointer = if p.pointer.is_empty() { self.count_pointer } else { p.pointer };
            let default =
                p.default.as_ref().map_or(String::new(), |d| format!("at its default ({d}) "));
            let remedy =
                if p.remedy.is_empty() { String::new() } else { format!("; {}", p.remedy) };
            problems.push(FieldError {
                pointer: pointer.into(),
                detail: format!(
                    "{default}the job needs {} of memory, {} of it for {}; the limit is {} ({}){remedy}",
                    amount(peak),
                    human_bytes(p.bytes),
                    p.what,
                    human_bytes(limits.max_memory_bytes),
                    limits.memory_setting
                ),
            });
        }
        let analysis_work = self.crossings / CROSSINGS_PER_SPHERE;
        if analysis_work > limits.max_particles as f64 {
            problems.push(FieldError {
                pointer: "/analysis/bin_um".into(),
                detail: format!(
                    "bins this narrow make the profiles cost about as much as depositing {} \
                     spheres ({} sphere-bin crossings), more than the limit of {} \
                     (max_particles); use wider bins",
                    saturate(analysis_work),
                    num(self.crossings.round()),
                    limits.max_particles
                ),
            });
        }
        if problems.is_empty() { Ok(()) } else { Err(ValidationErrors(problems)) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(json: &str) -> JobSpec {
        let limits = Limits { max_memory_bytes: u64::MAX, ..Limits::default() };
        JobSpec::from_json(json.as_bytes(), &limits).expect("a valid job")
    }

    fn refused(json: &str, limit: u64) -> Vec<FieldError> {
        let limits = Limits { max_memory_bytes: limit, ..Limits::default() };
        Footprint::of(&spec(json), None).check(&limits).expect_err("refused").0
    }

    #[test]
    fn a_ten_centimetre_bed_of_micron_spheres_is_admitted_in_megabytes() {
        // The engine's grid and surface follow the spheres, not the box (engine 0.2.0):
        // ten spheres need kilobytes however wide the bed.
        let f = Footprint::of(
            &spec(
                r#"{"psd":{"kind":"monodisperse","diameter_um":1},"box":{"x_um":1e5,"y_um":1e5},"particles":10}"#,
            ),
            None,
        );
        let limits = Limits { max_memory_bytes: 2 << 30, ..Limits::default() };
        assert!(f.check(&limits).is_ok(), "{f:?}");
        assert!(f.sum(&[Phase::Deposition]) < 64 << 10, "{f:?}");
    }

    #[test]
    fn narrow_bins_and_tiny_cubes_name_their_fields() {
        let base = r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":200,"y_um":200},"particles":1000"#;
        let e = refused(&format!(r#"{base},"analysis":{{"segment_um":1e-4}}}}"#), 2 << 30);
        assert_eq!(e[0].pointer, "/analysis/segment_um", "{e:?}");
        let e = refused(&format!(r#"{base},"analysis":{{"bin_um":1e-7}}}}"#), 2 << 30);
        assert!(e.iter().all(|p| p.pointer == "/analysis/bin_um"), "{e:?}");
        assert_eq!(e.len(), 2, "memory and work: {e:?}");
    }

    #[test]
    fn an_ordinary_job_fits_and_its_estimate_grows_with_the_count() {
        let small = spec(
            r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":200,"y_um":200},"particles":1000}"#,
        );
        let big = spec(
            r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":2000,"y_um":2000},"particles":1000000}"#,
        );
        let (fs, fb) = (Footprint::of(&small, None), Footprint::of(&big, None));
        assert!(fs.check(&Limits::default()).is_ok());
        assert!(fs.peak_bytes(true) > fs.peak_bytes(false), "the figures' rasters count");
        assert!(fs.job_peak_bytes() < 64 << 20, "{}", human_bytes(fs.job_peak_bytes()));
        assert!(fb.job_peak_bytes() > fs.job_peak_bytes() + 48_000_000);
        // A million spheres is refused under a 50 MB limit, for its spheres.
        let e = fb.check(&Limits { max_memory_bytes: 50_000_000, ..Limits::default() });
        assert_eq!(e.unwrap_err().pointers(), ["/particles"]);
    }

    #[test]
    fn a_904l_spread_job_is_sized_by_its_layers_and_bounded_by_its_blade() {
        let job = |layers: u32, melt: bool, particles: &str| {
            spec(&format!(
                r#"{{"psd":{{"kind":"lognormal","median_um":7.9,"sigma":0.5,"min_um":1.0,
                    "max_um":16.0,"basis":"volume"}},"adhesion":{{"density_kg_m3":7950.0}},
                    "box":{{"x_um":250,"y_um":250}}{particles},
                    "spread":{{"layer_um":30,"layers":{layers},"melt":{melt}}}}}"#
            ))
        };
        let ten = job(10, true, "");
        let f = Footprint::of(&ten, None);
        // Every drop of every layer is recorded, with the height jobs' margin.
        let drops = ten.planned_total(None).0;
        assert_eq!(f.bed.spheres, saturate(drops as f64 * HEIGHT_JOB_SPHERES));
        assert!(drops >= 10 * ten.spread_layer_drops() && drops > 100, "{drops}");
        // Ten layers of 30 um reach at most 9 * 30 um above the first gap, and a sphere.
        let d_max = ten.psd.d_max();
        assert!(f.bed.height_um <= 30.0 + 9.0 * 30.0 + d_max + 1e-9, "{}", f.bed.height_um);
        // Admitted under the default limits, and within 4x of what it needs: this job
        // (configs/jobs/spread-904L-30um.json, seed 42) dropped 323,270 spheres and peaked
        // at 63 MB resident (`powderbed run --threads 1`, engine 0.2.0).
        assert!(f.check(&Limits::default()).is_ok(), "{f:?}");
        assert!(f.bed.spheres >= 323_270, "{} spheres", f.bed.spheres);
        let peak = f.job_peak_bytes();
        assert!((63_000_000..4 * 63_000_000).contains(&peak), "{}", human_bytes(peak));
        // More layers, more spheres; without melting the same bound on the height.
        assert!(Footprint::of(&job(20, true, ""), None).bed.spheres > f.bed.spheres);
        let dry = Footprint::of(&job(10, false, ""), None);
        assert_eq!(dry.bed.height_um, f.bed.height_um);
        // `particles` caps the drops and is then the field a refusal names.
        let capped = Footprint::of(&job(10, true, r#","particles":500"#), None);
        assert_eq!((capped.bed.spheres, capped.count_pointer), (500, "/particles"));
        assert_eq!(f.count_pointer, "/spread/layers");
    }

    #[test]
    fn human_bytes_reads_well() {
        assert_eq!(human_bytes(80_000_000_000), "80 GB");
        assert_eq!(human_bytes(1_500_000), "1.5 MB");
        assert_eq!(human_bytes(2 << 30), "2.1 GB");
        assert_eq!(human_bytes(512), "512 B");
        assert_eq!(human_bytes(998_400_000_000_000_000), "998 PB");
        // A saturated count is past any machine, not "18446744 TB".
        assert_eq!(human_bytes(u64::MAX), "more than 1 EB");
        assert_eq!(amount(u64::MAX), "more than 1 EB");
        assert_eq!(amount(2 << 30), "about 2.1 GB");
    }

    /// The issue's job (issue 17): 100 spheres of a fine lognormal powder (0.01 to 2 um) on a
    /// 5 mm bed were refused for 33 TB of segment cubes sized for 0.01 um spheres filling a
    /// bed 6 um high; the bed has no whole cube under its mean surface, and runs in megabytes.
    #[test]
    fn a_sparse_bed_of_fine_powder_is_estimated_by_its_spheres() {
        let fine = r#"{"psd":{"kind":"lognormal","median_um":0.5,"sigma":0.3,"min_um":0.01,"max_um":2},"box":{"x_um":5000,"y_um":5000},"particles":100"#;
        for side in ["5000", "50000"] {
            let job = fine.replace("5000", side) + "}";
            let f = Footprint::of(&spec(&job), None);
            // The job's process in megabytes; the figures' rasters are the same for any bed.
            assert!(f.peak_bytes(false) < 64 << 20, "{}: {f:?}", human_bytes(f.peak_bytes(false)));
            assert!(f.peak_bytes(true) < 200 << 20, "{}: {f:?}", human_bytes(f.peak_bytes(true)));
            assert_eq!(f.analysis.segments, 0.0, "{f:?}");
            assert!(f.check(&Limits { max_memory_bytes: 1 << 30, ..Limits::default() }).is_ok());
        }
        // Its default bin follows a largest sphere near the distribution's upper quantiles,
        // not its 0.01 um minimum.
        let f = Footprint::of(&spec(&format!("{fine}}}")), None);
        assert!(f.analysis.bin_um > 0.1 && f.analysis.bin_um < 0.5, "{}", f.analysis.bin_um);
    }

    #[test]
    fn a_defaulted_field_says_so_and_what_to_set() {
        // 10^5 spheres of 1 um fill a 300 um box a few um deep: 0.05 um cubes, set, are
        // billions; ten 0.01 um spheres on a 10 cm bed have 4 10^7 x bins by default.
        let job = r#"{"psd":{"kind":"monodisperse","diameter_um":1},"box":{"x_um":300,"y_um":300},"particles":100000,"analysis":{"segment_um":0.05}}"#;
        let e = refused(job, 100_000_000);
        assert_eq!(e[0].pointer, "/analysis/segment_um", "{e:?}");
        assert!(e[0].detail.starts_with("the job needs about"), "{}", e[0].detail);
        assert!(e[0].detail.ends_with("; set a larger segment_um or a smaller box"), "{e:?}");
        let job = r#"{"psd":{"kind":"monodisperse","diameter_um":0.01},"box":{"x_um":1e5,"y_um":1e5},"particles":10}"#;
        let e = refused(job, 100_000_000);
        let d = &e[0].detail;
        assert_eq!(e[0].pointer, "/analysis/bin_um", "{e:?}");
        assert!(d.starts_with("at its default (d_max / 4 = 2.5e-3 um) the job needs"), "{d}");
        assert!(d.ends_with("; set a larger bin_um"), "{d}");
        // Past any machine: said so, never a saturated integer.
        let job = r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":200,"y_um":200},"particles":1000,"analysis":{"segment_um":1e-4}}"#;
        let e = refused(job, 100_000_000);
        assert!(e[0].detail.starts_with("the job needs more than 1 EB of memory"), "{e:?}");
    }
}
