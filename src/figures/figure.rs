//! The figures by name ([`Figure`]), their options, what they draw from ([`Input`]), and
//! rendering one to SVG and PNG.

use super::*;
use crate::analysis::{Analysis, LayerRow};
use crate::jobspec::JobSpec;
use crate::packing::Packing;

/// A figure could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// plotters failed to draw the chart.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// resvg failed to rasterise the SVG.
    #[error("rasterising failed: {0}")]
    Raster(String),
    /// A figure of spread runs asked of a poured bed.
    #[error("`{0}` is drawn for spread runs only (a run directory with layers.json)")]
    SpreadOnly(&'static str),
}

/// Every figure, by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Figure {
    /// `psd`: the size distribution.
    Psd,
    /// `view`: the oblique 3D view.
    View,
    /// `section`: the vertical section at `y`.
    Section,
    /// `porosity-x`: segment porosity along x.
    PorosityX,
    /// `porosity-z`: porosity along z.
    PorosityZ,
    /// `surface`: the surface's height map.
    Surface,
    /// `segments`: the cube-segment grid.
    Segments,
    /// `layers`: a spread run's layers.
    Layers,
}

impl Figure {
    /// Every figure, in the order the docs list them.
    pub const ALL: [Figure; 8] = [
        Figure::Psd,
        Figure::View,
        Figure::Section,
        Figure::PorosityX,
        Figure::PorosityZ,
        Figure::Surface,
        Figure::Segments,
        Figure::Layers,
    ];

    /// Whether the figure is drawn for spread runs only.
    pub fn spread_only(self) -> bool {
        self == Figure::Layers
    }

    /// The figures of a bed, in [`Figure::ALL`] order: all of them for a spread run, all but
    /// the spread ones for a poured bed.
    pub fn of_bed(spread: bool) -> Vec<Figure> {
        Figure::ALL.into_iter().filter(|f| spread || !f.spread_only()).collect()
    }

    /// The name in `--only`, file names and URLs.
    pub fn name(self) -> &'static str {
        match self {
            Figure::Psd => "psd",
            Figure::View => "view",
            Figure::Section => "section",
            Figure::PorosityX => "porosity-x",
            Figure::PorosityZ => "porosity-z",
            Figure::Surface => "surface",
            Figure::Segments => "segments",
            Figure::Layers => "layers",
        }
    }

    /// The figure of that name (`Figure::name`), if any.
    pub fn from_name(name: &str) -> Option<Figure> {
        Figure::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Every name, comma-separated (for messages).
    pub fn names() -> String {
        Figure::ALL.map(Figure::name).join(", ")
    }

    /// One line on what the figure shows.
    pub fn describe(self) -> &'static str {
        match self {
            Figure::Psd => "requested size distribution and the drawn diameters",
            Figure::View => "3D view of the bed",
            Figure::Section => "vertical section of the bed",
            Figure::PorosityX => "segment porosity along x",
            Figure::PorosityZ => "porosity profile along z",
            Figure::Surface => "height of the bed's surface",
            Figure::Segments => "cube-segment porosity, layer by layer",
            Figure::Layers => "a spread run's layer density and gap, layer by layer",
        }
    }

    /// The options that change this figure.
    pub fn options(self) -> &'static [&'static str] {
        match self {
            Figure::View => &["color", "azimuth", "elevation"],
            Figure::Section => &["y"],
            _ => &[],
        }
    }
}

/// What colours the spheres of `view`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ViewColor {
    /// Viridis over `[d_min, d_max]`.
    #[default]
    Diameter,
    /// One colour per rest kind.
    Rest,
    /// Viridis over the height of the centre, `[0, top]`.
    Height,
}

impl ViewColor {
    /// Every colouring.
    pub const ALL: [ViewColor; 3] = [ViewColor::Diameter, ViewColor::Rest, ViewColor::Height];

    /// The name in `color=` options and file names.
    pub fn name(self) -> &'static str {
        match self {
            ViewColor::Diameter => "diameter",
            ViewColor::Rest => "rest",
            ViewColor::Height => "height",
        }
    }

    /// The colouring of that name, if any.
    pub fn from_name(name: &str) -> Option<ViewColor> {
        ViewColor::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// Default view angles, degrees.
pub const DEFAULT_AZIMUTH_DEG: f64 = 30.0;
/// Default elevation of the view, degrees.
pub const DEFAULT_ELEVATION_DEG: f64 = 30.0;

/// The options of the figures that take any (`Figure::options`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// `view`: the colouring.
    pub color: ViewColor,
    /// `view`: the camera's azimuth about z, degrees (0: looking along +y), any value.
    pub azimuth_deg: f64,
    /// `view`: the camera's elevation above the horizon, degrees, in `[0, 90]`.
    pub elevation_deg: f64,
    /// `section`: the plane `y`, micrometres; `None` takes the job's `profile_y` (default
    /// `Ly / 2`), the one the analysis used.
    pub section_y_um: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            color: ViewColor::Diameter,
            azimuth_deg: DEFAULT_AZIMUTH_DEG,
            elevation_deg: DEFAULT_ELEVATION_DEG,
            section_y_um: None,
        }
    }
}

impl Options {
    /// Checks the values for a bed `ly_um` deep in y; the message names the option and its
    /// allowed range.
    pub fn validate(&self, ly_um: f64) -> Result<(), String> {
        if !self.azimuth_deg.is_finite() {
            return Err("azimuth must be a finite number of degrees".into());
        }
        if !(0.0..=90.0).contains(&self.elevation_deg) {
            return Err(format!(
                "elevation must lie in [0, 90] degrees, not {}",
                crate::math::Brief(self.elevation_deg)
            ));
        }
        if let Some(y) = self.section_y_um
            && !(y >= 0.0 && y <= ly_um)
        {
            return Err(format!(
                "y must lie in [0, Ly = {ly_um}] um, not {}",
                crate::math::Brief(y)
            ));
        }
        Ok(())
    }

    /// The file stem of `figure` drawn with these options: its name alone when every option
    /// that applies to it has its default, else the name followed by each such option that
    /// differs, as `-NAME=VALUE` in `Figure::options` order (e.g. `view-color=rest-azimuth=45`).
    pub fn file_stem(&self, figure: Figure) -> String {
        let d = Options::default();
        let mut stem = figure.name().to_string();
        for &opt in figure.options() {
            let v = match opt {
                "color" if self.color != d.color => Some(self.color.name().to_string()),
                "azimuth" if self.azimuth_deg != d.azimuth_deg => {
                    Some(crate::math::Brief(self.azimuth_deg).to_string())
                }
                "elevation" if self.elevation_deg != d.elevation_deg => {
                    Some(crate::math::Brief(self.elevation_deg).to_string())
                }
                "y" => self.section_y_um.map(|y| crate::math::Brief(y).to_string()),
                _ => None,
            };
            if let Some(v) = v {
                stem.push_str(&format!("-{opt}={v}"));
            }
        }
        stem
    }
}

/// What every figure draws from.
#[derive(Clone, Copy)]
pub struct Input<'a> {
    /// The bed.
    pub packing: &'a Packing,
    /// Its analysis.
    pub analysis: &'a Analysis,
    /// The job, when known (a run directory without `job.json` has none): the `psd` figure's
    /// requested distribution and every title's description of the distribution.
    pub job: Option<&'a JobSpec>,
    /// A spread run's layers (`layers.json`), one row each; `None` for a poured bed. The
    /// `layers` figure draws them; `section` draws their blades, `surface` names the struck
    /// layer.
    pub layers: Option<&'a [LayerRow]>,
}

/// A drawn figure.
pub struct Image {
    /// The figure as SVG.
    pub svg: String,
    /// The figure as PNG bytes.
    pub png: Vec<u8>,
}

/// Draws `figure` with `opts` as SVG and PNG.
pub fn render(figure: Figure, input: &Input<'_>, opts: &Options) -> Result<Image, FigureError> {
    let svg = render_svg(figure, input, opts)?;
    let png = svg_to_png(&svg)?;
    Ok(Image { svg, png })
}

/// Draws `figure` with `opts` as SVG.
pub fn render_svg(
    figure: Figure,
    input: &Input<'_>,
    opts: &Options,
) -> Result<String, FigureError> {
    let sub = caption(input);
    match figure {
        Figure::Psd => psd::draw(&psd_layout(input, &sub)),
        Figure::View => view::draw(&view_layout(input.packing, opts, &sub), input.packing),
        Figure::Section => section::draw(&section_layout(input, opts, &sub)),
        Figure::PorosityX => porosity_x::draw(&porosity_x_layout(input.analysis, &sub)),
        Figure::PorosityZ => porosity_z::draw(&porosity_z_layout(input.analysis, &sub)),
        Figure::Surface => surface::draw(&surface_layout(input, &sub), input.packing),
        Figure::Segments => segments::draw(&segments_layout(input.analysis, &sub)),
        Figure::Layers => match input.layers {
            Some(rows) => layers::draw(&layers_layout(input, rows, &sub)),
            None => Err(FigureError::SpreadOnly(figure.name())),
        },
    }
}
