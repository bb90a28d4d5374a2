//! Numerical cross-check of the closed-form arcs (docs/model.md 6, "paths"): the paper's
//! equations of motion, integrated with classical fourth-order Runge-Kutta, land on the
//! points that [`Arc`] and [`Trig`] give in closed form, to 1e-9 relative to the contact
//! distance `D`.
//!
//! The paper's (3) is singular at rest (`V0 = 0`), and without friction the path does not
//! depend on the speed, so the equations are integrated in arc length `s` (docs/model.md 3):
//! `dX/ds` is the unit tangent of the constrained steepest descent.
//! - One support `M`: the paper's (4) with its misprint fixed
//!   (`sin phi = (y_F - y_M) / rho_h`), `dX/ds = (sin theta cos phi, sin theta sin phi,
//!   -cos theta)`, which is `-z` projected orthogonally to `n_M`, normalised.
//! - Two supports `A, B`: the paper's (8)-(9) (velocity orthogonal to `MF` and `LF`),
//!   `dX/ds = -z` projected orthogonally to `span{n_A, n_B}`, normalised.
//!
//! Integrator: classical RK4, fixed step `ds = D / 10^3` (the truncation error scales as
//! `ds^4`: about 5e-11 D at `ds = D / 100`, so some 5e-15 D here, below the round-off of
//! the ~1e3 steps; `D / 10^4` gives no better than ~5e-14 D), no re-projection onto the
//! constraint (the exact flow keeps every `|X - c_k|` constant, so the drift off the
//! surfaces measures the integrator's own error and is asserted small instead of being
//! hidden). An event `g(X) = 0` is located inside the last step by bisection on the length
//! of a partial RK4 step, down to round-off.

use super::contact::{Choice, Contact, Obstacle, Shape, choose_motion};
use super::path::{Arc, Trig};
use crate::math::{Real, Vec3};

const Z: Vec3 = Vec3::new(0.0, 0.0, 1.0);
/// docs/model.md 6: paths equal to the integrated equations to 1e-9 relative.
const TOL: Real = 1e-9;
/// RK4 steps per contact distance.
const STEPS_PER_D: Real = 1e3;

/// The paper's (4) direction on the meridian of `M` (centre `c`), with the misprint fixed:
/// `sin theta = (z_F - z_M) / |MF|`, `sin phi = (y_F - y_M) / rho_h`,
/// `cos phi = (x_F - x_M) / rho_h`.
fn paper_meridian_dir(x: &Vec3, c: &Vec3) -> Vec3 {
    let d = x - c;
    let mf = d.norm();
    let rho_h = (d.x * d.x + d.y * d.y).sqrt();
    let (sin_t, cos_t) = (d.z / mf, rho_h / mf);
    let (cos_p, sin_p) = (d.x / rho_h, d.y / rho_h);
    Vec3::new(sin_t * cos_p, sin_t * sin_p, -cos_t)
}

/// The same with the paper's misprint as printed: `sin phi = (y_F - y_M) / |MF|`.
fn misprinted_meridian_dir(x: &Vec3, c: &Vec3) -> Vec3 {
    let d = x - c;
    let mf = d.norm();
    let rho_h = (d.x * d.x + d.y * d.y).sqrt();
    let (sin_t, cos_t) = (d.z / mf, rho_h / mf);
    let (cos_p, sin_p) = (d.x / rho_h, d.y / mf);
    Vec3::new(sin_t * cos_p, sin_t * sin_p, -cos_t)
}

/// Unit steepest descent at `x` constrained to keep every distance `|x - c_k|`:
/// `-z` projected orthogonally to the span of the normals (Gram-Schmidt), normalised.
fn descent_dir(x: &Vec3, centres: &[Vec3]) -> Vec3 {
    let mut basis: Vec<Vec3> = Vec::with_capacity(centres.len());
    for c in centres {
        let mut n = (x - c).normalize();
        for b in &basis {
            n -= b * b.dot(&n);
        }
        basis.push(n.normalize());
    }
    let mut v = -Z;
    for b in &basis {
        v -= b * b.dot(&v);
    }
    v.normalize()
}

/// The paper's (8)-(9) for two supports: the unit vector orthogonal to both `MF` and `LF`,
/// pointing down (`w_F < 0`).
fn paper_two_support_dir(x: &Vec3, ca: &Vec3, cb: &Vec3) -> Vec3 {
    let t = (x - ca).cross(&(x - cb)).normalize();
    if t.z > 0.0 { -t } else { t }
}

/// Reactions per unit weight on two supports, `lambda = G^-1 [n_k . z]`.
fn reactions(x: &Vec3, ca: &Vec3, cb: &Vec3) -> (Real, Real) {
    let (na, nb) = ((x - ca).normalize(), (x - cb).normalize());
    let c = na.dot(&nb);
    let det = 1.0 - c * c;
    ((na.z - c * nb.z) / det, (nb.z - c * na.z) / det)
}

fn rk4_step(field: &impl Fn(&Vec3) -> Vec3, x: &Vec3, h: Real) -> Vec3 {
    let k1 = field(x);
    let k2 = field(&(x + k1 * (h / 2.0)));
    let k3 = field(&(x + k2 * (h / 2.0)));
    let k4 = field(&(x + k3 * h));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// The end of an integration: the point where the event function reached zero and the arc
/// length travelled.
struct Run {
    end: Vec3,
    s: Real,
}

/// Integrates `dX/ds = field(X)` from `x0` with step `ds` until `g` first goes from
/// positive to `<= 0`, then locates the crossing inside the last step by bisection on the
/// partial step length. Panics if no crossing within `s_max`.
fn integrate_to_event(
    field: impl Fn(&Vec3) -> Vec3,
    g: impl Fn(&Vec3) -> Real,
    x0: Vec3,
    ds: Real,
    s_max: Real,
) -> Run {
    assert!(g(&x0) > 0.0, "event function must start positive");
    let mut x = x0;
    let mut s = 0.0;
    while s < s_max {
        let x1 = rk4_step(&field, &x, ds);
        if g(&x1) > 0.0 {
            x = x1;
            s += ds;
            continue;
        }
        let (mut lo, mut hi) = (0.0, ds);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if g(&rk4_step(&field, &x, mid)) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (xl, xh) = (rk4_step(&field, &x, lo), rk4_step(&field, &x, hi));
        let (end, h) = if g(&xl).abs() <= g(&xh).abs() { (xl, lo) } else { (xh, hi) };
        return Run { end, s: s + h };
    }
    panic!("no event within s = {s_max}");
}

fn sphere(id: u32, c: Vec3, reach: Real) -> Contact {
    Contact { obstacle: Obstacle::Sphere(id), shape: Shape::Ball { c, reach }, bond: 0.0 }
}

/// `|a - b| / d`.
fn rel(a: &Vec3, b: &Vec3, d: Real) -> Real {
    (a - b).norm() / d
}

/// Point at polar angle `polar` (from the top) and azimuth `azim` on the sphere `(c, reach)`.
fn on_sphere(c: Vec3, reach: Real, polar: Real, azim: Real) -> Vec3 {
    c + Vec3::new(polar.sin() * azim.cos(), polar.sin() * azim.sin(), polar.cos()) * reach
}

/// The closed-form motion from `x0` on the given supports, as the engine chooses it.
fn engine_choice(contacts: &[Contact], x0: &Vec3) -> Choice {
    choose_motion(contacts, x0, &[], &[], 1.0).expect("a valid motion")
}

/// One meridian slide on `M = (c, reach)` from `x0`, checked against RK4 of the paper's
/// (3)-(4): the release at the equator, the arc length, and the points at a few
/// intermediate heights. Returns the worst relative deviation.
fn check_meridian(c: Vec3, reach: Real, x0: Vec3) -> Real {
    let contacts = [sphere(0, c, reach)];
    let ch = engine_choice(&contacts, &x0);
    assert_eq!(ch.len, 1, "one support");
    let arc = Arc::meridian(c, reach, x0, ch.v).expect("a descending meridian");
    let nz = arc.normal_z(&c, reach);
    let t_rel = nz.first_descent_root(arc.t_low).expect("release at the equator");
    let cf_end = arc.point(t_rel);

    let ds = reach / STEPS_PER_D;
    let s_max = 4.0 * reach;
    let field = |x: &Vec3| paper_meridian_dir(x, &c);
    let n_z = |x: &Vec3| (x - c).z / (x - c).norm();
    let run = integrate_to_event(field, n_z, x0, ds, s_max);

    let mut worst = rel(&run.end, &cf_end, reach);
    // Arc length: the closed form travels rho t.
    worst = worst.max((run.s - arc.rho * t_rel).abs() / reach);
    // The integrator stayed on M by itself (no re-projection).
    worst = worst.max(((run.end - c).norm() - reach).abs() / reach);
    // The projected-gravity field is the same path.
    let run_p = integrate_to_event(|x: &Vec3| descent_dir(x, &[c]), n_z, x0, ds, s_max);
    worst = worst.max(rel(&run_p.end, &cf_end, reach));

    // Intermediate points: same height, same point.
    let (z0, z1) = (x0.z, cf_end.z);
    for k in 1..=4 {
        let zk = z0 + (z1 - z0) * k as Real / 5.0;
        let tk = arc.plane_gap(&Z, zk).first_descent_root(t_rel).expect("height on the arc");
        let rk = integrate_to_event(field, |x: &Vec3| x.z - zk, x0, ds, s_max);
        worst = worst.max(rel(&rk.end, &arc.point(tk), reach));
        worst = worst.max((rk.s - arc.rho * tk).abs() / reach);
        // The paper's direction field is the projected gravity.
        let x = arc.point(tk);
        worst = worst.max((paper_meridian_dir(&x, &c) - descent_dir(&x, &[c])).norm());
    }
    assert!(worst < TOL, "meridian: closed form off RK4 by {worst:e} D");

    // Sensitivity: a wrong closed form (release at n_z = 0.1) is far off the RK4 end.
    let wrong = Trig { c: nz.c - 0.1, ..nz }.first_descent_root(arc.t_low).unwrap();
    let off = rel(&arc.point(wrong), &run.end, reach);
    assert!(off > 1e-2, "wrong release only {off:e} D off");
    worst
}

/// The circle of two supports, built as `arc_events.rs`'s `arc_for` does (docs/model.md 3.2).
fn two_support_circle(ca: Vec3, da: Real, cb: Vec3, db: Real) -> (Vec3, Vec3, Real) {
    let ab = cb - ca;
    let d = ab.norm();
    let u = ab / d;
    let a = (d * d + da * da - db * db) / (2.0 * d);
    (ca + u * a, u, (da * da - a * a).sqrt())
}

/// A point on the circle `(p, u, rho)` at angle `alpha` from its top, turned by `+u x top`.
fn on_circle(p: Vec3, u: Vec3, rho: Real, alpha: Real) -> Vec3 {
    let top = (Z - u * u.z).normalize();
    let side = u.cross(&top);
    p + (top * alpha.cos() + side * alpha.sin()) * rho
}

/// Release closed form as in `arc_events.rs`'s `reactions_along`: `lambda_k` along the arc as
/// `Trig`s, `n_A . n_B` constant on the circle.
fn reaction_trigs(arc: &Arc, ca: &Vec3, da: Real, cb: &Vec3, db: Real) -> [Trig; 2] {
    let f0 = arc.point(0.0);
    let cab = (f0 - ca).normalize().dot(&(f0 - cb).normalize());
    let det = 1.0 - cab * cab;
    let (ga, gb) = (arc.normal_z(ca, da), arc.normal_z(cb, db));
    let comb = |p: &Trig, q: &Trig| Trig {
        a: (p.a - cab * q.a) / det,
        b: (p.b - cab * q.b) / det,
        c: (p.c - cab * q.c) / det,
    };
    [comb(&ga, &gb), comb(&gb, &ga)]
}

/// One roll on supports `A, B` from `x0`, checked against RK4 of the paper's (6)-(10) up to
/// the first release. Returns the worst relative deviation and which support released.
fn check_two_supports(
    ca: Vec3,
    da: Real,
    cb: Vec3,
    db: Real,
    x0: Vec3,
    symmetric: bool,
) -> (Real, usize) {
    let contacts = [sphere(0, ca, da), sphere(1, cb, db)];
    let ch = engine_choice(&contacts, &x0);
    assert_eq!(ch.len, 2, "two supports at the start");
    let (p, u, rho) = two_support_circle(ca, da, cb, db);
    let arc = Arc::circle(p, u, rho, x0, ch.v).expect("a descending circle");
    let lam = reaction_trigs(&arc, &ca, da, &cb, db);
    let roots = lam.map(|g| g.first_descent_root(arc.t_low));
    let (first, t_rel) = match roots {
        [Some(a), Some(b)] if b < a => (1, b),
        [Some(a), _] => (0, a),
        [None, Some(b)] => (1, b),
        [None, None] => panic!("no release without adhesion"),
    };
    let cf_end = arc.point(t_rel);
    let dm = da.min(db);

    let ds = dm / STEPS_PER_D;
    let s_max = 4.0 * rho;
    let field = |x: &Vec3| descent_dir(x, &[ca, cb]);
    let lam_min = |x: &Vec3| {
        let (a, b) = reactions(x, &ca, &cb);
        a.min(b)
    };
    let run = integrate_to_event(field, lam_min, x0, ds, s_max);
    let mut worst = rel(&run.end, &cf_end, dm);
    worst = worst.max((run.s - rho * t_rel).abs() / dm);
    // No re-projection: the drift off both surfaces is the integrator's.
    worst = worst.max(((run.end - ca).norm() - da).abs() / da);
    worst = worst.max(((run.end - cb).norm() - db).abs() / db);
    // The support that RK4 lets go is the closed form's.
    // (Skipped when both let go together, as on a symmetric pair.)
    let (la, lb) = reactions(&run.end, &ca, &cb);
    if let [Some(a), Some(b)] = roots
        && (a - b).abs() > 1e-6
    {
        assert_eq!(usize::from(lb < la), first, "released support");
    }
    // The engine's reactions at the start agree with the Trigs.
    worst =
        worst.max((ch.lambda[0] - lam[0].at(0.0)).abs()).max((ch.lambda[1] - lam[1].at(0.0)).abs());

    // Intermediate points at the same height; the paper's (8)-(9) direction agrees.
    let (z0, z1) = (x0.z, cf_end.z);
    for k in 1..=4 {
        let zk = z0 + (z1 - z0) * k as Real / 5.0;
        let tk = arc.plane_gap(&Z, zk).first_descent_root(t_rel).expect("height on the arc");
        let rk = integrate_to_event(field, |x: &Vec3| x.z - zk, x0, ds, s_max);
        worst = worst.max(rel(&rk.end, &arc.point(tk), dm));
        let x = arc.point(tk);
        worst =
            worst.max((paper_two_support_dir(&x, &ca, &cb) - descent_dir(&x, &[ca, cb])).norm());
    }
    assert!(worst < TOL, "two supports: closed form off RK4 by {worst:e} D");

    // Sensitivity: wrong closed forms are far off the RK4 end: the release where the
    // support's lambda has halved, or (unless the pair is symmetric, where it is right)
    // where its n_z = 0 (the Gram inverse left out).
    let g = lam[first];
    let half = Trig { c: g.c - 0.5 * g.at(0.0), ..g }.first_descent_root(arc.t_low).unwrap();
    let off = rel(&arc.point(half), &run.end, dm);
    assert!(off > 1e-2, "wrong release only {off:e} D off");
    let (cw, dw) = if first == 0 { (ca, da) } else { (cb, db) };
    if !symmetric {
        let t = arc.normal_z(&cw, dw).first_descent_root(arc.t_low).unwrap();
        let off = rel(&arc.point(t), &run.end, dm);
        assert!(off > 1e-2, "release at n_z = 0 only {off:e} D off");
    }
    (worst, first)
}

#[test]
fn rk4_meridian_slide_to_equator() {
    // M: R = 35 um at (10, -20, 30); falling r = 25 um: D = 60 um. Start 20 degrees off the
    // top, azimuth 40 degrees (neither axis-aligned).
    let (c, reach) = (Vec3::new(10.0, -20.0, 30.0), 60.0);
    let w = check_meridian(c, reach, on_sphere(c, reach, 20f64.to_radians(), 40f64.to_radians()));
    // Very near the top, and just above the equator on the other side.
    let w = w.max(check_meridian(c, reach, on_sphere(c, reach, 1e-3, -2.5)));
    let w = w.max(check_meridian(c, reach, on_sphere(c, reach, 80f64.to_radians(), 3.0)));
    eprintln!("rk4 meridian: worst deviation {w:e} D");
}

#[test]
fn rk4_meridian_on_small_sphere_under_large_one() {
    // M: R = 3 um; falling r = 80 um: D = 83 um. Azimuth in the third quadrant.
    let (c, reach) = (Vec3::new(-140.0, 55.0, 3.0), 83.0);
    let w = check_meridian(c, reach, on_sphere(c, reach, 0.6, 200f64.to_radians()));
    eprintln!("rk4 meridian small under large: worst deviation {w:e} D");
}

#[test]
fn rk4_misprinted_paper_direction_is_not_tangent() {
    // With sin phi = (y_F - y_M)/|MF| as printed, the paper's (4) leaves the sphere.
    let (c, reach) = (Vec3::new(10.0, -20.0, 30.0), 60.0);
    let x = on_sphere(c, reach, 0.5, 1.0);
    let n = (x - c) / reach;
    assert!(paper_meridian_dir(&x, &c).dot(&n).abs() < 1e-15);
    assert!(misprinted_meridian_dir(&x, &c).dot(&n).abs() > 1e-2);
}

#[test]
fn rk4_roll_on_two_equal_supports() {
    // A, B: R = 30 um at the same height, 70 um apart; falling r = 30 um: D = 60 um.
    // Symmetric: both reactions vanish together where n_z = 0.
    let (ca, cb, d) = (Vec3::new(0.0, 0.0, 30.0), Vec3::new(70.0, 0.0, 30.0), 60.0);
    let (p, u, rho) = two_support_circle(ca, d, cb, d);
    let x0 = on_circle(p, u, rho, 30f64.to_radians());
    let (w, _) = check_two_supports(ca, d, cb, d, x0, true);
    eprintln!("rk4 two equal supports: worst deviation {w:e} D");
}

#[test]
fn rk4_roll_on_two_unequal_supports() {
    // Two pairs of different radii and heights, neither symmetric.
    // 1. A: R = 20 um on the floor; B: R = 45 um, higher and off-axis; falling r = 25 um:
    //    D_A = 45, D_B = 70 um. B lets go first.
    // 2. A: R = 40 um, high; B: R = 15 um on the floor, off-axis; falling r = 20 um:
    //    D_A = 60, D_B = 35 um. A lets go first.
    let pairs = [
        (Vec3::new(0.0, 0.0, 20.0), 45.0, Vec3::new(70.0, 15.0, 45.0), 70.0, 1),
        (Vec3::new(0.0, 0.0, 40.0), 60.0, Vec3::new(60.0, -25.0, 15.0), 35.0, 0),
    ];
    let mut worst: Real = 0.0;
    for (ca, da, cb, db, expect) in pairs {
        let (p, u, rho) = two_support_circle(ca, da, cb, db);
        for alpha in [0.3, -0.5, 0.05] {
            let x0 = on_circle(p, u, rho, alpha);
            let (w, first) = check_two_supports(ca, da, cb, db, x0, false);
            assert_eq!(first, expect, "released support");
            worst = worst.max(w);
        }
    }
    eprintln!("rk4 two unequal supports: worst deviation {worst:e} D");
}

#[test]
fn rk4_slide_until_hit() {
    // Slide on M (R = 40, r = 20: D = 60) towards C (R = 25: D_C = 45), off C's plane.
    let (c, reach) = (Vec3::new(0.0, 0.0, 40.0), 60.0);
    let (cc, dc) = (Vec3::new(75.0, 30.0, 5.0), 45.0);
    let x0 = on_sphere(c, reach, 25f64.to_radians(), 10f64.to_radians());
    let contacts = [sphere(0, c, reach)];
    let ch = engine_choice(&contacts, &x0);
    let arc = Arc::meridian(c, reach, x0, ch.v).unwrap();
    let t_rel = arc.normal_z(&c, reach).first_descent_root(arc.t_low).unwrap();
    let t_hit = arc.ball_gap(&cc, dc).first_descent_root(arc.t_low).expect("a hit");
    assert!(t_hit < t_rel, "the hit comes before the release");
    let cf = arc.point(t_hit);

    let ds = reach / STEPS_PER_D;
    let gap = |x: &Vec3| (x - cc).norm() - dc;
    let run = integrate_to_event(|x: &Vec3| paper_meridian_dir(x, &c), gap, x0, ds, 4.0 * reach);
    let mut worst = rel(&run.end, &cf, reach);
    worst = worst.max((run.s - reach * t_hit).abs() / reach);
    worst = worst.max(((run.end - c).norm() - reach).abs() / reach);
    assert!(worst < TOL, "hit: closed form off RK4 by {worst:e} D");
    // The engine then rolls on M and C.
    let contacts = [sphere(0, c, reach), sphere(1, cc, dc)];
    assert_eq!(engine_choice(&contacts, &cf).len, 2);

    // Sensitivity: C's reach off by 1e-7 relative moves the hit by more than the tolerance;
    // and a release at n_z = 0.1 instead of the hit is far off.
    let t_bad = arc.ball_gap(&cc, dc * (1.0 + 1e-7)).first_descent_root(arc.t_low).unwrap();
    let off = rel(&arc.point(t_bad), &run.end, reach);
    assert!(off > 10.0 * TOL, "perturbed hit only {off:e} D off");
    let nz = arc.normal_z(&c, reach);
    let wrong = Trig { c: nz.c - 0.1, ..nz }.first_descent_root(arc.t_low).unwrap();
    assert!(rel(&arc.point(wrong), &run.end, reach) > 1e-2);
    eprintln!("rk4 hit: worst deviation {worst:e} D (1e-7 perturbation: {off:e} D)");
}
