//! `psd`: the paper's figure 3. The requested size distribution on the number and the volume
//! basis (each bin's share from the distribution's exact CDFs, shown as a density per
//! micrometre), with the histogram of the diameters actually drawn over it.

use super::caption::short;
use super::chart::{self, Doc, MARGIN};
use super::style::{self, HEIGHT, REST_COLORS, WIDTH};
use super::{FigureError, Input};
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
    let requested = |volume: bool| {
        dist.map(|d| {
            let cdf = |x: f64| if volume { d.volume_cdf(x) } else { d.number_cdf(x) };
            (0..PSD_BINS)
                .map(|k| {
                    // The first bin takes everything at or below its lower edge (a point mass).
                    let below = if k == 0 { 0.0 } else { cdf(edges[k]) };
                    (cdf(edges[k + 1]) - below) / (edges[k + 1] - edges[k])
                })
                .collect()
        })
    };
    PsdLayout {
        title: format!("Size distribution: requested and drawn ({} spheres)", p.spheres.len()),
        subtitle: subtitle.to_string(),
        panels: [
            PsdPanel { basis: "number", drawn: density(count), requested: requested(false) },
            PsdPanel { basis: "volume", drawn: density(vol), requested: requested(true) },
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
            if let Some(req) = &panel.requested {
                let mut steps = Vec::with_capacity(2 * req.len());
                for (k, v) in req.iter().enumerate() {
                    steps.push((l.edges[k], *v));
                    steps.push((l.edges[k + 1], *v));
                }
                c.draw_series(LineSeries::new(steps, BLACK.stroke_width(2)))?
                    .label("requested")
                    .legend(chart::line_key(BLACK.stroke_width(2)));
            }
            chart::legend(&mut c, SeriesLabelPosition::UpperRight)?;
        }
        let _ = short(lo);
        Ok(())
    })
}
