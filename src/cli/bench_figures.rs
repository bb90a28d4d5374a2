//! `powderbed bench --figures [--spheres N]`: the time of each export and each figure for a
//! bed of `N` spheres (default 10^6, the monodisperse bed of the `mono-1e6` case), and of
//! every figure together. The bed is deposited first (not timed); each export is written to a
//! file in a temporary directory, each figure drawn to SVG and rasterised to PNG in memory.
//! Prints a Markdown table.

use crate::analysis::analyse;
use crate::engine::{NoObserver, deposit_with_stats};
use crate::export::{PACKING_FORMATS, read_run_dir, write_packing_file};
use crate::figures::{self, Figure, Input, Options};
use std::process::ExitCode;
use std::time::Instant;

/// Runs the figure benchmark on a bed of `n` spheres.
pub fn bench_figures(n: u64) -> ExitCode {
    let spec = super::bench::mono_bed(n);
    let t = Instant::now();
    let packing = match deposit_with_stats(&spec, 1, None, &mut NoObserver) {
        Ok((p, _)) => p,
        Err(e) => {
            eprintln!("powderbed bench: {e}");
            return ExitCode::FAILURE;
        }
    };
    eprintln!("deposited {} spheres in {:.1} s", packing.spheres.len(), t.elapsed().as_secs_f64());
    super::bench::in_scratch_dir("figures", |tmp| {
        let a = analyse(&packing, &spec.analysis);
        let summary = crate::export::Summary::new(&a, 1, 0.0, 0.0);
        crate::export::write_run_dir(tmp, &spec.to_request(1), &packing, &a, &summary, None)
            .map_err(|e| e.to_string())?;
        println!("| step ({} spheres) | seconds | output (MB) |", packing.spheres.len());
        println!("|---|---:|---:|");
        let t = Instant::now();
        let back = read_run_dir(tmp).map_err(|e| e.to_string())?;
        let analysis = analyse(&back.packing, &spec.analysis);
        println!("| read run directory + analyse | {:.3} | |", t.elapsed().as_secs_f64());
        for f in PACKING_FORMATS {
            let t = Instant::now();
            write_packing_file(tmp, f, &back.packing).map_err(|e| e.to_string())?;
            let secs = t.elapsed().as_secs_f64();
            let mb = std::fs::metadata(tmp.join(f.name())).map_or(0.0, |m| m.len() as f64 / 1e6);
            println!("| export {} | {secs:.3} | {mb:.1} |", f.format_name().unwrap_or_default());
        }
        let input = Input {
            packing: &back.packing,
            analysis: &analysis,
            job: back.job.as_ref(),
            layers: back.layers.as_deref(),
        };
        let opts = Options::default();
        let all = Instant::now();
        for fig in Figure::of_bed(back.layers.is_some()) {
            let t = Instant::now();
            let svg = figures::render_svg(fig, &input, &opts).map_err(|e| e.to_string())?;
            let t_svg = t.elapsed().as_secs_f64();
            let png = figures::svg_to_png(&svg).map_err(|e| e.to_string())?;
            let secs = t.elapsed().as_secs_f64();
            println!(
                "| figure {} (SVG {t_svg:.3} s + PNG {:.3} s) | {secs:.3} | {:.1} + {:.1} |",
                fig.name(),
                secs - t_svg,
                svg.len() as f64 / 1e6,
                png.len() as f64 / 1e6
            );
        }
        println!("| every figure, SVG and PNG | {:.3} | |", all.elapsed().as_secs_f64());
        let bound = crate::budget::Footprint::of(&spec, None).figures_peak_bytes();
        println!(
            "\npeak RSS {:.0} MB; the budget's bound of a figures process {:.0} MB",
            crate::memory::peak_rss_bytes().unwrap_or(0) as f64 / 1e6,
            bound as f64 / 1e6
        );
        Ok(())
    })
}
