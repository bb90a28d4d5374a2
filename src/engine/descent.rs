//! One sphere's descent (docs/model.md 3): free fall, sliding on one sphere, rolling on two,
//! event to event in closed form, until it rests on the floor or on three supports, hangs,
//! or sticks.

use super::contact::{Choice, Contact, Obstacle, SetKeys, Shape, choose_motion};
use super::grid::HGrid;
use super::path::{Arc, Trig, fall_hit_height};
use crate::adhesion::BondModel;
use crate::math::{
    CONTACT_REL, DEAD_ON_TOP_REL, EVENT_ANGLE_EPS, Real, VALIDITY_EPS, Vec3, det, min_image, wrap,
};
use crate::packing::Boundary;
use crate::packing::{NO_SUPPORT, RestKind, Sphere};
use crate::rng::TieBreakRng;
use smallvec::SmallVec;

/// Small per-event lists stay on the stack.
type Few<T> = SmallVec<[T; 8]>;
/// Lists that are moved around (hits, events): smaller inline capacity, less copying.
type Four<T> = SmallVec<[T; 4]>;

/// Events one descent may take before it is cut short and counted as an anomaly.
const MAX_EVENTS: u32 = 10_000;
/// Below this `|v|` (per unit weight) a chosen motion is rest.
const V_REST: Real = 1e-9;

/// The settled bed a sphere falls onto, and the rules of the job.
pub struct World<'a> {
    pub spheres: &'a [Sphere],
    pub grid: &'a HGrid,
    pub lx: Real,
    pub ly: Real,
    pub boundary: Boundary,
    /// Adhesion model and sticking threshold; `None` without adhesion.
    pub adhesion: Option<(BondModel, Real)>,
}

/// Where and how a sphere came to rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settled {
    /// Centre, wrapped into the domain.
    pub center: Vec3,
    pub rest: RestKind,
    pub supports: [u32; 3],
    /// Path segments taken.
    pub events: u32,
    /// The descent ended without a valid motion or ran out of events (a bug if ever seen).
    pub anomaly: bool,
}

enum Event {
    Hit(Contact),
    Release(Obstacle),
}

impl World<'_> {
    fn periods(&self) -> (Real, Real) {
        match self.boundary {
            Boundary::Periodic => (self.lx, self.ly),
            Boundary::Walls => (Real::INFINITY, Real::INFINITY),
        }
    }

    /// Centre of sphere `id` as the image nearest `near`.
    #[inline]
    fn image(&self, id: u32, near: &Vec3) -> Vec3 {
        let (px, py) = self.periods();
        let c = self.spheres[id as usize].center;
        Vec3::new(near.x + min_image(c.x - near.x, px), near.y + min_image(c.y - near.y, py), c.z)
    }

    fn bond(&self, r: Real, big_r: Real) -> Real {
        self.adhesion.map_or(0.0, |(m, _)| m.bond_number(r, big_r))
    }

    fn sphere_contact(&self, id: u32, c: Vec3, r: Real) -> Contact {
        let big_r = self.spheres[id as usize].radius;
        Contact {
            obstacle: Obstacle::Sphere(id),
            shape: Shape::Ball { c, reach: big_r + r },
            bond: self.bond(r, big_r),
        }
    }

    /// The planes of centres of the four walls for a sphere of radius `r`.
    fn walls(&self, r: Real) -> [Contact; 4] {
        let x = Vec3::x();
        let y = Vec3::y();
        let wall = |k: u8, n: Vec3, off: Real| Contact {
            obstacle: Obstacle::Wall(k),
            shape: Shape::Plane { n, off },
            bond: 0.0,
        };
        [wall(0, x, r), wall(1, -x, r - self.lx), wall(2, y, r), wall(3, -y, r - self.ly)]
    }

    fn floor(r: Real) -> Contact {
        Contact {
            obstacle: Obstacle::Floor,
            shape: Shape::Plane { n: Vec3::z(), off: r },
            bond: 0.0,
        }
    }

    /// Free fall from `f` down the vertical line: the new height and what is touched there.
    /// Every sphere the centre touches within `CONTACT_REL` at the landing point is a hit
    /// (docs/model.md 3.1: `C` is every contact within tolerance), grazing ones included; a
    /// sphere already touched at `f` that the line goes into is hit at once (no fall).
    fn fall(&self, f: &Vec3, r: Real, contacts: &[Contact]) -> (Real, Four<Contact>) {
        let (px, py) = self.periods();
        // Candidates the line passes within touching distance of: (id, rho^2, centre z, reach).
        let mut near: Few<(u32, Real, Real, Real)> = Few::new();
        let mut best = Real::NEG_INFINITY;
        self.grid.for_each_below_line(f.x, f.y, f.z, r, |id| {
            if contacts.iter().any(|c| c.obstacle == Obstacle::Sphere(id)) {
                return best;
            }
            let s = &self.spheres[id as usize];
            let reach = s.radius + r;
            let dx = min_image(s.center.x - f.x, px);
            let dy = min_image(s.center.y - f.y, py);
            let rho2 = dx * dx + dy * dy;
            let lim = reach * (1.0 + 2.0 * CONTACT_REL);
            if rho2 > lim * lim {
                return best;
            }
            match fall_hit_height(dx, dy, s.center.z, reach) {
                Some(z) if z <= f.z => best = best.max(z),
                Some(_) => {
                    // The line enters it above `f`: only a sphere touched at `f` from its upper
                    // half (the fall goes into it) stops the fall right away.
                    let dz = f.z - s.center.z;
                    let d2 = rho2 + dz * dz;
                    if dz >= 0.0 && d2 <= lim * lim {
                        best = best.max(f.z);
                    } else {
                        return best;
                    }
                }
                None => {}
            }
            near.push((id, rho2, s.center.z, reach));
            best
        });
        let z = best.max(r);
        let at = Vec3::new(f.x, f.y, z);
        let mut hits = Four::new();
        for &(id, rho2, cz, reach) in &near {
            let dz = z - cz;
            let lim = reach * (1.0 + 2.0 * CONTACT_REL);
            if rho2 + dz * dz <= lim * lim {
                let c = self.sphere_contact(id, self.image(id, &at), r);
                if c.touches(&at, r) {
                    hits.push(c);
                }
            }
        }
        if z - r <= CONTACT_REL * r {
            hits.push(Self::floor(r));
        }
        (z, hits)
    }

    /// The arc that the chosen motion follows from `f`, or `None` for free fall.
    fn arc_for(&self, ch: &Choice, contacts: &[Contact], f: &Vec3, dir: Vec3) -> Option<Arc> {
        let mut balls: Few<(Vec3, Real)> = Few::new();
        let mut planes: Few<(Vec3, Real)> = Few::new();
        for &i in ch.members() {
            match contacts[i].shape {
                Shape::Ball { c, reach } => balls.push((c, reach)),
                Shape::Plane { n, off } => planes.push((n, off)),
            }
        }
        match (balls.as_slice(), planes.as_slice()) {
            ([(c, reach)], []) => Arc::meridian(*c, *reach, *f, dir),
            ([(ca, da), (cb, db)], []) => {
                let ab = cb - ca;
                let d = ab.norm();
                let u = ab / d;
                let a = (d * d + da * da - db * db) / (2.0 * d);
                let rho = (da * da - a * a).max(0.0).sqrt();
                Arc::circle(ca + u * a, u, rho, *f, dir)
            }
            ([(c, reach)], [(n, off)]) => {
                let s = n.dot(c) - off;
                let rho = (reach * reach - s * s).max(0.0).sqrt();
                Arc::circle(c - n * s, *n, rho, *f, dir)
            }
            _ => None,
        }
    }

    /// Drops a sphere of radius `r` at `(x0, y0)` and follows it to rest. Unstable balances
    /// draw from `ties`, this drop's tie-break generator (docs/model.md 2).
    pub fn descend(&self, r: Real, x0: Real, y0: Real, ties: &mut TieBreakRng) -> Settled {
        let mut f = Vec3::new(x0, y0, Real::INFINITY);
        let mut contacts: Few<Contact> = Few::new();
        if self.boundary == Boundary::Walls {
            let probe = Vec3::new(x0, y0, 0.0);
            contacts.extend(self.walls(r).into_iter().filter(|w| w.touches(&probe, r)));
        }
        let mut released: Few<Obstacle> = Few::new();
        let mut rejected: Few<SetKeys> = Few::new();
        let mut slide_dir: Option<Vec3> = None;
        let mut events = 0u32;
        let finish =
            |f: Vec3, rest: RestKind, supports: &[Obstacle], events: u32, anomaly: bool| {
                let mut s = [NO_SUPPORT; 3];
                for (slot, o) in s.iter_mut().zip(supports) {
                    *slot = o.support_id();
                }
                let (px, py) = self.periods();
                Settled {
                    center: Vec3::new(wrap(f.x, px), wrap(f.y, py), f.z),
                    rest,
                    supports: s,
                    events,
                    anomaly,
                }
            };
        let sphere_supports = |contacts: &[Contact]| -> Few<Obstacle> {
            contacts.iter().filter(|c| c.is_sphere()).map(|c| c.obstacle).collect()
        };
        loop {
            events += 1;
            if events > MAX_EVENTS {
                let s = sphere_supports(&contacts);
                return finish(f, RestKind::Three, &s, events, true);
            }
            // Pick the motion; relax the tolerance before declaring a dead end.
            let ch = [(true, true), (false, true), (true, false), (false, false)].iter().find_map(
                |&(excl, rej)| {
                    let rl: &[Obstacle] = if excl { &released } else { &[] };
                    let rj: &[SetKeys] = if rej { &rejected } else { &[] };
                    [1.0, 1e3, 1e6].iter().find_map(|&k| choose_motion(&contacts, &f, rl, rj, k))
                },
            );
            let Some(ch) = ch else {
                let s = sphere_supports(&contacts);
                return finish(f, RestKind::Three, &s, events, true);
            };
            let members: Few<Obstacle> =
                ch.members().iter().map(|&i| contacts[i].obstacle).collect();
            let ball_members = ch.members().iter().filter(|&&i| contacts[i].is_sphere()).count();
            if ch.len == 3 {
                return finish(f, RestKind::Three, &members, events, false);
            }
            let dead_on_top = slide_dir.is_some() && ball_members == 1 && ch.len == 1;
            if ch.v.norm() < V_REST && ch.len == 2 && ch.lambda[0] > 0.0 && ch.lambda[1] > 0.0 {
                // Balanced on top of the circle of two supports: unstable, like a landing dead
                // on top of one sphere; one draw picks the side [choice, docs/model.md].
                if let Some(t) = self.top_of_circle_tangent(&ch, &contacts, &f) {
                    let side = if ties.uniform() < 0.5 { 1.0 } else { -1.0 };
                    slide_dir = Some(t * side);
                }
            }
            let balanced_top = slide_dir.is_some() && ch.len == 2;
            if ch.v.norm() < V_REST && !dead_on_top && !balanced_top {
                let kind = if ch.len == 2 { RestKind::Two } else { RestKind::Hang };
                return finish(f, kind, &members, events, false);
            }

            if ball_members == 0 {
                // Free fall (walls alone are vertical: they guide, they do not hold).
                let (z, hits) = self.fall(&f, r, &contacts);
                f.z = z;
                released.clear();
                rejected.clear();
                contacts.retain(|c| c.touches(&f, r));
                let new_sphere = hits.iter().any(|c| c.is_sphere());
                if let [hit] = hits.as_slice()
                    && let Shape::Ball { c, reach } = hit.shape
                {
                    let (ox, oy) = (f.x - c.x, f.y - c.y);
                    let off = (ox * ox + oy * oy).sqrt();
                    if off < DEAD_ON_TOP_REL * reach {
                        let phi = std::f64::consts::TAU * ties.uniform();
                        slide_dir = Some(Vec3::new(det::cos(phi), det::sin(phi), 0.0));
                    }
                }
                for c in hits {
                    insert_contact(&mut contacts, c);
                }
                if let Some(s) = self.stuck(&contacts, new_sphere) {
                    return finish(f, RestKind::Stuck, &s, events, false);
                }
                if contacts.iter().any(|c| c.obstacle == Obstacle::Floor) {
                    return finish(f, RestKind::Floor, &[Obstacle::Floor], events, false);
                }
                continue;
            }

            let dir = if dead_on_top || balanced_top { slide_dir.unwrap_or(ch.v) } else { ch.v };
            let Some(arc) = self.arc_for(&ch, &contacts, &f, dir) else {
                let s = sphere_supports(&contacts);
                return finish(f, RestKind::Three, &s, events, true);
            };

            let mut arc = arc;
            if (balanced_top || dead_on_top) && self.enters_other_contact(&arc, &ch, &contacts) {
                // The drawn direction is blocked by another contact: go the other way, or
                // rest if both ways are blocked.
                let other = slide_dir.map(|d| -d).unwrap_or(ch.v);
                match self.arc_for(&ch, &contacts, &f, other) {
                    Some(a) if !self.enters_other_contact(&a, &ch, &contacts) => {
                        slide_dir = Some(other);
                        arc = a;
                    }
                    _ => {
                        let mut s = members.clone();
                        for (i, k) in contacts.iter().enumerate() {
                            if s.len() < 3
                                && !ch.members().contains(&i)
                                && k.obstacle != Obstacle::Floor
                            {
                                s.push(k.obstacle);
                            }
                        }
                        return finish(f, RestKind::Three, &s, events, false);
                    }
                }
            } else if rejected.len() < 8 && self.enters_other_contact(&arc, &ch, &contacts) {
                rejected.push(ch.keys(&contacts));
                slide_dir = None;
                continue;
            }
            // Releases of the supports: lambda_k(t) + Bo_k, each linear in (1, cos t, sin t).
            let mut t_end = arc.t_low;
            let mut found: Four<(Real, Event)> = Four::new();
            let mut immediate = false;
            for (k, lam) in self.reactions_along(&ch, &contacts, &arc).into_iter().enumerate() {
                let i = ch.members[k];
                let g = Trig { c: lam.c + contacts[i].bond, ..lam };
                match g.first_descent_or_now(t_end + EVENT_ANGLE_EPS, VALIDITY_EPS) {
                    Some(0.0) => {
                        released.push(contacts[i].obstacle);
                        immediate = true;
                    }
                    Some(t) => {
                        t_end = t_end.min(t);
                        found.push((t, Event::Release(contacts[i].obstacle)));
                    }
                    None => {}
                }
            }
            if immediate {
                continue;
            }
            // Floor and walls.
            let mut planes: Few<Contact> = Few::new();
            planes.push(Self::floor(r));
            if self.boundary == Boundary::Walls {
                planes.extend(self.walls(r));
            }
            for p in planes {
                if members.contains(&p.obstacle) {
                    continue;
                }
                if let Shape::Plane { n, off } = p.shape
                    && let Some(t) =
                        arc.plane_gap(&n, off).first_descent_root(t_end + EVENT_ANGLE_EPS)
                {
                    t_end = t_end.min(t);
                    found.push((t, Event::Hit(p)));
                }
            }
            // Spheres near the arc.
            let mut discovered: Four<Contact> = Four::new();
            let (lo, hi) = arc.bounds(t_end + EVENT_ANGLE_EPS);
            self.grid.for_each_near_box(lo, hi, r, |id| {
                let c = self.image(id, &arc.p);
                let reach = self.spheres[id as usize].radius + r;
                let w2 = (c - arc.p).norm_squared();
                let lim = arc.rho + reach;
                if w2 > lim * lim || box_distance_squared(&c, &lo, &hi) > reach * reach {
                    return;
                }
                if members.contains(&Obstacle::Sphere(id)) {
                    return;
                }
                let g = arc.ball_gap(&c, reach);
                if g.b < 0.0
                    && g.a + g.c <= 4.0 * CONTACT_REL * reach * reach
                    && !contacts.iter().any(|k| k.obstacle == Obstacle::Sphere(id))
                {
                    // Touched at the start but not in `C` (it met the centre without a
                    // crossing: a grazing event), and the arc goes into it.
                    let k = self.sphere_contact(id, c, r);
                    if k.touches(&f, r) {
                        discovered.push(k);
                        return;
                    }
                }
                let mut root = g.first_descent_root(t_end + EVENT_ANGLE_EPS);
                if root.is_none() && g.a + g.c < 0.0 {
                    // Touched at the start from just inside, the gap never opening: it is
                    // entered where the overlap reaches half the contact tolerance.
                    let band = CONTACT_REL * reach * reach;
                    root = Trig { c: g.c + band, ..g }.first_descent_root(t_end + EVENT_ANGLE_EPS);
                }
                if let Some(t) = root {
                    t_end = t_end.min(t);
                    found.push((t, Event::Hit(self.sphere_contact(id, c, r))));
                }
            });
            if !discovered.is_empty() {
                for k in discovered {
                    insert_contact(&mut contacts, k);
                }
                if let Some(s) = self.stuck(&contacts, true) {
                    return finish(f, RestKind::Stuck, &s, events, false);
                }
                continue;
            }

            slide_dir = None;
            released.clear();
            rejected.clear();
            let first = found.iter().map(|e| e.0).fold(Real::INFINITY, Real::min);
            if !first.is_finite() {
                // Reached the lowest point of the circle with every support holding: only
                // adhesion can do that (docs/model.md 3.2).
                f = arc.point(arc.t_low);
                let kind = if ch.len == 2 { RestKind::Two } else { RestKind::Hang };
                return finish(f, kind, &members, events, false);
            }
            f = arc.point(first);
            let mut new_sphere = false;
            for (t, e) in found {
                if t > first + EVENT_ANGLE_EPS {
                    continue;
                }
                match e {
                    Event::Release(o) => released.push(o),
                    Event::Hit(c) => {
                        new_sphere |= c.is_sphere();
                        insert_contact(&mut contacts, c);
                    }
                }
            }
            contacts.retain(|c| c.touches(&f, r));
            if let Some(s) = self.stuck(&contacts, new_sphere) {
                return finish(f, RestKind::Stuck, &s, events, false);
            }
            if contacts.iter().any(|c| c.obstacle == Obstacle::Floor) {
                return finish(f, RestKind::Floor, &[Obstacle::Floor], events, false);
            }
        }
    }

    /// Whether the arc of `ch` goes into a contact of `C` that is not a member right away:
    /// its motion is tangent to that contact at the start (so the contact rule's first-order
    /// test passes) and curves into it, closing the gap again within `EVENT_ANGLE_EPS`, where
    /// no event can be seen. Validity must hold on the motion that follows (docs/model.md
    /// 3.1), so such a set is rejected. On `g(t) - g(0) = a (cos t - 1) + b sin t` the next
    /// zero is at `2 atan(b / a)`, which is at most `EVENT_ANGLE_EPS` when `a > 0` and
    /// `b <= a tan(EVENT_ANGLE_EPS / 2)`.
    fn enters_other_contact(&self, arc: &Arc, ch: &Choice, contacts: &[Contact]) -> bool {
        let slope = 0.5 * EVENT_ANGLE_EPS;
        contacts.iter().enumerate().any(|(i, k)| {
            if ch.members().contains(&i) {
                return false;
            }
            let g = match k.shape {
                Shape::Ball { c, reach } => arc.ball_gap(&c, reach),
                Shape::Plane { n, off } => arc.plane_gap(&n, off),
            };
            let scale = match k.shape {
                Shape::Ball { reach, .. } => 2.0 * arc.rho * reach,
                Shape::Plane { .. } => arc.rho,
            };
            g.b < -1e-9 * scale || (g.a > 0.0 && g.b <= g.a * slope)
        })
    }

    /// A horizontal tangent of the circle of the two members at `f` (which sits on top of
    /// it); `None` if the members do not define a circle.
    fn top_of_circle_tangent(&self, ch: &Choice, contacts: &[Contact], f: &Vec3) -> Option<Vec3> {
        let [i, j] = ch.members() else { return None };
        let axis = match (contacts[*i].shape, contacts[*j].shape) {
            (Shape::Ball { c: a, .. }, Shape::Ball { c: b, .. }) => b - a,
            (Shape::Ball { .. }, Shape::Plane { n, .. })
            | (Shape::Plane { n, .. }, Shape::Ball { .. }) => n,
            _ => return None,
        };
        let n = contacts[*i].normal(f);
        axis.cross(&n).try_normalize(0.0)
    }

    /// With adhesion, after hitting a new sphere: stuck when the Bond numbers of every
    /// sphere touched add up to the threshold (docs/model.md 3.3). Returns the supports.
    fn stuck(&self, contacts: &[Contact], new_sphere: bool) -> Option<Few<Obstacle>> {
        let (_, threshold) = self.adhesion?;
        if !new_sphere {
            return None;
        }
        let total: Real = contacts.iter().filter(|c| c.is_sphere()).map(|c| c.bond).sum();
        (total >= threshold).then(|| {
            contacts.iter().filter(|c| c.is_sphere()).map(|c| c.obstacle).take(3).collect()
        })
    }

    /// `lambda_k(t)` of each member along the arc (the Gram matrix is constant on it).
    fn reactions_along(&self, ch: &Choice, contacts: &[Contact], arc: &Arc) -> Few<Trig> {
        let nz = |i: usize| match contacts[i].shape {
            Shape::Ball { c, reach } => arc.normal_z(&c, reach),
            Shape::Plane { .. } => Trig { a: 0.0, b: 0.0, c: 0.0 },
        };
        match ch.members() {
            [i] => smallvec::smallvec![nz(*i)],
            [i, j] => {
                let f0 = arc.point(0.0);
                let cij = contacts[*i].normal(&f0).dot(&contacts[*j].normal(&f0));
                let det = 1.0 - cij * cij;
                let (gi, gj) = (nz(*i), nz(*j));
                let comb = |p: &Trig, q: &Trig| Trig {
                    a: (p.a - cij * q.a) / det,
                    b: (p.b - cij * q.b) / det,
                    c: (p.c - cij * q.c) / det,
                };
                smallvec::smallvec![comb(&gi, &gj), comb(&gj, &gi)]
            }
            _ => Few::new(),
        }
    }
}

/// Puts `c` into the contact set, replacing the entry of the same obstacle if there is one.
/// The set stays sorted by [`Obstacle::key`], so the descent never depends on the order in
/// which the neighbour grid visits candidates (docs/model.md 3.1): the order of `C` decides
/// the order of the normals in every Gram system, hence the last bits of the motion.
fn insert_contact(contacts: &mut Few<Contact>, c: Contact) {
    let key = c.obstacle.key();
    match contacts.iter().position(|x| x.obstacle.key() >= key) {
        Some(i) if contacts[i].obstacle == c.obstacle => contacts[i] = c,
        Some(i) => contacts.insert(i, c),
        None => contacts.push(c),
    }
}

/// Squared distance from `c` to the box `[lo, hi]` (0 inside).
#[inline]
fn box_distance_squared(c: &Vec3, lo: &Vec3, hi: &Vec3) -> Real {
    let mut d2 = 0.0;
    for i in 0..3 {
        let e = (lo[i] - c[i]).max(c[i] - hi[i]).max(0.0);
        d2 += e * e;
    }
    d2
}
