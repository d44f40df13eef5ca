//! Table II metrics and the other figures of merit of a run, and the
//! `summary.json` they are written to.

use super::{push_interval, ReportError, EDGES, JOINTS, LEGS};
use crate::record::Sample;
use crate::scenario::PaperFigures;
use serde::Serialize;
use std::path::Path;

/// What ran: copied into the summary as given by the caller.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunInfo {
    /// Scenario name.
    pub scenario: String,
    /// Torque law (`paper`, `consistent`, `optimal`).
    pub torque_law: String,
    /// Stability model (`full`, `zmp`, `none`).
    pub stability: String,
    /// QP backend (`dense`, `clarabel`).
    pub backend: String,
    /// Robot the crate was built for.
    pub robot: String,
}

/// Thresholds of the metrics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerance {
    /// Recovery band of each of base x, y, z, m.
    pub position: f64,
    /// Recovery band of each of roll, pitch, yaw, rad.
    pub angle: f64,
    /// Slack of the friction-cone test, N: a violation is
    /// `|f_t| > μ f_n + slack` or `f_n < -slack`.
    pub cone_slack: f64,
    /// `f_min` of the report, N: a foot whose normal force is at or below it
    /// has lifted off (it carries no load worth the name), and no `|f_t|/f_n`
    /// is taken over it.
    pub lift_off_force: f64,
}

/// Default [`Tolerance::lift_off_force`], N: under 1 % of one foot's share of
/// the paper robot's weight.
pub const LIFT_OFF_FORCE: f64 = 1.0;

impl Default for Tolerance {
    /// 1 cm, 0.01 rad, 1e-6 N, lift-off at 1 N.
    fn default() -> Self {
        Tolerance {
            position: 0.01,
            angle: 0.01,
            cone_slack: pushrec_sim::CONE_SLACK,
            lift_off_force: LIFT_OFF_FORCE,
        }
    }
}

/// RMS and maximum of the absolute tracking error of one base coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Root mean square of `q - q_d` over the run (m or rad).
    pub rms: f64,
    /// Maximum of `|q - q_d|` (m or rad).
    pub max: f64,
    /// Time of the maximum, s.
    pub t_max: f64,
}

/// The least edge moment of the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityMargin {
    /// Minimum over time and edges of the edge moment, N·m (negative: tumbling).
    pub min: f64,
    /// When, s.
    pub t: f64,
    /// Which edge (`41`, `34`, `23`, `12`).
    pub edge: String,
}

/// The joint closest to (or furthest over) its torque limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TorquePeak {
    /// Maximum of `|τ| / τ_limit` over time and joints (> 1: saturated).
    pub ratio: f64,
    /// Joint, `<leg>_<joint>`.
    pub joint: String,
    /// When, s.
    pub t: f64,
}

/// A closed time interval `[start, end]` of consecutive ticks, s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    /// Time of the first tick, s.
    pub start: f64,
    /// Time of the last tick, s.
    pub end: f64,
}

/// Friction-cone statistics of one foot's forces (contact frame).
///
/// Every tick that fails the cone test is a lift-off or a slip: a lift-off when
/// `f_n ≤ f_min` ([`Tolerance::lift_off_force`]), a slip when `f_n > f_min` and
/// `|f_t| > μ f_n`. A lift-off tick whose force is still inside the cone is
/// counted as lift-off but not as a violation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConeStats {
    /// Leg name.
    pub leg: String,
    /// Ticks failing the simulator's cone test: `|f_t| > μ f_n` or `f_n < 0` (up to the slack).
    pub violations: usize,
    /// The runs of consecutive violating ticks.
    pub intervals: Vec<Interval>,
    /// Ticks with `f_n ≤ f_min`: the foot has lifted off.
    pub lift_off: usize,
    /// The runs of consecutive lift-off ticks.
    pub lift_off_intervals: Vec<Interval>,
    /// Ticks with `f_n > f_min` and `|f_t| > μ f_n` (up to the slack): the foot slips.
    pub slip: usize,
    /// The runs of consecutive slipping ticks.
    pub slip_intervals: Vec<Interval>,
    /// Maximum of `|f_t| / f_n` over the ticks with `f_n > f_min` (None: none).
    pub peak_ratio: Option<f64>,
    /// Least normal force, N.
    pub min_normal: f64,
}

/// One leg's knee over the run: how close the leg came to full extension, and
/// whether the knee went through straight.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KneeStats {
    /// Leg name.
    pub leg: String,
    /// Largest hip–foot distance over the leg's full extension (1: straight).
    pub max_reach: f64,
    /// Least knee bend, rad, positive the way the stance bends it.
    pub least_bend: f64,
    /// When, s.
    pub t_least_bend: f64,
    /// First time the knee was straight or bent the wrong way round (bend ≤ 0), s.
    pub through_straight: Option<f64>,
    /// The knee's bend at the end of the run, rad.
    pub final_bend: f64,
}

/// QP effort of the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QpStats {
    /// Mean iterations per tick.
    pub iterations_mean: f64,
    /// Most iterations of a tick.
    pub iterations_max: u32,
    /// Ticks on the controller's fallback.
    pub fallback_ticks: usize,
    /// Median solve wall time, µs (not deterministic).
    pub time_median_us: f64,
    /// 99th percentile (nearest rank) of the solve time, µs.
    pub time_p99_us: f64,
    /// Longest solve, µs.
    pub time_max_us: f64,
}

/// Figures of merit of one run (Table II and more).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Number of samples.
    pub ticks: usize,
    /// Time of the first and last sample, s.
    pub t_start: f64,
    /// Time of the last sample, s.
    pub t_end: f64,
    /// First and last sample time with nonzero push, s.
    pub push: Option<Interval>,
    /// Base x error (Table II), m.
    pub x: ErrorStats,
    /// Base z error (Table II), m.
    pub z: ErrorStats,
    /// Pitch error (Table II), rad.
    pub pitch: ErrorStats,
    /// Least edge moment (stability margin).
    pub stability: StabilityMargin,
    /// Peak torque use.
    pub torque: TorquePeak,
    /// First time after the push from which the base stays within tolerance
    /// to the end, s (None: never). Without a push, measured from the start.
    pub recovery_time: Option<f64>,
    /// `recovery_time` less the end of the push, s.
    pub recovery_after_push: Option<f64>,
    /// Each leg's knee, leg order.
    pub knees: Vec<KneeStats>,
    /// Whether the run recovered: the base back within tolerance to the end
    /// (`recovery_time`) and no knee through straight (a leg driven through
    /// full extension with its foot down ends bent the wrong way round).
    pub recovered: bool,
    /// Cone statistics of the true (simulator) forces, leg order.
    pub cone_true: Vec<ConeStats>,
    /// Cone statistics of the forces the controller predicted, leg order.
    pub cone_predicted: Vec<ConeStats>,
    /// QP effort.
    pub qp: QpStats,
    /// Ticks with a non-finite value among the quantities above; such values
    /// are left out of the statistics.
    pub non_finite_ticks: usize,
    /// The tolerances used.
    pub tolerance: Tolerance,
    /// The swing feet and their touch-downs (absent when every foot stayed down).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feet: Option<FeetStats>,
}

/// What the feet did in a run where some foot left the ground.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeetStats {
    /// Each leg's ticks in the air, leg order.
    pub swing_ticks: [usize; 4],
    /// Each touch-down: leg, time (s) and impulse (world, N·s).
    pub impacts: Vec<TouchDown>,
    /// Largest `|z − z_target|` of a swing foot while its target is still
    /// (held up), m; None if no foot was held still in the air.
    pub held_height_error: Option<f64>,
    /// The stance set with the least tumbling margin, and that margin, N·m.
    pub least_margin_stance: String,
}

/// A swing foot meeting the ground.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TouchDown {
    /// Leg name.
    pub leg: String,
    /// Time of the tick whose period held it, s.
    pub t: f64,
    /// The impulse of the ground on the foot, world, N·s.
    pub impulse: [f64; 3],
}

/// Why metrics cannot be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// No samples.
    #[error("no samples")]
    Empty,
    /// A tolerance is negative or not finite.
    #[error("bad tolerance: {0}")]
    BadTolerance(String),
}

impl MetricsError {
    /// The same error, for the file that was to hold the metrics.
    pub fn with_file(self, file: &Path) -> ReportError {
        match self {
            MetricsError::Empty => ReportError::empty(file),
            MetricsError::BadTolerance(m) => {
                ReportError::Invalid { file: file.to_path_buf(), message: format!("bad tolerance: {m}") }
            }
        }
    }
}

/// What `summary.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary<'a> {
    /// What ran.
    pub run: &'a RunInfo,
    /// The metrics.
    pub metrics: &'a Metrics,
    /// The paper's Table II values, if the scenario gives them.
    pub paper: Option<&'a PaperFigures>,
}

/// Computes the metrics of a run. Errors only on an empty run or a bad tolerance.
pub fn compute_metrics(samples: &[Sample], tolerance: &Tolerance) -> Result<Metrics, MetricsError> {
    check_tolerance(tolerance)?;
    let (first, last) = match (samples.first(), samples.last()) {
        (Some(f), Some(l)) => (f, l),
        _ => return Err(MetricsError::Empty),
    };
    let push = push_interval(samples).map(|(start, end)| Interval { start, end });
    let recovery_time = recovery_time(samples, tolerance);
    let knees: Vec<KneeStats> = (0..4).map(|l| knee_stats(samples, l)).collect();
    let recovered = recovery_time.is_some() && knees.iter().all(|k| k.through_straight.is_none());
    Ok(Metrics {
        ticks: samples.len(),
        t_start: first.t,
        t_end: last.t,
        push,
        x: error_stats(samples, 0),
        z: error_stats(samples, 2),
        pitch: error_stats(samples, 4),
        stability: stability_margin(samples),
        torque: torque_peak(samples),
        recovery_time,
        recovery_after_push: recovery_time.zip(push).map(|(r, p)| r - p.end),
        knees,
        recovered,
        cone_true: (0..4).map(|l| cone_stats(samples, l, |s| s.force_true_local[l], tolerance)).collect(),
        cone_predicted: (0..4)
            .map(|l| cone_stats(samples, l, |s| s.force_predicted_local[l], tolerance))
            .collect(),
        qp: qp_stats(samples),
        non_finite_ticks: samples.iter().filter(|s| !sample_finite(s)).count(),
        tolerance: *tolerance,
        feet: feet_stats(samples),
    })
}

/// The swing feet's statistics, None when every foot stayed down.
fn feet_stats(samples: &[Sample]) -> Option<FeetStats> {
    let swing = |s: &Sample, l: usize| !s.stance_set().in_stance(l);
    if !samples.iter().any(|s| (0..4).any(|l| swing(s, l))) {
        return None;
    }
    let impacts = samples
        .iter()
        .flat_map(|s| (0..4).filter(|&l| s.impulse[l] != [0.0; 3]).map(move |l| (s, l)))
        .map(|(s, l)| TouchDown { leg: LEGS[l].into(), t: s.t, impulse: s.impulse[l] })
        .collect();
    let held = samples.windows(2).flat_map(|w| {
        (0..4)
            .filter(move |&l| {
                swing(&w[0], l) && swing(&w[1], l) && w[0].swing_target[l] == w[1].swing_target[l]
            })
            .map(move |l| (w[1].feet[l][2] - w[1].swing_target[l][2]).abs())
    });
    let held_height_error = held.fold(None, |m: Option<f64>, e| Some(m.map_or(e, |m| m.max(e))));
    let least = samples.iter().min_by(|a, b| a.min_edge_moment().total_cmp(&b.min_edge_moment()));
    Some(FeetStats {
        swing_ticks: std::array::from_fn(|l| samples.iter().filter(|s| swing(s, l)).count()),
        impacts,
        held_height_error,
        least_margin_stance: least.map_or_else(String::new, |s| s.stance_set().to_string()),
    })
}

fn check_tolerance(tol: &Tolerance) -> Result<(), MetricsError> {
    let values = [
        ("position", tol.position),
        ("angle", tol.angle),
        ("cone_slack", tol.cone_slack),
        ("lift_off_force", tol.lift_off_force),
    ];
    for (name, v) in values {
        if !(v.is_finite() && v >= 0.0) {
            return Err(MetricsError::BadTolerance(format!("{name} = {v} must be finite and >= 0")));
        }
    }
    Ok(())
}

/// Whether every quantity the metrics use is finite.
fn sample_finite(s: &Sample) -> bool {
    let forces = s.force_true_local.iter().chain(&s.force_predicted_local).flatten();
    [s.t, s.mu]
        .iter()
        .chain(&s.q[..6])
        .chain(&s.base_desired)
        .chain(&s.tau)
        .chain(&s.edge_moments)
        .all(|v| v.is_finite())
        && forces.into_iter().all(|v| v.is_finite())
}

/// RMS / max of `q[i] - base_desired[i]` over the finite samples.
fn error_stats(samples: &[Sample], i: usize) -> ErrorStats {
    let errors = samples.iter().map(|s| (s.t, s.q[i] - s.base_desired[i])).filter(|(_, e)| e.is_finite());
    let (mut sum_sq, mut n, mut max, mut t_max) = (0.0, 0usize, 0.0, samples[0].t);
    for (t, e) in errors {
        sum_sq += e * e;
        n += 1;
        if e.abs() > max {
            (max, t_max) = (e.abs(), t);
        }
    }
    let rms = if n == 0 { f64::NAN } else { (sum_sq / n as f64).sqrt() };
    ErrorStats { rms, max, t_max }
}

/// The least edge moment over every tick's support edges.
fn stability_margin(samples: &[Sample]) -> StabilityMargin {
    let mut best = StabilityMargin { min: f64::INFINITY, t: samples[0].t, edge: EDGES[0].into() };
    for s in samples {
        let count = s.stance_set().edges().1;
        for (e, &m) in s.edge_moments[..count].iter().enumerate() {
            if m < best.min {
                let edge = if count == 4 { EDGES[e].into() } else { s.edge_names()[e].clone() };
                best = StabilityMargin { min: m, t: s.t, edge };
            }
        }
    }
    best
}

fn torque_peak(samples: &[Sample]) -> TorquePeak {
    let mut best = TorquePeak { ratio: 0.0, joint: joint_name(0), t: samples[0].t };
    for s in samples {
        for j in 0..12 {
            let ratio = s.tau[j].abs() / s.tau_limit[j];
            if s.tau_limit[j] > 0.0 && ratio > best.ratio {
                best = TorquePeak { ratio, joint: joint_name(j), t: s.t };
            }
        }
    }
    best
}

fn joint_name(j: usize) -> String {
    format!("{}_{}", LEGS[j / 3], JOINTS[j % 3])
}

/// Whether the base pose of `s` is within the recovery band (NaN is not).
fn within(s: &Sample, tol: &Tolerance) -> bool {
    (0..6).all(|i| {
        let band = if i < 3 { tol.position } else { tol.angle };
        (s.q[i] - s.base_desired[i]).abs() <= band
    })
}

/// First sample time after the last pushing tick from which every sample to
/// the end is within tolerance.
fn recovery_time(samples: &[Sample], tol: &Tolerance) -> Option<f64> {
    let after_push = samples.iter().rposition(|s| s.push.iter().any(|&p| p != 0.0)).map_or(0, |i| i + 1);
    let tail = samples.get(after_push..).filter(|t| !t.is_empty())?;
    match tail.iter().rposition(|s| !within(s, tol)) {
        None => Some(tail[0].t),
        Some(k) => tail.get(k + 1).map(|s| s.t),
    }
}

/// The knee statistics of leg `leg` (non-finite samples are left out).
fn knee_stats(samples: &[Sample], leg: usize) -> KneeStats {
    let finite = || samples.iter().filter(|s| s.knee_bend[leg].is_finite() && s.leg_reach[leg].is_finite());
    let max_reach = finite().map(|s| s.leg_reach[leg]).fold(0.0, f64::max);
    let least = finite().min_by(|a, b| a.knee_bend[leg].total_cmp(&b.knee_bend[leg]));
    KneeStats {
        leg: LEGS[leg].into(),
        max_reach,
        least_bend: least.map_or(f64::NAN, |s| s.knee_bend[leg]),
        t_least_bend: least.map_or(f64::NAN, |s| s.t),
        through_straight: finite().find(|s| s.knee_bend[leg] <= 0.0).map(|s| s.t),
        final_bend: finite().next_back().map_or(f64::NAN, |s| s.knee_bend[leg]),
    }
}

/// Cone statistics of leg `leg`, forces `(t1, t2, n)` taken by `force`, over
/// the ticks its foot is in stance (a swing foot is not in contact).
fn cone_stats(
    samples: &[Sample],
    leg: usize,
    force: impl Fn(&Sample) -> [f64; 3],
    tol: &Tolerance,
) -> ConeStats {
    let (mut violations, mut lift_off, mut slip) = (Runs::default(), Runs::default(), Runs::default());
    let (mut peak_ratio, mut min_normal) = (None, f64::INFINITY);
    for s in samples.iter().filter(|s| s.stance_set().in_stance(leg)) {
        let f = force(s);
        let (ft, fn_) = ((f[0] * f[0] + f[1] * f[1]).sqrt(), f[2]);
        min_normal = min_normal.min(fn_);
        let loaded = fn_ > tol.lift_off_force;
        if loaded && ft.is_finite() {
            peak_ratio = Some(peak_ratio.map_or(ft / fn_, |p: f64| p.max(ft / fn_)));
        }
        let violated = pushrec_sim::judge_with_slack(&f, s.mu, tol.cone_slack).violated() || !ft.is_finite();
        violations.record(s.t, violated);
        lift_off.record(s.t, !loaded);
        slip.record(s.t, loaded && violated);
    }
    ConeStats {
        leg: LEGS[leg].into(),
        violations: violations.ticks,
        intervals: violations.finish(),
        lift_off: lift_off.ticks,
        lift_off_intervals: lift_off.finish(),
        slip: slip.ticks,
        slip_intervals: slip.finish(),
        peak_ratio,
        min_normal,
    }
}

/// Counts the ticks a condition holds and collects its runs of consecutive ticks.
#[derive(Default)]
struct Runs {
    ticks: usize,
    closed: Vec<Interval>,
    open: Option<Interval>,
}

impl Runs {
    fn record(&mut self, t: f64, holds: bool) {
        if holds {
            self.ticks += 1;
            self.open = Some(self.open.map_or(Interval { start: t, end: t }, |i| Interval { end: t, ..i }));
        } else if let Some(i) = self.open.take() {
            self.closed.push(i);
        }
    }

    fn finish(mut self) -> Vec<Interval> {
        self.closed.extend(self.open);
        self.closed
    }
}

fn qp_stats(samples: &[Sample]) -> QpStats {
    let iters: Vec<u32> = samples.iter().map(|s| s.qp_iterations).collect();
    let mut times: Vec<f64> = samples.iter().map(|s| s.qp_time_us).filter(|t| t.is_finite()).collect();
    times.sort_by(f64::total_cmp);
    QpStats {
        iterations_mean: iters.iter().map(|&i| f64::from(i)).sum::<f64>() / iters.len() as f64,
        iterations_max: iters.iter().copied().max().unwrap_or(0),
        fallback_ticks: samples.iter().filter(|s| s.fallback).count(),
        time_median_us: median(&times),
        time_p99_us: nearest_rank(&times, 0.99),
        time_max_us: times.last().copied().unwrap_or(f64::NAN),
    }
}

/// Median of sorted values (NaN if none).
fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => sorted[n / 2],
        _ => 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]),
    }
}

/// Nearest-rank percentile `p` in (0, 1] of sorted values (NaN if none).
fn nearest_rank(sorted: &[f64], p: f64) -> f64 {
    let rank = (p * sorted.len() as f64).ceil() as usize;
    sorted.get(rank.max(1) - 1).copied().unwrap_or(f64::NAN)
}

/// Writes `summary.json` (pretty JSON of [`Summary`]; non-finite numbers become `null`).
pub fn write_summary(
    info: &RunInfo,
    metrics: &Metrics,
    paper: Option<&PaperFigures>,
    path: &Path,
) -> Result<(), ReportError> {
    let summary = Summary { run: info, metrics, paper };
    let text = serde_json::to_string_pretty(&summary)
        .map_err(|source| ReportError::Json { file: path.to_path_buf(), source })?;
    std::fs::write(path, text + "\n").map_err(|e| ReportError::io(path, e))
}
