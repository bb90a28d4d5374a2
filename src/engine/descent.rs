//! One sphere's descent (docs/model.md 3): free fall, sliding on one sphere, rolling on two,
//! event to event in closed form, until it rests on the floor or on three supports, hangs,
//! or sticks.
//!
//! The loop of [`World::descend`] takes one step per event, in three named parts:
//! - [`World::next_motion`]: the contact rule (docs/model.md 3.1) picks the active set, or
//!   rest, and the unstable balances draw their direction;
//! - [`World::free_fall`] (`fall.rs`): down the vertical line to the first contact;
//! - [`World::follow_arc`] (`arc_events.rs`): along the arc of the active set, gathering its
//!   events (support releases, planes, spheres) and moving to the first of them.

use super::contact::{Choice, Contact, Obstacle, SetKeys, Shape, choose_motion};
use super::grid::{Entry, HGrid};
use super::query_record::{Query, Sweep};
use crate::adhesion::BondModel;
use crate::jobspec::JobSpec;
use crate::math::{CONTACT_PREFILTER_REL, REST_SPEED, Real, SLACK_LADDER, Vec3, min_image, wrap};
use crate::packing::Boundary;
use crate::packing::{NO_SUPPORT, RestKind};
use crate::rng::TieBreakRng;
use smallvec::SmallVec;
use std::ops::ControlFlow;

/// Small per-event lists stay on the stack.
pub(super) type Few<T> = SmallVec<[T; 8]>;
/// Lists that are moved around (hits, events): smaller inline capacity, less copying.
pub(super) type Four<T> = SmallVec<[T; 4]>;

/// Events one descent may take before it is cut short and counted as an anomaly.
const MAX_EVENTS: u32 = 10_000;

/// The settled bed a sphere falls onto, and the rules of the job.
pub struct World<'a> {
    /// The settled spheres, as the neighbour grid holds them.
    pub grid: &'a HGrid,
    pub lx: Real,
    pub ly: Real,
    pub boundary: Boundary,
    /// Adhesion model and sticking threshold; `None` without adhesion.
    pub adhesion: Option<(BondModel, Real)>,
    /// Where the grid queries of a speculative descent are recorded (`parallel`); `None`
    /// on the serial path.
    pub sweep: Option<&'a Sweep>,
}

/// The job's rules, as every descent reads them; shared by the threads of `parallel`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Rules {
    pub(super) lx: Real,
    pub(super) ly: Real,
    pub(super) boundary: Boundary,
    /// Adhesion model and sticking threshold; `None` without adhesion.
    pub(super) adhesion: Option<(BondModel, Real)>,
    /// The job's seed (the tie-break draws of drop `i` are keyed by `(seed, i)`).
    pub(super) seed: u64,
}

impl Rules {
    /// The rules of `spec` run with `seed`.
    pub(super) fn of(spec: &JobSpec, seed: u64) -> Self {
        Rules {
            lx: spec.lx_um,
            ly: spec.ly_um,
            boundary: spec.boundary,
            adhesion: spec.adhesion.map(|a| (BondModel::new(&a), a.bond_threshold)),
            seed,
        }
    }

    /// The bed as `grid` holds it, for one descent; `sweep` records its queries.
    #[inline]
    pub(super) fn world<'a>(&self, grid: &'a HGrid, sweep: Option<&'a Sweep>) -> World<'a> {
        let (lx, ly, boundary, adhesion) = (self.lx, self.ly, self.boundary, self.adhesion);
        World { grid, lx, ly, boundary, adhesion, sweep }
    }

    /// The periods along x and y (infinite between walls).
    pub(super) fn periods(&self) -> (Real, Real) {
        match self.boundary {
            Boundary::Periodic => (self.lx, self.ly),
            Boundary::Walls => (Real::INFINITY, Real::INFINITY),
        }
    }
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

/// The falling sphere between two events.
pub(super) struct Falling {
    /// Radius, micrometres.
    pub r: Real,
    /// Centre (not wrapped: it may stray across a periodic seam during the descent).
    pub f: Vec3,
    /// The contact set `C`, sorted by [`Obstacle::key`] (see [`insert_contact`]).
    pub contacts: Few<Contact>,
    /// Supports released at this very point: no member of any active set until it moves.
    pub released: Few<Obstacle>,
    /// Active sets whose path was found to enter another contact at once, at this point.
    pub rejected: Few<SetKeys>,
    /// The direction drawn for an unstable balance (dead on top, on top of two supports),
    /// until the sphere has moved off it.
    pub slide_dir: Option<Vec3>,
    /// Steps taken (path segments and re-choices at one point).
    pub events: u32,
}

impl Falling {
    /// A sphere of radius `r` at `f`, touching nothing yet, before its first step.
    #[inline]
    fn at(r: Real, f: Vec3) -> Self {
        Falling {
            r,
            f,
            contacts: Few::new(),
            released: Few::new(),
            rejected: Few::new(),
            slide_dir: None,
            events: 0,
        }
    }

    /// Clears what holds only at the current point; called when the sphere has moved.
    pub fn moved(&mut self) {
        self.released.clear();
        self.rejected.clear();
    }

    /// The spheres of `C`, as the supports of an anomalous end.
    fn sphere_contacts(&self) -> Few<Obstacle> {
        self.contacts.iter().filter(|c| c.is_sphere()).map(|c| c.obstacle).collect()
    }
}

/// How a descent ends: the rest kind, what it rests on, and whether it was an anomaly.
pub(super) struct End {
    pub rest: RestKind,
    pub supports: Few<Obstacle>,
    pub anomaly: bool,
}

impl End {
    pub fn rest(rest: RestKind, supports: &[Obstacle]) -> Self {
        Self { rest, supports: supports.iter().copied().collect(), anomaly: false }
    }

    /// Cut short without a valid motion: recorded as `three` on the spheres it touches.
    pub fn anomaly(s: &Falling) -> Self {
        Self { rest: RestKind::Three, supports: s.sphere_contacts(), anomaly: true }
    }
}

/// One step's outcome: keep going, or the end of the descent.
pub(super) type Step = ControlFlow<End>;

/// The obstacles of an active set (at most three).
#[derive(Clone, Copy, Debug)]
pub(super) struct Members {
    obstacles: [Obstacle; 3],
    len: usize,
}

impl Members {
    /// The obstacles of `ch`'s members among `contacts`, in member order.
    #[inline]
    fn of(ch: &Choice, contacts: &[Contact]) -> Self {
        let mut obstacles = [Obstacle::Floor; 3];
        for (o, &i) in obstacles.iter_mut().zip(ch.members()) {
            *o = contacts[i].obstacle;
        }
        Self { obstacles, len: ch.len }
    }

    #[inline]
    pub fn as_slice(&self) -> &[Obstacle] {
        &self.obstacles[..self.len]
    }
}

/// What the contact rule says to do next.
enum Motion {
    /// The descent ends here.
    Stop(End),
    /// Free fall down the vertical line (no sphere in the active set).
    Fall,
    /// Along the arc of the active set `choice`, starting towards `dir`; `drawn` when `dir`
    /// is the direction drawn for an unstable balance.
    Arc { choice: Choice, members: Members, dir: Vec3, drawn: bool },
}

impl World<'_> {
    /// Records a grid query when the descent is speculative.
    #[inline]
    pub(super) fn record_query(&self, q: impl FnOnce() -> Query) {
        if let Some(s) = self.sweep {
            s.add(q());
        }
    }

    pub(super) fn periods(&self) -> (Real, Real) {
        match self.boundary {
            Boundary::Periodic => (self.lx, self.ly),
            Boundary::Walls => (Real::INFINITY, Real::INFINITY),
        }
    }

    /// Centre of the grid's entry `e` as the image nearest `near`.
    #[inline]
    pub(super) fn image(&self, e: &Entry, near: &Vec3) -> Vec3 {
        let (px, py) = self.periods();
        Vec3::new(near.x + min_image(e.x - near.x, px), near.y + min_image(e.y - near.y, py), e.z)
    }

    /// Kept out of line: inlined into a grid query's loop, its part that depends on `r`
    /// alone was hoisted out of the loop and computed even without adhesion, on the bits of
    /// the empty `Option` (denormal numbers, a slow microcode path each: about a tenth of
    /// the engine's time, docs/performance.md).
    #[inline(never)]
    fn bond(&self, r: Real, big_r: Real) -> Real {
        self.adhesion.map_or(0.0, |(m, _)| m.bond_number(r, big_r))
    }

    /// The contact of the falling sphere (radius `r`) with sphere `id` (radius `big_r`) seen
    /// at centre `c`.
    pub(super) fn sphere_contact(&self, id: u32, big_r: Real, c: Vec3, r: Real) -> Contact {
        Contact {
            obstacle: Obstacle::Sphere(id),
            shape: Shape::Ball { c, reach: big_r + r },
            bond: self.bond(r, big_r),
        }
    }

    /// The planes of centres of the four walls for a sphere of radius `r`.
    pub(super) fn walls(&self, r: Real) -> [Contact; 4] {
        let x = Vec3::x();
        let y = Vec3::y();
        let wall = |k: u8, n: Vec3, off: Real| Contact {
            obstacle: Obstacle::Wall(k),
            shape: Shape::Plane { n, off },
            bond: 0.0,
        };
        [wall(0, x, r), wall(1, -x, r - self.lx), wall(2, y, r), wall(3, -y, r - self.ly)]
    }

    /// The floor's plane of centres for a sphere of radius `r`.
    pub(super) fn floor(r: Real) -> Contact {
        Contact {
            obstacle: Obstacle::Floor,
            shape: Shape::Plane { n: Vec3::z(), off: r },
            bond: 0.0,
        }
    }

    /// Drops a sphere of radius `r` at `(x0, y0)` and follows it to rest. Unstable balances
    /// draw from `ties`, this drop's tie-break generator (docs/model.md 2).
    pub fn descend(&self, r: Real, x0: Real, y0: Real, ties: &mut TieBreakRng) -> Settled {
        let mut s = Falling::at(r, Vec3::new(x0, y0, Real::INFINITY));
        if self.boundary == Boundary::Walls {
            let probe = Vec3::new(x0, y0, 0.0);
            s.contacts.extend(self.walls(r).into_iter().filter(|w| w.touches(&probe, r)));
        }
        self.settle(s, ties)
    }

    /// Releases a sphere of radius `r` from rest at `at` (a spread layer's release,
    /// docs/model.md 7.2): its contact set is everything it touches there (the spheres of
    /// the grid, which must not hold it, the floor and the walls), and it moves as a drop
    /// does from there on. Unstable balances draw from `ties`.
    pub fn descend_from(&self, r: Real, at: Vec3, ties: &mut TieBreakRng) -> Settled {
        let mut s = Falling::at(r, at);
        if self.boundary == Boundary::Walls {
            s.contacts.extend(self.walls(r).into_iter().filter(|w| w.touches(&at, r)));
        }
        let floor = Self::floor(r);
        if floor.touches(&at, r) {
            s.contacts.push(floor);
        }
        let reach = r * (1.0 + CONTACT_PREFILTER_REL);
        self.grid.for_each_near_box(at, at, reach, |e, _| {
            let c = self.sphere_contact(e.id, e.r, self.image(e, &at), r);
            if c.touches(&at, r) {
                insert_contact(&mut s.contacts, c);
            }
        });
        self.settle(s, ties)
    }

    /// Follows `s` event to event until it rests or sticks.
    #[inline]
    fn settle(&self, mut s: Falling, ties: &mut TieBreakRng) -> Settled {
        let end = loop {
            s.events += 1;
            if s.events > MAX_EVENTS {
                break End::anomaly(&s);
            }
            let step = match self.next_motion(&mut s, ties) {
                Motion::Stop(end) => break end,
                Motion::Fall => self.free_fall(&mut s, ties),
                Motion::Arc { choice, members, dir, drawn } => {
                    self.follow_arc(&mut s, &choice, members.as_slice(), dir, drawn)
                }
            };
            if let ControlFlow::Break(end) = step {
                break end;
            }
        };
        let mut supports = [NO_SUPPORT; 3];
        for (slot, o) in supports.iter_mut().zip(&end.supports) {
            *slot = o.support_id();
        }
        let (px, py) = self.periods();
        Settled {
            center: Vec3::new(wrap(s.f.x, px), wrap(s.f.y, py), s.f.z),
            rest: end.rest,
            supports,
            events: s.events,
            anomaly: end.anomaly,
        }
    }

    /// The active set at the current point (docs/model.md 3.1), tried with the contract's
    /// tolerance first and then the fallbacks of [`SLACK_LADDER`], the released supports
    /// let back in, the rejected sets let back in; `None` if nothing is valid.
    fn choose(&self, s: &Falling) -> Option<Choice> {
        [(true, true), (false, true), (true, false), (false, false)].iter().find_map(
            |&(keep_released_out, keep_rejected_out)| {
                let released: &[Obstacle] = if keep_released_out { &s.released } else { &[] };
                let rejected: &[SetKeys] = if keep_rejected_out { &s.rejected } else { &[] };
                SLACK_LADDER
                    .iter()
                    .find_map(|&k| choose_motion(&s.contacts, &s.f, released, rejected, k))
            },
        )
    }

    /// The next motion: rest (on three, or held by adhesion), free fall, or an arc; draws
    /// the direction of an unstable balance (docs/model.md 3.2) from `ties`.
    fn next_motion(&self, s: &mut Falling, ties: &mut TieBreakRng) -> Motion {
        let Some(ch) = self.choose(s) else { return Motion::Stop(End::anomaly(s)) };
        let members = Members::of(&ch, &s.contacts);
        let ball_members = ch.members().iter().filter(|&&i| s.contacts[i].is_sphere()).count();
        if ch.len == 3 {
            return Motion::Stop(End::rest(RestKind::Three, members.as_slice()));
        }
        let dead_on_top = s.slide_dir.is_some() && ball_members == 1 && ch.len == 1;
        if ch.v.norm() < REST_SPEED && ch.len == 2 && ch.lambda[0] > 0.0 && ch.lambda[1] > 0.0 {
            // Balanced on top of the circle of two supports: unstable, like a landing dead
            // on top of one sphere; one draw picks the side [choice, docs/model.md 3.2].
            if let Some(t) = top_of_circle_tangent(&ch, &s.contacts, &s.f) {
                let side = if ties.uniform() < 0.5 { 1.0 } else { -1.0 };
                s.slide_dir = Some(t * side);
            }
        }
        let balanced_top = s.slide_dir.is_some() && ch.len == 2;
        if ch.v.norm() < REST_SPEED && !dead_on_top && !balanced_top {
            let kind = if ch.len == 2 { RestKind::Two } else { RestKind::Hang };
            return Motion::Stop(End::rest(kind, members.as_slice()));
        }
        if ball_members == 0 {
            // Walls alone are vertical: they guide, they do not hold.
            return Motion::Fall;
        }
        let drawn = dead_on_top || balanced_top;
        let dir = if drawn { s.slide_dir.unwrap_or(ch.v) } else { ch.v };
        Motion::Arc { choice: ch, members, dir, drawn }
    }

    /// With adhesion, after hitting a new sphere: stuck when the Bond numbers of every
    /// sphere touched add up to the threshold (docs/model.md 3.3). Returns the supports.
    pub(super) fn stuck(&self, contacts: &[Contact], new_sphere: bool) -> Option<Few<Obstacle>> {
        let (_, threshold) = self.adhesion?;
        if !new_sphere {
            return None;
        }
        let total: Real = contacts.iter().filter(|c| c.is_sphere()).map(|c| c.bond).sum();
        (total >= threshold).then(|| {
            contacts.iter().filter(|c| c.is_sphere()).map(|c| c.obstacle).take(3).collect()
        })
    }

    /// After the sphere has arrived at a new point with new contacts: stuck (adhesion, a new
    /// sphere touched) or on the floor ends the descent.
    pub(super) fn after_contact(&self, s: &Falling, new_sphere: bool) -> Step {
        if let Some(supports) = self.stuck(&s.contacts, new_sphere) {
            return ControlFlow::Break(End { rest: RestKind::Stuck, supports, anomaly: false });
        }
        if s.contacts.iter().any(|c| c.obstacle == Obstacle::Floor) {
            return ControlFlow::Break(End::rest(RestKind::Floor, &[Obstacle::Floor]));
        }
        ControlFlow::Continue(())
    }
}

/// A horizontal tangent of the circle of the two members at `f` (which sits on top of it);
/// `None` if the members do not define a circle.
fn top_of_circle_tangent(ch: &Choice, contacts: &[Contact], f: &Vec3) -> Option<Vec3> {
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

/// Puts `c` into the contact set, replacing the entry of the same obstacle if there is one.
/// The set stays sorted by [`Obstacle::key`], so the descent never depends on the order in
/// which the neighbour grid visits candidates (docs/model.md 3.1): the order of `C` decides
/// the order of the normals in every Gram system, hence the last bits of the motion.
pub(super) fn insert_contact(contacts: &mut Few<Contact>, c: Contact) {
    let key = c.obstacle.key();
    match contacts.iter().position(|x| x.obstacle.key() >= key) {
        Some(i) if contacts[i].obstacle == c.obstacle => contacts[i] = c,
        Some(i) => contacts.insert(i, c),
        None => contacts.push(c),
    }
}
