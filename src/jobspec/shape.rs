//! The shape check: a parsed job (`serde_json::Value`) against the job's JSON Schema
//! (`schema.rs`), every problem at once, each at the JSON pointer of the value it is about.
//!
//! The schema is the one description of the wire format: it is published (in
//! `/processes/deposition` and `openapi.yaml`) and it is what this module enforces, so the
//! two cannot differ. This is an interpreter of the part of JSON Schema 2020-12 the schema
//! uses ([`KEYWORDS`]; a test walks the schema to keep it so, and the fuzz test compares
//! every verdict with the `jsonschema` crate's), written here rather than taken from a
//! general validator so that each problem reads as a sentence about the field
//! (`/psd/diameter_um: must be a number, not "x"`) and lands on the field itself: a missing
//! or unknown field at its own pointer, not its parent's. A `oneOf` whose branches are
//! tagged by a `kind` constant (the size distributions) is dispatched by the instance's
//! `kind`, so the problems come from that kind's schema alone.

use super::validate::FieldError;
use serde_json::{Map, Number, Value};
use std::cmp::Ordering;
use std::sync::OnceLock;

/// Every keyword the checker understands; the annotations among them (`title`,
/// `description`, `default`, `examples`, `x-order`: the order a form shows an object's
/// fields in, `$schema`, `$comment`) change no verdict.
#[cfg(test)]
const KEYWORDS: [&str; 22] = [
    "type",
    "properties",
    "required",
    "additionalProperties",
    "enum",
    "const",
    "oneOf",
    "anyOf",
    "minimum",
    "maximum",
    "exclusiveMinimum",
    "exclusiveMaximum",
    "items",
    "minItems",
    "maxItems",
    "title",
    "description",
    "default",
    "examples",
    "x-order",
    "$schema",
    "$comment",
];

/// The job's schema, built once.
fn schema() -> &'static Value {
    static SCHEMA: OnceLock<Value> = OnceLock::new();
    SCHEMA.get_or_init(super::job_json_schema)
}

/// Every way `job` departs from the job's JSON Schema (none: the shape is sound).
pub fn check_shape(job: &Value) -> Vec<FieldError> {
    let mut out = Vec::new();
    check(schema(), job, "", &mut out);
    out
}

fn push(out: &mut Vec<FieldError>, pointer: &str, detail: impl Into<String>) {
    out.push(FieldError { pointer: pointer.to_string(), detail: detail.into() });
}

fn child(pointer: &str, key: &str) -> String {
    format!("{pointer}/{}", key.replace('~', "~0").replace('/', "~1"))
}

/// A value as a message quotes it: JSON, cut short.
fn quote(v: &Value) -> String {
    let s = v.to_string();
    if s.chars().count() <= 40 {
        s
    } else {
        format!("{}...", s.chars().take(37).collect::<String>())
    }
}

/// The JSON type names of `v` (an integral number is also an `integer`, as JSON Schema has it).
fn is_type(v: &Value, ty: &str) -> bool {
    match ty {
        "object" => v.is_object(),
        "array" => v.is_array(),
        "string" => v.is_string(),
        "boolean" => v.is_boolean(),
        "null" => v.is_null(),
        "number" => v.is_number(),
        "integer" => match v {
            Value::Number(n) => {
                n.is_u64() || n.is_i64() || n.as_f64().is_some_and(|f| f.fract() == 0.0)
            }
            _ => false,
        },
        _ => false,
    }
}

fn type_phrase(ty: &str) -> &'static str {
    match ty {
        "object" => "an object",
        "array" => "an array",
        "string" => "a string",
        "boolean" => "true or false",
        "null" => "null",
        "number" => "a number",
        "integer" => "an integer",
        _ => "of another type",
    }
}

fn types_of(s: &Value) -> Vec<&str> {
    match s.get("type") {
        Some(Value::String(t)) => vec![t.as_str()],
        Some(Value::Array(ts)) => ts.iter().filter_map(Value::as_str).collect(),
        _ => Vec::new(),
    }
}

/// Exact order of two JSON numbers (integers beyond 2^53 compared as integers).
fn cmp_num(a: &Number, b: &Number) -> Ordering {
    fn exact(n: &Number) -> Option<i128> {
        n.as_u64().map(i128::from).or_else(|| n.as_i64().map(i128::from))
    }
    match (exact(a), exact(b)) {
        (Some(x), Some(y)) => x.cmp(&y),
        (Some(x), None) => cmp_int_float(x, b.as_f64().unwrap_or(f64::NAN)),
        (None, Some(y)) => cmp_int_float(y, a.as_f64().unwrap_or(f64::NAN)).reverse(),
        (None, None) => {
            let (x, y) = (a.as_f64().unwrap_or(f64::NAN), b.as_f64().unwrap_or(f64::NAN));
            x.partial_cmp(&y).unwrap_or(Ordering::Equal)
        }
    }
}

/// `i` against the float `f` (finite: JSON has no other), exactly.
fn cmp_int_float(i: i128, f: f64) -> Ordering {
    // Every integer of a JSON number fits in (-2^64, 2^64); beyond that the float decides.
    if f >= 1.8446744073709552e19 {
        return Ordering::Less;
    }
    if f <= -1.8446744073709552e19 {
        return Ordering::Greater;
    }
    let floor = f.floor();
    match i.cmp(&(floor as i128)) {
        Ordering::Equal if f > floor => Ordering::Less,
        o => o,
    }
}

fn bound_text(n: &Number) -> String {
    n.to_string()
}

fn check(s: &Value, v: &Value, ptr: &str, out: &mut Vec<FieldError>) {
    let types = types_of(s);
    if !types.is_empty() && !types.iter().any(|t| is_type(v, t)) {
        let want: Vec<&str> = types.iter().map(|t| type_phrase(t)).collect();
        push(out, ptr, format!("must be {}, not {}", want.join(" or "), quote(v)));
        return;
    }
    if let Some(c) = s.get("const")
        && v != c
    {
        push(out, ptr, format!("must be {}, not {}", quote(c), quote(v)));
        return;
    }
    if let Some(Value::Array(allowed)) = s.get("enum")
        && !allowed.contains(v)
    {
        let list: Vec<String> = allowed.iter().map(quote).collect();
        push(out, ptr, format!("must be one of {}, not {}", list.join(", "), quote(v)));
        return;
    }
    if let Value::Number(n) = v {
        number(s, n, ptr, out);
    }
    if let (Value::Array(items), Some(schema)) = (v, s.get("items")) {
        array(s, items, schema, ptr, out);
    }
    if let Value::Object(m) = v {
        object(s, m, ptr, out);
    }
    if let Some(Value::Array(branches)) = s.get("oneOf") {
        one_of(branches, v, ptr, out);
    }
    if let Some(Value::Array(branches)) = s.get("anyOf") {
        any_of(branches, v, ptr, out);
    }
}

fn number(s: &Value, n: &Number, ptr: &str, out: &mut Vec<FieldError>) {
    let bound = |k: &str| s.get(k).and_then(Value::as_number);
    if let Some(m) = bound("exclusiveMinimum")
        && cmp_num(n, m) != Ordering::Greater
    {
        let what = if m.as_f64() == Some(0.0) {
            "must be positive".to_string()
        } else {
            format!("must be greater than {}", bound_text(m))
        };
        push(out, ptr, format!("{what} (got {n})"));
    } else if let Some(m) = bound("minimum")
        && cmp_num(n, m) == Ordering::Less
    {
        let what = if m.as_f64() == Some(0.0) {
            "must not be negative".to_string()
        } else {
            format!("must be at least {}", bound_text(m))
        };
        push(out, ptr, format!("{what} (got {n})"));
    }
    if let Some(m) = bound("exclusiveMaximum")
        && cmp_num(n, m) != Ordering::Less
    {
        push(out, ptr, format!("must be less than {} (got {n})", bound_text(m)));
    } else if let Some(m) = bound("maximum")
        && cmp_num(n, m) == Ordering::Greater
    {
        push(out, ptr, format!("must be at most {} (got {n})", bound_text(m)));
    }
}

fn array(s: &Value, items: &[Value], schema: &Value, ptr: &str, out: &mut Vec<FieldError>) {
    let count = |k: &str| s.get(k).and_then(Value::as_u64);
    if let Some(min) = count("minItems")
        && (items.len() as u64) < min
    {
        let noun = if min == 1 { "element" } else { "elements" };
        push(out, ptr, format!("must have at least {min} {noun} (has {})", items.len()));
    }
    if let Some(max) = count("maxItems")
        && items.len() as u64 > max
    {
        // Each element of an over-long array is not checked: its length is the problem.
        push(out, ptr, format!("must have at most {max} elements (has {})", items.len()));
        return;
    }
    for (k, item) in items.iter().enumerate() {
        check(schema, item, &format!("{ptr}/{k}"), out);
    }
}

fn object(s: &Value, m: &Map<String, Value>, ptr: &str, out: &mut Vec<FieldError>) {
    let props = s.get("properties").and_then(Value::as_object);
    if let Some(Value::Array(req)) = s.get("required") {
        for name in req.iter().filter_map(Value::as_str) {
            if !m.contains_key(name) {
                push(out, &child(ptr, name), "is required");
            }
        }
    }
    for (k, x) in m {
        match props.and_then(|p| p.get(k)) {
            Some(sub) => check(sub, x, &child(ptr, k), out),
            None if s.get("additionalProperties") == Some(&Value::Bool(false)) => {
                let known: Vec<&str> =
                    props.map(|p| p.keys().map(String::as_str).collect()).unwrap_or_default();
                push(
                    out,
                    &child(ptr, k),
                    format!("is not a field here (the fields are {})", known.join(", ")),
                );
            }
            None => {}
        }
    }
}

/// The constant `kind` of a tagged branch.
fn tag(branch: &Value) -> Option<&str> {
    branch.pointer("/properties/kind/const").and_then(Value::as_str)
}

fn one_of(branches: &[Value], v: &Value, ptr: &str, out: &mut Vec<FieldError>) {
    if !branches.is_empty() && branches.iter().all(|b| tag(b).is_some()) {
        // Tagged by `kind`: the instance's kind picks the branch.
        let kinds: Vec<&str> = branches.iter().filter_map(tag).collect();
        let Some(obj) = v.as_object() else {
            push(out, ptr, format!("must be an object, not {}", quote(v)));
            return;
        };
        let here = child(ptr, "kind");
        match obj.get("kind") {
            None => push(out, &here, format!("is required: one of {}", kinds.join(", "))),
            Some(k) => match branches.iter().find(|b| tag(b) == k.as_str()) {
                Some(b) => check(b, v, ptr, out),
                None => push(
                    out,
                    &here,
                    format!("must be one of {}, not {}", kinds.join(", "), quote(k)),
                ),
            },
        }
        return;
    }
    // Otherwise the branches are told apart by type (adhesion: a flag, null or an object).
    let fits: Vec<&Value> =
        branches.iter().filter(|b| types_of(b).iter().any(|t| is_type(v, t))).collect();
    match fits.as_slice() {
        [b] => check(b, v, ptr, out),
        [] => {
            let want: Vec<&str> = branches.iter().flat_map(types_of).map(type_phrase).collect();
            push(out, ptr, format!("must be {}, not {}", want.join(" or "), quote(v)));
        }
        _ => {
            let passing = fits
                .iter()
                .filter(|b| {
                    let mut e = Vec::new();
                    check(b, v, ptr, &mut e);
                    e.is_empty()
                })
                .count();
            if passing != 1 {
                push(out, ptr, format!("must match exactly one of its forms, matches {passing}"));
            }
        }
    }
}

/// `anyOf` of alternatives that each require a field (the job's one `anyOf`: its stopping
/// rule): when none holds, one problem at the first alternative's field, naming them all.
fn any_of(branches: &[Value], v: &Value, ptr: &str, out: &mut Vec<FieldError>) {
    let holds = branches.iter().any(|b| {
        let mut e = Vec::new();
        check(b, v, ptr, &mut e);
        e.is_empty()
    });
    if holds {
        return;
    }
    let paths: Vec<Vec<&str>> = branches.iter().filter_map(required_path).collect();
    let names: Vec<String> = paths.iter().map(|p| p.join(".")).collect();
    let first = paths.first().map_or_else(
        || ptr.to_string(),
        |p| p.iter().fold(ptr.to_string(), |acc, k| child(&acc, k)),
    );
    let names = match names.as_slice() {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    };
    push(out, &first, format!("give {names}: the job needs a rule to stop"));
}

/// The path (`["box", "z_um"]`) of the field a branch that only requires one asks for.
fn required_path(b: &Value) -> Option<Vec<&str>> {
    if let Some(name) = b.get("required").and_then(|r| r.get(0)).and_then(Value::as_str) {
        return Some(vec![name]);
    }
    let (k, sub) = b.get("properties")?.as_object()?.iter().next()?;
    let mut inner = required_path(sub)?;
    inner.insert(0, k.as_str());
    Some(inner)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn job() -> Value {
        json!({"psd": {"kind": "monodisperse", "diameter_um": 10}, "box": {"x_um": 100, "y_um": 100}, "particles": 10})
    }

    fn problems(v: &Value) -> Vec<String> {
        check_shape(v).iter().map(ToString::to_string).collect()
    }

    #[test]
    fn the_schema_uses_only_keywords_the_checker_knows() {
        fn walk(s: &Value, at: &str) {
            let Some(m) = s.as_object() else { return };
            for (k, x) in m {
                assert!(KEYWORDS.contains(&k.as_str()), "{at}: keyword {k} is not checked");
                match k.as_str() {
                    "properties" => {
                        for (name, sub) in x.as_object().unwrap() {
                            walk(sub, &format!("{at}/{name}"));
                        }
                    }
                    "items" => walk(x, &format!("{at}/items")),
                    "oneOf" | "anyOf" => {
                        for (i, sub) in x.as_array().unwrap().iter().enumerate() {
                            walk(sub, &format!("{at}/{k}/{i}"));
                        }
                    }
                    _ => {}
                }
            }
        }
        walk(schema(), "");
    }

    #[test]
    fn a_sound_job_has_no_problem() {
        assert_eq!(problems(&job()), Vec::<String>::new());
    }

    #[test]
    fn each_problem_is_a_sentence_at_its_field() {
        let mut v = job();
        v["psd"]["diameter_um"] = json!("x");
        v["box"].as_object_mut().unwrap().remove("y_um");
        v["box"]["w_um"] = json!(1);
        v["particles"] = json!(2.5);
        v["boundary"] = json!("open");
        v["adhesion"] = json!("yes");
        let p = problems(&v);
        for want in [
            r#"/psd/diameter_um: must be a number, not "x""#,
            "/box/y_um: is required",
            "/box/w_um: is not a field here (the fields are x_um, y_um, z_um)",
            "/particles: must be an integer, not 2.5",
            r#"/boundary: must be one of "periodic", "walls", not "open""#,
            r#"/adhesion: must be true or false or null or an object, not "yes""#,
        ] {
            assert!(p.iter().any(|l| l == want), "{want} missing from {p:#?}");
        }
        assert_eq!(p.len(), 6, "{p:#?}");
    }

    #[test]
    fn psd_kinds_are_dispatched_by_kind() {
        let mut v = job();
        v["psd"] = json!({"kind": "uniform", "min_um": 1});
        assert_eq!(problems(&v), ["/psd/max_um: is required"]);
        v["psd"] = json!({"kind": "gamma"});
        assert_eq!(problems(&v).len(), 1);
        assert!(problems(&v)[0].starts_with("/psd/kind: must be one of monodisperse, uniform"));
        v["psd"] = json!({"diameter_um": 3});
        assert!(problems(&v)[0].starts_with("/psd/kind: is required"), "{:?}", problems(&v));
        v["psd"] =
            json!({"kind": "table", "bins": [{"min_um": 1, "max_um": 2, "fraction": 2, "x": 1}]});
        assert_eq!(
            problems(&v),
            [
                "/psd/bins/0/fraction: must be at most 1 (got 2)",
                "/psd/bins/0/x: is not a field here (the fields are fraction, max_um, min_um)"
            ]
        );
    }

    #[test]
    fn ranges_and_the_stopping_rule() {
        let mut v = job();
        v["particles"] = json!(0);
        v["box"]["x_um"] = json!(-5);
        v["seed"] = json!(-1);
        assert_eq!(
            problems(&v),
            [
                "/box/x_um: must be positive (got -5)",
                "/particles: must be at least 1 (got 0)",
                "/seed: must not be negative (got -1)"
            ]
        );
        let mut v = job();
        v.as_object_mut().unwrap().remove("particles");
        assert_eq!(problems(&v).len(), 1);
        assert!(
            problems(&v)[0].starts_with("/particles: give particles, box.z_um, drops or spread"),
            "{:?}",
            problems(&v)
        );
        // An integer-valued number is an integer (JSON Schema's rule); the largest u64 is
        // a seed, one more is not.
        let mut v = job();
        v["particles"] = json!(10.0);
        v["seed"] = json!(u64::MAX);
        assert_eq!(problems(&v), Vec::<String>::new());
        v["seed"] = json!(1.8446744073709552e19);
        assert_eq!(problems(&v).len(), 1, "{:?}", problems(&v));
    }
}
