//! Walking (issue 25) in our simulator, the paper's robot: the crawl gait of
//! `scenarios/walk_*.toml` and `turn_in_place.toml`, judged as a user judges a
//! walk: far and fast enough, no stance foot slipping or lifting off
//! (true forces), every edge moment of the current support at least the
//! scenario's `m_min` in every tick, no knee through straight, the body
//! clear of the ground, and the gait's footholds within the legs' reach. A
//! command beyond the gait is refused with its limit.

use nalgebra::Vector3;
use pushrec::run::{simulate, RunOutput};
use pushrec::scenario::Scenario;
use pushrec_codegen::algo::forward_kinematics;
use pushrec_codegen::Robot;
use pushrec_sim::Ground;

/// The least height above the ground of the base origin and the knees, m.
const BODY_CLEARANCE: f64 = 0.05;

fn paper_robot() -> Option<Robot> {
    let robot = pushrec_generated::built_robot().expect("robot");
    if robot.name != "starleth18" {
        eprintln!(
            "skipped: the walking scenarios are the paper robot's, the kernels are built for {}",
            robot.name
        );
        return None;
    }
    Some(robot)
}

fn scenario(text: &str) -> Scenario {
    Scenario::parse(text).expect("scenario parses")
}

/// Checks every tick of a walk; returns the first time the base is `distance` m from its start.
fn judge_walk(s: &Scenario, robot: &Robot, run: &RunOutput, distance: f64) -> Option<f64> {
    let name = &s.name;
    assert!(run.ended_early.is_none(), "{name}: {:?}", run.ended_early);
    if let Some(v) = run.violations.first() {
        let what = if v.lift_off { "lifted off" } else { "slipped" };
        panic!("{name}: stance foot {} {what} from {:.3} s to {:.3} s", v.foot, v.start, v.end);
    }
    let ground = Ground::new(&s.terrain);
    let knees: Vec<usize> = (0..4)
        .map(|leg| robot.model.bodies.iter().position(|b| b.v_index == 6 + 3 * leg + 2).expect("knee"))
        .collect();
    let m_min = s.control.min_edge_moment;
    let start = run.samples[0].q;
    let mut reached = None;
    for x in &run.samples {
        let (edges, count) = x.stance_set().edges();
        let least = x.edge_moments[..count].iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            least >= m_min - 1e-6,
            "{name}: t {:.3}: edge moment {least} below m_min {m_min} ({edges:?})",
            x.t
        );
        for leg in 0..4 {
            assert!(x.knee_bend[leg] > 0.0, "{name}: t {:.3}: knee {leg} bent {}", x.t, x.knee_bend[leg]);
            assert!(
                x.leg_reach[leg] < 0.97,
                "{name}: t {:.3}: leg {leg} at {} of its reach",
                x.t,
                x.leg_reach[leg]
            );
        }
        let kin = forward_kinematics(&robot.model, &x.q);
        let base = Vector3::new(x.q[0], x.q[1], x.q[2]);
        for p in knees.iter().map(|&b| kin.world[b].translation).map(|p| Vector3::new(p.0[0], p.0[1], p.0[2]))
        {
            let h = ground.height(&p).min(ground.height(&base));
            assert!(h > BODY_CLEARANCE, "{name}: t {:.3}: body {h:.3} m above the ground", x.t);
        }
        let travelled = (x.q[0] - start[0]).hypot(x.q[1] - start[1]);
        if reached.is_none() && travelled >= distance {
            reached = Some(x.t);
        }
    }
    reached
}

/// Mean speed over `distance` from the first command's start, m/s.
fn mean_speed(s: &Scenario, robot: &Robot, distance: f64) -> f64 {
    let run = simulate(s, robot, &mut |_| {}).expect("run");
    let reached = judge_walk(s, robot, &run, distance);
    let t = reached.unwrap_or_else(|| panic!("{}: the base did not get {distance} m from its start", s.name));
    distance / (t - s.commands[0].t)
}

#[test]
fn the_paper_robot_walks_two_metres_on_flat_ground_and_the_incline() {
    let Some(robot) = paper_robot() else { return };
    let walks = [
        (include_str!("../../scenarios/walk_forward.toml"), 0.1),
        (include_str!("../../scenarios/walk_incline_up.toml"), 0.05),
        (include_str!("../../scenarios/walk_incline_down.toml"), 0.05),
        (include_str!("../../scenarios/walk_incline_across.toml"), 0.05),
    ];
    std::thread::scope(|scope| {
        for (text, least) in walks {
            let robot = &robot;
            scope.spawn(move || {
                let s = scenario(text);
                let speed = mean_speed(&s, robot, 2.0);
                assert!(speed >= least, "{}: {speed:.4} m/s over 2 m, below {least}", s.name);
            });
        }
    });
}

#[test]
fn the_paper_robot_turns_ninety_degrees_in_place_and_stands() {
    let Some(robot) = paper_robot() else { return };
    let s = scenario(include_str!("../../scenarios/turn_in_place.toml"));
    let run = simulate(&s, &robot, &mut |_| {}).expect("run");
    judge_walk(&s, &robot, &run, f64::INFINITY);
    let last = run.samples.last().expect("samples");
    let yaw = last.q[5];
    assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 0.02, "yaw {yaw} rad");
    assert!(last.q[0].hypot(last.q[1]) < 0.05, "the base moved {:?}", &last.q[..2]);
    assert!(last.stance_set().is_all(), "it ends on four feet");
    let speed = last.qd[..3].iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(speed < 0.01, "and still: {speed} m/s");
}

#[test]
fn a_command_beyond_the_gait_is_refused_with_its_limit() {
    let Some(robot) = paper_robot() else { return };
    let text = include_str!("../../scenarios/walk_forward.toml")
        .replace("v = [0.11, 0.0, 0.0]", "v = [0.5, 0.0, 0.0]");
    let s = scenario(&text);
    let err = simulate(&s, &robot, &mut |_| {}).expect_err("too fast").to_string();
    assert!(err.contains("command[0] at 0.5 s") && err.contains("at most ("), "{err}");
    let clipped = text.replace("[walking]", "[walking]\nclip_command = true");
    let mut s = scenario(&clipped);
    s.duration = 3.0;
    let run = simulate(&s, &robot, &mut |_| {}).expect("clipped command runs");
    assert!(run.ended_early.is_none());
}
