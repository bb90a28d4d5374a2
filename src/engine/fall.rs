//! Free fall (docs/model.md 3.2, `|S| = 0`): down the vertical line through the centre to
//! the highest contact below it, the floor at the latest.

use super::contact::{Contact, Obstacle, Shape};
use super::descent::{Falling, Few, Four, Step, World, insert_contact};
use super::grid::Entry;
use super::path::fall_hit_height;
use super::query_record::Query;
use crate::math::{
    CONTACT_PREFILTER_REL, CONTACT_REL, DEAD_ON_TOP_REL, Real, Vec3, max2, min_image, portable,
};
use crate::rng::TieBreakRng;

impl World<'_> {
    /// One free fall: moves the centre down to the first contact, puts what it touches there
    /// into `C`, and draws the slide azimuth if it landed dead on top of a single sphere
    /// (docs/model.md 2). Ends the descent on the floor or stuck.
    pub(super) fn free_fall(&self, s: &mut Falling, ties: &mut TieBreakRng) -> Step {
        let (z, hits) = self.fall_landing(&s.f, s.r, &s.contacts);
        s.f.z = z;
        s.moved();
        let (f, r) = (s.f, s.r);
        s.contacts.retain(|c| c.touches(&f, r));
        let new_sphere = hits.iter().any(|c| c.is_sphere());
        if let [hit] = hits.as_slice()
            && let Shape::Ball { c, reach } = hit.shape
        {
            let (ox, oy) = (f.x - c.x, f.y - c.y);
            let off = (ox * ox + oy * oy).sqrt();
            if off < DEAD_ON_TOP_REL * reach {
                let phi = std::f64::consts::TAU * ties.uniform();
                s.slide_dir = Some(Vec3::new(portable::cos(phi), portable::sin(phi), 0.0));
            }
        }
        for c in hits {
            insert_contact(&mut s.contacts, c);
        }
        self.after_contact(s, new_sphere)
    }

    /// Where a fall from `f` lands, and what is touched there. Every sphere the centre
    /// touches within `CONTACT_REL` at the landing point is a hit (docs/model.md 3.1: `C` is
    /// every contact within tolerance), grazing ones included; a sphere already touched at
    /// `f` that the line goes into is hit at once (no fall). Contacts already in `C` are not
    /// hits.
    fn fall_landing(&self, f: &Vec3, r: Real, contacts: &[Contact]) -> (Real, Four<Contact>) {
        let (px, py) = self.periods();
        // Candidates the line passes within touching distance of: (entry, rho^2, reach).
        let mut near: Few<(Entry, Real, Real)> = Few::new();
        let mut best = Real::NEG_INFINITY;
        // The closure keeps spheres up to `(e.r + r) (1 + CONTACT_PREFILTER_REL)` from the
        // line; the query visits every one of them (its bands grown by as much again).
        let slack = 2.0 * CONTACT_PREFILTER_REL;
        self.grid.for_each_below_line(f.x, f.y, f.z, (r, slack), |e, plain| {
            let reach = e.r + r;
            let (dx, dy) = if plain {
                (e.x - f.x, e.y - f.y)
            } else {
                (min_image(e.x - f.x, px), min_image(e.y - f.y, py))
            };
            let rho2 = dx * dx + dy * dy;
            let lim = reach * (1.0 + CONTACT_PREFILTER_REL);
            if rho2 > lim * lim || contacts.iter().any(|c| c.obstacle == Obstacle::Sphere(e.id)) {
                return best;
            }
            match fall_hit_height(rho2, e.z, reach) {
                Some(z) if z <= f.z => best = max2(best, z),
                Some(_) => {
                    // The line enters it above `f`: only a sphere touched at `f` from its upper
                    // half (the fall goes into it) stops the fall right away.
                    let dz = f.z - e.z;
                    let d2 = rho2 + dz * dz;
                    if dz >= 0.0 && d2 <= lim * lim {
                        best = max2(best, f.z);
                    } else {
                        return best;
                    }
                }
                None => {}
            }
            near.push((*e, rho2, reach));
            best
        });
        let z = best.max(r);
        let at = Vec3::new(f.x, f.y, z);
        // The line from `f` down to the landing point: the closure above drops a sphere
        // farther than `(e.r + r) (1 + CONTACT_PREFILTER_REL)` from it, one whose surface the
        // line meets below the landing point cannot change it, and the query's bands do not
        // depend on the spheres farther away (`for_each_below_line`).
        self.record_query(|| Query { lo: at, hi: *f, reach: r, rel: CONTACT_PREFILTER_REL });
        let mut hits = Four::new();
        for (e, rho2, reach) in &near {
            let dz = z - e.z;
            let lim = reach * (1.0 + CONTACT_PREFILTER_REL);
            if rho2 + dz * dz <= lim * lim {
                let c = self.sphere_contact(e.id, e.r, self.image(e, &at), r);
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
}
