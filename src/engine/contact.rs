//! Contacts of the falling sphere and the choice of its motion (docs/model.md 3.1).
//!
//! A contact is a settled sphere, the floor or a wall that the falling sphere touches within
//! `CONTACT_REL`. From the set `C` of contacts the active subset `S` (at most three, normals
//! linearly independent) and the motion `v` are chosen: `v_S` is `-z` projected on the
//! orthogonal complement of the normals of `S`, the reactions per unit weight are
//! `lambda_S = G^-1 [n_k . z]`, and `S` is valid when every `lambda_k >= -Bo_k` and `v_S`
//! does not push into any other contact. The valid `S` with most members wins; ties go to the
//! largest `|v|^2`, then to the smallest sorted tuple of ids (floor and walls first).

use crate::math::{CONTACT_REL, GRAM_DET_MIN, Real, VALIDITY_EPS, Vec3};
use crate::packing::{SUPPORT_FLOOR, SUPPORT_WALL0};
use smallvec::SmallVec;

/// What the falling sphere touches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Obstacle {
    /// The substrate `z = 0`.
    Floor,
    /// Wall `k`: 0 at `x = 0`, 1 at `x = Lx`, 2 at `y = 0`, 3 at `y = Ly`.
    Wall(u8),
    /// A settled sphere, by id.
    Sphere(u32),
}

impl Obstacle {
    /// Sort key of docs/model.md 3.1's tie rule: floor and walls sort first.
    pub fn key(self) -> u64 {
        match self {
            Obstacle::Floor => 0,
            Obstacle::Wall(k) => 1 + k as u64,
            Obstacle::Sphere(id) => 16 + id as u64,
        }
    }

    /// The id recorded in [`crate::packing::Sphere::supports`].
    pub fn support_id(self) -> u32 {
        match self {
            Obstacle::Floor => SUPPORT_FLOOR,
            Obstacle::Wall(k) => SUPPORT_WALL0 - k as u32,
            Obstacle::Sphere(id) => id,
        }
    }
}

/// The surface on which the falling sphere's centre moves while it keeps a contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// The centre stays on the plane `n . F = off` (`n` the unit inward normal).
    Plane { n: Vec3, off: Real },
    /// The centre stays at distance `reach = R + r` from `c` (the image of the settled
    /// sphere's centre nearest the falling sphere).
    Ball { c: Vec3, reach: Real },
}

/// One member of the contact set `C`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    pub obstacle: Obstacle,
    pub shape: Shape,
    /// Bond number `Bo_k` (0 for planes and without adhesion).
    pub bond: Real,
}

impl Contact {
    /// Signed gap between the falling centre `f` and its constraint surface, micrometres.
    #[inline]
    pub fn gap(&self, f: &Vec3) -> Real {
        match self.shape {
            Shape::Plane { n, off } => n.dot(f) - off,
            Shape::Ball { c, reach } => (f - c).norm() - reach,
        }
    }

    /// Unit normal at `f`, pointing from the obstacle towards the falling sphere.
    #[inline]
    pub fn normal(&self, f: &Vec3) -> Vec3 {
        match self.shape {
            Shape::Plane { n, .. } => n,
            Shape::Ball { c, .. } => (f - c).normalize(),
        }
    }

    /// Whether `f` touches within `CONTACT_REL` (relative to `reach`, or to the falling
    /// radius `r` for planes).
    pub fn touches(&self, f: &Vec3, r: Real) -> bool {
        match self.shape {
            Shape::Plane { .. } => self.gap(f) <= CONTACT_REL * r,
            Shape::Ball { reach, .. } => self.gap(f) <= CONTACT_REL * reach,
        }
    }

    pub fn is_sphere(&self) -> bool {
        matches!(self.obstacle, Obstacle::Sphere(_))
    }
}

/// The chosen active set and motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Choice {
    /// Indices into the contact slice; the first `len` are used, in increasing order.
    pub members: [usize; 3],
    pub len: usize,
    /// Direction of motion per unit weight; zero means rest.
    pub v: Vec3,
    /// Reactions per unit weight of the members.
    pub lambda: [Real; 3],
}

impl Choice {
    pub fn members(&self) -> &[usize] {
        &self.members[..self.len]
    }

    /// The members' sorted obstacle keys (see [`SetKeys`]).
    pub fn keys(&self, contacts: &[Contact]) -> SetKeys {
        let mut keys = [u64::MAX; 3];
        for (k, &i) in self.members().iter().enumerate() {
            keys[k] = contacts[i].obstacle.key();
        }
        keys[..self.len].sort_unstable();
        keys
    }
}

const Z: Vec3 = Vec3::new(0.0, 0.0, 1.0);

/// Reactions and motion of one candidate set; `None` when its normals are dependent.
fn solve_set(ns: &[Vec3]) -> Option<([Real; 3], Vec3)> {
    match ns.len() {
        0 => Some(([0.0; 3], -Z)),
        1 => {
            let l = ns[0].z;
            Some(([l, 0.0, 0.0], -Z + ns[0] * l))
        }
        2 => {
            let c = ns[0].dot(&ns[1]);
            let det = 1.0 - c * c;
            if det < GRAM_DET_MIN {
                return None;
            }
            let (b0, b1) = (ns[0].z, ns[1].z);
            let l0 = (b0 - c * b1) / det;
            let l1 = (b1 - c * b0) / det;
            let mut v = -Z + ns[0] * l0 + ns[1] * l1;
            // `v` is orthogonal to both normals in exact arithmetic; remove round-off.
            v -= ns[0] * ns[0].dot(&v);
            v -= ns[1] * ns[1].dot(&v);
            Some(([l0, l1, 0.0], v))
        }
        3 => {
            let c12 = ns[1].cross(&ns[2]);
            let det = ns[0].dot(&c12);
            if det * det < GRAM_DET_MIN {
                return None;
            }
            // Rest: z = sum lambda_k n_k, solved by Cramer's rule.
            let l0 = Z.dot(&c12) / det;
            let l1 = ns[0].dot(&Z.cross(&ns[2])) / det;
            let l2 = ns[0].dot(&ns[1].cross(&Z)) / det;
            Some(([l0, l1, l2], Vec3::zeros()))
        }
        _ => None,
    }
}

/// The sorted obstacle keys of a subset, padded with `u64::MAX`: how a rejected subset is
/// named.
pub type SetKeys = [u64; 3];

/// Chooses the active set among `contacts` at the centre `f` (docs/model.md 3.1). Contacts whose
/// obstacle is in `released` (let go at this very point) are never members; subsets named in
/// `rejected` (their motion was found to enter another contact right away) are skipped.
/// `slack` scales the validity tolerance (1 normally). `None` when no subset is valid.
pub fn choose_motion(
    contacts: &[Contact],
    f: &Vec3,
    released: &[Obstacle],
    rejected: &[SetKeys],
    slack: Real,
) -> Option<Choice> {
    // Pushed one by one: `collect` into a small vector costs more than the work here.
    let n = contacts.len();
    let eps = VALIDITY_EPS * slack;
    let mut normals: SmallVec<[Vec3; 8]> = SmallVec::new();
    let mut eligible: SmallVec<[usize; 8]> = SmallVec::new();
    for (i, c) in contacts.iter().enumerate() {
        normals.push(c.normal(f));
        if !released.contains(&c.obstacle) {
            eligible.push(i);
        }
    }
    let mut best: Option<Best> = None;
    // Tries the subset `set` (indices into `contacts`, increasing: `C` is sorted by key, so
    // the keys come out sorted too).
    let try_set = |set: &[usize], best: &mut Option<Best>| {
        let size = set.len();
        let mut ns = [Vec3::zeros(); 3];
        for (k, &i) in set.iter().enumerate() {
            ns[k] = normals[i];
        }
        let Some((lambda, v)) = solve_set(&ns[..size]) else { return };
        for (k, &i) in set.iter().enumerate() {
            if lambda[k] < -contacts[i].bond - eps {
                return;
            }
        }
        for j in 0..n {
            if !set.contains(&j) && v.dot(&normals[j]) < -eps {
                return;
            }
        }
        let mut keys = [u64::MAX; 3];
        for (k, &i) in set.iter().enumerate() {
            keys[k] = contacts[i].obstacle.key();
        }
        debug_assert!(keys[..size].is_sorted());
        if rejected.contains(&keys) {
            return;
        }
        let v2 = v.norm_squared();
        let better = match best {
            None => true,
            Some(b) => v2 > b.v2 || (v2 == b.v2 && keys < b.keys),
        };
        if better {
            let mut members = [0usize; 3];
            members[..size].copy_from_slice(set);
            *best = Some(Best { choice: Choice { members, len: size, v, lambda }, v2, keys });
        }
    };
    // The sets with most members first: the first size with a valid set decides.
    let e = &eligible[..];
    let m = e.len();
    for size in (0..=3usize.min(m)).rev() {
        match size {
            3 => {
                for a in 0..m {
                    for b in a + 1..m {
                        for c in b + 1..m {
                            try_set(&[e[a], e[b], e[c]], &mut best);
                        }
                    }
                }
            }
            2 => {
                for a in 0..m {
                    for b in a + 1..m {
                        try_set(&[e[a], e[b]], &mut best);
                    }
                }
            }
            1 => {
                for &a in e {
                    try_set(&[a], &mut best);
                }
            }
            _ => try_set(&[], &mut best),
        }
        if let Some(b) = best {
            return Some(b.choice);
        }
    }
    None
}

/// The best set of one size so far: its choice, `|v|^2` and sorted keys (docs/model.md 3.1's
/// ties).
#[derive(Clone, Copy)]
struct Best {
    choice: Choice,
    v2: Real,
    keys: SetKeys,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ball(id: u32, c: Vec3, reach: Real) -> Contact {
        Contact { obstacle: Obstacle::Sphere(id), shape: Shape::Ball { c, reach }, bond: 0.0 }
    }

    #[test]
    fn three_supports_under_the_centre_give_rest() {
        // Three unit spheres in an equilateral triangle, the falling one on top of all three.
        let d = 2.0; // reach = R + r = 1 + 1
        let a = 2.0 / 3f64.sqrt(); // circumradius of a triangle of side 2
        let h = (d * d - a * a).sqrt();
        let cs: Vec<Contact> = (0..3)
            .map(|k| {
                let t = 2.0 * std::f64::consts::PI * k as f64 / 3.0;
                ball(k, Vec3::new(a * t.cos(), a * t.sin(), 0.0), d)
            })
            .collect();
        let f = Vec3::new(0.0, 0.0, h);
        let ch = choose_motion(&cs, &f, &[], &[], 1.0).unwrap();
        assert_eq!(ch.len, 3);
        assert_eq!(ch.v, Vec3::zeros());
        // Equal reactions, summing to the weight along z.
        let nz = h / d;
        for k in 0..3 {
            assert!((ch.lambda[k] - 1.0 / (3.0 * nz)).abs() < 1e-12);
        }
    }

    #[test]
    fn support_straight_above_holds_only_with_enough_adhesion() {
        // The falling centre straight below a support (n = -z): its reaction would be -1.
        let mut cs = [ball(0, Vec3::new(0.0, 0.0, 2.0), 2.0)];
        let f = Vec3::zeros();
        // No adhesion: the support lets go, free fall.
        let ch = choose_motion(&cs, &f, &[], &[], 1.0).unwrap();
        assert_eq!(ch.len, 0);
        assert_eq!(ch.v, -Z);
        // Bo = 2 >= 1: it hangs (v = 0, lambda = -1 within the adhesion bound).
        cs[0].bond = 2.0;
        let ch = choose_motion(&cs, &f, &[], &[], 1.0).unwrap();
        assert_eq!(ch.len, 1);
        assert!(ch.v.norm() < 1e-15);
        assert!((ch.lambda[0] + 1.0).abs() < 1e-15);
    }

    #[test]
    fn centre_outside_the_support_triangle_rolls_on_two() {
        // Three floor-level unit spheres; the falling sphere touches A and B on top but C only
        // at its side: C's reaction would be negative, so the motion is a roll on A and B.
        let d = 2.0;
        let (a, b) = (Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0));
        let f = Vec3::new(0.0, 0.5, (d * d - 1.0 - 0.25f64).sqrt());
        let c = f + Vec3::new(0.0, -1.0, -0.2).normalize() * d;
        let cs = [ball(0, a, d), ball(1, b, d), ball(2, c, d)];
        for k in &cs {
            assert!(k.touches(&f, 1.0), "gap {}", k.gap(&f));
        }
        let ch = choose_motion(&cs, &f, &[], &[], 1.0).unwrap();
        assert_eq!(ch.members(), &[0, 1]);
        assert!(ch.lambda[0] > 0.0 && ch.lambda[1] > 0.0);
        // Rolls away from C (+y) and down, tangent to both supports.
        assert!(ch.v.y > 0.0 && ch.v.z < 0.0);
        assert!(ch.v.dot(&cs[0].normal(&f)).abs() < 1e-12);
        assert!(ch.v.dot(&cs[2].normal(&f)) > 0.0);
    }

    #[test]
    fn sphere_on_the_equator_of_another_falls_free() {
        let cs = [ball(0, Vec3::zeros(), 2.0)];
        let f = Vec3::new(2.0, 0.0, 0.0);
        let ch = choose_motion(&cs, &f, &[], &[], 1.0).unwrap();
        // lambda = 0 >= -0: both {M} and {} are valid with the same v; the larger set wins.
        assert_eq!(ch.v, -Z);
        let ch = choose_motion(&cs, &f, &[Obstacle::Sphere(0)], &[], 1.0).unwrap();
        assert_eq!(ch.len, 0);
    }
}
