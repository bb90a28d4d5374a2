//! Why a job could not be read: not JSON (the HTTP service answers 400), or JSON that is
//! not a valid job, its shape or its values (422).

use super::validate::ValidationErrors;

/// A job that could not be turned into a `JobSpec`. Displays every problem one per line as
/// `/pointer: sentence` (a problem with the document as a whole shows the sentence alone).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SpecError {
    /// Not JSON (a syntax error, a truncated document, a number out of range, trailing
    /// characters). `pointer` locates the value the parser stopped in when it can be told
    /// (`""` otherwise); `message` is serde_json's, with line and column.
    #[error("{}", line(pointer, message))]
    Malformed {
        /// The JSON pointer of the value the parser stopped in (`""` when unknown).
        pointer: String,
        /// serde_json's message, with line and column.
        message: String,
    },
    /// JSON, but not a valid job: every problem of its shape (an unknown or missing field, a
    /// wrong type, a value out of the schema's range) and of its values, at once.
    #[error("{0}")]
    Invalid(ValidationErrors),
}

fn line(pointer: &str, message: &str) -> String {
    if pointer.is_empty() { message.to_string() } else { format!("{pointer}: {message}") }
}

impl SpecError {
    /// Builds the malformed case from serde's error and the path it stopped at.
    pub(crate) fn malformed(err: serde_path_to_error::Error<serde_json::Error>) -> SpecError {
        let (pointer, message) = located(&err);
        SpecError::Malformed { pointer, message }
    }
}

/// The pointer and message of a serde error. serde reports an unknown or a missing field at
/// its parent object; the pointer names the field itself.
pub(crate) fn located(err: &serde_path_to_error::Error<serde_json::Error>) -> (String, String) {
    let mut pointer = to_pointer(err.path());
    let message = err.inner().to_string();
    if let Some(rest) =
        message.strip_prefix("unknown field `").or_else(|| message.strip_prefix("missing field `"))
        && let Some(end) = rest.find('`')
    {
        let field = &rest[..end];
        if !pointer.ends_with(&format!("/{}", escape(field))) {
            pointer.push('/');
            pointer.push_str(&escape(field));
        }
    }
    (pointer, message)
}

fn escape(key: &str) -> String {
    key.replace('~', "~0").replace('/', "~1")
}

/// RFC 6901 pointer of a serde path (`psd.bins[2].fraction` -> `/psd/bins/2/fraction`).
fn to_pointer(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for seg in path.iter() {
        match seg {
            Segment::Seq { index } => {
                out.push('/');
                out.push_str(&index.to_string());
            }
            Segment::Map { key } => {
                out.push('/');
                out.push_str(&escape(key));
            }
            Segment::Enum { .. } | Segment::Unknown => {}
        }
    }
    out
}
