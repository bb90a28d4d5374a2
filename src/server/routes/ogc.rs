//! OGC API - Processes - Part 1: Core discovery: landing page, conformance, processes.
//!
//! Two processes: `deposition` (one job: `routes::jobs`) and `study` (a family of jobs:
//! `routes::studies`). Each is described with its inputs as JSON Schema, one input a
//! top-level member of the request, and executed at `/processes/{id}/execution` with the
//! request as `inputs`; the 201's `Location` is the job's (`/jobs/{id}`) or the study's
//! (`/studies/{id}`) status.

use crate::server::library;
use crate::server::model::{PROCESS_ID, STUDY_PROCESS_ID};
use axum::Json;
use serde_json::{Value, json};

/// Conformance classes this service implements.
const CONFORMS_TO: [&str; 4] = [
    "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/core",
    "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/json",
    "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/job-list",
    "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/dismiss",
];

/// `GET /`.
pub async fn landing() -> Json<Value> {
    Json(json!({
        "title": "powderbed",
        "description": "Packing of a poured powder layer by exact sequential deposition of spheres",
        "links": [
            {"href": "/", "rel": "self", "type": "application/json", "title": "this document"},
            {"href": "/openapi.yaml", "rel": "service-desc",
             "type": "application/vnd.oai.openapi;version=3.1", "title": "the API definition"},
            {"href": "/conformance", "rel": "http://www.opengis.net/def/rel/ogc/1.0/conformance",
             "type": "application/json", "title": "conformance classes"},
            {"href": "/processes", "rel": "http://www.opengis.net/def/rel/ogc/1.0/processes",
             "type": "application/json", "title": "processes"},
            {"href": "/jobs", "rel": "http://www.opengis.net/def/rel/ogc/1.0/job-list",
             "type": "application/json", "title": "jobs"},
        ],
    }))
}

/// `GET /conformance`.
pub async fn conformance() -> Json<Value> {
    Json(json!({"conformsTo": CONFORMS_TO}))
}

/// The summary of process `id`: its title, description, version and links.
fn summary(id: &str) -> Value {
    let (title, description) = if id == STUDY_PROCESS_ID {
        (
            "Study: a family of depositions, or a fit",
            "Runs a job over one or two numeric fields of a base job (a grid, k seeds a point) or \
             searches one field for the value at which a measure meets a target (a fit); \
             returns the table (a row a point), its figure, and a fit's value.",
        )
    } else {
        (
            "Powder layer deposition",
            "Drops spheres one at a time onto a substrate until the job's count or layer height \
             is reached; returns the packing and its porosity profiles.",
        )
    };
    json!({
        "id": id,
        "title": title,
        "description": description,
        "version": env!("CARGO_PKG_VERSION"),
        "jobControlOptions": ["async-execute"],
        "outputTransmission": ["reference"],
        "links": [
            {"href": format!("/processes/{id}"), "rel": "self",
             "type": "application/json", "title": "process description"},
            {"href": format!("/processes/{id}/execution"),
             "rel": "http://www.opengis.net/def/rel/ogc/1.0/execute",
             "type": "application/json", "title": "execute"},
        ],
    })
}

/// `GET /processes`.
pub async fn processes() -> Json<Value> {
    Json(json!({
        "processes": [summary(PROCESS_ID), summary(STUDY_PROCESS_ID)],
        "links": [{"href": "/processes", "rel": "self", "type": "application/json"}],
    }))
}

/// The OGC inputs of a request whose schema is `schema`: one a top-level member, with its
/// schema, `minOccurs` 1 when required.
fn inputs(schema: &Value) -> Value {
    let props = schema.get("properties").and_then(Value::as_object).cloned().unwrap_or_default();
    let required: Vec<&str> = schema
        .get("required")
        .and_then(Value::as_array)
        .map(|r| r.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    let inputs: serde_json::Map<String, Value> = props
        .into_iter()
        .map(|(k, s)| {
            let min = if required.contains(&k.as_str()) { 1 } else { 0 };
            (k.clone(), json!({"title": k, "schema": s, "minOccurs": min, "maxOccurs": 1}))
        })
        .collect();
    Value::Object(inputs)
}

/// `GET /processes/deposition`: the description, the job's inputs as JSON Schema.
pub async fn process() -> Json<Value> {
    let mut d = summary(PROCESS_ID);
    let schema = library::job_schema();
    d["inputs"] = inputs(&schema);
    d["jobSchema"] = schema;
    d["outputs"] = json!({
        "summary": {"title": "run summary", "schema": {"type": "object",
                    "contentMediaType": "application/json"}},
        "packing": {"title": "every sphere", "schema": {"type": "string",
                    "contentMediaType": "text/csv"}},
        "porosity": {"title": "porosity profiles", "schema": {"type": "object",
                     "contentMediaType": "application/json"}},
    });
    Json(d)
}

/// `GET /processes/study`: the description, the study's inputs as JSON Schema (`base` is a
/// job, `jobSchema` the job's schema, `studySchema` the whole request's).
pub async fn study_process() -> Json<Value> {
    let mut d = summary(STUDY_PROCESS_ID);
    let job = library::job_schema();
    let schema = crate::study::study_json_schema(job.clone());
    d["inputs"] = inputs(&schema);
    d["jobSchema"] = job;
    d["studySchema"] = schema;
    d["outputs"] = json!({
        "study": {"title": "the table, a row a point: the varied fields, seeds, \
                            MEASURE_mean and MEASURE_std, jobs",
                  "schema": {"type": "string", "contentMediaType": "text/csv"}},
        "fit": {"title": "a fit's value, achieved mean and spread, reached, span",
                "schema": {"type": "object", "contentMediaType": "application/json"}},
        "figure": {"title": "each measure against the parameter",
                   "schema": {"type": "string", "contentMediaType": "image/svg+xml"}},
    });
    Json(d)
}
