//! The check of an estimate against the deployment's [`Limits`]: a refusal names the field
//! that drives the largest structure of the process that peaks, says when that field took
//! its default, and what to set instead.

use super::footprint::{CROSSINGS_PER_SPHERE, Footprint, saturate};
use super::wording::num;
use crate::jobspec::{FieldError, ValidationErrors};
use crate::limits::Limits;
use crate::memory::{amount, human_bytes};

impl Footprint {
    /// Refuses the job when its peak memory exceeds `limits.max_memory_bytes` (the problem
    /// names the field that drives the largest structure) or when its analysis would cost
    /// more than depositing `limits.max_particles` spheres.
    pub fn check(&self, limits: &Limits) -> Result<(), ValidationErrors> {
        let mut problems = Vec::new();
        let peak = self.peak_bytes(limits.figures);
        if peak > limits.max_memory_bytes {
            let p = self.largest(limits.figures);
            let pointer = if p.pointer.is_empty() { self.count_pointer } else { p.pointer };
            let default =
                p.default.as_ref().map_or(String::new(), |d| format!("at its default ({d}) "));
            let remedy =
                if p.remedy.is_empty() { String::new() } else { format!("; {}", p.remedy) };
            problems.push(FieldError {
                pointer: pointer.into(),
                detail: format!(
                    "{default}the job needs {} of memory, {} of it for {}; the limit is {} ({}){remedy}",
                    amount(peak),
                    human_bytes(p.bytes),
                    p.what,
                    human_bytes(limits.max_memory_bytes),
                    limits.memory_setting
                ),
            });
        }
        let analysis_work = self.crossings / CROSSINGS_PER_SPHERE;
        if analysis_work > limits.max_particles as f64 {
            problems.push(FieldError {
                pointer: "/analysis/bin_um".into(),
                detail: format!(
                    "bins this narrow make the profiles cost about as much as depositing {} \
                     spheres ({} sphere-bin crossings), more than the limit of {} \
                     (max_particles); use wider bins",
                    saturate(analysis_work),
                    num(self.crossings.round()),
                    limits.max_particles
                ),
            });
        }
        if problems.is_empty() { Ok(()) } else { Err(ValidationErrors(problems)) }
    }
}
