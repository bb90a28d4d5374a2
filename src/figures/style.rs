//! What every figure shares: the canvas size, the embedded font, the colour maps.
//!
//! Text is DejaVu Sans (`assets/fonts/`, Bitstream Vera licence), embedded in the binary and
//! handed by bytes to plotters (which measures text with `ab_glyph`) and to resvg's font
//! database: no figure ever looks for a system font.

use plotters::style::{FontStyle, RGBColor};
use std::sync::{Arc, OnceLock};

/// The embedded font.
pub const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// Its family name, as resvg's font database knows it.
pub const FONT_FAMILY: &str = "DejaVu Sans";

/// Canvas of every figure, in SVG user units (= PNG pixels).
pub use super::footprint::{HEIGHT, WIDTH};

/// Font sizes, pixels.
pub const TITLE_PX: f64 = 30.0;
pub const SUBTITLE_PX: f64 = 20.0;
pub const LABEL_PX: f64 = 22.0;
pub const TICK_PX: f64 = 18.0;

/// Registers the embedded font with plotters under the family every figure uses
/// (`sans-serif`); idempotent.
pub fn register_font() {
    static DONE: OnceLock<()> = OnceLock::new();
    DONE.get_or_init(|| {
        // The bytes are a valid TrueType font (checked by the tests); a failure would only
        // leave text unmeasured, never panic.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// resvg's font database with the embedded font alone, `sans-serif` mapped to it.
pub fn fontdb() -> Arc<resvg::usvg::fontdb::Database> {
    static DB: OnceLock<Arc<resvg::usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = resvg::usvg::fontdb::Database::new();
        db.load_font_data(FONT.to_vec());
        db.set_sans_serif_family(FONT_FAMILY);
        Arc::new(db)
    })
    .clone()
}

/// Viridis at a few control points (matplotlib's table, every 32nd entry); linear between.
/// The page's 3D view uses these stops too (`palette.js`, made from them by
/// `server::assets`).
pub const VIRIDIS: [[u8; 3]; 9] = [
    [68, 1, 84],
    [71, 44, 122],
    [59, 81, 139],
    [44, 113, 142],
    [33, 144, 141],
    [39, 173, 129],
    [92, 200, 99],
    [170, 220, 50],
    [253, 231, 37],
];

/// Viridis at `t` in `[0, 1]` (clamped; NaN gives the low end).
pub fn viridis(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    std::array::from_fn(|k| {
        (f64::from(a[k]) + f * (f64::from(b[k]) - f64::from(a[k]))).round() as u8
    })
}

/// One colour per rest kind, in `RestKind::ALL` order (Okabe-Ito, readable by colour-blind
/// readers); the page's 3D view's too.
pub const REST_COLORS: [[u8; 3]; 5] =
    [[0, 114, 178], [230, 159, 0], [204, 121, 167], [0, 158, 115], [213, 94, 0]];

pub fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// A readable tick step for a span: 1, 2 or 5 times a power of ten, about `span / target`.
pub fn nice_step(span: f64, target: f64) -> f64 {
    if !(span > 0.0 && span.is_finite()) {
        return 1.0;
    }
    let raw = span / target.max(1.0);
    let p = 10f64.powi(raw.log10().floor() as i32);
    let m = raw / p;
    p * if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    }
}
