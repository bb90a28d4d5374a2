//! The invariant checker (after parry's `bvh_validation.rs`): tests and debug builds run it
//! on every packing they make.
//!
//! Checks, for every sphere: inside the domain and above the floor; no overlap with any
//! other beyond `OVERLAP_REL` of the contact distance; supports placed earlier; and that it
//! rests as its kind says — `floor` touching `z = 0`, `three` touching three supports whose
//! reactions hold (`lambda_k >= -Bo_k`), `two` and `hang` balanced (the weight equals the
//! reactions) with every reaction within its adhesion, `two`/`hang`/`stuck` only with
//! adhesion, `stuck` touching a sphere.

use super::grid::HGrid;
use crate::adhesion::BondModel;
use crate::jobspec::Adhesion;
use crate::math::{OVERLAP_REL, Real, SUPPORT_TOUCH_REL, Vec3, min_image};
use crate::packing::Boundary;
use crate::packing::{NO_SUPPORT, Packing, RestKind, SUPPORT_FLOOR, SUPPORT_WALL0};

/// Slack on reactions for the checker: looser than the engine's own, since the checker
/// recomputes normals from the stored (rounded) centres.
const REACTION_SLACK: Real = 1e-6;

/// Checks the packing's invariants; returns the first problems found (at most 20).
pub fn validate_packing(p: &Packing, adhesion: Option<&Adhesion>) -> Result<(), Vec<String>> {
    check(p, adhesion, true)
}

/// [`validate_packing`] for a spread bed (docs/model.md 7): a released sphere may rest on a
/// sphere dropped after it, so supports need not have been placed earlier.
pub fn validate_spread_packing(
    p: &Packing,
    adhesion: Option<&Adhesion>,
) -> Result<(), Vec<String>> {
    check(p, adhesion, false)
}

fn check(
    p: &Packing,
    adhesion: Option<&Adhesion>,
    supports_earlier: bool,
) -> Result<(), Vec<String>> {
    let mut errs = Vec::new();
    let n = p.spheres.len();
    if n == 0 {
        return Ok(());
    }
    let periodic = p.boundary == Boundary::Periodic;
    let (px, py) = if periodic { (p.lx, p.ly) } else { (Real::INFINITY, Real::INFINITY) };
    let d_max = p.d_max();
    let d_min = p.spheres.iter().map(|s| 2.0 * s.radius).fold(Real::INFINITY, Real::min);
    let bonds = adhesion.map(BondModel::new);
    let mut grid = HGrid::new(p.lx, p.ly, d_min, d_max, periodic, n as u64);
    let rel = |i: usize, j: usize| -> Vec3 {
        let (a, b) = (p.spheres[i].center, p.spheres[j].center);
        Vec3::new(min_image(a.x - b.x, px), min_image(a.y - b.y, py), a.z - b.z)
    };
    for (i, s) in p.spheres.iter().enumerate() {
        let mut err = |m: String| {
            if errs.len() < 20 {
                errs.push(format!("sphere {i}: {m}"));
            }
        };
        let r = s.radius;
        if r.is_nan() || r <= 0.0 || !s.center.iter().all(|x| x.is_finite()) {
            err(format!("bad radius {r} or centre {:?}", s.center));
            continue;
        }
        if s.center.z < r * (1.0 - OVERLAP_REL) {
            err(format!("below the floor: z = {}, r = {r}", s.center.z));
        }
        let inside = |x: Real, l: Real| {
            if periodic {
                (0.0..l).contains(&x)
            } else {
                x >= r * (1.0 - OVERLAP_REL) && x <= l - r * (1.0 - OVERLAP_REL)
            }
        };
        if !inside(s.center.x, p.lx) || !inside(s.center.y, p.ly) {
            err(format!("outside the domain: {:?}", s.center));
        }
        // Overlaps with earlier spheres.
        grid.for_each_near_box(s.center, s.center, r, |e, _| {
            let j = e.id;
            let d = rel(i, j as usize).norm();
            let reach = r + p.spheres[j as usize].radius;
            if d < reach * (1.0 - OVERLAP_REL) {
                err(format!("overlaps sphere {j}: distance {d}, contact distance {reach}"));
            }
        });
        if let Err(e) = grid.insert(i as u32, s.center, r) {
            errs.push(format!("cannot check further: {e}"));
            break;
        }
        // A sphere support the checks below can read: placed earlier (any other sphere of
        // a spread bed).
        let placed_before = |k: u32| {
            let k = k as usize;
            k < n && k != i && (!supports_earlier || k < i)
        };
        for &k in &s.supports {
            if k < SUPPORT_WALL0 - 3 && !placed_before(k) {
                err(format!("support {k} was not placed earlier"));
            }
        }
        let used: Vec<u32> = s.supports.iter().copied().filter(|&k| k != NO_SUPPORT).collect();
        let needs_adhesion = matches!(s.rest, RestKind::Two | RestKind::Hang | RestKind::Stuck);
        if needs_adhesion && adhesion.is_none() {
            err(format!("rest kind {} without adhesion", s.rest.as_str()));
        }
        // Normal, contact distance and bond of each support, as seen from this sphere.
        let mut normals: Vec<(Vec3, Real)> = Vec::new();
        for &k in &used {
            if k == SUPPORT_FLOOR {
                normals.push((Vec3::z(), 0.0));
            } else if k >= SUPPORT_WALL0 - 3 {
                let w = SUPPORT_WALL0 - k;
                let (n, gap) = match w {
                    0 => (Vec3::x(), s.center.x - r),
                    1 => (-Vec3::x(), p.lx - r - s.center.x),
                    2 => (Vec3::y(), s.center.y - r),
                    _ => (-Vec3::y(), p.ly - r - s.center.y),
                };
                if gap.abs() > SUPPORT_TOUCH_REL * r {
                    err(format!("wall support {w} not touched (gap {gap})"));
                }
                normals.push((n, 0.0));
            } else if placed_before(k) {
                let o = &p.spheres[k as usize];
                let d = rel(i, k as usize);
                let reach = r + o.radius;
                let gap = d.norm() - reach;
                if gap.abs() > SUPPORT_TOUCH_REL * reach {
                    err(format!("support {k} not touched (gap {gap})"));
                }
                let bo = bonds.map_or(0.0, |b| b.bond_number(r, o.radius));
                normals.push((d.normalize(), bo));
            }
        }
        match s.rest {
            RestKind::Floor => {
                if (s.center.z - r).abs() > SUPPORT_TOUCH_REL * r {
                    err(format!("floor rest at z = {} for r = {r}", s.center.z));
                }
            }
            RestKind::Three => {
                if normals.len() != 3 {
                    err(format!("three-point rest with {} supports", normals.len()));
                } else {
                    let (a, b, c) = (normals[0].0, normals[1].0, normals[2].0);
                    let det = a.dot(&b.cross(&c));
                    let z = Vec3::z();
                    let l = [
                        z.dot(&b.cross(&c)) / det,
                        a.dot(&z.cross(&c)) / det,
                        a.dot(&b.cross(&z)) / det,
                    ];
                    for (k, lk) in l.iter().enumerate() {
                        if !(lk.is_finite() && *lk >= -normals[k].1 - REACTION_SLACK) {
                            err(format!("support {} pulls: lambda = {lk}", used[k]));
                        }
                    }
                }
            }
            RestKind::Stuck => {
                if !used.iter().any(|&k| placed_before(k)) {
                    err("stuck without touching a sphere".into());
                }
            }
            RestKind::Two | RestKind::Hang => {
                let want = if s.rest == RestKind::Two { 2 } else { 1 };
                if normals.len() != want {
                    err(format!("{} rest with {} supports", s.rest.as_str(), normals.len()));
                } else {
                    // At rest the weight is balanced: z = sum lambda_k n_k with every
                    // lambda_k >= -Bo_k (tension up to the adhesion).
                    let z = Vec3::z();
                    let l: Vec<Real> = if want == 1 {
                        vec![normals[0].0.z]
                    } else {
                        let (a, b) = (normals[0].0, normals[1].0);
                        let c = a.dot(&b);
                        let det = 1.0 - c * c;
                        vec![(a.z - c * b.z) / det, (b.z - c * a.z) / det]
                    };
                    let residual =
                        normals.iter().zip(&l).fold(z, |acc, ((n, _), lk)| acc - n * *lk);
                    if residual.norm() > REACTION_SLACK {
                        err(format!(
                            "{} rest out of balance by {}",
                            s.rest.as_str(),
                            residual.norm()
                        ));
                    }
                    for (k, lk) in l.iter().enumerate() {
                        if !(lk.is_finite() && *lk >= -normals[k].1 - REACTION_SLACK) {
                            err(format!("support {} cannot hold: lambda = {lk}", used[k]));
                        }
                    }
                }
            }
        }
    }
    if errs.is_empty() { Ok(()) } else { Err(errs) }
}
