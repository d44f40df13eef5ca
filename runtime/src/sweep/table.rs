//! `results.csv` (one row per bisection) and `sweep.json` (what was run), and
//! reading them back for `sweep-merge`.

use super::bisect::{Bound, Failure};
use super::SweepError;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// Header of `results.csv`.
pub const HEADER: &str = "job,direction_deg,duration_s,terrain,variant,max_force_N,impulse_Ns,fail_force_N,\
                          runs,failed_first,bound";

/// One row of `results.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Job index in the spec's order.
    pub job: usize,
    /// Push direction, degrees.
    pub direction_deg: f64,
    /// Push duration, s.
    pub duration_s: f64,
    /// Terrain name.
    pub terrain: String,
    /// Variant name.
    pub variant: String,
    /// Largest force survived, N.
    pub max_force: f64,
    /// `max_force × duration`, N·s.
    pub impulse: f64,
    /// Smallest force that failed, N (None: none did).
    pub fail_force: Option<f64>,
    /// Simulations used.
    pub runs: u32,
    /// What failed first at `fail_force`.
    pub failed_first: Option<Failure>,
    /// How the bisection ended.
    pub bound: Bound,
}

/// What a sweep folder holds, written as `sweep.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    /// The spec, as parsed (merge checks that all shards ran the same).
    pub spec: serde_json::Value,
    /// Survival criterion, in words.
    pub criterion: String,
    /// Jobs of the whole spec.
    pub jobs_total: usize,
    /// The shard this folder holds, `i/n`.
    pub shard: String,
    /// Fingerprint of the spec, scenarios and robot that were run (see
    /// [`super::journal::fingerprint`]); merge refuses shards that differ.
    #[serde(default)]
    pub fingerprint: String,
}

impl Row {
    /// The CSV line (no newline); numbers with fixed decimals, so it is byte-stable.
    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "{},{:.3},{:.4},{},{},{:.3},{:.4},{},{},{},{}",
            self.job,
            self.direction_deg,
            self.duration_s,
            self.terrain,
            self.variant,
            self.max_force,
            self.impulse,
            self.fail_force.map(|f| format!("{f:.3}")).unwrap_or_default(),
            self.runs,
            self.failed_first.map_or("none", Failure::name),
            self.bound.name()
        );
        s
    }

    /// Parses a CSV line; `line` is its 1-based number for errors.
    pub fn parse(text: &str, line: usize) -> Result<Row, String> {
        let cells: Vec<&str> = text.split(',').collect();
        if cells.len() != 11 {
            return Err(format!("line {line}: expected 11 cells, found {}", cells.len()));
        }
        let num = |i: usize, name: &str| -> Result<f64, String> {
            cells[i]
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("line {line}: {name} = {:?} is not a finite number", cells[i]))
        };
        let int = |i: usize, name: &str| -> Result<usize, String> {
            cells[i]
                .parse::<usize>()
                .map_err(|_| format!("line {line}: {name} = {:?} is not a count", cells[i]))
        };
        let failed_first = match cells[9] {
            "none" => None,
            name => Some(
                Failure::from_name(name)
                    .ok_or_else(|| format!("line {line}: unknown failed_first {name:?}"))?,
            ),
        };
        let bound = Bound::from_name(cells[10])
            .ok_or_else(|| format!("line {line}: unknown bound {:?}", cells[10]))?;
        Ok(Row {
            job: int(0, "job")?,
            direction_deg: num(1, "direction_deg")?,
            duration_s: num(2, "duration_s")?,
            terrain: cells[3].to_string(),
            variant: cells[4].to_string(),
            max_force: num(5, "max_force_N")?,
            impulse: num(6, "impulse_Ns")?,
            fail_force: if cells[7].is_empty() { None } else { Some(num(7, "fail_force_N")?) },
            runs: u32::try_from(int(8, "runs")?).map_err(|_| format!("line {line}: runs too large"))?,
            failed_first,
            bound,
        })
    }
}

/// Writes `results.csv` (atomically: a temporary file, then a rename).
pub fn write_csv(rows: &[Row], path: &Path) -> Result<(), SweepError> {
    let mut text = String::from(HEADER);
    text.push('\n');
    for r in rows {
        text.push_str(&r.to_csv());
        text.push('\n');
    }
    super::journal::write_atomic(path, text.as_bytes())
}

/// Reads a `results.csv` written by [`write_csv`].
pub fn read_csv(path: &Path) -> Result<Vec<Row>, SweepError> {
    let text = std::fs::read_to_string(path).map_err(|e| SweepError::io(path, e))?;
    parse_csv(&text).map_err(|message| SweepError::Data { file: path.to_path_buf(), message })
}

/// Parses `results.csv` text.
pub fn parse_csv(text: &str) -> Result<Vec<Row>, String> {
    let mut lines = text.lines();
    match lines.next() {
        Some(h) if h == HEADER => {}
        _ => return Err(format!("line 1: expected the header {HEADER:?}")),
    }
    lines.enumerate().filter(|(_, l)| !l.trim().is_empty()).map(|(i, l)| Row::parse(l, i + 2)).collect()
}

/// Writes `sweep.json` (atomically).
pub fn write_meta(meta: &Meta, path: &Path) -> Result<(), SweepError> {
    let text = serde_json::to_string_pretty(meta)
        .map_err(|e| SweepError::Data { file: path.to_path_buf(), message: e.to_string() })?;
    super::journal::write_atomic(path, (text + "\n").as_bytes())
}

/// Reads `sweep.json`.
pub fn read_meta(path: &Path) -> Result<Meta, SweepError> {
    let text = std::fs::read_to_string(path).map_err(|e| SweepError::io(path, e))?;
    serde_json::from_str(&text)
        .map_err(|e| SweepError::Data { file: path.to_path_buf(), message: e.to_string() })
}
