//! The packing as extended XYZ (`packing.xyz`), for OVITO and ASE.
//!
//! Specification: the extended XYZ format
//! (<https://github.com/libAtoms/extxyz#extended-xyz-specification>). Grammar of what this
//! writer emits:
//!
//! ```text
//! N
//! Lattice="LX 0 0 0 LY 0 0 0 LZ" Properties=species:S:1:pos:R:3:radius:R:1:id:I:1:rest:I:1:contacts:I:1 pbc="T T F" units="um" rest_codes="0:floor 1:three 2:stuck 3:two 4:hang"
//! X X Y Z R ID REST CONTACTS          (one line per sphere, in drop order)
//! ```
//!
//! Lengths are micrometres (the key `units="um"` says so; ASE and OVITO take the numbers as
//! they are). `pbc` is `"T T F"` for a periodic bed and `"F F F"` with walls; the lattice is
//! the box, `LZ` the top of the highest sphere ([`super::bed_top_um`]). Every sphere's
//! species is `X` (ASE's dummy element); `id` is the drop order from 0, as in the CSV; `rest`
//! the rest-kind code; `contacts` the sphere-sphere contact count.
//!
//! A spread bed (docs/model.md 7, `packing.layers` not empty) adds a column, `layer:I:1`
//! ([`XYZ_PROPERTIES_LAYERS`]: each sphere's layer, from 1), and the key `substrate_um=ZS`
//! after `units` (its substrate's height in the machine's frame; every `z` is measured from
//! it). A poured bed's file has neither, byte for byte what it was before layers existed.

use crate::packing::{Boundary, Packing};
use std::io::{self, Write};

/// The `Properties` key: the columns of every sphere line.
pub const XYZ_PROPERTIES: &str = "species:S:1:pos:R:3:radius:R:1:id:I:1:rest:I:1:contacts:I:1";
/// ... and of a spread bed's.
pub const XYZ_PROPERTIES_LAYERS: &str =
    "species:S:1:pos:R:3:radius:R:1:id:I:1:rest:I:1:contacts:I:1:layer:I:1";
/// Spheres per buffered chunk.
const CHUNK: usize = 8192;

/// Writes `packing` as extended XYZ (see the module doc for the grammar).
pub fn write_xyz(packing: &Packing, mut out: impl Write) -> io::Result<()> {
    let w = &mut out;
    let pbc = match packing.boundary {
        Boundary::Periodic => "T T F",
        Boundary::Walls => "F F F",
    };
    let spread = !packing.layers.is_empty();
    let properties = if spread { XYZ_PROPERTIES_LAYERS } else { XYZ_PROPERTIES };
    let mut f = ryu::Buffer::new();
    writeln!(w, "{}", packing.spheres.len())?;
    write!(w, "Lattice=\"{} 0 0 ", f.format(packing.lx))?;
    write!(w, "0 {} 0 ", f.format(packing.ly))?;
    write!(
        w,
        "0 0 {}\" Properties={properties} pbc=\"{pbc}\" units=\"um\" ",
        f.format(super::bed_top_um(packing))
    )?;
    if spread {
        write!(w, "substrate_um={} ", f.format(packing.substrate_um))?;
    }
    writeln!(w, "rest_codes=\"0:floor 1:three 2:stuck 3:two 4:hang\"")?;
    let mut buf = Vec::with_capacity(CHUNK * 96);
    for (c, chunk) in packing.spheres.chunks(CHUNK).enumerate() {
        buf.clear();
        for (k, s) in chunk.iter().enumerate() {
            buf.push(b'X');
            for v in [s.center.x, s.center.y, s.center.z, s.radius] {
                buf.push(b' ');
                buf.extend_from_slice(f.format(v).as_bytes());
            }
            let _ = write!(buf, " {} {} {}", c * CHUNK + k, s.rest as u8, s.contacts);
            if spread {
                let _ = write!(buf, " {}", packing.layers.get(c * CHUNK + k).copied().unwrap_or(0));
            }
            buf.push(b'\n');
        }
        w.write_all(&buf)?;
    }
    out.flush()
}
