//! Profile bins: their edges and the rows the profiles report.

use super::BIN_SLIVER_REL;
use serde::{Deserialize, Serialize};

/// One z bin of a profile: `z_lo_um <= z <= z_hi_um`, its porosity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ZBin {
    /// Lower edge, micrometres.
    pub z_lo_um: f64,
    /// Upper edge, micrometres.
    pub z_hi_um: f64,
    /// Porosity of the bin, in `[0, 1]` up to round-off.
    pub porosity: f64,
}

/// One x bin of a profile: `x_lo_um <= x <= x_hi_um`, its porosity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct XBin {
    /// Lower edge, micrometres.
    pub x_lo_um: f64,
    /// Upper edge, micrometres.
    pub x_hi_um: f64,
    /// Porosity of the bin, in `[0, 1]` up to round-off.
    pub porosity: f64,
}

/// Bins of width `bin` covering `[0, extent]`: bin `i` is `[i bin, min((i + 1) bin, extent)]`,
/// so only the last one may be narrower. A last bin narrower than `BIN_SLIVER_REL * bin` is
/// dropped (and its predecessor extended to `extent`). Edges are computed as `i * bin`, never
/// accumulated, so they carry no drift. Empty when `bin` or `extent` is not positive and finite.
#[derive(Clone, Copy, Debug)]
pub(super) struct Bins {
    pub bin: f64,
    pub extent: f64,
    pub n: usize,
}

impl Bins {
    pub fn new(bin: f64, extent: f64) -> Self {
        let ok = bin > 0.0 && bin.is_finite() && extent > 0.0 && extent.is_finite();
        if !ok {
            return Bins { bin: 1.0, extent: 0.0, n: 0 };
        }
        let mut n = (extent / bin).ceil() as usize;
        if n > 1 && extent - (n - 1) as f64 * bin < BIN_SLIVER_REL * bin {
            n -= 1;
        }
        Bins { bin, extent, n: n.max(1) }
    }

    pub fn lo(&self, i: usize) -> f64 {
        i as f64 * self.bin
    }

    pub fn hi(&self, i: usize) -> f64 {
        if i + 1 == self.n { self.extent } else { (i + 1) as f64 * self.bin }
    }

    /// The bins `[first, last]` that the interval `[a, b]` may overlap, or `None` when it lies
    /// outside `[0, extent]`. Conservative by one bin at either end is harmless: the exact
    /// volume of a sphere in a bin it does not reach is 0.
    pub fn range(&self, a: f64, b: f64) -> Option<(usize, usize)> {
        if self.n == 0 || b <= 0.0 || a >= self.extent {
            return None;
        }
        let at = |t: f64| {
            let i = (t / self.bin).floor();
            if i <= 0.0 { 0 } else { (i as usize).min(self.n - 1) }
        };
        Some((at(a), at(b)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_bin_is_narrower_and_reported_true() {
        let b = Bins::new(0.3, 1.0);
        assert_eq!(b.n, 4);
        assert_eq!(b.lo(3), 3.0 * 0.3);
        assert_eq!(b.hi(3), 1.0);
        assert_eq!(b.hi(2), 3.0 * 0.3);
    }

    #[test]
    fn round_off_slivers_are_dropped() {
        // 1.0 / 0.1 is 10 exactly in floating point but 10 * 0.1 is not 1.0: no 11th bin.
        let b = Bins::new(0.1, 1.0);
        assert_eq!(b.n, 10);
        assert_eq!(b.hi(9), 1.0);
        let b = Bins::new(0.1, 0.3);
        assert_eq!(b.n, 3);
        assert_eq!(b.hi(2), 0.3);
    }

    #[test]
    fn degenerate_widths_give_no_bins() {
        assert_eq!(Bins::new(0.0, 1.0).n, 0);
        assert_eq!(Bins::new(f64::NAN, 1.0).n, 0);
        assert_eq!(Bins::new(1.0, 0.0).n, 0);
        assert_eq!(Bins::new(1.0, 0.0).range(0.0, 1.0), None);
    }
}
