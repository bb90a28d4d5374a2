//! The tabular kinds: a size table (`table {bins}`) and a certificate's cumulative curve
//! (`cumulative {points}`), which is the table whose bins join consecutive points.

use super::SizeDistribution;
use super::kinds::{FRACTION_SUM_TOL, MAX_SIZE_RATIO, ParamError, finish, positive, push};
use super::shape::{Basis, Shape};
use crate::math::Brief;
use serde::{Deserialize, Serialize};

/// Most bins of a table or points of a cumulative curve.
pub const MAX_TABLE_ROWS: usize = 10_000;

/// One bin of a size table: the fraction (on the table's basis) of diameters in
/// `[min_um, max_um)`, spread with a density uniform in `d`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bin {
    /// Lower edge, micrometres, `> 0`.
    pub min_um: f64,
    /// Upper edge, micrometres, `> min_um`.
    pub max_um: f64,
    /// Fraction in `[0, 1]`; a table's fractions sum to 1 within `FRACTION_SUM_TOL`.
    pub fraction: f64,
}

/// One point of a cumulative ("passing") curve: `passing_pct` percent (on the curve's basis)
/// of the powder is finer than `d_um`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurvePoint {
    /// Diameter, micrometres, `> 0`, strictly increasing along the curve.
    pub d_um: f64,
    /// Percent passing in `[0, 100]`, nondecreasing; the first point 0, the last 100.
    pub passing_pct: f64,
}

impl SizeDistribution {
    /// `table {bins}`: density uniform in `d` inside each bin on `basis`, the bins' fractions
    /// summing to 1 within `FRACTION_SUM_TOL`. Bins may come in any order and leave gaps
    /// (no spheres there) but must not overlap.
    pub fn table(bins: &[Bin], basis: Basis) -> Result<Self, Vec<ParamError>> {
        let mut errs = vec![];
        if bins.is_empty() {
            push(&mut errs, "bins", "must list at least one bin");
            return Err(errs);
        }
        if bins.len() > MAX_TABLE_ROWS {
            push(
                &mut errs,
                "bins",
                format!("lists {} bins, more than {MAX_TABLE_ROWS}", bins.len()),
            );
            return Err(errs);
        }
        let mut valid = true;
        for (k, b) in bins.iter().enumerate() {
            let f = |name: &str| format!("bins/{k}/{name}");
            let ok = positive(&mut errs, &f("min_um"), b.min_um)
                & positive(&mut errs, &f("max_um"), b.max_um);
            if ok && b.min_um >= b.max_um {
                push(&mut errs, f("min_um"), format!("must be below max_um ({})", Brief(b.max_um)));
            }
            if !b.fraction.is_finite() || !(0.0..=1.0).contains(&b.fraction) {
                push(
                    &mut errs,
                    f("fraction"),
                    format!("must lie in [0, 1] (got {})", Brief(b.fraction)),
                );
            }
            valid &= ok && b.min_um < b.max_um;
        }
        let sum: f64 = bins.iter().map(|b| b.fraction).sum();
        if sum.is_finite() && (sum - 1.0).abs() > FRACTION_SUM_TOL {
            push(
                &mut errs,
                "bins",
                format!("fractions sum to {}, not 1 (within {FRACTION_SUM_TOL:e})", Brief(sum)),
            );
        }
        if !valid {
            return Err(errs);
        }
        let mut order: Vec<usize> = (0..bins.len()).collect();
        order.sort_by(|&a, &b| bins[a].min_um.total_cmp(&bins[b].min_um));
        for w in order.windows(2) {
            let (prev, next) = (&bins[w[0]], &bins[w[1]]);
            if next.min_um < prev.max_um {
                push(
                    &mut errs,
                    format!("bins/{}/min_um", w[1]),
                    format!(
                        "overlaps bin {} ([{}, {}])",
                        w[0],
                        Brief(prev.min_um),
                        Brief(prev.max_um)
                    ),
                );
            }
        }
        let shaped: Vec<(f64, f64, f64)> = order
            .iter()
            .map(|&k| {
                (
                    bins[k].min_um,
                    bins[k].max_um,
                    bins[k].fraction / (bins[k].max_um - bins[k].min_um),
                )
            })
            .collect();
        // The ratio is checked over the bins that hold spheres.
        let lo = shaped.iter().find(|b| b.2 > 0.0).map_or(1.0, |b| b.0);
        let hi = shaped.iter().rev().find(|b| b.2 > 0.0).map_or(1.0, |b| b.1);
        if hi / lo > MAX_SIZE_RATIO {
            push(
                &mut errs,
                "bins",
                format!("span a size ratio {:.4e} above {MAX_SIZE_RATIO:e}", hi / lo),
            );
        }
        finish(errs, Shape::Bins { bins: shaped }, basis, None)
    }

    /// `cumulative {points}`: a certificate's passing curve on `basis`, linear in `d`
    /// between points. `d_um` strictly increasing, `passing_pct` nondecreasing, the first
    /// point at 0 % and the last at 100 % (each within `100 FRACTION_SUM_TOL` percent). It is
    /// the table whose bins join consecutive points.
    pub fn cumulative(points: &[CurvePoint], basis: Basis) -> Result<Self, Vec<ParamError>> {
        let mut errs = vec![];
        if points.len() < 2 {
            push(&mut errs, "points", "must list at least two points (0 % and 100 %)");
            return Err(errs);
        }
        if points.len() > MAX_TABLE_ROWS {
            push(
                &mut errs,
                "points",
                format!("lists {} points, more than {MAX_TABLE_ROWS}", points.len()),
            );
            return Err(errs);
        }
        let tol = 100.0 * FRACTION_SUM_TOL;
        for (k, p) in points.iter().enumerate() {
            let f = |name: &str| format!("points/{k}/{name}");
            positive(&mut errs, &f("d_um"), p.d_um);
            if !p.passing_pct.is_finite() || !(0.0..=100.0 + tol).contains(&p.passing_pct) {
                push(
                    &mut errs,
                    f("passing_pct"),
                    format!("must lie in [0, 100] (got {})", Brief(p.passing_pct)),
                );
            }
            if k > 0 {
                let q = &points[k - 1];
                if p.d_um <= q.d_um {
                    push(
                        &mut errs,
                        f("d_um"),
                        format!("must exceed the previous point's d_um ({})", Brief(q.d_um)),
                    );
                }
                if p.passing_pct < q.passing_pct {
                    push(
                        &mut errs,
                        f("passing_pct"),
                        format!(
                            "must not fall below the previous point's ({})",
                            Brief(q.passing_pct)
                        ),
                    );
                }
            }
        }
        let (first, last) = (points[0].passing_pct, points[points.len() - 1].passing_pct);
        if first.abs() > tol {
            push(
                &mut errs,
                "points/0/passing_pct",
                format!("the curve must start at 0 % (got {})", Brief(first)),
            );
        }
        if (last - 100.0).abs() > tol {
            let k = points.len() - 1;
            push(
                &mut errs,
                format!("points/{k}/passing_pct"),
                format!("the curve must end at 100 % (got {})", Brief(last)),
            );
        }
        if !errs.is_empty() {
            return Err(errs);
        }
        let bins: Vec<Bin> = points
            .windows(2)
            .map(|w| Bin {
                min_um: w[0].d_um,
                max_um: w[1].d_um,
                fraction: (w[1].passing_pct - w[0].passing_pct) / (last - first),
            })
            .collect();
        Self::table(&bins, basis).map_err(|es| {
            // Only the size ratio can fail here; name it on the curve.
            es.into_iter()
                .map(|e| ParamError { field: "points".into(), detail: e.detail })
                .collect()
        })
    }
}
