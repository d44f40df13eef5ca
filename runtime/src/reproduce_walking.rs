//! Walks judged as a user judges them, and the report's walking section: the
//! `walk_*` and `turn_in_place` scenarios of the paper's robot (the crawl
//! gait on flat ground, the 10° incline and soft ground), each with its
//! figures and replay.

use crate::outputs::{simulate_to_dir, WrittenRun};
use crate::progress::RunProgress;
use crate::run::RunOutput;
use crate::scenario::Scenario;
use nalgebra::Vector3;
use pushrec_codegen::algo::forward_kinematics;
use pushrec_codegen::Robot;
use pushrec_sim::Ground;
use std::fmt::Write as _;
use std::path::Path;

/// The walking scenarios, in the report's order.
pub const WALK_SCENARIOS: [&str; 6] = [
    "walk_forward",
    "walk_incline_up",
    "walk_incline_down",
    "walk_incline_across",
    "walk_soft",
    "turn_in_place",
];

/// How far a walk of the report must go, m.
pub const WALK_DISTANCE: f64 = 2.0;

/// What a walk did, from its log.
#[derive(Clone, Debug, PartialEq)]
pub struct WalkSummary {
    /// When the base was first [`WALK_DISTANCE`] from its start (ground x–y), s.
    pub reached: Option<f64>,
    /// [`WALK_DISTANCE`] over the time from the first command to `reached`, m/s.
    pub mean_speed: Option<f64>,
    /// The base's distance from its start at the end, m.
    pub travelled: f64,
    /// The base's yaw at the end, rad.
    pub final_yaw: f64,
    /// Steps completed.
    pub steps: u32,
    /// Stance-foot intervals outside the true-force cone (slip or lift-off).
    pub cone_violations: usize,
    /// The least edge moment of the current support over every tick, N·m.
    pub least_edge_moment: f64,
    /// The least knee bend of any leg, rad (positive: bent the stance's way).
    pub least_knee_bend: f64,
    /// The largest hip–foot distance of any leg over its full extension.
    pub max_reach: f64,
    /// The least height above the ground of the base origin and the knees, m.
    pub body_clearance: f64,
}

impl WalkSummary {
    /// The summary of `run`, a run of `s` on `robot`.
    pub fn of(s: &Scenario, robot: &Robot, run: &RunOutput) -> WalkSummary {
        let ground = Ground::new(&s.terrain);
        let knees: Vec<Option<usize>> =
            (0..4).map(|leg| robot.model.bodies.iter().position(|b| b.v_index == 6 + 3 * leg + 2)).collect();
        let start = run.samples.first().map_or([0.0; 18], |x| x.q);
        let from_start = |q: &[f64; 18]| (q[0] - start[0]).hypot(q[1] - start[1]);
        let mut summary = WalkSummary {
            reached: None,
            mean_speed: None,
            travelled: run.samples.last().map_or(0.0, |x| from_start(&x.q)),
            final_yaw: run.samples.last().map_or(0.0, |x| x.q[5]),
            steps: run.samples.last().and_then(|x| x.stepping).map_or(0, |x| x.steps),
            cone_violations: run.violations.len(),
            least_edge_moment: f64::INFINITY,
            least_knee_bend: f64::INFINITY,
            max_reach: 0.0,
            body_clearance: f64::INFINITY,
        };
        for x in &run.samples {
            let (_, count) = x.stance_set().edges();
            let least = x.edge_moments[..count].iter().copied().fold(f64::INFINITY, f64::min);
            summary.least_edge_moment = summary.least_edge_moment.min(least);
            summary.least_knee_bend = x.knee_bend.iter().copied().fold(summary.least_knee_bend, f64::min);
            summary.max_reach = x.leg_reach.iter().copied().fold(summary.max_reach, f64::max);
            let kin = forward_kinematics(&robot.model, &x.q);
            let base = Vector3::new(x.q[0], x.q[1], x.q[2]);
            let points = knees.iter().flatten().map(|&b| Vector3::from(kin.world[b].translation.0));
            for p in points.chain([base]) {
                summary.body_clearance = summary.body_clearance.min(ground.height(&p));
            }
            if summary.reached.is_none() && from_start(&x.q) >= WALK_DISTANCE {
                summary.reached = Some(x.t);
            }
        }
        let first_command = s.commands.first().map_or(0.0, |c| c.t);
        summary.mean_speed = summary.reached.map(|t| WALK_DISTANCE / (t - first_command));
        summary
    }
}

/// Appends the section to `md`; the runs go to `out/<scenario>/walking`.
pub fn walking_section(
    md: &mut String,
    scenarios: &Path,
    robot: &Robot,
    out: &Path,
) -> Result<(), crate::reproduce::ReproduceError> {
    let _ = writeln!(md, "## Walking: the crawl gait\n");
    let _ = writeln!(md, "The crawl gait (`gait::crawl`) steps LH, LF, RH, RF, one leg in the air at a time: the base shifts into the next support triangle (shrunk by the stability margin, every foot within reach) before each lift-off, the foothold is the nominal place around the command's reference base at the middle of the coming stance, clipped to the leg's reach, and the paper's QP (every edge moment at least `m_min`, friction and torque rows) balances every tick on the stance set of that phase. Speed is {WALK_DISTANCE} m over the time from the first command to reaching it.\n");
    let _ = writeln!(md, "| scenario | command (m/s, m/s, rad/s) | time to {WALK_DISTANCE} m (s) | mean speed (m/s) | steps | stance-foot cone violations | least edge moment (N·m; m_min) | least knee bend (rad) | largest reach | body clearance (m) | yaw at the end (rad) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    let mut figures = Vec::new();
    for name in WALK_SCENARIOS {
        let s = Scenario::load(&scenarios.join(format!("{name}.toml")))?;
        let dir = out.join(&s.name).join("walking");
        let mut progress = RunProgress::new(format!("{name} (walking)"));
        let run = simulate_to_dir(&s, robot, &dir, &mut |f| progress.update(f))?;
        progress.finish(run.output.ended_early.as_deref().unwrap_or("done"));
        let _ = writeln!(md, "{}", row(&s, robot, &run));
        figures.push((name, dir));
    }
    for (name, dir) in figures {
        let rel = dir.strip_prefix(out).unwrap_or(&dir).display().to_string();
        let _ = writeln!(
            md,
            "\n`{name}` ([replay]({rel}/replay.html)):\n\n![{name} top view]({rel}/fig_steps_top.png)"
        );
    }
    let _ = writeln!(md);
    Ok(())
}

fn row(s: &Scenario, robot: &Robot, run: &WrittenRun) -> String {
    let w = WalkSummary::of(s, robot, &run.output);
    let command =
        s.commands.iter().map(|c| format!("({}, {}, {})", c.v[0], c.v[1], c.v[2])).collect::<Vec<_>>();
    let or_dash = |v: Option<f64>, digits: usize| v.map_or("—".into(), |v| format!("{v:.digits$}"));
    let ended = run.output.ended_early.as_deref().map_or(String::new(), |e| format!(" ({e})"));
    format!(
        "| `{}`{ended} | {} | {} | {} | {} | {} | {:.2}; {} | {:.3} | {:.3} | {:.3} | {:.3} |",
        s.name,
        command.join(" then "),
        or_dash(w.reached, 2),
        or_dash(w.mean_speed, 4),
        w.steps,
        w.cone_violations,
        w.least_edge_moment,
        s.control.min_edge_moment,
        w.least_knee_bend,
        w.max_reach,
        w.body_clearance,
        w.final_yaw
    )
}
