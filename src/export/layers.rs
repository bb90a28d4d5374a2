//! A spread job's layers (docs/model.md 7.2): `layers.csv`, one row a layer with the columns
//! of [`LAYER_COLUMNS`], and `layers.json`, an array of the same rows as objects. Floats
//! are shortest round-trip decimals in both (the CSV's without exponent, as every CSV here);
//! an absent figure (no sphere kept) is an empty CSV field and a JSON `null`.

use super::decimal::{push_f64, push_uint};
use crate::analysis::{LAYER_COLUMNS, LayerRow};
use std::io::{self, BufWriter, Write};

/// Writes `layers.csv`.
pub fn write_layers_csv(rows: &[LayerRow], w: impl Write) -> io::Result<()> {
    let mut w = BufWriter::new(w);
    w.write_all(LAYER_COLUMNS.join(",").as_bytes())?;
    w.write_all(b"\n")?;
    let mut line = Vec::with_capacity(256);
    for r in rows {
        line.clear();
        push_uint(&mut line, u64::from(r.layer));
        let floats = [r.blade_um, r.substrate_um, r.gap_um, r.solid_um, r.phi];
        for v in floats {
            line.push(b',');
            push_f64(&mut line, v);
        }
        for n in [r.dropped, r.removed, r.released, r.kept] {
            line.push(b',');
            push_uint(&mut line, n);
        }
        for v in [r.coverage, r.roughness_um] {
            line.push(b',');
            push_f64(&mut line, v);
        }
        let sizes = [r.d10_um, r.d50_um, r.d90_um, r.feed_d10_um, r.feed_d50_um, r.feed_d90_um];
        for v in sizes {
            line.push(b',');
            if let Some(v) = v {
                push_f64(&mut line, v);
            }
        }
        line.push(b'\n');
        w.write_all(&line)?;
    }
    w.flush()
}

/// Writes `layers.json` (compact, a newline at the end).
pub fn write_layers_json(rows: &[LayerRow], w: impl Write) -> io::Result<()> {
    let mut w = BufWriter::new(w);
    serde_json::to_writer(&mut w, rows)?;
    w.write_all(b"\n")?;
    w.flush()
}
