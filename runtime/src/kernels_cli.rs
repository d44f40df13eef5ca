//! `pushrec kernels`: evaluates the kernels on states read as JSON Lines.

use crate::protocol::{numbered_lines, parse_kernel_state, LineError};
use pushrec_codegen::stance::StanceRows;
use pushrec_codegen::{KernelOutputs, Kernels};
use serde::Serialize;
use std::io::{BufRead, Write};

/// One output line, keys as the verification expects them.
#[derive(Serialize)]
struct KernelLine<'a> {
    #[serde(rename = "M")]
    mass_matrix: &'a [[f64; 18]; 18],
    #[serde(rename = "V")]
    coriolis: &'a [f64; 18],
    #[serde(rename = "G")]
    gravity: &'a [f64; 18],
    #[serde(rename = "J")]
    foot_jacobian: &'a [[f64; 18]; 12],
    #[serde(rename = "Jdot_qd")]
    foot_bias: &'a [f64; 12],
    feet: [f64; 12],
    /// The stance set of `S`, `c`, `L1`, `L2` (legs on the ground, cycle order).
    stance: String,
    #[serde(rename = "S")]
    stance_map: Vec<&'a [f64]>,
    #[serde(rename = "c")]
    stance_offset: &'a [f64; 18],
    #[serde(rename = "L1")]
    edge_gain: Vec<&'a [f64]>,
    #[serde(rename = "L2")]
    edge_offset: &'a [f64],
    /// The support edges of `L1` and `L2`, e.g. `"31"` (edge from foot 1 to foot 3).
    edges: Vec<String>,
}

/// Why `kernels` stopped.
#[derive(Debug, thiserror::Error)]
pub enum KernelsError {
    /// A bad input line.
    #[error(transparent)]
    Line(#[from] LineError),
    /// Reading stdin or writing stdout failed.
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
}

/// Reads states from `input` (with optional ground normals and stance set, see
/// [`parse_kernel_state`]) and writes one JSON line per state to `output`.
/// Stops at the first bad line. Blank lines are skipped.
pub fn run(
    kernels: &dyn Kernels,
    input: impl BufRead,
    mut output: impl Write,
) -> Result<usize, KernelsError> {
    let mut out = KernelOutputs::default();
    let mut rows = StanceRows::default();
    let mut count = 0;
    for item in numbered_lines(input) {
        let (number, line) = item?;
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let state = parse_kernel_state(&line, number)?;
        kernels.all(&state.q, &state.qd, &state.normals, &mut out);
        rows.update(&out, state.stance.unwrap_or_default());
        serde_json::to_writer(&mut output, &to_line(&out, &rows)).map_err(std::io::Error::other)?;
        output.write_all(b"\n")?;
        count += 1;
    }
    output.flush()?;
    Ok(count)
}

fn to_line<'a>(out: &'a KernelOutputs, rows: &'a StanceRows) -> KernelLine<'a> {
    let mut feet = [0.0; 12];
    for (l, p) in out.feet.iter().enumerate() {
        feet[3 * l..3 * l + 3].copy_from_slice(p);
    }
    KernelLine {
        mass_matrix: &out.mass_matrix,
        coriolis: &out.coriolis,
        gravity: &out.gravity,
        foot_jacobian: &out.foot_jacobian,
        foot_bias: &out.foot_bias,
        feet,
        stance: rows.set.to_string(),
        stance_map: rows.stance_map.iter().map(|r| &r[..rows.dim]).collect(),
        stance_offset: &rows.stance_offset,
        edge_gain: rows.edge_gain[..rows.edge_count].iter().map(|r| &r[..rows.dim]).collect(),
        edge_offset: &rows.edge_offset[..rows.edge_count],
        edges: rows.edges[..rows.edge_count].iter().map(|(i, j)| format!("{}{}", i + 1, j + 1)).collect(),
    }
}
