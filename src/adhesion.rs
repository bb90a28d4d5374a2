//! Van der Waals adhesion between two spheres and the Bond number of a contact
//! (docs/model.md 3.3; the paper's section 1 after its refs 7, 10).

use crate::jobspec::Adhesion;
use crate::math::{GRAVITY, Real, UM};

/// Attractive force between spheres of radii `ri`, `rj` (metres) at surface gap `h` (metres),
/// in newtons:
/// `F = Ha/6 * 64 Ri^3 Rj^3 (h + Ri + Rj) / ((h^2 + 2 Ri h + 2 Rj h)^2 (h^2 + 2 Ri h + 2 Rj h + 4 Ri Rj)^2)`.
pub fn vdw_force_sphere_sphere(hamaker_j: Real, ri: Real, rj: Real, h: Real) -> Real {
    let s = h * h + 2.0 * ri * h + 2.0 * rj * h;
    let t = s + 4.0 * ri * rj;
    hamaker_j / 6.0 * 64.0 * (ri * ri * ri) * (rj * rj * rj) * (h + ri + rj) / (s * s * t * t)
}

/// Precomputed adhesion of one job: Bond numbers of sphere-sphere contacts.
#[derive(Clone, Copy, Debug)]
pub struct BondModel {
    hamaker_j: Real,
    gap_m: Real,
    density: Real,
}

impl BondModel {
    pub fn new(a: &Adhesion) -> Self {
        Self { hamaker_j: a.hamaker_j, gap_m: a.gap_nm * 1e-9, density: a.density_kg_m3 }
    }

    /// Bond number `Bo = F / (m g)` of a falling sphere of radius `r_um` touching a settled
    /// sphere of radius `big_r_um` (both micrometres); `m = 4/3 pi r^3 rho`.
    pub fn bond_number(&self, r_um: Real, big_r_um: Real) -> Real {
        let r = r_um * UM;
        let big_r = big_r_um * UM;
        let f = vdw_force_sphere_sphere(self.hamaker_j, r, big_r, self.gap_m);
        let m = 4.0 / 3.0 * std::f64::consts::PI * r * r * r * self.density;
        f / (m * GRAVITY)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_tends_to_derjaguin_limit_for_small_gaps() {
        let (ri, rj, h) = (5e-6, 3e-6, 1e-10);
        let exact = vdw_force_sphere_sphere(1e-19, ri, rj, h);
        let limit = 1e-19 * ri * rj / (6.0 * h * h * (ri + rj));
        assert!((exact / limit - 1.0).abs() < 1e-3, "{exact} vs {limit}");
    }

    #[test]
    fn bond_number_of_fine_steel_particle_is_large() {
        // 5 um steel spheres, Ha 1e-19 J, 20 nm: F ~ Ha R/(12 h^2) * ... >> weight.
        let b = BondModel::new(&Adhesion {
            hamaker_j: 1e-19,
            gap_nm: 20.0,
            density_kg_m3: 8000.0,
            bond_threshold: 1.0,
        });
        let bo = b.bond_number(2.5, 2.5);
        let f = vdw_force_sphere_sphere(1e-19, 2.5e-6, 2.5e-6, 20e-9);
        let w = 4.0 / 3.0 * std::f64::consts::PI * (2.5e-6f64).powi(3) * 8000.0 * 9.81;
        assert!((bo - f / w).abs() < 1e-9 * bo);
        assert!(bo > 1.0);
    }
}
