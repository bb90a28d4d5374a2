//! Calibration sweep of the adhesion parameters against the seed paper's table (docs/model.md 6).
//!
//! Runs the two paper presets (`configs/jobs/paper-904L-16um.json`,
//! `configs/jobs/paper-Co212F-16-31um.json`) over a grid of `gap_nm` and `hamaker_j`, a few
//! seeds per point, one simulation at a time, and prints Markdown tables to stdout (progress
//! goes to stderr). `docs/validation.md` holds its output.
//!
//!     CARGO_TARGET_DIR=/work/target-calib \
//!       cargo run --release --no-default-features --example paper_sweep > sweep.md
//!
//! Options:
//!   --quick            gaps {1, 10, 100}, Hamaker 1e-19 only, one seed
//!   --seeds N          seeds per point (default 3; seeds are 1..=N)
//!   --gaps a,b,..      override the gap list (nm)
//!   --hamaker a,b,..   override the Hamaker list (J)
//!   --thresholds a,..  bond thresholds (default 1); a second threshold adds a second sweep
//!   --preset 904L|Co   run only one preset
//!   --presets-only     run each preset as it stands (its own adhesion), seeds 1..=N, and stop
//!
//! The paper's porosity is the mean over its cube segments with centre counts
//! (`analysis.segments.mean_porosity`); the tables compare that figure and also report the
//! exact bulk porosity (docs/model.md 5) and the apparent porosity of `0 <= z <= H`.

// The tables index parallel arrays (gaps x Hamaker constants) by position.
#![allow(clippy::needless_range_loop)]

use powderbed::analysis::{Analysis, analyse};
use powderbed::engine::NoObserver;
use powderbed::job::run_job;
use powderbed::jobspec::{Adhesion, DEFAULT_BOND_THRESHOLD, DEFAULT_HAMAKER_J, JobSpec, Limits};
use std::time::Instant;

struct Preset {
    name: &'static str,
    file: &'static str,
    /// The paper's table: computed and measured porosity, percent.
    computed: f64,
    measured: f64,
}

const PRESETS: [Preset; 2] = [
    Preset {
        name: "904L",
        file: "configs/jobs/paper-904L-16um.json",
        computed: 53.0,
        measured: 56.0,
    },
    Preset {
        name: "Co212-F",
        file: "configs/jobs/paper-Co212F-16-31um.json",
        computed: 42.0,
        measured: 39.0,
    },
];

/// One run's figures (porosities in percent).
#[derive(Clone, Copy, Debug)]
struct Run {
    particles: u64,
    seg: f64,
    /// Segment porosity with the default cube edge `4 d_max` on the same packing (NaN when
    /// no whole cube fits below `H`).
    seg_default_edge: f64,
    bulk: Option<f64>,
    apparent: f64,
    height: f64,
    coord: f64,
    stuck_frac: f64,
    hang: u64,
    two: u64,
    anomalies: u64,
    secs: f64,
}

/// Mean and spread (half the range, max - min over 2) of several runs of one point.
#[derive(Clone, Debug)]
struct Point {
    runs: Vec<Run>,
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}
fn half_range(v: &[f64]) -> f64 {
    let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    (hi - lo) / 2.0
}

impl Point {
    fn col(&self, f: impl Fn(&Run) -> f64) -> Vec<f64> {
        self.runs.iter().map(f).collect()
    }
    fn seg(&self) -> f64 {
        mean(&self.col(|r| r.seg))
    }
    fn fmt(&self, f: impl Fn(&Run) -> f64 + Copy) -> String {
        let v = self.col(f);
        if v.len() > 1 {
            format!("{:.1} ± {:.1}", mean(&v), half_range(&v))
        } else {
            format!("{:.1}", v[0])
        }
    }
    fn bulk(&self) -> String {
        let v: Vec<f64> = self.runs.iter().filter_map(|r| r.bulk).collect();
        if v.len() < self.runs.len() {
            "—".into()
        } else if v.len() > 1 {
            format!("{:.1} ± {:.1}", mean(&v), half_range(&v))
        } else {
            format!("{:.1}", v[0])
        }
    }
}

fn load(p: &Preset) -> JobSpec {
    let path = format!("{}/{}", env!("CARGO_MANIFEST_DIR"), p.file);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"));
    JobSpec::from_json(&bytes, &Limits::default())
        .unwrap_or_else(|e| panic!("{path} is not a valid job: {e}"))
}

fn run(spec: &JobSpec, seed: u64) -> Run {
    let t = Instant::now();
    let out = run_job(spec, seed, None, &mut NoObserver).expect("job failed");
    let a = &out.analysis;
    let n = a.particles.max(1);
    let mut alt = spec.analysis;
    alt.segment_um = None;
    let seg_default_edge =
        100.0 * analyse(&out.packing, &alt).segments.mean_porosity.unwrap_or(f64::NAN);
    Run {
        seg_default_edge,
        particles: a.particles,
        seg: 100.0 * a.segments.mean_porosity.unwrap_or(f64::NAN),
        bulk: a.porosity_bulk.map(|p| 100.0 * p),
        apparent: 100.0 * a.porosity_apparent.unwrap_or(f64::NAN),
        height: a.surface.height_mean_um,
        coord: a.coordination.coordination_mean,
        stuck_frac: a.rest_counts.stuck as f64 / n as f64,
        hang: a.rest_counts.hang,
        two: a.rest_counts.two,
        anomalies: out.stats.anomalies,
        secs: t.elapsed().as_secs_f64(),
    }
}

fn list(s: &str) -> Vec<f64> {
    s.split(',').map(|x| x.trim().parse().expect("a number")).collect()
}

struct Opts {
    gaps: Vec<f64>,
    hamakers: Vec<f64>,
    thresholds: Vec<f64>,
    seeds: u64,
    only: Option<String>,
    presets_only: bool,
}

fn opts() -> Opts {
    let mut o = Opts {
        gaps: vec![1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0],
        hamakers: vec![1e-20, 1e-19, 1e-18],
        thresholds: vec![DEFAULT_BOND_THRESHOLD],
        seeds: 3,
        only: None,
        presets_only: false,
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < args.len() {
        let val = |i: usize| args.get(i + 1).expect("option needs a value").as_str();
        match args[i].as_str() {
            "--quick" => {
                o.gaps = vec![1.0, 10.0, 100.0];
                o.hamakers = vec![DEFAULT_HAMAKER_J];
                o.seeds = 1;
            }
            "--seeds" => {
                o.seeds = val(i).parse().expect("--seeds N");
                i += 1;
            }
            "--gaps" => {
                o.gaps = list(val(i));
                i += 1;
            }
            "--hamaker" => {
                o.hamakers = list(val(i));
                i += 1;
            }
            "--thresholds" => {
                o.thresholds = list(val(i));
                i += 1;
            }
            "--preset" => {
                o.only = Some(val(i).to_string());
                i += 1;
            }
            "--presets-only" => o.presets_only = true,
            other => panic!("unknown option {other}"),
        }
        i += 1;
    }
    o
}

fn main() {
    let o = opts();
    let presets: Vec<&Preset> = PRESETS
        .iter()
        .filter(|p| o.only.as_deref().is_none_or(|n| p.name.starts_with(n)))
        .collect();
    let cmd: Vec<String> = std::env::args().skip(1).collect();
    println!(
        "<!-- generated by: cargo run --release --no-default-features --example paper_sweep{}{} -->\n",
        if cmd.is_empty() { "" } else { " -- " },
        cmd.join(" ")
    );

    if o.presets_only {
        println!(
            "| preset | seed | N | H um | segments % | bulk % | apparent % | coord | stuck % | two | hang | anomalies | s |"
        );
        println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
        for p in &presets {
            let spec = load(p);
            for seed in 1..=o.seeds {
                let r = run(&spec, seed);
                print_run_row(p.name, seed, &r);
            }
        }
        return;
    }

    // results[preset][threshold][hamaker][gap]
    let mut results: Vec<Vec<Vec<Vec<Point>>>> = vec![];
    for p in &presets {
        let base = load(p);
        let density = base.adhesion.map(|a| a.density_kg_m3).expect("paper presets have adhesion");
        let d = &base.psd;
        eprintln!(
            "{}: d {:.2}..{:.2} um, number-mean d {:.2} um, mean volume {:.1} um^3, box {} x {} x {:?}, estimated {} spheres",
            p.name,
            d.d_min(),
            d.d_max(),
            d.mean_diameter_um(),
            d.mean_volume_um3(),
            base.lx_um,
            base.ly_um,
            base.layer_height_um,
            base.estimated_spheres()
        );
        let mut per_t = vec![];
        for &bt in &o.thresholds {
            let mut per_h = vec![];
            for &ha in &o.hamakers {
                let mut per_g = vec![];
                for &gap in &o.gaps {
                    let mut spec = base.clone();
                    spec.adhesion = Some(Adhesion {
                        hamaker_j: ha,
                        gap_nm: gap,
                        density_kg_m3: density,
                        bond_threshold: bt,
                    });
                    let runs: Vec<Run> = (1..=o.seeds)
                        .map(|seed| {
                            let r = run(&spec, seed);
                            eprintln!(
                                "  {} bt {bt} Ha {ha:e} gap {gap} seed {seed}: N {} seg {:.2} bulk {:?} app {:.2} stuck {:.3} {:.1}s",
                                p.name, r.particles, r.seg, r.bulk, r.apparent, r.stuck_frac, r.secs
                            );
                            r
                        })
                        .collect();
                    per_g.push(Point { runs });
                }
                per_h.push(per_g);
            }
            per_t.push(per_h);
        }
        results.push(per_t);
    }

    for (ti, &bt) in o.thresholds.iter().enumerate() {
        for (pi, p) in presets.iter().enumerate() {
            println!(
                "\n### {} — segment porosity %, `bond_threshold` {bt} (mean ± half-range over {} seed(s))\n",
                p.name, o.seeds
            );
            print!("| gap nm |");
            for ha in &o.hamakers {
                print!(" Ha {ha:e} J |");
            }
            println!();
            print!("| --- |");
            for _ in &o.hamakers {
                print!(" --- |");
            }
            println!();
            for (gi, gap) in o.gaps.iter().enumerate() {
                print!("| {gap} |");
                for hi in 0..o.hamakers.len() {
                    print!(" {} |", results[pi][ti][hi][gi].fmt(|r| r.seg));
                }
                println!();
            }
            println!(
                "\nDetail ({}): N placed, bulk (exact, docs/model.md 5) and apparent (0..H) porosity %, mean coordination, stuck fraction %, rest kinds `two`/`hang`, anomalies, seconds per run.\n",
                p.name
            );
            println!(
                "| Ha J | gap nm | N | bulk % | apparent % | H um | coord | stuck % | two | hang | anomalies | s/run |"
            );
            println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
            for (hi, ha) in o.hamakers.iter().enumerate() {
                for (gi, gap) in o.gaps.iter().enumerate() {
                    let pt = &results[pi][ti][hi][gi];
                    println!(
                        "| {ha:e} | {gap} | {:.0} | {} | {} | {:.1} | {:.2} | {:.1} | {:.0} | {:.0} | {} | {:.1} |",
                        mean(&pt.col(|r| r.particles as f64)),
                        pt.bulk(),
                        pt.fmt(|r| r.apparent),
                        mean(&pt.col(|r| r.height)),
                        mean(&pt.col(|r| r.coord)),
                        100.0 * mean(&pt.col(|r| r.stuck_frac)),
                        mean(&pt.col(|r| r.two as f64)),
                        mean(&pt.col(|r| r.hang as f64)),
                        pt.runs.iter().map(|r| r.anomalies).sum::<u64>(),
                        mean(&pt.col(|r| r.secs)),
                    );
                }
            }
        }

        // Score: at each Hamaker constant, the sum over the presets of the squared differences
        // (percentage points) of the mean segment porosity from the paper's figures.
        if presets.len() == PRESETS.len() {
            for (label, target) in [
                ("computed (53, 42)", [PRESETS[0].computed, PRESETS[1].computed]),
                ("measured (56, 39)", [PRESETS[0].measured, PRESETS[1].measured]),
            ] {
                println!(
                    "\n### Score vs the paper's {label}, `bond_threshold` {bt}: sum of squared differences, percentage points²\n"
                );
                print!("| gap nm | 904L seg % | Co212-F seg % | 904L seg %, 4 d_max cubes |");
                for ha in &o.hamakers {
                    print!(" SSE Ha {ha:e} |");
                }
                println!();
                print!("| --- | --- | --- | --- |");
                for _ in &o.hamakers {
                    print!(" --- |");
                }
                println!();
                let dh = o.hamakers.iter().position(|&h| h == DEFAULT_HAMAKER_J).unwrap_or(0);
                let mut best = (f64::INFINITY, 0.0);
                for (gi, gap) in o.gaps.iter().enumerate() {
                    print!(
                        "| {gap} | {:.1} | {:.1} | {:.1} |",
                        results[0][ti][dh][gi].seg(),
                        results[1][ti][dh][gi].seg(),
                        mean(&results[0][ti][dh][gi].col(|r| r.seg_default_edge))
                    );
                    for hi in 0..o.hamakers.len() {
                        let sse: f64 = (0..2)
                            .map(|pi| (results[pi][ti][hi][gi].seg() - target[pi]).powi(2))
                            .sum();
                        if hi == dh && sse < best.0 {
                            best = (sse, *gap);
                        }
                        print!(" {sse:.1} |");
                    }
                    println!();
                }
                println!(
                    "\nBest gap at Ha {:e} J: **{} nm** (SSE {:.1}).",
                    o.hamakers[dh], best.1, best.0
                );
            }
        }
    }
    checks(&presets, o.seeds);
}

/// At each preset's own adhesion (the defaults once calibrated): the segment porosity for
/// other cube edges on the same packings, and the bulk porosity of a bed four times as thick.
fn checks(presets: &[&Preset], seeds: u64) {
    println!("\n### Sensitivity to the segment edge (each preset as it stands, same packings)\n");
    println!(
        "| preset | segment edge um | cubes nx x ny x nz | segments % | apparent % | bulk % |"
    );
    println!("| --- | --- | --- | --- | --- | --- |");
    for p in presets {
        let spec = load(p);
        let h = spec.layer_height_um.unwrap_or(0.0);
        let own = spec.analysis.segment_um;
        let dmax = spec.psd.d_max();
        let edges: Vec<(String, Option<f64>)> = vec![
            ("preset".into(), own),
            ("4 d_max (default)".into(), Some(4.0 * dmax)),
            ("H / 2".into(), Some(h / 2.0)),
        ];
        let packings: Vec<_> = (1..=seeds)
            .map(|seed| run_job(&spec, seed, None, &mut NoObserver).expect("job failed").packing)
            .collect();
        for (label, edge) in edges {
            let mut params = spec.analysis;
            params.segment_um = edge;
            let an: Vec<_> = packings.iter().map(|pk| analyse(pk, &params)).collect();
            let seg: Vec<f64> =
                an.iter().map(|a| 100.0 * a.segments.mean_porosity.unwrap_or(f64::NAN)).collect();
            let app: Vec<f64> =
                an.iter().map(|a| 100.0 * a.porosity_apparent.unwrap_or(f64::NAN)).collect();
            let bulk: Vec<f64> =
                an.iter().filter_map(|a| a.porosity_bulk.map(|b| 100.0 * b)).collect();
            let g = &an[0].segments;
            let seg_s = if g.mean_porosity.is_none() {
                "— (no whole cube below H)".to_string()
            } else {
                format!("{:.1} ± {:.1}", mean(&seg), half_range(&seg))
            };
            println!(
                "| {} | {} = {:.1} | {} x {} x {} | {} | {:.1} | {} |",
                p.name,
                label,
                g.edge_um,
                g.nx,
                g.ny,
                g.nz,
                seg_s,
                mean(&app),
                if bulk.is_empty() { "—".into() } else { format!("{:.1}", mean(&bulk)) }
            );
        }
    }

    println!(
        "\n### Bulk check: the same powders in a bed four times as thick (same box, same adhesion)\n"
    );
    println!(
        "| preset | layer um | N | bulk slab um | bulk % (exact) | segments % | apparent % | coord bulk | stuck % |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for p in presets {
        let mut spec = load(p);
        let h = 4.0 * spec.layer_height_um.unwrap_or(0.0);
        spec.layer_height_um = Some(h);
        let mut rows = vec![];
        for seed in 1..=seeds.min(2) {
            let out = run_job(&spec, seed, None, &mut NoObserver).expect("job failed");
            rows.push(out.analysis);
        }
        let a = &rows[0];
        let f = |g: &dyn Fn(&Analysis) -> Option<f64>| {
            let v: Vec<f64> = rows.iter().filter_map(g).collect();
            if v.is_empty() {
                "—".to_string()
            } else {
                format!("{:.1} ± {:.1}", mean(&v), half_range(&v))
            }
        };
        println!(
            "| {} | {h} | {:.0} | {} | {} | {} | {} | {} | {:.1} |",
            p.name,
            mean(&rows.iter().map(|a| a.particles as f64).collect::<Vec<_>>()),
            a.bulk_slab_um.map_or("—".into(), |[lo, hi]| format!("{lo:.0}..{hi:.0}")),
            f(&|a| a.porosity_bulk.map(|x| 100.0 * x)),
            f(&|a| a.segments.mean_porosity.map(|x| 100.0 * x)),
            f(&|a| a.porosity_apparent.map(|x| 100.0 * x)),
            f(&|a| a.coordination.coordination_bulk),
            100.0 * a.rest_counts.stuck as f64 / a.particles.max(1) as f64,
        );
    }
}

fn print_run_row(name: &str, seed: u64, r: &Run) {
    println!(
        "| {name} | {seed} | {} | {:.1} | {:.1} | {} | {:.1} | {:.2} | {:.1} | {} | {} | {} | {:.1} |",
        r.particles,
        r.height,
        r.seg,
        r.bulk.map_or("—".into(), |b| format!("{b:.1}")),
        r.apparent,
        r.coord,
        100.0 * r.stuck_frac,
        r.two,
        r.hang,
        r.anomalies,
        r.secs
    );
}
