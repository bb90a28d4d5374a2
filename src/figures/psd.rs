//! `psd`: the paper's figure 3. The requested size distribution on the number and the volume
//! basis (each bin's share from the distribution's exact CDFs, shown as a density per
//! micrometre), with the histogram of the diameters actually drawn over it. For a mixture,
//! each component with a positive fraction too, weighted by its number or volume fraction,
//! so that on each basis the components add up to the requested curve (their sum).

use super::caption::short;
use super::chart::{self, Doc, MARGIN};
use super::style::{self, HEIGHT, REST_COLORS, WIDTH};
use super::{FigureError, Input};
use crate::psd::{Basis, SizeDistribution};
use plotters::prelude::*;

/// Histogram bins over the diameter range.
pub const PSD_BINS: usize = 40;

/// One basis of the `psd` figure: shares of each bin, as densities (per micrometre).
#[derive(Clone, Debug, PartialEq)]
pub struct PsdPanel {
    /// `number` or `volume`.
    pub basis: &'static str,
    /// The drawn diameters' share of each bin (count, or sum of `d^3`) over its width.
    pub drawn: Vec<f64>,
    /// The requested distribution's share of each bin over its width; `None` without the job.
    pub requested: Option<Vec<f64>>,
    /// A mixture's components with a positive fraction, in the order stated, each weighted
    /// by its share of the spheres (number basis) or of the volume: they sum to `requested`.
    /// Empty for every other kind.
    pub components: Vec<PsdComponent>,
}

/// One component of a mixture on one basis of the `psd` figure.
#[derive(Clone, Debug, PartialEq)]
pub struct PsdComponent {
    /// `1: lognormal, 30 % by volume`: its place in the mixture, its kind, its stated fraction.
    pub label: String,
    /// Its weighted share of each bin over the bin's width.
    pub shares: Vec<f64>,
}

/// Each bin's share of `d` (by number or volume) over its width, from its exact CDF.
fn shares(d: &SizeDistribution, edges: &[f64], volume: bool) -> Vec<f64> {
    let cdf = |x: f64| if volume { d.volume_cdf(x) } else { d.number_cdf(x) };
    (0..edges.len() - 1)
        .map(|k| {
            // The first bin takes everything at or below its lower edge (a point mass).
            let below = if k == 0 { 0.0 } else { cdf(edges[k]) };
            (cdf(edges[k + 1]) - below) / (edges[k + 1] - edges[k])
        })
        .collect()
}

/// The weighted components of a mixture (none for another kind).
fn components(d: &SizeDistribution, edges: &[f64], volume: bool) -> Vec<PsdComponent> {
    let (Some(parts), Some(basis)) = (d.mixture_parts(), d.mixture_basis()) else {
        return Vec::new();
    };
    let basis = match basis {
        Basis::Volume => "volume",
        Basis::Number => "number",
    };
    parts
        .iter()
        .enumerate()
        .filter(|(_, p)| p.fraction > 0.0)
        .map(|(k, p)| {
            let w = if volume { p.volume_fraction } else { p.number_fraction };
            let kind = p.psd.stated().and_then(|v| v.get("kind")).and_then(|v| v.as_str());
            PsdComponent {
                label: format!(
                    "{}: {}, {} % by {basis}",
                    k + 1,
                    kind.unwrap_or("component"),
                    short(100.0 * p.fraction)
                ),
                shares: shares(&p.psd, edges, volume).into_iter().map(|s| w * s).collect(),
            }
        })
        .collect()
}

/// What `psd` draws.
#[derive(Clone, Debug)]
pub struct PsdLayout {
    /// The title.
    pub title: String,
    /// The line below the title: the job (`caption`).
    pub subtitle: String,
    /// Bin edges, micrometres (`PSD_BINS + 1` of them).
    pub edges: Vec<f64>,
    /// The number basis and the volume basis.
    pub panels: [PsdPanel; 2],
}

/// The layout of `psd` for `input`, titled with `subtitle` below.
pub fn psd_layout(input: &Input<'_>, subtitle: &str) -> PsdLayout {
    let p = input.packing;
    let dist = input.job.map(|j| &j.psd);
    let drawn_min = p.spheres.iter().map(|s| 2.0 * s.radius).fold(f64::INFINITY, f64::min);
    let (mut lo, mut hi) = match dist {
        Some(d) => (d.d_min(), d.d_max()),
        None if drawn_min.is_finite() => (drawn_min, p.d_max()),
        None => (0.0, 1.0),
    };
    if drawn_min.is_finite() {
        (lo, hi) = (lo.min(drawn_min), hi.max(p.d_max()));
    }
    if hi <= lo {
        // Monodisperse: one diameter, shown in the middle of a +-10% window.
        (lo, hi) = (lo * 0.9, lo * 1.1 + f64::MIN_POSITIVE);
    }
    let w = (hi - lo) / PSD_BINS as f64;
    let edges: Vec<f64> =
        (0..=PSD_BINS).map(|k| if k == PSD_BINS { hi } else { lo + w * k as f64 }).collect();
    let bin_of = |d: f64| (((d - lo) / w) as usize).min(PSD_BINS - 1);
    let (mut count, mut vol) = (vec![0.0; PSD_BINS], vec![0.0; PSD_BINS]);
    for s in &p.spheres {
        let d = 2.0 * s.radius;
        let k = bin_of(d);
        count[k] += 1.0;
        vol[k] += d * d * d;
    }
    let density = |v: Vec<f64>| {
        let total: f64 = v.iter().sum();
        v.iter()
            .enumerate()
            .map(|(k, x)| if total > 0.0 { x / total / (edges[k + 1] - edges[k]) } else { 0.0 })
            .collect::<Vec<f64>>()
    };
    let requested = |volume: bool| dist.map(|d| shares(d, &edges, volume));
    let parts = |volume: bool| dist.map_or_else(Vec::new, |d| components(d, &edges, volume));
    PsdLayout {
        title: format!("Size distribution: requested and drawn ({} spheres)", p.spheres.len()),
        subtitle: subtitle.to_string(),
        panels: [
            PsdPanel {
                basis: "number",
                drawn: density(count),
                requested: requested(false),
                components: parts(false),
            },
            PsdPanel {
                basis: "volume",
                drawn: density(vol),
                requested: requested(true),
                components: parts(true),
            },
        ],
        edges,
    }
}

pub fn draw(l: &PsdLayout) -> Result<String, FigureError> {
    Doc::new(WIDTH, HEIGHT).render(|root, _| {
        let area = chart::titled(root, &l.title, &l.subtitle)?;
        let halves = area.split_evenly((1, 2));
        let (lo, hi) = (l.edges[0], l.edges[l.edges.len() - 1]);
        for (panel, half) in l.panels.iter().zip(&halves) {
            let top = panel
                .drawn
                .iter()
                .chain(panel.requested.iter().flatten())
                .fold(0.0f64, |m, v| m.max(*v))
                .max(1e-12)
                * 1.15;
            let mut c = ChartBuilder::on(half)
                .margin(MARGIN)
                .caption(format!("{} basis", panel.basis), chart::label_font())
                .x_label_area_size(chart::BOTTOM_LABELS)
                .y_label_area_size(chart::LEFT_LABELS + 10)
                .build_cartesian_2d(lo..hi, 0.0..top)?;
            let y_desc = format!("{} fraction per um", panel.basis);
            chart::axes(&mut c.configure_mesh(), "diameter (um)", &y_desc)
                .x_labels(6)
                .light_line_style(chart::GRID)
                .draw()?;
            let bar = style::rgb(REST_COLORS[0]).mix(0.55);
            c.draw_series(panel.drawn.iter().enumerate().map(|(k, v)| {
                Rectangle::new([(l.edges[k], 0.0), (l.edges[k + 1], *v)], bar.filled())
            }))?
            .label("drawn diameters")
            .legend(chart::box_key(bar.filled()));
            let steps = |v: &[f64]| {
                let mut s = Vec::with_capacity(2 * v.len());
                for (k, y) in v.iter().enumerate() {
                    s.push((l.edges[k], *y));
                    s.push((l.edges[k + 1], *y));
                }
                s
            };
            if let Some(req) = &panel.requested {
                let (name, width) = if panel.components.is_empty() {
                    ("requested", 2)
                } else {
                    ("requested (sum)", 5)
                };
                c.draw_series(LineSeries::new(steps(req), BLACK.stroke_width(width)))?
                    .label(name)
                    .legend(chart::line_key(BLACK.stroke_width(width)));
            }
            // Each component over the sum (where it is the whole, its colour inside the
            // black), from its first bin with spheres to its last: not along the axis
            // where it has none.
            for (k, part) in panel.components.iter().enumerate() {
                let line = style::rgb(REST_COLORS[(k + 1) % REST_COLORS.len()]).stroke_width(2);
                let first = part.shares.iter().position(|v| *v > 0.0).unwrap_or(0);
                let last = part.shares.iter().rposition(|v| *v > 0.0).unwrap_or(0);
                let pts = steps(&part.shares)[2 * first..2 * last + 2].to_vec();
                c.draw_series(LineSeries::new(pts, line))?
                    .label(part.label.as_str())
                    .legend(chart::line_key(line));
            }
            chart::legend(&mut c, SeriesLabelPosition::UpperRight)?;
        }
        let _ = short(lo);
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mixture_s_weighted_components_add_up_to_it_on_both_bases() {
        let fine = SizeDistribution::lognormal(8.0, 0.4, None, None, Basis::Volume).unwrap();
        let coarse = SizeDistribution::monodisperse(40.0);
        let zero = SizeDistribution::uniform(1.0, 2.0, Basis::Volume).unwrap();
        let d =
            SizeDistribution::mixture(vec![(0.3, fine), (0.0, zero), (0.7, coarse)], Basis::Volume)
                .unwrap();
        let (lo, hi) = (d.d_min(), d.d_max());
        let edges: Vec<f64> =
            (0..=PSD_BINS).map(|k| lo + (hi - lo) * k as f64 / PSD_BINS as f64).collect();
        for volume in [false, true] {
            let sum = shares(&d, &edges, volume);
            let parts = components(&d, &edges, volume);
            // The zero component is left out; the others keep their place in the mixture.
            let labels: Vec<&str> = parts.iter().map(|p| p.label.as_str()).collect();
            assert_eq!(labels, ["1: component, 30 % by volume", "3: component, 70 % by volume"]);
            let total: f64 = sum.iter().zip(edges.windows(2)).map(|(s, w)| s * (w[1] - w[0])).sum();
            assert!((total - 1.0).abs() < 1e-12, "{total}");
            for k in 0..PSD_BINS {
                let s: f64 = parts.iter().map(|p| p.shares[k]).sum();
                assert!(
                    (s - sum[k]).abs() <= 1e-12 * sum[k].max(1.0),
                    "bin {k}: {s} vs {}",
                    sum[k]
                );
            }
            // The coarse powder's point mass is all in the last bin, with its fraction.
            let w = hi - edges[PSD_BINS - 1];
            let share = parts[1].shares[PSD_BINS - 1] * w;
            let expect = if volume { 0.7 } else { d.mixture_parts().unwrap()[2].number_fraction };
            assert!((share - expect).abs() < 1e-12, "{share} vs {expect}");
        }
    }
}
