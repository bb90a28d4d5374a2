//! SVG to PNG: resvg renders the figure's SVG at one pixel per SVG unit, with the embedded
//! font as the only font it knows.

use super::FigureError;
use super::style;

/// The PNG of `svg`, at its own size in pixels.
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>, FigureError> {
    let opts = resvg::usvg::Options {
        fontdb: style::fontdb(),
        font_family: style::FONT_FAMILY.to_string(),
        ..Default::default()
    };
    let tree =
        resvg::usvg::Tree::from_str(svg, &opts).map_err(|e| FigureError::Raster(e.to_string()))?;
    let size = tree.size().to_int_size();
    let mut pix = resvg::tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| FigureError::Raster("empty canvas".into()))?;
    pix.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(&tree, resvg::tiny_skia::Transform::identity(), &mut pix.as_mut());
    // The canvas is opaque (white under everything): unpremultiplied RGBA is its bytes. The
    // embedded rasters are encoded at the fast level (they are decoded again at once); the
    // PNG a reader keeps at the balanced one, which halves a raster figure's file.
    super::impostor::encode_png(
        pix.data(),
        pix.width(),
        pix.height(),
        4,
        png::Compression::Balanced,
    )
}
