//! One speculative descent: a drop descended against the frozen bed by whichever thread
//! claimed it, with its coordination there and what the conflict test reads of it (its
//! queries, the tiles and the grid's columns they may cover, its own column).

use super::conflicts::{TileRect, Tiles};
use crate::engine::bed::{Touching, coordination_reach, touching};
use crate::engine::descent::{Rules, Settled};
use crate::engine::drops::{Drawn, Placing};
use crate::engine::grid::{ColumnId, HGrid, VisitRanges};
use crate::engine::query_record::{Queries, Query, QueryBox, Sweep};
use crate::math::{COORDINATION_GAP_REL, Real, Vec3, min_image};
use crate::rng::TieBreakRng;

/// One drop of a batch: its index (the tie-break key) and its draws (read off the job by
/// the thread that descends it).
#[derive(Clone, Copy, Debug)]
pub(super) struct DropAt {
    pub(super) index: u64,
    pub(super) drawn: Drawn,
}

/// A descent computed against the frozen bed, with what it read as the conflict test reads
/// it (the tiles and the grid's columns its region may cover, its queries), worked out by
/// the thread that descended.
#[derive(Clone, Debug)]
pub(super) struct Speculation {
    /// The falling radius.
    pub(super) r: Real,
    pub(super) settled: Settled,
    /// Where the sphere goes in the grid.
    pub(super) column: ColumnId,
    pub(super) draws: u32,
    pub(super) touching: Touching,
    pub(super) tiles: TileRect,
    pub(super) visited: VisitRanges,
    /// Its grid queries, for the exact test of a sphere in a visited column.
    pub(super) queries: Queries,
}

/// The descent of `d` against `grid` and its coordination there, recording what they read
/// (as the conflict test reads it, on `tiles`).
pub(super) fn speculate(
    rules: &Rules,
    placing: &Placing,
    grid: &HGrid,
    tiles: &Tiles,
    d: DropAt,
) -> Speculation {
    let sweep = Sweep::default();
    let mut ties = TieBreakRng::new(rules.seed, d.index);
    let (r, x0, y0) = placing.place(d.drawn);
    let settled = rules.world(grid, Some(&sweep)).descend(r, x0, y0, &mut ties);
    let (px, py) = rules.periods();
    let mut region = sweep.region();
    // The coordination query, at the image of the (wrapped) centre nearest the descent's
    // region, so that a descent across a periodic seam keeps a narrow region.
    let c = settled.center;
    let near = |x: Real, lo: Real, hi: Real, p: Real| {
        if lo <= hi { 0.5 * (lo + hi) + min_image(x - 0.5 * (lo + hi), p) } else { x }
    };
    let at = Vec3::new(
        near(c.x, region.lo[0], region.hi[0], px),
        near(c.y, region.lo[1], region.hi[1], py),
        c.z,
    );
    region = region.with(&at, &at, coordination_reach(r));
    let touching = touching(grid, c, r, (px, py));
    let tiles = tiles.rect(&region, grid.visit_margin());
    let visited = grid.visit_ranges(&region);
    let column = grid.column_of(&c, r);
    let mut queries = sweep.into_queries();
    // `touching` counts a sphere at a gap below `2 COORDINATION_GAP_REL min(R, r)`, so
    // within `(R + r) (1 + 2 COORDINATION_GAP_REL)` of `c`.
    let coordination = Query { lo: at, hi: at, reach: r, rel: 2.0 * COORDINATION_GAP_REL };
    queries.push(QueryBox::of(&coordination));
    Speculation { r, settled, column, draws: ties.draws(), touching, tiles, visited, queries }
}
