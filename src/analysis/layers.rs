//! The measures of spread layers (docs/model.md 7.2 step 6): each layer's gap, its
//! solid-equivalent depth and packing fraction, what the strike-off and the releases did,
//! the struck surface, and the sizes kept beside the sizes fed; and the run's summary of
//! them (the effective layer thickness and its limit).

use super::surface::SurfaceColumns;
use crate::engine::LayerRaw;
use crate::jobspec::Spread;
use crate::memory::OutOfMemory;
use crate::packing::{Boundary, Packing, Sphere, surface_columns};
use serde::{Deserialize, Serialize};

/// One layer's row of `layers.csv` and `layers.json`, lengths in micrometres. The columns,
/// in order, are the fields in order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LayerRow {
    /// From 1.
    pub layer: u32,
    /// `z_b(n)`, the blade's height in the machine's frame.
    pub blade_um: f64,
    /// `z_s(n)`, the substrate's height in the machine's frame (0 without melting).
    pub substrate_um: f64,
    /// `h_n`, the gap (docs/model.md 7.2).
    pub gap_um: f64,
    /// `s_n`, the kept spheres' volume over the bed's area: the solid-equivalent depth.
    pub solid_um: f64,
    /// `phi_n = s_n / h_n`.
    pub phi: f64,
    /// Spheres dropped in the layer.
    pub dropped: u64,
    /// Spheres the strike-off removed.
    pub removed: u64,
    /// Releases (a sphere released twice counts twice).
    pub released: u64,
    /// The layer's spheres left after the strike-off.
    pub kept: u64,
    /// The share of the surface columns (`floor(L / d_max)` a side) that hold the centre
    /// of a kept sphere of this layer.
    pub coverage: f64,
    /// `s_H` of the struck surface (the bed after the releases, docs/model.md 5).
    pub roughness_um: f64,
    /// Diameters at 10, 50 and 90 % of the kept spheres' volume; `null` when none is kept.
    pub d10_um: Option<f64>,
    /// Diameter at 50 % of the kept volume.
    pub d50_um: Option<f64>,
    /// Diameter at 90 % of the kept volume.
    pub d90_um: Option<f64>,
    /// The same of the layer's drops.
    pub feed_d10_um: Option<f64>,
    /// Diameter at 50 % of the drops' volume.
    pub feed_d50_um: Option<f64>,
    /// Diameter at 90 % of the drops' volume.
    pub feed_d90_um: Option<f64>,
}

/// The columns of [`LayerRow`], in order (the CSV header).
pub const LAYER_COLUMNS: [&str; 18] = [
    "layer",
    "blade_um",
    "substrate_um",
    "gap_um",
    "solid_um",
    "phi",
    "dropped",
    "removed",
    "released",
    "kept",
    "coverage",
    "roughness_um",
    "d10_um",
    "d50_um",
    "d90_um",
    "feed_d10_um",
    "feed_d50_um",
    "feed_d90_um",
];

/// `summary.json`'s `spread` object: where the layers went.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpreadSummary {
    /// Layers spread.
    pub layers: u32,
    /// The mean `phi` of the last three layers (of all, when fewer).
    pub phi_last: f64,
    /// `h_k`, the last layer's gap: the effective layer thickness.
    pub gap_last_um: f64,
    /// `t rho_s / phi_last`, the gap the layers tend to with melting; `null` when
    /// `phi_last` is 0.
    pub gap_limit_um: Option<f64>,
    /// The first layer whose gap is within 5 % of `gap_limit_um`; `null` when none is (or
    /// without melting, where the gap is `t` from the second layer on).
    pub layers_to_95pct: Option<u32>,
    /// The job's `particles` ran out before the last layer was covered.
    pub capped: bool,
}

/// Measures every layer. `lx`, `ly`: the bed's sides; `d_max`: the distribution's largest
/// diameter (the surface columns' width).
pub fn measure_layers(
    layers: &[LayerRaw],
    sp: &Spread,
    (lx, ly, boundary): (f64, f64, Boundary),
    d_max: f64,
) -> Result<Vec<LayerRow>, OutOfMemory> {
    let mut rows = Vec::with_capacity(layers.len());
    // Without melting the struck surface is the whole bed's: the layers below stay put.
    let mut below: Vec<Sphere> = Vec::new();
    for raw in layers {
        let solid = raw.kept.iter().map(volume).sum::<f64>() / (lx * ly);
        let bed = if sp.melt {
            Packing::new(lx, ly, boundary, raw.kept.clone())
        } else {
            below.extend_from_slice(&raw.kept);
            Packing::new(lx, ly, boundary, below.clone())
        };
        let mut surface = SurfaceColumns::new(&bed, d_max)?;
        for s in &bed.spheres {
            surface.add(s);
        }
        let roughness_um = surface.finish().roughness_um;
        let kept_d: Vec<f64> = raw.kept.iter().map(|s| 2.0 * s.radius).collect();
        let [d10_um, d50_um, d90_um] = volume_percentiles(&kept_d);
        let [feed_d10_um, feed_d50_um, feed_d90_um] = volume_percentiles(&raw.feed_um);
        rows.push(LayerRow {
            layer: raw.layer,
            blade_um: raw.blade_um,
            substrate_um: raw.substrate_um,
            gap_um: raw.gap_um,
            solid_um: solid,
            phi: solid / raw.gap_um,
            dropped: raw.dropped,
            removed: raw.removed,
            released: raw.released,
            kept: raw.kept.len() as u64,
            coverage: coverage(&raw.kept, lx, ly, d_max),
            roughness_um,
            d10_um,
            d50_um,
            d90_um,
            feed_d10_um,
            feed_d50_um,
            feed_d90_um,
        });
    }
    Ok(rows)
}

/// The summary of the rows of a run (at least one row).
pub fn summarise_layers(rows: &[LayerRow], sp: &Spread, capped: bool) -> SpreadSummary {
    let last = &rows[rows.len().saturating_sub(3)..];
    let phi_last = last.iter().map(|r| r.phi).sum::<f64>() / last.len().max(1) as f64;
    let gap_limit_um = (phi_last > 0.0).then(|| sp.layer_um * sp.solid_fraction / phi_last);
    let layers_to_95pct = match gap_limit_um {
        Some(limit) if sp.melt => {
            rows.iter().find(|r| (r.gap_um - limit).abs() <= 0.05 * limit).map(|r| r.layer)
        }
        _ => None,
    };
    SpreadSummary {
        layers: rows.len() as u32,
        phi_last,
        gap_last_um: rows.last().map_or(0.0, |r| r.gap_um),
        gap_limit_um,
        layers_to_95pct,
        capped,
    }
}

fn volume(s: &Sphere) -> f64 {
    std::f64::consts::PI * 4.0 / 3.0 * s.radius * s.radius * s.radius
}

/// The share of the surface columns holding the centre of one of `kept`.
fn coverage(kept: &[Sphere], lx: f64, ly: f64, d_max: f64) -> f64 {
    let (nx, ny) = (surface_columns(lx, d_max), surface_columns(ly, d_max));
    let (wx, wy) = (lx / nx as f64, ly / ny as f64);
    let mut held: Vec<u64> = kept
        .iter()
        .map(|s| {
            let ix = super::surface::column_of(s.center.x, wx, nx) as u64;
            let iy = super::surface::column_of(s.center.y, wy, ny) as u64;
            iy * nx as u64 + ix
        })
        .collect();
    held.sort_unstable();
    held.dedup();
    held.len() as f64 / (nx as f64 * ny as f64)
}

/// The diameters at 10, 50 and 90 % of the cumulative volume of `d` (the smallest diameter
/// at which the volume of the spheres up to it reaches the share); `None` for no spheres.
pub fn volume_percentiles(d: &[f64]) -> [Option<f64>; 3] {
    if d.is_empty() {
        return [None; 3];
    }
    let mut sorted = d.to_vec();
    sorted.sort_unstable_by(f64::total_cmp);
    let total: f64 = sorted.iter().map(|d| d * d * d).sum();
    [0.1, 0.5, 0.9].map(|p| {
        let mut acc = 0.0;
        for &x in &sorted {
            acc += x * x * x;
            if acc >= p * total {
                return Some(x);
            }
        }
        sorted.last().copied()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn volume_percentiles_weigh_by_volume() {
        // Nine spheres of 1 um and one of 3 um: 27 of the 36 um^3 are the big one.
        let mut d = vec![1.0; 9];
        d.push(3.0);
        assert_eq!(volume_percentiles(&d), [Some(1.0), Some(3.0), Some(3.0)]);
        assert_eq!(volume_percentiles(&[]), [None; 3]);
    }

    #[test]
    fn the_summary_takes_the_last_three_layers_and_the_limit() {
        let sp = Spread {
            layer_um: 30.0,
            layers: 5,
            first_gap_um: 30.0,
            strike: crate::jobspec::Strike::Top,
            melt: true,
            solid_fraction: 1.0,
            overfill_um: 10.0,
        };
        let row = |layer, gap_um, phi| LayerRow {
            layer,
            blade_um: 0.0,
            substrate_um: 0.0,
            gap_um,
            solid_um: phi * gap_um,
            phi,
            dropped: 0,
            removed: 0,
            released: 0,
            kept: 0,
            coverage: 1.0,
            roughness_um: 0.0,
            d10_um: None,
            d50_um: None,
            d90_um: None,
            feed_d10_um: None,
            feed_d50_um: None,
            feed_d90_um: None,
        };
        let rows = [row(1, 30.0, 0.3), row(2, 51.0, 0.5), row(3, 55.5, 0.5), row(4, 57.0, 0.5)];
        let s = summarise_layers(&rows, &sp, false);
        assert_eq!(s.phi_last, 0.5);
        assert_eq!(s.gap_limit_um, Some(60.0));
        assert_eq!(s.gap_last_um, 57.0);
        // 51 is 15 % short of 60, 55.5 within 7.5 %, 57 within 5 %.
        assert_eq!(s.layers_to_95pct, Some(4));
    }
}
