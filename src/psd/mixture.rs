//! `mixture {components: [{fraction, psd}], basis}`: a blend of powders, each component any
//! other kind (a certificate's `cumulative` curve included), with its fraction of the blend
//! on the mixture's `basis`.
//!
//! Fractions: each in `[0, 1]`, summing to 1 within `FRACTION_SUM_TOL` (then normalised
//! exactly), so at least one is positive. A fraction may be 0 (the pure powders at the two
//! ends of a blend sweep): that component is still checked, and contributes nothing (not to
//! `d_min` or `d_max` either). `volume` (the default) is what a blend's recipe states, by
//! mass or volume (one density); `number` counts spheres. A component cannot itself be a
//! mixture (`NESTED`): list its components in the outer one. At most
//! `MAX_MIXTURE_COMPONENTS` components.
//!
//! Sampling, by number with one uniform draw like every kind: the mixture's number density is
//! the sum of the components' normalised number densities weighted by the number fractions,
//! `n_i ~ w_i / E_i[d^3]` for volume fractions `w_i` (`n_i = w_i` by number). With one
//! positive component the mixture draws exactly as that component does (the same bits);
//! otherwise from one combined number CDF (`mixture_table.rs`), so `sample` stays a pure,
//! nondecreasing function of `u`. The moments and the number and volume CDFs are the
//! components', weighted: `E[d^k] = sum n_i E_i[d^k]`, `F0 = sum n_i F0_i`,
//! `F3 = sum v_i F3_i` with the volume fractions `v_i ~ n_i E_i[d^3]`.
//!
//! For the study code: when a study varies the first fraction of a two-component mixture,
//! the second is 1 minus it. That rule is the study's; [`set_mixture_fractions`] writes a
//! list of fractions into a mixture's JSON so it has one place to do so.
//!
//! Exports: `MixturePart`, `MAX_MIXTURE_COMPONENTS`, `NESTED`, `mixture_problems`,
//! `set_mixture_fractions`, and `SizeDistribution::mixture` / `mixture_parts`.

use super::kinds::{Errors, FRACTION_SUM_TOL, ParamError, push};
use super::mixture_table::{Part, combined_table};
use super::number_cdf::Table;
use super::shape::Basis;
use super::{Repr, SizeDistribution};
use crate::math::Brief;
use std::sync::Arc;

/// Most components of one mixture.
pub const MAX_MIXTURE_COMPONENTS: usize = 16;

/// Why a mixture's component cannot be a mixture.
pub const NESTED: &str =
    "a mixture's component cannot itself be a mixture: list its components in the outer one";

/// One component of a mixture, as built.
#[derive(Clone, Debug, PartialEq)]
pub struct MixturePart {
    /// The component's distribution (never a mixture).
    pub psd: SizeDistribution,
    /// Its fraction as stated, on the mixture's basis.
    pub fraction: f64,
    /// Its share of the spheres, in `[0, 1]`; the parts' sum to 1.
    pub number_fraction: f64,
    /// Its share of the sphere volume (the mass), in `[0, 1]`; the parts' sum to 1.
    pub volume_fraction: f64,
}

/// A built mixture: its parts and what it is drawn from.
#[derive(Debug, PartialEq)]
pub(super) struct Mixture {
    pub(super) basis: Basis,
    pub(super) parts: Vec<MixturePart>,
    pub(super) draw: Draw,
}

#[derive(Debug, PartialEq)]
pub(super) enum Draw {
    /// The only part with a positive fraction: drawn as it is.
    One(usize),
    /// Several: the combined table.
    Table(Table),
}

/// The problems a mixture's fractions have on their own (`nested[k]`: component `k` is a
/// mixture), fields relative to the mixture (`components/1/fraction`): what a caller
/// reports when some component could not be built. `SizeDistribution::mixture` checks the
/// same.
pub fn mixture_problems(fractions: &[f64], nested: &[bool]) -> Vec<ParamError> {
    let mut errs = vec![];
    if fractions.is_empty() {
        push(&mut errs, "components", "must list at least one component");
        return errs;
    }
    if fractions.len() > MAX_MIXTURE_COMPONENTS {
        push(
            &mut errs,
            "components",
            format!("lists {} components, more than {MAX_MIXTURE_COMPONENTS}", fractions.len()),
        );
        return errs;
    }
    for (k, &f) in fractions.iter().enumerate() {
        if !f.is_finite() || !(0.0..=1.0).contains(&f) {
            push(
                &mut errs,
                format!("components/{k}/fraction"),
                format!("must lie in [0, 1] (got {})", Brief(f)),
            );
        }
        if nested.get(k) == Some(&true) {
            push(&mut errs, format!("components/{k}/psd/kind"), NESTED);
        }
    }
    let sum: f64 = fractions.iter().sum();
    if sum.is_finite() && (sum - 1.0).abs() > FRACTION_SUM_TOL {
        push(
            &mut errs,
            "components",
            format!("fractions sum to {}, not 1 (within {FRACTION_SUM_TOL:e})", Brief(sum)),
        );
    }
    errs
}

/// Writes `fractions` into the `fraction` of each component of a mixture's JSON object
/// (`{"kind": "mixture", "components": [...]}`), in order. `Err` with a sentence when `psd` is
/// not a mixture or the counts differ; the values are not checked (validation does that).
pub fn set_mixture_fractions(psd: &mut serde_json::Value, fractions: &[f64]) -> Result<(), String> {
    if psd.get("kind").and_then(serde_json::Value::as_str) != Some("mixture") {
        return Err("the psd is not a mixture".into());
    }
    let Some(components) = psd.get_mut("components").and_then(|c| c.as_array_mut()) else {
        return Err("the mixture has no components array".into());
    };
    if components.len() != fractions.len() {
        return Err(format!(
            "the mixture has {} components, not {}",
            components.len(),
            fractions.len()
        ));
    }
    for (c, &f) in components.iter_mut().zip(fractions) {
        match c.as_object_mut() {
            Some(obj) => {
                obj.insert("fraction".into(), serde_json::json!(f));
            }
            None => return Err("a component is not an object".into()),
        }
    }
    Ok(())
}

impl SizeDistribution {
    /// `mixture {components, basis}`: `components` are `(fraction, distribution)` in the
    /// order stated, fractions on `basis`; every problem at once, fields relative to the
    /// mixture (`components/0/fraction`, `components`).
    pub fn mixture(
        components: Vec<(f64, SizeDistribution)>,
        basis: Basis,
    ) -> Result<Self, Vec<ParamError>> {
        let fractions: Vec<f64> = components.iter().map(|c| c.0).collect();
        let nested: Vec<bool> = components.iter().map(|c| c.1.is_mixture()).collect();
        let errs: Errors = mixture_problems(&fractions, &nested);
        if !errs.is_empty() {
            return Err(errs);
        }
        let sum: f64 = fractions.iter().sum();
        // Number fractions: by number as stated; by volume, each sphere count is the
        // volume over the mean sphere volume (the common pi / 6 cancels).
        let raw: Vec<f64> = components
            .iter()
            .map(|(f, d)| match basis {
                Basis::Number => f / sum,
                Basis::Volume => f / sum / d.mean_volume_um3(),
            })
            .collect();
        let n_sum: f64 = raw.iter().sum();
        let v_raw: Vec<f64> = components
            .iter()
            .zip(&raw)
            .map(|((_, d), n)| n / n_sum * d.mean_volume_um3())
            .collect();
        let v_sum: f64 = v_raw.iter().sum();
        if !(n_sum > 0.0 && n_sum.is_finite() && v_sum > 0.0 && v_sum.is_finite()) {
            return Err(vec![ParamError {
                field: "components".into(),
                detail: "the components' sizes give no representable mixture".into(),
            }]);
        }
        let parts: Vec<MixturePart> = components
            .into_iter()
            .zip(raw.iter().zip(&v_raw))
            .map(|((fraction, psd), (n, v))| MixturePart {
                psd,
                fraction,
                number_fraction: n / n_sum,
                volume_fraction: v / v_sum,
            })
            .collect();
        let positive: Vec<usize> = (0..parts.len()).filter(|&k| parts[k].fraction > 0.0).collect();
        let draw = match positive.as_slice() {
            [k] => Draw::One(*k),
            _ => {
                let table_parts: Vec<(Part<'_>, f64)> = positive
                    .iter()
                    .map(|&k| {
                        let p = &parts[k];
                        let part = match &p.psd.repr {
                            Repr::Mono(d) => Part::Atom(*d),
                            Repr::Tabulated(t) => Part::Table(&t.table),
                            // Refused above.
                            Repr::Mixture(_) => unreachable!("a nested mixture"),
                        };
                        (part, p.number_fraction)
                    })
                    .collect();
                match combined_table(&table_parts) {
                    Some(t) => Draw::Table(t),
                    None => {
                        return Err(vec![ParamError {
                            field: "components".into(),
                            detail: "the components hold no representable mass".into(),
                        }]);
                    }
                }
            }
        };
        Ok(Self { repr: Repr::Mixture(Arc::new(Mixture { basis, parts, draw })), stated: None })
    }

    /// The parts of a mixture, in the order stated; `None` for every other kind.
    pub fn mixture_parts(&self) -> Option<&[MixturePart]> {
        match &self.repr {
            Repr::Mixture(m) => Some(&m.parts),
            _ => None,
        }
    }

    /// The basis a mixture's fractions are stated on; `None` for every other kind.
    pub fn mixture_basis(&self) -> Option<Basis> {
        match &self.repr {
            Repr::Mixture(m) => Some(m.basis),
            _ => None,
        }
    }

    /// Whether this is a mixture.
    pub fn is_mixture(&self) -> bool {
        matches!(self.repr, Repr::Mixture(_))
    }
}

impl Mixture {
    pub(super) fn sample(&self, u: f64) -> f64 {
        match &self.draw {
            Draw::One(k) => self.parts[*k].psd.sample(u),
            Draw::Table(t) => t.sample(u),
        }
    }

    /// The parts with a positive fraction.
    fn present(&self) -> impl Iterator<Item = &MixturePart> {
        self.parts.iter().filter(|p| p.fraction > 0.0)
    }

    pub(super) fn d_min(&self) -> f64 {
        match &self.draw {
            Draw::One(k) => self.parts[*k].psd.d_min(),
            Draw::Table(t) => t.d_min(),
        }
    }

    pub(super) fn d_max(&self) -> f64 {
        match &self.draw {
            Draw::One(k) => self.parts[*k].psd.d_max(),
            Draw::Table(t) => t.d_max(),
        }
    }

    pub(super) fn is_monodisperse(&self) -> bool {
        match &self.draw {
            Draw::One(k) => self.parts[*k].psd.is_monodisperse(),
            Draw::Table(_) => false,
        }
    }

    pub(super) fn mean_d(&self) -> f64 {
        self.present().map(|p| p.number_fraction * p.psd.mean_diameter_um()).sum()
    }

    pub(super) fn mean_volume_um3(&self) -> f64 {
        self.present().map(|p| p.number_fraction * p.psd.mean_volume_um3()).sum()
    }

    pub(super) fn cdf(&self, d_um: f64, volume: bool) -> f64 {
        let c: f64 = self
            .present()
            .map(|p| {
                if volume {
                    p.volume_fraction * p.psd.volume_cdf(d_um)
                } else {
                    p.number_fraction * p.psd.number_cdf(d_um)
                }
            })
            .sum();
        c.clamp(0.0, 1.0)
    }
}
