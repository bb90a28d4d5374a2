//! The packing as CSV: `id,x_um,y_um,z_um,radius_um,rest,contacts`, one row per sphere in drop
//! order, `id` from 0, `rest` the lowercase kind name; a spread bed adds `layer` (from 1,
//! docs/model.md 7), its `z` measured from the bed's substrate.

use super::decimal::{push_f64, push_uint};
use crate::packing::Packing;
use std::io::{self, Write};
use std::ops::Range;

/// The header line of a poured bed, newline included.
const HEADER: &str = "id,x_um,y_um,z_um,radius_um,rest,contacts\n";
/// ... and of a spread bed.
const HEADER_LAYERS: &str = "id,x_um,y_um,z_um,radius_um,rest,contacts,layer\n";

/// The header line of `p`, newline included.
pub fn packing_csv_header(p: &Packing) -> &'static str {
    if p.layers.is_empty() { HEADER } else { HEADER_LAYERS }
}

/// Appends the rows of spheres `range` (ids) to `out`, each ending in a newline. Floats are
/// shortest round-trip decimals without exponent (see the module docs).
///
/// Panics when `range` is out of bounds, like slicing `p.spheres`.
pub fn packing_csv_rows(p: &Packing, range: Range<usize>, out: &mut Vec<u8>) {
    let first = range.start;
    for (k, s) in p.spheres[range].iter().enumerate() {
        let c = s.center;
        push_uint(out, (first + k) as u64);
        for v in [c.x, c.y, c.z, s.radius] {
            out.push(b',');
            push_f64(out, v);
        }
        out.push(b',');
        out.extend_from_slice(s.rest.as_str().as_bytes());
        out.push(b',');
        push_uint(out, u64::from(s.contacts));
        if let Some(&layer) = p.layers.get(first + k) {
            out.push(b',');
            push_uint(out, u64::from(layer));
        }
        out.push(b'\n');
    }
}

/// Writes the whole CSV: the header, then the rows in chunks of [`PACKING_CHUNK_ROWS`](super::PACKING_CHUNK_ROWS).
pub fn write_packing_csv(p: &Packing, mut w: impl Write) -> io::Result<()> {
    w.write_all(packing_csv_header(p).as_bytes())?;
    super::write_rows_in_chunks(p, &mut w, 64, packing_csv_rows)?;
    w.flush()
}
