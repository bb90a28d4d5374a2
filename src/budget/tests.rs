//! The budget's tests: admissions, refusals naming their fields, and the estimates of
//! real jobs against their measured peaks.

use super::footprint::saturate;
use super::*;
use crate::jobspec::{FieldError, JobSpec};
use crate::memory::human_bytes;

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
