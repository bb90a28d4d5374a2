//! Degenerate cases of the event solvers, each built from explicit drops so that the
//! expected end point is known in closed form.

use crate::support::{d, drop_all, spec};
use approx::assert_abs_diff_eq;
use powderbed::packing::{RestKind, SUPPORT_FLOOR};

fn job(boundary: &str, l: f64, n: usize) -> powderbed::spec::JobSpec {
    spec(&format!(
        r#"{{"psd":{{"kind":"monodisperse","diameter_um":2}},"box":{{"x_um":{l},"y_um":{l}}},
            "particles":{n},"boundary":"{boundary}","seed":1}}"#
    ))
}

fn dist_h(a: &powderbed::packing::Sphere, b: &powderbed::packing::Sphere) -> f64 {
    ((a.center.x - b.center.x).powi(2) + (a.center.y - b.center.y).powi(2)).sqrt()
}

/// Dropped dead on top of a floor sphere: the slide azimuth is drawn (docs/model.md 2), the
/// sphere slides off and lands on the floor touching it; another seed, another azimuth.
#[test]
fn hit_dead_on_top_slides_off_in_a_drawn_direction() {
    let j = job("periodic", 40.0, 2);
    let drops = [d(2.0, 20.0, 20.0), d(2.0, 20.0, 20.0)];
    let a = drop_all(&j, 1, &drops);
    let b = drop_all(&j, 2, &drops);
    for p in [&a, &b] {
        let s = &p.spheres[1];
        assert_eq!(s.rest, RestKind::Floor);
        assert_abs_diff_eq!(s.center.z, 1.0, epsilon = 1e-12);
        // Left the top at the equator, at z = 1 = floor height: touching, 2 apart.
        assert_abs_diff_eq!(dist_h(s, &p.spheres[0]), 2.0, epsilon = 1e-9);
        assert_eq!(s.contacts, 1);
    }
    assert_ne!(a.spheres[1].center, b.spheres[1].center, "azimuth ignores the seed");
}

/// Sliding on a large sphere: tangential departure at the equator, then free fall straight
/// down: the horizontal offset stays exactly `D = R + r`.
#[test]
fn departure_at_the_equator_keeps_the_horizontal_offset() {
    let j = job("periodic", 60.0, 2);
    let p = drop_all(&j, 1, &[d(10.0, 30.0, 30.0), d(2.0, 32.0, 30.5)]);
    let (m, s) = (&p.spheres[0], &p.spheres[1]);
    assert_eq!(s.rest, RestKind::Floor);
    assert_abs_diff_eq!(dist_h(s, m), 6.0, epsilon = 1e-9);
    // It left in the vertical plane through the drop point and M's centre.
    let ang_drop = (0.5f64).atan2(2.0);
    let ang = (s.center.y - 30.0).atan2(s.center.x - 30.0);
    assert_abs_diff_eq!(ang, ang_drop, epsilon = 1e-12);
    assert_eq!(s.contacts, 0, "after the fall it no longer touches M");
}

/// Two supports at the same height with a gap between them: the sphere lands on both at
/// once, rolls on their circle, leaves both together where the circle crosses their
/// height, and falls to the floor at a point known in closed form.
#[test]
fn two_supports_at_the_same_height_release_together() {
    let j = job("periodic", 40.0, 3);
    // Centres 2.5 apart on the floor (z = 1); drop between them, off the axis.
    let p = drop_all(&j, 1, &[d(2.0, 18.75, 20.0), d(2.0, 21.25, 20.0), d(2.0, 20.0, 20.3)]);
    let s = &p.spheres[2];
    assert_eq!(s.rest, RestKind::Floor);
    // Circle in the plane x = 20 around (20, 20, 1), radius sqrt(2^2 - 1.25^2); the reactions
    // vanish together at its equator z = 1, y = 20 + radius, which is on the floor.
    let rho = (4.0f64 - 1.25 * 1.25).sqrt();
    assert_abs_diff_eq!(s.center.x, 20.0, epsilon = 1e-9);
    assert_abs_diff_eq!(s.center.y, 20.0 + rho, epsilon = 1e-9);
    assert_abs_diff_eq!(s.center.z, 1.0, epsilon = 1e-9);
    assert_eq!(s.contacts, 2);
}

/// A sphere dropped into a gap exactly its size between two spheres grazes both and falls
/// through to the floor, touching both.
#[test]
fn sphere_falls_through_a_gap_exactly_its_size() {
    let j = job("periodic", 40.0, 3);
    // Centres 4 apart: the surfaces leave a gap of exactly 2 = the falling diameter.
    let p = drop_all(&j, 1, &[d(2.0, 18.0, 20.0), d(2.0, 22.0, 20.0), d(2.0, 20.0, 20.0)]);
    let s = &p.spheres[2];
    assert_eq!(s.rest, RestKind::Floor);
    assert_eq!(s.supports[0], SUPPORT_FLOOR);
    assert_abs_diff_eq!(s.center.x, 20.0, epsilon = 1e-12);
    assert_abs_diff_eq!(s.center.z, 1.0, epsilon = 1e-12);
    assert_eq!(s.contacts, 2);
    assert_eq!(p.spheres[0].contacts, 1);
}

/// A path across the periodic seam: the settled sphere sits at x = 0.5, the falling one is
/// dropped at x = L - 0.5 and meets it through the boundary; it ends wrapped into the domain
/// and touching it by the minimum image.
#[test]
fn path_crossing_the_periodic_seam() {
    let l = 30.0;
    let j = job("periodic", l, 2);
    let p = drop_all(&j, 1, &[d(6.0, 0.5, 15.0), d(2.0, l - 0.5, 15.2)]);
    let (m, s) = (&p.spheres[0], &p.spheres[1]);
    assert!((0.0..l).contains(&s.center.x));
    assert_eq!(s.rest, RestKind::Floor);
    let mut dx = s.center.x - m.center.x;
    dx -= l * (dx / l).round();
    let dy = s.center.y - m.center.y;
    // Left M at its equator (z = 3), fell to z = 1: horizontal offset 4, on the -x side.
    assert_abs_diff_eq!((dx * dx + dy * dy).sqrt(), 4.0, epsilon = 1e-9);
    assert!(dx < 0.0, "it slid away from M across the seam, dx = {dx}");
    assert!(s.center.x > l / 2.0, "wrapped to the far side, x = {}", s.center.x);
}

/// A wall contact: sliding off a sphere towards the wall at x = 0, the falling sphere meets
/// the wall, rolls along the circle where M's contact surface meets the wall's plane of
/// centres, and ends on the floor touching the wall.
#[test]
fn wall_contact_guides_the_sphere_down() {
    let j = job("walls", 30.0, 2);
    let p = drop_all(&j, 1, &[d(2.0, 2.5, 15.0), d(2.0, 2.0, 15.3)]);
    let s = &p.spheres[1];
    assert_eq!(s.rest, RestKind::Floor);
    assert_abs_diff_eq!(s.center.x, 1.0, epsilon = 1e-9);
    assert_abs_diff_eq!(s.center.z, 1.0, epsilon = 1e-12);
    // It rolled along the wall away from M's top: on the +y side, and clear of M.
    assert!(s.center.y > 15.3);
    let m = &p.spheres[0];
    let dist = ((s.center - m.center).norm() - 2.0) / 2.0;
    assert!(dist >= -1e-9, "overlap {dist}");
}

/// Drops on a square lattice of spacing `d` (or at a few fixed points): floor spheres touch
/// exactly, so later spheres meet several spheres at once, graze others, and balance on
/// tops. Regression: before 0.2.0 these beds overlapped (seed 1: sphere 146 passed 2.3 um
/// into sphere 127; a contact grazed at an event point was never put into `C`) and ended
/// descents without a valid motion (seeds 5 and 13 of the five-point drops: a support
/// released at the point where a new sphere was hit). `drop_all` checks both.
#[test]
fn lattice_drops_keep_every_invariant() {
    let j = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":80,"y_um":80},
            "particles":2000}"#,
    );
    for (step, n) in [(10.0, 2000), (5.0, 1000), (20.0, 1000)] {
        let m = (80.0 / step) as u64;
        let drops: Vec<_> = (0..n as u64)
            .map(|i| {
                let h = i.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 40;
                d(10.0, (h % m) as f64 * step, ((h / m) % m) as f64 * step)
            })
            .collect();
        for seed in 1..=4 {
            let p = drop_all(&j, seed, &drops);
            assert_eq!(p.spheres.len(), n);
        }
    }
    let pts = [(20.0, 20.0), (40.0, 20.0), (30.0, 37.0), (60.0, 60.0), (61.0, 60.0)];
    let drops: Vec<_> = (0..200).map(|i| d(10.0, pts[i % 5].0, pts[i % 5].1)).collect();
    for seed in [5, 12, 13] {
        drop_all(&j, seed, &drops);
    }
}
