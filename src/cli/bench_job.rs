//! `powderbed bench --job [--spheres N]`: the whole job, as a user runs it. A `powderbed run`
//! of the `mono-1e6` bed (or `N` spheres) in a child process, timed from outside; its
//! `summary.json` says how long the deposition, the analysis and the files took; then each
//! file of the run directory is written again in this process and timed on its own. Prints
//! a Markdown table and the ratio of the process's wall time to the deposition alone.

use crate::analysis::analyse;
use crate::export::{RUN_DIR_FILES, Summary, read_run_dir, write_run_file};
use std::process::{Command, ExitCode};
use std::time::Instant;

/// The job file of the engine cases' bed of `n` spheres (`bench::mono_bed`).
fn job_json(n: u64) -> String {
    serde_json::to_string(&super::bench::mono_bed(n).to_request(1)).expect("a job serialises")
}

/// Runs the whole-job benchmark on `n` spheres.
pub fn bench_job(n: u64) -> ExitCode {
    super::bench::in_scratch_dir("job", |tmp| {
        std::fs::create_dir_all(tmp).map_err(|e| e.to_string())?;
        let job = tmp.join("job.json");
        std::fs::write(&job, job_json(n)).map_err(|e| e.to_string())?;
        let exe = std::env::current_exe().map_err(|e| e.to_string())?;
        let out = tmp.join("out");
        let t = Instant::now();
        let run = Command::new(exe).arg("run").arg(&job).arg("--out").arg(&out).output();
        let wall = t.elapsed().as_secs_f64();
        match run {
            Ok(o) if o.status.success() => {}
            Ok(o) => return Err(String::from_utf8_lossy(&o.stderr).into_owned()),
            Err(e) => return Err(e.to_string()),
        }
        let back = read_run_dir(&out).map_err(|e| e.to_string())?;
        let t_s = back.summary.timings_s;
        println!("| phase ({n} spheres, `powderbed run` in a child process) | seconds |");
        println!("|---|---:|");
        println!("| deposition | {:.3} |", t_s.deposition);
        println!("| analysis | {:.3} |", t_s.analysis);
        println!("| writing the files | {:.3} |", t_s.write);
        println!("| process wall time | {wall:.3} |");
        println!("\nwall time / deposition = {:.3}\n", wall / t_s.deposition);

        // Each file again, on its own (the packing as read back is the same bits).
        let spec = back.job.ok_or("the run directory has no job.json")?;
        let analysis = analyse(&back.packing, &spec.analysis);
        let summary: Summary = back.summary.clone();
        let again = tmp.join("again");
        println!("| file | seconds | MB |");
        println!("|---|---:|---:|");
        std::fs::create_dir_all(&again).map_err(|e| e.to_string())?;
        let request = spec.to_request(summary.seed);
        for file in RUN_DIR_FILES {
            let t = Instant::now();
            write_run_file(&again, file, &request, &back.packing, &analysis, &summary)
                .map_err(|e| e.to_string())?;
            let secs = t.elapsed().as_secs_f64();
            let size = std::fs::metadata(again.join(file.name())).map_or(0, |m| m.len());
            println!("| {} | {secs:.3} | {:.1} |", file.name(), size as f64 / 1e6);
        }
        Ok(())
    })
}
