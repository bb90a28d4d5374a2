//! Same job and seed: bit-identical output; another seed: another packing.

use crate::support::{run, spec};
use powderbed::export::write_packing_csv;

fn csv(seed: u64) -> Vec<u8> {
    let job = spec(
        r#"{"psd":{"kind":"lognormal","median_um":8,"sigma":0.4,"min_um":3,"max_um":16},
            "box":{"x_um":120,"y_um":120},"particles":4000,
            "adhesion":{"hamaker_j":1e-19,"gap_nm":20,"density_kg_m3":7950}}"#,
    );
    let out = run(&job, seed);
    let mut buf = Vec::new();
    write_packing_csv(&out.packing, &mut buf).unwrap();
    buf
}

#[test]
fn same_seed_gives_identical_bytes_and_other_seeds_differ() {
    let a = csv(99);
    assert_eq!(a, csv(99));
    assert_ne!(a, csv(100));
    // Every sphere is in the file.
    assert_eq!(a.iter().filter(|&&b| b == b'\n').count(), 4001);
}
