//! What the engine's structures of one deposition occupy at their peak, estimated from the
//! bed's geometry alone (before anything is allocated), for the job's memory budget
//! (`crate::budget`). Each figure is an upper bound of the resident heap the structure holds
//! (spare capacity that is never written takes no memory), and is kept true when the
//! structures change: the budget's tests compare it with the measured peak of real runs.

use super::{grid, surface};
use crate::packing::{BedGeometry, Sphere};

/// Peak heap bytes of the engine's structures, by structure.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EngineFootprint {
    /// The sphere records (`Sphere`, in drop order), which become the packing, and their
    /// contact counts while the bed grows (2 bytes a sphere).
    pub spheres: u64,
    /// The neighbour grid's columns (what the box drives).
    pub grid: u64,
    /// The neighbour grid's copies of the spheres (what the count drives).
    pub grid_entries: u64,
    /// The running surface (the layer-height stop).
    pub surface: u64,
}

/// The footprint of depositing `bed`.
pub fn footprint(bed: &BedGeometry) -> EngineFootprint {
    // The sphere vector is reserved for the job's count (its spare capacity is never
    // written, so it is not resident).
    let spheres =
        bed.spheres as f64 * (std::mem::size_of::<Sphere>() + std::mem::size_of::<u16>()) as f64;
    let (grid, grid_entries) =
        grid::footprint_bytes(bed.lx, bed.ly, bed.d_min, bed.d_max, bed.spheres);
    let surface = surface::footprint_bytes(bed.lx, bed.ly, bed.d_max, bed.spheres);
    EngineFootprint {
        spheres: saturate(spheres),
        grid: saturate(grid),
        grid_entries: saturate(grid_entries),
        surface: saturate(surface),
    }
}

/// `x` as bytes, saturating (a bed too large to count is too large to run).
pub(crate) fn saturate(x: f64) -> u64 {
    if x.is_finite() && x < u64::MAX as f64 { x.ceil() as u64 } else { u64::MAX }
}
