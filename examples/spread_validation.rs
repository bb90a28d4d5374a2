//! The spread layer's validation (docs/model.md 8, docs/validation.md "Spread layers"):
//! prints Markdown tables to stdout (progress to stderr).
//!
//!     cargo run --release --example spread_validation > spread.md
//!
//! 1. One struck layer on a flat plate, for both paper powders, the gap from 1 to 8 d50:
//!    the layer's packing fraction `phi` (mean and half-range over the seeds), the kept
//!    spheres' d50 and d90 against the feed's (coarse exclusion), the coverage.
//! 2. Ten melted layers of 30 um of each powder: the gap layer by layer against the
//!    recurrence `h_(n+1) = t + h_n (1 - phi_n / rho_s)` (to round-off), and against the
//!    closed form `(t / phi) [1 - (1 - phi)^n]` with `phi` the run's `phi_last`.
//!
//! Options: `--seeds N` (default 2), `--quick` (gaps 1, 2, 4, 8 d50; one seed).

use powderbed::analysis::LayerRow;
use powderbed::engine::NoObserver;
use powderbed::job::{JobOutput, run_job};
use powderbed::jobspec::{JobSpec, Limits};
use serde_json::{Value, json};
use std::time::Instant;

/// A paper powder: its preset, its side for the sweep, and its d50 by volume.
struct Powder {
    name: &'static str,
    file: &'static str,
    side_um: f64,
}

const POWDERS: [Powder; 2] = [
    Powder { name: "904L", file: "configs/jobs/paper-904L-16um.json", side_um: 250.0 },
    Powder { name: "Co212-F", file: "configs/jobs/paper-Co212F-16-31um.json", side_um: 400.0 },
];

fn job(p: &Powder, spread: Value, seed: u64) -> JobSpec {
    let text = std::fs::read_to_string(p.file).expect("run from the repository's root");
    let mut v: Value = serde_json::from_str(&text).expect("a preset is JSON");
    v["box"] = json!({"x_um": p.side_um, "y_um": p.side_um});
    let o = v.as_object_mut().expect("an object");
    o.remove("particles");
    o.remove("analysis");
    v["spread"] = spread;
    v["seed"] = json!(seed);
    JobSpec::from_value(&v, &Limits::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn run(spec: &JobSpec) -> JobOutput {
    let t = Instant::now();
    let out = run_job(spec, spec.seed.unwrap_or(1), None, &mut NoObserver).expect("runs");
    let drops: u64 = out.layers.as_ref().map_or(0, |l| l.iter().map(|r| r.dropped).sum());
    eprintln!("  {drops} drops in {:.1} s", t.elapsed().as_secs_f64());
    out
}

/// The d50 by volume of a powder's feed: one layer's drops, measured.
fn feed_d50(rows: &[LayerRow]) -> f64 {
    rows[0].feed_d50_um.expect("a layer has drops")
}

fn mean_half_range(x: &[f64]) -> (f64, f64) {
    let lo = x.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (x.iter().sum::<f64>() / x.len() as f64, (hi - lo) / 2.0)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let seeds: u64 = args
        .iter()
        .position(|a| a == "--seeds")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(if quick { 1 } else { 2 });
    let ratios: &[f64] =
        if quick { &[1.0, 2.0, 4.0, 8.0] } else { &[1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0] };

    println!(
        "### One struck layer on a flat plate against the gap (strike `top`, {seeds} seed(s))\n"
    );
    for p in &POWDERS {
        // The feed's d50 from a layer as thick as the largest gap's feed is long.
        let probe = run(&job(p, json!({"layer_um": 100.0}), 1));
        let d50 = feed_d50(probe.layers.as_deref().expect("a spread job"));
        println!(
            "**{}** ({} x {} um, periodic, the preset's adhesion; feed d50 by volume {d50:.2} um)\n",
            p.name, p.side_um, p.side_um
        );
        println!(
            "| gap / d50 | gap (um) | phi | kept d50 / feed d50 | kept d90 / feed d90 | coverage | drops | removed | releases |"
        );
        println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for &m in ratios {
            let gap = m * d50;
            let mut phis = Vec::new();
            let mut rows = Vec::new();
            for seed in 1..=seeds {
                eprintln!("{} gap {m} d50 seed {seed}", p.name);
                let out = run(&job(p, json!({"layer_um": gap}), seed));
                let r = out.layers.expect("a spread job").remove(0);
                phis.push(r.phi);
                rows.push(r);
            }
            let (phi, half) = mean_half_range(&phis);
            let ratio = |f: fn(&LayerRow) -> (Option<f64>, Option<f64>)| {
                let v: Vec<f64> = rows
                    .iter()
                    .filter_map(|r| match f(r) {
                        (Some(k), Some(fd)) => Some(k / fd),
                        _ => None,
                    })
                    .collect();
                if v.is_empty() { "-".to_string() } else { format!("{:.3}", mean_half_range(&v).0) }
            };
            let n = rows.len() as f64;
            let avg = |f: fn(&LayerRow) -> f64| rows.iter().map(f).sum::<f64>() / n;
            println!(
                "| {m} | {gap:.1} | {phi:.3} ± {half:.3} | {} | {} | {:.3} | {:.0} | {:.0} | {:.0} |",
                ratio(|r| (r.d50_um, r.feed_d50_um)),
                ratio(|r| (r.d90_um, r.feed_d90_um)),
                avg(|r| r.coverage),
                avg(|r| r.dropped as f64),
                avg(|r| r.removed as f64),
                avg(|r| r.released as f64),
            );
        }
        println!();
    }

    println!(
        "### Ten melted layers of 30 um: the gap against the recurrence and its closed form\n"
    );
    for p in &POWDERS {
        eprintln!("{} ten layers", p.name);
        let out = run(&job(p, json!({"layer_um": 30.0, "layers": 10}), 1));
        let rows = out.layers.expect("a spread job");
        let s = out.summary.spread.expect("a spread summary");
        let phi = s.phi_last;
        println!(
            "**{}** ({} x {} um; `phi_last` {phi:.4}, limit `t / phi_last` {:.2} um, within 5% from layer {})\n",
            p.name,
            p.side_um,
            p.side_um,
            s.gap_limit_um.unwrap_or(f64::NAN),
            s.layers_to_95pct.map_or("-".to_string(), |n| n.to_string())
        );
        println!(
            "| layer n | gap h_n (um) | phi_n | t + h_(n-1) (1 - phi_(n-1)) (um) | difference (um) | (t / phi) [1 - (1 - phi)^n] (um) | kept d50 / feed d50 |"
        );
        println!("|---:|---:|---:|---:|---:|---:|---:|");
        for (i, r) in rows.iter().enumerate() {
            let predicted =
                if i == 0 { 30.0 } else { 30.0 + rows[i - 1].gap_um * (1.0 - rows[i - 1].phi) };
            let closed = 30.0 / phi * (1.0 - (1.0 - phi).powi(r.layer as i32));
            let kept = match (r.d50_um, r.feed_d50_um) {
                (Some(k), Some(f)) => format!("{:.3}", k / f),
                _ => "-".into(),
            };
            println!(
                "| {} | {:.3} | {:.4} | {predicted:.3} | {:.1e} | {closed:.3} | {kept} |",
                r.layer,
                r.gap_um,
                r.phi,
                r.gap_um - predicted
            );
        }
        println!();
    }
}
