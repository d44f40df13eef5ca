//! `journal.csv`: the append-only record of finished bisections that makes a
//! sweep resumable (`pushrec sweep … --resume`).
//!
//! The first line names what the journal belongs to: the fingerprint of the
//! spec and the built robot ([`fingerprint`]), the shard and the job count.
//! Every further line is one finished bisection, written with one `write`
//! call as soon as it finishes: the `results.csv` row followed by a checksum
//! of that row. A `kill -9` can only lose the bisections in flight (and,
//! at worst, leave a torn last line, which reading drops); nothing is
//! fsynced, so a power cut may lose more, never corrupt what is kept.

use super::table::Row;
use super::{Shard, SweepError};
use std::fs::{File, OpenOptions};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// File name of the journal inside a sweep's output folder.
pub const FILE: &str = "journal.csv";

const MAGIC: &str = "# pushrec sweep journal v1";

/// FNV-1a, 64 bit: a stable hash (unlike `std`'s, it is the same on every
/// build), used to tell specs apart and to validate journal lines.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

/// Fingerprint of everything that decides a sweep's results: the parsed spec,
/// its resolved base scenario, terrains and variants, the robot texts and
/// generated kernels of this binary, and the pushrec version. Two runs with
/// the same fingerprint compute the same rows. The parts are hashed through
/// their `Debug` text, which is the same in every process as long as none
/// holds a hash map (none does; `sweep_resume` would catch one).
pub fn fingerprint(parts: &[&dyn std::fmt::Debug]) -> String {
    use pushrec_generated::kernels as k;
    let mut text = format!("pushrec {}\n", env!("CARGO_PKG_VERSION"));
    for part in parts {
        text += &format!("{part:?}\n");
    }
    for robot in [k::ROBOT_TOML, k::URDF, pushrec_generated::SOURCE] {
        text += &format!("{:016x}\n", fnv1a(robot.as_bytes()));
    }
    format!("{:016x}", fnv1a(text.as_bytes()))
}

/// What a journal belongs to (its first line).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Header {
    /// [`fingerprint`] of the spec and robot.
    pub fingerprint: String,
    /// The shard run.
    pub shard: Shard,
    /// Jobs of the whole spec.
    pub jobs_total: usize,
}

impl Header {
    fn line(&self) -> String {
        format!("{MAGIC} fingerprint={} shard={} jobs={}\n", self.fingerprint, self.shard, self.jobs_total)
    }
}

/// The bisections an earlier run finished, read back from its journal.
#[derive(Debug, Default)]
pub struct Resumed {
    /// Finished rows, by job.
    pub rows: Vec<Row>,
    /// Lines dropped as torn or damaged (their jobs are run again).
    pub dropped: usize,
}

/// An open journal that finished bisections are appended to, from any thread.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: Mutex<File>,
}

/// The journal line of a row: the CSV row and its checksum.
fn record(row: &Row) -> String {
    let csv = row.to_csv();
    format!("{csv},{:016x}\n", fnv1a(csv.as_bytes()))
}

/// The row of a journal line (with its newline), if the line is whole and its checksum matches.
fn parse_record(line: &str, number: usize) -> Option<Row> {
    let (csv, sum) = line.strip_suffix('\n')?.rsplit_once(',')?;
    if u64::from_str_radix(sum, 16).ok()? != fnv1a(csv.as_bytes()) {
        return None;
    }
    Row::parse(csv, number).ok()
}

/// Reads the journal at `path` for a run described by `header`: its finished
/// rows, or an error if it belongs to another spec, robot or shard. A missing
/// journal resumes nothing.
pub fn read(path: &Path, header: &Header) -> Result<Resumed, SweepError> {
    let text = match std::fs::read_to_string(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Resumed::default()),
        other => other.map_err(|e| SweepError::io(path, e))?,
    };
    let data_err = |message: String| SweepError::Data { file: path.to_path_buf(), message };
    let mut lines = text.split_inclusive('\n');
    let first = lines.next().unwrap_or("");
    if first != header.line() {
        return Err(data_err(format!(
            "belongs to another run ({:?}); this one is {:?}: use another --out, or drop --resume to start over",
            first.trim_end(),
            header.line().trim_end()
        )));
    }
    let mut resumed = Resumed::default();
    for (i, line) in lines.enumerate() {
        match parse_record(line, i + 2) {
            Some(row) if row.job >= header.jobs_total || !header.shard.holds(row.job) => {
                return Err(data_err(format!(
                    "line {}: job {} is not in shard {}",
                    i + 2,
                    row.job,
                    header.shard
                )))
            }
            Some(row) => resumed.rows.push(row),
            None => resumed.dropped += 1,
        }
    }
    resumed.rows.sort_by_key(|r| r.job);
    resumed.rows.dedup_by(|a, b| a == b);
    if let Some(w) = resumed.rows.windows(2).find(|w| w[0].job == w[1].job) {
        return Err(data_err(format!("job {} appears twice with different results", w[0].job)));
    }
    Ok(resumed)
}

impl Journal {
    /// Starts the journal at `path` afresh with `header` and the rows `kept`
    /// (written to a temporary file, then renamed over the old journal).
    pub fn create(path: &Path, header: &Header, kept: &[Row]) -> Result<Journal, SweepError> {
        let mut text = header.line();
        kept.iter().for_each(|r| text += &record(r));
        write_atomic(path, text.as_bytes())?;
        let file = OpenOptions::new().append(true).open(path).map_err(|e| SweepError::io(path, e))?;
        Ok(Journal { path: path.to_path_buf(), file: Mutex::new(file) })
    }

    /// Appends a finished bisection (one `write` of the whole line).
    pub fn append(&self, row: &Row) -> Result<(), SweepError> {
        let line = record(row);
        let mut file = self.file.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        file.write_all(line.as_bytes()).map_err(|e| SweepError::io(&self.path, e))
    }
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a
/// rename, so readers see the old file or the new one, never a part.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".tmp{}", std::process::id()));
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(|e| SweepError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| SweepError::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::bisect::Bound;

    fn row(job: usize) -> Row {
        Row {
            job,
            direction_deg: 22.5,
            duration_s: 0.1,
            terrain: "flat".into(),
            variant: "paper".into(),
            max_force: 412.5,
            impulse: 41.25,
            fail_force: None,
            runs: 7,
            failed_first: None,
            bound: Bound::UpperSurvived,
        }
    }

    #[test]
    fn records_round_trip_and_damaged_lines_are_dropped() {
        let line = record(&row(3));
        assert_eq!(parse_record(&line, 2), Some(row(3)));
        assert_eq!(parse_record(line.trim_end(), 2), None, "a line without its newline is torn");
        assert_eq!(
            parse_record(&line.replacen("412.5", "413.5", 1), 2),
            None,
            "checksum catches a changed digit"
        );
        assert_eq!(parse_record(&line[..line.len() / 2], 2), None);
    }

    #[test]
    fn fnv1a_matches_the_published_test_vectors() {
        // From the FNV reference (draft-eastlake-fnv): "" and "a".
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
