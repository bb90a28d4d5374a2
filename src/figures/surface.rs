//! `surface`: the bed seen from straight above, coloured by the height of its surface (the
//! top of the highest sphere over each pixel), with the mean height `H` and the roughness
//! `s_H` of the column surface (docs/model.md 5) in the title. For a spread bed this is the
//! struck layer's surface, heights from its substrate (the bed's frame).

use super::caption::short;
use super::chart::{self, COLORBAR, Doc, LEFT_LABELS, MARGIN, PixelMap};
use super::impostor::{self, Camera, Viewport};
use super::style::{self, WIDTH};
use super::{FigureError, Input};
use crate::packing::{Boundary, Packing};

/// Tallest plot, pixels.
const MAX_PLOT_H: u32 = 1200;

/// What `surface` draws.
#[derive(Clone, Debug)]
pub struct SurfaceLayout {
    /// The title.
    pub title: String,
    /// The line below the title: the job (`caption`).
    pub subtitle: String,
    /// The bed along x, micrometres.
    pub lx_um: f64,
    /// The bed along y, micrometres.
    pub ly_um: f64,
    /// Whether the bed is periodic.
    pub periodic: bool,
    /// The colour scale: height from 0 to the top of the bed, micrometres.
    pub top_um: f64,
    /// Plot size in pixels (the raster's size).
    pub plot_px: (u32, u32),
}

/// The layout of `surface` for `input`, titled with `subtitle` below.
pub fn surface_layout(input: &Input<'_>, subtitle: &str) -> SurfaceLayout {
    let p = input.packing;
    let s = &input.analysis.surface;
    let max_w = WIDTH - 2 * MARGIN - LEFT_LABELS - COLORBAR;
    let what = match input.layers.and_then(<[_]>::last) {
        Some(r) => format!("Struck layer {} from above, height from its substrate", r.layer),
        None => "Surface height from above".to_string(),
    };
    SurfaceLayout {
        title: format!(
            "{what}: H = {} um, roughness s_H = {} um ({} x {} columns)",
            short(s.height_mean_um),
            short(s.roughness_um),
            s.columns_x,
            s.columns_y
        ),
        subtitle: subtitle.to_string(),
        lx_um: p.lx,
        ly_um: p.ly,
        periodic: p.boundary == Boundary::Periodic,
        top_um: crate::export::bed_top_um(p),
        plot_px: chart::equal_aspect(p.lx, p.ly, max_w, MAX_PLOT_H),
    }
}

/// The height map: RGB pixels of `plot_px`.
pub fn raster(l: &SurfaceLayout, p: &Packing) -> Vec<u8> {
    let (w, h) = l.plot_px;
    let vp =
        Viewport { scale: f64::from(w) / l.lx_um, sx0: 0.0, sy1: l.ly_um, width: w, height: h };
    // In a periodic bed the spheres that cross an edge show on the other side too.
    let (lx, ly, periodic) = (l.lx_um, l.ly_um, l.periodic);
    let shifts: &[f64] = if periodic { &[0.0, 1.0, -1.0] } else { &[0.0] };
    let spheres = p.spheres.iter().enumerate().flat_map(move |(i, s)| {
        let (c, r) = (s.center, s.radius);
        shifts.iter().flat_map(move |&kx| {
            shifts.iter().filter_map(move |&ky| {
                let (x, y) = (c.x + kx * lx, c.y + ky * ly);
                let inside = x + r >= 0.0 && x - r <= lx && y + r >= 0.0 && y - r <= ly;
                inside.then_some((i as u32, [x, y, c.z], r))
            })
        })
    });
    let ss = impostor::supersampling(p.spheres.iter().map(|s| s.radius), vp.scale);
    let frame = impostor::render(spheres, &Camera::top(), &vp, ss);
    let top = l.top_um;
    frame.to_rgb(0.55, |_, z| style::viridis(f64::from(z) / top))
}

pub fn draw(l: &SurfaceLayout, p: &Packing) -> Result<String, FigureError> {
    let (pw, ph) = l.plot_px;
    let png = impostor::encode_png(&raster(l, p), pw, ph, 3, png::Compression::Fast)?;
    let height = chart::canvas_height(ph);
    Doc::new(WIDTH, height).render(|root, doc| {
        let area = chart::titled(root, &l.title, &l.subtitle)?;
        let (plot_area, bar) = area.split_horizontally(WIDTH - COLORBAR - MARGIN);
        let mut c = chart::fixed_plot(&plot_area, (pw, ph))
            .build_cartesian_2d(0.0..l.lx_um, 0.0..l.ly_um)?;
        chart::axes(&mut c.configure_mesh(), "x (um)", "y (um)")
            .disable_x_mesh()
            .disable_y_mesh()
            .draw()?;
        // The raster goes under the axes, exactly over the plotting area the chart chose.
        doc.under = chart::image_element(&png, PixelMap::of(&c, 0.0..l.lx_um, 0.0..l.ly_um).rect());
        chart::colorbar(&bar, 0.0, l.top_um, "surface height (um)", style::viridis)
    })
}
