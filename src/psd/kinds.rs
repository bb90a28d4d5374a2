//! One checked constructor per kind of distribution. Each returns every problem with its
//! parameters at once, as `ParamError`s whose `field` is a JSON pointer relative to the
//! distribution's object (`"min_um"`, `"bins/2/fraction"`, `""` for the whole).

use super::SizeDistribution;
use super::fit::{DEFAULT_BOUND_SIGMAS, fit_percentiles};
use super::shape::{Basis, Shape};
use crate::math::det;
use serde::{Deserialize, Serialize};

/// The fractions of a table (and the 100 % of a cumulative curve, as a fraction) must sum
/// to 1 within this; the table is then normalised exactly.
pub const FRACTION_SUM_TOL: f64 = 1e-6;
/// Largest `d_max / d_min` accepted: past it the bed is not one powder layer (and the
/// tables lose resolution at the small end).
pub const MAX_SIZE_RATIO: f64 = 1e5;
/// Narrowest normal (`std_um / mean_um`) or lognormal (`sigma`) accepted: a narrower one
/// is a monodisperse powder and should say so.
pub const MIN_REL_WIDTH: f64 = 1e-9;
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

/// One problem with a distribution's parameters.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParamError {
    /// JSON pointer relative to the distribution, without the leading `/`; `""` for the
    /// distribution as a whole.
    pub field: String,
    /// A sentence: what is wrong and what is expected.
    pub detail: String,
}

type Errors = Vec<ParamError>;

fn push(errs: &mut Errors, field: impl Into<String>, detail: impl Into<String>) {
    errs.push(ParamError {
        field: field.into(),
        detail: detail.into(),
    });
}

/// Checks `v > 0` and finite; returns whether it is.
fn positive(errs: &mut Errors, field: &str, v: f64) -> bool {
    if !v.is_finite() {
        push(errs, field, "must be a finite number");
        false
    } else if v <= 0.0 {
        push(errs, field, format!("must be positive (got {v})"));
        false
    } else {
        true
    }
}

/// Checks a pair of bounds (each already known positive when the flags say so).
fn bounds(errs: &mut Errors, lo: f64, hi: f64, lo_field: &str, hi_field: &str) {
    if lo >= hi {
        push(errs, lo_field, format!("must be below {hi_field} ({hi})"));
    } else if hi / lo > MAX_SIZE_RATIO {
        push(
            errs,
            hi_field,
            format!(
                "{hi_field} / {lo_field} = {:.4e} exceeds the largest size ratio {MAX_SIZE_RATIO:e}",
                hi / lo
            ),
        );
    }
}

fn finish(
    errs: Errors,
    shape: Shape,
    basis: Basis,
    fit: Option<super::PercentileFit>,
) -> Result<SizeDistribution, Errors> {
    if !errs.is_empty() {
        return Err(errs);
    }
    SizeDistribution::tabulated(shape, basis, fit).ok_or_else(|| {
        vec![ParamError {
            field: String::new(),
            detail: "the bounds hold no representable mass of the distribution".into(),
        }]
    })
}

impl SizeDistribution {
    /// `monodisperse {diameter_um}`, checked: `diameter_um > 0`, finite.
    pub fn try_monodisperse(diameter_um: f64) -> Result<Self, Vec<ParamError>> {
        let mut errs = vec![];
        positive(&mut errs, "diameter_um", diameter_um);
        if errs.is_empty() {
            Ok(Self::monodisperse(diameter_um))
        } else {
            Err(errs)
        }
    }

    /// `uniform {min_um, max_um}`: density constant in `d` on `basis` over `[min, max]`.
    pub fn uniform(min_um: f64, max_um: f64, basis: Basis) -> Result<Self, Vec<ParamError>> {
        let mut errs = vec![];
        let ok = positive(&mut errs, "min_um", min_um) & positive(&mut errs, "max_um", max_um);
        if ok {
            bounds(&mut errs, min_um, max_um, "min_um", "max_um");
        }
        finish(
            errs,
            Shape::Uniform {
                lo: min_um,
                hi: max_um,
            },
            basis,
            None,
        )
    }

    /// `normal {mean_um, std_um, min_um, max_um}`: a normal in `d` on `basis`, truncated to
    /// `[min_um, max_um]` (both required: a normal has no positive default bound).
    pub fn normal(
        mean_um: f64,
        std_um: f64,
        min_um: f64,
        max_um: f64,
        basis: Basis,
    ) -> Result<Self, Vec<ParamError>> {
        let mut errs = vec![];
        if positive(&mut errs, "mean_um", mean_um) & positive(&mut errs, "std_um", std_um)
            && std_um < MIN_REL_WIDTH * mean_um
        {
            push(
                &mut errs,
                "std_um",
                format!("is below {MIN_REL_WIDTH:e} mean_um: use monodisperse"),
            );
        }
        let ok = positive(&mut errs, "min_um", min_um) & positive(&mut errs, "max_um", max_um);
        if ok {
            bounds(&mut errs, min_um, max_um, "min_um", "max_um");
        }
        let shape = Shape::Normal {
            mean: mean_um,
            std: std_um,
            lo: min_um,
            hi: max_um,
        };
        finish(errs, shape, basis, None)
    }

    /// `lognormal {median_um, sigma, min_um?, max_um?}`: `ln d` normal on `basis` with median
    /// `median_um` and standard deviation `sigma`, truncated to `[min_um, max_um]`; a missing
    /// bound defaults to `median_um * exp(-+DEFAULT_BOUND_SIGMAS sigma)` (4 sigma).
    pub fn lognormal(
        median_um: f64,
        sigma: f64,
        min_um: Option<f64>,
        max_um: Option<f64>,
        basis: Basis,
    ) -> Result<Self, Vec<ParamError>> {
        let mut errs = vec![];
        let ok = positive(&mut errs, "median_um", median_um) & positive(&mut errs, "sigma", sigma);
        let lo_ok = min_um.is_none_or(|v| positive(&mut errs, "min_um", v));
        let hi_ok = max_um.is_none_or(|v| positive(&mut errs, "max_um", v));
        if ok && sigma < MIN_REL_WIDTH {
            push(
                &mut errs,
                "sigma",
                format!("is below {MIN_REL_WIDTH:e}: use monodisperse"),
            );
        }
        if !(errs.is_empty() && lo_ok && hi_ok) {
            return Err(errs);
        }
        let mu = det::ln(median_um);
        let lo = min_um.unwrap_or_else(|| det::exp(mu - DEFAULT_BOUND_SIGMAS * sigma));
        let hi = max_um.unwrap_or_else(|| det::exp(mu + DEFAULT_BOUND_SIGMAS * sigma));
        if (min_um.is_none() || max_um.is_none())
            && !(lo > 0.0 && hi.is_finite() && hi / lo <= MAX_SIZE_RATIO)
        {
            push(
                &mut errs,
                "sigma",
                format!(
                    "is too wide for the default bounds median exp(+-{DEFAULT_BOUND_SIGMAS} sigma): give min_um and max_um"
                ),
            );
            return Err(errs);
        }
        bounds(&mut errs, lo, hi, "min_um", "max_um");
        finish(errs, Shape::LogNormal { mu, sigma, lo, hi }, basis, None)
    }

    /// `percentiles {d10_um, d50_um, d90_um, min_um?, max_um?}`: the truncated lognormal on
    /// `basis` fitted to the three percentiles by least squares in `ln d` (see `fit.rs`);
    /// `percentile_fit()` reports the fitted parameters and the residual.
    pub fn percentiles(
        d10_um: f64,
        d50_um: f64,
        d90_um: f64,
        min_um: Option<f64>,
        max_um: Option<f64>,
        basis: Basis,
    ) -> Result<Self, Vec<ParamError>> {
        let mut errs = vec![];
        let ok = positive(&mut errs, "d10_um", d10_um)
            & positive(&mut errs, "d50_um", d50_um)
            & positive(&mut errs, "d90_um", d90_um);
        let lo_ok = min_um.is_none_or(|v| positive(&mut errs, "min_um", v));
        let hi_ok = max_um.is_none_or(|v| positive(&mut errs, "max_um", v));
        if ok {
            if d50_um <= d10_um {
                push(
                    &mut errs,
                    "d50_um",
                    format!("must exceed d10_um ({d10_um})"),
                );
            }
            if d90_um <= d50_um {
                push(
                    &mut errs,
                    "d90_um",
                    format!("must exceed d50_um ({d50_um})"),
                );
            }
            if let (Some(lo), true) = (min_um, lo_ok)
                && lo >= d10_um
            {
                push(
                    &mut errs,
                    "min_um",
                    format!("must be below d10_um ({d10_um})"),
                );
            }
            if let (Some(hi), true) = (max_um, hi_ok)
                && hi <= d90_um
            {
                push(
                    &mut errs,
                    "max_um",
                    format!("must exceed d90_um ({d90_um})"),
                );
            }
        }
        if !errs.is_empty() {
            return Err(errs);
        }
        let Some(fit) = fit_percentiles([d10_um, d50_um, d90_um], min_um, max_um) else {
            push(
                &mut errs,
                "",
                "no truncated lognormal fits these percentiles",
            );
            return Err(errs);
        };
        bounds(&mut errs, fit.min_um, fit.max_um, "min_um", "max_um");
        let shape = Shape::LogNormal {
            mu: det::ln(fit.median_um),
            sigma: fit.sigma,
            lo: fit.min_um,
            hi: fit.max_um,
        };
        finish(errs, shape, basis, Some(fit))
    }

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
                push(
                    &mut errs,
                    f("min_um"),
                    format!("must be below max_um ({})", b.max_um),
                );
            }
            if !b.fraction.is_finite() || !(0.0..=1.0).contains(&b.fraction) {
                push(
                    &mut errs,
                    f("fraction"),
                    format!("must lie in [0, 1] (got {})", b.fraction),
                );
            }
            valid &= ok && b.min_um < b.max_um;
        }
        let sum: f64 = bins.iter().map(|b| b.fraction).sum();
        if sum.is_finite() && (sum - 1.0).abs() > FRACTION_SUM_TOL {
            push(
                &mut errs,
                "bins",
                format!("fractions sum to {sum}, not 1 (within {FRACTION_SUM_TOL:e})"),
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
                    format!("overlaps bin {} ([{}, {}])", w[0], prev.min_um, prev.max_um),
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
            push(
                &mut errs,
                "points",
                "must list at least two points (0 % and 100 %)",
            );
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
                    format!("must lie in [0, 100] (got {})", p.passing_pct),
                );
            }
            if k > 0 {
                let q = &points[k - 1];
                if p.d_um <= q.d_um {
                    push(
                        &mut errs,
                        f("d_um"),
                        format!("must exceed the previous point's d_um ({})", q.d_um),
                    );
                }
                if p.passing_pct < q.passing_pct {
                    push(
                        &mut errs,
                        f("passing_pct"),
                        format!(
                            "must not fall below the previous point's ({})",
                            q.passing_pct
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
                format!("the curve must start at 0 % (got {first})"),
            );
        }
        if (last - 100.0).abs() > tol {
            let k = points.len() - 1;
            push(
                &mut errs,
                format!("points/{k}/passing_pct"),
                format!("the curve must end at 100 % (got {last})"),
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
                .map(|e| ParamError {
                    field: "points".into(),
                    detail: e.detail,
                })
                .collect()
        })
    }
}
