//! Degenerate cases of the event solvers, each built from explicit drops so that the
//! expected end point is known in closed form.

use crate::support::{d, drop_all, spec};
use approx::assert_abs_diff_eq;
use powderbed::packing::{RestKind, SUPPORT_FLOOR};

fn job(boundary: &str, l: f64, n: usize) -> powderbed::jobspec::JobSpec {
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
/// released at the point where a new sphere was hit). `drop_all` checks both. The lattice
/// sites are a fixed hash of the drop's index, not the seeded `TestRng`: the regression of
/// seed 1 was found with, and is pinned by, exactly this order of sites.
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

/// The drops of a v2 bed that overlapped: seed 3417152331698959, 300,000 spheres of 10 um on
/// a periodic 4000 x 4000 um bed; under engine 0.1.0 sphere 277717 settled 8 nm (8.1e-4 of
/// the contact distance) into sphere 11071. These are the 44 drops of that run whose spheres
/// settled within 30 um of the spot, in drop order: alone they reproduce it (0.1.0: one pair
/// overlapping by 3.1e-3 of the contact distance). Checked by the validator and by every
/// pair directly (the validator shares the engine's grid; this check does not).
#[test]
fn drops_of_the_overlapping_v2_bed_keep_every_invariant() {
    let j = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":4000,"y_um":4000},
            "particles":44}"#,
    );
    let drops: Vec<_> = OVERLAP_3417152331698959.iter().map(|&(x, y)| d(10.0, x, y)).collect();
    let p = drop_all(&j, 3417152331698959, &drops);
    for (i, a) in p.spheres.iter().enumerate() {
        for (k, b) in p.spheres[..i].iter().enumerate() {
            let image = |t: f64| t - 4000.0 * (t / 4000.0).round();
            let v = a.center - b.center;
            let dist = (image(v.x).powi(2) + image(v.y).powi(2) + v.z.powi(2)).sqrt();
            assert!(dist >= 10.0 * (1.0 - 1e-9), "sphere {i} overlaps {k}: distance {dist}");
        }
    }
}

/// Drop positions (x, y) in micrometres, in order, of `drops_of_the_overlapping_v2_bed_...`.
const OVERLAP_3417152331698959: [(f64, f64); 44] = [
    (3803.3060057253833, 74.2309363898368),
    (3823.5826998365055, 70.59287701950234),
    (3807.296609909906, 107.11861966015768),
    (3802.412813113143, 80.19225805659414),
    (3782.2069618890832, 89.94454621466419),
    (3802.0289167701485, 80.30115991963393),
    (3801.0950279019216, 110.45400963974616),
    (3813.1891585535964, 110.47998521537127),
    (3794.123358822179, 85.89139488574959),
    (3785.7200984671017, 107.81018112454844),
    (3814.921133826323, 57.80074408939484),
    (3803.160754993488, 78.48095426485813),
    (3820.610624359562, 82.51766198363386),
    (3828.6113899532324, 108.14883644151996),
    (3824.0945155365785, 79.89613902951653),
    (3793.6139897441303, 62.56985406232918),
    (3826.643426174787, 101.35415741456688),
    (3781.234985776003, 113.28042898814638),
    (3824.932788585694, 93.09106701266589),
    (3818.425394285579, 114.33596740133333),
    (3785.8231656672388, 89.36229376009442),
    (3804.359891189292, 63.33568722125493),
    (3786.751117430904, 93.29013367711481),
    (3811.605531156399, 112.98489366354936),
    (3793.070447050031, 87.04964606955468),
    (3806.353574219829, 59.16809063569106),
    (3805.334671618171, 78.35057068397776),
    (3823.7779854524, 102.47149033764336),
    (3816.9520904109268, 108.52018816352427),
    (3807.8309066808533, 76.77860422819992),
    (3793.8379349679967, 84.9810738315302),
    (3785.4170829759128, 81.26327164231651),
    (3779.16038200417, 94.32298560130326),
    (3800.3900407109377, 92.29219079250672),
    (3830.5143575799, 97.8873342491835),
    (3766.860327331137, 80.59046416304571),
    (3818.7646931473064, 121.39498357215616),
    (3805.408350020566, 68.34719140592371),
    (3829.071270129447, 80.91784749088626),
    (3818.8505002999464, 108.19314163358928),
    (3803.970440417376, 96.45282690500912),
    (3812.1901403151483, 63.74553714386444),
    (3828.7431643290806, 90.0921170901965),
    (3802.263006672425, 88.86286100584772),
];
