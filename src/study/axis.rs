//! An axis of a study: a field and the values it takes, listed (`values`) or spread over a
//! range (`from`, `to`, `steps`, `scale`).
//!
//! A range's values: `linear`, `from + i (to - from) / (steps - 1)`; `log`,
//! `from (to / from)^(i / (steps - 1))` (both ends `> 0`), for `i` in `0..steps`, the last
//! set to `to` exactly. `scale` also picks the plot's axis; with `values` it defaults to
//! `linear`, and `log` asks every value to be `> 0`.

use super::field::Field;

/// How an axis spaces its values and how the plot draws it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    #[default]
    /// Values evenly spaced in `x`.
    Linear,
    /// Values evenly spaced in `ln x` (both ends `> 0`).
    Log,
}

impl Scale {
    /// The name used in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Scale::Linear => "linear",
            Scale::Log => "log",
        }
    }

    /// The scale named `linear` or `log` in a request; `None` for any other name.
    pub fn from_name(name: &str) -> Option<Scale> {
        match name {
            "linear" => Some(Scale::Linear),
            "log" => Some(Scale::Log),
            _ => None,
        }
    }

    /// `x` in the coordinate the scale is even in: `x` (linear) or `ln x` (log).
    pub fn to_u(self, x: f64) -> f64 {
        match self {
            Scale::Linear => x,
            Scale::Log => libm::log(x),
        }
    }

    /// The inverse of [`Scale::to_u`].
    pub fn from_u(self, u: f64) -> f64 {
        match self {
            Scale::Linear => u,
            Scale::Log => libm::exp(u),
        }
    }

    /// `steps` values from `from` to `to` (both included, `steps >= 2`), even in this scale.
    pub fn spread(self, from: f64, to: f64, steps: usize) -> Vec<f64> {
        let (a, b) = (self.to_u(from), self.to_u(to));
        let last = steps.saturating_sub(1).max(1) as f64;
        let mut v: Vec<f64> =
            (0..steps).map(|i| self.from_u(a + (b - a) * i as f64 / last)).collect();
        if let Some(f) = v.first_mut() {
            *f = from;
        }
        if steps >= 2
            && let Some(l) = v.last_mut()
        {
            *l = to;
        }
        v
    }
}

/// One axis of a grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The varied field.
    pub field: Field,
    /// The values in the order the table lists them; finite, at least one.
    pub values: Vec<f64>,
    /// How the values were spaced (the figure's x axis).
    pub scale: Scale,
}
