//! Progress reports and cooperative cancellation.

use crate::support::spec;
use powderbed::engine::{EngineError, Observer, PROGRESS_EVERY, Progress, deposit};

#[derive(Default)]
struct Recorder {
    seen: Vec<Progress>,
    cancel_after: Option<u64>,
}

impl Observer for Recorder {
    fn on_progress(&mut self, p: &Progress) {
        self.seen.push(*p);
    }
    fn is_cancelled(&self) -> bool {
        self.cancel_after.is_some_and(|n| self.seen.last().is_some_and(|p| p.placed >= n))
    }
}

#[test]
fn progress_comes_every_thousand_spheres_with_a_rising_height() {
    let job = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":200,"y_um":200},
            "particles":5500,"seed":1}"#,
    );
    let mut rec = Recorder::default();
    let p = deposit(&job, 1, None, &mut rec).unwrap();
    assert_eq!(p.spheres.len(), 5500);
    let placed: Vec<u64> = rec.seen.iter().map(|p| p.placed).collect();
    assert_eq!(placed, vec![1000, 2000, 3000, 4000, 5000, 5500]);
    assert!(rec.seen.iter().all(|p| p.total == 5500 && !p.total_is_estimate));
    assert!(rec.seen.windows(2).all(|w| w[1].mean_height_um > w[0].mean_height_um));
    assert_eq!(PROGRESS_EVERY, 1000);
}

#[test]
fn a_height_job_reports_an_estimated_total() {
    let job = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":200,"y_um":200,"z_um":40},
            "seed":1}"#,
    );
    let mut rec = Recorder::default();
    deposit(&job, 1, None, &mut rec).unwrap();
    let first = rec.seen.first().unwrap();
    assert!(first.total_is_estimate);
    // 0.6 * 200 * 200 * 40 / (pi/6 * 1000) = 1834 spheres estimated.
    assert_eq!(first.total, job.estimated_spheres());
    assert_eq!(job.estimated_spheres(), 1834);
}

#[test]
fn cancellation_stops_at_the_next_check() {
    let job = spec(
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":200,"y_um":200},
            "particles":50000,"seed":1}"#,
    );
    let mut rec = Recorder { cancel_after: Some(3000), ..Default::default() };
    let err = deposit(&job, 1, None, &mut rec).unwrap_err();
    assert_eq!(err, EngineError::Cancelled { placed: 3000 });
}
