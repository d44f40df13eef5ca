//! Push-recovery envelopes: `pushrec sweep SPEC.toml` bisects, for every push
//! direction × duration × terrain × controller variant of a spec
//! ([`spec::SweepSpec`]), the largest push the robot survives, in parallel
//! (rayon), and writes `results.csv`, `sweep.json`, polar plots and
//! `sweep.md`. `--shard i/n` runs jobs `i, i+n, …` only (results.csv and
//! sweep.json); `pushrec sweep-merge` joins shard folders into the full output.
//!
//! Every job is deterministic (the simulator and the noise are), and the rows
//! are written in job order, so a shard's `results.csv` is byte-identical on
//! every run and merged shards equal the unsharded sweep.
//!
//! Each bisection is appended to `journal.csv` ([`journal`]) the moment it
//! finishes; `--resume` reads it back (refusing one of another spec, robot or
//! shard) and runs only the jobs it lacks, so a killed sweep or a retried
//! Slurm task loses at most the bisections that were in flight.

pub mod bisect;
pub mod journal;
pub mod plot;
pub mod spec;
pub mod summary;
pub mod table;

use bisect::{bisect, JobResult, Plan};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use spec::{spec_dir, SweepSpec};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use table::{Meta, Row};

/// Why a sweep or a merge failed.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The spec is unusable: file and problem (field, range, line).
    #[error("{file}: {message}")]
    Spec {
        /// The spec file.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// A scenario the spec names is unusable.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The built robot could not be loaded.
    #[error("robot: {0}")]
    Robot(String),
    /// `--shard` is malformed.
    #[error("--shard {given:?}: {problem}")]
    Shard {
        /// What was given.
        given: String,
        /// What is wrong.
        problem: String,
    },
    /// A run could not be set up.
    #[error("job {job} ({what}): {message}")]
    Run {
        /// Job index.
        job: usize,
        /// The job's terrain, variant, direction, duration and force.
        what: String,
        /// The cause.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A results or meta file is malformed, or shards do not fit together.
    #[error("{}: {message}", file.display())]
    Data {
        /// The file or folder.
        file: PathBuf,
        /// What is wrong (with its line, if any).
        message: String,
    },
}

impl SweepError {
    pub(crate) fn io(file: &Path, source: std::io::Error) -> Self {
        SweepError::Io { file: file.to_path_buf(), source }
    }
}

/// A deterministic slice of the jobs: those with `index % count == index_of_shard`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Whether job `job` belongs to this shard.
    pub fn holds(&self, job: usize) -> bool {
        job % self.count == self.index
    }
}

impl FromStr for Shard {
    type Err = SweepError;

    /// Parses `i/n` with `0 ≤ i < n`.
    fn from_str(s: &str) -> Result<Shard, SweepError> {
        let err = |problem: &str| SweepError::Shard { given: s.to_string(), problem: problem.to_string() };
        let (i, n) = s.split_once('/').ok_or_else(|| err("expected i/n, e.g. 0/4"))?;
        let index = i.trim().parse::<usize>().map_err(|_| err("i is not a whole number"))?;
        let count = n.trim().parse::<usize>().map_err(|_| err("n is not a whole number"))?;
        if count == 0 || index >= count {
            return Err(err("need 0 <= i < n"));
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// How to run a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SweepOptions {
    /// The slice of jobs to run.
    pub shard: Shard,
    /// Show a progress bar with ETA on stderr (only drawn on a terminal).
    pub progress: bool,
    /// Reuse the bisections in `journal.csv` of an earlier run of the same
    /// spec and shard into the same folder (none there: start afresh).
    pub resume: bool,
}

/// What a sweep or merge wrote.
#[derive(Debug, Clone)]
pub struct SweepOutcome {
    /// The rows of `results.csv`.
    pub rows: Vec<Row>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Whether the rows cover every job of the spec (then plots and sweep.md are written).
    pub complete: bool,
    /// Bisections taken from an earlier run's journal instead of being run.
    pub resumed: usize,
}

/// Runs the spec at `spec_path` (its shard) and writes the outputs into `out`.
pub fn run_sweep(spec_path: &Path, out: &Path, options: &SweepOptions) -> Result<SweepOutcome, SweepError> {
    let spec = SweepSpec::load(spec_path)?;
    let base = crate::scenario::Scenario::load(&spec_dir(spec_path).join(&spec.base))?;
    let terrains = spec.resolve_terrains(&base, spec_path)?;
    let variants = spec.resolve_variants(&base);
    let plan = Plan { spec: &spec, base: &base, terrains: &terrains, variants: &variants };
    let robot = pushrec_generated::built_robot().map_err(|e| SweepError::Robot(e.to_string()))?;
    let header = journal::Header {
        fingerprint: journal::fingerprint(&[&spec, &base, &terrains, &variants]),
        shard: options.shard,
        jobs_total: spec.job_count(),
    };
    std::fs::create_dir_all(out).map_err(|e| SweepError::io(out, e))?;
    let journal_path = out.join(journal::FILE);
    let resumed = match options.resume {
        true => journal::read(&journal_path, &header)?,
        false => journal::Resumed::default(),
    };
    if resumed.dropped > 0 {
        eprintln!(
            "{}: dropped {} torn or damaged line(s); their jobs run again",
            journal_path.display(),
            resumed.dropped
        );
    }
    let journal = journal::Journal::create(&journal_path, &header, &resumed.rows)?;
    let done = |job: usize| resumed.rows.binary_search_by_key(&job, |r| r.job).is_ok();
    let jobs: Vec<_> =
        plan.jobs().into_iter().filter(|j| options.shard.holds(j.index) && !done(j.index)).collect();
    let bar = progress_bar(jobs.len() + resumed.rows.len(), options.progress);
    bar.set_position(resumed.rows.len() as u64);
    let fresh: Result<Vec<Row>, SweepError> = jobs
        .par_iter()
        .map(|job| {
            let r = row(&plan, &bisect(&plan, job, &robot)?);
            journal.append(&r)?;
            bar.inc(1);
            Ok(r)
        })
        .collect();
    bar.finish_and_clear();
    let resumed_count = resumed.rows.len();
    let mut rows = resumed.rows;
    rows.extend(fresh?);
    rows.sort_by_key(|r| r.job);
    let meta = Meta {
        spec: serde_json::to_value(&spec).map_err(|e| SweepError::Spec {
            file: spec_path.display().to_string(),
            message: e.to_string(),
        })?,
        criterion: spec.criterion.describe(),
        jobs_total: spec.job_count(),
        shard: options.shard.to_string(),
        fingerprint: header.fingerprint,
    };
    let outcome = write_outputs(rows, &meta, out)?;
    Ok(SweepOutcome { resumed: resumed_count, ..outcome })
}

/// A progress bar over `len` jobs with ETA, drawn on stderr if it is a terminal.
fn progress_bar(len: usize, show: bool) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr());
    if !show {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    let style = ProgressStyle::with_template("{bar:40} {pos}/{len} bisections, {elapsed} elapsed, ETA {eta}")
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar
}

fn row(plan: &Plan<'_>, r: &JobResult) -> Row {
    Row {
        job: r.job.index,
        direction_deg: r.job.direction_deg,
        duration_s: r.job.duration,
        terrain: plan.terrains[r.job.terrain].name.clone(),
        variant: plan.variants[r.job.variant].name.clone(),
        max_force: r.max_force,
        impulse: r.max_force * r.job.duration,
        fail_force: r.fail_force,
        runs: r.runs,
        failed_first: r.failed_first,
        bound: r.bound,
    }
}

/// Writes results.csv and sweep.json, and, if the rows are complete, the polar plots and sweep.md.
fn write_outputs(rows: Vec<Row>, meta: &Meta, out: &Path) -> Result<SweepOutcome, SweepError> {
    std::fs::create_dir_all(out).map_err(|e| SweepError::io(out, e))?;
    let (csv, json) = (out.join("results.csv"), out.join("sweep.json"));
    table::write_csv(&rows, &csv)?;
    table::write_meta(meta, &json)?;
    let mut files = vec![csv, json];
    let complete = rows.len() == meta.jobs_total;
    if complete {
        files.extend(plot::write_plots(&rows, out)?);
        let md = out.join("sweep.md");
        std::fs::write(&md, summary::markdown(&rows, meta)).map_err(|e| SweepError::io(&md, e))?;
        files.push(md);
    }
    Ok(SweepOutcome { rows, files, complete, resumed: 0 })
}

/// Joins shard folders (each with results.csv and sweep.json of the same
/// spec) into `out`. Every job must appear exactly once (identical
/// duplicates are allowed).
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<SweepOutcome, SweepError> {
    let first = dirs.first().ok_or_else(|| SweepError::Data {
        file: out.to_path_buf(),
        message: "no shard folders given".into(),
    })?;
    refuse_unfinished(first)?;
    let meta0 = table::read_meta(&first.join("sweep.json"))?;
    let mut rows: Vec<Row> = vec![];
    for dir in dirs {
        refuse_unfinished(dir)?;
        let meta = table::read_meta(&dir.join("sweep.json"))?;
        if meta.spec != meta0.spec
            || meta.jobs_total != meta0.jobs_total
            || meta.fingerprint != meta0.fingerprint
        {
            let message = format!("ran a different spec or robot than {}", first.display());
            return Err(SweepError::Data { file: dir.join("sweep.json"), message });
        }
        rows.extend(table::read_csv(&dir.join("results.csv"))?);
    }
    let rows = dedup(rows, meta0.jobs_total, out)?;
    let meta = Meta { shard: Shard::ALL.to_string(), ..meta0 };
    write_outputs(rows, &meta, out)
}

/// An error naming a shard folder whose run was interrupted: a journal but no sweep.json yet.
fn refuse_unfinished(dir: &Path) -> Result<(), SweepError> {
    let journal = dir.join(journal::FILE);
    if dir.join("sweep.json").exists() || !journal.exists() {
        return Ok(());
    }
    let lines = std::fs::read_to_string(&journal).map_err(|e| SweepError::io(&journal, e))?.lines().count();
    let message = format!(
        "unfinished shard: its run was interrupted after {} bisection(s); rerun it with `pushrec sweep … --resume`",
        lines.saturating_sub(1)
    );
    Err(SweepError::Data { file: dir.to_path_buf(), message })
}

/// Sorts rows by job, drops identical duplicates and checks that all jobs are there.
fn dedup(mut rows: Vec<Row>, total: usize, out: &Path) -> Result<Vec<Row>, SweepError> {
    let data_err = |message: String| SweepError::Data { file: out.to_path_buf(), message };
    rows.sort_by_key(|r| r.job);
    let mut kept: Vec<Row> = Vec::with_capacity(rows.len());
    for r in rows {
        match kept.last() {
            Some(last) if last.job == r.job && *last != r => {
                return Err(data_err(format!("job {} appears twice with different results", r.job)))
            }
            Some(last) if last.job == r.job => {}
            _ => kept.push(r),
        }
    }
    if let Some(r) = kept.iter().find(|r| r.job >= total) {
        return Err(data_err(format!("job {} is beyond the spec's {total} jobs", r.job)));
    }
    if kept.len() != total {
        let missing = (0..total).find(|j| kept.binary_search_by_key(j, |r| r.job).is_err()).unwrap_or(0);
        return Err(data_err(format!(
            "{} of {total} jobs are missing (first: job {missing}); merge every shard",
            total - kept.len()
        )));
    }
    Ok(kept)
}
