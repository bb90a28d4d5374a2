//! A fit: the value of one field at which a seed-averaged measure meets a target, by the
//! Illinois variant of regula falsi on `g(u) = mean(x(u)) - target`, with `u = x` on a
//! linear scale and `u = ln x` on a log one.
//!
//! Why Illinois and not Brent: each evaluation is a batch of `k` jobs, so evaluations are
//! few and dear, and the function is a mean over seeds, smooth only up to that noise (with
//! common seeds, a bed that changes its mind at one value makes a small jump). Illinois
//! keeps a sign-changing bracket at every step (it never trusts an interpolation outside
//! it), converges superlinearly on a smooth monotone measure (typically 4 to 8 evaluations
//! to a few tenths of a percent), and halving the retained end's `g` stops the one-sided
//! stagnation of plain regula falsi. Brent's inverse quadratic steps through three noisy
//! points can land anywhere in the bracket and its switching tests assume exact values, for
//! little gain at this evaluation count.
//!
//! Steps: evaluate both ends (one batch). An end within `tolerance` ends the fit. If the
//! ends' `g` have the same sign, the target lies outside what the range reaches: the fit
//! stops with `reached: false`, no value, and the span of the means it saw. Else each step
//! evaluates the Illinois point (the bracket's midpoint when the interpolation is not
//! strictly inside it) until a mean lies within `tolerance`, the bracket is narrower than
//! [`FIT_RESOLUTION`] of the range (in `u`), or `max_evaluations` points were evaluated.
//! The fit then reports the evaluated point nearest the target, with its mean and spread:
//! `reached` says whether that mean is within tolerance. It never reports a value it did not
//! evaluate. [`advance`] is a pure function of the evaluations so far, so replaying them
//! gives the same next point.

use super::axis::Scale;
use super::field::Field;
use serde::Serialize;

/// The narrowest bracket a fit refines, as a fraction of its range in `u` (`x` or `ln x`):
/// 1e-3. A bed's measure moves by less than a seed's noise over a thousandth of a range
/// wide enough to bracket a target, so a narrower bracket only spends jobs on that noise.
pub const FIT_RESOLUTION: f64 = 1e-3;

/// A validated fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitSpec {
    /// The field searched.
    pub field: Field,
    /// `[low, high]`, `low < high` (the request's two ends, in either order).
    pub range: [f64; 2],
    /// The scale the bracket is refined on (`log`: in `ln x`).
    pub scale: Scale,
    /// The measure's name (one of `MEASURES`).
    pub measure: &'static str,
    /// The seed-averaged measure's target.
    pub target: f64,
    /// `> 0`: a mean within this of `target` ends the fit.
    pub tolerance: f64,
    /// `>= 2`: the most points evaluated, both ends included.
    pub max_evaluations: u64,
}

/// One evaluated point: its value and the seed-averaged measure there (`None` when some
/// seed's summary has the measure `null`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    pub x: f64,
    pub mean: Option<f64>,
    pub std: Option<f64>,
}

/// Why a fit ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stop {
    /// A mean within the tolerance.
    Tolerance,
    /// The ends' means lie on the same side of the target.
    OutsideRange,
    /// The bracket is narrower than [`FIT_RESOLUTION`] of the range.
    Resolution,
    /// `max_evaluations` points evaluated.
    MaxEvaluations,
    /// An evaluated point's measure is `null` (the bed has no such figure).
    Undefined,
}

/// The end of a fit: `fit.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitOutcome {
    /// The searched field's pointer.
    pub field: String,
    /// The measure fitted.
    pub measure: &'static str,
    /// The target asked for.
    pub target: f64,
    /// The tolerance asked for.
    pub tolerance: f64,
    /// The scale of the search.
    pub scale: Scale,
    /// The range searched, `[low, high]`.
    pub range: [f64; 2],
    /// The evaluated value whose mean is nearest the target; `null` when the target is
    /// outside the range (or the measure undefined).
    pub value: Option<f64>,
    /// The mean and the sample standard deviation over the seeds at `value`.
    pub achieved_mean: Option<f64>,
    /// The sample standard deviation over the seeds at `value` (0 for one seed).
    pub achieved_std: Option<f64>,
    /// `|achieved_mean - target| <= tolerance`.
    pub reached: bool,
    /// `[lowest, highest]` mean seen over every evaluated point; `null` when none had one.
    pub span: Option<[f64; 2]>,
    /// Why the fit ended.
    pub stop: Stop,
    /// The evaluated values, in the order evaluated.
    pub evaluations: Vec<f64>,
}

/// What a fit does next.
#[derive(Clone, Debug, PartialEq)]
pub enum FitStep {
    /// Evaluate these values (one batch).
    Evaluate(Vec<f64>),
    Done(FitOutcome),
}

/// The next step after `evals` (in the order evaluated; module doc).
pub fn advance(spec: &FitSpec, evals: &[Evaluation]) -> FitStep {
    let [lo, hi] = spec.range;
    if evals.len() < 2 {
        return FitStep::Evaluate(vec![lo, hi]);
    }
    let done = |stop: Stop| FitStep::Done(outcome(spec, evals, stop));
    let mut g = Vec::with_capacity(evals.len());
    for e in evals {
        match e.mean {
            Some(m) => g.push(m - spec.target),
            None => return done(Stop::Undefined),
        }
    }
    let within = |gi: f64| gi.abs() <= spec.tolerance;
    if within(g[0]) || within(g[1]) {
        return done(Stop::Tolerance);
    }
    if (g[0] > 0.0) == (g[1] > 0.0) {
        return done(Stop::OutsideRange);
    }
    let s = spec.scale;
    let (mut ua, mut ga) = (s.to_u(evals[0].x), g[0]);
    let (mut ub, mut gb) = (s.to_u(evals[1].x), g[1]);
    let width = (ub - ua).abs();
    let mut side = 0i8;
    for (e, &gc) in evals[2..].iter().zip(&g[2..]) {
        if within(gc) {
            return done(Stop::Tolerance);
        }
        let uc = s.to_u(e.x);
        if (gc > 0.0) == (gb > 0.0) {
            (ub, gb) = (uc, gc);
            if side == -1 {
                ga /= 2.0;
            }
            side = -1;
        } else {
            (ua, ga) = (uc, gc);
            if side == 1 {
                gb /= 2.0;
            }
            side = 1;
        }
    }
    if evals.len() as u64 >= spec.max_evaluations {
        return done(Stop::MaxEvaluations);
    }
    if (ub - ua).abs() <= FIT_RESOLUTION * width {
        return done(Stop::Resolution);
    }
    let (l, h) = (ua.min(ub), ua.max(ub));
    let mut uc = (ua * gb - ub * ga) / (gb - ga);
    if !(uc > l && uc < h) {
        uc = 0.5 * (l + h);
    }
    let x = s.from_u(uc).clamp(lo, hi);
    if evals.iter().any(|e| e.x == x) {
        return done(Stop::Resolution);
    }
    FitStep::Evaluate(vec![x])
}

fn outcome(spec: &FitSpec, evals: &[Evaluation], stop: Stop) -> FitOutcome {
    let means = || evals.iter().filter_map(|e| e.mean);
    let span =
        means().next().map(|first| means().fold([first, first], |[a, b], m| [a.min(m), b.max(m)]));
    let best = (stop != Stop::OutsideRange && stop != Stop::Undefined)
        .then(|| {
            evals.iter().filter(|e| e.mean.is_some()).min_by(|a, b| {
                let d = |e: &Evaluation| (e.mean.unwrap_or(f64::NAN) - spec.target).abs();
                d(a).total_cmp(&d(b))
            })
        })
        .flatten();
    let reached =
        best.and_then(|e| e.mean).is_some_and(|m| (m - spec.target).abs() <= spec.tolerance);
    FitOutcome {
        field: spec.field.pointer.clone(),
        measure: spec.measure,
        target: spec.target,
        tolerance: spec.tolerance,
        scale: spec.scale,
        range: spec.range,
        value: best.map(|e| e.x),
        achieved_mean: best.and_then(|e| e.mean),
        achieved_std: best.and_then(|e| e.std),
        reached,
        span,
        stop,
        evaluations: evals.iter().map(|e| e.x).collect(),
    }
}
