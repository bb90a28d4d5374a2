//! Checks bodies against the schemas of `openapi.yaml` (OpenAPI 3.1: JSON Schema 2020-12).

use serde_json::{Value, json};
use std::sync::OnceLock;

/// `openapi.yaml` as JSON.
pub fn openapi() -> &'static Value {
    static DOC: OnceLock<Value> = OnceLock::new();
    DOC.get_or_init(|| {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml"))
            .expect("openapi.yaml");
        serde_yaml_ng::from_str(&text).expect("openapi.yaml parses")
    })
}

/// Asserts that `value` validates against `#/components/schemas/{name}`.
pub fn assert_valid(name: &str, value: &Value) {
    let doc = openapi();
    assert!(
        doc.pointer(&format!("/components/schemas/{name}")).is_some(),
        "openapi.yaml has no schema {name}"
    );
    let root = json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$ref": format!("#/components/schemas/{name}"),
        "components": doc["components"],
    });
    let v = jsonschema::validator_for(&root).expect("the schema compiles");
    let errors: Vec<String> =
        v.iter_errors(value).map(|e| format!("{} at {}", e, e.instance_path())).collect();
    assert!(errors.is_empty(), "{name} does not validate:\n{}\n{value:#}", errors.join("\n"));
}
