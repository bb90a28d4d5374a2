//! `packing.f32`: the packing as fixed-size little-endian binary records, for the web page's
//! 3D viewer (a browser reads it straight into a `Float32Array`) and for scripts (numpy's
//! `frombuffer` with the dtype below). About a quarter of the CSV's size, and no parsing.
//!
//! Grammar (every integer little-endian):
//!
//! ```text
//! bytes 0..4      ASCII "PBF1" (powderbed binary, format 1)
//! bytes 4..8      u32 H: length of the JSON header, a multiple of 4
//! bytes 8..8+H    the JSON header (UTF-8, padded with spaces): F32Header
//! then            `spheres` records of 20 bytes, in drop order:
//!   0..16         x_um, y_um, z_um, radius_um as IEEE 754 float32
//!   16            rest as u8, an index into the header's `rest_kinds`
//!   17            0
//!   18..20        contacts as u16
//! ```
//!
//! Records start at a multiple of 4, so `new Float32Array(buf, 8 + H, 5 * spheres)` reads
//! them in place (5 words per sphere: the fifth holds rest and contacts). In numpy:
//! `np.dtype([("x","<f4"),("y","<f4"),("z","<f4"),("r","<f4"),("rest","u1"),("pad","u1"),
//! ("contacts","<u2")])`. A file may hold a subset of the bed: record `k` is the bed's
//! sphere `k * stride` (the service's `?max=`); the whole bed has `stride` 1.

use crate::packing::{Boundary, Packing, RestKind};
use serde::{Deserialize, Serialize};
use std::io::{self, Write};

/// The first four bytes.
pub const F32_MAGIC: &[u8; 4] = b"PBF1";
/// Bytes of one record.
pub const F32_RECORD_BYTES: usize = 20;

/// One field of a record: its name, type and byte offset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct F32Field {
    /// The field's name (`x_um`, `y_um`, `z_um`, `radius_um`, `rest`, `contacts`).
    pub name: String,
    /// Its type (`float32`, `uint8`, `uint16`).
    #[serde(rename = "type")]
    pub ty: String,
    /// Its byte offset in a record.
    pub offset: u32,
}

/// The JSON header of a `packing.f32`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct F32Header {
    /// `powderbed-f32`.
    pub format: String,
    /// 1.
    pub version: u32,
    /// Records in this file.
    pub spheres: u64,
    /// Spheres in the bed.
    pub bed_spheres: u64,
    /// Record `k` is the bed's sphere `k * stride` (1: the whole bed).
    pub stride: u64,
    /// `[Lx, Ly, top]`: the box, micrometres, its height the top of the highest sphere.
    pub box_um: [f64; 3],
    /// The bed's lateral boundary.
    pub boundary: Boundary,
    /// Smallest and largest diameter in the bed, micrometres (0 for an empty bed).
    pub d_min_um: f64,
    /// Largest diameter.
    pub d_max_um: f64,
    /// Bytes of one record ([`F32_RECORD_BYTES`]).
    pub record_bytes: u32,
    /// The record's fields, in order.
    pub fields: Vec<F32Field>,
    /// The rest kinds, in the order of the `rest` byte's values.
    pub rest_kinds: Vec<String>,
}

impl F32Header {
    /// The header of the whole bed `p`.
    pub fn of(p: &Packing) -> F32Header {
        let field =
            |name: &str, ty: &str, offset| F32Field { name: name.into(), ty: ty.into(), offset };
        let (lo, hi) = p.spheres.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), s| {
            (lo.min(2.0 * s.radius), hi.max(2.0 * s.radius))
        });
        F32Header {
            format: "powderbed-f32".into(),
            version: 1,
            spheres: p.spheres.len() as u64,
            bed_spheres: p.spheres.len() as u64,
            stride: 1,
            box_um: [p.lx, p.ly, super::bed_top_um(p)],
            boundary: p.boundary,
            d_min_um: if lo.is_finite() { lo } else { 0.0 },
            d_max_um: hi,
            record_bytes: F32_RECORD_BYTES as u32,
            fields: vec![
                field("x_um", "float32", 0),
                field("y_um", "float32", 4),
                field("z_um", "float32", 8),
                field("radius_um", "float32", 12),
                field("rest", "uint8", 16),
                field("contacts", "uint16", 18),
            ],
            rest_kinds: RestKind::ALL.iter().map(|k| k.as_str().to_string()).collect(),
        }
    }

    /// The magic, the length and the JSON, padded: every byte before the records.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut json = serde_json::to_vec(self).unwrap_or_default();
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let mut out = Vec::with_capacity(8 + json.len());
        out.extend_from_slice(F32_MAGIC);
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(&json);
        out
    }

    /// Reads the header from the first bytes of a file: the header and the offset of the
    /// first record; `None` if `head` is not (or not enough of) a `packing.f32`.
    pub fn parse(head: &[u8]) -> Option<(F32Header, usize)> {
        if head.len() < 8 || &head[..4] != F32_MAGIC {
            return None;
        }
        let h = u32::from_le_bytes(head[4..8].try_into().ok()?) as usize;
        let json = head.get(8..8 + h)?;
        Some((serde_json::from_slice(json).ok()?, 8 + h))
    }
}

/// One record.
fn record(s: &crate::packing::Sphere) -> [u8; F32_RECORD_BYTES] {
    let mut r = [0u8; F32_RECORD_BYTES];
    for (k, v) in [s.center.x, s.center.y, s.center.z, s.radius].into_iter().enumerate() {
        r[4 * k..4 * k + 4].copy_from_slice(&(v as f32).to_le_bytes());
    }
    r[16] = s.rest as u8;
    r[18..20].copy_from_slice(&s.contacts.to_le_bytes());
    r
}

/// Writes the whole bed `p` as a `packing.f32`, streaming (records rendered in buffers of
/// `PACKING_CHUNK_ROWS`).
pub fn write_f32(p: &Packing, mut out: impl Write) -> io::Result<()> {
    out.write_all(&F32Header::of(p).to_bytes())?;
    let mut buf = Vec::with_capacity(super::PACKING_CHUNK_ROWS * F32_RECORD_BYTES);
    for chunk in p.spheres.chunks(super::PACKING_CHUNK_ROWS) {
        buf.clear();
        for s in chunk {
            buf.extend_from_slice(&record(s));
        }
        out.write_all(&buf)?;
    }
    out.flush()
}
