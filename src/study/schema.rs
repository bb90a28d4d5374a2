//! The JSON Schema (2020-12) of a study request: what `parse_study` reads, for tools that
//! build requests from a schema (the OGC process `study`'s description, `openapi.yaml`'s
//! `Study`). The schema states the shape; `parse_study` checks more (a pointer that resolves
//! to a numeric field of the base job, log-scale values above zero, the budget of every
//! point), each problem at its pointer.

use super::measure::MEASURES;
use super::spec::{DEFAULT_MAX_FIT_EVALUATIONS, DEFAULT_MAX_STUDY_JOBS};
use serde_json::{Value, json};

fn scale() -> Value {
    json!({"enum": ["linear", "log"], "default": "linear",
           "description": "How the values are spaced (a range) and how the figure's x axis is drawn."})
}

fn pointer(example: &str) -> Value {
    json!({"type": "string", "pattern": "^/",
           "description": format!("A JSON pointer to a numeric field of the base job, e.g. `{example}`; \
                                   the second fraction of a two-component mixture follows the first \
                                   (1 minus it)."),
           "examples": [example, "/box/layer_height_um", "/psd/components/0/fraction"]})
}

fn measure_names() -> Value {
    json!({"enum": MEASURES.iter().map(|m| m.name).collect::<Vec<_>>()})
}

/// The schema of a study whose `base` is described by `base` (the job's schema itself, or a
/// reference to it: `{"$ref": "#/components/schemas/Job"}`).
pub fn study_json_schema(base: Value) -> Value {
    let axis = json!({
        "title": "Axis",
        "description": "A varied field: its values, or a range of `steps` values from `from` to `to`.",
        "type": "object",
        "required": ["field"],
        "additionalProperties": false,
        "properties": {
            "field": pointer("/adhesion/gap_nm"),
            "values": {"type": "array", "minItems": 1, "items": {"type": "number"}},
            "from": {"type": "number"},
            "to": {"type": "number"},
            "steps": {"type": "integer", "minimum": 2},
            "scale": scale(),
        },
        "oneOf": [{"required": ["values"]}, {"required": ["from", "to", "steps"]}],
    });
    let fit = json!({
        "title": "Fit",
        "description": "Finds the value of `field` in `range` at which the seed-averaged `measure` \
                        meets `target` within `tolerance` (Illinois bracketing; docs/studies.md).",
        "type": "object",
        "required": ["field", "range", "measure", "target", "tolerance"],
        "additionalProperties": false,
        "properties": {
            "field": pointer("/adhesion/gap_nm"),
            "range": {"type": "array", "minItems": 2, "maxItems": 2, "items": {"type": "number"}},
            "scale": scale(),
            "measure": measure_names(),
            "target": {"type": "number"},
            "tolerance": {"type": "number", "exclusiveMinimum": 0},
            "seeds": {"type": "integer", "minimum": 1, "default": 1},
            "max_evaluations": {"type": "integer", "minimum": 2,
                                "default": DEFAULT_MAX_FIT_EVALUATIONS},
        },
    });
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "Study",
        "description": format!(
            "A family of jobs over one or two numeric fields of `base` (`vary`: a grid), or the \
             search of one field for a target (`fit`). Every point-seed runs as an ordinary job; \
             a study runs at most `max_study_jobs` jobs ({DEFAULT_MAX_STUDY_JOBS} by default)."),
        "type": "object",
        "required": ["base"],
        "additionalProperties": false,
        "properties": {
            "base": base,
            "vary": {"type": "array", "minItems": 1, "maxItems": 2, "items": axis},
            "seeds": {"type": "integer", "minimum": 1, "default": 1,
                      "description": "Seeds a point: the base seed plus 0..k-1 (`common`)."},
            "seed_policy": {"enum": ["common", "distinct"], "default": "common"},
            "measures": {"type": "array", "minItems": 1, "uniqueItems": true,
                         "items": measure_names()},
            "fit": fit,
        },
        "oneOf": [{"required": ["vary"]}, {"required": ["fit"]}],
    })
}
