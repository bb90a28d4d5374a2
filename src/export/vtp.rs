//! The packing as VTK XML PolyData (`packing.vtp`), for ParaView, VTK, meshio and PyVista.
//!
//! Specification: "VTK File Formats", XML formats, PolyData
//! (<https://docs.vtk.org/en/latest/design_documents/VTKFileFormats.html>). Grammar of what
//! this writer emits (`N` spheres, every array in drop order):
//!
//! ```text
//! <?xml version="1.0"?>
//! <VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">
//!  <PolyData>
//!   <FieldData>
//!    <Array type="String" Name="rest_names" NumberOfTuples="5" format="ascii">CODES</Array>
//!    <DataArray type="Float64" Name="box_um" NumberOfComponents="2" NumberOfTuples="1" format="ascii">LX LY</DataArray>
//!    <DataArray type="Int32" Name="periodic" NumberOfTuples="1" format="ascii">0|1</DataArray>
//!    <DataArray type="Float64" Name="substrate_um" NumberOfTuples="1" format="ascii">ZS</DataArray> (spread beds)
//!   </FieldData>
//!   <Piece NumberOfPoints="N" NumberOfVerts="N" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0">
//!    <PointData Scalars="radius">
//!     <DataArray type="Float64" Name="radius" format="binary">B64</DataArray>   (um)
//!     <DataArray type="Float64" Name="diameter" format="binary">B64</DataArray> (um)
//!     <DataArray type="Int64" Name="id" format="binary">B64</DataArray>         (drop order, from 0)
//!     <DataArray type="Int32" Name="rest" format="binary">B64</DataArray>       (code, below)
//!     <DataArray type="Int32" Name="contacts" format="binary">B64</DataArray>
//!     <DataArray type="Int32" Name="layer" format="binary">B64</DataArray>      (spread beds: from 1)
//!    </PointData>
//!    <Points><DataArray type="Float64" Name="Points" NumberOfComponents="3" format="binary">B64</DataArray></Points>
//!    <Verts>  (one vertex cell per sphere, so ParaView shows the points at once)
//!     <DataArray type="Int64" Name="connectivity" format="binary">B64</DataArray> (0..N)
//!     <DataArray type="Int64" Name="offsets" format="binary">B64</DataArray>      (1..=N)
//!    </Verts>
//!   </Piece>
//!  </PolyData>
//! </VTKFile>
//! ```
//!
//! `B64` is VTK's inline binary: the base64 of one stream, an 8-byte little-endian byte count
//! (`header_type="UInt64"`) followed by the values, little-endian. `CODES` is VTK's ASCII
//! string array: each name's bytes as decimal numbers, each name ended by `0`. Rest codes
//! are [`RestKind`]'s order: 0 floor, 1 three, 2 stuck, 3 two, 4 hang. Coordinates and radii
//! are micrometres, like the CSV.
//!
//! A spread bed (docs/model.md 7, `packing.layers` not empty) adds each sphere's `layer` and
//! its substrate's height `ZS` in the machine's frame (every `z` is measured from it); a
//! poured bed's file has neither, byte for byte what it was before layers existed.
//!
//! Streaming: each array is one pass over the spheres, encoded a chunk at a time through
//! `base64::write::EncoderWriter`; memory stays constant whatever the bed's size. (`vtkio`
//! builds the whole file in memory, so it is used only as the tests' reader.)

use crate::packing::{Boundary, Packing, RestKind, Sphere};
use base64::engine::general_purpose::STANDARD;
use base64::write::EncoderWriter;
use std::io::{self, Write};

/// Spheres per encoded chunk.
const CHUNK: usize = 8192;

/// Writes `packing` as VTK XML PolyData (see the module doc for the grammar).
pub fn write_vtp(packing: &Packing, mut out: impl Write) -> io::Result<()> {
    let w = &mut out;
    let n = packing.spheres.len();
    w.write_all(
        b"<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" \
          byte_order=\"LittleEndian\" header_type=\"UInt64\">\n <PolyData>\n  <FieldData>\n",
    )?;
    write!(
        w,
        "   <Array type=\"String\" Name=\"rest_names\" NumberOfTuples=\"5\" format=\"ascii\">"
    )?;
    for (k, kind) in RestKind::ALL.iter().enumerate() {
        for b in kind.as_str().bytes() {
            write!(w, "{b} ")?;
        }
        w.write_all(if k + 1 < RestKind::ALL.len() { b"0 " } else { b"0" })?;
    }
    w.write_all(b"</Array>\n")?;
    writeln!(
        w,
        "   <DataArray type=\"Float64\" Name=\"box_um\" NumberOfComponents=\"2\" NumberOfTuples=\"1\" format=\"ascii\">{} {}</DataArray>",
        packing.lx, packing.ly
    )?;
    writeln!(
        w,
        "   <DataArray type=\"Int32\" Name=\"periodic\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>",
        i32::from(packing.boundary == Boundary::Periodic)
    )?;
    let spread = !packing.layers.is_empty();
    if spread {
        writeln!(
            w,
            "   <DataArray type=\"Float64\" Name=\"substrate_um\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>",
            packing.substrate_um
        )?;
    }
    w.write_all(b"  </FieldData>\n")?;
    writeln!(
        w,
        "  <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n   <PointData Scalars=\"radius\">"
    )?;
    let s = &packing.spheres;
    array(w, "Float64", "radius", 1, s, |_, s, b| b.extend_from_slice(&s.radius.to_le_bytes()))?;
    array(w, "Float64", "diameter", 1, s, |_, s, b| {
        b.extend_from_slice(&(2.0 * s.radius).to_le_bytes())
    })?;
    array(w, "Int64", "id", 1, s, |i, _, b| b.extend_from_slice(&(i as i64).to_le_bytes()))?;
    array(w, "Int32", "rest", 1, s, |_, s, b| b.extend_from_slice(&(s.rest as i32).to_le_bytes()))?;
    array(w, "Int32", "contacts", 1, s, |_, s, b| {
        b.extend_from_slice(&i32::from(s.contacts).to_le_bytes())
    })?;
    if spread {
        let layers = &packing.layers;
        array(w, "Int32", "layer", 1, s, |i, _, b| {
            b.extend_from_slice(&(layers.get(i).copied().unwrap_or(0) as i32).to_le_bytes())
        })?;
    }
    w.write_all(b"   </PointData>\n   <Points>\n")?;
    array(w, "Float64", "Points", 3, s, |_, s, b| {
        for v in [s.center.x, s.center.y, s.center.z] {
            b.extend_from_slice(&v.to_le_bytes());
        }
    })?;
    w.write_all(b"   </Points>\n   <Verts>\n")?;
    array(w, "Int64", "connectivity", 1, s, |i, _, b| {
        b.extend_from_slice(&(i as i64).to_le_bytes())
    })?;
    array(w, "Int64", "offsets", 1, s, |i, _, b| {
        b.extend_from_slice(&(i as i64 + 1).to_le_bytes())
    })?;
    w.write_all(b"   </Verts>\n  </Piece>\n </PolyData>\n</VTKFile>\n")?;
    out.flush()
}

/// One inline binary `DataArray` of `comps` components of `ty` per sphere, each sphere's
/// bytes appended by `put(id, sphere, buf)`.
fn array(
    w: &mut impl Write,
    ty: &str,
    name: &str,
    comps: usize,
    spheres: &[Sphere],
    put: impl Fn(usize, &Sphere, &mut Vec<u8>),
) -> io::Result<()> {
    let size = match ty {
        "Float64" | "Int64" => 8,
        _ => 4,
    };
    write!(w, "    <DataArray type=\"{ty}\" Name=\"{name}\"")?;
    if comps > 1 {
        write!(w, " NumberOfComponents=\"{comps}\"")?;
    }
    w.write_all(b" format=\"binary\">")?;
    {
        let mut enc = EncoderWriter::new(&mut *w, &STANDARD);
        let bytes = (spheres.len() * comps * size) as u64;
        enc.write_all(&bytes.to_le_bytes())?;
        let mut buf = Vec::with_capacity(CHUNK * comps * size);
        for (c, chunk) in spheres.chunks(CHUNK).enumerate() {
            buf.clear();
            for (k, s) in chunk.iter().enumerate() {
                put(c * CHUNK + k, s, &mut buf);
            }
            enc.write_all(&buf)?;
        }
        enc.finish()?;
    }
    w.write_all(b"</DataArray>\n")
}
