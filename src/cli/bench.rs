//! `powderbed bench`: deposition speed and peak memory.
//!
//! Each case runs in a child process of its own (`powderbed bench --case NAME`), so its peak
//! resident memory (`VmHWM` of `/proc/self/status`) is its own. Cases: monodisperse beds of
//! 10^4, 10^5 and 10^6 spheres (no adhesion, periodic, same bed height ~36 d for all, so
//! the ratio of times measures the scaling alone), and 10^5 spheres of the 904L preset with
//! adhesion (its box widened to hold them at the preset's layer height), and 10^5 spheres of
//! a size ratio of 20 (90% by number of 1-1.2 um, 10% of 19-20 um; no adhesion).
//! `mono-1e7` (10^7 spheres, the same bed height) runs only when named in `--cases`;
//! `spread-904L` (ten spread layers of 30 um of the 904L preset on 250 x 250 um,
//! docs/model.md 8) too, and reports the share of its time the strike-offs and releases
//! took beside the pours.
//!
//! `--threads 1,2` runs every case on each thread count; the repetitions are interleaved
//! (every case and count once, then again), so that a machine whose speed drifts by the
//! hour still gives a fair ratio, and the table ends with each count's speed-up over one
//! thread and the share of descents the parallel scheduler computed again. With
//! `--repeat N` the speed-up is given twice: between the fastest runs, and as the median
//! (and range) of the N rounds' own ratios, each round's runs being minutes apart at most:
//! on a machine whose speed moves between rounds, the median is the steadier figure.

use crate::engine::{NoObserver, deposit_on};
use crate::jobspec::{AnalysisParams, Boundary, JobSpec, Limits};
use crate::psd::SizeDistribution;
use std::process::{Command, ExitCode};
use std::time::Instant;

/// The 904L preset the adhesion case starts from.
const PRESET_904L: &str = include_str!("../../configs/jobs/paper-904L-16um.json");

/// `powderbed bench`.
#[derive(Clone, Debug, clap::Args)]
pub struct BenchArgs {
    /// Run one case in this process and print its result as a JSON line.
    #[arg(long)]
    pub case: Option<String>,
    /// Cases to run (default: all).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "mono-1e4,mono-1e5,mono-1e6,904L-1e5,ratio20-1e5"
    )]
    pub cases: Vec<String>,
    /// Deposition threads, one or several counts (comma-separated); default: every core.
    #[arg(long, value_delimiter = ',', value_name = "N")]
    pub threads: Vec<std::num::NonZeroUsize>,
    /// Repetitions of each case; the fastest is reported.
    #[arg(long, default_value_t = 1)]
    pub repeat: u32,
    /// Instead of the cases: time each export and figure of a bed (`bench_figures`).
    #[arg(long)]
    pub figures: bool,
    /// Instead of the cases: the whole job, `powderbed run` timed from outside, by phase
    /// and file (`bench_job`).
    #[arg(long)]
    pub job: bool,
    /// Spheres of the `--figures` or `--job` bed.
    #[arg(long, default_value_t = 1_000_000)]
    pub spheres: u64,
}

/// The monodisperse bed of `n` spheres every engine case, the figures and the whole-job
/// benchmark use: 10 um, periodic, in a square box sized so that every bed is about 36
/// diameters deep.
pub(super) fn mono_bed(n: u64) -> JobSpec {
    let d = 10.0;
    let l = d * (n as f64 / 40.0).sqrt();
    JobSpec {
        psd: SizeDistribution::monodisperse(d),
        lx_um: l,
        ly_um: l,
        layer_height_um: None,
        particles: Some(n),
        boundary: Boundary::Periodic,
        adhesion: None,
        seed: Some(1),
        analysis: AnalysisParams::default(),
        drops: None,
        spread: None,
    }
}

/// Runs `body` in a fresh scratch directory named after `label` (removed afterwards,
/// whatever happens) and turns its outcome into the benchmark's exit status.
pub(super) fn in_scratch_dir(
    label: &str,
    body: impl FnOnce(&std::path::Path) -> Result<(), String>,
) -> ExitCode {
    let tmp = std::env::temp_dir().join(format!("powderbed-bench-{label}-{}", std::process::id()));
    let result = body(&tmp);
    let _ = std::fs::remove_dir_all(&tmp);
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("powderbed bench: {e}");
            ExitCode::FAILURE
        }
    }
}

fn case_spec(name: &str) -> Option<JobSpec> {
    let mono = mono_bed;
    match name {
        "mono-1e4" => Some(mono(10_000)),
        "mono-1e5" => Some(mono(100_000)),
        "mono-1e6" => Some(mono(1_000_000)),
        "mono-1e7" => Some(mono(10_000_000)),
        "ratio20-1e5" => {
            // Size ratio 20, the neighbour grid's hardest case.
            let json = r#"{"psd":{"kind":"table","basis":"number","bins":[
                {"min_um":1.0,"max_um":1.2,"fraction":0.9},{"min_um":19.0,"max_um":20.0,"fraction":0.1}]},
                "box":{"x_um":400,"y_um":400},"particles":100000,"seed":1}"#;
            JobSpec::from_json(json.as_bytes(), &Limits::default()).ok()
        }
        "904L-1e5" => {
            let mut s = JobSpec::from_json(PRESET_904L.as_bytes(), &Limits::default()).ok()?;
            let n = 100_000u64;
            let h = s.layer_height_um.unwrap_or(80.0);
            // Area that holds n spheres at the preset's height with room to spare.
            let area = n as f64 * s.psd.mean_volume_um3() / (0.45 * h);
            s.lx_um = area.sqrt();
            s.ly_um = area.sqrt();
            s.particles = Some(n);
            s.layer_height_um = None;
            s.seed = Some(1);
            Some(s)
        }
        "spread-904L" => {
            // Ten layers of 30 um of the 904L powder on 250 x 250 um (docs/model.md 8).
            let mut job: serde_json::Value = serde_json::from_str(PRESET_904L).ok()?;
            job["box"] = serde_json::json!({"x_um": 250.0, "y_um": 250.0});
            job.as_object_mut()?.remove("particles");
            job["spread"] = serde_json::json!({"layer_um": 30.0, "layers": 10});
            job["seed"] = serde_json::json!(1);
            JobSpec::from_value(&job, &Limits::default()).ok()
        }
        _ => None,
    }
}

fn run_case(name: &str, threads: usize) -> ExitCode {
    let Some(spec) = case_spec(name) else {
        eprintln!("powderbed bench: unknown case {name}");
        return ExitCode::from(2);
    };
    if spec.spread.is_some() {
        return run_spread_case(name, &spec, threads);
    }
    let start = Instant::now();
    let (p, stats) = match deposit_on(&spec, 1, None, threads, &mut NoObserver) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("powderbed bench: {e}");
            return ExitCode::FAILURE;
        }
    };
    let secs = start.elapsed().as_secs_f64();
    let n = p.spheres.len() as f64;
    let rss = crate::memory::peak_rss_bytes().unwrap_or(0);
    println!(
        "{}",
        serde_json::json!({
            "case": name, "spheres": p.spheres.len(), "seconds": secs, "spheres_per_s": n / secs,
            "peak_rss_bytes": rss, "rss_bytes_per_sphere": rss as f64 / n,
            "engine_heap_bytes_per_sphere": stats.heap_bytes as f64 / n,
            "events_per_sphere": stats.events as f64 / n, "anomalies": stats.anomalies,
            "tie_breaks": stats.tie_breaks, "threads": threads,
            "recomputed_share": stats.recomputed as f64 / n,
            "digest": format!("{:#018x}", crate::packing::packing_digest(&p)),
        })
    );
    ExitCode::SUCCESS
}

/// A spread case: its drops per second (the pours' and the releases' time together), and
/// the share of the time the strike-offs and releases took beside the pours'.
fn run_spread_case(name: &str, spec: &JobSpec, threads: usize) -> ExitCode {
    let start = Instant::now();
    let run = match crate::engine::spread_on(spec, 1, threads, &mut NoObserver) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("powderbed bench: {e}");
            return ExitCode::FAILURE;
        }
    };
    let secs = start.elapsed().as_secs_f64();
    let drops: u64 = run.layers.iter().map(|l| l.dropped).sum();
    let released: u64 = run.layers.iter().map(|l| l.released).sum();
    let n = drops as f64;
    let rss = crate::memory::peak_rss_bytes().unwrap_or(0);
    println!(
        "{}",
        serde_json::json!({
            "case": name, "spheres": drops, "seconds": secs, "spheres_per_s": n / secs,
            "peak_rss_bytes": rss, "rss_bytes_per_sphere": rss as f64 / n,
            "engine_heap_bytes_per_sphere": run.stats.heap_bytes as f64 / n,
            "events_per_sphere": run.stats.events as f64 / n, "anomalies": run.stats.anomalies,
            "tie_breaks": run.stats.tie_breaks, "threads": threads,
            "recomputed_share": run.stats.recomputed as f64 / n,
            "digest": format!("{:#018x}", crate::packing::packing_digest(&run.packing)),
            "layers": run.layers.len(), "kept": run.packing.spheres.len(), "released": released,
            "pour_s": run.pour_s, "release_s": run.release_s,
            "release_share_of_pour": run.release_s / run.pour_s,
        })
    );
    ExitCode::SUCCESS
}

/// The median of `x` (the mean of the middle two for an even count) and its smallest and
/// largest values; `None` when `x` is empty or holds a NaN.
fn median_and_range(x: &[f64]) -> Option<(f64, f64, f64)> {
    if x.is_empty() || x.iter().any(|v| v.is_nan()) {
        return None;
    }
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) };
    Some((median, v[0], v[n - 1]))
}

/// Runs the benchmark; prints a Markdown table on stdout.
pub fn bench(a: BenchArgs) -> ExitCode {
    if a.figures {
        return super::bench_figures::bench_figures(a.spheres);
    }
    if a.job {
        return super::bench_job::bench_job(a.spheres);
    }
    let counts: Vec<usize> = if a.threads.is_empty() {
        vec![super::run::threads_or_all(None)]
    } else {
        a.threads.iter().map(|t| t.get()).collect()
    };
    if let Some(c) = &a.case {
        return run_case(c, counts[0]);
    }
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            eprintln!("powderbed bench: {e}");
            return ExitCode::FAILURE;
        }
    };
    // The fastest run of each (case, threads), the repetitions interleaved; and every
    // round's seconds.
    let mut best: Vec<Option<serde_json::Value>> = vec![None; a.cases.len() * counts.len()];
    let mut rounds: Vec<Vec<f64>> = vec![Vec::new(); a.cases.len() * counts.len()];
    for _ in 0..a.repeat.max(1) {
        for (ci, case) in a.cases.iter().enumerate() {
            for (ti, t) in counts.iter().enumerate() {
                let args = ["bench", "--case", case, "--threads", &t.to_string()];
                let out = match Command::new(&exe).args(args).output() {
                    Ok(o) if o.status.success() => o,
                    Ok(o) => {
                        eprintln!("{case}: {}", String::from_utf8_lossy(&o.stderr));
                        return ExitCode::FAILURE;
                    }
                    Err(e) => {
                        eprintln!("{case}: {e}");
                        return ExitCode::FAILURE;
                    }
                };
                let v: serde_json::Value = match serde_json::from_slice(&out.stdout) {
                    Ok(v) => v,
                    Err(e) => {
                        eprintln!("{case}: bad output: {e}");
                        return ExitCode::FAILURE;
                    }
                };
                if let Some(s) = v["seconds"].as_f64() {
                    rounds[ci * counts.len() + ti].push(s);
                }
                let slot = &mut best[ci * counts.len() + ti];
                if slot.as_ref().is_none_or(|b| v["seconds"].as_f64() < b["seconds"].as_f64()) {
                    *slot = Some(v);
                }
            }
        }
    }
    println!(
        "| case | threads | spheres | seconds | spheres/s | peak RSS (MB) | RSS bytes/sphere | engine heap bytes/sphere | events/sphere | recomputed |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let secs = |ci: usize, ti: usize| {
        best[ci * counts.len() + ti].as_ref().and_then(|v| v["seconds"].as_f64())
    };
    for (ci, case) in a.cases.iter().enumerate() {
        for (ti, t) in counts.iter().enumerate() {
            let Some(v) = &best[ci * counts.len() + ti] else { continue };
            let f = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
            println!(
                "| {case} | {t} | {} | {:.3} | {:.0} | {:.1} | {:.0} | {:.0} | {:.2} | {:.2}% |",
                v["spheres"],
                f("seconds"),
                f("spheres_per_s"),
                f("peak_rss_bytes") / 1e6,
                f("rss_bytes_per_sphere"),
                f("engine_heap_bytes_per_sphere"),
                f("events_per_sphere"),
                100.0 * f("recomputed_share"),
            );
        }
    }
    for (ci, case) in a.cases.iter().enumerate() {
        for (ti, t) in counts.iter().enumerate() {
            let Some(v) = &best[ci * counts.len() + ti] else { continue };
            if let Some(share) = v["release_share_of_pour"].as_f64() {
                println!(
                    "\n{case}, {t} threads: {} layers, {} drops, {} kept, {} releases; pours {:.3} s, \
                     strike-offs and releases {:.3} s ({:.1}% of the pours)",
                    v["layers"],
                    v["spheres"],
                    v["kept"],
                    v["released"],
                    v["pour_s"].as_f64().unwrap_or(f64::NAN),
                    v["release_s"].as_f64().unwrap_or(f64::NAN),
                    100.0 * share
                );
            }
        }
    }
    if let Some(one) = counts.iter().position(|&t| t == 1) {
        for (ci, case) in a.cases.iter().enumerate() {
            for (ti, t) in counts.iter().enumerate() {
                if let (Some(s1), Some(st), true) = (secs(ci, one), secs(ci, ti), *t != 1) {
                    println!("\n{case}: {t} threads {:.2}x one thread", s1 / st);
                    let (r1, rt) =
                        (&rounds[ci * counts.len() + one], &rounds[ci * counts.len() + ti]);
                    let ratios: Vec<f64> = r1.iter().zip(rt).map(|(a, b)| a / b).collect();
                    if let Some((median, lo, hi)) = median_and_range(&ratios)
                        && ratios.len() > 1
                    {
                        println!(
                            "{case}: {t} threads, the {} rounds' own ratios: median {median:.2}x \
                             ({lo:.2}-{hi:.2}x)",
                            ratios.len()
                        );
                    }
                }
            }
        }
    }
    let case_secs = |name: &str| a.cases.iter().position(|c| c == name).and_then(|ci| secs(ci, 0));
    if let (Some(a6), Some(a5)) = (case_secs("mono-1e6"), case_secs("mono-1e5")) {
        println!("\ntime(10^6) / time(10^5) = {:.2}", a6 / a5);
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::median_and_range;

    #[test]
    fn the_median_of_the_rounds_is_the_middle_one_or_the_mean_of_the_middle_two() {
        assert_eq!(median_and_range(&[1.7, 1.2, 1.6]), Some((1.6, 1.2, 1.7)));
        assert_eq!(median_and_range(&[2.0, 1.0, 1.5, 1.6]), Some((1.55, 1.0, 2.0)));
        assert_eq!(median_and_range(&[]), None);
        assert_eq!(median_and_range(&[1.0, f64::NAN]), None);
    }
}
