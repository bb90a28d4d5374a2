//! The result of a deposition: every sphere's centre, radius, how it came to rest and what
//! it rests on. Data flows one way: the engine builds a `Packing`, the analysis and the
//! exports read it.

use crate::digest::{FNV_OFFSET, fnv1a};
use crate::math::{Real, Vec3};
use serde::{Deserialize, Serialize};

/// Lateral boundary of the bed (docs/model.md 1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Boundary {
    /// The bed repeats in x and y (minimum image).
    #[default]
    Periodic,
    /// Four frictionless, non-adhesive vertical planes at `x = 0, Lx`, `y = 0, Ly`.
    Walls,
}

/// How a sphere came to rest (docs/model.md 3 and 5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RestKind {
    /// Touching the substrate `z = 0`.
    Floor,
    /// On three supports (spheres or walls) whose reactions hold.
    Three,
    /// Stuck by adhesion where it hit (docs/model.md 3.3, 2).
    Stuck,
    /// At the lowest point of its circle on two supports, held by adhesion.
    Two,
    /// At the bottom of one sphere, held by adhesion (`Bo >= 1`).
    Hang,
}

impl RestKind {
    /// Every kind, in the order summaries list them.
    pub const ALL: [RestKind; 5] =
        [RestKind::Floor, RestKind::Three, RestKind::Stuck, RestKind::Two, RestKind::Hang];

    /// The lowercase name used in CSV and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            RestKind::Floor => "floor",
            RestKind::Three => "three",
            RestKind::Stuck => "stuck",
            RestKind::Two => "two",
            RestKind::Hang => "hang",
        }
    }
}

/// Marks an unused slot of [`Sphere::supports`].
pub const NO_SUPPORT: u32 = u32::MAX;
/// Support id of the floor (plane `z = 0`).
pub const SUPPORT_FLOOR: u32 = u32::MAX - 1;
/// Support ids of the walls `x = 0`, `x = Lx`, `y = 0`, `y = Ly` are
/// `SUPPORT_WALL0 - k` for `k = 0..4`.
pub const SUPPORT_WALL0: u32 = u32::MAX - 2;

/// One settled sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre in micrometres; `x, y` wrapped into `[0, L)` (periodic) or inside the walls;
    /// `z >= radius`.
    pub center: Vec3,
    /// Radius in micrometres, `> 0`.
    pub radius: Real,
    /// How it came to rest.
    pub rest: RestKind,
    /// The ids of what it rests on: earlier spheres (`< own id`), [`SUPPORT_FLOOR`] or a wall
    /// id; unused slots hold [`NO_SUPPORT`].
    pub supports: [u32; 3],
    /// Sphere-sphere contacts (gap below `COORDINATION_GAP_REL` of the smaller diameter),
    /// counting later spheres that came to touch it.
    pub contacts: u16,
}

/// Surface columns per axis of side `l` for the largest diameter `d_max` (docs/model.md 5):
/// `floor(l / d_max)`, at least 1, so a column is at least `d_max` wide. The engine's
/// layer-height stop and the analysis's surface both use it.
pub fn surface_columns(l: Real, d_max: Real) -> usize {
    if d_max > 0.0 && l.is_finite() { ((l / d_max).floor() as usize).max(1) } else { 1 }
}

/// The size of a bed before it is built, from the job alone: what the memory budget
/// (`crate::budget`) sizes the engine's and the analysis's structures by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BedGeometry {
    /// Domain size along x and y, micrometres.
    pub lx: Real,
    /// Domain size along y, micrometres.
    pub ly: Real,
    /// Smallest and largest diameter that can be dropped, micrometres (`0 < d_min <= d_max`).
    pub d_min: Real,
    /// Largest diameter, micrometres.
    pub d_max: Real,
    /// The lateral boundary.
    pub boundary: Boundary,
    /// An upper bound of the spheres the job will place.
    pub spheres: u64,
    /// An upper bound of the bed's height (the top of its highest sphere), micrometres.
    pub height_um: Real,
}

/// A finished bed.
#[derive(Clone, Debug)]
pub struct Packing {
    /// Domain size along x and y, micrometres.
    pub lx: Real,
    /// Domain size along y, micrometres.
    pub ly: Real,
    /// The lateral boundary.
    pub boundary: Boundary,
    /// Spheres in drop order; `id` is the index.
    pub spheres: Vec<Sphere>,
    /// A spread bed's layer (from 1) of each sphere, in the same order (docs/model.md 7);
    /// empty for a poured bed.
    pub layers: Vec<u32>,
    /// The height of the bed's substrate in the machine's frame, micrometres: 0 for a
    /// poured bed (the floor), the last layer's substrate for a melted spread bed. Every `z`
    /// is measured from it.
    pub substrate_um: Real,
}

impl Packing {
    /// A poured bed of `spheres` over `lx x ly` (no layers, on the floor).
    pub fn new(lx: Real, ly: Real, boundary: Boundary, spheres: Vec<Sphere>) -> Self {
        Packing { lx, ly, boundary, spheres, layers: Vec::new(), substrate_um: 0.0 }
    }

    /// Largest diameter in the bed (0 for an empty bed).
    pub fn d_max(&self) -> Real {
        self.spheres.iter().map(|s| 2.0 * s.radius).fold(0.0, Real::max)
    }

    /// Number of spheres of each rest kind, in [`RestKind::ALL`] order.
    pub fn rest_counts(&self) -> [u64; 5] {
        let mut c = [0u64; 5];
        for s in &self.spheres {
            c[s.rest as usize] += 1;
        }
        c
    }
}

/// The digest of a packing, to check that two builds give the same bed bit for bit: FNV-1a
/// over, in order, the sphere count, `Lx`, `Ly` (f64 bits), then per sphere the bits of `x, y,
/// z, radius`, the rest kind's index in [`RestKind::ALL`] (one byte), the three support ids
/// and the contact count (all little-endian).
pub fn packing_digest(p: &Packing) -> u64 {
    let mut h = FNV_OFFSET;
    h = fnv1a(h, &(p.spheres.len() as u64).to_le_bytes());
    h = fnv1a(h, &p.lx.to_bits().to_le_bytes());
    h = fnv1a(h, &p.ly.to_bits().to_le_bytes());
    for s in &p.spheres {
        for x in [s.center.x, s.center.y, s.center.z, s.radius] {
            h = fnv1a(h, &x.to_bits().to_le_bytes());
        }
        let kind = RestKind::ALL.iter().position(|&k| k == s.rest).unwrap_or(usize::MAX);
        h = fnv1a(h, &[kind as u8]);
        for id in s.supports {
            h = fnv1a(h, &id.to_le_bytes());
        }
        h = fnv1a(h, &s.contacts.to_le_bytes());
    }
    h
}
