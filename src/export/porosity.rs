//! The porosity results of an [`Analysis`]: one JSON document, or one profile as CSV.

use crate::analysis::{Analysis, Segments, Surface, XBin, ZBin};
use serde::{Deserialize, Serialize};
use std::io::{self, BufWriter, Write};

/// Which profile a CSV holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// The z profile (`porosity_z.csv`).
    Z,
    /// The x profile (`porosity_x.csv`).
    X,
}

/// The porosity document: field names are public JSON.
#[derive(Serialize)]
struct PorosityDoc<'a> {
    porosity_bulk: Option<f64>,
    packing_fraction_bulk: Option<f64>,
    porosity_apparent: Option<f64>,
    bulk_slab_um: Option<[f64; 2]>,
    bin_um: f64,
    surface: &'a Surface,
    profile_z: &'a [ZBin],
    profile_x: &'a [XBin],
    segments: &'a Segments,
}

/// Writes `{porosity_bulk, packing_fraction_bulk, porosity_apparent, bulk_slab_um, bin_um,
/// surface, profile_z, profile_x, segments}` (compact JSON, streamed by serde_json, newline at
/// the end). Non-finite numbers, which the analysis does not produce, would print as `null`.
pub fn write_porosity_json(a: &Analysis, w: impl Write) -> io::Result<()> {
    let doc = PorosityDoc {
        porosity_bulk: a.porosity_bulk,
        packing_fraction_bulk: a.packing_fraction_bulk,
        porosity_apparent: a.porosity_apparent,
        bulk_slab_um: a.bulk_slab_um,
        bin_um: a.bin_um,
        surface: &a.surface,
        profile_z: &a.profile_z,
        profile_x: &a.profile_x,
        segments: &a.segments,
    };
    let mut w = BufWriter::new(w);
    serde_json::to_writer(&mut w, &doc)?;
    w.write_all(b"\n")?;
    w.flush()
}

/// Writes one profile as CSV: header `z_lo_um,z_hi_um,porosity` (or `x_lo_um,x_hi_um,porosity`),
/// one row per bin, floats as shortest round-trip decimals.
pub fn write_porosity_csv(a: &Analysis, axis: Axis, w: impl Write) -> io::Result<()> {
    let mut w = BufWriter::new(w);
    match axis {
        Axis::Z => {
            w.write_all(b"z_lo_um,z_hi_um,porosity\n")?;
            for b in &a.profile_z {
                writeln!(w, "{},{},{}", b.z_lo_um, b.z_hi_um, b.porosity)?;
            }
        }
        Axis::X => {
            w.write_all(b"x_lo_um,x_hi_um,porosity\n")?;
            for b in &a.profile_x {
                writeln!(w, "{},{},{}", b.x_lo_um, b.x_hi_um, b.porosity)?;
            }
        }
    }
    w.flush()
}
