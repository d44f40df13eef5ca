//! Line protocols on stdin/stdout: one JSON object per line.
//!
//! Parsing never panics: every problem is an [`LineError`] naming the line
//! number and what is wrong.

use pushrec_codegen::stance::StanceSet;
use serde_json::{Map, Value};

/// A bad input line: its 1-based number and the problem.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {problem}")]
pub struct LineError {
    /// 1-based line number.
    pub line: usize,
    /// What is wrong.
    pub problem: String,
}

/// Parses a JSON object line; `line` is its 1-based number for errors.
pub fn parse_object(text: &str, line: usize) -> Result<Map<String, Value>, LineError> {
    let err = |problem: String| LineError { line, problem };
    match serde_json::from_str::<Value>(text) {
        Ok(Value::Object(map)) => Ok(map),
        Ok(other) => Err(err(format!("expected a JSON object, found {}", kind(&other)))),
        Err(e) => Err(err(format!("malformed JSON: {e}"))),
    }
}

/// Reads key `key` of `object` as exactly `N` finite numbers.
pub fn finite_array<const N: usize>(
    object: &Map<String, Value>,
    key: &str,
    line: usize,
) -> Result<[f64; N], LineError> {
    let err = |problem: String| LineError { line, problem };
    let values = match object.get(key) {
        None => return Err(err(format!("missing key \"{key}\""))),
        Some(Value::Array(values)) => values,
        Some(other) => {
            return Err(err(format!("\"{key}\" must be an array of {N} numbers, found {}", kind(other))))
        }
    };
    if values.len() != N {
        return Err(err(format!("\"{key}\" must have {N} numbers, found {}", values.len())));
    }
    let mut out = [0.0; N];
    for (i, v) in values.iter().enumerate() {
        out[i] = match v.as_f64() {
            Some(x) if x.is_finite() => x,
            Some(_) => return Err(err(format!("\"{key}\"[{i}] is not finite"))),
            None => return Err(err(format!("\"{key}\"[{i}] is not a number but {}", kind(v)))),
        };
    }
    Ok(out)
}

/// Reads an optional finite number.
pub fn optional_number(
    object: &Map<String, Value>,
    key: &str,
    line: usize,
) -> Result<Option<f64>, LineError> {
    match object.get(key) {
        None => Ok(None),
        Some(v) => match v.as_f64() {
            Some(x) if x.is_finite() => Ok(Some(x)),
            _ => Err(LineError {
                line,
                problem: format!("\"{key}\" must be a finite number, found {}", kind(v)),
            }),
        },
    }
}

/// Rejects keys other than `allowed`.
pub fn only_keys(object: &Map<String, Value>, allowed: &[&str], line: usize) -> Result<(), LineError> {
    match object.keys().find(|k| !allowed.contains(&k.as_str())) {
        Some(k) => {
            Err(LineError { line, problem: format!("unknown key \"{k}\" (allowed: {})", allowed.join(", ")) })
        }
        None => Ok(()),
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// A state line `{"q": [18], "qd": [18]}` of `pushrec kernels`.
pub fn parse_state(text: &str, line: usize) -> Result<([f64; 18], [f64; 18]), LineError> {
    let object = parse_object(text, line)?;
    only_keys(&object, &["q", "qd"], line)?;
    Ok((finite_array(&object, "q", line)?, finite_array(&object, "qd", line)?))
}

/// A line of `pushrec kernels`.
#[derive(Clone, Debug, PartialEq)]
pub struct KernelState {
    /// `q` (18).
    pub q: [f64; 18],
    /// `q̇` (18).
    pub qd: [f64; 18],
    /// The unit ground normal under each foot (world z for every foot when absent).
    pub normals: pushrec_codegen::Normals,
    /// The stance set whose `S`, `c`, `L¹`, `L²` to give (the four-foot ones when absent).
    pub stance: Option<StanceSet>,
}

/// A line of `pushrec kernels`: `{"q": [18], "qd": [18]}` with an optional
/// `"normals": [12]`, the unit ground normal under each foot (world, leg order,
/// three numbers per foot) and an optional `"stance": [4 booleans]`.
pub fn parse_kernel_state(text: &str, line: usize) -> Result<KernelState, LineError> {
    let object = parse_object(text, line)?;
    only_keys(&object, &["q", "qd", "normals", "stance"], line)?;
    let normals = match object.contains_key("normals") {
        false => pushrec_codegen::FLAT_GROUND,
        true => {
            let flat: [f64; 12] = finite_array(&object, "normals", line)?;
            std::array::from_fn(|l| [flat[3 * l], flat[3 * l + 1], flat[3 * l + 2]])
        }
    };
    Ok(KernelState {
        q: finite_array(&object, "q", line)?,
        qd: finite_array(&object, "qd", line)?,
        normals,
        stance: optional_stance(&object, line)?,
    })
}

/// Reads the optional key `"stance"`: four booleans in leg order (`true` = foot
/// on the ground), at least two of them `true`.
pub fn optional_stance(object: &Map<String, Value>, line: usize) -> Result<Option<StanceSet>, LineError> {
    let err = |problem: String| LineError { line, problem };
    let values = match object.get("stance") {
        None => return Ok(None),
        Some(Value::Array(values)) if values.len() == 4 => values,
        Some(other) => {
            return Err(err(format!(
                "\"stance\" must be an array of 4 booleans (leg order LF, LH, RH, RF), found {}",
                match other {
                    Value::Array(v) => format!("{} entries", v.len()),
                    v => kind(v).to_string(),
                }
            )))
        }
    };
    let mut feet = [false; 4];
    for (leg, v) in values.iter().enumerate() {
        feet[leg] =
            v.as_bool().ok_or_else(|| err(format!("\"stance\"[{leg}] is not a boolean but {}", kind(v))))?;
    }
    StanceSet::new(feet).map(Some).map_err(|e| err(format!("\"stance\": {e}")))
}

/// One input line: its 1-based number and its text, or why it is not text.
pub type NumberedLine = (usize, Result<String, LineError>);

/// The lines of `input` (without the line break), numbered from 1. A line
/// that is not UTF-8 is an error naming it, not the end of the input.
pub fn numbered_lines<R: std::io::BufRead>(
    mut input: R,
) -> impl Iterator<Item = std::io::Result<NumberedLine>> {
    let mut number = 0;
    std::iter::from_fn(move || {
        let mut bytes = Vec::new();
        match input.read_until(b'\n', &mut bytes) {
            Ok(0) => None,
            Err(e) => Some(Err(e)),
            Ok(_) => {
                number += 1;
                while matches!(bytes.last(), Some(b'\n' | b'\r')) {
                    bytes.pop();
                }
                let text = String::from_utf8(bytes)
                    .map_err(|_| LineError { line: number, problem: "the line is not valid UTF-8".into() });
                Some(Ok((number, text)))
            }
        }
    })
}
