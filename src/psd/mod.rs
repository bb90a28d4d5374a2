//! Particle size distributions, sampled by number with one uniform draw (docs/model.md 2).
//!
//! A `SizeDistribution` is built by one constructor per kind of the job's `psd`
//! (`monodisperse`, `uniform`, `normal`, `lognormal`, `percentiles`, `table`, `cumulative`,
//! in `kinds.rs` and `table_kinds.rs`; `mixture`, a blend of the others, in `mixture.rs`),
//! each with the `Basis` its fractions or percentiles are stated on. Sampling is always by
//! number: a volume-basis density `q3(d)` becomes `q0(d) ~ q3(d) / d^3`.
//!
//! Representation (`number_cdf.rs`): a monodisperse distribution is its diameter, returned
//! exactly. Every other kind is a number CDF tabulated on about 8,000 nodes (a grid uniform in
//! `d` merged with one uniform in `ln d`, plus every bin edge), with the mass of each
//! interval integrated by Gauss-Legendre, and `sample` inverts it exactly for a density
//! linear inside each interval: sampled quantiles agree with the analytic ones to about
//! `1e-10` relative (tested to `1e-9`), and `sample` is nondecreasing in `u` bit for bit.
//! Normal and lognormal tails are cut at `TAIL_SIGMAS` (mass beyond `1e-30`), so `d_min`
//! and `d_max` are the bounds a draw can actually reach. A mixture of several components is
//! drawn from one table combining theirs (`mixture_table.rs`), its point masses included.
//!
//! Everything transcendental goes through `crate::math::portable` (libm): a distribution built
//! from the same parameters samples the same bits on every machine.
//!
//! Exports: `SizeDistribution`, `Basis`, `Bin`, `CurvePoint`, `ParamError`,
//! `PercentileFit`, `MixturePart`, `mixture_problems`, `set_mixture_fractions`, and the
//! constants `TAIL_SIGMAS`, `DEFAULT_BOUND_SIGMAS`, `MAX_SIZE_RATIO`, `MIN_REL_WIDTH`,
//! `FRACTION_SUM_TOL`, `MAX_TABLE_ROWS`, `MAX_MIXTURE_COMPONENTS`, `NESTED_MIXTURE`.

mod fit;
mod kinds;
mod mixture;
mod mixture_table;
#[cfg(test)]
mod mixture_tests;
pub mod normal;
mod number_cdf;
mod shape;
mod table_kinds;
#[cfg(test)]
mod tests;

pub use fit::{DEFAULT_BOUND_SIGMAS, PercentileFit};
pub use kinds::{FRACTION_SUM_TOL, MAX_SIZE_RATIO, MIN_REL_WIDTH, ParamError};
pub use mixture::{
    MAX_MIXTURE_COMPONENTS, MixturePart, NESTED as NESTED_MIXTURE, mixture_problems,
    set_mixture_fractions,
};
pub use shape::{Basis, TAIL_SIGMAS};
pub use table_kinds::{Bin, CurvePoint, MAX_TABLE_ROWS};

use number_cdf::Table;
use shape::Shape;
use std::sync::Arc;

/// A size distribution sampled by number with one uniform draw (docs/model.md 2).
/// Cheap to clone: the table is shared.
#[derive(Clone, Debug)]
pub struct SizeDistribution {
    repr: Repr,
    /// The job's `psd` object this distribution was built from, as JSON (`None` when built in
    /// code): kept so a run directory can record the job as given (`job.json`). Not part of
    /// equality, which compares what is sampled.
    stated: Option<Arc<serde_json::Value>>,
}

impl PartialEq for SizeDistribution {
    fn eq(&self, other: &Self) -> bool {
        self.repr == other.repr
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Repr {
    /// Every sphere has this diameter, micrometres.
    Mono(f64),
    Tabulated(Arc<Tabulated>),
    /// A blend of the others (`mixture.rs`).
    Mixture(Arc<mixture::Mixture>),
}

#[derive(Debug, PartialEq)]
struct Tabulated {
    shape: Shape,
    basis: Basis,
    table: Table,
    fit: Option<PercentileFit>,
}

impl SizeDistribution {
    /// All spheres of diameter `d_um` (micrometres; the caller guarantees `> 0` and finite:
    /// `try_monodisperse` checks).
    pub fn monodisperse(d_um: f64) -> Self {
        Self { repr: Repr::Mono(d_um), stated: None }
    }

    /// Tabulates a continuous shape; `None` when it holds no mass.
    fn tabulated(shape: Shape, basis: Basis, fit: Option<PercentileFit>) -> Option<Self> {
        let table = Table::build(&shape, basis)?;
        Some(Self {
            repr: Repr::Tabulated(Arc::new(Tabulated { shape, basis, table, fit })),
            stated: None,
        })
    }

    /// The diameter (micrometres) at number-CDF value `u` in `[0, 1)`: a pure, deterministic
    /// function, nondecreasing in `u`, with values in `[d_min, d_max]`. `u` outside `[0, 1]`
    /// is clamped; NaN gives `d_min`.
    pub fn sample(&self, u: f64) -> f64 {
        match &self.repr {
            Repr::Mono(d) => *d,
            Repr::Tabulated(t) => t.table.sample(u),
            Repr::Mixture(m) => m.sample(u),
        }
    }

    /// The number-basis quantile at `p` (the same function as `sample`).
    pub fn quantile(&self, p: f64) -> f64 {
        self.sample(p)
    }

    /// The same distribution, recording the JSON it was stated in (the job's `psd` object).
    pub fn with_stated(mut self, json: serde_json::Value) -> Self {
        self.stated = Some(Arc::new(json));
        self
    }

    /// The JSON the distribution was stated in, if it came from a job.
    pub fn stated(&self) -> Option<&serde_json::Value> {
        self.stated.as_deref()
    }

    /// Whether every sphere has the same diameter (a mixture whose one positive component
    /// is monodisperse included).
    pub fn is_monodisperse(&self) -> bool {
        match &self.repr {
            Repr::Mono(_) => true,
            Repr::Tabulated(_) => false,
            Repr::Mixture(m) => m.is_monodisperse(),
        }
    }

    /// Smallest diameter that can be drawn, micrometres.
    pub fn d_min(&self) -> f64 {
        match &self.repr {
            Repr::Mono(d) => *d,
            Repr::Tabulated(t) => t.table.d_min(),
            Repr::Mixture(m) => m.d_min(),
        }
    }

    /// Largest diameter that can be drawn, micrometres.
    pub fn d_max(&self) -> f64 {
        match &self.repr {
            Repr::Mono(d) => *d,
            Repr::Tabulated(t) => t.table.d_max(),
            Repr::Mixture(m) => m.d_max(),
        }
    }

    /// Number-weighted mean diameter `E[d]`, micrometres.
    pub fn mean_diameter_um(&self) -> f64 {
        match &self.repr {
            Repr::Mono(d) => *d,
            Repr::Tabulated(t) => t.table.mean_d(),
            Repr::Mixture(m) => m.mean_d(),
        }
    }

    /// Number-weighted mean sphere volume `pi/6 E[d^3]`, um^3.
    pub fn mean_volume_um3(&self) -> f64 {
        let d3 = match &self.repr {
            Repr::Mono(d) => d * d * d,
            Repr::Tabulated(t) => t.table.mean_d3(),
            Repr::Mixture(m) => return m.mean_volume_um3(),
        };
        std::f64::consts::PI / 6.0 * d3
    }

    /// Fraction of the spheres, by number, with diameter at most `d_um`.
    pub fn number_cdf(&self, d_um: f64) -> f64 {
        self.cdf(d_um, false)
    }

    /// Fraction of the total sphere volume in spheres of diameter at most `d_um`.
    pub fn volume_cdf(&self, d_um: f64) -> f64 {
        self.cdf(d_um, true)
    }

    fn cdf(&self, d_um: f64, volume: bool) -> f64 {
        match &self.repr {
            Repr::Mono(d) => {
                if d_um >= *d {
                    1.0
                } else {
                    0.0
                }
            }
            Repr::Tabulated(t) => t.table.cdf_at(&t.shape, t.basis, d_um, volume),
            Repr::Mixture(m) => m.cdf(d_um, volume),
        }
    }

    /// The fit behind a `percentiles` distribution (its median, sigma, bounds and RMS
    /// residual in `ln d`); `None` for every other kind.
    pub fn percentile_fit(&self) -> Option<PercentileFit> {
        match &self.repr {
            Repr::Tabulated(t) => t.fit,
            Repr::Mono(_) | Repr::Mixture(_) => None,
        }
    }
}
