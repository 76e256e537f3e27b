//! slung-eval: one `slung eval` line in, its answer out (protocol [`PROTOCOL`], docs/eval.md).
//! `slung eval` reads lines from a pipe and writes each [`answer`]; the Python package's
//! `slung.evaluate` calls the same function, so the two give the same answers.

mod case;
mod estimator;
#[cfg(feature = "team")]
mod team;

pub use case::Case;
use serde_json::{Map, Value};

/// The version of the line format; docs/eval.md says what changed between versions.
pub const PROTOCOL: u32 = 2;

/// The answer to one line given as bytes (its `\n` or `\r\n` dropped): as [`answer`], or an
/// error when the bytes are not UTF-8.
pub fn answer_bytes(bytes: &[u8], no_echo: bool) -> Map<String, Value> {
    let bytes = bytes.strip_suffix(b"\n").unwrap_or(bytes);
    let bytes = bytes.strip_suffix(b"\r").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(line) => answer(line, no_echo),
        Err(e) => error_only(&format!(
            "the line is not UTF-8 (invalid byte at {})",
            e.valid_up_to()
        )),
    }
}

/// The answer to one line: the input's fields with `outputs` (or `error`) added; with
/// `no_echo` only `id` and those.
pub fn answer(line: &str, no_echo: bool) -> Map<String, Value> {
    if line.trim().is_empty() {
        return error_only("empty line: one JSON object per line");
    }
    let mut obj = match serde_json::from_str::<Value>(&case::mark_non_finite(line)) {
        Ok(Value::Object(o)) => o,
        Ok(_) => return error_only("the line is not a JSON object"),
        Err(e) => return error_only(&format!("not valid JSON: {e}")),
    };
    let result = Case::parse(&obj).and_then(|c| c.outputs());
    if no_echo {
        obj.retain(|k, _| k == "id");
    } else {
        case::unmark_non_finite(&mut obj);
    }
    match result {
        Ok(outputs) => obj.insert("outputs".into(), Value::Object(outputs)),
        Err(e) => obj.insert("error".into(), Value::String(e)),
    };
    obj
}

/// [`answer`] as JSON text (one line, without its `\n`).
pub fn answer_json(line: &str, no_echo: bool) -> String {
    Value::Object(answer(line, no_echo)).to_string()
}

fn error_only(msg: &str) -> Map<String, Value> {
    let mut m = Map::new();
    m.insert("error".into(), Value::String(msg.to_string()));
    m
}
