//! `pushrec simulate`: one scenario run written out as log, figures,
//! snapshot strip, `summary.json` and `replay.html`.

use crate::report::{
    self, Metrics, ReplayGround, ReplayRun, ReportError, RunInfo, SnapshotParams, Tolerance,
};
use crate::run::{simulate, RunError, RunOutput};
use crate::scenario::Scenario;
use pushrec_codegen::algo::{forward_kinematics, point_position};
use pushrec_codegen::Robot;
use pushrec_sim::TerrainKind;
use std::path::Path;

/// Why a simulate command failed.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The run could not be set up.
    #[error(transparent)]
    Run(#[from] RunError),
    /// Writing results failed.
    #[error(transparent)]
    Report(#[from] ReportError),
    /// Creating the folder or writing the summary failed.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

/// A finished, written run.
pub struct WrittenRun {
    /// The run itself.
    pub output: RunOutput,
    /// Its metrics.
    pub metrics: Metrics,
}

/// The run's identity for the summary.
pub fn run_info(scenario: &Scenario, robot: &Robot) -> RunInfo {
    let c = &scenario.control;
    let lower = |v: String| v.to_lowercase();
    RunInfo {
        scenario: scenario.name.clone(),
        torque_law: lower(format!("{:?}", c.torque_law)),
        stability: lower(format!("{:?}", c.stability)),
        backend: lower(format!("{:?}", c.backend)),
        robot: robot.name.clone(),
    }
}

/// The report's tolerances for `scenario`: lift-off at the controller's
/// `f_min`, or at [`report::LIFT_OFF_FORCE`] if that is larger.
pub fn report_tolerance(scenario: &Scenario) -> Tolerance {
    let lift_off_force = scenario.control.min_normal_force.max(report::LIFT_OFF_FORCE);
    Tolerance { lift_off_force, ..Tolerance::default() }
}

/// Runs `scenario` and writes `log.csv`, `summary.json`, the figures, the
/// snapshot strip and `replay.html` into `dir`.
pub fn simulate_to_dir(
    scenario: &Scenario,
    robot: &Robot,
    dir: &Path,
    progress: &mut dyn FnMut(f64),
) -> Result<WrittenRun, OutputError> {
    std::fs::create_dir_all(dir)
        .map_err(|source| OutputError::Io { path: dir.display().to_string(), source })?;
    let output = simulate(scenario, robot, progress)?;
    let info = run_info(scenario, robot);
    let metrics = report::write_report(
        &output.samples,
        &info,
        scenario.paper.as_ref(),
        &report_tolerance(scenario),
        dir,
    )?;
    write_snapshots(scenario, robot, &output, dir)?;
    if report::lifted_leg(&output.samples).is_some() {
        report::plot_lift(&[(&info.torque_law, &output.samples)], &dir.join("fig_lift"))?;
    }
    if scenario.stepping.is_some() || scenario.walking.is_some() {
        report::plot_steps(&output.samples, &dir.join("fig_steps"))?;
    }
    let run = replay_run(&info.torque_law, scenario, &output.samples);
    let title = format!("{}: {}", scenario.name, scenario.description);
    report::write_replay(
        &[run],
        robot,
        &replay_ground(scenario),
        &Tolerance::default(),
        &title,
        &dir.join("replay.html"),
    )?;
    append_to_summary(&dir.join("summary.json"), &output)?;
    Ok(WrittenRun { output, metrics })
}

fn write_snapshots(
    scenario: &Scenario,
    robot: &Robot,
    output: &RunOutput,
    dir: &Path,
) -> Result<(), ReportError> {
    if scenario.snapshots.is_empty() {
        return Ok(());
    }
    let poses = report::snapshot_poses(&output.samples, &scenario.snapshots, |s| leg_points(robot, &s.q));
    let slope_deg =
        if scenario.terrain.kind == TerrainKind::Incline { scenario.terrain.incline_deg } else { 0.0 };
    let params = SnapshotParams {
        slope_deg,
        title: format!("{}: {}", scenario.name, scenario.description),
        ..SnapshotParams::default()
    };
    report::plot_snapshots(&poses, &params, &dir.join("snapshots"))
}

/// A run for the replay page, named `label`.
pub fn replay_run<'a>(
    label: &str,
    scenario: &Scenario,
    samples: &'a [crate::record::Sample],
) -> ReplayRun<'a> {
    ReplayRun {
        label: label.to_string(),
        samples,
        push_point: scenario.push.as_ref().map_or([0.0; 3], |p| p.point),
        reach_margin: scenario.control.reach_margin,
    }
}

/// The scenario's ground for the replay page.
pub fn replay_ground(scenario: &Scenario) -> ReplayGround {
    let ground = pushrec_sim::Ground::new(&scenario.terrain);
    let kind = match scenario.terrain.kind {
        TerrainKind::Flat => "flat",
        TerrainKind::Incline => "incline",
        TerrainKind::Soft => "soft",
    };
    ReplayGround {
        kind: kind.to_string(),
        frame: std::array::from_fn(|r| std::array::from_fn(|c| ground.frame[(r, c)])),
        mu: ground.mu,
    }
}

/// Hip, knee and foot of each leg, world (m).
pub fn leg_points(robot: &Robot, q: &[f64; 18]) -> report::LegPoints {
    let model = &robot.model;
    let kin = forward_kinematics(model, q);
    std::array::from_fn(|l| {
        let shank = model.feet[l].body;
        let thigh = model.bodies[shank].parent.unwrap_or(shank);
        let hip = model.bodies[thigh].parent.unwrap_or(thigh);
        let origin = |b: usize| point_position(&kin, b, [0.0; 3]).0;
        [origin(hip), origin(shank), point_position(&kin, shank, model.feet[l].point).0]
    })
}

/// Adds the simulator's own verdicts to summary.json.
fn append_to_summary(path: &Path, output: &RunOutput) -> Result<(), OutputError> {
    let io = |source| OutputError::Io { path: path.display().to_string(), source };
    let text = std::fs::read_to_string(path).map_err(io)?;
    let mut value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| io(std::io::Error::other(e)))?;
    if let Some(map) = value.as_object_mut() {
        map.insert("ended_early".into(), serde_json::json!(output.ended_early));
        let intervals: Vec<_> = output
            .violations
            .iter()
            .map(|v| serde_json::json!({"foot": report::LEGS[v.foot], "start": v.start, "end": v.end, "slip": v.slip,
                "lift_off": v.lift_off, "peak_friction_ratio": v.peak_friction_ratio, "min_normal": v.min_normal}))
            .collect();
        map.insert("simulator_violations".into(), serde_json::Value::Array(intervals));
    }
    let pretty = serde_json::to_string_pretty(&value).map_err(|e| io(std::io::Error::other(e)))?;
    std::fs::write(path, pretty + "\n").map_err(io)
}
