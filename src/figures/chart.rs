//! The frame every figure is drawn in: a plotters SVG canvas with the two-line title, helpers
//! for colour bars and legends, the mapping from data coordinates to pixels, and the few
//! elements plotters cannot draw (a raster image under the axes, discs with exact
//! sub-pixel radii clipped to the plot) inserted into its SVG.

use super::FigureError;
use super::style::{self, HEIGHT, LABEL_PX, SUBTITLE_PX, TICK_PX, TITLE_PX};
use plotters::chart::MeshStyle;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::fmt::Write as _;
use std::ops::Range;

/// Space around the plot, pixels.
pub const MARGIN: u32 = 24;
/// Height of the title block (title and subtitle).
pub const TITLE_BLOCK: u32 = 96;
/// Label areas of a chart.
pub const LEFT_LABELS: u32 = 100;
pub const BOTTOM_LABELS: u32 = 76;
/// Width of a colour bar with its labels.
pub const COLORBAR: u32 = 190;

/// A plotters drawing area on the SVG string.
pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for FigureError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        FigureError::Draw(e.to_string())
    }
}

/// A figure's SVG in the making: plotters draws into `svg`; `under` is inserted below
/// everything plotters drew (after the white background), `over` above it.
pub struct Doc {
    pub width: u32,
    pub height: u32,
    pub under: String,
    pub over: String,
}

impl Doc {
    pub fn new(width: u32, height: u32) -> Self {
        Doc { width, height, under: String::new(), over: String::new() }
    }

    /// Draws with plotters (`draw` gets the root area), then inserts `under` and `over`.
    pub fn render(
        mut self,
        draw: impl FnOnce(&Area<'_>, &mut Doc) -> Result<(), FigureError>,
    ) -> Result<String, FigureError> {
        style::register_font();
        let mut svg = String::new();
        {
            let root =
                SVGBackend::with_string(&mut svg, (self.width, self.height)).into_drawing_area();
            draw(&root, &mut self)?;
            root.present()?;
        }
        let open = svg.find("<svg").and_then(|i| svg[i..].find('>').map(|j| i + j + 1));
        let Some(open) = open else {
            return Err(FigureError::Draw("plotters wrote no <svg>".into()));
        };
        let close = svg.rfind("</svg>").unwrap_or(svg.len());
        let mut out = String::with_capacity(svg.len() + self.under.len() + self.over.len() + 200);
        out.push_str(&svg[..open]);
        let _ = write!(
            out,
            "\n<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#ffffff\"/>\n",
            self.width, self.height
        );
        out.push_str(&self.under);
        out.push_str(&svg[open..close]);
        out.push_str(&self.over);
        out.push_str(&svg[close..]);
        Ok(out)
    }
}

/// Draws the title (what the figure shows) and the subtitle (the job) and returns the area
/// below them.
pub fn titled<'a>(root: &Area<'a>, title: &str, subtitle: &str) -> Result<Area<'a>, FigureError> {
    let (w, _) = root.dim_in_pixel();
    let centre = (w / 2) as i32;
    let t = ("sans-serif", TITLE_PX)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Center));
    root.draw(&Text::new(title.to_string(), (centre, 36), t))?;
    let s = ("sans-serif", SUBTITLE_PX)
        .into_font()
        .color(&RGBColor(70, 70, 70))
        .pos(Pos::new(HPos::Center, VPos::Center));
    root.draw(&Text::new(subtitle.to_string(), (centre, 72), s))?;
    let (_, below) = root.split_vertically(TITLE_BLOCK);
    Ok(below)
}

/// Font of axis descriptions and of tick labels.
pub fn label_font() -> TextStyle<'static> {
    ("sans-serif", LABEL_PX).into_font().color(&BLACK)
}
pub fn tick_font() -> TextStyle<'static> {
    ("sans-serif", TICK_PX).into_font().color(&BLACK)
}

/// The axes every figure's chart has: descriptions `x` and `y` in the label font, ticks in
/// the tick font, tick values in [`short`](super::caption::short) form. Returns the mesh for
/// the chart's own additions (grid lines, tick counts) before `draw()`.
pub fn axes<'m, 'a, 'b, X, Y, DB>(
    mesh: &'m mut MeshStyle<'a, 'b, X, Y, DB>,
    x: &str,
    y: &str,
) -> &'m mut MeshStyle<'a, 'b, X, Y, DB>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
    DB: DrawingBackend,
{
    mesh.x_desc(x)
        .y_desc(y)
        .axis_desc_style(label_font())
        .label_style(tick_font())
        .x_label_formatter(&short_tick)
        .y_label_formatter(&short_tick)
}

fn short_tick(v: &f64) -> String {
    super::caption::short(*v)
}

/// The light grid lines of the line charts.
pub const GRID: RGBColor = RGBColor(235, 235, 235);

/// Draws the legend of `chart`'s labelled series at `position`: a white, bordered box.
pub fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), FigureError> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(tick_font())
        .draw()?;
    Ok(())
}

/// The legend key of a line series: a 24-pixel stroke in `style`.
pub fn line_key(style: ShapeStyle) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style)
}

/// The legend key of a filled series (bars, bands): a 24 by 16 pixel box in `style`.
pub fn box_key(style: ShapeStyle) -> impl Fn((i32, i32)) -> Rectangle<(i32, i32)> {
    move |(x, y)| Rectangle::new([(x, y - 8), (x + 24, y + 8)], style)
}

/// A chart on `area` (below the title) whose plotting area is exactly `pw` by `ph` pixels,
/// centred across the area's width and `MARGIN` below its top, with the standard label
/// areas: the plot of a figure drawn at equal scale.
pub fn fixed_plot<'a, 'b>(
    area: &'a Area<'b>,
    (pw, ph): (u32, u32),
) -> ChartBuilder<'a, 'b, SVGBackend<'b>> {
    let (w, h) = area.dim_in_pixel();
    let left = (w - LEFT_LABELS - pw) / 2;
    let mut c = ChartBuilder::on(area);
    c.margin_left(left as i32)
        .margin_right((w - left - LEFT_LABELS - pw) as i32)
        .margin_top(MARGIN as i32)
        .margin_bottom((h - MARGIN - ph - BOTTOM_LABELS) as i32)
        .x_label_area_size(BOTTOM_LABELS)
        .y_label_area_size(LEFT_LABELS);
    c
}

/// Pixel size of a plot of `data_w` by `data_h` micrometres at equal scale, fitting
/// `max_w` by `max_h` pixels (each at least 1).
pub fn equal_aspect(data_w: f64, data_h: f64, max_w: u32, max_h: u32) -> (u32, u32) {
    if !(data_w > 0.0 && data_h > 0.0) {
        return (max_w, max_h);
    }
    let s = (f64::from(max_w) / data_w).min(f64::from(max_h) / data_h);
    (((data_w * s).round() as u32).max(1), ((data_h * s).round() as u32).max(1))
}

/// Canvas height for a plot of `plot_h` pixels under the title, with axis labels; at least
/// 600 so a thin bed still gets a readable figure.
pub fn canvas_height(plot_h: u32) -> u32 {
    (TITLE_BLOCK + plot_h + BOTTOM_LABELS + 2 * MARGIN).clamp(600, 2 * HEIGHT)
}

/// Affine map from data coordinates to the pixels of a chart's plotting area.
#[derive(Clone, Copy, Debug)]
pub struct PixelMap {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub px: (f64, f64),
    pub py: (f64, f64),
}

impl PixelMap {
    /// The map of `chart` whose data ranges are `x` and `y`.
    pub fn of<DB: DrawingBackend, CT: plotters::coord::CoordTranslate>(
        chart: &ChartContext<'_, DB, CT>,
        x: Range<f64>,
        y: Range<f64>,
    ) -> Self {
        let (rx, ry) = chart.plotting_area().get_pixel_range();
        PixelMap {
            x: (x.start, x.end),
            y: (y.start, y.end),
            px: (f64::from(rx.start), f64::from(rx.end)),
            py: (f64::from(ry.start), f64::from(ry.end)),
        }
    }

    /// The same map with y at the scale of x (anchored at the bottom): an equal-aspect plot
    /// whose pixel size was rounded stays exactly equal for the shapes drawn through it (the
    /// axis ticks, drawn by plotters, are off by under a pixel over the whole height).
    pub fn equal(mut self) -> Self {
        self.y.1 = self.y.0 + (self.py.1 - self.py.0) / self.scale_x();
        self
    }

    /// Pixels per data unit along x.
    pub fn scale_x(self) -> f64 {
        (self.px.1 - self.px.0) / (self.x.1 - self.x.0)
    }

    pub fn to_px(self, x: f64, y: f64) -> (f64, f64) {
        (
            self.px.0 + (x - self.x.0) * self.scale_x(),
            self.py.1 - (y - self.y.0) * (self.py.1 - self.py.0) / (self.y.1 - self.y.0),
        )
    }

    /// The plotting area as `x y width height`.
    pub fn rect(self) -> (f64, f64, f64, f64) {
        (self.px.0, self.py.0, self.px.1 - self.px.0, self.py.1 - self.py.0)
    }
}

/// An `<image>` element showing a PNG over `rect` (x, y, width, height in pixels).
pub fn image_element(png: &[u8], rect: (f64, f64, f64, f64)) -> String {
    use base64::Engine;
    let data = base64::engine::general_purpose::STANDARD.encode(png);
    format!(
        "<image x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" preserveAspectRatio=\"none\" \
         image-rendering=\"optimizeQuality\" href=\"data:image/png;base64,{data}\"/>\n",
        rect.0, rect.1, rect.2, rect.3
    )
}

/// A vertical colour bar of `color(t)`, `t` in `[0, 1]`, for values `lo..hi`, labelled
/// `label`, drawn in `area`.
pub fn colorbar(
    area: &Area<'_>,
    lo: f64,
    hi: f64,
    label: &str,
    color: impl Fn(f64) -> [u8; 3],
) -> Result<(), FigureError> {
    let (lo, hi) = if hi > lo { (lo, hi) } else { (lo - 0.5, lo + 0.5) };
    let mut chart = ChartBuilder::on(area)
        .margin_top(20)
        .margin_bottom(BOTTOM_LABELS as i32)
        .margin_left(10)
        .margin_right(10)
        .y_label_area_size(100)
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_labels(8)
        .y_label_style(tick_font())
        .y_label_formatter(&|v| super::caption::short(*v))
        .y_desc(label)
        .axis_desc_style(label_font())
        .draw()?;
    let steps = 128;
    let dv = (hi - lo) / f64::from(steps);
    chart.draw_series((0..steps).map(|k| {
        let v0 = lo + dv * f64::from(k);
        let c = style::rgb(color((f64::from(k) + 0.5) / f64::from(steps)));
        Rectangle::new([(0.0, v0), (1.0, v0 + dv)], c.filled())
    }))?;
    Ok(())
}

/// Legend entries as coloured squares with names, top to bottom from `(x, y)`.
pub fn swatches(
    area: &Area<'_>,
    x: i32,
    y: i32,
    entries: &[([u8; 3], String)],
) -> Result<(), FigureError> {
    for (k, (c, name)) in entries.iter().enumerate() {
        let top = y + 34 * k as i32;
        area.draw(&Rectangle::new([(x, top), (x + 22, top + 22)], style::rgb(*c).filled()))?;
        area.draw(&Text::new(
            name.clone(),
            (x + 32, top + 11),
            label_font().pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }
    Ok(())
}
