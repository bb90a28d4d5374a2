//! A study's table: a row a point, with exactly these columns: each varied field, named by
//! its pointer (`/adhesion/gap_nm`); `seeds`, the seeds the point ran; `MEASURE_mean` and
//! `MEASURE_std` for each measure; `jobs`, the point's jobs (run directories' names on the
//! command line, job IDs in a service), in seed order.
//!
//! `mean` is the sum over the seeds, in seed order, divided by their number; `std` is the
//! sample standard deviation (divisor `n - 1`), `0` for one seed. Either is empty (CSV) or
//! `null` (JSON) when some seed's summary has the measure `null` (a bulk porosity of a layer
//! too thin for a bulk slab). Numbers are written as the shortest decimal that parses back
//! to the same bits, so the CSV, the JSON and the jobs' own summaries agree exactly.
//!
//! CSV: one header line, the lists (`seeds`, `jobs`) space-separated. JSON: `{"columns":
//! [...], "rows": [{COLUMN: value, ...}, ...]}`, the same rows, the lists as arrays.

use serde_json::{Map, Value};
use std::io::{self, Write};

/// One point of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The varied fields' values, in column order.
    pub values: Vec<f64>,
    /// The seeds run, in order.
    pub seeds: Vec<u64>,
    /// Per measure, in column order.
    pub means: Vec<Option<f64>>,
    /// Per measure, the sample standard deviation (`n - 1`; 0 for one seed).
    pub stds: Vec<Option<f64>>,
    /// The jobs, one per seed.
    pub jobs: Vec<String>,
}

/// The table of a study.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// The varied fields' pointers.
    pub fields: Vec<String>,
    /// The measures' names.
    pub measures: Vec<String>,
    /// One row per point, in grid order or in the fit's order of evaluation.
    pub rows: Vec<Row>,
}

/// The mean and sample standard deviation of `xs` (module doc); `None` for an empty list or
/// when any is `None`.
pub fn mean_std(xs: &[Option<f64>]) -> (Option<f64>, Option<f64>) {
    let Some(v) = xs.iter().copied().collect::<Option<Vec<f64>>>().filter(|v| !v.is_empty()) else {
        return (None, None);
    };
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let std = if v.len() < 2 {
        0.0
    } else {
        (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)).sqrt()
    };
    (Some(mean), Some(std))
}

fn num(x: Option<f64>) -> Value {
    x.and_then(serde_json::Number::from_f64).map_or(Value::Null, Value::Number)
}

impl Table {
    /// The column names, in order.
    pub fn columns(&self) -> Vec<String> {
        let mut c = self.fields.clone();
        c.push("seeds".into());
        for m in &self.measures {
            c.push(format!("{m}_mean"));
            c.push(format!("{m}_std"));
        }
        c.push("jobs".into());
        c
    }

    /// Replaces each job's name with `id(name)` (a service's job IDs for the run names).
    pub fn map_jobs(&mut self, id: impl Fn(&str) -> String) {
        for r in &mut self.rows {
            for j in &mut r.jobs {
                *j = id(j);
            }
        }
    }

    /// The index of `measure`'s columns, if the table has it.
    pub fn measure(&self, name: &str) -> Option<usize> {
        self.measures.iter().position(|m| m == name)
    }

    /// Writes the table as CSV.
    pub fn write_csv(&self, out: impl Write) -> io::Result<()> {
        let mut w = csv::Writer::from_writer(out);
        w.write_record(self.columns())?;
        let f = |x: Option<f64>| x.map_or(String::new(), |x| x.to_string());
        for r in &self.rows {
            let mut rec: Vec<String> = r.values.iter().map(|x| x.to_string()).collect();
            rec.push(r.seeds.iter().map(u64::to_string).collect::<Vec<_>>().join(" "));
            for (m, s) in r.means.iter().zip(&r.stds) {
                rec.push(f(*m));
                rec.push(f(*s));
            }
            rec.push(r.jobs.join(" "));
            w.write_record(rec)?;
        }
        w.flush()
    }

    /// The table as JSON (module doc).
    pub fn to_json(&self) -> Value {
        let columns = self.columns();
        let rows = self
            .rows
            .iter()
            .map(|r| {
                let mut o = Map::new();
                for (f, x) in self.fields.iter().zip(&r.values) {
                    o.insert(f.clone(), num(Some(*x)));
                }
                o.insert("seeds".into(), Value::from(r.seeds.clone()));
                for ((m, mean), std) in self.measures.iter().zip(&r.means).zip(&r.stds) {
                    o.insert(format!("{m}_mean"), num(*mean));
                    o.insert(format!("{m}_std"), num(*std));
                }
                o.insert("jobs".into(), Value::from(r.jobs.clone()));
                Value::Object(o)
            })
            .collect();
        serde_json::json!({ "columns": columns, "rows": Value::Array(rows) })
    }
}
