//! `porosity-z`: the porosity profile along z (exact sphere-slab volumes per bin), with the
//! bulk slab shaded, the mean surface height `H` and `H +- s_H` marked, and the bulk porosity.

use super::FigureError;
use super::caption::short;
use super::chart::{self, Doc, MARGIN};
use super::style::{self, HEIGHT, REST_COLORS, WIDTH};
use crate::analysis::{Analysis, ZBin};
use plotters::prelude::*;

/// What `porosity-z` draws.
#[derive(Clone, Debug)]
pub struct PorosityZLayout {
    /// The title.
    pub title: String,
    /// The line below the title: the job (`caption`).
    pub subtitle: String,
    /// The profile's bins.
    pub bins: Vec<ZBin>,
    /// `H` and `s_H`, micrometres.
    pub height_um: f64,
    /// `s_H`, micrometres.
    pub roughness_um: f64,
    /// The bulk slab, micrometres; `None` when it is empty.
    pub bulk_slab_um: Option<[f64; 2]>,
    /// The bulk porosity; `None` when the slab is empty.
    pub porosity_bulk: Option<f64>,
    /// The z axis: `[0, top of the profile]` (at least `H + 2 s_H`).
    pub z_max_um: f64,
}

/// The layout of `porosity-z` for the analysis `a`, titled with `subtitle` below.
pub fn porosity_z_layout(a: &Analysis, subtitle: &str) -> PorosityZLayout {
    let top = a.profile_z.last().map_or(0.0, |b| b.z_hi_um);
    let h = a.surface.height_mean_um;
    let s = a.surface.roughness_um;
    PorosityZLayout {
        title: format!("Porosity along z: H = {} um, s_H = {} um", short(h), short(s)),
        subtitle: subtitle.to_string(),
        bins: a.profile_z.clone(),
        height_um: h,
        roughness_um: s,
        bulk_slab_um: a.bulk_slab_um,
        porosity_bulk: a.porosity_bulk,
        z_max_um: top.max(h + 2.0 * s).max(1e-9),
    }
}

pub fn draw(l: &PorosityZLayout) -> Result<String, FigureError> {
    Doc::new(WIDTH, HEIGHT).render(|root, _| {
        let area = chart::titled(root, &l.title, &l.subtitle)?;
        let mut c = ChartBuilder::on(&area)
            .margin(MARGIN)
            .x_label_area_size(chart::BOTTOM_LABELS)
            .y_label_area_size(chart::LEFT_LABELS)
            .build_cartesian_2d(0.0..1.0, 0.0..l.z_max_um)?;
        chart::axes(&mut c.configure_mesh(), "porosity", "z (um)")
            .light_line_style(chart::GRID)
            .draw()?;
        if let Some([lo, hi]) = l.bulk_slab_um {
            let band = RGBColor(200, 225, 245);
            c.draw_series(std::iter::once(Rectangle::new([(0.0, lo), (1.0, hi)], band.filled())))?
                .label(format!("bulk slab {} to {} um", short(lo), short(hi)))
                .legend(chart::box_key(band.filled()));
        }
        let line = style::rgb(REST_COLORS[0]);
        let pts: Vec<(f64, f64)> =
            l.bins.iter().map(|b| (b.porosity, (b.z_lo_um + b.z_hi_um) / 2.0)).collect();
        c.draw_series(LineSeries::new(pts, line.stroke_width(2)))?
            .label("porosity of z bins")
            .legend(chart::line_key(line.stroke_width(2)));
        let red = style::rgb(REST_COLORS[4]);
        let h = l.height_um;
        c.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, h), (1.0, h)],
            red.stroke_width(3),
        )))?
        .label(format!("mean surface height H = {} um", short(h)))
        .legend(chart::line_key(red.stroke_width(3)));
        let s_h = l.roughness_um;
        for (k, z) in [h - s_h, h + s_h].into_iter().enumerate() {
            let anno = c.draw_series(DashedLineSeries::new(
                vec![(0.0, z), (1.0, z)],
                10,
                8,
                red.stroke_width(2),
            ))?;
            if k == 0 {
                anno.label(format!("H +- s_H (s_H = {} um)", short(s_h))).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 10, y)], red.stroke_width(2))
                });
            }
        }
        if let (Some(p), Some([lo, hi])) = (l.porosity_bulk, l.bulk_slab_um) {
            c.draw_series(DashedLineSeries::new(
                vec![(p, lo), (p, hi)],
                10,
                8,
                BLACK.stroke_width(2),
            ))?
            .label(format!("bulk porosity {p:.3}"))
            .legend(chart::line_key(BLACK.stroke_width(2)));
        }
        chart::legend(&mut c, SeriesLabelPosition::LowerLeft)
    })
}
