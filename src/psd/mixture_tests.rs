//! The mixture kind: its draws follow the blend, its statistics are its components',
//! weighted, and its problems name their fields.

use super::*;
use crate::rng::DropRng;
use serde_json::json;
use std::f64::consts::PI;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

fn mono(d: f64) -> SizeDistribution {
    SizeDistribution::try_monodisperse(d).unwrap()
}

fn fields(r: Result<SizeDistribution, Vec<ParamError>>) -> Vec<String> {
    r.unwrap_err().into_iter().map(|e| e.field).collect()
}

/// The classic binary mixture: two monodisperse powders, sizes 10 and 60 um (ratio 6),
/// 30 % fine by volume.
fn binary() -> SizeDistribution {
    SizeDistribution::mixture(vec![(0.3, mono(10.0)), (0.7, mono(60.0))], Basis::Volume).unwrap()
}

#[test]
fn two_monodisperse_powders_draw_their_number_fractions_and_recover_the_volume_ones() {
    let d = binary();
    // n_fine = (0.3 / 10^3) / (0.3 / 10^3 + 0.7 / 60^3).
    let n_fine = (0.3 / 1e3) / (0.3 / 1e3 + 0.7 / 216e3);
    let parts = d.mixture_parts().unwrap();
    assert!(rel(parts[0].number_fraction, n_fine) < 1e-14, "{parts:?}");
    assert!((parts[0].volume_fraction - 0.3).abs() < 1e-14);
    assert_eq!((d.d_min(), d.d_max()), (10.0, 60.0));
    assert!(!d.is_monodisperse());
    assert!((d.number_cdf(10.0) - n_fine).abs() < 1e-14 && d.number_cdf(9.99) == 0.0);
    assert!((d.volume_cdf(30.0) - 0.3).abs() < 1e-14 && d.volume_cdf(60.0) == 1.0);
    let ev = PI / 6.0 * (n_fine * 1e3 + (1.0 - n_fine) * 216e3);
    assert!(rel(d.mean_volume_um3(), ev) < 1e-14);
    assert!(rel(d.mean_diameter_um(), n_fine * 10.0 + (1.0 - n_fine) * 60.0) < 1e-14);
    // The step of the CDF: every u below n_fine is fine, every u above coarse.
    assert_eq!(d.sample(n_fine * (1.0 - 1e-12)), 10.0);
    assert_eq!(d.sample(n_fine * (1.0 + 1e-12)), 60.0);
    // 10^5 draws of the job's own generator (seed 7).
    let n = 100_000;
    let mut rng = DropRng::new(7);
    let (mut fine, mut v_fine, mut v_all) = (0u32, 0.0, 0.0);
    for _ in 0..n {
        let x = d.sample(rng.uniform());
        assert!(x == 10.0 || x == 60.0, "{x}");
        if x == 10.0 {
            fine += 1;
            v_fine += x * x * x;
        }
        v_all += x * x * x;
    }
    let p = f64::from(fine) / n as f64;
    let sigma = (n_fine * (1.0 - n_fine) / n as f64).sqrt();
    assert!((p - n_fine).abs() < 5.0 * sigma, "fine by number {p} vs {n_fine} (sigma {sigma})");
    // The volume fraction moves with the count of coarse spheres, N_c ~ n (1 - n_fine):
    // sd(f) = f (1 - f) sd(N_c) / N_c.
    let coarse = n as f64 * (1.0 - n_fine);
    let sigma_v = 0.3 * 0.7 * (n as f64 * n_fine * (1.0 - n_fine)).sqrt() / coarse;
    let f = v_fine / v_all;
    assert!((f - 0.3).abs() < 5.0 * sigma_v, "fine by volume {f} (sigma {sigma_v})");
}

#[test]
fn number_basis_fractions_are_the_number_fractions() {
    let d = SizeDistribution::mixture(vec![(0.3, mono(10.0)), (0.7, mono(60.0))], Basis::Number)
        .unwrap();
    assert!((d.number_cdf(10.0) - 0.3).abs() < 1e-15);
    let v = 0.3e3 / (0.3e3 + 0.7 * 216e3);
    assert!(rel(d.volume_cdf(10.0), v) < 1e-14);
    assert_eq!(d.mixture_basis(), Some(Basis::Number));
}

#[test]
fn disjoint_components_draw_their_own_quantiles() {
    // By number, 40 % a lognormal on [1, 16], 60 % a uniform on [20, 30]: the mixture's
    // draws are the components' quantiles, each in its share of u.
    let ln = SizeDistribution::lognormal(8.0, 0.5, Some(1.0), Some(16.0), Basis::Volume).unwrap();
    let un = SizeDistribution::uniform(20.0, 30.0, Basis::Volume).unwrap();
    let d = SizeDistribution::mixture(vec![(0.4, ln.clone()), (0.6, un.clone())], Basis::Number)
        .unwrap();
    assert_eq!((d.d_min(), d.d_max()), (ln.d_min(), un.d_max()));
    for p in [1e-6, 0.01, 0.1, 0.5, 0.9, 0.99, 1.0 - 1e-6] {
        assert!(rel(d.sample(0.4 * p), ln.sample(p)) < 1e-9, "fine p {p}");
        assert!(rel(d.sample(0.4 + 0.6 * p), un.sample(p)) < 1e-9, "coarse p {p}");
    }
    // Nothing is drawn in the gap between the supports.
    let x = d.sample(0.4);
    assert!(x <= 16.0 || x >= 20.0, "{x}");
    let e = 0.4 * ln.mean_volume_um3() + 0.6 * un.mean_volume_um3();
    assert!(rel(d.mean_volume_um3(), e) < 1e-14);
}

#[test]
fn overlapping_components_and_a_point_mass_sample_their_exact_cdf() {
    // A lognormal, a normal overlapping it and a monodisperse powder inside both, by volume.
    let parts = vec![
        (0.5, SizeDistribution::lognormal(20.0, 0.4, None, None, Basis::Volume).unwrap()),
        (0.3, SizeDistribution::normal(12.0, 3.0, 4.0, 20.0, Basis::Volume).unwrap()),
        (0.2, mono(15.0)),
    ];
    let d = SizeDistribution::mixture(parts, Basis::Volume).unwrap();
    let mut prev = d.sample(0.0);
    assert_eq!(prev, d.d_min());
    let n = 100_000;
    for k in 1..n {
        let u = k as f64 / n as f64;
        let x = d.sample(u);
        assert!(x >= prev && x <= d.d_max(), "not monotone at {u}: {x} after {prev}");
        prev = x;
        // The draw's exact number CDF brackets u (a point mass takes a whole step).
        let (below, at) = (d.number_cdf(x.next_down()), d.number_cdf(x));
        assert!(below - 1e-9 <= u && u <= at + 1e-9, "u {u}: x {x}, cdf {below}..{at}");
    }
    // The point mass's step is its number fraction.
    let n15 = d.mixture_parts().unwrap()[2].number_fraction;
    let step = d.number_cdf(15.0) - d.number_cdf(15.0f64.next_down());
    assert!((step - n15).abs() < 1e-12, "{step} vs {n15}");
    let (lo, hi) = (d.number_cdf(15.0f64.next_down()), d.number_cdf(15.0));
    assert_eq!(d.sample(0.5 * (lo + hi)), 15.0);
    // Bit-level monotonicity across consecutive floats.
    for k in 0..200 {
        let mut u = k as f64 / 200.0 + 1e-4;
        let mut prev = d.sample(u);
        for _ in 0..50 {
            u = u.next_up();
            let x = d.sample(u);
            assert!(x >= prev, "not monotone at u = {u}");
            prev = x;
        }
    }
    // The volume fractions are the stated ones.
    let vf: Vec<f64> = d.mixture_parts().unwrap().iter().map(|p| p.volume_fraction).collect();
    for (v, w) in vf.iter().zip([0.5, 0.3, 0.2]) {
        assert!((v - w).abs() < 1e-12, "{vf:?}");
    }
}

#[test]
fn one_component_draws_as_the_component_and_a_zero_fraction_adds_nothing() {
    let pts = [(1.0, 0.0), (2.0, 10.0), (5.0, 60.0), (10.0, 100.0)]
        .map(|(d_um, passing_pct)| CurvePoint { d_um, passing_pct });
    let cert = SizeDistribution::cumulative(&pts, Basis::Volume).unwrap();
    let alone = SizeDistribution::mixture(vec![(1.0, cert.clone())], Basis::Volume).unwrap();
    // A zero-fraction component, outside the certificate's sizes: not drawn, not a bound.
    let with_zero =
        SizeDistribution::mixture(vec![(0.0, mono(50.0)), (1.0, cert.clone())], Basis::Volume)
            .unwrap();
    for d in [&alone, &with_zero] {
        for k in 0..=1000 {
            let u = k as f64 / 1000.0;
            assert_eq!(d.sample(u).to_bits(), cert.sample(u).to_bits(), "u {u}");
        }
        assert_eq!((d.d_min(), d.d_max()), (cert.d_min(), cert.d_max()));
        assert_eq!(d.mean_volume_um3(), cert.mean_volume_um3());
        assert_eq!(d.mean_diameter_um(), cert.mean_diameter_um());
        for x in [1.5, 3.0, 7.0] {
            assert_eq!(d.number_cdf(x), cert.number_cdf(x));
            assert_eq!(d.volume_cdf(x), cert.volume_cdf(x));
        }
        assert!(!d.is_monodisperse());
    }
    // A pure monodisperse end of a blend sweep is monodisperse.
    let fine_end =
        SizeDistribution::mixture(vec![(1.0, mono(10.0)), (0.0, mono(60.0))], Basis::Volume)
            .unwrap();
    assert!(fine_end.is_monodisperse());
    assert_eq!((fine_end.d_min(), fine_end.d_max(), fine_end.sample(0.7)), (10.0, 10.0, 10.0));
}

#[test]
fn bad_mixtures_name_every_field() {
    let ln = || SizeDistribution::lognormal(8.0, 0.5, None, None, Basis::Volume).unwrap();
    assert_eq!(fields(SizeDistribution::mixture(vec![], Basis::Volume)), ["components"]);
    assert_eq!(
        fields(SizeDistribution::mixture(vec![(0.3, ln()), (0.6, mono(5.0))], Basis::Volume)),
        ["components"]
    );
    assert_eq!(
        fields(SizeDistribution::mixture(
            vec![(1.2, ln()), (-0.2, mono(5.0)), (f64::NAN, mono(1.0))],
            Basis::Volume
        )),
        ["components/0/fraction", "components/1/fraction", "components/2/fraction"]
    );
    let nested = binary();
    assert_eq!(
        fields(SizeDistribution::mixture(vec![(0.5, nested), (0.5, ln())], Basis::Volume)),
        ["components/0/psd/kind"]
    );
    let many = (0..=MAX_MIXTURE_COMPONENTS).map(|_| (0.0, mono(1.0))).collect();
    assert_eq!(fields(SizeDistribution::mixture(many, Basis::Volume)), ["components"]);
}

#[test]
fn fractions_are_set_in_a_mixture_s_json() {
    let mut v = json!({"kind": "mixture", "components": [
        {"fraction": 0.5, "psd": {"kind": "monodisperse", "diameter_um": 10}},
        {"fraction": 0.5, "psd": {"kind": "monodisperse", "diameter_um": 60}}]});
    set_mixture_fractions(&mut v, &[0.2, 0.8]).unwrap();
    assert_eq!(v["components"][0]["fraction"], json!(0.2));
    assert_eq!(v["components"][1]["fraction"], json!(0.8));
    assert_eq!(v["components"][1]["psd"]["diameter_um"], json!(60));
    assert!(set_mixture_fractions(&mut v, &[1.0]).is_err());
    assert!(set_mixture_fractions(&mut json!({"kind": "uniform"}), &[1.0]).is_err());
}
