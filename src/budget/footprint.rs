//! The estimate of one job ([`Footprint`]): its bed, its structures and its result files,
//! and the peaks of its two processes.

use super::bed::bounded_bed;
use super::parts::{Part, Phase, parts};
use crate::analysis::{self, AnalysisFootprint};
use crate::engine::{self, EngineFootprint};
use crate::jobspec::{Drop, JobSpec};
use crate::packing::BedGeometry;

/// Resident memory of the process before any job structure: the binary, the allocator, the
/// standard library's buffers, measured on a one-sphere job (`tests/it/budget.rs`), rounded up.
pub const BASELINE_BYTES: u64 = 16 << 20;
/// Buffers of the result writers (the packing CSV is written in chunks of about 0.5 MB).
pub(super) const WRITE_BUFFER_BYTES: u64 = 4 << 20;
/// Sphere-bin crossings of the profiles that cost about as much as depositing one sphere
/// (an exact slab volume is tens of nanoseconds, a descent a few microseconds).
pub const CROSSINGS_PER_SPHERE: f64 = 100.0;

/// The estimate of one job.
#[derive(Clone, Debug, PartialEq)]
pub struct Footprint {
    /// The bed, bounded before it exists: box, sizes, sphere count, height.
    pub bed: BedGeometry,
    /// Every structure of the job's two processes, with the field that drives it.
    pub parts: Vec<Part>,
    /// Sphere-bin crossings of the profiles.
    pub crossings: f64,
    /// The field the sphere count comes from (`/particles` or `/box/z_um`).
    pub(super) count_pointer: &'static str,
    /// The analysis's estimate (the bin width, the cube edge and the mean surface height it
    /// assumed, which the disk figure also follows).
    pub analysis: AnalysisFootprint,
    /// Upper bounds of the result files, bytes.
    pub files: crate::export::ResultSizes,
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

/// `x` as a whole number of bytes or spheres, rounded up; `u64::MAX` past it (or NaN).
pub(super) fn saturate(x: f64) -> u64 {
    if x.is_finite() && x < u64::MAX as f64 { x.max(0.0).ceil() as u64 } else { u64::MAX }
}

impl Footprint {
    /// The estimate for `spec`, run with `drops` if given (they fix the count and may hold
    /// smaller diameters than the distribution).
    pub fn of(spec: &JobSpec, drops: Option<&[Drop]>) -> Footprint {
        let bounded = bounded_bed(spec, drops);
        let e: EngineFootprint = engine::footprint(&bounded.bed);
        let a: AnalysisFootprint =
            analysis::footprint(&bounded.bed, &spec.analysis, bounded.d_least);
        let parts = parts(spec, &bounded, &e, &a);
        let (bed, count_pointer) = (bounded.bed, bounded.count_pointer);
        // job.json is the request with its seed, pretty: printed here with the widest seed.
        let job_json = serde_json::to_vec_pretty(&spec.to_request(u64::MAX)).map_or(0, |v| v.len());
        let files = crate::export::result_sizes(&bed, &a, job_json as f64 + 1.0);
        Footprint { bed, parts, crossings: a.crossings, count_pointer, analysis: a, files }
    }

    pub(super) fn sum(&self, phases: &[Phase]) -> u64 {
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
    pub(super) fn largest(&self, figures: bool) -> &Part {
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
}
