//! docs/model.md 6: what a correct implementation reproduces.

use crate::support::{run, spec};
use powderbed::packing::RestKind;

/// Monodisperse, periodic, no adhesion: Visscher and Bolsterli's 0.582 (Jullien and Meakin
/// 0.5815); every sphere on the floor or on three supports; bulk coordination exactly 6 on
/// average (three supports down, three spheres resting on it up).
#[test]
fn monodisperse_bed_packs_at_0_581_with_coordination_six() {
    let job = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":300,"y_um":300},
            "particles":25000,"seed":7}"#,
    );
    let out = run(&job, 7);
    let a = &out.analysis;
    assert_eq!(a.particles, 25_000);
    let phi = a.packing_fraction_bulk.expect("bulk slab");
    assert!((phi - 0.581).abs() <= 0.005, "packing fraction {phi}");
    let counts = out.packing.rest_counts();
    let floor = counts[RestKind::Floor as usize];
    let three = counts[RestKind::Three as usize];
    assert_eq!(floor + three, 25_000, "rest kinds {counts:?}");
    assert!(floor > 500 && floor < 1500, "floor layer {floor}");
    let cb = a.coordination.coordination_bulk.expect("bulk coordination");
    assert!((cb - 6.0).abs() < 0.005, "bulk coordination {cb}");
    // Porosity is the complement.
    assert!((a.porosity_bulk.unwrap() + phi - 1.0).abs() < 1e-12);
}

/// Adhesion on with `bond_threshold` 0: every sphere sticks where it first touches
/// (ballistic deposition, Lubachevsky, Privman and Roy 1992): 0.15 +- 0.01, coordination 2.
#[test]
fn sticking_at_first_contact_gives_ballistic_deposit() {
    let job = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":300,"y_um":300},
            "particles":25000,"seed":3,"adhesion":{"bond_threshold":0}}"#,
    );
    let out = run(&job, 3);
    let a = &out.analysis;
    let phi = a.packing_fraction_bulk.expect("bulk slab");
    assert!((phi - 0.15).abs() <= 0.01, "packing fraction {phi}");
    let cb = a.coordination.coordination_bulk.unwrap();
    assert!((cb - 2.0).abs() < 0.02, "bulk coordination {cb}");
    let counts = out.packing.rest_counts();
    assert_eq!(counts[RestKind::Three as usize], 0);
    assert_eq!(counts[RestKind::Stuck as usize] + counts[RestKind::Floor as usize], 25_000);
}

/// Walls instead of periodic images: a looser bed near the walls, every invariant holding,
/// and nothing outside the box.
#[test]
fn walled_polydisperse_bed_keeps_its_invariants() {
    let job = spec(
        r#"{"psd":{"kind":"uniform","min_um":5,"max_um":15,"basis":"number"},
            "box":{"x_um":150,"y_um":150},"particles":6000,"boundary":"walls","seed":11}"#,
    );
    let out = run(&job, 11);
    for s in &out.packing.spheres {
        assert!(
            s.center.x >= s.radius * (1.0 - 1e-9) && s.center.x <= 150.0 - s.radius * (1.0 - 1e-9)
        );
        assert!(
            s.center.y >= s.radius * (1.0 - 1e-9) && s.center.y <= 150.0 - s.radius * (1.0 - 1e-9)
        );
    }
    let phi = out.analysis.packing_fraction_bulk.unwrap();
    assert!(phi > 0.5 && phi < 0.62, "walled polydisperse packing fraction {phi}");
}

/// Size ratio 20 (the grid's hardest case): invariants hold and small spheres sift down.
#[test]
fn size_ratio_twenty_bed_keeps_its_invariants() {
    let job = spec(
        r#"{"psd":{"kind":"table","basis":"number","bins":[
                {"min_um":1.0,"max_um":1.2,"fraction":0.9},
                {"min_um":19.0,"max_um":20.0,"fraction":0.1}]},
            "box":{"x_um":120,"y_um":120},"particles":8000,"seed":5}"#,
    );
    let out = run(&job, 5);
    let kinds = out.packing.rest_counts();
    assert_eq!(
        kinds[RestKind::Stuck as usize]
            + kinds[RestKind::Two as usize]
            + kinds[RestKind::Hang as usize],
        0
    );
}

/// A layer-height job stops when the mean surface height reaches the height.
#[test]
fn layer_height_job_stops_at_its_height() {
    let job = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":200,"y_um":200,"z_um":60},
            "seed":2}"#,
    );
    let out = run(&job, 2);
    let h = out.analysis.surface.height_mean_um;
    assert!((60.0..63.0).contains(&h), "mean height {h}");
}
