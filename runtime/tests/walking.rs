//! Walking (issue 25) in our simulator, the paper's robot: the crawl gait of
//! `scenarios/walk_*.toml` and `turn_in_place.toml`, judged as a user judges a
//! walk: far and fast enough, no stance foot slipping or lifting off
//! (true forces), every edge moment of the current support at least the
//! scenario's `m_min` in every tick, no knee through straight, the body
//! clear of the ground, and the gait's footholds within the legs' reach. A
//! command beyond the gait is refused with its limit.

use pushrec::reproduce_walking::WalkSummary;
use pushrec::run::{simulate, RunOutput};
use pushrec::scenario::Scenario;
use pushrec_codegen::Robot;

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

/// Runs `s` and checks what must hold in every tick of a walk.
fn walk(s: &Scenario, robot: &Robot) -> (RunOutput, WalkSummary) {
    let name = &s.name;
    let run = simulate(s, robot, &mut |_| {}).expect("run");
    assert!(run.ended_early.is_none(), "{name}: {:?}", run.ended_early);
    if let Some(v) = run.violations.first() {
        let what = if v.lift_off { "lifted off" } else { "slipped" };
        panic!("{name}: stance foot {} {what} from {:.3} s to {:.3} s", v.foot, v.start, v.end);
    }
    let w = WalkSummary::of(s, robot, &run);
    let m_min = s.control.min_edge_moment;
    assert!(
        w.least_edge_moment >= m_min - 1e-6,
        "{name}: an edge moment {} below m_min {m_min}",
        w.least_edge_moment
    );
    assert!(w.least_knee_bend > 0.0, "{name}: a knee bent {} rad", w.least_knee_bend);
    assert!(w.max_reach < 0.97, "{name}: a leg at {} of its reach", w.max_reach);
    assert!(w.body_clearance > BODY_CLEARANCE, "{name}: the body {:.3} m above the ground", w.body_clearance);
    (run, w)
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
                let (_, w) = walk(&s, robot);
                let speed = w.mean_speed.unwrap_or_else(|| panic!("{}: not 2 m from its start", s.name));
                assert!(speed >= least, "{}: {speed:.4} m/s over 2 m, below {least}", s.name);
            });
        }
    });
}

#[test]
fn the_paper_robot_turns_ninety_degrees_in_place_and_stands() {
    let Some(robot) = paper_robot() else { return };
    let s = scenario(include_str!("../../scenarios/turn_in_place.toml"));
    let (run, _) = walk(&s, &robot);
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

/// On soft ground (`walk_soft`) the `optimal` law moves load gradually: in
/// every tick it solved, each stance foot's predicted normal force is within
/// `max_normal_force_rate / rate_hz` of the last tick's (a foot that has just
/// touched down starting from 0), and never below `f_min`. The first 3 s:
/// four shifts, three swings.
#[test]
fn on_soft_ground_the_load_moves_no_faster_than_the_rate_limit() {
    let Some(robot) = paper_robot() else { return };
    let mut s = scenario(include_str!("../../scenarios/walk_soft.toml"));
    s.duration = 3.0;
    let step = s.control.max_normal_force_rate.expect("walk_soft sets a rate") / s.control.rate_hz;
    let f_min = s.control.min_normal_force;
    let run = simulate(&s, &robot, &mut |_| {}).expect("run");
    assert!(run.ended_early.is_none(), "{:?}", run.ended_early);
    let normal = |x: &pushrec::record::Sample, f: usize| x.force_predicted[f][2];
    let (mut landed, mut lifted) = (0, 0);
    for pair in run.samples.windows(2) {
        let (last, now) = (&pair[0], &pair[1]);
        assert!(!now.fallback, "t {:.3}: a fallback", now.t);
        for f in (0..4).filter(|&f| now.stance[f]) {
            let before = if last.stance[f] { normal(last, f) } else { 0.0 };
            let change = normal(now, f) - before;
            let up = step.max(f_min - before);
            assert!(
                change <= up + 1e-6 && change >= -step - 1e-6 && normal(now, f) >= f_min - 1e-6,
                "t {:.3}: foot {f}'s normal force moved by {change:.3} N to {:.3} (limit {step} N per tick)",
                now.t,
                normal(now, f)
            );
            landed += !last.stance[f] as usize;
        }
        lifted += (0..4).filter(|&f| last.stance[f] && !now.stance[f]).count();
    }
    assert!(landed >= 2 && lifted >= 3, "{landed} touch-downs, {lifted} lift-offs");
}
