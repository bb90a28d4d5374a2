//! Numbers for the refusals' sentences: short, and never a saturated integer.

/// The number `x` for a sentence: `1e5` stays short, `250` stays whole.
pub(super) fn num(x: f64) -> String {
    if x != 0.0 && (x.abs() >= 1e5 || x.abs() < 1e-2) { format!("{x:e}") } else { format!("{x}") }
}

/// What a default value of an analysis field was, for a sentence (`None` when the job set it).
pub(super) fn default_note(set: Option<f64>, rule: &str, value: f64) -> Option<String> {
    match set {
        Some(_) => None,
        None => Some(format!("{rule} = {} um", num(round3(value)))),
    }
}

/// `x` to three significant figures (a diameter the estimate derived, for a sentence).
pub(super) fn round3(x: f64) -> f64 {
    if x > 0.0 && x.is_finite() {
        let scale = 10f64.powf(2.0 - x.log10().floor());
        (x * scale).round() / scale
    } else {
        x
    }
}
