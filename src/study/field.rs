//! A varied field: an RFC 6901 JSON pointer into the job (`/adhesion/gap_nm`,
//! `/psd/components/0/fraction`, `/spread/layer_um`), resolved against the study's base job.
//!
//! Rules, checked once when the study is read:
//! - the pointer's parent must be in the base job (an object, or an array holding the
//!   element); a field the parent omits is accepted when the job's schema allows a number
//!   there (its default then becomes explicit at every point): the 904L preset's
//!   `{"adhesion": {"density_kg_m3": 7950}}` can vary `/adhesion/gap_nm`;
//! - a field the base holds must be a number;
//! - `/seed` is not a field a study varies (its seeds are the study's `seeds`).
//!
//! The mixture's complement: varying the first fraction of a two-component mixture,
//! `PREFIX/components/0/fraction` where `PREFIX` is a `{"kind": "mixture"}` object with two
//! components, sets the second, `PREFIX/components/1/fraction`, to `1 - value`, so the
//! fractions still sum to 1.

use serde_json::Value;

/// A field of the job that a study sets at every point.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Field {
    /// The pointer, as the request gave it: also the field's column in the table.
    pub pointer: String,
    /// The second fraction of a two-component mixture, set to `1 - value` (module doc).
    pub complement: Option<String>,
}

/// The reference tokens of a pointer, unescaped (`~1` is `/`, `~0` is `~`); `None` when it
/// is not a pointer to a member (empty, or not starting with `/`).
fn tokens(pointer: &str) -> Option<Vec<String>> {
    let rest = pointer.strip_prefix('/')?;
    Some(rest.split('/').map(|t| t.replace("~1", "/").replace("~0", "~")).collect())
}

fn what(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

impl Field {
    /// Resolves `pointer` in the base job; the error is a sentence naming the pointer.
    /// Whether the schema allows a number at an absent field is checked by the caller, with
    /// the job's shape check on a probe value (`spec`).
    pub fn resolve(base: &Value, pointer: &str) -> Result<Field, String> {
        let Some(toks) = tokens(pointer) else {
            return Err(format!(
                "`{pointer}` is not a JSON pointer to a field (`/adhesion/gap_nm`)"
            ));
        };
        if toks.first().map(String::as_str) == Some("seed") {
            return Err(format!(
                "`{pointer}`: a study does not vary the seed; give `seeds` instead"
            ));
        }
        let (last, parents) = toks.split_last().unwrap_or((&toks[0], &[]));
        let mut at = base;
        let mut walked = String::new();
        for t in parents {
            walked.push('/');
            walked.push_str(&t.replace('~', "~0").replace('/', "~1"));
            at = match at {
                Value::Object(m) => m.get(t),
                Value::Array(a) => t.parse::<usize>().ok().and_then(|i| a.get(i)),
                _ => None,
            }
            .ok_or_else(|| format!("`{pointer}` is not in the base job: it has no `{walked}`"))?;
        }
        match at {
            Value::Object(m) => match m.get(last) {
                None | Some(Value::Number(_)) => {}
                Some(v) => {
                    return Err(format!(
                        "`{pointer}` is {} in the base job, not a number",
                        what(v)
                    ));
                }
            },
            Value::Array(a) => match last.parse::<usize>().ok().and_then(|i| a.get(i)) {
                Some(Value::Number(_)) => {}
                Some(v) => {
                    return Err(format!(
                        "`{pointer}` is {} in the base job, not a number",
                        what(v)
                    ));
                }
                None => return Err(format!("`{pointer}` is not in the base job")),
            },
            v => {
                return Err(format!(
                    "`{pointer}` is not in the base job: its parent is {}, not an object",
                    what(v)
                ));
            }
        }
        Ok(Field { pointer: pointer.to_string(), complement: complement(base, &toks) })
    }

    /// Writes `value` (and the complement) into `job`, which has the base job's shape.
    pub fn set(&self, job: &mut Value, value: f64) {
        set_number(job, &self.pointer, value);
        if let Some(c) = &self.complement {
            set_number(job, c, 1.0 - value);
        }
    }
}

/// `PREFIX/components/1/fraction` when `toks` is `PREFIX/components/0/fraction` in a
/// two-component mixture.
fn complement(base: &Value, toks: &[String]) -> Option<String> {
    let n = toks.len();
    if n < 3 || toks[n - 3] != "components" || toks[n - 2] != "0" || toks[n - 1] != "fraction" {
        return None;
    }
    let mut at = base;
    for t in &toks[..n - 3] {
        at = match at {
            Value::Object(m) => m.get(t)?,
            Value::Array(a) => a.get(t.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    let two = at.get("components").and_then(Value::as_array).is_some_and(|c| c.len() == 2);
    (at.get("kind").and_then(Value::as_str) == Some("mixture") && two).then(|| {
        let prefix: Vec<String> =
            toks[..n - 3].iter().map(|t| t.replace('~', "~0").replace('/', "~1")).collect();
        let mut p = String::new();
        for t in prefix {
            p.push('/');
            p.push_str(&t);
        }
        p + "/components/1/fraction"
    })
}

/// A number as JSON: integral values below 2^53 as integers (an integer field such as
/// `/particles` reads them as its schema asks), the rest as floats (exact: serde_json writes
/// the shortest round trip).
pub(crate) fn number(value: f64) -> Value {
    if value.fract() == 0.0 && value.abs() < 9_007_199_254_740_992.0 {
        Value::from(value as i64)
    } else {
        serde_json::Number::from_f64(value).map_or(Value::Null, Value::Number)
    }
}

/// Sets the member at `pointer` (whose parent exists: `Field::resolve` checked it).
fn set_number(job: &mut Value, pointer: &str, value: f64) {
    let Some(toks) = tokens(pointer) else { return };
    let Some((last, parents)) = toks.split_last() else { return };
    let mut at = job;
    for t in parents {
        at = match at {
            Value::Object(m) => match m.get_mut(t) {
                Some(v) => v,
                None => return,
            },
            Value::Array(a) => match t.parse::<usize>().ok().and_then(|i| a.get_mut(i)) {
                Some(v) => v,
                None => return,
            },
            _ => return,
        };
    }
    match at {
        Value::Object(m) => {
            m.insert(last.clone(), number(value));
        }
        Value::Array(a) => {
            if let Some(v) = last.parse::<usize>().ok().and_then(|i| a.get_mut(i)) {
                *v = number(value);
            }
        }
        _ => {}
    }
}
