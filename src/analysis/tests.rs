//! Whole-analysis tests on beds built by hand: a simple cubic lattice whose every figure is
//! known in closed form, and single spheres placed on the periodic seam.

use super::*;
use crate::math::Vec3;
use crate::packing::{NO_SUPPORT, Sphere};
use approx::assert_relative_eq;
use std::f64::consts::PI;

fn sphere(x: f64, y: f64, z: f64, r: f64, contacts: u16) -> Sphere {
    Sphere {
        center: Vec3::new(x, y, z),
        radius: r,
        rest: if z == r { RestKind::Floor } else { RestKind::Three },
        supports: [NO_SUPPORT; 3],
        contacts,
    }
}

/// Touching spheres of radius 0.5 at `(i + 0.5, j + 0.5, k + 0.5)` in a periodic 10 x 10 box,
/// 10 layers. Contacts as the lattice has them: 4 in-plane (periodic) plus one above and one
/// below, so 5 in the bottom and top layers and 6 elsewhere.
fn cubic_lattice() -> Packing {
    let mut spheres = Vec::new();
    for k in 0..10 {
        for j in 0..10 {
            for i in 0..10 {
                let c = if k == 0 || k == 9 { 5 } else { 6 };
                spheres.push(sphere(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5, 0.5, c));
            }
        }
    }
    Packing::new(10.0, 10.0, Boundary::Periodic, spheres)
}

#[test]
fn lattice_surface_is_flat_at_ten() {
    let a = analyse(&cubic_lattice(), &AnalysisParams::default());
    assert_eq!((a.surface.columns_x, a.surface.columns_y), (10, 10));
    assert_eq!(a.surface.height_mean_um, 10.0);
    assert_eq!(a.surface.roughness_um, 0.0);
    assert_eq!(a.particles, 1000);
    assert_eq!((a.d_max_um, a.d_min_um), (1.0, 1.0));
    assert_eq!(a.sizes.d_mean_number_um, 1.0);
    assert_eq!(a.sizes.d_mean_volume_um, 1.0);
}

#[test]
fn lattice_bulk_and_apparent_packing_fraction_is_pi_over_six() {
    let a = analyse(&cubic_lattice(), &AnalysisParams::default());
    assert_eq!(a.bulk_slab_um, Some([2.0, 8.0]));
    assert_relative_eq!(a.packing_fraction_bulk.unwrap(), PI / 6.0, max_relative = 1e-12);
    assert_relative_eq!(a.porosity_bulk.unwrap(), 1.0 - PI / 6.0, max_relative = 1e-12);
    assert_relative_eq!(a.porosity_apparent.unwrap(), 1.0 - PI / 6.0, max_relative = 1e-12);
}

#[test]
fn lattice_segments_are_pi_over_six_for_integer_edges() {
    for edge in [1.0, 2.0, 4.0, 5.0] {
        let params = AnalysisParams { segment_um: Some(edge), ..Default::default() };
        let s = analyse(&cubic_lattice(), &params).segments;
        let n = (10.0 / edge) as usize;
        assert_eq!((s.nx, s.ny, s.nz), (n, n, n));
        assert_eq!(s.porosity.len(), n * n * n);
        for p in &s.porosity {
            assert_relative_eq!(*p, 1.0 - PI / 6.0, max_relative = 1e-12);
        }
        assert_relative_eq!(s.mean_porosity.unwrap(), 1.0 - PI / 6.0, max_relative = 1e-12);
        assert_eq!(s.profile_x.len(), n);
        assert_eq!(s.profile_x[n - 1].x_hi_um, n as f64 * edge);
        assert_relative_eq!(s.profile_x[0].porosity, 1.0 - PI / 6.0, max_relative = 1e-12);
    }
    // The default edge, 4 d_max = 4: two whole cubes per axis, the rest left out.
    let s = analyse(&cubic_lattice(), &AnalysisParams::default()).segments;
    assert_eq!((s.edge_um, s.nx, s.ny, s.nz), (4.0, 2, 2, 2));
    assert_eq!(s.profile_iy, Some(1));
}

#[test]
fn an_edge_taller_than_the_layer_gives_an_empty_grid() {
    let params = AnalysisParams { segment_um: Some(11.0), ..Default::default() };
    let s = analyse(&cubic_lattice(), &params).segments;
    assert_eq!(s.nz, 0);
    assert!(s.porosity.is_empty() && s.profile_x.is_empty());
    assert_eq!(s.mean_porosity, None);
    let json = serde_json::to_value(&s).unwrap();
    assert!(json["mean_porosity"].is_null());
}

#[test]
fn lattice_z_profile_integrates_to_the_sphere_volume() {
    let p = cubic_lattice();
    let params = AnalysisParams { bin_um: Some(0.3), ..Default::default() };
    let a = analyse(&p, &params);
    assert_eq!(a.profile_z.len(), 34);
    let last = a.profile_z.last().unwrap();
    assert_eq!(last.z_hi_um, 10.0);
    assert_relative_eq!(last.z_hi_um - last.z_lo_um, 0.1, max_relative = 1e-12);
    let solid: f64 =
        a.profile_z.iter().map(|b| (1.0 - b.porosity) * 100.0 * (b.z_hi_um - b.z_lo_um)).sum();
    assert_relative_eq!(solid, 1000.0 * ball_volume(0.5), max_relative = 1e-12);
    // Default bins, d_max / 4: the lattice's layer repeats every four bins.
    let a = analyse(&p, &AnalysisParams::default());
    assert_eq!(a.bin_um, 0.25);
    assert_eq!(a.profile_z.len(), 40);
    assert_relative_eq!(a.profile_z[1].porosity, a.profile_z[5].porosity, max_relative = 1e-12);
    assert_relative_eq!(a.profile_z[0].porosity, a.profile_z[3].porosity, max_relative = 1e-12);
}

#[test]
fn lattice_x_profile_is_periodic_and_averages_to_the_apparent_porosity() {
    let a = analyse(&cubic_lattice(), &AnalysisParams::default());
    assert_eq!(a.profile_x.len(), 40);
    let mean = a.profile_x.iter().map(|b| b.porosity * (b.x_hi_um - b.x_lo_um)).sum::<f64>() / 10.0;
    assert_relative_eq!(mean, a.porosity_apparent.unwrap(), max_relative = 1e-12);
    assert_relative_eq!(a.profile_x[0].porosity, a.profile_x[39].porosity, max_relative = 1e-12);
}

#[test]
fn a_sphere_on_the_periodic_seam_contributes_its_whole_volume_to_the_x_profile() {
    let r = 0.8;
    for x in [0.3, 9.9, 0.0] {
        let p = Packing::new(10.0, 10.0, Boundary::Periodic, vec![sphere(x, 5.0, 1.0, r, 0)]);
        // A layer top of 2 covers the whole sphere.
        let mut px = profile_x::ProfileX::new(&p, 0.5, 2.0).unwrap();
        px.add(&p.spheres[0]);
        let profile = px.finish().unwrap();
        let solid: f64 =
            profile.iter().map(|b| (1.0 - b.porosity) * (b.x_hi_um - b.x_lo_um) * 10.0 * 2.0).sum();
        assert_relative_eq!(solid, ball_volume(r), max_relative = 1e-12);
        let filled = |b: &&XBin| b.porosity < 1.0;
        let far = profile.iter().filter(|b| b.x_lo_um >= 9.0).filter(filled).count();
        let near = profile.iter().filter(|b| b.x_hi_um <= 1.0).filter(filled).count();
        assert!(far > 0 && near > 0, "x = {x}: both sides of the seam filled");
    }
}

/// A deterministic scatter of spheres (overlaps do not matter to the volume
/// bookkeeping): the x profile, which clips the spheres crossing `H` with the two-plane
/// formula, must average to the apparent porosity from the independent z-slab kernel.
#[test]
fn the_x_profile_clipped_at_h_averages_to_the_apparent_porosity() {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut u = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let spheres = (0..400)
        .map(|_| {
            let r = 0.3 + 0.4 * u();
            sphere(12.0 * u(), 12.0 * u(), r + 6.0 * u(), r, 0)
        })
        .collect();
    let p = Packing::new(12.0, 12.0, Boundary::Periodic, spheres);
    let params = AnalysisParams { bin_um: Some(0.7), ..Default::default() };
    let a = analyse(&p, &params);
    let h = a.surface.height_mean_um;
    assert!(p.spheres.iter().any(|s| s.center.z - s.radius < h && s.center.z + s.radius > h));
    let last = a.profile_x.last().unwrap();
    assert_relative_eq!(last.x_hi_um - last.x_lo_um, 12.0 - 17.0 * 0.7, max_relative = 1e-9);
    let mean = a.profile_x.iter().map(|b| b.porosity * (b.x_hi_um - b.x_lo_um)).sum::<f64>() / 12.0;
    assert_relative_eq!(mean, a.porosity_apparent.unwrap(), max_relative = 1e-12);
}

#[test]
fn lattice_coordination_comes_from_the_contact_counts() {
    let a = analyse(&cubic_lattice(), &AnalysisParams::default());
    // Bulk slab [2, 8] holds the centres of layers 2..=7: all 6 contacts.
    assert_eq!(a.coordination.coordination_bulk, Some(6.0));
    assert_eq!(a.coordination.coordination_histogram_bulk, vec![0, 0, 0, 0, 0, 0, 600]);
    assert_relative_eq!(a.coordination.coordination_mean, (800.0 * 6.0 + 200.0 * 5.0) / 1000.0);
    assert_eq!(a.rest_counts.floor, 100);
    assert_eq!(a.rest_counts.three, 900);
    assert_eq!(a.rest_counts.stuck + a.rest_counts.two + a.rest_counts.hang, 0);
}

#[test]
fn an_empty_bed_has_no_figures_but_does_not_fail() {
    let p = Packing::new(10.0, 10.0, Boundary::Walls, Vec::new());
    let a = analyse(&p, &AnalysisParams::default());
    assert_eq!(a.particles, 0);
    assert_eq!(a.surface.height_mean_um, 0.0);
    assert_eq!(a.porosity_bulk, None);
    assert_eq!(a.porosity_apparent, None);
    assert!(a.profile_z.is_empty() && a.profile_x.is_empty());
    assert_eq!(a.segments.mean_porosity, None);
    assert_eq!(a.coordination.coordination_bulk, None);
    serde_json::to_string(&a).unwrap();
}

#[test]
fn the_json_names_are_the_public_ones() {
    let a = analyse(&cubic_lattice(), &AnalysisParams::default());
    let v = serde_json::to_value(&a).unwrap();
    for key in [
        "particles",
        "boundary",
        "box_um",
        "d_max_um",
        "d_min_um",
        "d_mean_number_um",
        "d_mean_volume_um",
        "surface",
        "bulk_slab_um",
        "porosity_bulk",
        "packing_fraction_bulk",
        "porosity_apparent",
        "bin_um",
        "profile_z",
        "profile_x",
        "segments",
        "coordination_mean",
        "coordination_bulk",
        "coordination_histogram_bulk",
        "rest_counts",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["boundary"], "periodic");
    assert_eq!(v["rest_counts"]["floor"], 100);
    assert_eq!(v["surface"]["roughness_um"], 0.0);
    assert!(v["profile_z"][0]["z_lo_um"].is_number());
    assert!(v["segments"]["profile_x"][0]["x_hi_um"].is_number());
}

#[test]
fn with_walls_the_x_profile_needs_no_images() {
    let mut p = cubic_lattice();
    p.boundary = Boundary::Walls;
    let a = analyse(&p, &AnalysisParams::default());
    let periodic = analyse(&cubic_lattice(), &AnalysisParams::default());
    for (w, q) in a.profile_x.iter().zip(&periodic.profile_x) {
        assert_relative_eq!(w.porosity, q.porosity, max_relative = 1e-12);
    }
    assert_eq!(a.boundary, Boundary::Walls);
}
