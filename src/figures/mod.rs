//! The paper's figures (and three more) for any finished bed, as SVG and PNG.
//!
//! Each figure is a pure function from the packing and its analysis (and, for `psd`, the
//! job) to a *layout*: what is drawn where, in micrometres, a plain value a test can inspect
//! (the discs of a section, the bins of a profile, the camera of the view). Drawing the
//! layout is separate: plotters draws charts into SVG (text measured with the embedded font,
//! `style`), a z-buffer renderer of sphere impostors (`impostor`) draws the 3D view and the
//! height map as rasters embedded in that SVG, and resvg rasterises the SVG to PNG with the
//! same embedded font (`raster`). Nothing here depends on the `server` feature.
//!
//! | name | what | the paper's figure |
//! | --- | --- | --- |
//! | `psd` | requested size distribution, number and volume basis, with the drawn diameters | 3 |
//! | `view` | oblique 3D view, shaded spheres coloured by diameter, rest kind or height | 4a, 5a, 6a |
//! | `section` | the bed cut by the plane `y = profile_y`: discs of radius `sqrt(r^2 - dy^2)` | 4b, 5b, 6b |
//! | `porosity-x` | segment porosity along x in the row at `profile_y`, the exact profile, the mean | 7 |
//! | `porosity-z` | porosity along z, the bulk slab, `H` and `H +- s_H` | - |
//! | `surface` | top view of the bed's height, roughness in the title | - |
//! | `segments` | the cube-segment porosity grid, one panel per layer of cubes | - |
//! | `layers` | a spread run's `phi_n` and `h_n / t` against `n`, the gap's limit (spread runs only) | - |
//!
//! Files: `figure` (the figures' names, options and rendering), `style` (font, colours),
//! `chart` (frame, colour bar, pixel map), `impostor` (the z-buffer), `raster` (SVG to PNG),
//! `caption` (the job line of every title), one file per figure, and `footprint` (the canvas
//! and the memory that drawing any figure of a bed takes, [`peak_bytes`]).
//!
//! Everything but `footprint` needs the `figures` feature (plotters, resvg, png): without
//! it the module holds the memory estimate alone, which the budget needs in any build (a
//! service built with the feature renders the figures of a job a lean build admitted).

#[cfg(feature = "figures")]
mod caption;
#[cfg(feature = "figures")]
mod chart;
#[cfg(feature = "figures")]
mod figure;
#[cfg(feature = "figures")]
mod impostor;
#[cfg(feature = "figures")]
mod layers;
#[cfg(feature = "figures")]
mod porosity_x;
#[cfg(feature = "figures")]
mod porosity_z;
#[cfg(feature = "figures")]
mod psd;
#[cfg(feature = "figures")]
mod raster;
#[cfg(feature = "figures")]
mod section;
#[cfg(feature = "figures")]
mod segments;
#[cfg(feature = "figures")]
mod study;
#[cfg(feature = "figures")]
mod style;
#[cfg(feature = "figures")]
mod surface;
#[cfg(feature = "figures")]
mod view;

mod footprint;

pub use footprint::{HEIGHT, WIDTH, peak_bytes};

#[cfg(feature = "figures")]
pub use caption::caption;
#[cfg(feature = "figures")]
pub(crate) use caption::short;
#[cfg(feature = "figures")]
pub use figure::{
    DEFAULT_AZIMUTH_DEG, DEFAULT_ELEVATION_DEG, Figure, FigureError, Image, Input, Options,
    ViewColor, render, render_svg,
};
#[cfg(feature = "figures")]
pub use impostor::{Camera, Viewport};
#[cfg(feature = "figures")]
pub use layers::{LayersLayout, layers_layout};
#[cfg(feature = "figures")]
pub use porosity_x::{PorosityXLayout, porosity_x_layout};
#[cfg(feature = "figures")]
pub use porosity_z::{PorosityZLayout, porosity_z_layout};
#[cfg(feature = "figures")]
pub use psd::{PSD_BINS, PsdComponent, PsdLayout, PsdPanel, psd_layout};
#[cfg(feature = "figures")]
pub use raster::svg_to_png;
#[cfg(feature = "figures")]
pub use section::{Disc, Level, SectionLayout, section_layout};
#[cfg(feature = "figures")]
pub use segments::{SegmentsLayout, segments_layout};
#[cfg(feature = "figures")]
pub use study::{StudyLayout, StudyPanel, StudySeries, draw_study, render_study};
#[cfg(feature = "figures")]
pub use style::FONT;
/// The colour maps, for the page's 3D view (`server::assets` writes them as `palette.js`).
#[cfg(feature = "server")]
#[cfg(feature = "figures")]
pub(crate) use style::{REST_COLORS, VIRIDIS};
#[cfg(feature = "figures")]
pub use surface::{SurfaceLayout, surface_layout};
#[cfg(feature = "figures")]
pub use view::{ViewLayout, view_layout};
