//! The digest guard: seven small beds whose packings are pinned bit for bit by a 64-bit hash.
//!
//! The digests were stored right after the contract v3 change (package 0.2.0, the
//! randomness of docs/model.md 2). Optimisations of the engine must keep every one of them:
//! the contract did not change, so neither may a single bit of a packing. A digest that
//! changes is a bug, unless the contract's version changes with it.
//!
//! The hash is `powderbed::packing::packing_digest` (FNV-1a, 64-bit, whose published vectors
//! that module tests) over, in order: the sphere count, `Lx`, `Ly` (f64 bits), then per
//! sphere the bits of `x, y, z, radius`, the rest kind's index in `RestKind::ALL`, the three
//! support ids and the contact count (little-endian bytes).

use crate::support::spec;
use powderbed::Drop;
use powderbed::engine::{NoObserver, validate_packing};
use powderbed::job::{JobOutput, run_job};
use powderbed::jobspec::JobSpec;
use powderbed::packing::Packing;

/// The digest of a packing (module doc).
fn digest(p: &Packing) -> u64 {
    powderbed::packing::packing_digest(p)
}

fn run(job: &JobSpec, seed: u64, drops: Option<&[Drop]>) -> JobOutput {
    let out = run_job(job, seed, drops, &mut NoObserver).expect("job runs");
    assert_eq!(out.stats.anomalies, 0, "descents without a valid motion");
    if let Err(e) = validate_packing(&out.packing, job.adhesion.as_ref()) {
        panic!("invariants broken:\n{}", e.join("\n"));
    }
    out
}

/// The 904L preset (configs/jobs/paper-904L-16um.json) in a 100 x 100 um box, 30 um deep.
fn preset_904l_shrunk() -> JobSpec {
    let mut v: serde_json::Value =
        serde_json::from_str(include_str!("../../configs/jobs/paper-904L-16um.json")).unwrap();
    v["box"] = serde_json::json!({"x_um": 100.0, "y_um": 100.0, "z_um": 30.0});
    spec(&v.to_string())
}

/// Drops at five fixed points, forty times each: every drop onto the top of a column lands
/// dead on top of the sphere below it, so the tie-break draws shape this bed.
fn stacked_drops() -> Vec<Drop> {
    let pts = [(20.0, 20.0), (40.0, 20.0), (30.0, 37.0), (60.0, 60.0), (61.0, 60.0)];
    (0..200)
        .map(|i| {
            let (x, y) = pts[i % pts.len()];
            Drop { diameter_um: 10.0, x_um: x, y_um: y }
        })
        .collect()
}

/// `(name, digest, tie-break draws)` of each bed, in the order of [`DIGESTS`].
fn beds() -> Vec<(&'static str, u64, u64)> {
    let mut out = Vec::new();
    let mut add = |name: &'static str, o: JobOutput| {
        out.push((name, digest(&o.packing), o.stats.tie_breaks));
    };
    let mono = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":100,"y_um":100},
            "particles":3000}"#,
    );
    add("monodisperse periodic", run(&mono, 1, None));
    let walls = spec(
        r#"{"psd":{"kind":"lognormal","median_um":8,"sigma":0.3,"min_um":4,"max_um":16},
            "box":{"x_um":80,"y_um":60},"boundary":"walls","particles":2000}"#,
    );
    add("walls", run(&walls, 2, None));
    add("904L shrunk, adhesion", run(&preset_904l_shrunk(), 3, None));
    let ratio20 = spec(
        r#"{"psd":{"kind":"table","basis":"number","bins":[
            {"min_um":1.0,"max_um":1.2,"fraction":0.9},{"min_um":19.0,"max_um":20.0,"fraction":0.1}]},
            "box":{"x_um":100,"y_um":100},"particles":4000}"#,
    );
    add("size ratio 20", run(&ratio20, 4, None));
    let layer = spec(
        r#"{"psd":{"kind":"normal","mean_um":10,"std_um":2,"min_um":6,"max_um":14},
            "box":{"x_um":90,"y_um":90,"z_um":60}}"#,
    );
    add("layer-height stop", run(&layer, 5, None));
    let bond0 = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":100,"y_um":100},
            "particles":2000,"adhesion":{"bond_threshold":0}}"#,
    );
    add("bond_threshold 0", run(&bond0, 6, None));
    let box80 = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":80,"y_um":80},
            "particles":200}"#,
    );
    add("stacked drops (tie-breaks)", run(&box80, 7, Some(&stacked_drops())));
    out
}

/// The digests of contract v3 (package 0.2.0), one per bed of [`beds`].
const DIGESTS: [u64; 7] = [
    0xfe6f_a4b2_8757_147b,
    0xc46f_f2f4_8fc3_fb61,
    0x9cd4_b975_3f85_e585,
    0xaaff_f1fb_ca60_30dd,
    0x714e_188c_1342_0392,
    0x6eda_6297_a7cb_f4c1,
    0x1508_28f0_6cc6_f440,
];

#[test]
fn packings_keep_their_digests_bit_for_bit() {
    let got = beds();
    let table: Vec<String> =
        got.iter().map(|(n, d, t)| format!("{n}: {d:#018x} ({t} tie-break draws)")).collect();
    for ((name, d, _), want) in got.iter().zip(DIGESTS) {
        assert_eq!(
            *d,
            want,
            "the packing of bed \"{name}\" changed: an engine change altered the contract's \
             output (a bug unless the contract's version changed).\nAll beds:\n{}",
            table.join("\n")
        );
    }
    // The last bed exercises the tie-break generator, or it would not guard it.
    assert!(got[6].2 > 0, "{}", table.join("\n"));
}
