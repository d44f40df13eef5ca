//! The output side of a run: the CSV time series, the Table II metrics
//! (`summary.json`), the Fig. 6-style figures, the snapshot strip,
//! comparison overlays and the 3D replay page.
//!
//! Everything takes `&[Sample]` (one per control tick, in time order) and
//! never panics on data: an empty run is an error ([`ReportError::Empty`]);
//! non-finite values are left out of the plots, whose titles then say so, and
//! are counted in the metrics ([`Metrics::non_finite_ticks`]).

mod csv;
mod draw;
mod figures;
mod lift;
mod metrics;
mod overlay;
mod replay;
mod snapshots;
mod steps;

pub use csv::{csv_header, feet_header, write_csv, FEET_COLUMNS};
pub use figures::{write_figures, FIGURE_STEMS};
pub use lift::{friction_use, lifted_leg, plot_lift};
pub use metrics::{
    compute_metrics, write_summary, ConeStats, ErrorStats, FeetStats, Interval, KneeStats, Metrics,
    MetricsError, QpStats, RunInfo, StabilityMargin, Summary, Tolerance, TorquePeak, TouchDown,
    LIFT_OFF_FORCE,
};
pub use overlay::{plot_overlay, plot_overlay_lateral};
pub use replay::{write_replay, ReplayGround, ReplayRun, REPLAY_RATE_HZ};
pub use snapshots::{plot_snapshots, snapshot_poses, LegPoints, SnapshotParams, SnapshotPose};
pub use steps::plot_steps;

use crate::record::Sample;
use crate::scenario::PaperFigures;
use std::path::{Path, PathBuf};

/// Leg names in leg order 0..3.
pub const LEGS: [&str; 4] = ["LF", "LH", "RH", "RF"];
/// Joint names of one leg, in order.
pub const JOINTS: [&str; 3] = ["HAA", "HFE", "KFE"];
/// Base coordinate names, order of `q[0..6]`.
pub const BASE: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];
/// Support edge names, order of `Sample::edge_moments`.
pub const EDGES: [&str; 4] = ["41", "34", "23", "12"];

/// A report file that could not be written, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// There are no samples (or a run in an overlay has none).
    #[error("{}: no samples to report", file.display())]
    Empty {
        /// The file that was to be written.
        file: PathBuf,
    },
    /// A parameter is unusable (negative tolerance, zero body size, ...).
    #[error("{}: {message}", file.display())]
    Invalid {
        /// The file that was to be written.
        file: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Creating or writing the file failed.
    #[error("{}: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Serialising the summary failed.
    #[error("{}: {source}", file.display())]
    Json {
        /// The file.
        file: PathBuf,
        /// The serde_json error.
        source: serde_json::Error,
    },
    /// Plotting failed.
    #[error("{}: cannot draw: {message}", file.display())]
    Draw {
        /// The figure file.
        file: PathBuf,
        /// The plotters error.
        message: String,
    },
}

impl ReportError {
    pub(crate) fn io(file: &Path, source: std::io::Error) -> Self {
        ReportError::Io { file: file.to_path_buf(), source }
    }
    pub(crate) fn empty(file: &Path) -> Self {
        ReportError::Empty { file: file.to_path_buf() }
    }
}

/// Writes everything for one run into `dir`: `log.csv`, `summary.json` and
/// the figures of [`write_figures`]. Returns the metrics.
pub fn write_report(
    samples: &[Sample],
    info: &RunInfo,
    paper: Option<&PaperFigures>,
    tolerance: &Tolerance,
    dir: &Path,
) -> Result<Metrics, ReportError> {
    create_dir(dir)?;
    write_csv(samples, &dir.join("log.csv"))?;
    let summary_path = dir.join("summary.json");
    let metrics = compute_metrics(samples, tolerance).map_err(|e| e.with_file(&summary_path))?;
    write_summary(info, &metrics, paper, &summary_path)?;
    write_figures(samples, dir)?;
    Ok(metrics)
}

/// Creates a directory and its parents.
pub(crate) fn create_dir(dir: &Path) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))
}

/// Time interval `[start, end]` of nonzero push (sample times), if any.
pub(crate) fn push_interval(samples: &[Sample]) -> Option<(f64, f64)> {
    let pushing = |s: &&Sample| s.push.iter().any(|&p| p != 0.0);
    let first = samples.iter().find(pushing)?;
    let last = samples.iter().rev().find(pushing)?;
    Some((first.t, last.t))
}
