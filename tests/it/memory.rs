//! Memory that follows the spheres, not the box: a sparse bed over a huge box deposits in a
//! few kilobytes, and a job past any address space ends with `OutOfMemory`, not an abort.

use crate::support::test_rng::TestRng;
use crate::support::{d, spec};
use powderbed::engine::{EngineError, NoObserver, deposit_with_stats, validate_packing};
use powderbed::jobspec::{AnalysisParams, Boundary, JobSpec};
use powderbed::packing::RestKind;
use powderbed::psd::SizeDistribution;

/// The issue's job ("No job can take the service down"): ten 1 um spheres on a periodic
/// 10 cm x 10 cm bed. Before 0.2.0 the grid and the surface asked for `10^10` columns
/// (tens of GB) and the process aborted.
#[test]
fn ten_spheres_on_a_ten_centimetre_bed_take_kilobytes() {
    let job = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":1},"box":{"x_um":1e5,"y_um":1e5},
            "particles":10}"#,
    );
    let (p, stats) = deposit_with_stats(&job, 1, None, &mut NoObserver).expect("deposits");
    assert_eq!(p.spheres.len(), 10);
    assert!(p.spheres.iter().all(|s| s.rest == RestKind::Floor && s.center.z == 0.5));
    assert!(stats.heap_bytes < 64 * 1024, "engine heap {} bytes", stats.heap_bytes);
    validate_packing(&p, None).unwrap();
}

/// A sparse bed where spheres do meet: a thousand drops into a 30 x 30 um patch of a
/// 2 mm x 2 mm bed (sparse grid and surface) pile up and keep every invariant.
#[test]
fn a_pile_in_a_huge_sparse_box_keeps_its_invariants() {
    let job = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":2},"box":{"x_um":2000,"y_um":2000},
            "particles":1000}"#,
    );
    let mut rng = TestRng::new(3);
    let drops: Vec<_> =
        (0..1000).map(|_| d(2.0, rng.between(0.0, 30.0), rng.between(0.0, 30.0))).collect();
    let (p, stats) = deposit_with_stats(&job, 1, Some(&drops), &mut NoObserver).unwrap();
    assert_eq!(stats.anomalies, 0);
    validate_packing(&p, None).unwrap();
    let on_floor = p.spheres.iter().filter(|s| s.rest == RestKind::Floor).count();
    assert!(on_floor < 500, "{on_floor} of 1000 on the floor: no pile");
    assert!(stats.heap_bytes < 1 << 20, "engine heap {} bytes", stats.heap_bytes);
}

/// A job of 2^64 spheres over a 1000 km box: its surface height map would need more bytes
/// than an address space holds. `try_reserve` refuses; the engine reports it.
#[test]
fn a_job_past_any_address_space_is_out_of_memory() {
    let job = JobSpec {
        psd: SizeDistribution::monodisperse(1.0),
        lx_um: 1e12,
        ly_um: 1e12,
        layer_height_um: None,
        particles: Some(u64::MAX),
        boundary: Boundary::Periodic,
        adhesion: None,
        seed: Some(1),
        analysis: AnalysisParams::default(),
        drops: None,
        spread: None,
    };
    let e = deposit_with_stats(&job, 1, None, &mut NoObserver).unwrap_err();
    assert!(
        matches!(e, EngineError::OutOfMemory(powderbed::OutOfMemory { what: "the surface height map", bytes }) if bytes > 1 << 60),
        "{e:?}"
    );
    assert_eq!(e.to_string(), "the surface height map needs more than 1 EB");
}

/// The engine's footprint (`engine::footprint`, the memory budget's estimate) bounds the
/// heap of its structures from above: within a factor of 2 on a dense one-level bed and on
/// sparse beds. On a bed of several grid levels it stays a bound but may be far above (it
/// counts every dense level filled to the top of the bed, where the fine levels of a broad
/// powder hold a few spheres low down), up to the dense cells' budget.
#[test]
fn the_footprint_bounds_the_engine_heap_dense_and_sparse() {
    let jobs = [
        (
            2.0,
            r#"{"psd":{"kind":"monodisperse","diameter_um":1},"box":{"x_um":1e5,"y_um":1e5},"particles":10}"#,
        ),
        (
            2.0,
            r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":400,"y_um":400},"particles":20000}"#,
        ),
        (
            2.0,
            r#"{"psd":{"kind":"monodisperse","diameter_um":2},"box":{"x_um":3000,"y_um":3000},"particles":5000}"#,
        ),
        (
            50.0,
            r#"{"psd":{"kind":"table","basis":"number","bins":[{"min_um":1.0,"max_um":1.2,"fraction":0.9},{"min_um":19.0,"max_um":20.0,"fraction":0.1}]},"box":{"x_um":150,"y_um":150},"particles":10000}"#,
        ),
        (
            50.0,
            r#"{"psd":{"kind":"lognormal","median_um":7.9,"sigma":0.5,"min_um":1,"max_um":16,"basis":"volume"},"box":{"x_um":120,"y_um":120,"z_um":40},"adhesion":{"density_kg_m3":7950}}"#,
        ),
    ];
    let mut bad = vec![];
    for (factor, job) in jobs {
        let spec = spec(job);
        let bed = powderbed::budget::Footprint::of(&spec, None).bed;
        let e = powderbed::engine::footprint(&bed);
        let (p, stats) = deposit_with_stats(&spec, 1, None, &mut NoObserver).unwrap();
        let records = (p.spheres.capacity() * std::mem::size_of::<powderbed::Sphere>()) as f64;
        let measured = stats.heap_bytes as f64 - records;
        let estimate = (e.grid + e.grid_entries + e.surface) as f64;
        eprintln!("grid+surface: estimate {estimate:.0}, measured {measured:.0}: {job:.70}");
        if estimate < measured || estimate > factor * measured {
            bad.push(format!("estimate {estimate}, measured {measured}: {job}"));
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}
