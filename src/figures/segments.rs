//! `segments`: the paper's cube-segment grid as a heat map, one panel per layer of cubes
//! (bottom layer first), every panel on one colour scale.

use super::FigureError;
use super::caption::short;
use super::chart::{self, COLORBAR, Doc, MARGIN};
use super::style::{self, HEIGHT, WIDTH};
use crate::analysis::Analysis;
use plotters::prelude::*;

/// What `segments` draws.
#[derive(Clone, Debug)]
pub struct SegmentsLayout {
    /// The title.
    pub title: String,
    /// The line below the title: the job (`caption`).
    pub subtitle: String,
    /// Cube edge, micrometres.
    pub edge_um: f64,
    /// Cubes along x.
    pub nx: usize,
    /// Cubes along y.
    pub ny: usize,
    /// Cubes along z: one panel each.
    pub nz: usize,
    /// Porosity of cube `(ix, iy, iz)` at `ix + nx (iy + ny iz)`.
    pub porosity: Vec<f64>,
    /// The colour scale: the smallest and largest cube porosity.
    pub range: (f64, f64),
    /// Panels per row and rows.
    pub grid: (usize, usize),
}

/// The layout of `segments` for the analysis `a`, titled with `subtitle` below.
pub fn segments_layout(a: &Analysis, subtitle: &str) -> SegmentsLayout {
    let s = &a.segments;
    let (lo, hi) = s
        .porosity
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
    let range = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    let cols = (1..=s.nz.max(1)).find(|c| c * c >= s.nz).unwrap_or(1).min(4);
    let rows = s.nz.div_ceil(cols).max(1);
    let title = match s.mean_porosity {
        Some(m) => format!(
            "Segment porosity: {} x {} x {} cubes of {} um, mean {m:.3}",
            s.nx,
            s.ny,
            s.nz,
            short(s.edge_um)
        ),
        None => "Segment porosity: no whole cube fits below H".to_string(),
    };
    SegmentsLayout {
        title,
        subtitle: subtitle.to_string(),
        edge_um: s.edge_um,
        nx: s.nx,
        ny: s.ny,
        nz: s.nz,
        porosity: s.porosity.clone(),
        range,
        grid: (cols, rows),
    }
}

pub fn draw(l: &SegmentsLayout) -> Result<String, FigureError> {
    Doc::new(WIDTH, HEIGHT).render(|root, _| {
        let area = chart::titled(root, &l.title, &l.subtitle)?;
        let (panels, bar) = area.split_horizontally(WIDTH - COLORBAR - MARGIN);
        let (lo, hi) = l.range;
        let t = |v: f64| if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
        if l.nz == 0 {
            panels.draw(&Text::new(
                "no whole cube of the grid fits below the mean surface height",
                (60, 200),
                chart::label_font(),
            ))?;
            return Ok(());
        }
        let (cols, rows) = l.grid;
        let cells = panels.margin(0, MARGIN, MARGIN, 0).split_evenly((rows, cols));
        let (xs, ys) = (l.nx as f64 * l.edge_um, l.ny as f64 * l.edge_um);
        for (iz, cell) in cells.iter().enumerate().take(l.nz) {
            let z0 = iz as f64 * l.edge_um;
            let mut c = ChartBuilder::on(cell)
                .margin(8)
                .caption(
                    format!("layer {iz}: z {} to {} um", short(z0), short(z0 + l.edge_um)),
                    chart::tick_font(),
                )
                .x_label_area_size(44)
                .y_label_area_size(64)
                .build_cartesian_2d(0.0..xs, 0.0..ys)?;
            c.configure_mesh()
                .disable_x_mesh()
                .disable_y_mesh()
                .x_labels(4)
                .y_labels(4)
                .label_style(chart::tick_font())
                .x_label_formatter(&|v| short(*v))
                .y_label_formatter(&|v| short(*v))
                .x_desc(if iz + cols >= l.nz { "x (um)" } else { "" })
                .y_desc(if iz % cols == 0 { "y (um)" } else { "" })
                .axis_desc_style(chart::tick_font())
                .draw()?;
            c.draw_series((0..l.ny).flat_map(|iy| (0..l.nx).map(move |ix| (ix, iy))).map(
                |(ix, iy)| {
                    let v = l.porosity[ix + l.nx * (iy + l.ny * iz)];
                    let (x, y) = (ix as f64 * l.edge_um, iy as f64 * l.edge_um);
                    Rectangle::new(
                        [(x, y), (x + l.edge_um, y + l.edge_um)],
                        style::rgb(style::viridis(t(v))).filled(),
                    )
                },
            ))?;
        }
        chart::colorbar(&bar, lo, hi, "cube porosity", style::viridis)
    })
}
