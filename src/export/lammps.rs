//! The packing as one LAMMPS / LIGGGHTS dump snapshot (`packing.dump`), for OVITO, LIGGGHTS
//! `read_dump` and the LAMMPS tools.
//!
//! Specification: the LAMMPS `dump` command, style `custom`
//! (<https://docs.lammps.org/dump.html>). Grammar of what this writer emits:
//!
//! ```text
//! ITEM: TIMESTEP
//! 0
//! ITEM: NUMBER OF ATOMS
//! N
//! ITEM: BOX BOUNDS pp pp fm          (walls: ff ff fm)
//! 0 LX
//! 0 LY
//! 0 ZHI
//! ITEM: ATOMS id type x y z radius diameter rest contacts
//! ID 1 X Y Z R D REST CONTACTS       (one line per sphere, in drop order)
//! ```
//!
//! A spread bed (docs/model.md 7, `packing.layers` not empty) has two more columns,
//! `ITEM: ATOMS id type x y z radius diameter rest contacts layer substrate`: each sphere's
//! `layer` (from 1) and its substrate's height in the machine's frame (metres, the same on
//! every row; every `z` is measured from it). The substrate is a column because the dump has
//! no header line for a number of one's own: LAMMPS' `read_dump` accepts only `ITEM: UNITS`
//! and `ITEM: TIME` besides the four items above and stops at any other, while every reader
//! (`read_dump` picks columns by name, OVITO maps each to a property) takes extra columns.
//! A poured bed's file has neither, byte for byte what it was before layers existed.
//!
//! Units are SI, metres, as LIGGGHTS' `units si` expects (micrometres times `1e-6`, printed
//! as the shortest decimal of that product). `id` is the drop order plus one (LAMMPS ids start
//! at 1); `type` is 1 for every sphere (one material); `rest` is the rest-kind code (0 floor,
//! 1 three, 2 stuck, 3 two, 4 hang); `contacts` the sphere-sphere contact count. The box is
//! `[0, Lx] x [0, Ly] x [0, ZHI]`, `ZHI` the top of the highest sphere ([`super::bed_top_um`]);
//! x and y are periodic (`pp`) or walled (`ff`); z is fixed at the floor and shrink-wrapped
//! above (`fm`).

use crate::packing::{Boundary, Packing};
use std::io::{self, Write};

/// Metres per micrometre.
const M_PER_UM: f64 = 1e-6;
/// Spheres per buffered chunk.
const CHUNK: usize = 8192;

/// Writes `packing` as a one-snapshot LAMMPS dump (see the module doc for the grammar).
pub fn write_lammps(packing: &Packing, mut out: impl Write) -> io::Result<()> {
    let w = &mut out;
    let n = packing.spheres.len();
    let xy = match packing.boundary {
        Boundary::Periodic => "pp pp",
        Boundary::Walls => "ff ff",
    };
    let mut f = ryu::Buffer::new();
    write!(w, "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS {xy} fm\n")?;
    for hi in [packing.lx, packing.ly, super::bed_top_um(packing)] {
        writeln!(w, "0 {}", f.format(hi * M_PER_UM))?;
    }
    let spread = !packing.layers.is_empty();
    w.write_all(b"ITEM: ATOMS id type x y z radius diameter rest contacts")?;
    w.write_all(if spread { b" layer substrate\n" } else { b"\n" })?;
    let substrate = f.format(packing.substrate_um * M_PER_UM).to_string();
    let mut buf = Vec::with_capacity(CHUNK * 96);
    for (c, chunk) in packing.spheres.chunks(CHUNK).enumerate() {
        buf.clear();
        for (k, s) in chunk.iter().enumerate() {
            let _ = write!(buf, "{} 1", c * CHUNK + k + 1);
            for v in [s.center.x, s.center.y, s.center.z, s.radius, 2.0 * s.radius] {
                buf.push(b' ');
                buf.extend_from_slice(f.format(v * M_PER_UM).as_bytes());
            }
            let _ = write!(buf, " {} {}", s.rest as u8, s.contacts);
            if spread {
                let layer = packing.layers.get(c * CHUNK + k).copied().unwrap_or(0);
                let _ = write!(buf, " {layer} {substrate}");
            }
            buf.push(b'\n');
        }
        w.write_all(&buf)?;
    }
    out.flush()
}
