//! A z-buffer software renderer of sphere impostors: each sphere is splatted as the disc it
//! projects to under an orthographic camera, each pixel of the disc given the depth and
//! normal of the sphere's visible cap, and the nearest surface wins. Hiding is exact per
//! pixel (two spheres that interpenetrate on screen meet along their true intersection),
//! the cost is one pass over the spheres and `O(pixels per sphere)` each, and the memory
//! is the frame (`footprint::BYTES_PER_SAMPLE` per sample) and `footprint::BYTES_PER_SPHERE` per sphere.
//!
//! The frame is rendered at `ss` x `ss` samples per output pixel and box-filtered down
//! (anti-aliasing). The camera's sines and cosines come from `libm`, so a figure is the same
//! bytes on every machine.

use crate::math::portable;

/// No sphere at this sample.
pub const EMPTY: u32 = u32::MAX;
/// Side of the screen tiles the spheres are sorted by, samples: splatting in tile order keeps
/// the frame's working set in cache (in drop order every sphere lands somewhere new, and a
/// million-sphere frame spends most of its time waiting for memory).
const TILE: f64 = 32.0;

/// An orthographic camera: screen right, screen up, and the direction toward the viewer.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    right: [f64; 3],
    up: [f64; 3],
    toward: [f64; 3],
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Camera {
    /// Looking down at `elevation_deg` above the horizon; at azimuth 0 the viewer stands at
    /// `-y` looking along `+y` with `x` to the right; a positive azimuth moves the viewer
    /// round toward `-x` (clockwise as seen from above).
    pub fn oblique(azimuth_deg: f64, elevation_deg: f64) -> Camera {
        let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        let (sa, ca, se, ce) =
            (portable::sin(az), portable::cos(az), portable::sin(el), portable::cos(el));
        let toward = [-sa * ce, -ca * ce, se];
        let right = [ca, -sa, 0.0];
        // up = toward x right
        let up = [
            toward[1] * right[2] - toward[2] * right[1],
            toward[2] * right[0] - toward[0] * right[2],
            toward[0] * right[1] - toward[1] * right[0],
        ];
        Camera { right, up, toward }
    }

    /// Straight down: x to the right, y up the screen; depth is height.
    pub fn top() -> Camera {
        Camera { right: [1.0, 0.0, 0.0], up: [0.0, 1.0, 0.0], toward: [0.0, 0.0, 1.0] }
    }

    /// Screen coordinates (micrometres along right and up) and depth (toward the viewer).
    pub fn project(&self, p: [f64; 3]) -> (f64, f64, f64) {
        (dot(p, self.right), dot(p, self.up), dot(p, self.toward))
    }

    /// The direction toward the viewer.
    pub fn toward(&self) -> [f64; 3] {
        self.toward
    }
}

/// Where screen micrometres land in the frame: pixel `((sx - sx0) s, (sy1 - sy) s)` of a
/// `width` x `height` frame (output pixels; samples are `ss` times finer).
#[derive(Clone, Copy, Debug)]
pub struct Viewport {
    /// Output pixels per screen micrometre.
    pub scale: f64,
    /// Screen `x` of the frame's left edge, micrometres.
    pub sx0: f64,
    /// Screen `y` of the frame's top edge, micrometres.
    pub sy1: f64,
    /// Frame width, output pixels.
    pub width: u32,
    /// Frame height, output pixels.
    pub height: u32,
}

/// The rendered samples.
pub struct Frame {
    pub ss: u32,
    pub w: usize,
    pub h: usize,
    /// Depth in micrometres toward the viewer (`-inf`: empty) and the sphere there.
    pub samples: Vec<(f32, u32)>,
    /// Lambert shade of the sample, 0 to 255.
    pub shade: Vec<u8>,
}

/// Light direction in camera coordinates (right, up, toward): from the upper left, in front.
const LIGHT: [f64; 3] = [-0.42, 0.55, 0.72];

/// A sphere on screen: its tile, centre in samples, depth, radius in samples.
struct Splat {
    key: u64,
    cx: f32,
    cy: f32,
    depth: f32,
    rp: f32,
    id: u32,
}

/// Most samples the discs of a frame may cover in total (the sum of `pi r^2` over the
/// spheres, in samples) at 2 x 2 supersampling: beyond it a frame is drawn at one sample per
/// pixel. A million-sphere bed's spheres are a few pixels across, where supersampling
/// quadruples the time for an edge no one sees; smaller beds keep their smooth edges.
pub const SUPERSAMPLED_COVER: f64 = 3.0e7;

/// The samples per pixel and axis for `spheres` (centre, radius in micrometres) drawn at
/// `scale` pixels per micrometre: 2, or 1 past [`SUPERSAMPLED_COVER`].
pub fn supersampling(radii: impl Iterator<Item = f64>, scale: f64) -> u32 {
    let s2 = (2.0 * scale) * (2.0 * scale);
    let cover: f64 = radii.map(|r| std::f64::consts::PI * r * r * s2).sum();
    if cover <= SUPERSAMPLED_COVER { 2 } else { 1 }
}

/// Renders spheres `(id, centre, radius)` (micrometres) at `ss` samples per pixel and axis.
pub fn render(
    spheres: impl Iterator<Item = (u32, [f64; 3], f64)>,
    cam: &Camera,
    vp: &Viewport,
    ss: u32,
) -> Frame {
    let ss = ss.max(1);
    let (w, h) = ((vp.width * ss) as usize, (vp.height * ss) as usize);
    let mut f =
        Frame { ss, w, h, samples: vec![(f32::NEG_INFINITY, EMPTY); w * h], shade: vec![0; w * h] };
    let l = {
        let n = dot(LIGHT, LIGHT).sqrt();
        [LIGHT[0] / n, LIGHT[1] / n, LIGHT[2] / n]
    };
    let s = vp.scale * f64::from(ss);
    let tiles_x = (w as f64 / TILE).ceil() as u64 + 1;
    let mut splats: Vec<Splat> = spheres
        .map(|(id, c, r)| {
            let (sx, sy, depth) = cam.project(c);
            let (cx, cy) = ((sx - vp.sx0) * s, (vp.sy1 - sy) * s);
            let tx = (cx / TILE).clamp(0.0, (tiles_x - 1) as f64) as u64;
            let ty = (cy / TILE).clamp(0.0, 1e9) as u64;
            Splat {
                key: ty * tiles_x + tx,
                cx: cx as f32,
                cy: cy as f32,
                depth: depth as f32,
                // A sphere smaller than a sample still covers the sample of its centre.
                rp: (r * s).max(0.5) as f32,
                id,
            }
        })
        .collect();
    // Tile by tile; within a tile nearest first, so that most samples of a buried sphere are
    // rejected by one comparison (its nearest possible depth is behind what is there)
    // before any square root; ties by id, so the order, and the image, is fully defined.
    splats.sort_unstable_by(|a, b| {
        a.key.cmp(&b.key).then(b.depth.total_cmp(&a.depth)).then(a.id.cmp(&b.id))
    });
    for p in &splats {
        let (cx, cy, rp) = (f64::from(p.cx), f64::from(p.cy), f64::from(p.rp));
        let rp2 = rp * rp;
        // The nearest any sample of this sphere can be.
        let front = p.depth + (rp / s) as f32;
        let y0 = (cy - rp).floor().max(0.0) as usize;
        let y1 = (cy + rp).ceil().min(h as f64).max(0.0) as usize;
        for j in y0..y1 {
            let dy = j as f64 + 0.5 - cy;
            let span2 = rp2 - dy * dy;
            if span2 <= 0.0 {
                continue;
            }
            // The samples of this row inside the disc: centres within `half` of `cx`.
            let half = span2.sqrt();
            let x0 = (cx - half - 0.5).ceil().max(0.0) as usize;
            let x1 = ((cx + half - 0.5).floor() + 1.0).clamp(0.0, w as f64) as usize;
            let row = j * w;
            for i in x0..x1 {
                let k = row + i;
                if f.samples[k].0 >= front {
                    continue;
                }
                let dx = i as f64 + 0.5 - cx;
                let q = dx * dx + dy * dy;
                if q >= rp2 {
                    continue;
                }
                let hz = (rp2 - q).sqrt();
                let d = p.depth + (hz / s) as f32;
                if d > f.samples[k].0 {
                    f.samples[k] = (d, p.id);
                    let lam = (dx * l[0] - dy * l[1] + hz * l[2]) / rp;
                    f.shade[k] = (255.0 * lam.clamp(0.0, 1.0)).round() as u8;
                }
            }
        }
    }
    f
}

impl Frame {
    /// RGB pixels of the output frame: each sample coloured by `color(sphere, depth_um)`,
    /// lit by `ambient + (1 - ambient) shade`, averaged over the `ss` x `ss` samples of a
    /// pixel; empty samples are white.
    pub fn to_rgb(&self, ambient: f64, color: impl Fn(u32, f32) -> [u8; 3]) -> Vec<u8> {
        let ss = self.ss as usize;
        let (ow, oh) = (self.w / ss, self.h / ss);
        let mut out = vec![0u8; ow * oh * 3];
        let n = (ss * ss) as f64;
        for oy in 0..oh {
            for ox in 0..ow {
                let mut acc = [0.0f64; 4];
                for j in 0..ss {
                    for i in 0..ss {
                        let k = (oy * ss + j) * self.w + ox * ss + i;
                        let (depth, id) = self.samples[k];
                        if id == EMPTY {
                            continue;
                        }
                        let c = color(id, depth);
                        let lit = ambient + (1.0 - ambient) * f64::from(self.shade[k]) / 255.0;
                        for ch in 0..3 {
                            acc[ch] += f64::from(c[ch]) * lit;
                        }
                        acc[3] += 1.0;
                    }
                }
                let o = (oy * ow + ox) * 3;
                // Premultiplied by coverage over white.
                let cover = acc[3] / n;
                for ch in 0..3 {
                    let v = if acc[3] > 0.0 { acc[ch] / acc[3] } else { 255.0 };
                    out[o + ch] =
                        (v * cover + 255.0 * (1.0 - cover)).round().clamp(0.0, 255.0) as u8;
                }
            }
        }
        out
    }
}

/// A PNG of 8-bit pixels (`channels` 3: RGB, 4: RGBA), `width` x `height`, at `level`.
pub fn encode_png(
    pixels: &[u8],
    width: u32,
    height: u32,
    channels: u8,
    level: png::Compression,
) -> Result<Vec<u8>, super::FigureError> {
    let err = |e: png::EncodingError| super::FigureError::Draw(e.to_string());
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, width.max(1), height.max(1));
    enc.set_color(if channels == 4 { png::ColorType::Rgba } else { png::ColorType::Rgb });
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(level);
    enc.write_header().map_err(err)?.write_image_data(pixels).map_err(err)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vp(w: u32, h: u32) -> Viewport {
        Viewport { scale: 10.0, sx0: 0.0, sy1: f64::from(h) / 10.0, width: w, height: h }
    }

    #[test]
    fn the_nearest_surface_wins_whatever_the_drawing_order() {
        // From above: sphere 1 sits on top of sphere 0 at the same (x, y); sphere 2 beside.
        let spheres =
            [(0u32, [5.0, 5.0, 1.0], 1.0), (1, [5.0, 5.0, 3.5], 1.0), (2, [8.0, 5.0, 1.0], 1.0)];
        for order in [[0, 1, 2], [2, 1, 0]] {
            let it = order.iter().map(|&k| spheres[k]);
            let f = render(it, &Camera::top(), &vp(100, 100), 1);
            let at = |x: f64, y: f64| (f.h - 1 - (y * 10.0) as usize) * f.w + (x * 10.0) as usize;
            let k = at(5.0, 5.0);
            assert_eq!(f.samples[k].1, 1);
            // The depth is the top of the cap: centre z + r (to the sample's offset).
            assert!((f64::from(f.samples[k].0) - 4.5).abs() < 0.01);
            assert_eq!(f.samples[at(8.0, 5.0)].1, 2);
            assert_eq!(f.samples[at(1.0, 1.0)].1, EMPTY);
        }
        // Two equal spheres that interpenetrate meet half way between their centres.
        let pair = [(0u32, [4.0, 5.0, 1.0], 1.0), (1, [5.0, 5.0, 1.5], 1.0)];
        let f = render(pair.into_iter(), &Camera::oblique(0.0, 0.0), &vp(100, 100), 1);
        // Seen from -y at elevation 0, sphere 1 is no nearer; the split follows the geometry.
        assert!(f.samples.iter().any(|s| s.1 == 0) && f.samples.iter().any(|s| s.1 == 1));
    }

    #[test]
    fn the_oblique_camera_is_orthonormal_and_looks_down() {
        let c = Camera::oblique(30.0, 30.0);
        for (a, b) in [(c.right, c.up), (c.up, c.toward), (c.right, c.toward)] {
            assert!(dot(a, b).abs() < 1e-15);
        }
        for v in [c.right, c.up, c.toward] {
            assert!((dot(v, v) - 1.0).abs() < 1e-15);
        }
        assert!(c.toward[2] > 0.0 && c.up[2] > 0.0);
        // Azimuth 0: x to the right, the viewer at -y.
        let c = Camera::oblique(0.0, 30.0);
        assert_eq!(c.right, [1.0, 0.0, 0.0]);
        assert!(c.toward[1] < 0.0);
    }
}
