//! The spread engine's tests: every layer's invariants and blade, thread counts, the gap's
//! recurrence, the particles cap, and the release loop on hand-built beds.

use super::releases::Releases;
use super::*;
use crate::adhesion::BondModel;
use crate::engine::NoObserver;
use crate::engine::grid::HGrid;
use crate::engine::surface::SurfaceTracker;
use crate::jobspec::{Adhesion, Limits};
use crate::math::{Real, Vec3};
use crate::packing::RestKind;
use crate::packing::{NO_SUPPORT, SUPPORT_FLOOR};

fn job(json: &str) -> JobSpec {
    JobSpec::from_json(json.as_bytes(), &Limits::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// A small spread job of 8 to 16 um spheres in 80 x 80 um.
fn small(boundary: &str, adhesion: bool, spread: &str) -> JobSpec {
    job(&format!(
        r#"{{"psd":{{"kind":"uniform","min_um":8,"max_um":16}},"box":{{"x_um":80,"y_um":80}},
        "boundary":"{boundary}","adhesion":{adhesion},"spread":{spread}}}"#
    ))
}

#[test]
fn every_layer_keeps_the_invariants_and_stays_below_its_blade() {
    for boundary in ["periodic", "walls"] {
        for adhesion in [false, true] {
            for strike in ["top", "centre"] {
                for melt in [true, false] {
                    for layers in 1..=3 {
                        let spread = format!(
                            r#"{{"layer_um":20,"layers":{layers},"strike":"{strike}","melt":{melt}}}"#
                        );
                        let spec = small(boundary, adhesion, &spread);
                        // The run validates its final bed (a test build does): after
                        // `layers` layers, every layer in turn.
                        let run = spread_on(&spec, 7, 1, &mut NoObserver).unwrap();
                        let what = format!("{boundary} {adhesion} {strike} {melt} {layers}");
                        assert_eq!(run.stats.anomalies, 0, "{what}");
                        assert_eq!(run.layers.len(), layers, "{what}");
                        let last = run.layers.last().unwrap();
                        for l in &run.layers {
                            assert!(l.dropped > 0 && l.removed > 0, "{what}: {l:?}");
                            assert_eq!(l.dropped, l.removed + l.kept.len() as u64, "{what}");
                        }
                        // Nothing above the blade of its layer, by the strike rule.
                        for (s, &n) in run.packing.spheres.iter().zip(&run.packing.layers) {
                            let blade = run.layers[n as usize - 1].blade_um - last.substrate_um;
                            let h =
                                if strike == "top" { s.center.z + s.radius } else { s.center.z };
                            assert!(h <= blade, "{what}: {s:?} above {blade}");
                        }
                        if melt {
                            assert!(run.packing.layers.iter().all(|&n| n as usize == layers));
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn the_same_layers_on_any_thread_count() {
    let spec = small("periodic", true, r#"{"layer_um":20,"layers":3,"melt":false}"#);
    let one = spread_on(&spec, 3, 1, &mut NoObserver).unwrap();
    let two = spread_on(&spec, 3, 2, &mut NoObserver).unwrap();
    assert_eq!(one.packing.spheres, two.packing.spheres);
    assert_eq!(one.layers, two.layers);
    assert!(one.layers.iter().any(|l| l.released > 0), "the case releases spheres");
}

#[test]
fn with_top_on_a_flat_plate_no_kept_sphere_is_larger_than_the_gap() {
    // A gap of 12 um for 8 to 16 um spheres: every larger sphere is struck off.
    let spec = small("periodic", false, r#"{"layer_um":12}"#);
    let run = spread_on(&spec, 5, 1, &mut NoObserver).unwrap();
    let l = &run.layers[0];
    assert!(!l.kept.is_empty());
    assert!(l.kept.iter().all(|s| 2.0 * s.radius <= 12.0), "{:?}", l.kept);
    assert!(l.feed_um.iter().any(|&d| d > 12.0), "the feed holds larger ones");
}

#[test]
fn the_gap_follows_the_recurrence_with_melting() {
    let spec = small("periodic", true, r#"{"layer_um":20,"layers":4,"solid_fraction":0.9}"#);
    let run = spread_on(&spec, 11, 1, &mut NoObserver).unwrap();
    let area = 80.0 * 80.0;
    for w in run.layers.windows(2) {
        let solid = w[0].kept.iter().map(sphere_volume).sum::<f64>() / area;
        let phi = solid / w[0].gap_um;
        let expected = 20.0 + (1.0 - phi / 0.9) * w[0].gap_um;
        assert!((w[1].gap_um - expected).abs() < 1e-9 * expected, "{} vs {expected}", w[1].gap_um);
        assert!((w[1].substrate_um - (w[0].substrate_um + solid / 0.9)).abs() < 1e-9);
    }
}

#[test]
fn the_particles_cap_ends_the_job_early() {
    let mut spec = small("periodic", false, r#"{"layer_um":20,"layers":5}"#);
    spec.particles = Some(150);
    let run = spread_on(&spec, 1, 1, &mut NoObserver).unwrap();
    assert!(run.capped);
    assert_eq!(run.layers.iter().map(|l| l.dropped).sum::<u64>(), 150);
    assert!(run.layers.len() < 5);
}

/// A sphere of radius 1 um at `(x, y, z)`.
fn ball(x: Real, y: Real, z: Real, rest: RestKind, supports: [u32; 3]) -> Sphere {
    Sphere { center: Vec3::new(x, y, z), radius: 1.0, rest, supports, contacts: 0 }
}

/// Takes `remove` out of the bed `spheres` (20 x 20 um, periodic) and runs the release
/// loop; the bed after it, and the releases.
fn release(spheres: Vec<Sphere>, remove: &[u64], adhesion: Option<Adhesion>) -> (Vec<Sphere>, u64) {
    let rules = Rules {
        lx: 20.0,
        ly: 20.0,
        boundary: Boundary::Periodic,
        adhesion: adhesion.map(|a| (BondModel::new(&a), a.bond_threshold)),
        seed: 1,
    };
    let n = spheres.len();
    let mut grid = HGrid::new(20.0, 20.0, 2.0, 2.0, true, n as u64);
    for (i, s) in spheres.iter().enumerate() {
        grid.insert(i as u32, s.center, s.radius).unwrap();
    }
    let mut state = vec![DropState { layer: 1, ..DropState::default() }; n];
    for &i in remove {
        let s = &spheres[i as usize];
        grid.remove(i as u32, &s.center, s.radius);
        state[i as usize].gone = true;
    }
    let mut bed = Bed {
        records: Records { spheres, contacts: vec![0; n] },
        surface: SurfaceTracker::new(20.0, 20.0, 2.0, 1).unwrap(),
        stats: RunStats::default(),
        placed: n as u64,
        limit: n as u64,
        progress_total: n as u64,
        total_is_estimate: false,
        stop_height: None,
        stop_covered: false,
    };
    let mut r = Releases { rules: &rules, grid: &mut grid, state: &mut state, step: 0 };
    let released = r.run(&mut bed, remove, &mut NoObserver).unwrap();
    (bed.records.spheres, released)
}

/// Three spheres on the floor around `(10, 10)`, each touching the next, and a fourth on
/// top of them (resting on three).
fn pyramid() -> Vec<Sphere> {
    let h = (3.0 as Real).sqrt();
    let f = |x, y| ball(x, y, 1.0, RestKind::Floor, [SUPPORT_FLOOR, NO_SUPPORT, NO_SUPPORT]);
    let top_z = 1.0 + (8.0 as Real / 3.0).sqrt();
    vec![
        f(9.0, 10.0 - h / 3.0),
        f(11.0, 10.0 - h / 3.0),
        f(10.0, 10.0 + 2.0 * h / 3.0),
        ball(10.0, 10.0, top_z, RestKind::Three, [0, 1, 2]),
    ]
}

#[test]
fn a_sphere_whose_support_was_removed_is_released_and_rests_lower() {
    let before = pyramid();
    let (after, released) = release(before.clone(), &[2], None);
    assert_eq!(released, 1);
    let (old, new) = (before[3], after[3]);
    assert!(new.center.z < old.center.z, "{new:?}");
    assert_ne!(new.supports, old.supports);
    assert!(!new.supports.contains(&2), "{new:?}");
    // Its neighbours on the floor did not move.
    assert_eq!(&after[..2], &before[..2]);
}

#[test]
fn a_stuck_sphere_keeps_its_place_while_its_remaining_contacts_hold_it() {
    // Two spheres on the floor, touching; a third stuck on both.
    let f = |x| ball(x, 10.0, 1.0, RestKind::Floor, [SUPPORT_FLOOR, NO_SUPPORT, NO_SUPPORT]);
    let stuck = ball(10.0, 10.0, 1.0 + (3.0 as Real).sqrt(), RestKind::Stuck, [0, 1, NO_SUPPORT]);
    let bed = vec![f(9.0), f(11.0), stuck];
    let a =
        Adhesion { hamaker_j: 1e-19, gap_nm: 100.0, density_kg_m3: 8000.0, bond_threshold: 1.0 };
    let bo = BondModel::new(&a).bond_number(1.0, 1.0);
    assert!(bo > 1.0, "one contact holds a 2 um sphere: Bo = {bo}");
    let (after, released) = release(bed.clone(), &[0], Some(a));
    assert_eq!((released, after[2]), (0, bed[2]), "held by its other contact");
    // When one contact cannot hold it, it goes.
    let weak = Adhesion { bond_threshold: 1.5 * bo, ..a };
    let (after, released) = release(bed.clone(), &[0], Some(weak));
    assert_eq!(released, 1);
    assert!(after[2].center.z < bed[2].center.z);
}
