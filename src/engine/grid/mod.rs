//! Neighbour search: a hierarchical grid (after MercuryDPM's HGrid).
//!
//! Level `k` has square columns of side at least `s_k = d_max / 2^k`; a sphere of diameter
//! `d` lives in the finest level whose side is at least `d`, so `k = floor(log2(d_max / d))`,
//! clamped to the finest level (the one that still holds `d_min`). A query for a sphere of
//! radius `r` looking for touching partners visits, on each level, only the columns within
//! `r + R_k` of the query box (`R_k` the largest radius stored on that level), and in each
//! column only the spheres whose centres lie within `r + R_k` of the box in height: the cost
//! of a query is proportional to the number of spheres that could touch, and O(1) per sphere
//! on average as the bed grows. For a monodisperse bed it is a single grid of columns of
//! side `d`.
//!
//! **Layout.** A column is a vector of [`Entry`]s (centre, radius, id: 40 bytes) sorted by
//! height. A query reads each column it visits as one contiguous run, from the top down to
//! the lowest height that matters; the bed grows upwards, so an insertion is nearly always an
//! append. The candidates of one descent were placed at random times, but they sit together
//! in a few column tails, so the memory a query touches follows the bed's geometry, not the
//! drop order. Lateral indices wrap on a periodic bed and are clamped between walls.
//!
//! **Memory follows the spheres, not the box.** A level's columns are stored one of two ways
//! (`columns.rs`):
//! - *dense*: a vector of all `nx * ny` columns (32 bytes each: the vector and the column's
//!   top height) allocated on the level's first insertion: the fastest lookups;
//! - *sparse*: a hash map from an occupied column to its vector: a few tens of bytes per
//!   occupied column whatever the box, a hash lookup per column visited.
//!
//! A level is dense when its columns are at most
//! [`DENSE_COLUMNS_PER_SPHERE`](layout::DENSE_COLUMNS_PER_SPHERE) per sphere the job will
//! drop, or fewer than [`DENSE_COLUMNS_ALWAYS`](layout::DENSE_COLUMNS_ALWAYS). A ten-sphere
//! job on a 10 cm x 10 cm bed of 1 um spheres (`10^10` columns) is sparse and needs a few
//! kilobytes. Beyond the column vectors, memory is 40 bytes per sphere (and the vectors'
//! growth slack) on either store. Neither choice changes a result: the descent does not
//! depend on the order in which candidates are visited (docs/model.md 3.1).
//!
//! The grid's files, by operation (after parry's `bvh_*.rs`):
//! - `columns`: one level's columns, dense or sparse, and the [`Entry`] they hold;
//! - `layout`: the levels and where a sphere goes ([`HGrid::new`], [`HGrid::insert`],
//!   [`HGrid::column_of`]), the bytes the grid holds and the estimate of its footprint;
//! - `queries`: the two queries a descent makes ([`HGrid::for_each_near_box`],
//!   [`HGrid::for_each_below_line`]);
//! - `visits`: the columns that recorded queries may have visited ([`HGrid::visit_ranges`],
//!   [`VisitRanges`]), for the conflict test of `parallel`.

mod columns;
mod layout;
mod queries;
mod visits;

pub use columns::Entry;
pub use layout::{ColumnId, HGrid, footprint_bytes};
pub use visits::VisitRanges;
