//! Helpers of the engine's tests: jobs from JSON, runs checked against the invariants, the
//! seeded generator of test points (`test_rng`, shared with the service's tests).

#[path = "../support/test_rng.rs"]
pub mod test_rng;

use powderbed::Drop;
use powderbed::engine::{NoObserver, validate_packing};
use powderbed::job::{JobOutput, run_job};
use powderbed::jobspec::{JobSpec, Limits};
use powderbed::packing::Packing;

/// A validated job from JSON text; panics with the validation messages on a bad job.
pub fn spec(json: &str) -> JobSpec {
    JobSpec::from_json(json.as_bytes(), &Limits::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs a job and checks the packing's invariants.
pub fn run(spec: &JobSpec, seed: u64) -> JobOutput {
    let out = run_job(spec, seed, None, &mut NoObserver).expect("job runs");
    assert_eq!(out.stats.anomalies, 0, "descents without a valid motion");
    if let Err(e) = validate_packing(&out.packing, spec.adhesion.as_ref()) {
        panic!("invariants broken:\n{}", e.join("\n"));
    }
    out
}

/// Deposits explicit drops and checks the invariants.
pub fn drop_all(spec: &JobSpec, seed: u64, drops: &[Drop]) -> Packing {
    let out = run_job(spec, seed, Some(drops), &mut NoObserver).expect("job runs");
    assert_eq!(out.stats.anomalies, 0);
    if let Err(e) = validate_packing(&out.packing, spec.adhesion.as_ref()) {
        panic!("invariants broken:\n{}", e.join("\n"));
    }
    out.packing
}

pub fn d(diameter_um: f64, x_um: f64, y_um: f64) -> Drop {
    Drop { diameter_um, x_um, y_um }
}
