//! The structures of a job's two processes, each with the field that drives its size: the
//! job's (deposition, then analysis and the files) and the figures' (the packing read back,
//! analysed again, drawn). Sized from the engine's, the analysis's and the figures' own
//! estimates, each an upper bound.

use super::bed::BoundedBed;
use super::footprint::{WRITE_BUFFER_BYTES, saturate};
use super::wording::{default_note, num, round3};
use crate::analysis::AnalysisFootprint;
use crate::engine::EngineFootprint;
use crate::jobspec::JobSpec;
use crate::packing::Sphere;

/// Which process holds a structure, and when.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// The job's process, during the deposition.
    Deposition,
    /// The job's process, after the deposition (the grid is freed): analysis and files.
    Analysis,
    /// The job's process throughout (the spheres).
    Job,
    /// The process that renders the figures from the result files.
    Figures,
}

/// One structure of the estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// The process (and its phase) that holds it.
    pub phase: Phase,
    /// What it is, for a person ("the neighbour grid's cells").
    pub what: String,
    /// The job field that drives its size (a JSON pointer).
    pub pointer: &'static str,
    /// An upper bound of its peak heap, bytes.
    pub bytes: u64,
    /// The default the field took when the job left it out (`4 d_max = 8 um`), for the
    /// message; `None` when the job set it.
    pub default: Option<String>,
    /// What to set instead, for the message (`set a larger segment_um or a smaller box`);
    /// empty for a part no field drives.
    pub remedy: &'static str,
}

/// Every structure of `spec`'s processes on the bed `b`, with the engine's estimate `e` and
/// the analysis's `a`.
pub(super) fn parts(
    spec: &JobSpec,
    b: &BoundedBed,
    e: &EngineFootprint,
    a: &AnalysisFootprint,
) -> Vec<Part> {
    let (bed, count_pointer, d_least) = (&b.bed, b.count_pointer, b.d_least);
    let (spheres, d_min, d_max, height_um) = (bed.spheres, bed.d_min, bed.d_max, bed.height_um);
    let sides = format!("{} x {} um", num(bed.lx), num(bed.ly));
    let bin_default = default_note(spec.analysis.bin_um, "d_max / 4", a.bin_um);
    let edge_default = default_note(spec.analysis.segment_um, "4 d_max", a.segment_um);
    let count_remedy = match count_pointer {
        "/box/z_um" => "set a lower layer or a smaller box",
        "/drops" => "drop fewer spheres",
        _ => "set fewer particles",
    };
    let box_remedy = "set a smaller box";
    let part = |phase, what: String, pointer, bytes| Part {
        phase,
        what,
        pointer,
        bytes,
        default: None,
        remedy: "",
    };
    let packing_bytes = spheres.saturating_mul(std::mem::size_of::<Sphere>() as u64);
    vec![
        Part {
            remedy: count_remedy,
            ..part(Phase::Job, format!("{spheres} spheres"), count_pointer, e.spheres)
        },
        Part {
            remedy: box_remedy,
            ..part(
                Phase::Deposition,
                format!("the neighbour grid's cells ({sides} for {} um spheres)", num(d_min)),
                "/box/x_um",
                e.grid,
            )
        },
        Part {
            remedy: count_remedy,
            ..part(
                Phase::Deposition,
                format!("the neighbour grid's copies of the {spheres} spheres"),
                count_pointer,
                e.grid_entries,
            )
        },
        Part {
            remedy: box_remedy,
            ..part(
                Phase::Deposition,
                format!("the running surface's columns ({sides} for {} um spheres)", num(d_max)),
                "/box/x_um",
                e.surface,
            )
        },
        Part {
            remedy: box_remedy,
            ..part(
                Phase::Analysis,
                format!("surface columns ({sides} for {} um spheres)", num(round3(d_least))),
                "/box/x_um",
                saturate(a.surface),
            )
        },
        Part {
            default: bin_default.clone(),
            remedy: "set a larger bin_um",
            ..part(
                Phase::Analysis,
                format!("the z profile's bins (a bed up to {} um high)", num(height_um.ceil())),
                "/analysis/bin_um",
                saturate(a.profile_z),
            )
        },
        Part {
            default: bin_default,
            remedy: "set a larger bin_um",
            ..part(
                Phase::Analysis,
                format!("the x profile's bins ({} um wide)", num(bed.lx)),
                "/analysis/bin_um",
                saturate(a.profile_x),
            )
        },
        Part {
            default: edge_default,
            remedy: "set a larger segment_um or a smaller box",
            ..part(
                Phase::Analysis,
                format!(
                    "the segment cubes (under a mean surface up to {} um high)",
                    num(round3(a.height_mean_um))
                ),
                "/analysis/segment_um",
                saturate(a.segments),
            )
        },
        part(Phase::Analysis, "the writers' buffers".into(), "", WRITE_BUFFER_BYTES),
        Part {
            remedy: count_remedy,
            ..part(
                Phase::Figures,
                format!("{spheres} spheres read back"),
                count_pointer,
                packing_bytes,
            )
        },
        Part {
            remedy: count_remedy,
            ..part(
                Phase::Figures,
                format!("the figures' rasters and per-sphere lists ({spheres} spheres)"),
                count_pointer,
                crate::figures::peak_bytes(bed),
            )
        },
    ]
}
