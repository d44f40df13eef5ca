//! One job of a sweep: the scenario of a push, the survival judgement of a
//! run, and the bisection on the push magnitude.

use super::spec::{Criterion, ResolvedTerrain, ResolvedVariant, SweepSpec};
use super::SweepError;
use crate::record::Sample;
use crate::report::{compute_metrics, Tolerance};
use crate::run::{simulate, RunOutput};
use crate::scenario::Scenario;
use pushrec_codegen::Robot;
use pushrec_sim::{judge as judge_force, CONE_SLACK};
use pushrec_sim::{OnViolation, Push};

/// One bisection: a direction, a push duration, a terrain and a variant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Job {
    /// Position in the spec's job order (terrain, duration, variant, direction).
    pub index: usize,
    /// Push direction, degrees from +x towards +y.
    pub direction_deg: f64,
    /// Push duration, s.
    pub duration: f64,
    /// Index into the resolved terrains.
    pub terrain: usize,
    /// Index into the resolved variants.
    pub variant: usize,
}

/// Why a run did not survive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Failure {
    /// The base fell (or the simulator stopped for another reason).
    Fall,
    /// A foot's true force left the friction cone.
    Slip,
    /// A foot's true normal force became negative.
    LiftOff,
    /// A leg's knee went through straight (full extension) or bent the wrong way round.
    KneeThroughStraight,
    /// The base was not back inside the band for the last `dwell` of the horizon.
    NotRecovered,
}

impl Failure {
    /// Name in `results.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Failure::Fall => "fall",
            Failure::Slip => "slip",
            Failure::LiftOff => "lift-off",
            Failure::KneeThroughStraight => "knee-straight",
            Failure::NotRecovered => "not-recovered",
        }
    }

    /// The failure of a name written by [`Failure::name`].
    pub fn from_name(name: &str) -> Option<Failure> {
        [Failure::Fall, Failure::Slip, Failure::LiftOff, Failure::KneeThroughStraight, Failure::NotRecovered]
            .into_iter()
            .find(|f| f.name() == name)
    }
}

/// How the bisection ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// The limit lies between a survived and a failed force.
    Bracketed,
    /// Even the lower bound failed: the limit is reported as 0.
    LowerFailed,
    /// The upper bound was survived: the limit is at least that.
    UpperSurvived,
}

impl Bound {
    /// Name in `results.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Bound::Bracketed => "bracketed",
            Bound::LowerFailed => "lower-failed",
            Bound::UpperSurvived => "upper-survived",
        }
    }

    /// The bound of a name written by [`Bound::name`].
    pub fn from_name(name: &str) -> Option<Bound> {
        [Bound::Bracketed, Bound::LowerFailed, Bound::UpperSurvived].into_iter().find(|b| b.name() == name)
    }
}

/// The result of one bisection.
#[derive(Debug, Clone, PartialEq)]
pub struct JobResult {
    /// The job.
    pub job: Job,
    /// Largest force survived, N (0 if the lower bound failed).
    pub max_force: f64,
    /// Smallest force that failed, N (None if none did).
    pub fail_force: Option<f64>,
    /// Simulations run.
    pub runs: u32,
    /// What failed first in time at `fail_force`.
    pub failed_first: Option<Failure>,
    /// How the bisection ended.
    pub bound: Bound,
}

/// Everything a job needs: the spec's resolved parts.
pub struct Plan<'a> {
    /// The spec.
    pub spec: &'a SweepSpec,
    /// The base scenario.
    pub base: &'a Scenario,
    /// Resolved terrains.
    pub terrains: &'a [ResolvedTerrain],
    /// Resolved variants.
    pub variants: &'a [ResolvedVariant],
}

impl Plan<'_> {
    /// All jobs, in order: terrain, duration, variant, direction (innermost).
    pub fn jobs(&self) -> Vec<Job> {
        let directions = self.spec.direction_list();
        let mut jobs = vec![];
        for terrain in 0..self.terrains.len() {
            for &duration in &self.spec.durations {
                for variant in 0..self.variants.len() {
                    for &direction_deg in &directions {
                        jobs.push(Job { index: jobs.len(), direction_deg, duration, terrain, variant });
                    }
                }
            }
        }
        jobs
    }

    /// Push start, s.
    pub fn push_start(&self) -> f64 {
        self.spec.push_start.or(self.base.push.as_ref().map(|p| p.start)).unwrap_or(0.5)
    }

    /// The scenario of `job` with a push of `force` N through the base origin.
    pub fn scenario(&self, job: &Job, force: f64) -> Scenario {
        let mut s = self.base.clone();
        let (t, v) = (&self.terrains[job.terrain], &self.variants[job.variant]);
        let start = self.push_start();
        s.name = format!("{}_{}_{}", self.spec.name, t.name, v.name);
        s.terrain = t.terrain.clone();
        s.sim.substeps = t.substeps;
        s.control.torque_law = v.torque_law;
        s.control.stability = v.stability;
        s.control.friction_rows = v.friction_rows;
        (s.control.kp, s.control.kv) = (v.kp, v.kv);
        s.stepping = v.stepping;
        if let Some(n) = &self.spec.noise {
            (s.sim.noise_q, s.sim.noise_qd, s.sim.seed) = (n.q, n.qd, n.seed);
        }
        if self.spec.criterion.stop_at_violation {
            s.sim.on_violation = OnViolation::Stop;
        }
        let a = job.direction_deg.to_radians();
        let direction = [a.cos(), a.sin(), 0.0];
        s.push = Some(Push { force, direction, point: [0.0; 3], start, duration: job.duration });
        s.duration = start + job.duration + self.spec.bisection.horizon;
        s.snapshots = vec![];
        s.paper = None;
        s
    }
}

/// Runs one scenario and judges it: `None` if survived, else what failed first.
pub fn judge(scenario: &Scenario, robot: &Robot, criterion: &Criterion) -> Result<Option<Failure>, String> {
    let run = simulate(scenario, robot, &mut |_| {}).map_err(|e| e.to_string())?;
    Ok(verdict(&run, criterion))
}

/// The survival verdict of a finished run (see [`Criterion::describe`]).
pub fn verdict(run: &RunOutput, criterion: &Criterion) -> Option<Failure> {
    let tolerance = Tolerance {
        position: criterion.position,
        angle: criterion.angle,
        cone_slack: CONE_SLACK,
        ..Tolerance::default()
    };
    let metrics = match compute_metrics(&run.samples, &tolerance) {
        Ok(m) => m,
        Err(_) => return Some(Failure::Fall),
    };
    let cone = first_cone_violation(run);
    let fall = run.ended_early.as_ref().filter(|_| cone.is_none()).map(|_| (metrics.t_end, Failure::Fall));
    let knee = metrics.knees.iter().filter_map(|k| k.through_straight).min_by(f64::total_cmp);
    let knee = knee.map(|t| (t, Failure::KneeThroughStraight));
    if let Some((_, failure)) = cone.into_iter().chain(fall).chain(knee).min_by(|a, b| a.0.total_cmp(&b.0)) {
        return Some(failure);
    }
    let violated = metrics.cone_true.iter().any(|c| c.violations > 0);
    if violated || metrics.non_finite_ticks > 0 {
        return Some(Failure::Slip);
    }
    let settled = criterion.speed.is_none_or(|speed| standing_still(&run.samples, criterion.dwell, speed));
    match metrics.recovery_time {
        Some(t) if t <= metrics.t_end - criterion.dwell + 1e-9 && settled => None,
        _ => Some(Failure::NotRecovered),
    }
}

/// Whether every sample of the last `dwell` s has four feet down and the base slower than `speed` (m/s).
fn standing_still(samples: &[Sample], dwell: f64, speed: f64) -> bool {
    let end = samples.last().map_or(0.0, |s| s.t);
    let tail = samples.iter().filter(|s| s.t >= end - dwell + 1e-9);
    tail.into_iter()
        .all(|s| s.stance_set().is_all() && s.qd[..3].iter().map(|v| v * v).sum::<f64>().sqrt() < speed)
}

/// Time and kind of the first true-force violation: of the recorded samples
/// (as `compute_metrics` judges them) or of the simulator's monitor.
fn first_cone_violation(run: &RunOutput) -> Option<(f64, Failure)> {
    let sampled = run.samples.iter().find_map(|s| {
        let stance = s.force_true_local.iter().zip(s.stance).filter(|(_, down)| *down);
        stance.map(|(f, _)| f).find_map(|f| {
            let verdict = judge_force(f, s.mu);
            let finite = f.iter().all(|v| v.is_finite());
            if verdict.lift_off {
                Some((s.t, Failure::LiftOff))
            } else if verdict.slip || !finite {
                Some((s.t, Failure::Slip))
            } else {
                None
            }
        })
    });
    let monitored = run
        .violations
        .iter()
        .map(|v| (v.start, if v.lift_off { Failure::LiftOff } else { Failure::Slip }))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    sampled.into_iter().chain(monitored).min_by(|a, b| a.0.total_cmp(&b.0))
}

/// Bisects the push magnitude of `job` for the largest survived force.
pub fn bisect(plan: &Plan<'_>, job: &Job, robot: &Robot) -> Result<JobResult, SweepError> {
    let b = &plan.spec.bisection;
    let attempt =
        |force: f64| {
            judge(&plan.scenario(job, force), robot, &plan.spec.criterion).map_err(|message| {
                SweepError::Run { job: job.index, what: describe_job(plan, job, force), message }
            })
        };
    let limit = bisect_limit(b.lower, b.upper, b.tolerance, attempt)?;
    Ok(JobResult {
        job: *job,
        max_force: limit.max_force,
        fail_force: limit.fail_force,
        runs: limit.runs,
        failed_first: limit.failed_first,
        bound: limit.bound,
    })
}

/// The outcome of [`bisect_limit`].
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    /// Largest force survived, N (0 if the lower bound failed).
    pub max_force: f64,
    /// Smallest force that failed, N (None if none did).
    pub fail_force: Option<f64>,
    /// Attempts made.
    pub runs: u32,
    /// The failure at `fail_force`.
    pub failed_first: Option<Failure>,
    /// How the bisection ended.
    pub bound: Bound,
}

/// Bisects `[lower, upper]` for the largest force that `attempt` survives
/// (`Ok(None)`), assuming survival below some limit and failure above it.
/// A bracketed result has `fail_force − max_force ≤ tolerance`.
pub fn bisect_limit<E>(
    lower: f64,
    upper: f64,
    tolerance: f64,
    mut attempt: impl FnMut(f64) -> Result<Option<Failure>, E>,
) -> Result<Limit, E> {
    let mut runs = 0u32;
    let mut attempt = |force: f64| {
        runs += 1;
        attempt(force)
    };
    let limit = |max_force, fail_force, failed_first, bound, runs| Limit {
        max_force,
        fail_force,
        runs,
        failed_first,
        bound,
    };
    if let Some(failure) = attempt(lower)? {
        return Ok(limit(0.0, Some(lower), Some(failure), Bound::LowerFailed, runs));
    }
    let (mut lo, mut hi, mut fail) = (lower, upper, None);
    while hi - lo > tolerance {
        let mid = 0.5 * (lo + hi);
        match attempt(mid)? {
            None => lo = mid,
            Some(f) => (hi, fail) = (mid, Some(f)),
        }
    }
    if fail.is_none() {
        match attempt(upper)? {
            None => return Ok(limit(upper, None, None, Bound::UpperSurvived, runs)),
            Some(f) => fail = Some(f),
        }
    }
    Ok(limit(lo, Some(hi), fail, Bound::Bracketed, runs))
}

/// `terrain flat, variant paper-full, 45°, 0.1 s, 200 N`, for error messages.
pub fn describe_job(plan: &Plan<'_>, job: &Job, force: f64) -> String {
    format!(
        "terrain {}, variant {}, direction {}°, duration {} s, force {force} N",
        plan.terrains[job.terrain].name, plan.variants[job.variant].name, job.direction_deg, job.duration
    )
}
