//! The columns of one level of the neighbour grid, stored densely or sparsely (see the
//! module doc of `grid`). A column holds its spheres' [`Entry`]s sorted by height, so a query
//! reads the candidates of a column as one contiguous run from the top down.

use crate::engine::EngineError;
use crate::engine::cell_hash::CellHash;
use crate::math::Real;
use crate::memory::{map_bytes, reserve, reserve_entry, reserve_exact};
use std::collections::HashMap;

/// What the grid's allocations are reported as.
pub const WHAT: &str = "the neighbour grid";

/// A sphere as the grid stores it: its centre (wrapped into the domain, micrometres), its
/// radius and its id. The copy of the sphere's centre beside its neighbours' is what makes a
/// query read memory in order (docs/performance.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Entry {
    pub x: Real,
    pub y: Real,
    pub z: Real,
    pub r: Real,
    pub id: u32,
}

/// A column: entries in increasing `z` (equal heights in insertion order).
pub type Column = Vec<Entry>;

/// Column `(ix, iy)` of a level as one integer.
#[inline]
fn column_key(ix: usize, iy: usize) -> u64 {
    ((iy as u64) << 32) | ix as u64
}

/// Puts `e` into the column at its height (usually last: the bed grows upwards). An empty
/// column first gets room for `hint` entries at once: growing every column by doubling
/// would leave each column's outgrown buffers behind in the allocator (as much again).
fn insert_sorted(col: &mut Column, e: Entry, hint: usize) -> Result<(), EngineError> {
    if col.capacity() == 0 {
        reserve_exact(col, hint, WHAT)?;
    }
    reserve(col, 1, WHAT)?;
    let mut i = col.len();
    while i > 0 && col[i - 1].z > e.z {
        i -= 1;
    }
    col.insert(i, e);
    Ok(())
}

/// Every column of the level present.
#[derive(Clone, Debug, Default)]
pub struct Dense {
    /// Columns along x (the row length of both arrays).
    pub nx: usize,
    /// `nx * ny`.
    pub count: usize,
    /// The columns, `iy * nx + ix`; allocated on the first insertion.
    pub columns: Vec<Column>,
    /// The highest centre of each column (`-inf` when empty), so that a query skips an
    /// empty or low column without touching it.
    pub top: Vec<Real>,
    /// Entries a column gets room for at its first insertion (see [`capacity_hint`]).
    pub hint: usize,
}

/// The room a column of a level of `columns` columns gets at its first insertion, for a
/// job of `spheres` spheres: half as much again as its share and two more (so that hardly a
/// column outgrows it), at most 64.
pub fn capacity_hint(spheres: u64, columns: u128) -> usize {
    let share = spheres as f64 / columns.max(1) as f64;
    ((1.5 * share).ceil() + 2.0).min(64.0) as usize
}

impl Dense {
    fn insert(&mut self, ix: usize, iy: usize, e: Entry) -> Result<(), EngineError> {
        if self.columns.is_empty() {
            reserve_exact(&mut self.columns, self.count, WHAT)?;
            reserve_exact(&mut self.top, self.count, WHAT)?;
            self.columns.resize_with(self.count, Vec::new);
            self.top.resize(self.count, Real::NEG_INFINITY);
        }
        let col = iy * self.nx + ix;
        insert_sorted(&mut self.columns[col], e, self.hint)?;
        self.top[col] = self.top[col].max(e.z);
        Ok(())
    }
}

/// Only the occupied columns of the level, in a hash map.
#[derive(Clone, Debug, Default)]
pub struct Sparse {
    pub columns: HashMap<u64, Column, CellHash>,
}

impl Sparse {
    #[inline]
    pub fn column(&self, ix: usize, iy: usize) -> Option<&Column> {
        self.columns.get(&column_key(ix, iy))
    }

    fn insert(&mut self, ix: usize, iy: usize, e: Entry) -> Result<(), EngineError> {
        reserve_entry(&mut self.columns, WHAT)?;
        insert_sorted(self.columns.entry(column_key(ix, iy)).or_default(), e, 2)
    }
}

/// The columns of one level.
#[derive(Clone, Debug)]
pub enum Columns {
    Dense(Dense),
    Sparse(Sparse),
}

/// Takes the entry of sphere `id` out of `col`; whether it was there. The rest stay sorted.
fn remove_id(col: &mut Column, id: u32) -> bool {
    match col.iter().position(|e| e.id == id) {
        Some(i) => {
            col.remove(i);
            true
        }
        None => false,
    }
}

impl Columns {
    /// Takes sphere `id` out of column `(ix, iy)`; whether it was there.
    pub fn remove(&mut self, ix: usize, iy: usize, id: u32) -> bool {
        match self {
            Columns::Dense(d) => {
                if d.columns.is_empty() {
                    return false;
                }
                let i = iy * d.nx + ix;
                let removed = remove_id(&mut d.columns[i], id);
                d.top[i] = d.columns[i].last().map_or(Real::NEG_INFINITY, |e| e.z);
                removed
            }
            Columns::Sparse(s) => {
                let key = column_key(ix, iy);
                let Some(col) = s.columns.get_mut(&key) else { return false };
                let removed = remove_id(col, id);
                if col.is_empty() {
                    s.columns.remove(&key);
                }
                removed
            }
        }
    }

    /// Puts `e` into column `(ix, iy)`.
    pub fn insert(&mut self, ix: usize, iy: usize, e: Entry) -> Result<(), EngineError> {
        match self {
            Columns::Dense(d) => d.insert(ix, iy, e),
            Columns::Sparse(s) => s.insert(ix, iy, e),
        }
    }

    pub fn heap_bytes(&self) -> usize {
        let entries = |c: &Column| c.capacity() * std::mem::size_of::<Entry>();
        match self {
            Columns::Dense(d) => {
                d.columns.capacity() * std::mem::size_of::<Column>()
                    + d.top.capacity() * std::mem::size_of::<Real>()
                    + d.columns.iter().map(entries).sum::<usize>()
            }
            Columns::Sparse(s) => {
                map_bytes(&s.columns) + s.columns.values().map(entries).sum::<usize>()
            }
        }
    }
}
