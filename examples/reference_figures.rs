//! The reference figures of docs/model.md 6, measured over several seeds:
//! `cargo run --release --no-default-features --example reference_figures`.
//! Prints a Markdown table (mean +- standard deviation over the seeds).

use powderbed::engine::{NoObserver, validate_packing};
use powderbed::job::run_job;
use powderbed::jobspec::{JobSpec, Limits};
use powderbed::packing::RestKind;

fn stats(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let v = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, v.sqrt())
}

fn main() {
    let seeds: Vec<u64> = (1..=5).collect();
    let cases = [
        (
            "monodisperse, no adhesion, 25,000 spheres, 300 x 300 um (30 d)",
            r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":300,"y_um":300},"particles":25000}"#,
        ),
        (
            "monodisperse, no adhesion, 200,000 spheres, 700 x 700 um (70 d)",
            r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":700,"y_um":700},"particles":200000}"#,
        ),
        (
            "monodisperse, adhesion, bond_threshold 0, 25,000 spheres",
            r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":300,"y_um":300},"particles":25000,"adhesion":{"bond_threshold":0}}"#,
        ),
    ];
    println!(
        "| case | seeds | packing fraction (bulk) | coordination (bulk) | coordination (all) | rest kinds (floor/three/stuck/two/hang, seed 1) | invariants |"
    );
    println!("|---|---:|---:|---:|---:|---|---|");
    for (name, json) in cases {
        let spec = JobSpec::from_json(json.as_bytes(), &Limits::default()).expect("valid job");
        let (mut phi, mut cb, mut ca) = (vec![], vec![], vec![]);
        let mut kinds = String::new();
        let mut ok = true;
        for &s in &seeds {
            let out = run_job(&spec, s, None, &mut NoObserver).expect("runs");
            ok &= validate_packing(&out.packing, spec.adhesion.as_ref()).is_ok()
                && out.stats.anomalies == 0;
            phi.push(out.analysis.packing_fraction_bulk.unwrap_or(f64::NAN));
            cb.push(out.analysis.coordination.coordination_bulk.unwrap_or(f64::NAN));
            ca.push(out.analysis.coordination.coordination_mean);
            if s == 1 {
                let c = out.packing.rest_counts();
                kinds = RestKind::ALL
                    .iter()
                    .map(|k| c[*k as usize].to_string())
                    .collect::<Vec<_>>()
                    .join("/");
            }
        }
        let ((pm, ps), (cm, cs), (am, asd)) = (stats(&phi), stats(&cb), stats(&ca));
        println!(
            "| {name} | {} | {pm:.4} +- {ps:.4} | {cm:.4} +- {cs:.4} | {am:.4} +- {asd:.4} | {kinds} | {} |",
            seeds.len(),
            if ok { "hold" } else { "BROKEN" }
        );
    }
}
