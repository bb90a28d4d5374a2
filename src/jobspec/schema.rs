//! A hand-written JSON Schema (draft 2020-12) of the wire job, which the HTTP service
//! publishes as the description of its process inputs. It states shapes and the simple
//! ranges; the cross-field rules (bounds ordered, fractions summing to 1, the box against
//! `d_max`, the sphere limit) are validation's and the schema only mentions them. The tests
//! keep it in step with `request.rs`: every kind, and every field of every object.

use serde_json::{Value, json};

fn positive(description: &str) -> Value {
    json!({"type": "number", "exclusiveMinimum": 0, "description": description})
}

/// `schema` with a `title`: the label a form shows (the web page's; its unit comes from the
/// name's suffix, `_um` or `_pct`).
fn titled(title: &str, mut schema: Value) -> Value {
    schema["title"] = json!(title);
    schema
}

fn basis() -> Value {
    json!({
        "title": "Basis of fractions",
        "enum": ["volume", "number"],
        "default": "volume",
        "description": "What fractions, percentiles and densities count; sampling is by number (q0 ~ q3 / d^3)."
    })
}

/// One `psd` kind: `kind` fixed to `name`, the given properties, and the required ones.
/// `title` is the kind as a form names it.
fn kind(
    name: &str,
    title: &str,
    description: &str,
    mut props: serde_json::Map<String, Value>,
    required: &[&str],
) -> Value {
    props.insert("kind".into(), json!({"const": name}));
    props.insert("basis".into(), basis());
    let mut req: Vec<&str> = vec!["kind"];
    req.extend_from_slice(required);
    json!({
        "title": title,
        "description": description,
        "type": "object",
        "properties": props,
        "required": req,
        "additionalProperties": false
    })
}

/// The properties of an object, each with `x-order`, its place in `pairs` (a JSON object's
/// keys have no order; a form shows the fields in this one; the annotation is oapi-codegen's).
fn props(pairs: &[(&str, Value)]) -> serde_json::Map<String, Value> {
    pairs
        .iter()
        .enumerate()
        .map(|(k, (name, v))| {
            let mut v = v.clone();
            v["x-order"] = json!(k);
            (name.to_string(), v)
        })
        .collect()
}

/// `rows` of an object with `columns`: a `table`'s bins, a `cumulative` curve's points.
/// `example` is what a form starts from.
fn rows(title: &str, columns: &[(&str, Value)], min_items: usize, example: Value) -> Value {
    let required: Vec<&str> = columns.iter().map(|(name, _)| *name).collect();
    json!({
        "title": title,
        "type": "array",
        "items": {
            "type": "object",
            "properties": props(columns),
            "required": required,
            "additionalProperties": false
        },
        "minItems": min_items,
        "maxItems": crate::psd::MAX_TABLE_ROWS,
        "examples": [example]
    })
}

fn psd_schema() -> Value {
    let bins = rows(
        "Size bins (one per row; fractions sum to 1)",
        &[
            ("min_um", titled("From", positive("Lower edge, micrometres."))),
            ("max_um", titled("To", positive("Upper edge, micrometres (> min_um)."))),
            (
                "fraction",
                json!({"title": "Fraction", "type": "number", "minimum": 0, "maximum": 1}),
            ),
        ],
        1,
        json!([{"min_um": 1, "max_um": 5, "fraction": 0.2}, {"min_um": 5, "max_um": 10, "fraction": 0.5},
               {"min_um": 10, "max_um": 16, "fraction": 0.3}]),
    );
    let points = rows(
        "Points of the passing curve (0 % to 100 %)",
        &[
            ("d_um", titled("Diameter", positive("Diameter, micrometres, strictly increasing."))),
            (
                "passing_pct",
                json!({"title": "Passing", "type": "number", "minimum": 0, "maximum": 100}),
            ),
        ],
        2,
        json!([{"d_um": 1, "passing_pct": 0}, {"d_um": 5, "passing_pct": 20}, {"d_um": 8, "passing_pct": 50},
               {"d_um": 12, "passing_pct": 85}, {"d_um": 16, "passing_pct": 100}]),
    );
    let lo = titled("Smallest diameter", positive("Lower truncation bound, micrometres."));
    let hi = titled("Largest diameter", positive("Upper truncation bound, micrometres."));
    let mut kinds = vec![
        kind(
            "monodisperse",
            "Monodisperse (one diameter)",
            "Every sphere of one diameter.",
            props(&[("diameter_um", titled("Diameter", positive("Diameter, micrometres.")))]),
            &["diameter_um"],
        ),
        kind(
            "uniform",
            "Uniform in d",
            "Density uniform in d between the bounds.",
            props(&[("min_um", lo.clone()), ("max_um", hi.clone())]),
            &["min_um", "max_um"],
        ),
        kind(
            "normal",
            "Normal, truncated",
            "Normal in d, truncated to [min_um, max_um].",
            props(&[
                ("mean_um", titled("Mean", positive("Mean, micrometres."))),
                (
                    "std_um",
                    titled("Standard deviation", positive("Standard deviation, micrometres.")),
                ),
                ("min_um", lo.clone()),
                ("max_um", hi.clone()),
            ]),
            &["mean_um", "std_um", "min_um", "max_um"],
        ),
        kind(
            "lognormal",
            "Lognormal",
            "Normal in ln d, truncated; bounds default to median exp(-+4 sigma).",
            props(&[
                ("median_um", titled("Median", positive("Median, micrometres."))),
                ("sigma", titled("σ of ln d", positive("Standard deviation of ln d."))),
                ("min_um", lo.clone()),
                ("max_um", hi.clone()),
            ]),
            &["median_um", "sigma"],
        ),
        kind(
            "percentiles",
            "Percentiles d10, d50, d90",
            "A truncated lognormal fitted to d10, d50, d90 (least squares in ln d).",
            props(&[
                ("d10_um", titled("d10", positive("10th percentile, micrometres."))),
                ("d50_um", titled("d50", positive("Median, micrometres."))),
                ("d90_um", titled("d90", positive("90th percentile, micrometres."))),
                ("min_um", lo),
                ("max_um", hi),
            ]),
            &["d10_um", "d50_um", "d90_um"],
        ),
        kind(
            "table",
            "Table of size bins",
            "Bins with density uniform in d inside each; fractions sum to 1 within 1e-6.",
            props(&[("bins", bins)]),
            &["bins"],
        ),
        kind(
            "cumulative",
            "Cumulative curve (certificate)",
            "Cumulative passing curve, linear in d between points, from 0 % to 100 %.",
            props(&[("points", points)]),
            &["points"],
        ),
    ];
    // A component is any kind but a mixture (the checker has no `$ref`, and a blend of
    // blends is one blend: its components listed in the outer one).
    let inner = json!({
        "title": "Size distribution",
        "description": "The component's size distribution: any kind but mixture.",
        "oneOf": kinds.clone()
    });
    let components = json!({
        "title": "Components (fractions sum to 1)",
        "type": "array",
        "items": {
            "type": "object",
            "properties": props(&[
                ("fraction", json!({"title": "Fraction", "type": "number", "minimum": 0, "maximum": 1,
                                    "description": "The component's share of the blend on the mixture's basis; 0 allowed."})),
                ("psd", inner),
            ]),
            "required": ["fraction", "psd"],
            "additionalProperties": false
        },
        "minItems": 1,
        "maxItems": crate::psd::MAX_MIXTURE_COMPONENTS,
        "examples": [[
            {"fraction": 0.7, "psd": {"kind": "lognormal", "median_um": 12, "sigma": 0.25}},
            {"fraction": 0.3, "psd": {"kind": "lognormal", "median_um": 3, "sigma": 0.25}}
        ]]
    });
    kinds.push(kind(
        "mixture",
        "Mixture of powders (blend)",
        "A blend: each component any other kind, its fraction on basis (volume: a blend's recipe, by mass or volume; number: by count); fractions in [0, 1] summing to 1 within 1e-6, 0 allowed. Drawn by number from the sum of the components' number densities.",
        props(&[("components", components)]),
        &["components"],
    ));
    json!({
        "description": "Particle size distribution, tagged by kind.",
        "oneOf": kinds
    })
}

/// `drops`: explicit drops instead of sampling (the command line's `--drops`).
fn drops_schema() -> Value {
    json!({
        "type": "array",
        "description": "Explicit drops in order, instead of sampling from psd: each diameter in (0, d_max of psd]; periodic: x in [0, box.x_um), y in [0, box.y_um); walls: the centre a radius from each wall. At most max_particles drops; particles, if given, must equal their number.",
        "minItems": 1,
        "items": {
            "type": "object",
            "properties": {
                "diameter_um": positive("Diameter, micrometres."),
                "x_um": {"type": "number", "minimum": 0, "description": "Drop point x, micrometres."},
                "y_um": {"type": "number", "minimum": 0, "description": "Drop point y, micrometres."}
            },
            "required": ["diameter_um", "x_um", "y_um"],
            "additionalProperties": false
        }
    })
}

/// Jobs that show the format, one per feature: every distribution kind, both boundaries,
/// adhesion as a flag and as parameters, a layer height, analysis parameters, explicit
/// drops. Each is small enough to run in a moment; the tests submit every one.
fn examples() -> Value {
    let b = json!({"x_um": 200, "y_um": 200});
    json!([
        {"psd": {"kind": "monodisperse", "diameter_um": 10}, "box": b, "particles": 2000, "seed": 1},
        {"psd": {"kind": "uniform", "min_um": 5, "max_um": 15, "basis": "number"}, "box": b, "particles": 1000,
         "boundary": "walls"},
        {"psd": {"kind": "normal", "mean_um": 10, "std_um": 2, "min_um": 5, "max_um": 15},
         "box": {"x_um": 150, "y_um": 150, "z_um": 30}, "adhesion": true},
        {"psd": {"kind": "lognormal", "median_um": 8, "sigma": 0.5, "min_um": 1, "max_um": 16, "basis": "volume"},
         "box": {"x_um": 250, "y_um": 250}, "particles": 3000, "boundary": "periodic",
         "adhesion": {"enabled": true, "hamaker_j": 1e-19, "gap_nm": 100, "density_kg_m3": 8000, "bond_threshold": 1},
         "seed": 42, "analysis": {"bin_um": 2, "segment_um": 40, "profile_y_um": 100}},
        {"psd": {"kind": "percentiles", "d10_um": 4, "d50_um": 8, "d90_um": 14, "min_um": 2, "max_um": 20}, "box": b, "particles": 1500},
        {"psd": {"kind": "table", "bins": [{"min_um": 4, "max_um": 8, "fraction": 0.4}, {"min_um": 8, "max_um": 12, "fraction": 0.6}]},
         "box": b, "particles": 1500},
        {"psd": {"kind": "cumulative", "points": [{"d_um": 3, "passing_pct": 0}, {"d_um": 8, "passing_pct": 50}, {"d_um": 16, "passing_pct": 100}]},
         "box": b, "particles": 1500},
        {"psd": {"kind": "mixture", "components": [
            {"fraction": 0.8, "psd": {"kind": "monodisperse", "diameter_um": 12}},
            {"fraction": 0.2, "psd": {"kind": "uniform", "min_um": 2, "max_um": 3}}]},
         "box": b, "particles": 1500},
        {"psd": {"kind": "monodisperse", "diameter_um": 10}, "box": {"x_um": 60, "y_um": 60}, "boundary": "walls",
         "drops": [{"diameter_um": 10, "x_um": 30, "y_um": 30}, {"diameter_um": 10, "x_um": 33, "y_um": 30},
                   {"diameter_um": 8, "x_um": 20, "y_um": 40}]}
    ])
}

/// The most layers one spread job may have.
pub const MAX_LAYERS: u64 = 10_000;

/// The JSON Schema of a job (`JobRequest`).
pub fn job_json_schema() -> Value {
    let adhesion_params = json!({
        "type": "object",
        "properties": {
            "enabled": {"type": "boolean", "default": true},
            "hamaker_j": {"type": "number", "exclusiveMinimum": 0, "default": super::DEFAULT_HAMAKER_J,
                          "description": "Hamaker constant, J."},
            "gap_nm": {"type": "number", "exclusiveMinimum": 0, "default": super::DEFAULT_GAP_NM,
                       "description": "Surface gap of the force law, nanometres."},
            "density_kg_m3": {"type": "number", "exclusiveMinimum": 0, "default": super::DEFAULT_DENSITY_KG_M3,
                              "description": "Particle density, kg/m^3."},
            "bond_threshold": {"type": "number", "minimum": 0, "default": super::DEFAULT_BOND_THRESHOLD,
                               "description": "A sphere sticks when the sum of its contacts' Bond numbers reaches this."}
        },
        "additionalProperties": false
    });
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "powderbed job",
        "examples": examples(),
        "description": "A poured powder layer: spheres drawn from psd dropped into box until particles or box.z_um is reached.",
        "type": "object",
        "properties": {
            "psd": psd_schema(),
            "box": {
                "type": "object",
                "description": "Domain, micrometres. Periodic: each side > 4 d_max; walls: > d_max.",
                "properties": {
                    "x_um": positive("Side along x, micrometres."),
                    "y_um": positive("Side along y, micrometres."),
                    "z_um": positive("Layer height to fill, micrometres.")
                },
                "required": ["x_um", "y_um"],
                "additionalProperties": false
            },
            "particles": {"type": "integer", "minimum": 1, "maximum": u64::MAX,
                          "description": "Spheres to drop (at most the deployment's max_particles; with drops, their number)."},
            "boundary": {"enum": ["periodic", "walls"], "default": "periodic"},
            "adhesion": {
                "description": "false or absent: none; true: the defaults; an object: the given parameters.",
                "oneOf": [{"type": "boolean"}, {"type": "null"}, adhesion_params]
            },
            "seed": {"type": "integer", "minimum": 0, "maximum": u64::MAX},
            "drops": drops_schema(),
            "spread": {
                "type": "object",
                "description": "Layers spread by a recoater (docs/model.md 7): each layer poured until the surface stands overfill_um above the blade everywhere, struck off at the blade, its unsupported spheres released; with melt, consolidated before the next. Refuses box.z_um and drops; particles, if given, caps the drops.",
                "properties": {
                    "layer_um": positive("t, the platform step per layer, micrometres."),
                    "layers": {"type": "integer", "minimum": 1, "maximum": MAX_LAYERS, "default": 1,
                               "description": "k, the number of layers."},
                    "first_gap_um": positive("The first layer's gap above the floor, micrometres (default layer_um)."),
                    "strike": {"enum": ["top", "centre"], "default": "top",
                               "description": "top: remove every sphere whose top is above the blade; centre: every sphere whose centre is."},
                    "melt": {"type": "boolean", "default": true,
                             "description": "Consolidate each layer into a flat solid before the next."},
                    "solid_fraction": {"type": "number", "exclusiveMinimum": 0, "maximum": 1, "default": 1,
                                       "description": "The consolidated layer's density relative to the solid."},
                    "overfill_um": {"type": "number", "minimum": 0,
                                    "description": "How far above the blade the pour reaches everywhere, micrometres (default d_max)."}
                },
                "required": ["layer_um"],
                "additionalProperties": false
            },
            "analysis": {
                "type": "object",
                "properties": {
                    "bin_um": positive("Profile bin width, micrometres (default d_max / 4)."),
                    "segment_um": positive("Segment cube edge, micrometres (default 4 d_max)."),
                    "profile_y_um": {"type": "number", "minimum": 0,
                                     "description": "y of the reported row of segments, in [0, box.y_um] (default box.y_um / 2)."}
                },
                "additionalProperties": false
            }
        },
        "required": ["psd", "box"],
        "anyOf": [{"required": ["particles"]}, {"properties": {"box": {"required": ["z_um"]}}}, {"required": ["drops"]}, {"required": ["spread"]}],
        "additionalProperties": false
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::jobspec::{JobRequest, JobSpec, Limits, PsdRequest};
    use std::collections::BTreeSet;

    /// One example of each kind, every optional field set.
    fn kind_examples() -> Vec<Value> {
        vec![
            json!({"kind": "monodisperse", "diameter_um": 10.0, "basis": "number"}),
            json!({"kind": "uniform", "min_um": 5.0, "max_um": 15.0, "basis": "volume"}),
            json!({"kind": "normal", "mean_um": 10.0, "std_um": 2.0, "min_um": 4.0, "max_um": 16.0, "basis": "number"}),
            json!({"kind": "lognormal", "median_um": 8.0, "sigma": 0.5, "min_um": 1.0, "max_um": 16.0, "basis": "volume"}),
            json!({"kind": "percentiles", "d10_um": 5.0, "d50_um": 9.0, "d90_um": 15.0, "min_um": 2.0, "max_um": 20.0, "basis": "volume"}),
            json!({"kind": "table", "bins": [{"min_um": 5.0, "max_um": 10.0, "fraction": 0.25},
                                             {"min_um": 10.0, "max_um": 20.0, "fraction": 0.75}], "basis": "volume"}),
            json!({"kind": "cumulative", "points": [{"d_um": 5.0, "passing_pct": 0.0}, {"d_um": 12.0, "passing_pct": 55.0},
                                                    {"d_um": 20.0, "passing_pct": 100.0}], "basis": "volume"}),
            json!({"kind": "mixture", "components": [
                {"fraction": 0.25, "psd": {"kind": "monodisperse", "diameter_um": 4.0}},
                {"fraction": 0.75, "psd": {"kind": "uniform", "min_um": 10.0, "max_um": 20.0, "basis": "number"}}],
                "basis": "volume"}),
        ]
    }

    fn keys(v: &Value) -> BTreeSet<String> {
        v.as_object().unwrap().keys().cloned().collect()
    }

    fn schema_keys(s: &Value) -> BTreeSet<String> {
        keys(&s["properties"])
    }

    #[test]
    fn example_job_and_every_kind_deserialize_and_validate() {
        let spec =
            JobSpec::from_json(crate::jobspec::tests::EXAMPLE.as_bytes(), &Limits::default());
        assert!(spec.is_ok(), "{spec:?}");
        for psd in kind_examples() {
            let job = json!({"psd": psd, "box": {"x_um": 200.0, "y_um": 200.0}, "particles": 100});
            let req: JobRequest = serde_json::from_value(job.clone()).unwrap();
            assert_eq!(serde_json::to_value(&req).unwrap(), job, "echo of {psd}");
            JobSpec::from_request(&req, &Limits::default()).unwrap();
        }
    }

    #[test]
    fn schema_lists_every_kind_with_the_fields_of_its_type() {
        let schema = job_json_schema();
        let kinds = schema["properties"]["psd"]["oneOf"].as_array().unwrap();
        let consts: Vec<&str> =
            kinds.iter().map(|k| k["properties"]["kind"]["const"].as_str().unwrap()).collect();
        assert_eq!(consts, PsdRequest::KINDS);
        let examples = kind_examples();
        assert_eq!(examples.len(), kinds.len());
        for (ex, k) in examples.iter().zip(kinds) {
            assert_eq!(keys(ex), schema_keys(k), "{}", ex["kind"]);
            assert_eq!(k["additionalProperties"], json!(false));
        }
        let bins = &kinds[5]["properties"]["bins"]["items"];
        assert_eq!(keys(&examples[5]["bins"][0]), schema_keys(bins));
        let points = &kinds[6]["properties"]["points"]["items"];
        assert_eq!(keys(&examples[6]["points"][0]), schema_keys(points));
        let component = &kinds[7]["properties"]["components"]["items"];
        assert_eq!(keys(&examples[7]["components"][0]), schema_keys(component));
        // A component is any kind but a mixture.
        let inner: Vec<&str> = component["properties"]["psd"]["oneOf"]
            .as_array()
            .unwrap()
            .iter()
            .map(|k| k["properties"]["kind"]["const"].as_str().unwrap())
            .collect();
        assert_eq!(inner, PsdRequest::KINDS[..7]);
    }

    /// What a form builds from (the web page's `psd.js`): a title and a distinct `x-order`
    /// on every field of every kind and of every row, and rows to start from that make a
    /// valid job.
    #[test]
    fn every_psd_field_has_a_title_and_an_order_and_the_rows_an_example() {
        let schema = job_json_schema();
        let titled_in_order = |object: &Value, what: &str| {
            let mut order: Vec<u64> = Vec::new();
            for (name, p) in object["properties"].as_object().unwrap() {
                if name == "kind" {
                    continue; // the selector's value, titled by its kind
                }
                assert!(p["title"].is_string(), "{what}.{name}: a title");
                if name != "basis" {
                    order.push(
                        p["x-order"].as_u64().unwrap_or_else(|| panic!("{what}.{name}: x-order")),
                    );
                }
            }
            order.sort();
            assert_eq!(order, (0..order.len() as u64).collect::<Vec<_>>(), "{what}");
        };
        for k in schema["properties"]["psd"]["oneOf"].as_array().unwrap() {
            let name = k["properties"]["kind"]["const"].as_str().unwrap();
            assert!(k["title"].is_string() && k["title"] != name, "{name}: a title for people");
            titled_in_order(k, name);
            for (field, p) in k["properties"].as_object().unwrap() {
                if p["type"] != "array" {
                    continue;
                }
                titled_in_order(&p["items"], field);
                let psd = json!({"kind": name, field: p["examples"][0]});
                let job = json!({"psd": psd, "box": {"x_um": 200, "y_um": 200}, "particles": 10});
                let spec = JobSpec::from_json(job.to_string().as_bytes(), &Limits::default());
                assert!(spec.is_ok(), "{name}: {spec:?}");
            }
        }
    }

    #[test]
    fn schema_objects_have_the_fields_of_their_types() {
        let schema = job_json_schema();
        let full: Value = serde_json::from_str(crate::jobspec::tests::EXAMPLE).unwrap();
        // The example sets every optional field of every object.
        let req: JobRequest = serde_json::from_value(full.clone()).unwrap();
        let mut echoed = serde_json::to_value(&req).unwrap();
        // Drops replace the distribution's draws, so the example has none.
        echoed["drops"] = json!([{"diameter_um": 1.0, "x_um": 0.0, "y_um": 0.0}]);
        // A spread job has no z_um and no drops, so the example has no spread either: the
        // object with every field, as a spread job's record writes it.
        let spread = crate::jobspec::SpreadRequest {
            layer_um: 30.0,
            layers: Some(2),
            first_gap_um: Some(40.0),
            strike: Some(crate::jobspec::Strike::Centre),
            melt: Some(false),
            solid_fraction: Some(0.9),
            overfill_um: Some(5.0),
        };
        echoed["spread"] = serde_json::to_value(spread).unwrap();
        assert_eq!(keys(&echoed), schema_keys(&schema));
        assert_eq!(keys(&echoed["spread"]), schema_keys(&schema["properties"]["spread"]));
        let drop = &schema["properties"]["drops"]["items"];
        assert_eq!(keys(&echoed["drops"][0]), schema_keys(drop));
        assert_eq!(keys(&echoed["box"]), schema_keys(&schema["properties"]["box"]));
        assert_eq!(keys(&echoed["analysis"]), schema_keys(&schema["properties"]["analysis"]));
        let adhesion = &schema["properties"]["adhesion"]["oneOf"][2];
        assert_eq!(keys(&echoed["adhesion"]), schema_keys(adhesion));
        let required: Vec<&str> =
            schema["required"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
        assert_eq!(required, ["psd", "box"]);
        assert_eq!(
            schema["properties"]["adhesion"]["oneOf"][2]["properties"]["gap_nm"]["default"],
            json!(crate::jobspec::DEFAULT_GAP_NM)
        );
    }
}
