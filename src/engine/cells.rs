//! The cells of one level of the neighbour grid, stored densely or sparsely (see the module
//! doc of `grid`). Both stores hold, per cell, the head of a singly linked list through the
//! grid's `next` array, and per column the highest occupied layer.

use super::EngineError;
use super::memory::{CellHash, map_bytes, reserve, reserve_entry, reserve_exact};
use smallvec::SmallVec;
use std::collections::HashMap;

/// Marks an empty cell or the end of a list.
pub const EMPTY: u32 = u32::MAX;

/// What the grid's allocations are reported as.
pub const WHAT: &str = "the neighbour grid";

/// Column `(ix, iy)` of a level as one integer.
#[inline]
fn column_key(ix: usize, iy: usize) -> u64 {
    ((iy as u64) << 32) | ix as u64
}

/// Every column of the level present, each a stack of whole layers.
#[derive(Clone, Debug, Default)]
pub struct Dense {
    /// Columns along x (the row length of both arrays).
    pub nx: usize,
    /// `nx * ny`: the cells of one layer.
    pub layer: usize,
    /// First sphere of each cell, `(iz * ny + iy) * nx + ix`; grows in whole layers.
    pub head: Vec<u32>,
    /// Highest occupied layer per column, `-1` when the column is empty; allocated on the
    /// first insertion.
    pub top: Vec<i32>,
}

impl Dense {
    /// Layers allocated so far.
    #[inline]
    pub fn layers(&self) -> usize {
        self.head.len() / self.layer
    }

    /// Cells (heads and column tops) this store holds with `layers` layers.
    pub fn cells_with(&self, layers: usize) -> u128 {
        self.layer as u128 * (layers as u128 + 1)
    }

    /// Puts sphere `id` at the head of cell `(ix, iy, iz)`.
    fn insert(
        &mut self,
        ix: usize,
        iy: usize,
        iz: usize,
        id: u32,
        next: &mut Vec<u32>,
    ) -> Result<(), EngineError> {
        if self.top.is_empty() {
            reserve_exact(&mut self.top, self.layer, WHAT)?;
            self.top.resize(self.layer, -1);
        }
        if iz >= self.layers() {
            // Whole layers, with an eighth more for the bed to grow into.
            let want = (iz + 1 + iz / 8).saturating_mul(self.layer);
            let more = want.saturating_sub(self.head.len());
            reserve_exact(&mut self.head, more, WHAT)?;
            self.head.resize(want, EMPTY);
        }
        let col = iy * self.nx + ix;
        let cell = iz * self.layer + col;
        next.push(self.head[cell]);
        self.head[cell] = id;
        self.top[col] = self.top[col].max(iz as i32);
        Ok(())
    }
}

/// One occupied column of a sparse level: its highest layer and its occupied cells.
#[derive(Clone, Debug)]
pub struct Column {
    pub top: i32,
    /// `(layer, head)` of each occupied cell, in increasing layer order.
    pub cells: SmallVec<[(i32, u32); 2]>,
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

    fn insert(
        &mut self,
        ix: usize,
        iy: usize,
        iz: usize,
        id: u32,
        next: &mut Vec<u32>,
    ) -> Result<(), EngineError> {
        reserve_entry(&mut self.columns, WHAT)?;
        let col = self
            .columns
            .entry(column_key(ix, iy))
            .or_insert_with(|| Column { top: -1, cells: SmallVec::new() });
        let iz = iz.min(i32::MAX as usize) as i32;
        match col.cells.binary_search_by_key(&iz, |c| c.0) {
            Ok(k) => {
                next.push(col.cells[k].1);
                col.cells[k].1 = id;
            }
            Err(k) => {
                next.push(EMPTY);
                col.cells.insert(k, (iz, id));
            }
        }
        col.top = col.top.max(iz);
        Ok(())
    }

    fn heap_bytes(&self) -> usize {
        map_bytes(&self.columns)
            + self
                .columns
                .values()
                .map(|c| if c.cells.spilled() { c.cells.capacity() * 8 } else { 0 })
                .sum::<usize>()
    }
}

/// The cells of one level.
#[derive(Clone, Debug)]
pub enum Cells {
    Dense(Dense),
    Sparse(Sparse),
}

impl Cells {
    /// Puts sphere `id` (the next id: `next.len()`) into cell `(ix, iy, iz)`.
    pub fn insert(
        &mut self,
        ix: usize,
        iy: usize,
        iz: usize,
        id: u32,
        next: &mut Vec<u32>,
    ) -> Result<(), EngineError> {
        reserve(next, 1, WHAT)?;
        match self {
            Cells::Dense(d) => d.insert(ix, iy, iz, id, next),
            Cells::Sparse(s) => s.insert(ix, iy, iz, id, next),
        }
    }

    /// Moves a dense store's lists into a sparse one (the lists themselves, in `next`, stay).
    pub fn make_sparse(&mut self) -> Result<(), EngineError> {
        let Cells::Dense(d) = self else { return Ok(()) };
        let mut s = Sparse::default();
        for (col, &top) in d.top.iter().enumerate() {
            if top < 0 {
                continue;
            }
            let (ix, iy) = (col % d.nx, col / d.nx);
            let mut cells = SmallVec::new();
            for iz in 0..=top as usize {
                let head = d.head[iz * d.layer + col];
                if head != EMPTY {
                    cells.push((iz as i32, head));
                }
            }
            reserve_entry(&mut s.columns, WHAT)?;
            s.columns.insert(column_key(ix, iy), Column { top, cells });
        }
        *self = Cells::Sparse(s);
        Ok(())
    }

    /// Cells a dense store has allocated (0 for a sparse one).
    pub fn dense_cells(&self) -> usize {
        match self {
            Cells::Dense(d) => d.head.len() + d.top.len(),
            Cells::Sparse(_) => 0,
        }
    }

    pub fn heap_bytes(&self) -> usize {
        match self {
            Cells::Dense(d) => d.head.capacity() * 4 + d.top.capacity() * 4,
            Cells::Sparse(s) => s.heap_bytes(),
        }
    }
}
