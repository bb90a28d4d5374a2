//! `view`: the bed from an oblique angle (the paper's figures 4a, 5a, 6a), shaded spheres
//! with exact hiding, coloured by diameter, rest kind or height, with the box's three near
//! edges as axes in micrometres.

use super::caption::short;
use super::chart::{self, COLORBAR, Doc, MARGIN, TITLE_BLOCK};
use super::impostor::{self, Camera, Viewport};
use super::style::{self, HEIGHT, REST_COLORS, WIDTH};
use super::{FigureError, Options, ViewColor};
use crate::packing::{Packing, RestKind};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Room around the bed's image for tick labels, pixels.
const PAD: f64 = 80.0;
/// Length of a tick mark, and the distance of its label, pixels.
const TICK: f64 = 8.0;
const TICK_LABEL: f64 = 26.0;

/// A tick of an axis: its position, the unit direction it points (outward), its label.
pub type Tick = ((f64, f64), (f64, f64), String);

/// One edge of the box drawn as an axis, in canvas pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis3 {
    pub title: String,
    pub from: (f64, f64),
    pub to: (f64, f64),
    /// Tick marks: position, unit outward direction, label.
    pub ticks: Vec<Tick>,
}

/// What `view` draws.
#[derive(Clone, Debug)]
pub struct ViewLayout {
    /// The title.
    pub title: String,
    /// The line below the title: the job (`caption`).
    pub subtitle: String,
    /// The camera: azimuth, elevation and projection.
    pub camera: Camera,
    /// The raster's mapping and size (output pixels).
    pub viewport: Viewport,
    /// Where the raster sits on the canvas: x, y, width, height.
    pub image_rect: (f64, f64, f64, f64),
    /// What colours the spheres.
    pub color: ViewColor,
    /// The colour scale's range (diameter or height, micrometres).
    pub color_range: (f64, f64),
    /// The box's edges drawn as axes.
    pub axes: Vec<Axis3>,
}

/// The layout of `view` for `packing` with `opts`.
pub fn view_layout(packing: &Packing, opts: &Options, subtitle: &str) -> ViewLayout {
    let camera = Camera::oblique(opts.azimuth_deg, opts.elevation_deg);
    let top = crate::export::bed_top_um(packing);
    let (lx, ly) = (packing.lx, packing.ly);
    let pad = packing.d_max();
    let (mut sx0, mut sx1, mut sy0, mut sy1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for x in [-pad, lx + pad] {
        for y in [-pad, ly + pad] {
            for z in [0.0, top + pad] {
                let (sx, sy, _) = camera.project([x, y, z]);
                (sx0, sx1, sy0, sy1) = (sx0.min(sx), sx1.max(sx), sy0.min(sy), sy1.max(sy));
            }
        }
    }
    let avail_w = f64::from(WIDTH - COLORBAR - 2 * MARGIN) - 2.0 * PAD;
    let avail_h = f64::from(HEIGHT - TITLE_BLOCK - MARGIN) - 2.0 * PAD;
    let scale = (avail_w / (sx1 - sx0).max(1e-9)).min(avail_h / (sy1 - sy0).max(1e-9));
    let (w, h) = (((sx1 - sx0) * scale).ceil().max(1.0), ((sy1 - sy0) * scale).ceil().max(1.0));
    let x = f64::from(MARGIN) + PAD + ((avail_w - w) / 2.0).round();
    let y = f64::from(TITLE_BLOCK) + PAD + ((avail_h - h) / 2.0).round();
    let viewport = Viewport { scale, sx0, sy1, width: w as u32, height: h as u32 };
    let to_canvas = |p: [f64; 3]| {
        let (sx, sy, _) = camera.project(p);
        (x + (sx - sx0) * scale, y + (sy1 - sy) * scale)
    };
    // The floor corner nearest the viewer carries the three axes.
    let t = camera.toward();
    let xc = if t[0] > 0.0 { lx } else { 0.0 };
    let yc = if t[1] > 0.0 { ly } else { 0.0 };
    let out_x = if xc > 0.0 { 1.0 } else { -1.0 };
    // The z axis stands at the floor corner furthest left on screen, its ticks pointing left.
    let (zx, zy) = [(0.0, 0.0), (lx, 0.0), (0.0, ly), (lx, ly)]
        .into_iter()
        .min_by(|a, b| to_canvas([a.0, a.1, 0.0]).0.total_cmp(&to_canvas([b.0, b.1, 0.0]).0))
        .unwrap_or((0.0, 0.0));
    let out_y = if yc > 0.0 { 1.0 } else { -1.0 };
    // `outward`: the direction ticks point, in the bed's coordinates, or `None` for screen left.
    let axis = |title: &str, a: [f64; 3], b: [f64; 3], outward: Option<[f64; 3]>, len: f64| {
        let (pa, pb) = (to_canvas(a), to_canvas(b));
        let dir = match outward {
            None => (-1.0, 0.0),
            Some(o) => {
                let (o0, o1) = (to_canvas([0.0; 3]), to_canvas(o));
                let (ox, oy) = (o1.0 - o0.0, o1.1 - o0.1);
                let on = (ox * ox + oy * oy).sqrt();
                if on > 1e-9 { (ox / on, oy / on) } else { (0.0, 1.0) }
            }
        };
        let step = style::nice_step(len, 5.0);
        let mut ticks = Vec::new();
        let mut k = 0.0;
        while k * step <= len * (1.0 + 1e-12) {
            let f = k * step / len;
            let p = (pa.0 + f * (pb.0 - pa.0), pa.1 + f * (pb.1 - pa.1));
            ticks.push((p, dir, short(k * step)));
            k += 1.0;
        }
        Axis3 { title: title.to_string(), from: pa, to: pb, ticks }
    };
    let mut axes = Vec::new();
    let length = |a: (f64, f64), b: (f64, f64)| ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
    for ax in [
        axis("x (um)", [0.0, yc, 0.0], [lx, yc, 0.0], Some([0.0, out_y, 0.0]), lx),
        axis("y (um)", [xc, 0.0, 0.0], [xc, ly, 0.0], Some([out_x, 0.0, 0.0]), ly),
        axis("z (um)", [zx, zy, 0.0], [zx, zy, top], None, top),
    ] {
        // Seen end on (the z axis from straight above): nothing to draw.
        if length(ax.from, ax.to) >= 1.0 {
            axes.push(ax);
        }
    }
    let d_min = packing.spheres.iter().map(|s| 2.0 * s.radius).fold(f64::INFINITY, f64::min);
    let color_range = match opts.color {
        ViewColor::Diameter if d_min.is_finite() => (d_min, packing.d_max()),
        ViewColor::Diameter => (0.0, 1.0),
        ViewColor::Height => (0.0, top),
        ViewColor::Rest => (0.0, 4.0),
    };
    let title = format!(
        "Bed, coloured by {}; azimuth {} deg, elevation {} deg",
        opts.color.name(),
        short(opts.azimuth_deg),
        short(opts.elevation_deg)
    );
    ViewLayout {
        title,
        subtitle: subtitle.to_string(),
        camera,
        viewport,
        image_rect: (x, y, w, h),
        color: opts.color,
        color_range,
        axes,
    }
}

/// The colour of sphere `id` under the layout's colouring.
fn sphere_color(l: &ViewLayout, p: &Packing, id: u32) -> [u8; 3] {
    let s = &p.spheres[id as usize];
    let (lo, hi) = l.color_range;
    let t = |v: f64| if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
    match l.color {
        ViewColor::Diameter => style::viridis(t(2.0 * s.radius)),
        ViewColor::Height => style::viridis(t(s.center.z)),
        ViewColor::Rest => REST_COLORS[s.rest as usize],
    }
}

/// The raster of the view: RGB pixels of `layout.viewport`'s size.
pub fn raster(l: &ViewLayout, p: &Packing) -> Vec<u8> {
    let spheres = p
        .spheres
        .iter()
        .enumerate()
        .map(|(i, s)| (i as u32, [s.center.x, s.center.y, s.center.z], s.radius));
    let ss = impostor::supersampling(p.spheres.iter().map(|s| s.radius), l.viewport.scale);
    let frame = impostor::render(spheres, &l.camera, &l.viewport, ss);
    frame.to_rgb(0.35, |id, _| sphere_color(l, p, id))
}

pub fn draw(l: &ViewLayout, p: &Packing) -> Result<String, FigureError> {
    let png = impostor::encode_png(
        &raster(l, p),
        l.viewport.width,
        l.viewport.height,
        3,
        png::Compression::Fast,
    )?;
    let mut doc = Doc::new(WIDTH, HEIGHT);
    doc.under = chart::image_element(&png, l.image_rect);
    doc.render(|root, _| {
        chart::titled(root, &l.title, &l.subtitle)?;
        let grey = RGBColor(60, 60, 60);
        let px = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
        for ax in &l.axes {
            root.draw(&PathElement::new(vec![px(ax.from), px(ax.to)], grey.stroke_width(2)))?;
            for (p, d, label) in &ax.ticks {
                let end = (p.0 + TICK * d.0, p.1 + TICK * d.1);
                root.draw(&PathElement::new(vec![px(*p), px(end)], grey.stroke_width(2)))?;
                let at = (p.0 + TICK_LABEL * d.0, p.1 + TICK_LABEL * d.1);
                root.draw(&Text::new(
                    label.clone(),
                    px(at),
                    chart::tick_font().pos(Pos::new(HPos::Center, VPos::Center)),
                ))?;
            }
            // The axis title beyond the middle tick labels.
            let mid = ((ax.from.0 + ax.to.0) / 2.0, (ax.from.1 + ax.to.1) / 2.0);
            let d = ax.ticks.first().map_or((0.0, 1.0), |t| t.1);
            // Sideways, the tick labels' width is in the way too.
            let off = 2.4 * TICK_LABEL + if d.1.abs() < 0.3 { 28.0 } else { 0.0 };
            let at = (mid.0 + off * d.0, mid.1 + off * d.1);
            root.draw(&Text::new(
                ax.title.clone(),
                px(at),
                chart::label_font().pos(Pos::new(HPos::Center, VPos::Center)),
            ))?;
        }
        let bar = root.clone().shrink(
            (WIDTH - COLORBAR - MARGIN, TITLE_BLOCK),
            (COLORBAR, HEIGHT - TITLE_BLOCK - MARGIN),
        );
        match l.color {
            ViewColor::Rest => {
                let entries: Vec<_> = RestKind::ALL
                    .iter()
                    .map(|k| (REST_COLORS[*k as usize], format!("rest: {}", k.as_str())))
                    .collect();
                chart::swatches(&bar, 10, 40, &entries)?;
            }
            ViewColor::Diameter => chart::colorbar(
                &bar,
                l.color_range.0,
                l.color_range.1,
                "diameter (um)",
                style::viridis,
            )?,
            ViewColor::Height => chart::colorbar(
                &bar,
                l.color_range.0,
                l.color_range.1,
                "height of the centre (um)",
                style::viridis,
            )?,
        }
        Ok(())
    })
}
