//! Memory that follows the spheres, not the box: a sparse bed over a huge box deposits in a
//! few kilobytes, and a job past any address space ends with `OutOfMemory`, not an abort.

use crate::support::spec;
use powderbed::engine::{EngineError, NoObserver, deposit_with_stats, validate_packing};
use powderbed::packing::RestKind;
use powderbed::psd::SizeDistribution;
use powderbed::spec::{AnalysisParams, Boundary, JobSpec};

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
    let mut st = 3u64;
    let mut u = || {
        st = st.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (st >> 11) as f64 / (1u64 << 53) as f64
    };
    let drops: Vec<_> = (0..1000)
        .map(|_| powderbed::Drop { diameter_um: 2.0, x_um: 30.0 * u(), y_um: 30.0 * u() })
        .collect();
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
    };
    let e = deposit_with_stats(&job, 1, None, &mut NoObserver).unwrap_err();
    assert!(
        matches!(e, EngineError::OutOfMemory { what: "the surface height map", bytes } if bytes > 1 << 60),
        "{e:?}"
    );
    assert_eq!(e.to_string(), "the surface height map needs more than 18 EB");
}
