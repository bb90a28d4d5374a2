//! The packing as JSON:
//! `{"spheres":[{"id":0,"x_um":..,"y_um":..,"z_um":..,"radius_um":..,"rest":"floor","contacts":3},...]}`
//! streamed row by row. A spread bed (docs/model.md 7, `packing.layers` not empty) adds its
//! substrate's height in the machine's frame at the top, `{"substrate_um":..,"spheres":[..]}`
//! (every `z` is measured from it), and each sphere's `"layer"` (from 1) after `contacts`; a
//! poured bed's document has neither, byte for byte what it was before layers existed.

use super::decimal::{push_f64, push_uint};
use crate::packing::Packing;
use std::io::{self, Write};
use std::ops::Range;

/// The opening of the document of `p`, before any row.
pub fn packing_json_head(p: &Packing) -> String {
    if p.layers.is_empty() {
        return "{\"spheres\":[".to_string();
    }
    let mut out = b"{\"substrate_um\":".to_vec();
    number(&mut out, p.substrate_um);
    out.extend_from_slice(b",\"spheres\":[");
    String::from_utf8(out).unwrap_or_default()
}

/// The close of the document, after the last row (newline included).
pub fn packing_json_tail() -> &'static str {
    "]}\n"
}

/// A JSON number: shortest round-trip decimal; `null` for a non-finite value (never produced by
/// the engine, but JSON has no NaN).
fn number(out: &mut Vec<u8>, v: f64) {
    if v.is_finite() {
        push_f64(out, v);
    } else {
        out.extend_from_slice(b"null");
    }
}

/// Appends the rows of spheres `range` (ids) to `out`. Every row but id 0 starts with a comma,
/// so chunks cut anywhere concatenate into one valid array.
///
/// Panics when `range` is out of bounds, like slicing `p.spheres`.
pub fn packing_json_rows(p: &Packing, range: Range<usize>, out: &mut Vec<u8>) {
    let first = range.start;
    for (k, s) in p.spheres[range].iter().enumerate() {
        let id = first + k;
        if id > 0 {
            out.push(b',');
        }
        out.extend_from_slice(b"{\"id\":");
        push_uint(out, id as u64);
        out.extend_from_slice(b",\"x_um\":");
        number(out, s.center.x);
        out.extend_from_slice(b",\"y_um\":");
        number(out, s.center.y);
        out.extend_from_slice(b",\"z_um\":");
        number(out, s.center.z);
        out.extend_from_slice(b",\"radius_um\":");
        number(out, s.radius);
        out.extend_from_slice(b",\"rest\":\"");
        out.extend_from_slice(s.rest.as_str().as_bytes());
        out.extend_from_slice(b"\",\"contacts\":");
        push_uint(out, u64::from(s.contacts));
        if let Some(&layer) = p.layers.get(id) {
            out.extend_from_slice(b",\"layer\":");
            push_uint(out, u64::from(layer));
        }
        out.push(b'}');
    }
}

/// Writes the whole document: head, rows in chunks of [`PACKING_CHUNK_ROWS`](super::PACKING_CHUNK_ROWS), tail.
pub fn write_packing_json(p: &Packing, mut w: impl Write) -> io::Result<()> {
    w.write_all(packing_json_head(p).as_bytes())?;
    super::write_rows_in_chunks(p, &mut w, 110, packing_json_rows)?;
    w.write_all(packing_json_tail().as_bytes())?;
    w.flush()
}
