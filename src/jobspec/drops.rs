//! An explicit list of drops (docs/model.md 2) read from CSV: header exactly
//! `diameter_um,x_um,y_um`, one row per sphere in drop order. Every bad row is reported at
//! once, located as `/drops/ROW/FIELD` with `ROW` the 0-based data row (the header is not a
//! row), up to `MAX_REPORTED_PROBLEMS` problems.

use super::validate::{FieldError, Problems, ValidationErrors};
use super::{Boundary, JobSpec};
use crate::limits::Limits;

/// One explicit drop (docs/model.md 2): diameter and drop point, micrometres.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Drop {
    /// Diameter, micrometres.
    pub diameter_um: f64,
    /// Drop point `x`, micrometres.
    pub x_um: f64,
    /// Drop point `y`, micrometres.
    pub y_um: f64,
}

/// The header a drops file must start with.
pub const DROPS_HEADER: [&str; 3] = ["diameter_um", "x_um", "y_um"];
/// At most this many problems are listed; the rest are counted in one last line, so a
/// garbage upload of millions of rows does not become a response as large.
pub const MAX_REPORTED_PROBLEMS: usize = 1000;

/// Reads the drops of `spec`'s job. Checks per row: three fields, each a finite number;
/// `0 < diameter_um <= d_max` of the job's distribution (the bed, its cells and its
/// analysis are sized by `d_max`); periodic: `x_um` in `[0, Lx)` and `y_um` in `[0, Ly)`;
/// walls: `x_um` in `[r, Lx - r]` and `y_um` in `[r, Ly - r]`, `r` the radius. The file
/// must have at least one row and at most `limits.max_particles`.
pub fn read_drops_csv(
    r: impl std::io::Read,
    spec: &JobSpec,
    limits: &Limits,
) -> Result<Vec<Drop>, ValidationErrors> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(r);
    let mut p = Problems::default();
    let mut records = rdr.records();
    match records.next() {
        Some(Ok(h)) if h.iter().eq(DROPS_HEADER) => {}
        Some(Ok(h)) => {
            let got: Vec<&str> = h.iter().collect();
            p.push(
                "/drops",
                format!("the header must be `diameter_um,x_um,y_um`, not `{}`", got.join(",")),
            );
            return Err(ValidationErrors(p.0));
        }
        Some(Err(e)) => {
            p.push("/drops", format!("cannot read the header: {e}"));
            return Err(ValidationErrors(p.0));
        }
        None => {
            p.push(
                "/drops",
                "is empty: expected the header `diameter_um,x_um,y_um` and one row per sphere",
            );
            return Err(ValidationErrors(p.0));
        }
    }
    let mut drops = Vec::new();
    let mut extra = 0usize;
    let mut row = 0usize;
    for rec in records {
        if row as u64 >= limits.max_particles {
            p.push("/drops", format!("has more than {} rows, the limit", limits.max_particles));
            break;
        }
        match rec {
            Ok(rec) => {
                if let Some(d) = check_row(&rec, row, spec, &mut p) {
                    drops.push(d);
                }
            }
            Err(e) => {
                let io = e.is_io_error();
                p.push(format!("/drops/{row}"), format!("cannot read the row: {e}"));
                if io {
                    break;
                }
            }
        }
        if p.0.len() > MAX_REPORTED_PROBLEMS {
            extra += p.0.len() - MAX_REPORTED_PROBLEMS;
            p.0.truncate(MAX_REPORTED_PROBLEMS);
        }
        row += 1;
    }
    if row == 0 && p.0.is_empty() {
        p.push("/drops", "has no rows: give one row per sphere");
    }
    if extra > 0 {
        p.0.push(FieldError {
            pointer: "/drops".into(),
            detail: format!("and {extra} more problems not listed"),
        });
    }
    p.into_result(|| drops)
}

/// The job a drops file goes with (`powderbed run --drops`, the service's CSV upload),
/// checked on its own as `JobSpec::from_value` checks a job, except that it needs no
/// `particles` or `box.z_um`: its drops say when it stops. The file is then read against it
/// by [`read_drops_csv`].
pub fn job_for_drops(
    job: &serde_json::Value,
    limits: &Limits,
) -> Result<JobSpec, ValidationErrors> {
    let stops = job.get("particles").is_some()
        || job.get("box").and_then(|b| b.get("z_um")).is_some()
        || job.get("drops").is_some();
    if stops || !job.is_object() {
        return JobSpec::from_value(job, limits);
    }
    // A provisional count to pass the rule, taken out again.
    let mut counted = job.clone();
    counted["particles"] = serde_json::json!(1);
    let mut spec = JobSpec::from_value(&counted, limits)?;
    spec.particles = None;
    Ok(spec)
}

/// Parses and checks one row; reports each of its problems and returns the drop when it
/// has none. A field that does not parse is reported alone; the others are still checked
/// (walls with an unreadable diameter: against `[0, L]`).
fn check_row(
    rec: &csv::StringRecord,
    row: usize,
    spec: &JobSpec,
    p: &mut Problems,
) -> Option<Drop> {
    if rec.len() != 3 {
        p.push(format!("/drops/{row}"), format!("must have 3 fields, has {}", rec.len()));
        return None;
    }
    let before = p.0.len();
    let mut v = [None; 3];
    for (k, name) in DROPS_HEADER.iter().enumerate() {
        let ptr = format!("/drops/{row}/{name}");
        match rec[k].parse::<f64>() {
            Ok(x) if x.is_finite() => v[k] = Some(x),
            Ok(_) => p.push(ptr, "must be a finite number"),
            Err(_) => p.push(ptr, format!("is not a number: `{}`", &rec[k])),
        }
    }
    let bed = DropBed::of(spec);
    let ok = check_drop(row, v, &bed, p) && p.0.len() == before;
    match (ok, v) {
        (true, [Some(d), Some(x), Some(y)]) => Some(Drop { diameter_um: d, x_um: x, y_um: y }),
        _ => None,
    }
}

/// What a drop is checked against: the distribution's largest diameter and the box.
pub(crate) struct DropBed {
    pub d_max: f64,
    pub lx: f64,
    pub ly: f64,
    pub boundary: Boundary,
}

impl DropBed {
    fn of(spec: &JobSpec) -> DropBed {
        DropBed { d_max: spec.psd.d_max(), lx: spec.lx_um, ly: spec.ly_um, boundary: spec.boundary }
    }
}

/// Checks one drop (`diameter_um`, `x_um`, `y_um`; `None` for a field already reported as
/// unreadable) of row `row`, the same for a CSV row and an element of a job's `drops`:
/// `0 < diameter_um <= d_max`; periodic: `x_um` in `[0, Lx)`, `y_um` in `[0, Ly)`; walls:
/// `x_um` in `[r, Lx - r]`, `y_um` in `[r, Ly - r]`. Returns whether it found no problem.
pub(crate) fn check_drop(row: usize, v: [Option<f64>; 3], bed: &DropBed, p: &mut Problems) -> bool {
    let before = p.0.len();
    let mut r = 0.0;
    if let Some(d) = v[0] {
        let ptr = format!("/drops/{row}/diameter_um");
        let d_max = bed.d_max;
        if !d.is_finite() {
            p.push(ptr, "must be a finite number");
        } else if d <= 0.0 {
            p.push(ptr, format!("must be positive (got {d})"));
        } else if d > d_max {
            p.push(ptr, format!("must not exceed the distribution's d_max = {d_max} um (got {d})"));
        } else {
            r = 0.5 * d;
        }
    }
    for (k, name, l) in [(1, "x_um", bed.lx), (2, "y_um", bed.ly)] {
        let Some(c) = v[k] else { continue };
        let ptr = format!("/drops/{row}/{name}");
        match bed.boundary {
            _ if !c.is_finite() => p.push(ptr, "must be a finite number"),
            Boundary::Periodic if !(0.0..l).contains(&c) => {
                p.push(ptr, format!("must lie in [0, {l}) (got {c})"))
            }
            Boundary::Walls if !(r..=l - r).contains(&c) => p.push(
                ptr,
                format!("must lie in [r, L - r] = [{r}, {}] between the walls (got {c})", l - r),
            ),
            _ => {}
        }
    }
    p.0.len() == before
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::jobspec::Limits;

    fn spec(boundary: &str) -> JobSpec {
        let job = format!(
            r#"{{"psd": {{"kind": "uniform", "min_um": 5, "max_um": 10}}, "box": {{"x_um": 100, "y_um": 50}},
                "particles": 3, "boundary": "{boundary}"}}"#
        );
        JobSpec::from_json(job.as_bytes(), &Limits::default()).unwrap()
    }

    fn read(csv: &str, boundary: &str) -> Result<Vec<Drop>, ValidationErrors> {
        read_drops_csv(csv.as_bytes(), &spec(boundary), &Limits::default())
    }

    #[test]
    fn good_file_reads_in_order() {
        let d = read("diameter_um,x_um,y_um\n10,0,0\n5.5, 99.9 ,49.9\r\n7,50,25\n", "periodic")
            .unwrap();
        assert_eq!(d.len(), 3);
        assert_eq!(d[1], Drop { diameter_um: 5.5, x_um: 99.9, y_um: 49.9 });
        assert_eq!(d[2].diameter_um, 7.0);
    }

    #[test]
    fn every_bad_row_is_reported() {
        let csv = "diameter_um,x_um,y_um\n\
                   10,0,0\n\
                   -1,5,5\n\
                   5,100,5\n\
                   abc,5,-1\n\
                   5,5\n\
                   11,5,5\n\
                   inf,1,1\n";
        let e = read(csv, "periodic").unwrap_err();
        assert_eq!(
            e.pointers(),
            [
                "/drops/1/diameter_um",
                "/drops/2/x_um",
                "/drops/3/diameter_um",
                "/drops/3/y_um",
                "/drops/4",
                "/drops/5/diameter_um",
                "/drops/6/diameter_um",
            ],
            "{e}"
        );
        // Walls: the centre stays r from each wall.
        let e =
            read("diameter_um,x_um,y_um\n10,4.9,25\n10,5,45\n10,95.1,25\n", "walls").unwrap_err();
        assert_eq!(e.pointers(), ["/drops/0/x_um", "/drops/2/x_um"], "{e}");
        assert!(read("diameter_um,x_um,y_um\n10,5,45\n", "walls").is_ok());
    }

    #[test]
    fn header_emptiness_and_limits() {
        assert_eq!(read("", "periodic").unwrap_err().pointers(), ["/drops"]);
        assert_eq!(read("diameter_um,x_um,y_um\n", "periodic").unwrap_err().pointers(), ["/drops"]);
        assert_eq!(read("d,x,y\n10,1,1\n", "periodic").unwrap_err().pointers(), ["/drops"]);
        let few = Limits { max_particles: 2, ..Limits::default() };
        let e = read_drops_csv(
            "diameter_um,x_um,y_um\n5,1,1\n5,1,1\n5,1,1\n".as_bytes(),
            &spec("periodic"),
            &few,
        )
        .unwrap_err();
        assert_eq!(e.pointers(), ["/drops"]);
        let mut many = String::from("diameter_um,x_um,y_um\n");
        for _ in 0..2000 {
            many.push_str("-1,1,1\n");
        }
        let e = read(&many, "periodic").unwrap_err();
        assert_eq!(e.0.len(), MAX_REPORTED_PROBLEMS + 1);
        assert!(e.0.last().unwrap().detail.contains("1000 more"), "{}", e.0.last().unwrap().detail);
    }
}
