//! One arc of a descent (docs/model.md 3.2, `|S| = 1, 2`): the path of the active set, the
//! events along it and the move to the first of them.
//!
//! Every event is the first down-crossing of a function `a cos t + b sin t + c` of the
//! arc's parameter: a support's `lambda_k + Bo_k` (a release), the gap to the floor or a
//! wall, the gap to a sphere near the arc. [`ArcEvents`] keeps the earliest parameter found
//! so far (`t_end`), so later candidates are only solved up to it; the events within
//! `EVENT_ANGLE_EPS` of the first are applied together.

use super::contact::{Choice, Contact, Obstacle, Shape};
use super::descent::{End, Falling, Few, Four, Step, World, insert_contact};
use super::path::{Arc, Trig};
use super::query_record::Query;
use crate::math::{
    BOUNDS_PAD, CONTACT_PREFILTER_REL, CONTACT_REL, ENTRY_COS_EPS, EVENT_ANGLE_EPS, Real,
    VALIDITY_EPS, Vec3, max2, min_image,
};
use crate::packing::{Boundary, RestKind};
use smallvec::SmallVec;
use std::ops::ControlFlow;

/// An event along an arc.
enum Event {
    /// A new contact (a sphere, the floor, a wall) is reached.
    Hit(Contact),
    /// A support's reaction reaches `-Bo`: it lets go.
    Release(Obstacle),
}

/// The events found along one arc.
struct ArcEvents {
    /// The earliest event parameter so far (the arc's lowest point before any), radians.
    t_end: Real,
    /// The cosine and sine of `t_end + 2 EVENT_ANGLE_EPS`, a hair past the horizon, to the
    /// accuracy of the cheap tests (`Trig::misses_before`).
    cs_past: (Real, Real),
    found: Four<(Real, Event)>,
}

/// `(cos, sin)` of an angle turned by `2 EVENT_ANGLE_EPS` (to first order: the error,
/// `2e-18`, is far below the cheap tests' margin).
#[inline]
fn past((c, s): (Real, Real)) -> (Real, Real) {
    let d = 2.0 * EVENT_ANGLE_EPS;
    (c - d * s, s + d * c)
}

impl ArcEvents {
    fn new(arc: &Arc) -> Self {
        Self { t_end: arc.t_low, cs_past: past(arc.cs_low), found: Four::new() }
    }

    /// Only roots up to here can be (or be applied with) the first event.
    #[inline]
    fn horizon(&self) -> Real {
        self.t_end + EVENT_ANGLE_EPS
    }

    /// Whether `g` certainly has no down-crossing up to the horizon.
    #[inline]
    fn misses(&self, g: &Trig) -> bool {
        let (c, s) = self.cs_past;
        g.misses_before(self.t_end + 2.0 * EVENT_ANGLE_EPS, c, s)
    }

    /// Offers the event `e` at `t` (`cs` its cosine and sine, from [`Trig::first_descent`]).
    fn offer(&mut self, (t, c, s): (Real, Real, Real), e: Event) {
        if t < self.t_end {
            self.t_end = t;
            self.cs_past = past((c, s));
        }
        self.found.push((t, e));
    }
}

impl World<'_> {
    /// Follows the arc of the active set `ch` (members `members`) from the current point,
    /// starting towards `dir` (`drawn` when it is the drawn direction of an unstable
    /// balance), to its first event. A set whose arc enters another contact at once is
    /// rejected instead (the choice is made again at the same point).
    pub(super) fn follow_arc(
        &self,
        s: &mut Falling,
        ch: &Choice,
        members: &[Obstacle],
        dir: Vec3,
        drawn: bool,
    ) -> Step {
        let Some(mut arc) = self.arc_for(ch, &s.contacts, &s.f, dir) else {
            return ControlFlow::Break(End::anomaly(s));
        };
        if drawn && enters_other_contact(&arc, ch, &s.contacts) {
            // The drawn direction is blocked by another contact: go the other way, or rest if
            // both ways are blocked.
            let other = s.slide_dir.map(|d| -d).unwrap_or(ch.v);
            match self.arc_for(ch, &s.contacts, &s.f, other) {
                Some(a) if !enters_other_contact(&a, ch, &s.contacts) => {
                    s.slide_dir = Some(other);
                    arc = a;
                }
                _ => {
                    let mut supports: Few<Obstacle> = members.iter().copied().collect();
                    for (i, k) in s.contacts.iter().enumerate() {
                        if supports.len() < 3
                            && !ch.members().contains(&i)
                            && k.obstacle != Obstacle::Floor
                        {
                            supports.push(k.obstacle);
                        }
                    }
                    return ControlFlow::Break(End::rest(RestKind::Three, &supports));
                }
            }
        } else if s.rejected.len() < 8 && enters_other_contact(&arc, ch, &s.contacts) {
            s.rejected.push(ch.keys(&s.contacts));
            s.slide_dir = None;
            return ControlFlow::Continue(());
        }

        let mut ev = ArcEvents::new(&arc);
        if self.release_events(s, ch, &arc, &mut ev) {
            return ControlFlow::Continue(());
        }
        self.plane_events(s.r, members, &arc, &mut ev);
        let missing = self.sphere_events(s, members, &arc, &mut ev);
        if !missing.is_empty() {
            for k in missing {
                insert_contact(&mut s.contacts, k);
            }
            return match self.stuck(&s.contacts, true) {
                Some(supports) => {
                    ControlFlow::Break(End { rest: RestKind::Stuck, supports, anomaly: false })
                }
                None => ControlFlow::Continue(()),
            };
        }
        s.slide_dir = None;
        s.moved();
        self.apply_events(s, ch, members, &arc, &ev)
    }

    /// The arc that the chosen motion follows from `f`, or `None` if it has none (the
    /// members do not define a circle, or `dir` does not descend along it).
    fn arc_for(&self, ch: &Choice, contacts: &[Contact], f: &Vec3, dir: Vec3) -> Option<Arc> {
        let mut balls = [(Vec3::zeros(), 0.0); 3];
        let mut planes = [(Vec3::zeros(), 0.0); 3];
        let (mut nb, mut np) = (0, 0);
        for &i in ch.members() {
            match contacts[i].shape {
                Shape::Ball { c, reach } => {
                    balls[nb] = (c, reach);
                    nb += 1;
                }
                Shape::Plane { n, off } => {
                    planes[np] = (n, off);
                    np += 1;
                }
            }
        }
        match (&balls[..nb], &planes[..np]) {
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

    /// The releases of the members: `lambda_k(t) + Bo_k`, each linear in `(1, cos t, sin t)`.
    /// A support already at its bound and decreasing is released at once (docs/model.md 3.1
    /// [impl]): returns `true`, and the choice is made again at the same point.
    fn release_events(&self, s: &mut Falling, ch: &Choice, arc: &Arc, ev: &mut ArcEvents) -> bool {
        let mut immediate = false;
        for (k, lam) in reactions_along(ch, &s.contacts, arc).into_iter().enumerate() {
            let i = ch.members[k];
            let g = Trig { c: lam.c + s.contacts[i].bond, ..lam };
            if g.released_now(VALIDITY_EPS) {
                s.released.push(s.contacts[i].obstacle);
                immediate = true;
            } else if !ev.misses(&g)
                && let Some(root) = g.first_descent(ev.horizon())
            {
                ev.offer(root, Event::Release(s.contacts[i].obstacle));
            }
        }
        immediate
    }

    /// The floor and the walls that are not members.
    fn plane_events(&self, r: Real, members: &[Obstacle], arc: &Arc, ev: &mut ArcEvents) {
        let mut offer = |p: Contact| {
            if members.contains(&p.obstacle) {
                return;
            }
            if let Shape::Plane { n, off } = p.shape
                && let Some(root) = arc.plane_gap(&n, off).first_descent(ev.horizon())
            {
                ev.offer(root, Event::Hit(p));
            }
        };
        offer(Self::floor(r));
        if self.boundary == Boundary::Walls {
            for w in self.walls(r) {
                offer(w);
            }
        }
    }

    /// The spheres near the arc that it reaches before `t_end`. The grid visits every sphere
    /// whose centre lies within `R_k + r` of the arc's bounding box; two cheap tests (the
    /// sphere around the circle, the box) drop most before the root is solved. Returns the
    /// spheres touched at the start but missing from `C` that the arc goes into (usually
    /// none): then no event is offered, they join `C` and the choice is made again.
    fn sphere_events(
        &self,
        s: &Falling,
        members: &[Obstacle],
        arc: &Arc,
        ev: &mut ArcEvents,
    ) -> Four<Contact> {
        let r = s.r;
        let mut missing: Four<Contact> = Four::new();
        // The arc up to a hair past the horizon, from the cosine and sine the events keep
        // (no trigonometry), grown by `BOUNDS_PAD` against their last bits: a larger box only
        // visits more spheres, which the exact tests below then drop.
        let (c1, s1) = ev.cs_past;
        let (lo, hi) = arc.bounds_with(ev.t_end + 2.0 * EVENT_ANGLE_EPS, c1, s1);
        let pad = Vec3::repeat(BOUNDS_PAD * arc.rho);
        let (lo, hi) = (lo - pad, hi + pad);
        let (px, py) = self.periods();
        let p = arc.p;
        // The closure below drops a sphere farther than `e.r + r` from the box first.
        self.record_query(|| Query { lo, hi, reach: r, rel: 0.0 });
        self.grid.for_each_near_box(lo, hi, r, |e, plain| {
            let id = e.id;
            let reach = e.r + r;
            let reach2 = reach * reach;
            // The image nearest `p` (`p` is within `d_max` of the box): where the query says no
            // period is to be added, `min_image` would return the difference unchanged.
            let (cx, cy) = if plain {
                (p.x + (e.x - p.x), p.y + (e.y - p.y))
            } else {
                (p.x + min_image(e.x - p.x, px), p.y + min_image(e.y - p.y, py))
            };
            // (`max2` instead of `max`: only the squares below are used, so the sign of a
            // zero cannot matter.)
            let ex = max2(max2(lo.x - cx, cx - hi.x), 0.0);
            let ey = max2(max2(lo.y - cy, cy - hi.y), 0.0);
            let ez = max2(max2(lo.z - e.z, e.z - hi.z), 0.0);
            if ex * ex + ey * ey + ez * ez > reach2 {
                return;
            }
            let c = Vec3::new(cx, cy, e.z);
            let lim = arc.rho + reach;
            if (c - p).norm_squared() > lim * lim {
                return;
            }
            if members.contains(&Obstacle::Sphere(id)) {
                return;
            }
            let g = arc.ball_gap(&c, reach);
            // `g = |F - c|^2 - reach^2`, about `2 reach` times the gap: within twice the
            // contact tolerance, the exact test decides.
            if g.b < 0.0
                && g.a + g.c <= 2.0 * CONTACT_PREFILTER_REL * reach * reach
                && !s.contacts.iter().any(|k| k.obstacle == Obstacle::Sphere(id))
            {
                // Touched at the start but not in `C` (it met the centre without a crossing:
                // a grazing event), and the arc goes into it.
                let k = self.sphere_contact(id, e.r, c, r);
                if k.touches(&s.f, r) {
                    missing.push(k);
                    return;
                }
            }
            // The horizon only shrinks during the scan, as events are found; the cheap test
            // spares most candidates without a root before it the exact solver's trigonometry.
            let mut root = if ev.misses(&g) { None } else { g.first_descent(ev.horizon()) };
            if root.is_none() && g.a + g.c < 0.0 {
                // Touched at the start from just inside, the gap never opening: it is entered
                // where the overlap reaches half the contact tolerance (`g = -CONTACT_REL
                // reach^2`, a gap of `-CONTACT_REL reach / 2`).
                let band = CONTACT_REL * reach * reach;
                root = Trig { c: g.c + band, ..g }.first_descent(ev.horizon());
            }
            if let Some(root) = root {
                ev.offer(root, Event::Hit(self.sphere_contact(id, e.r, c, r)));
            }
        });
        missing
    }

    /// Moves to the first event and applies every event within `EVENT_ANGLE_EPS` of it;
    /// without any, the arc's lowest point is rest (only adhesion holds a sphere there,
    /// docs/model.md 3.2).
    fn apply_events(
        &self,
        s: &mut Falling,
        ch: &Choice,
        members: &[Obstacle],
        arc: &Arc,
        ev: &ArcEvents,
    ) -> Step {
        let first = ev.found.iter().map(|e| e.0).fold(Real::INFINITY, Real::min);
        if !first.is_finite() {
            s.f = arc.point(arc.t_low);
            let kind = if ch.len == 2 { RestKind::Two } else { RestKind::Hang };
            return ControlFlow::Break(End::rest(kind, members));
        }
        s.f = arc.point(first);
        let mut new_sphere = false;
        for (t, e) in &ev.found {
            if *t > first + EVENT_ANGLE_EPS {
                continue;
            }
            match e {
                Event::Release(o) => s.released.push(*o),
                Event::Hit(c) => {
                    new_sphere |= c.is_sphere();
                    insert_contact(&mut s.contacts, *c);
                }
            }
        }
        let (f, r) = (s.f, s.r);
        s.contacts.retain(|c| c.touches(&f, r));
        self.after_contact(s, new_sphere)
    }
}

/// Whether the arc of `ch` goes into a contact of `C` that is not a member right away:
/// straight into it (the cosine between the arc's start direction and the contact's normal
/// below `-ENTRY_COS_EPS`), or tangent to it at the start (so the contact rule's first-order
/// test passes) and curving into it, closing the gap again within `EVENT_ANGLE_EPS`, where
/// no event can be seen. Validity must hold on the motion that follows (docs/model.md 3.1).
/// On `g(t) - g(0) = a (cos t - 1) + b sin t` the next zero is at `2 atan(b / a)`, which is
/// at most `EVENT_ANGLE_EPS` when `a > 0` and `b <= a tan(EVENT_ANGLE_EPS / 2)`.
fn enters_other_contact(arc: &Arc, ch: &Choice, contacts: &[Contact]) -> bool {
    let slope = 0.5 * EVENT_ANGLE_EPS;
    contacts.iter().enumerate().any(|(i, k)| {
        if ch.members().contains(&i) {
            return false;
        }
        // `b` is the start slope: the cosine times `2 rho reach` (balls), `rho` (planes).
        let (g, scale) = match k.shape {
            Shape::Ball { c, reach } => (arc.ball_gap(&c, reach), 2.0 * arc.rho * reach),
            Shape::Plane { n, off } => (arc.plane_gap(&n, off), arc.rho),
        };
        g.b < -ENTRY_COS_EPS * scale || (g.a > 0.0 && g.b <= g.a * slope)
    })
}

/// `lambda_k(t)` of each member along the arc (the Gram matrix is constant on it).
fn reactions_along(ch: &Choice, contacts: &[Contact], arc: &Arc) -> SmallVec<[Trig; 2]> {
    let nz = |i: usize| match contacts[i].shape {
        Shape::Ball { c, reach } => arc.normal_z(&c, reach),
        Shape::Plane { .. } => Trig { a: 0.0, b: 0.0, c: 0.0 },
    };
    match ch.members() {
        [i] => smallvec::smallvec![nz(*i)],
        [i, j] => {
            let f0 = arc.start();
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
        _ => SmallVec::new(),
    }
}
