//! Particle size distributions (STUB: monodisperse only; the PSD helper replaces this).

/// A size distribution sampled by number with one uniform draw (MODEL.md 2).
#[derive(Clone, Debug, PartialEq)]
pub struct SizeDistribution {
    d: f64,
}

impl SizeDistribution {
    /// All spheres of diameter `d_um`.
    pub fn monodisperse(d_um: f64) -> Self {
        Self { d: d_um }
    }
    /// The diameter (micrometres) at number-CDF value `u` in `[0, 1)`.
    pub fn sample(&self, _u: f64) -> f64 {
        self.d
    }
    /// Smallest diameter that can be drawn, micrometres.
    pub fn d_min(&self) -> f64 {
        self.d
    }
    /// Largest diameter that can be drawn, micrometres.
    pub fn d_max(&self) -> f64 {
        self.d
    }
    /// Number-weighted mean sphere volume, um^3.
    pub fn mean_volume_um3(&self) -> f64 {
        std::f64::consts::PI / 6.0 * self.d.powi(3)
    }
}
