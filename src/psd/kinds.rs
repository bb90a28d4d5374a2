//! One checked constructor per analytic kind of distribution (the tabular kinds are in
//! `table_kinds.rs`), and the checks they share. Each returns every problem with its
//! parameters at once, as `ParamError`s whose `field` is a JSON pointer relative to the
//! distribution's object (`"min_um"`, `"bins/2/fraction"`, `""` for the whole).

use super::SizeDistribution;
use super::fit::{DEFAULT_BOUND_SIGMAS, fit_percentiles};
use super::shape::{Basis, Shape};
use crate::math::Brief;
use crate::math::portable;

/// The fractions of a table (and the 100 % of a cumulative curve, as a fraction) must sum
/// to 1 within this; the table is then normalised exactly.
pub const FRACTION_SUM_TOL: f64 = 1e-6;
/// Largest `d_max / d_min` accepted: past it the bed is not one powder layer (and the
/// tables lose resolution at the small end).
pub const MAX_SIZE_RATIO: f64 = 1e5;
/// Narrowest normal (`std_um / mean_um`) or lognormal (`sigma`) accepted: a narrower one
/// is a monodisperse powder and should say so.
pub const MIN_REL_WIDTH: f64 = 1e-9;

/// One problem with a distribution's parameters.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParamError {
    /// JSON pointer relative to the distribution, without the leading `/`; `""` for the
    /// distribution as a whole.
    pub field: String,
    /// A sentence: what is wrong and what is expected.
    pub detail: String,
}

pub(super) type Errors = Vec<ParamError>;

pub(super) fn push(errs: &mut Errors, field: impl Into<String>, detail: impl Into<String>) {
    errs.push(ParamError { field: field.into(), detail: detail.into() });
}

/// Checks `v > 0` and finite; returns whether it is.
pub(super) fn positive(errs: &mut Errors, field: &str, v: f64) -> bool {
    if !v.is_finite() {
        push(errs, field, "must be a finite number");
        false
    } else if v <= 0.0 {
        push(errs, field, format!("must be positive (got {})", Brief(v)));
        false
    } else {
        true
    }
}

/// Checks a pair of bounds (each already known positive when the flags say so).
pub(super) fn bounds(errs: &mut Errors, lo: f64, hi: f64, lo_field: &str, hi_field: &str) {
    if lo >= hi {
        push(errs, lo_field, format!("must be below {hi_field} ({})", Brief(hi)));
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

pub(super) fn finish(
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
        if errs.is_empty() { Ok(Self::monodisperse(diameter_um)) } else { Err(errs) }
    }

    /// `uniform {min_um, max_um}`: density constant in `d` on `basis` over `[min, max]`.
    pub fn uniform(min_um: f64, max_um: f64, basis: Basis) -> Result<Self, Vec<ParamError>> {
        let mut errs = vec![];
        let ok = positive(&mut errs, "min_um", min_um) & positive(&mut errs, "max_um", max_um);
        if ok {
            bounds(&mut errs, min_um, max_um, "min_um", "max_um");
        }
        finish(errs, Shape::Uniform { lo: min_um, hi: max_um }, basis, None)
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
        let shape = Shape::Normal { mean: mean_um, std: std_um, lo: min_um, hi: max_um };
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
            push(&mut errs, "sigma", format!("is below {MIN_REL_WIDTH:e}: use monodisperse"));
        }
        if !(errs.is_empty() && lo_ok && hi_ok) {
            return Err(errs);
        }
        let mu = portable::ln(median_um);
        let lo = min_um.unwrap_or_else(|| portable::exp(mu - DEFAULT_BOUND_SIGMAS * sigma));
        let hi = max_um.unwrap_or_else(|| portable::exp(mu + DEFAULT_BOUND_SIGMAS * sigma));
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
                push(&mut errs, "d50_um", format!("must exceed d10_um ({})", Brief(d10_um)));
            }
            if d90_um <= d50_um {
                push(&mut errs, "d90_um", format!("must exceed d50_um ({})", Brief(d50_um)));
            }
            if let (Some(lo), true) = (min_um, lo_ok)
                && lo >= d10_um
            {
                push(&mut errs, "min_um", format!("must be below d10_um ({})", Brief(d10_um)));
            }
            if let (Some(hi), true) = (max_um, hi_ok)
                && hi <= d90_um
            {
                push(&mut errs, "max_um", format!("must exceed d90_um ({})", Brief(d90_um)));
            }
        }
        if !errs.is_empty() {
            return Err(errs);
        }
        let Some(fit) = fit_percentiles([d10_um, d50_um, d90_um], min_um, max_um) else {
            push(&mut errs, "", "no truncated lognormal fits these percentiles");
            return Err(errs);
        };
        bounds(&mut errs, fit.min_um, fit.max_um, "min_um", "max_um");
        let shape = Shape::LogNormal {
            mu: portable::ln(fit.median_um),
            sigma: fit.sigma,
            lo: fit.min_um,
            hi: fit.max_um,
        };
        finish(errs, shape, basis, Some(fit))
    }
}
