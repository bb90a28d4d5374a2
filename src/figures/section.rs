//! `section`: the bed cut by the vertical plane `y = y0` (the paper's figures 4b, 5b, 6b).
//! Each sphere the plane cuts leaves a disc of radius `sqrt(r^2 - dy^2)` at its `(x, z)`;
//! everything else, the pore space, stays white. A spread bed's section also shows its
//! substrate (`z = 0` of the bed's frame) and the blade of its layers as horizontal lines.

use super::caption::short;
use super::chart::{self, Doc, LEFT_LABELS, MARGIN, PixelMap};
use super::style::{TICK_PX, WIDTH};
use super::{FigureError, Input, Options};
use crate::analysis::LayerRow;
use crate::packing::{Boundary, Packing};
use std::fmt::Write as _;

/// Fill of the solid.
const SOLID: &str = "#4d4d4d";
/// Colours of the blade and substrate lines.
const BLADE: &str = "#c0392b";
const SUBSTRATE: &str = "#1f5fa8";
/// Tallest plot, pixels (a narrow, tall bed).
const MAX_PLOT_H: u32 = 1400;

/// A sphere's trace in the plane: centre `(x, z)` and radius, micrometres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// The sphere's id (drop order).
    pub id: usize,
    /// Centre `x`, micrometres.
    pub x_um: f64,
    /// Centre `z`, micrometres.
    pub z_um: f64,
    /// Radius of the trace, `sqrt(r^2 - dy^2)`, micrometres.
    pub r_um: f64,
}

/// A horizontal line across a section: a spread bed's blade or substrate.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    /// What the line is, written beside it (`blade, layer 3`).
    pub label: String,
    /// Its height in the bed's frame, micrometres.
    pub z_um: f64,
}

/// What `section` draws.
#[derive(Clone, Debug)]
pub struct SectionLayout {
    /// The title.
    pub title: String,
    /// The line below the title: the job (`caption`).
    pub subtitle: String,
    /// The plane, micrometres.
    pub y_um: f64,
    /// The plot's extent: `x` over `[0, Lx]`, `z` over `[0, top]` (for a spread bed at
    /// least up to its highest blade).
    pub lx_um: f64,
    /// The top of the plot, micrometres.
    pub top_um: f64,
    /// A spread bed's substrate and blades, lowest first; empty for a poured bed.
    pub levels: Vec<Level>,
    /// Every disc, in drop order; in a periodic bed a disc that crosses `x = 0` or `x = Lx`
    /// appears twice, its image shifted by `Lx` (both clipped to the box when drawn).
    pub discs: Vec<Disc>,
}

/// The plane `y` of the section: the option, else the job's `profile_y` (default `Ly / 2`).
pub fn plane_y(input: &Input<'_>, opts: &Options) -> f64 {
    opts.section_y_um
        .or_else(|| input.job.and_then(|j| j.analysis.profile_y_um))
        .unwrap_or(input.packing.ly / 2.0)
}

/// The layout of `section`.
pub fn section_layout(input: &Input<'_>, opts: &Options, subtitle: &str) -> SectionLayout {
    let p = input.packing;
    let y0 = plane_y(input, opts);
    let discs = discs(p, y0);
    let cut = discs.iter().filter(|d| d.x_um >= 0.0 && d.x_um < p.lx).count();
    let levels = input.layers.map_or_else(Vec::new, |rows| {
        // Without the job, a run melted when a substrate rose (it never does without).
        let melted = input
            .job
            .and_then(|j| j.spread.as_ref())
            .map_or_else(|| rows.iter().any(|r| r.substrate_um != 0.0), |sp| sp.melt);
        levels(p, rows, melted)
    });
    let top = levels.iter().map(|l| l.z_um).fold(crate::export::bed_top_um(p), f64::max);
    SectionLayout {
        title: format!("Section y = {} um: {cut} spheres cut; pores white", short(y0)),
        subtitle: subtitle.to_string(),
        y_um: y0,
        lx_um: p.lx,
        top_um: top,
        levels,
        discs,
    }
}

/// The substrate and blade lines of a spread bed whose layers are `rows`, in the bed's frame
/// (`blade_um - substrate_um`): a `melted` bed holds its last layer alone, so its last
/// blade; a bed without melting every layer's.
pub fn levels(p: &Packing, rows: &[LayerRow], melted: bool) -> Vec<Level> {
    let substrate = if melted {
        format!("substrate (z = {} um in the machine)", short(p.substrate_um))
    } else {
        "floor".to_string()
    };
    let mut out = vec![Level { label: substrate, z_um: 0.0 }];
    let blades = if melted { &rows[rows.len().saturating_sub(1)..] } else { rows };
    out.extend(blades.iter().map(|r| Level {
        label: format!("blade, layer {}", r.layer),
        z_um: r.blade_um - r.substrate_um,
    }));
    out
}

/// The discs the plane `y = y0` cuts from the spheres of `p`.
pub fn discs(p: &Packing, y0: f64) -> Vec<Disc> {
    let mut out = Vec::new();
    for (id, s) in p.spheres.iter().enumerate() {
        let mut dy = s.center.y - y0;
        if p.boundary == Boundary::Periodic {
            // Minimum image: the plane also cuts the sphere's copies at y +- Ly.
            dy -= p.ly * (dy / p.ly).round();
        }
        let r2 = s.radius * s.radius - dy * dy;
        if r2 <= 0.0 {
            continue;
        }
        let r = r2.sqrt();
        let d = Disc { id, x_um: s.center.x, z_um: s.center.z, r_um: r };
        out.push(d);
        if p.boundary == Boundary::Periodic {
            if d.x_um - r < 0.0 {
                out.push(Disc { x_um: d.x_um + p.lx, ..d });
            }
            if d.x_um + r > p.lx {
                out.push(Disc { x_um: d.x_um - p.lx, ..d });
            }
        }
    }
    out
}

pub fn draw(l: &SectionLayout) -> Result<String, FigureError> {
    let max_w = WIDTH - 2 * MARGIN - LEFT_LABELS;
    let (pw, ph) = chart::equal_aspect(l.lx_um, l.top_um, max_w, MAX_PLOT_H);
    let height = chart::canvas_height(ph);
    let doc = Doc::new(WIDTH, height);
    doc.render(|root, doc| {
        let area = chart::titled(root, &l.title, &l.subtitle)?;
        let mut c = chart::fixed_plot(&area, (pw, ph))
            .build_cartesian_2d(0.0..l.lx_um, 0.0..l.top_um)?;
        chart::axes(&mut c.configure_mesh(), "x (um)", "z (um)")
            .disable_x_mesh()
            .disable_y_mesh()
            .draw()?;
        let map = PixelMap::of(&c, 0.0..l.lx_um, 0.0..l.top_um).equal();
        let (x, y, w, h) = map.rect();
        let s = map.scale_x();
        let o = &mut doc.over;
        let _ = write!(
            o,
            "<defs><clipPath id=\"plot\"><rect x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\"/></clipPath></defs>\n\
             <rect x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\" fill=\"none\" stroke=\"#000000\"/>\n\
             <g clip-path=\"url(#plot)\" fill=\"{SOLID}\">\n"
        );
        for d in &l.discs {
            let (cx, cy) = map.to_px(d.x_um, d.z_um);
            let _ = writeln!(o, "<circle cx=\"{cx:.2}\" cy=\"{cy:.2}\" r=\"{:.2}\"/>", d.r_um * s);
        }
        o.push_str("</g>\n");
        for lv in &l.levels {
            let (_, py) = map.to_px(0.0, lv.z_um);
            let colour = if lv.z_um == 0.0 { SUBSTRATE } else { BLADE };
            let _ = write!(
                o,
                "<line class=\"level\" x1=\"{x}\" y1=\"{py:.2}\" x2=\"{:.2}\" y2=\"{py:.2}\" \
                 stroke=\"{colour}\" stroke-width=\"2\" stroke-dasharray=\"10 6\"/>\n\
                 <text x=\"{:.2}\" y=\"{:.2}\" font-family=\"sans-serif\" font-size=\"{TICK_PX}\" \
                 fill=\"{colour}\" stroke=\"#ffffff\" stroke-width=\"4\" paint-order=\"stroke\" text-anchor=\"end\">{}</text>\n",
                x + w,
                x + w - 6.0,
                py - 5.0,
                lv.label
            );
        }
        Ok(())
    })
}
