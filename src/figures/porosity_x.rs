//! `porosity-x`: the paper's figure 7. The porosity of each segment cube along x in the row
//! at `y = profile_y` (averaged over the row's layers), with the exact x profile (every
//! sphere's volume cut exactly by each x bin over `0..Ly` by `0..H`) and the mean over all
//! cubes.

use super::FigureError;
use super::caption::short;
use super::chart::{self, Doc, MARGIN};
use super::style::{self, HEIGHT, REST_COLORS, WIDTH};
use crate::analysis::{Analysis, XBin};
use plotters::prelude::*;

/// What `porosity-x` draws.
#[derive(Clone, Debug)]
pub struct PorosityXLayout {
    /// The title.
    pub title: String,
    /// The line below the title: the job (`caption`).
    pub subtitle: String,
    /// The x axis: `[0, Lx]`, micrometres.
    pub lx_um: f64,
    /// The row's cubes: `x_lo..x_hi` and porosity.
    pub segments: Vec<XBin>,
    /// The exact profile.
    pub exact: Vec<XBin>,
    /// Mean porosity of all cubes.
    pub mean: Option<f64>,
    /// The porosity axis, `[lo, hi]`: `[0, 1]`, widened to hold every value.
    pub range: (f64, f64),
}

/// The layout of `porosity-x` for the analysis `a`, titled with `subtitle` below.
pub fn porosity_x_layout(a: &Analysis, subtitle: &str) -> PorosityXLayout {
    let seg = &a.segments;
    let values = seg.profile_x.iter().chain(&a.profile_x).map(|b| b.porosity);
    let (lo, hi) = values.fold((0.0f64, 1.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let row = match seg.profile_iy {
        Some(iy) => format!(
            "row iy = {iy} at y = {} um, cubes of {} um",
            short(seg.profile_y_um),
            short(seg.edge_um)
        ),
        None => "no whole cube fits below H".to_string(),
    };
    PorosityXLayout {
        title: format!("Porosity along x: segments of the {row}"),
        subtitle: subtitle.to_string(),
        lx_um: a.box_um.x,
        segments: seg.profile_x.clone(),
        exact: a.profile_x.clone(),
        mean: seg.mean_porosity,
        range: (lo, hi),
    }
}

pub fn draw(l: &PorosityXLayout) -> Result<String, FigureError> {
    Doc::new(WIDTH, HEIGHT).render(|root, _| {
        let area = chart::titled(root, &l.title, &l.subtitle)?;
        let mut c = ChartBuilder::on(&area)
            .margin(MARGIN)
            .x_label_area_size(chart::BOTTOM_LABELS)
            .y_label_area_size(chart::LEFT_LABELS)
            .build_cartesian_2d(0.0..l.lx_um.max(1e-9), l.range.0..l.range.1)?;
        chart::axes(&mut c.configure_mesh(), "x (um)", "porosity")
            .light_line_style(chart::GRID)
            .draw()?;
        let exact = style::rgb(REST_COLORS[0]);
        let pts: Vec<(f64, f64)> =
            l.exact.iter().map(|b| ((b.x_lo_um + b.x_hi_um) / 2.0, b.porosity)).collect();
        c.draw_series(LineSeries::new(pts, exact.stroke_width(2)))?
            .label("exact profile (x bins over 0..Ly, 0..H)")
            .legend(chart::line_key(exact.stroke_width(2)));
        let seg = style::rgb(REST_COLORS[4]);
        let mut steps = Vec::new();
        for b in &l.segments {
            steps.push((b.x_lo_um, b.porosity));
            steps.push((b.x_hi_um, b.porosity));
        }
        c.draw_series(LineSeries::new(steps, seg.stroke_width(3)))?
            .label("segment cubes of the row")
            .legend(chart::line_key(seg.stroke_width(3)));
        c.draw_series(
            l.segments
                .iter()
                .map(|b| Circle::new(((b.x_lo_um + b.x_hi_um) / 2.0, b.porosity), 5, seg.filled())),
        )?;
        if let Some(m) = l.mean {
            c.draw_series(DashedLineSeries::new(
                vec![(0.0, m), (l.lx_um, m)],
                12,
                8,
                BLACK.stroke_width(2),
            ))?
            .label(format!("mean of all cubes {m:.3}"))
            .legend(chart::line_key(BLACK.stroke_width(2)));
        }
        chart::legend(&mut c, SeriesLabelPosition::UpperRight)
    })
}
