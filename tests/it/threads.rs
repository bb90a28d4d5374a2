//! One job on many threads: the packing, the statistics, the progress reports and the point
//! of cancellation are those of one thread, bit for bit (`engine::deposit_on`).
//!
//! Every bed runs on 1 thread and on 2, 3 and 4 (more threads than this machine's cores
//! too: the scheduler must not depend on timing), over many seeds, in small boxes where
//! conflicts are frequent and a wider one where most speculative descents are kept; the
//! test also asserts that both paths ran (descents recomputed, and descents kept).

use crate::support::test_rng::TestRng;
use crate::support::{d, spec};
use powderbed::Drop;
use powderbed::engine::{EngineError, Observer, Progress, RunStats, deposit_on, validate_packing};
use powderbed::jobspec::JobSpec;
use powderbed::packing::Packing;

/// Progress as reported, and a cancellation once `placed` reaches `cancel_at`.
#[derive(Default)]
struct Recorder {
    seen: Vec<Progress>,
    cancel_at: Option<u64>,
}

impl Observer for Recorder {
    fn on_progress(&mut self, p: &Progress) {
        self.seen.push(*p);
    }
    fn is_cancelled(&self) -> bool {
        self.cancel_at.is_some_and(|n| self.seen.last().is_some_and(|p| p.placed >= n))
    }
}

/// One sphere's bits: centre and radius, rest kind, supports, contact count.
type SphereBits = (u64, u64, u64, u64, u8, [u32; 3], u16);

/// Every bit of a packing.
fn bits(p: &Packing) -> Vec<SphereBits> {
    p.spheres
        .iter()
        .map(|s| {
            let c = s.center;
            let (x, y, z, r) = (c.x.to_bits(), c.y.to_bits(), c.z.to_bits(), s.radius.to_bits());
            (x, y, z, r, s.rest as u8, s.supports, s.contacts)
        })
        .collect()
}

/// What one run gives: the packing's bits and statistics (or the error), and the progress
/// reports with their heights' bits.
#[derive(Debug, PartialEq)]
struct Outcome {
    result: Result<(Vec<SphereBits>, RunStats), EngineError>,
    progress: Vec<(u64, u64, bool, u64)>,
}

fn outcome(
    job: &JobSpec,
    seed: u64,
    drops: Option<&[Drop]>,
    threads: usize,
    cancel_at: Option<u64>,
) -> (Outcome, u64) {
    let mut rec = Recorder { cancel_at, ..Default::default() };
    let mut recomputed = 0;
    let result = deposit_on(job, seed, drops, threads, &mut rec).map(|(p, stats)| {
        if let Err(e) = validate_packing(&p, job.adhesion.as_ref()) {
            panic!("invariants broken on {threads} threads:\n{}", e.join("\n"));
        }
        recomputed = stats.recomputed;
        (bits(&p), RunStats { recomputed: 0, ..stats })
    });
    let progress = rec
        .seen
        .iter()
        .map(|p| (p.placed, p.total, p.total_is_estimate, p.mean_height_um.to_bits()))
        .collect();
    (Outcome { result, progress }, recomputed)
}

/// Totals over the runs of one test, to show that both of the scheduler's paths ran.
#[derive(Default)]
struct Paths {
    descents: u64,
    recomputed: u64,
}

/// Runs `job` with each seed on 1 thread and on 2, 3 and 4, and asserts the same outcome.
fn same_on_every_count(
    job: &JobSpec,
    seeds: std::ops::Range<u64>,
    drops: Option<&[Drop]>,
    cancel_at: Option<u64>,
) -> Paths {
    let mut paths = Paths::default();
    for seed in seeds {
        let (one, _) = outcome(job, seed, drops, 1, cancel_at);
        for threads in 2..=4 {
            let (many, recomputed) = outcome(job, seed, drops, threads, cancel_at);
            assert!(
                many == one,
                "seed {seed}, {threads} threads: {:?} differs from one thread",
                job.psd
            );
            if let Ok((b, _)) = &one.result {
                paths.descents += b.len() as u64;
            }
            paths.recomputed += recomputed;
        }
    }
    paths
}

/// Both paths: some descents recomputed, most kept.
fn assert_both_paths(p: &Paths) {
    assert!(p.recomputed > 0, "no descent was ever recomputed");
    assert!(p.recomputed < p.descents / 2, "{} of {} recomputed", p.recomputed, p.descents);
}

#[test]
fn monodisperse_periodic_beds_are_the_same_on_every_thread_count() {
    // 24 seeds in a box of 10 x 10 diameters (conflicts in most batches), then 4 in a box
    // of 30 x 30 (most descents kept).
    let small = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":100,"y_um":100},
            "particles":1200}"#,
    );
    let p = same_on_every_count(&small, 0..24, None, None);
    assert!(p.recomputed > 0);
    let wide = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":300,"y_um":300},
            "particles":6000}"#,
    );
    assert_both_paths(&same_on_every_count(&wide, 100..104, None, None));
}

#[test]
fn walls_and_broad_distributions_are_the_same_on_every_thread_count() {
    let walls = spec(
        r#"{"psd":{"kind":"lognormal","median_um":8,"sigma":0.3,"min_um":4,"max_um":16},
            "box":{"x_um":120,"y_um":90},"boundary":"walls","particles":1500}"#,
    );
    assert_both_paths(&same_on_every_count(&walls, 0..20, None, None));
}

/// The 904L preset (configs/jobs/paper-904L-16um.json, with adhesion) in a smaller box.
fn preset_904l(x_um: f64, z_um: f64, boundary: &str) -> JobSpec {
    let mut v: serde_json::Value =
        serde_json::from_str(include_str!("../../configs/jobs/paper-904L-16um.json")).unwrap();
    v["box"] = serde_json::json!({"x_um": x_um, "y_um": x_um, "z_um": z_um});
    v["boundary"] = serde_json::json!(boundary);
    spec(&v.to_string())
}

#[test]
fn adhesion_and_layer_height_stops_are_the_same_on_every_thread_count() {
    // The 904L preset stops at its layer height (checked before every drop, mid-batch).
    let periodic = preset_904l(100.0, 30.0, "periodic");
    assert!(periodic.adhesion.is_some() && periodic.layer_height_um.is_some());
    assert_both_paths(&same_on_every_count(&periodic, 0..20, None, None));
    let walls = preset_904l(90.0, 25.0, "walls");
    same_on_every_count(&walls, 20..28, None, None);
    // Every contact sticks: the ballistic limit.
    let bond0 = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":120,"y_um":120},
            "particles":1500,"adhesion":{"bond_threshold":0}}"#,
    );
    same_on_every_count(&bond0, 0..6, None, None);
    // A layer height without adhesion.
    let layer = spec(
        r#"{"psd":{"kind":"normal","mean_um":10,"std_um":2,"min_um":6,"max_um":14},
            "box":{"x_um":90,"y_um":90,"z_um":60}}"#,
    );
    same_on_every_count(&layer, 0..6, None, None);
}

#[test]
fn size_ratio_20_is_the_same_on_every_thread_count() {
    // Levels of the grid filled late raise its largest radii mid-batch: the batch's later
    // descents are all computed again.
    let ratio20 = spec(
        r#"{"psd":{"kind":"table","basis":"number","bins":[
            {"min_um":1.0,"max_um":1.2,"fraction":0.9},{"min_um":19.0,"max_um":20.0,"fraction":0.1}]},
            "box":{"x_um":100,"y_um":100},"particles":2500}"#,
    );
    assert_both_paths(&same_on_every_count(&ratio20, 0..20, None, None));
}

#[test]
fn explicit_drops_are_the_same_on_every_thread_count() {
    let box80 = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":80,"y_um":80},
            "particles":200}"#,
    );
    // Five fixed points, forty times each: every drop lands dead on top of the one below
    // (tie-break draws keyed by the drop's index), in batches that always conflict.
    let pts = [(20.0, 20.0), (40.0, 20.0), (30.0, 37.0), (60.0, 60.0), (61.0, 60.0)];
    let stacked: Vec<Drop> = (0..200)
        .map(|i| {
            let (x, y) = pts[i % pts.len()];
            d(10.0, x, y)
        })
        .collect();
    same_on_every_count(&box80, 0..3, Some(&stacked), None);
    let (one, _) = outcome(&box80, 0, Some(&stacked), 1, None);
    assert!(one.result.as_ref().unwrap().1.tie_breaks > 0);
    // Scattered drops of two sizes, one of them outside the job's distribution.
    let mut rng = TestRng::new(12345);
    let scattered: Vec<Drop> = (0..1500)
        .map(|i| {
            let diameter = if i % 7 == 0 { 16.0 } else { 10.0 };
            d(diameter, rng.between(0.0, 100.0), rng.between(0.0, 100.0))
        })
        .collect();
    let box100 = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":100,"y_um":100},
            "particles":1500}"#,
    );
    same_on_every_count(&box100, 0..3, Some(&scattered), None);
}

#[test]
fn cancellation_and_progress_are_the_same_on_every_thread_count() {
    let job = spec(
        r#"{"psd":{"kind":"lognormal","median_um":8,"sigma":0.3,"min_um":4,"max_um":16},
            "box":{"x_um":150,"y_um":150},"particles":20000}"#,
    );
    for seed in 0..4 {
        let (one, _) = outcome(&job, seed, None, 1, Some(3000));
        assert_eq!(one.result, Err(EngineError::Cancelled { placed: 3000 }));
        let placed: Vec<u64> = one.progress.iter().map(|p| p.0).collect();
        assert_eq!(placed, [1000, 2000, 3000]);
        for threads in 2..=4 {
            assert_eq!(outcome(&job, seed, None, threads, Some(3000)).0, one, "seed {seed}");
        }
    }
    // And a finished job's reports: every 1,000 spheres, then the last.
    let (one, _) = outcome(&job, 9, None, 1, None);
    assert_eq!(one.progress.len(), 20);
    assert_eq!(outcome(&job, 9, None, 2, None).0, one);
}
