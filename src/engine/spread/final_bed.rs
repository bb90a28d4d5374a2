//! The final bed of a spread job (docs/model.md 7.2): the spheres still in it, renumbered.

use super::DropState;
use crate::engine::EngineError;
use crate::engine::bed::{SPHERES, touching};
use crate::engine::grid::HGrid;
use crate::jobspec::JobSpec;
use crate::math::Real;
use crate::memory;
use crate::packing::{Boundary, Packing, SUPPORT_WALL0, Sphere};

/// The final bed (docs/model.md 7.2): every sphere still in it, in drop order, with its
/// supports renumbered, its contacts counted afresh and its layer.
pub(super) fn final_bed(
    spec: &JobSpec,
    spheres: Vec<Sphere>,
    state: &[DropState],
) -> Result<Packing, EngineError> {
    let mut index = vec![u32::MAX; spheres.len()];
    let mut kept = Vec::new();
    let mut layer_of = Vec::new();
    for (i, (s, st)) in spheres.iter().zip(state).enumerate() {
        if !st.gone {
            index[i] = kept.len() as u32;
            memory::reserve(&mut kept, 1, SPHERES)?;
            kept.push(*s);
            layer_of.push(st.layer);
        }
    }
    for s in &mut kept {
        for k in &mut s.supports {
            if *k < SUPPORT_WALL0 - 3 {
                *k = index[*k as usize];
            }
        }
        s.contacts = 0;
    }
    let (d_min, d_max) = (spec.psd.d_min(), spec.psd.d_max());
    let periodic = spec.boundary == Boundary::Periodic;
    let mut grid = HGrid::new(spec.lx_um, spec.ly_um, d_min, d_max, periodic, kept.len() as u64);
    let periods =
        if periodic { (spec.lx_um, spec.ly_um) } else { (Real::INFINITY, Real::INFINITY) };
    for i in 0..kept.len() {
        let (c, r) = (kept[i].center, kept[i].radius);
        let near = touching(&grid, c, r, periods);
        for &j in &near {
            kept[j as usize].contacts = kept[j as usize].contacts.saturating_add(1);
        }
        kept[i].contacts = near.len().min(u16::MAX as usize) as u16;
        grid.insert(i as u32, c, r)?;
    }
    let mut packing = Packing::new(spec.lx_um, spec.ly_um, spec.boundary, kept);
    packing.layers = layer_of;
    Ok(packing)
}
