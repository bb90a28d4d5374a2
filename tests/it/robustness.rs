//! Beds that exercise the rarer paths: adhesion strong enough to hold spheres below the
//! equator (rest kinds `two` and `hang`), walls with adhesion, broad distributions. Each
//! must keep every invariant and end every descent with a valid motion.

use crate::support::{run, spec};
use powderbed::packing::RestKind;

/// A sticking threshold above one: spheres slide on past contacts that cannot hold them,
/// hang under spheres and rest on two supports held by adhesion.
#[test]
fn strong_adhesion_with_a_high_threshold_hangs_and_rests_on_two() {
    let job = spec(
        r#"{"psd":{"kind":"lognormal","median_um":7.9,"sigma":0.5,"min_um":1,"max_um":16},
            "box":{"x_um":150,"y_um":150},"particles":12000,"seed":8,
            "adhesion":{"gap_nm":60,"density_kg_m3":7950,"bond_threshold":2}}"#,
    );
    let out = run(&job, 8);
    let k = out.packing.rest_counts();
    assert!(k[RestKind::Two as usize] > 0, "no two-support rests: {k:?}");
    assert!(k[RestKind::Hang as usize] > 0, "no hanging spheres: {k:?}");
    assert!(k[RestKind::Stuck as usize] > 0, "nothing stuck: {k:?}");
    // Adhesion loosens the bed well below the frictionless 0.58.
    let phi = out.analysis.packing_fraction_bulk.unwrap();
    assert!(phi < 0.55, "packing fraction {phi}");
}

#[test]
fn walls_with_adhesion_and_a_broad_distribution() {
    for seed in 1..=3 {
        let job = spec(&format!(
            r#"{{"psd":{{"kind":"uniform","min_um":2,"max_um":20,"basis":"number"}},
                "box":{{"x_um":120,"y_um":90}},"particles":5000,"boundary":"walls","seed":{seed},
                "adhesion":{{"gap_nm":40,"bond_threshold":1.5}}}}"#
        ));
        let out = run(&job, seed);
        // Adhesion acted: some spheres stuck where they first touched.
        let k = out.packing.rest_counts();
        assert!(k[RestKind::Stuck as usize] > 0, "seed {seed}: nothing stuck: {k:?}");
        // Every centre keeps its radius from each wall (the walls' contact rule).
        for (i, s) in out.packing.spheres.iter().enumerate() {
            let r = s.radius * (1.0 - 1e-9);
            let (x, y) = (s.center.x, s.center.y);
            assert!(
                x >= r && x <= 120.0 - r && y >= r && y <= 90.0 - r,
                "seed {seed}: sphere {i} (r {}) at ({x}, {y}) crosses a wall",
                s.radius
            );
        }
    }
}

#[test]
fn many_small_periodic_beds_with_different_seeds_stay_valid() {
    let job = spec(
        r#"{"psd":{"kind":"normal","mean_um":10,"std_um":3,"min_um":4,"max_um":16},
            "box":{"x_um":70,"y_um":70},"particles":1500}"#,
    );
    for seed in 0..20 {
        let out = run(&job, seed);
        let k = out.packing.rest_counts();
        assert_eq!(k[RestKind::Floor as usize] + k[RestKind::Three as usize], 1500);
    }
}
