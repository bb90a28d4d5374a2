//! The drops of a job in order (docs/model.md 2): the explicit list, or three uniform draws
//! each from the drop generator, turned into a radius and a position by [`Placing`] (a pure
//! function of the draws and the job, so that the threads of `parallel` can apply it).

use crate::jobspec::{Drop, JobSpec};
use crate::math::Real;
use crate::rng::DropRng;

/// The drops in order: the explicit list, or three draws each from the drop generator.
pub(super) struct DropSource<'a> {
    pub(super) drops: Option<&'a [Drop]>,
    pub(super) rng: DropRng,
    pub(super) placing: Placing<'a>,
    /// Drops drawn ahead and not yet placed, with their indices, in order: a pour on many
    /// threads draws a batch ahead and may stop within it (a spread layer's cover), and the
    /// next pour takes up the same drops (docs/model.md 8: one drop sequence a job).
    ahead: std::collections::VecDeque<(u64, Drawn)>,
}

/// A drop as drawn, in order: the explicit drop, or its three uniform draws (diameter,
/// `x0`, `y0`) before [`Placing::place`] reads them off the job (a pure function, so that
/// the threads of `parallel` can do it).
#[derive(Clone, Copy, Debug)]
pub(super) enum Drawn {
    Given(Drop),
    Uniform([Real; 3]),
}

/// What turns a drawn drop into its radius and position.
#[derive(Clone, Copy, Debug)]
pub(super) struct Placing<'a> {
    pub(super) spec: &'a JobSpec,
    pub(super) periodic: bool,
}

impl Placing<'_> {
    /// `(radius, x0, y0)` of the drawn drop `d`.
    #[inline]
    pub(super) fn place(&self, d: Drawn) -> (Real, Real, Real) {
        let (d, x0, y0) = match d {
            Drawn::Given(d) => (d.diameter_um, d.x_um, d.y_um),
            Drawn::Uniform([ud, ux, uy]) => {
                let (lx, ly) = (self.spec.lx_um, self.spec.ly_um);
                let d = self.spec.psd.sample(ud);
                if self.periodic {
                    (d, ux * lx, uy * ly)
                } else {
                    let r = d / 2.0;
                    (d, r + ux * (lx - d), r + uy * (ly - d))
                }
            }
        };
        (d / 2.0, x0, y0)
    }
}

impl<'a> DropSource<'a> {
    /// The drops of a job seeded `seed`: `drops` if given, else drawn.
    pub(super) fn new(drops: Option<&'a [Drop]>, seed: u64, placing: Placing<'a>) -> Self {
        Self { drops, rng: DropRng::new(seed), placing, ahead: Default::default() }
    }

    /// Draws drop `index`: drops are drawn in order, and one drawn ahead before is given
    /// again until [`DropSource::placed_before`] forgets it.
    #[inline]
    pub(super) fn draw(&mut self, index: u64) -> Drawn {
        if let Some(&(first, _)) = self.ahead.front()
            && let Some(&(i, d)) = index.checked_sub(first).and_then(|k| self.ahead.get(k as usize))
        {
            debug_assert_eq!(i, index);
            return d;
        }
        let d = match self.drops {
            Some(ds) => Drawn::Given(ds[index as usize]),
            None => Drawn::Uniform([self.rng.uniform(), self.rng.uniform(), self.rng.uniform()]),
        };
        self.ahead.push_back((index, d));
        d
    }

    /// Forgets the drops drawn ahead before `index`: they have been placed.
    #[inline]
    pub(super) fn placed_before(&mut self, index: u64) {
        while self.ahead.front().is_some_and(|&(i, _)| i < index) {
            self.ahead.pop_front();
        }
    }

    /// Drop `index` (the drops must be taken in order) as `(radius, x0, y0)`.
    #[inline]
    pub(super) fn next(&mut self, index: u64) -> (Real, Real, Real) {
        self.placed_before(index);
        let d = self.draw(index);
        self.placing.place(d)
    }
}
