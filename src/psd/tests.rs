//! Figures each kind must reproduce, computed by hand or in closed form.

use super::normal::{phi, phi_inv};
use super::*;
use crate::math::portable;
use std::f64::consts::PI;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Quantile of a normal `(m, s)` truncated to `[lo, hi]`.
fn truncated_normal_quantile(m: f64, s: f64, lo: f64, hi: f64, p: f64) -> f64 {
    let (fa, fb) = (phi((lo - m) / s), phi((hi - m) / s));
    m + s * phi_inv(fa + p * (fb - fa))
}

const PS: [f64; 9] = [1e-6, 0.001, 0.1, 0.25, 0.5, 0.75, 0.9, 0.999, 1.0 - 1e-6];

#[test]
fn monodisperse_is_exact() {
    let d = SizeDistribution::try_monodisperse(12.5).unwrap();
    assert_eq!(d.sample(0.0), 12.5);
    assert_eq!(d.sample(0.999), 12.5);
    assert_eq!((d.d_min(), d.d_max()), (12.5, 12.5));
    assert!(rel(d.mean_volume_um3(), PI / 6.0 * 12.5f64.powi(3)) < 1e-15);
    assert_eq!(d, SizeDistribution::monodisperse(12.5));
}

#[test]
fn lognormal_number_basis_median_and_quantiles() {
    let (m, s) = (8.0, 0.5);
    let d = SizeDistribution::lognormal(m, s, Some(2.0), Some(20.0), Basis::Number).unwrap();
    let (a, b) = (portable::ln(2.0), portable::ln(20.0));
    for p in PS {
        let exact = portable::exp(fit::truncated_ln_quantile(portable::ln(m), s, a, b, p));
        assert!(rel(d.sample(p), exact) < 1e-9, "p {p}: {} vs {exact}", d.sample(p));
    }
    // Default bounds are symmetric in ln d, so the median stays the median.
    let d = SizeDistribution::lognormal(m, s, None, None, Basis::Number).unwrap();
    assert!(rel(d.sample(0.5), m) < 1e-9, "{}", d.sample(0.5));
    assert!((d.number_cdf(m) - 0.5).abs() < 1e-12);
    assert!(rel(d.d_min(), m * portable::exp(-4.0 * s)) < 1e-12);
    assert!(rel(d.d_max(), m * portable::exp(4.0 * s)) < 1e-12);
}

#[test]
fn volume_lognormal_number_median_is_hatch_choate() {
    let (m, s) = (8.0, 0.5);
    let d = SizeDistribution::lognormal(m, s, Some(0.05), Some(1000.0), Basis::Volume).unwrap();
    let number_median = m * portable::exp(-3.0 * s * s);
    assert!(rel(d.sample(0.5), number_median) < 1e-9, "{} vs {number_median}", d.sample(0.5));
    assert!((d.volume_cdf(m) - 0.5).abs() < 1e-9);
    // Every number quantile is that of the shifted lognormal, truncated to the same bounds.
    let d = SizeDistribution::lognormal(m, s, Some(1.0), Some(16.0), Basis::Volume).unwrap();
    let (a, b) = (0.0, portable::ln(16.0));
    for p in PS {
        let exact =
            portable::exp(fit::truncated_ln_quantile(portable::ln(number_median), s, a, b, p));
        assert!(rel(d.sample(p), exact) < 1e-9, "p {p}: {} vs {exact}", d.sample(p));
    }
    // E[d^3] of a number lognormal: median^3 exp(9 sigma^2 / 2) (wide bounds: untruncated).
    let d = SizeDistribution::lognormal(m, s, Some(0.05), Some(1000.0), Basis::Volume).unwrap();
    let ev = PI / 6.0 * number_median.powi(3) * portable::exp(4.5 * s * s);
    assert!(rel(d.mean_volume_um3(), ev) < 1e-9);
}

#[test]
fn truncated_normal_quantiles() {
    let (m, s, lo, hi) = (10.0, 2.0, 5.0, 14.0);
    let d = SizeDistribution::normal(m, s, lo, hi, Basis::Number).unwrap();
    for p in PS {
        let exact = truncated_normal_quantile(m, s, lo, hi, p);
        assert!(rel(d.sample(p), exact) < 1e-9, "p {p}: {} vs {exact}", d.sample(p));
    }
    assert_eq!((d.d_min(), d.d_max()), (lo, hi));
    // Wide bounds are cut at 12 std: no draw reaches further.
    let d = SizeDistribution::normal(50.0, 1.0, 1.0, 1000.0, Basis::Volume).unwrap();
    assert!(d.d_min() >= 38.0 && d.d_max() <= 62.0);
}

#[test]
fn table_volume_fractions_convert_to_number_fractions() {
    // Volume fraction 1/2 in [1, 2) and 1/2 in [2, 4): q0 ~ q3 / d^3, so the number masses
    // are 0.5 * (1 - 1/4) / 2 = 3/16 and 0.25 * (1/4 - 1/16) / 2 = 3/128: 8/9 by number.
    let bins = [
        Bin { min_um: 1.0, max_um: 2.0, fraction: 0.5 },
        Bin { min_um: 2.0, max_um: 4.0, fraction: 0.5 },
    ];
    let d = SizeDistribution::table(&bins, Basis::Volume).unwrap();
    assert!((d.number_cdf(2.0) - 8.0 / 9.0).abs() < 1e-12, "{}", d.number_cdf(2.0));
    assert!((d.volume_cdf(2.0) - 0.5).abs() < 1e-12);
    assert!(d.sample(8.0 / 9.0 - 1e-9) < 2.0 && d.sample(8.0 / 9.0 + 1e-9) >= 2.0);
    // Inside bin 1: N(d) = (3/16)^-1 0.5 (1 - d^-2) / 2 * 8/9 normalised... check at d = 1.5.
    let expect = 0.5 * (1.0 - 1.0 / 2.25) / 2.0 / (3.0 / 16.0 + 3.0 / 128.0);
    assert!((d.number_cdf(1.5) - expect).abs() < 1e-12);
    assert!(rel(d.sample(expect), 1.5) < 1e-6);
    // Out of order bins are the same table.
    let swapped = SizeDistribution::table(&[bins[1], bins[0]], Basis::Volume).unwrap();
    assert_eq!(swapped.sample(0.3), d.sample(0.3));
    // By number the fractions are the number fractions.
    let n = SizeDistribution::table(&bins, Basis::Number).unwrap();
    assert!((n.number_cdf(2.0) - 0.5).abs() < 1e-12);
    assert!(rel(n.sample(0.25), 1.5) < 1e-12 && rel(n.sample(0.75), 3.0) < 1e-12);
}

#[test]
fn cumulative_curve_round_trip() {
    let pts = [(1.0, 0.0), (2.0, 10.0), (5.0, 60.0), (10.0, 100.0)]
        .map(|(d_um, passing_pct)| CurvePoint { d_um, passing_pct });
    let v = SizeDistribution::cumulative(&pts, Basis::Volume).unwrap();
    for p in &pts {
        assert!((v.volume_cdf(p.d_um) - p.passing_pct / 100.0).abs() < 1e-12);
    }
    // Linear in d between points: 10 + 50 * 1.5 / 3 = 35 %.
    assert!((v.volume_cdf(3.5) - 0.35).abs() < 1e-12);
    let n = SizeDistribution::cumulative(&pts, Basis::Number).unwrap();
    for p in &pts[..3] {
        assert!(rel(n.sample(p.passing_pct / 100.0), p.d_um) < 1e-12, "{}", p.d_um);
    }
    assert!(rel(n.sample(0.35), 3.5) < 1e-12);
    assert_eq!((n.d_min(), n.d_max()), (1.0, 10.0));
}

#[test]
fn zero_fraction_ends_and_gaps_are_never_drawn() {
    let bins = [
        Bin { min_um: 1.0, max_um: 2.0, fraction: 0.0 },
        Bin { min_um: 3.0, max_um: 4.0, fraction: 0.5 },
        Bin { min_um: 6.0, max_um: 7.0, fraction: 0.5 },
        Bin { min_um: 7.0, max_um: 9.0, fraction: 0.0 },
    ];
    let d = SizeDistribution::table(&bins, Basis::Number).unwrap();
    assert_eq!((d.d_min(), d.d_max()), (3.0, 7.0));
    for k in 0..10_000 {
        let x = d.sample(k as f64 / 10_000.0);
        assert!((3.0..=4.0).contains(&x) || (6.0..=7.0).contains(&x), "{x}");
    }
}

#[test]
fn percentile_fit_recovers_sigma() {
    let (m, s, lo, hi) = (20.0, 0.4, 5.0, 80.0);
    let (a, b) = (portable::ln(lo), portable::ln(hi));
    let q = |p: f64| portable::exp(fit::truncated_ln_quantile(portable::ln(m), s, a, b, p));
    let d =
        SizeDistribution::percentiles(q(0.1), q(0.5), q(0.9), Some(lo), Some(hi), Basis::Volume)
            .unwrap();
    let f = d.percentile_fit().unwrap();
    assert!((f.sigma - s).abs() < 1e-8, "{f:?}");
    assert!(rel(f.median_um, m) < 1e-8);
    assert!(f.residual_ln < 1e-10);
    // Without bounds: the bounds sit at +-4 sigma of the fit itself.
    let (a, b) = (portable::ln(m) - 4.0 * s, portable::ln(m) + 4.0 * s);
    let q = |p: f64| portable::exp(fit::truncated_ln_quantile(portable::ln(m), s, a, b, p));
    let d =
        SizeDistribution::percentiles(q(0.1), q(0.5), q(0.9), None, None, Basis::Volume).unwrap();
    let f = d.percentile_fit().unwrap();
    assert!((f.sigma - s).abs() < 1e-12 && rel(f.median_um, m) < 1e-12, "{f:?}");
    assert!(rel(f.min_um, m * portable::exp(-1.6)) < 1e-12);
    // A skewed certificate cannot be met exactly; the residual says by how much.
    let d = SizeDistribution::percentiles(5.0, 10.0, 30.0, None, None, Basis::Volume).unwrap();
    let f = d.percentile_fit().unwrap();
    assert!(f.residual_ln > 0.05 && f.residual_ln < 0.2, "{f:?}");
    let d = SizeDistribution::percentiles(5.0, 10.0, 30.0, Some(1.0), Some(60.0), Basis::Volume)
        .unwrap();
    assert!(d.percentile_fit().unwrap().residual_ln < 0.2);
}

#[test]
fn uniform_mean_volume_is_analytic() {
    let (a, b) = (2.0f64, 6.0f64);
    let d = SizeDistribution::uniform(a, b, Basis::Number).unwrap();
    let exact = PI / 6.0 * (b.powi(4) - a.powi(4)) / (4.0 * (b - a));
    assert!(rel(d.mean_volume_um3(), exact) < 1e-12);
    assert!(rel(d.mean_diameter_um(), 4.0) < 1e-12);
    // By volume, q0 ~ d^-3: E[d^3] = (b - a) / ((a^-2 - b^-2) / 2).
    let v = SizeDistribution::uniform(a, b, Basis::Volume).unwrap();
    let exact = PI / 6.0 * (b - a) / ((a.powi(-2) - b.powi(-2)) / 2.0);
    assert!(rel(v.mean_volume_um3(), exact) < 1e-12);
    // And its number CDF inverts in closed form: d = (a^-2 - u (a^-2 - b^-2))^-1/2.
    for u in [0.1, 0.5, 0.9] {
        let exact = (a.powi(-2) - u * (a.powi(-2) - b.powi(-2))).powf(-0.5);
        assert!(rel(v.sample(u), exact) < 1e-9);
    }
}

fn all_kinds() -> Vec<SizeDistribution> {
    let pts = [(1.0, 0.0), (2.0, 10.0), (5.0, 60.0), (10.0, 100.0)]
        .map(|(d_um, passing_pct)| CurvePoint { d_um, passing_pct });
    vec![
        SizeDistribution::uniform(2.0, 6.0, Basis::Volume).unwrap(),
        SizeDistribution::normal(10.0, 5.0, 0.5, 30.0, Basis::Volume).unwrap(),
        SizeDistribution::lognormal(8.0, 0.5, Some(1.0), Some(16.0), Basis::Volume).unwrap(),
        SizeDistribution::lognormal(8.0, 0.01, Some(1.0), Some(100.0), Basis::Number).unwrap(),
        SizeDistribution::percentiles(5.0, 10.0, 30.0, None, None, Basis::Volume).unwrap(),
        SizeDistribution::cumulative(&pts, Basis::Volume).unwrap(),
    ]
}

#[test]
fn sample_is_monotone_and_in_range() {
    for d in all_kinds() {
        let (lo, hi) = (d.d_min(), d.d_max());
        assert!(lo > 0.0 && hi > lo);
        let mut prev = d.sample(0.0);
        assert_eq!(prev, lo);
        let n = 200_000;
        for k in 1..n {
            let x = d.sample(k as f64 / n as f64);
            assert!(x >= prev && x <= hi, "{d:?} at {k}: {x} after {prev}");
            prev = x;
        }
        // Bit-level monotonicity where it is hardest: consecutive floats around many u.
        for k in 0..1000 {
            let mut u = k as f64 / 1000.0 + 1e-4;
            let mut prev = d.sample(u);
            for _ in 0..50 {
                u = f64::from_bits(u.to_bits() + 1);
                let x = d.sample(u);
                assert!(x >= prev, "not monotone at u = {u}");
                prev = x;
            }
        }
        assert!(d.sample(1.0 - f64::EPSILON / 2.0) <= hi);
        assert_eq!(d.sample(f64::NAN), lo);
        assert_eq!(d.sample(2.0), hi);
    }
}

#[test]
fn narrow_lognormal_is_resolved() {
    // sigma 0.01 inside bounds a 100 apart: the tail cut puts the whole grid on the peak.
    let d = SizeDistribution::lognormal(8.0, 0.01, Some(1.0), Some(100.0), Basis::Number).unwrap();
    for p in PS {
        let exact = 8.0 * portable::exp(0.01 * phi_inv(p));
        assert!(rel(d.sample(p), exact) < 1e-9, "p {p}");
    }
}

fn fields(r: Result<SizeDistribution, Vec<ParamError>>) -> Vec<String> {
    r.unwrap_err().into_iter().map(|e| e.field).collect()
}

#[test]
fn bad_parameters_are_all_reported() {
    assert_eq!(fields(SizeDistribution::uniform(5.0, 2.0, Basis::Volume)), ["min_um"]);
    assert_eq!(
        fields(SizeDistribution::uniform(-1.0, f64::INFINITY, Basis::Volume)),
        ["min_um", "max_um"]
    );
    assert_eq!(fields(SizeDistribution::uniform(1e-3, 1e3, Basis::Volume)), ["max_um"]);
    assert_eq!(
        fields(SizeDistribution::lognormal(8.0, -0.5, None, None, Basis::Volume)),
        ["sigma"]
    );
    assert_eq!(
        fields(SizeDistribution::lognormal(8.0, 50.0, None, None, Basis::Volume)),
        ["sigma"]
    );
    assert_eq!(
        fields(SizeDistribution::lognormal(8.0, 0.5, Some(0.0), Some(4.0), Basis::Volume)),
        ["min_um"]
    );
    assert_eq!(
        fields(SizeDistribution::normal(0.0, 0.0, 1.0, 1.0, Basis::Volume)),
        ["mean_um", "std_um", "min_um"]
    );
    // Bounds far out in a tail hold nothing.
    assert_eq!(fields(SizeDistribution::normal(10.0, 0.1, 20.0, 30.0, Basis::Number)), [""]);
    assert_eq!(fields(SizeDistribution::table(&[], Basis::Volume)), ["bins"]);
    let bins = [
        Bin { min_um: 1.0, max_um: 3.0, fraction: 0.5 },
        Bin { min_um: 2.0, max_um: 4.0, fraction: 0.4 },
        Bin { min_um: 4.0, max_um: 4.0, fraction: -0.1 },
    ];
    assert_eq!(
        fields(SizeDistribution::table(&bins, Basis::Volume)),
        ["bins/2/min_um", "bins/2/fraction", "bins"]
    );
    assert_eq!(
        fields(SizeDistribution::table(&bins[..2], Basis::Volume)),
        ["bins", "bins/1/min_um"]
    );
    let one = [CurvePoint { d_um: 5.0, passing_pct: 100.0 }];
    assert_eq!(fields(SizeDistribution::cumulative(&one, Basis::Volume)), ["points"]);
    let pts = [(1.0, 5.0), (1.0, 50.0), (3.0, 40.0), (4.0, 99.0)]
        .map(|(d_um, passing_pct)| CurvePoint { d_um, passing_pct });
    assert_eq!(
        fields(SizeDistribution::cumulative(&pts, Basis::Volume)),
        ["points/1/d_um", "points/2/passing_pct", "points/0/passing_pct", "points/3/passing_pct"]
    );
    assert_eq!(
        fields(SizeDistribution::percentiles(
            10.0,
            5.0,
            30.0,
            Some(12.0),
            Some(20.0),
            Basis::Volume
        )),
        ["d50_um", "min_um", "max_um"]
    );
    assert_eq!(fields(SizeDistribution::try_monodisperse(f64::NAN)), ["diameter_um"]);
}

#[test]
fn debug_output_stays_short() {
    let d = SizeDistribution::lognormal(8.0, 0.5, None, None, Basis::Volume).unwrap();
    let s = format!("{d:?}");
    assert!(s.len() < 400 && s.contains("LogNormal") && s.contains("nodes"), "{s}");
}
