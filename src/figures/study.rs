//! `study`: a study's measures against its parameter (`docs/studies.md`; the layout is built
//! from a study's table by `study::figure_layout`, a floor above).
//! One panel a measure: the seed mean at each point with an error bar of plus or minus one
//! sample standard deviation; with two axes, one line a value of the second. A log-scale
//! axis is drawn in `ln x` (evenly spaced as the points were), its ticks labelled in `x`.
//! A fit's panel of its measure adds the target (dashed, horizontal) and the value found
//! (dashed, vertical), or says that the target lies outside the range.

use super::caption::short;
use super::chart::{self, Doc, MARGIN};
use super::style::{self, HEIGHT, REST_COLORS, WIDTH};
use super::{FigureError, Image, svg_to_png};
use crate::math::portable;
use plotters::prelude::*;

/// One line of a panel: `(x, mean, std)` at each point with a mean, in table order.
#[derive(Clone, Debug, PartialEq)]
pub struct StudySeries {
    /// The legend: the second axis's pointer and value, or the measure's name for one axis.
    pub label: String,
    /// `(x, mean, std)` per point: the parameter, the seeds' mean and sample standard deviation.
    pub points: Vec<(f64, f64, f64)>,
}

/// One measure's panel.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyPanel {
    /// The measure's name (a `summary.json` key), the panel's y axis.
    pub measure: String,
    /// One line per value of the second axis (one line for a one-axis study or a fit).
    pub series: Vec<StudySeries>,
    /// A fit's target, on its measure's panel.
    pub target: Option<f64>,
    /// The value a fit found, on its measure's panel.
    pub value: Option<f64>,
}

/// What `study` draws.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyLayout {
    /// The figure's title.
    pub title: String,
    /// The line under it: the study's kind, points and seeds.
    pub subtitle: String,
    /// The parameter: the first varied field's pointer.
    pub x_desc: String,
    /// The x axis is logarithmic: drawn in `ln x`, its ticks labelled in `x`.
    pub log_x: bool,
    /// One panel per measure, in the table's order.
    pub panels: Vec<StudyPanel>,
}

/// `[lo, hi]` of `vals` widened so a flat or single value still spans a range.
fn span(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.06 * (hi - lo) } else { 0.5 * lo.abs().max(1e-9) };
    (lo - pad, hi + pad)
}

/// Draws the layout as SVG.
pub fn draw_study(l: &StudyLayout) -> Result<String, FigureError> {
    Doc::new(WIDTH, HEIGHT).render(|root, _| {
        let area = chart::titled(root, &l.title, &l.subtitle)?;
        let n = l.panels.len().max(1);
        let cols = n.min(3);
        let rows = n.div_ceil(cols);
        let cells = area.split_evenly((rows, cols));
        let log_x = l.log_x;
        let u = move |x: f64| if log_x { portable::ln(x) } else { x };
        let x_desc = if log_x { format!("{} (log scale)", l.x_desc) } else { l.x_desc.clone() };
        let tick = move |v: &f64| short(if log_x { portable::exp(*v) } else { *v });
        // One x range for every panel: each point's value, and a fit's.
        let (x0, x1) = span(
            l.panels
                .iter()
                .flat_map(|p| p.series.iter().flat_map(|s| s.points.iter().map(|q| u(q.0))))
                .chain(l.panels.iter().filter_map(|p| p.value.map(u))),
        );
        for (i, (p, cell)) in l.panels.iter().zip(&cells).enumerate() {
            let pts = || p.series.iter().flat_map(|s| s.points.iter());
            let (y0, y1) = span(pts().flat_map(|q| [q.1 - q.2, q.1 + q.2]).chain(p.target));
            let mut c = ChartBuilder::on(cell)
                .margin(MARGIN / 2)
                .caption(&p.measure, chart::label_font())
                .x_label_area_size(chart::BOTTOM_LABELS - 10)
                .y_label_area_size(chart::LEFT_LABELS)
                .build_cartesian_2d(x0..x1, y0..y1)?;
            chart::axes(&mut c.configure_mesh(), &x_desc, "")
                .x_label_formatter(&tick)
                .x_labels(5)
                .y_labels(6)
                .light_line_style(chart::GRID)
                .draw()?;
            let cap = 0.01 * (x1 - x0);
            for (k, s) in p.series.iter().enumerate() {
                let col = style::rgb(REST_COLORS[k % REST_COLORS.len()]);
                let line: Vec<(f64, f64)> = s.points.iter().map(|q| (u(q.0), q.1)).collect();
                c.draw_series(LineSeries::new(line.iter().copied(), col.stroke_width(2)))?
                    .label(&s.label)
                    .legend(chart::line_key(col.stroke_width(2)));
                c.draw_series(line.iter().map(|&q| Circle::new(q, 5, col.filled())))?;
                for q in &s.points {
                    let (x, lo, hi) = (u(q.0), q.1 - q.2, q.1 + q.2);
                    c.draw_series(
                        [
                            vec![(x, lo), (x, hi)],
                            vec![(x - cap, lo), (x + cap, lo)],
                            vec![(x - cap, hi), (x + cap, hi)],
                        ]
                        .into_iter()
                        .map(|v| PathElement::new(v, col.stroke_width(1))),
                    )?;
                }
            }
            let red = style::rgb(REST_COLORS[4]);
            if let Some(t) = p.target {
                c.draw_series(DashedLineSeries::new(
                    vec![(x0, t), (x1, t)],
                    10,
                    8,
                    red.stroke_width(2),
                ))?
                .label(format!("target {}", short(t)))
                .legend(chart::line_key(red.stroke_width(2)));
            }
            if let Some(v) = p.value {
                c.draw_series(DashedLineSeries::new(
                    vec![(u(v), y0), (u(v), y1)],
                    10,
                    8,
                    red.stroke_width(1),
                ))?;
            }
            // The lines' legend on the first panel only (every panel has the same lines).
            if (i == 0 && p.series.len() > 1) || p.target.is_some() {
                chart::legend(&mut c, SeriesLabelPosition::UpperRight)?;
            }
        }
        Ok(())
    })
}

/// Draws the layout as SVG and PNG.
pub fn render_study(l: &StudyLayout) -> Result<Image, FigureError> {
    let svg = draw_study(l)?;
    let png = svg_to_png(&svg)?;
    Ok(Image { svg, png })
}
