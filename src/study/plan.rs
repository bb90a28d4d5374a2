//! The planner: from a study and the measures of the jobs finished so far, the jobs still
//! to run, or the finished table (and fit).
//!
//! Pure and restart-safe by construction: [`next_step`] reads nothing but its arguments, and
//! a job is known by its [`JobKey`] (point, seed index), which a runner stores beside the
//! job. Replaying the same results gives the same next jobs, so a service resumes a study
//! after a restart, or another replica takes it over, from its stored jobs alone; results
//! under keys the study does not plan are ignored. A grid is one batch (every point-seed
//! not yet measured); a fit is a sequence of batches, `k` seeds of its two ends first, then
//! `k` seeds of one point at a time (`fit`). A fit's point `n` is its `n`-th evaluation.

use super::expand::point_job;
use super::fit::{Evaluation, FitOutcome, FitStep, advance};
use super::measure::Measured;
use super::spec::{Study, StudyKind};
use super::table::{Row, Table, mean_std};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;

/// A point-seed of a study: its point (a grid's index in row order, a fit's evaluation
/// number) and the index of its seed (`0..k`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct JobKey {
    /// The point: a grid's index in row order, a fit's evaluation number.
    pub point: u64,
    /// The seed's index, `0..k`.
    pub seed_index: u64,
}

/// The measures of the finished jobs, by key.
pub type Results = BTreeMap<JobKey, Measured>;

/// A job to run.
#[derive(Clone, Debug, PartialEq)]
pub struct PointJob {
    /// The point-seed this job is.
    pub key: JobKey,
    /// `pNNN-seedS`: the run directory's name on the command line.
    pub name: String,
    /// The varied fields' values.
    pub values: Vec<f64>,
    /// The job's seed.
    pub seed: u64,
    /// The job JSON (`expand::point_job`).
    pub job: Value,
}

/// What a study does next.
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    /// Run these jobs (any order, at once), then ask again.
    Run(Vec<PointJob>),
    /// Finished: the table, and a fit's outcome.
    Done {
        /// The study's table, a row a point.
        table: Table,
        /// A fit's outcome (`fit.json`); `None` for a grid.
        fit: Option<FitOutcome>,
    },
}

impl Study {
    /// `pNNN-seedS`, the name of point-seed `key`: the command line's run directory, and the
    /// table's name for a job before a service replaces it by the job's id.
    pub fn point_name(&self, key: JobKey) -> String {
        format!("p{:03}-seed{}", key.point, self.seed(key.point as usize, key.seed_index))
    }
}

/// The jobs of point `p` at `values` that `results` lacks.
fn missing(study: &Study, p: u64, values: &[f64], results: &Results) -> Vec<PointJob> {
    (0..study.seeds)
        .filter_map(|i| {
            let key = JobKey { point: p, seed_index: i };
            let seed = study.seed(p as usize, i);
            (!results.contains_key(&key)).then(|| PointJob {
                key,
                name: study.point_name(key),
                values: values.to_vec(),
                seed,
                job: point_job(study, values, seed),
            })
        })
        .collect()
}

/// The row of point `p` (every seed measured).
fn row(study: &Study, p: u64, values: &[f64], results: &Results) -> Row {
    let seeds: Vec<u64> = (0..study.seeds).map(|i| study.seed(p as usize, i)).collect();
    let got: Vec<Option<&Measured>> =
        (0..study.seeds).map(|i| results.get(&JobKey { point: p, seed_index: i })).collect();
    let (mut means, mut stds) = (Vec::new(), Vec::new());
    for m in 0..study.measures.len() {
        let xs: Vec<Option<f64>> =
            got.iter().map(|g| g.and_then(|g| g.0.get(m).copied().flatten())).collect();
        let (mean, std) = mean_std(&xs);
        means.push(mean);
        stds.push(std);
    }
    Row {
        values: values.to_vec(),
        jobs: (0..study.seeds)
            .map(|i| study.point_name(JobKey { point: p, seed_index: i }))
            .collect(),
        seeds,
        means,
        stds,
    }
}

fn table(study: &Study, rows: Vec<Row>) -> Table {
    Table {
        fields: study.fields().iter().map(|f| f.pointer.clone()).collect(),
        measures: study.measures.iter().map(|m| m.name.to_string()).collect(),
        rows,
    }
}

/// The next step of `study` given `results` (module doc).
pub fn next_step(study: &Study, results: &Results) -> Step {
    match &study.kind {
        StudyKind::Grid(g) => {
            let points = g.points() as u64;
            let todo: Vec<PointJob> = (0..points)
                .flat_map(|p| missing(study, p, &g.point(p as usize), results))
                .collect();
            if !todo.is_empty() {
                return Step::Run(todo);
            }
            let rows = (0..points).map(|p| row(study, p, &g.point(p as usize), results)).collect();
            Step::Done { table: table(study, rows), fit: None }
        }
        StudyKind::Fit(spec) => {
            let m = study.measures.iter().position(|m| m.name == spec.measure).unwrap_or(0);
            let mut rows: Vec<Row> = Vec::new();
            let mut evals: Vec<Evaluation> = Vec::new();
            loop {
                match advance(spec, &evals) {
                    FitStep::Evaluate(xs) => {
                        let first = evals.len() as u64;
                        let todo: Vec<PointJob> = xs
                            .iter()
                            .enumerate()
                            .flat_map(|(j, &x)| missing(study, first + j as u64, &[x], results))
                            .collect();
                        if !todo.is_empty() {
                            return Step::Run(todo);
                        }
                        for (j, &x) in xs.iter().enumerate() {
                            let r = row(study, first + j as u64, &[x], results);
                            evals.push(Evaluation { x, mean: r.means[m], std: r.stds[m] });
                            rows.push(r);
                        }
                    }
                    FitStep::Done(outcome) => {
                        rows.sort_by(|a, b| a.values[0].total_cmp(&b.values[0]));
                        return Step::Done { table: table(study, rows), fit: Some(outcome) };
                    }
                }
            }
        }
    }
}
