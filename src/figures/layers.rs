//! `layers`: a spread run layer by layer (docs/model.md 8). Left, each layer's packing
//! fraction `phi_n = s_n / h_n`; right, its gap in layer thicknesses, `h_n / t`, with the
//! limit the recurrence `h_(n+1) = t + h_n (1 - phi_n / rho_s)` tends to, `rho_s / phi_last`
//! (summary.json's `gap_limit_um / t`), dashed. Drawn for spread runs only.

use super::caption::short;
use super::chart::{self, Doc, MARGIN};
use super::style::{self, HEIGHT, REST_COLORS, WIDTH};
use super::{FigureError, Input};
use crate::analysis::{LayerRow, summarise_layers};
use plotters::prelude::*;

/// What `layers` draws.
#[derive(Clone, Debug)]
pub struct LayersLayout {
    /// The title.
    pub title: String,
    /// The line below the title: the job (`caption`).
    pub subtitle: String,
    /// `t`, the platform step, micrometres: the job's `layer_um`, else (no job) the blade's
    /// step between the first two layers, else the first gap.
    pub layer_um: f64,
    /// `(n, phi_n)`, one point a layer.
    pub phi: Vec<(f64, f64)>,
    /// `(n, h_n / t)`, one point a layer.
    pub gap: Vec<(f64, f64)>,
    /// `rho_s / phi_last`, the gap's limit in layer thicknesses; `None` without melting
    /// (the gap is then `t` from the second layer on), without the job, or when nothing was
    /// kept.
    pub limit: Option<f64>,
}

/// The layout of `layers` for `rows` (at least one).
pub fn layers_layout(input: &Input<'_>, rows: &[LayerRow], subtitle: &str) -> LayersLayout {
    let spread = input.job.and_then(|j| j.spread.as_ref());
    let layer_um = match (spread, rows) {
        (Some(sp), _) => sp.layer_um,
        (None, [a, b, ..]) => b.blade_um - a.blade_um,
        (None, [a]) => a.gap_um,
        (None, []) => 1.0,
    };
    let limit = spread
        .filter(|sp| sp.melt && !rows.is_empty())
        .and_then(|sp| summarise_layers(rows, sp, false).gap_limit_um)
        .map(|g| g / layer_um);
    let n = |r: &LayerRow| f64::from(r.layer);
    let last = rows.last();
    let title = match last {
        Some(r) => format!(
            "Spread layers: {} of t = {} um; last phi = {}, gap = {} t{}",
            rows.len(),
            short(layer_um),
            short(r.phi),
            short(r.gap_um / layer_um),
            limit.map_or(String::new(), |l| format!(", limit {} t", short(l)))
        ),
        None => "Spread layers: none".to_string(),
    };
    LayersLayout {
        title,
        subtitle: subtitle.to_string(),
        layer_um,
        phi: rows.iter().map(|r| (n(r), r.phi)).collect(),
        gap: rows.iter().map(|r| (n(r), r.gap_um / layer_um)).collect(),
        limit,
    }
}

pub fn draw(l: &LayersLayout) -> Result<String, FigureError> {
    Doc::new(WIDTH, HEIGHT).render(|root, _| {
        let area = chart::titled(root, &l.title, &l.subtitle)?;
        let halves = area.split_evenly((1, 2));
        let k = l.phi.len().max(1) as f64;
        let xs = 0.5..k + 0.5;
        let dot = style::rgb(REST_COLORS[0]);
        let red = style::rgb(REST_COLORS[4]);
        let panels = [
            ("packing fraction of the layer", "phi_n = s_n / h_n", &l.phi, None),
            ("gap in layer thicknesses", "h_n / t", &l.gap, l.limit),
        ];
        for ((what, y_desc, pts, limit), half) in panels.into_iter().zip(&halves) {
            let top = pts.iter().map(|p| p.1).chain(limit).fold(0.0f64, f64::max).max(1e-9) * 1.15;
            let mut c = ChartBuilder::on(half)
                .margin(MARGIN)
                .caption(what, chart::label_font())
                .x_label_area_size(chart::BOTTOM_LABELS)
                .y_label_area_size(chart::LEFT_LABELS + 10)
                .build_cartesian_2d(xs.clone(), 0.0..top)?;
            chart::axes(&mut c.configure_mesh(), "layer n", y_desc)
                .x_labels(pts.len().clamp(2, 10))
                .light_line_style(chart::GRID)
                .draw()?;
            c.draw_series(LineSeries::new(pts.iter().copied(), dot.stroke_width(2)))?;
            c.draw_series(pts.iter().map(|&p| Circle::new(p, 6, dot.filled())))?
                .label(y_desc)
                .legend(chart::line_key(dot.stroke_width(2)));
            if let Some(lim) = limit {
                c.draw_series(DashedLineSeries::new(
                    vec![(xs.start, lim), (xs.end, lim)],
                    10,
                    8,
                    red.stroke_width(2),
                ))?
                .label(format!("limit rho_s / phi_last = {}", short(lim)))
                .legend(chart::line_key(red.stroke_width(2)));
            }
            chart::legend(&mut c, SeriesLabelPosition::LowerRight)?;
        }
        Ok(())
    })
}
