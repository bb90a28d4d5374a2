//! OGC API - Processes - Part 1: Core discovery: landing page, conformance, processes.

use crate::server::library;
use crate::server::model::PROCESS_ID;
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

fn summary() -> Value {
    json!({
        "id": PROCESS_ID,
        "title": "Powder layer deposition",
        "description": "Drops spheres one at a time onto a substrate until the job's count or \
                        layer height is reached; returns the packing and its porosity profiles.",
        "version": env!("CARGO_PKG_VERSION"),
        "jobControlOptions": ["async-execute"],
        "outputTransmission": ["reference"],
        "links": [
            {"href": format!("/processes/{PROCESS_ID}"), "rel": "self",
             "type": "application/json", "title": "process description"},
            {"href": format!("/processes/{PROCESS_ID}/execution"),
             "rel": "http://www.opengis.net/def/rel/ogc/1.0/execute",
             "type": "application/json", "title": "execute"},
        ],
    })
}

/// `GET /processes`.
pub async fn processes() -> Json<Value> {
    Json(json!({
        "processes": [summary()],
        "links": [{"href": "/processes", "rel": "self", "type": "application/json"}],
    }))
}

/// `GET /processes/deposition`: the description, the job's inputs as JSON Schema.
pub async fn process() -> Json<Value> {
    let mut d = summary();
    let schema = library::job_schema();
    let props = schema.get("properties").and_then(Value::as_object).cloned().unwrap_or_default();
    let required: Vec<String> = schema
        .get("required")
        .and_then(Value::as_array)
        .map(|r| r.iter().filter_map(|v| v.as_str().map(String::from)).collect())
        .unwrap_or_default();
    let inputs: serde_json::Map<String, Value> = props
        .into_iter()
        .map(|(k, s)| {
            let min = if required.contains(&k) { 1 } else { 0 };
            (k.clone(), json!({"title": k, "schema": s, "minOccurs": min, "maxOccurs": 1}))
        })
        .collect();
    d["inputs"] = Value::Object(inputs);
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
