use powderbed::engine::{deposit_with_stats, validate_packing, NoObserver};
use powderbed::psd::SizeDistribution;
use powderbed::spec::*;
fn main() {
    let n: u64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(20000);
    let l: f64 = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(30.0);
    let stick: bool = std::env::args().nth(3).is_some();
    let spec = JobSpec {
        psd: SizeDistribution::monodisperse(1.0),
        lx_um: l, ly_um: l, layer_height_um: None, particles: Some(n),
        boundary: Boundary::Periodic,
        adhesion: if stick { Some(Adhesion { hamaker_j: 1e-19, gap_nm: 20.0, density_kg_m3: 8000.0, bond_threshold: 0.0 }) } else { None },
        seed: None, analysis: AnalysisParams::default(),
    };
    let t = std::time::Instant::now();
    let (p, st) = deposit_with_stats(&spec, 1, None, &mut NoObserver).unwrap();
    let el = t.elapsed().as_secs_f64();
    println!("{} spheres in {:.3}s = {:.0}/s; events {} anomalies {} heap {} B/sphere", p.spheres.len(), el, p.spheres.len() as f64 / el, st.events, st.anomalies, st.heap_bytes / p.spheres.len());
    println!("rest counts {:?}", p.rest_counts());
    // crude bulk fraction: count centre volume in slab 3..H-3 with exact caps
    let h = p.spheres.iter().map(|s| s.center.z + s.radius).fold(0.0, f64::max);
    let zt = (h * 0.7).max(4.0); let zb = 3.0;
    let mut vol = 0.0;
    for s in &p.spheres { let r = s.radius; let lo = (s.center.z - r).max(zb); let hi = (s.center.z + r).min(zt); if hi > lo { 
        let f = |z: f64| { let u = (z - s.center.z).clamp(-r, r); std::f64::consts::PI * (r*r*u - u*u*u/3.0) }; vol += f(hi) - f(lo); } }
    println!("fraction in slab {zb}..{zt:.2} = {:.4}", vol / (l * l * (zt - zb)));
    let mut cn = 0.0; let mut k = 0;
    for s in &p.spheres { if s.center.z > zb && s.center.z < zt { cn += s.contacts as f64; k += 1; } }
    println!("coordination in slab {:.4} over {k}", cn / k as f64);
    if let Ok(ids) = std::env::var("SHOW") { for id in ids.split(',') { let i: usize = id.parse().unwrap(); println!("{i}: {:?}", p.spheres[i]); } }
    match validate_packing(&p, spec.adhesion.as_ref()) { Ok(()) => println!("valid"), Err(e) => { println!("INVALID: {}", e.len()); for x in e.iter().take(10) { println!("  {x}"); } } }
}
#[allow(dead_code)]
fn dbg() {}
