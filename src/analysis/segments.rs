//! The paper's segment method (its figure 7 and table; docs/model.md 5): cubes tiling the layer,
//! each with the porosity of the spheres whose centres lie in it.

use super::bins::XBin;
use super::slab_volume::ball_volume;
use crate::memory::{OutOfMemory, try_zeroed};
use crate::packing::{Packing, Sphere};
use serde::{Deserialize, Serialize};

/// The cube grid. Cubes of edge `s` tile `[0, nx s) x [0, ny s) x [0, nz s)` with
/// `n = floor(L / s)` per axis and `nz = floor(H / s)`: only whole cubes below the mean surface
/// height `H` count.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segments {
    /// Cube edge `s`, micrometres.
    pub edge_um: f64,
    /// Cubes along x.
    pub nx: usize,
    /// Cubes along y.
    pub ny: usize,
    /// Cubes along z (whole cubes under `H`).
    pub nz: usize,
    /// Porosity of cube `(ix, iy, iz)` at index `ix + nx (iy + ny iz)`:
    /// `1 - (4/3 pi sum R_j^3) / s^3` over the spheres whose centres lie in it (the paper's
    /// approximation: a sphere counts whole in the cube of its centre, so single cubes may even
    /// go negative). Empty when the grid is.
    pub porosity: Vec<f64>,
    /// Mean over all cubes; `None` when the grid is empty.
    pub mean_porosity: Option<f64>,
    /// The `y` of the reported row and that row's index `iy` (`None` with an empty grid).
    pub profile_y_um: f64,
    /// The reported row's index `iy`; `None` with an empty grid.
    pub profile_iy: Option<usize>,
    /// For the row `iy`, the mean over `iz` of the cubes' porosity at each `ix`.
    pub profile_x: Vec<XBin>,
}

/// Cubes along a side of length `l`: `floor(l / s)`, 0 when `s` is not positive and finite.
fn count(l: f64, s: f64) -> usize {
    if s > 0.0 && s.is_finite() && l.is_finite() && l > 0.0 { (l / s).floor() as usize } else { 0 }
}

/// The cube index of coordinate `t`, or `None` outside `[0, n s)`.
#[inline]
fn cell(t: f64, s: f64, n: usize) -> Option<usize> {
    let i = (t / s).floor();
    (i >= 0.0 && (i as usize) < n).then_some(i as usize)
}

/// The cube grid, filled sphere by sphere.
pub(super) struct SegmentCubes {
    s: f64,
    nx: usize,
    ny: usize,
    nz: usize,
    solid: Vec<f64>,
}

impl SegmentCubes {
    /// Cubes of edge `s` under the mean surface height `h`.
    pub fn new(p: &Packing, s: f64, h: f64) -> Result<Self, OutOfMemory> {
        let (nx, ny, nz) = (count(p.lx, s), count(p.ly, s), count(h, s));
        // No whole cube below the surface (a sparse bed in a huge box): none to allocate,
        // however many columns the box has (the budget's estimate counts them so).
        let cubes =
            if nz == 0 { Some(0) } else { nx.checked_mul(ny).and_then(|c| c.checked_mul(nz)) };
        let oom = OutOfMemory { what: "the segment cubes", bytes: u64::MAX };
        let solid = try_zeroed(cubes.ok_or(oom)?, "the segment cubes")?;
        Ok(SegmentCubes { s, nx, ny, nz, solid })
    }

    #[inline]
    pub fn add(&mut self, sp: &Sphere) {
        if self.solid.is_empty() {
            return;
        }
        let (c, s) = (sp.center, self.s);
        if let (Some(ix), Some(iy), Some(iz)) =
            (cell(c.x, s, self.nx), cell(c.y, s, self.ny), cell(c.z, s, self.nz))
        {
            self.solid[ix + self.nx * (iy + self.ny * iz)] += ball_volume(sp.radius);
        }
    }

    /// The grid, its mean and the x-profile of the row that holds `profile_y`.
    pub fn finish(self, profile_y: f64) -> Segments {
        let SegmentCubes { s, nx, ny, nz, solid } = self;
        let cube = s * s * s;
        // In place: the solid volumes become porosities.
        let mut porosity = solid;
        for v in &mut porosity {
            *v = 1.0 - *v / cube;
        }
        let mean_porosity =
            (!porosity.is_empty()).then(|| porosity.iter().sum::<f64>() / porosity.len() as f64);

        let profile_iy = (!porosity.is_empty()).then(|| {
            let i = (profile_y / s).floor();
            if i <= 0.0 { 0 } else { (i as usize).min(ny - 1) }
        });
        let profile_x = match profile_iy {
            Some(iy) => (0..nx)
                .map(|ix| {
                    let sum: f64 = (0..nz).map(|iz| porosity[ix + nx * (iy + ny * iz)]).sum();
                    XBin {
                        x_lo_um: ix as f64 * s,
                        x_hi_um: (ix + 1) as f64 * s,
                        porosity: sum / nz as f64,
                    }
                })
                .collect(),
            None => Vec::new(),
        };
        Segments {
            edge_um: s,
            nx,
            ny,
            nz,
            porosity,
            mean_porosity,
            profile_y_um: profile_y,
            profile_iy,
            profile_x,
        }
    }
}
