//! `study`: a study's measures against its parameter (`crate::study`, `docs/studies.md`).
//! One panel a measure: the seed mean at each point with an error bar of plus or minus one
//! sample standard deviation; with two axes, one line a value of the second. A log-scale
//! axis is drawn in `ln x` (evenly spaced as the points were), its ticks labelled in `x`.
//! A fit's panel of its measure adds the target (dashed, horizontal) and the value found
//! (dashed, vertical), or says that the target lies outside the range.

use super::caption::short;
use super::chart::{self, Doc, MARGIN};
use super::style::{self, HEIGHT, REST_COLORS, WIDTH};
use super::{FigureError, Image, svg_to_png};
use crate::math::Brief;
use crate::study::{FitOutcome, Scale, Study, StudyKind, Table};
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
    /// The x axis's scale (a log axis is drawn in `ln x`, ticks labelled in `x`).
    pub scale: Scale,
    /// One panel per measure, in the table's order.
    pub panels: Vec<StudyPanel>,
}

/// The layout of a finished study's figure.
pub fn study_layout(study: &Study, table: &Table, fit: Option<&FitOutcome>) -> StudyLayout {
    let second = table.fields.get(1);
    let mut keys: Vec<f64> = Vec::new();
    if second.is_some() {
        for r in &table.rows {
            if !keys.contains(&r.values[1]) {
                keys.push(r.values[1]);
            }
        }
    } else {
        keys.push(f64::NAN);
    }
    let panels = table
        .measures
        .iter()
        .enumerate()
        .map(|(m, name)| {
            let series = keys
                .iter()
                .map(|&k| StudySeries {
                    label: second.map_or(name.clone(), |f| format!("{f} = {}", Brief(k))),
                    points: table
                        .rows
                        .iter()
                        .filter(|r| second.is_none() || r.values[1] == k)
                        .filter_map(|r| Some((r.values[0], r.means[m]?, r.stds[m].unwrap_or(0.0))))
                        .collect(),
                })
                .collect();
            let on_fit = fit.filter(|f| f.measure == name);
            StudyPanel {
                measure: name.clone(),
                series,
                target: on_fit.map(|f| f.target),
                value: on_fit.and_then(|f| f.value),
            }
        })
        .collect();
    let seeds = study.seeds;
    let title = match (&study.kind, fit) {
        (StudyKind::Fit(_), Some(f)) => match (f.value, f.achieved_mean) {
            (Some(v), Some(m)) => format!(
                "Fit: {} = {} gives {} = {} (target {}{})",
                f.field,
                short(v),
                f.measure,
                short(m),
                short(f.target),
                if f.reached { "" } else { ", not reached" }
            ),
            _ => format!(
                "Fit of {}: target {} = {} outside the range{}",
                f.field,
                f.measure,
                short(f.target),
                f.span.map_or(String::new(), |[l, h]| format!(
                    " (means {} to {})",
                    short(l),
                    short(h)
                ))
            ),
        },
        _ => format!("Study: {} points over {}", table.rows.len(), table.fields.join(" x ")),
    };
    StudyLayout {
        title,
        subtitle: format!(
            "{seeds} seed{} a point (base seed {}), mean +- sample std",
            if seeds == 1 { "" } else { "s" },
            study.base_seed
        ),
        x_desc: table.fields.first().cloned().unwrap_or_default(),
        scale: study.scale(),
        panels,
    }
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
        let u = |x: f64| l.scale.to_u(x);
        let x_desc = match l.scale {
            Scale::Linear => l.x_desc.clone(),
            Scale::Log => format!("{} (log scale)", l.x_desc),
        };
        let scale = l.scale;
        let tick = move |v: &f64| short(scale.from_u(*v));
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
