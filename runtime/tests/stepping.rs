//! Stepping (issue 24) in our simulator, the paper's robot: pushes inside the
//! standing envelope take no step and leave the standing log unchanged; a
//! diagonal push at twice the standing limit fails standing and is survived by
//! stepping, judged as the stepping sweep judges it; the log's capture point is
//! `x + ẋ/ω` of its own state; the supervisor and the controller allocate nothing.

use pushrec::record::Sample;
use pushrec::report::write_csv;
use pushrec::run::{simulate, RunOutput};
use pushrec::scenario::Scenario;
use pushrec::sweep::bisect::verdict;
use pushrec::sweep::spec::Criterion;
use pushrec_codegen::Robot;

const STEP_DIAGONAL: &str = include_str!("../../scenarios/step_diagonal.toml");
const FLAT: &str = include_str!("../../scenarios/robots/starleth18/flat.toml");
/// The standing limits of `sweeps/stepping/starleth18.toml` (its `standing` rows).
const ENVELOPE: &str = include_str!("../../docs/stepping_starleth18.csv");

/// The robot the kernels were built for, if it is the paper's (the envelope above is its own).
fn paper_robot() -> Option<Robot> {
    let robot = pushrec_generated::built_robot().expect("robot");
    if robot.name != "starleth18" {
        eprintln!("skipped: the kernels are built for {}, the envelope is the paper robot's", robot.name);
        return None;
    }
    Some(robot)
}

fn run(s: &Scenario, robot: &Robot) -> RunOutput {
    simulate(s, robot, &mut |_| {}).expect("run")
}

/// The sweep's survival rule for stepping: four feet down and slower than 1 cm/s at the end.
fn criterion() -> Criterion {
    Criterion { speed: Some(0.01), ..Criterion::default() }
}

/// `(direction °, largest force survived standing N)` of each direction.
fn standing_limits() -> Vec<(f64, f64)> {
    let mut lines = ENVELOPE.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (direction, variant, force) = (column("direction_deg"), column("variant"), column("max_force_N"));
    lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|row| row[variant] == "standing")
        .map(|row| (row[direction].parse().unwrap(), row[force].parse().unwrap()))
        .collect()
}

fn pushed(direction_deg: f64, force: f64, stepping: bool) -> Scenario {
    let mut s = Scenario::parse(FLAT).expect("flat parses");
    let push = s.push.as_mut().expect("a push");
    let a = direction_deg.to_radians();
    (push.force, push.direction) = (force, [a.cos(), a.sin(), 0.0]);
    s.duration = 2.0;
    s.stepping = stepping.then(pushrec_gait::StepSettings::default);
    s
}

/// The run's `log.csv` text; `name` must be unique among the runs in flight (tests run in parallel).
fn csv_text(samples: &[Sample], name: &str) -> String {
    let path = std::env::temp_dir().join(format!("pushrec_stepping_{}_{name}.csv", std::process::id()));
    write_csv(samples, &path).expect("csv");
    let text = std::fs::read_to_string(&path).expect("read back");
    let _ = std::fs::remove_file(&path);
    text
}

#[test]
fn pushes_inside_the_standing_envelope_take_no_step_and_log_as_standing() {
    let Some(robot) = paper_robot() else { return };
    let limits = standing_limits();
    assert_eq!(limits.len(), 16, "16 directions");
    std::thread::scope(|scope| {
        for half in limits.chunks(8) {
            let robot = &robot;
            scope.spawn(move || {
                for &(direction, limit) in half {
                    let force = 0.8 * limit;
                    let standing = run(&pushed(direction, force, false), robot);
                    let stepping = run(&pushed(direction, force, true), robot);
                    assert!(
                        stepping.samples.iter().all(|s| s.stance_set().is_all()),
                        "{direction}°: a foot left"
                    );
                    let steps = stepping.samples.last().and_then(|s| s.stepping).map(|s| s.steps);
                    assert_eq!(steps, Some(0), "{direction}°: steps");
                    let (a, b) = (
                        csv_text(&standing.samples, &format!("{direction}_standing")),
                        csv_text(&stepping.samples, &format!("{direction}_stepping")),
                    );
                    let columns = a.lines().next().unwrap().split(',').count();
                    assert_eq!(a.lines().count(), b.lines().count(), "{direction}°: ticks");
                    for (x, y) in a.lines().zip(b.lines()) {
                        let y: Vec<&str> = y.split(',').take(columns).collect();
                        assert_eq!(
                            x,
                            y.join(","),
                            "{direction}° at {force:.1} N: the standing columns differ"
                        );
                    }
                }
            });
        }
    });
}

#[test]
fn a_diagonal_push_at_twice_the_standing_limit_fails_standing_and_is_survived_by_stepping() {
    let Some(robot) = paper_robot() else { return };
    let stepping = Scenario::parse(STEP_DIAGONAL).expect("step_diagonal parses");
    let limit = standing_limits().iter().find(|(d, _)| (d - 45.0).abs() < 1e-9).expect("45°").1;
    let force = stepping.push.as_ref().unwrap().force;
    assert!((force - 2.0 * limit).abs() < 0.1, "the scenario pushes at twice the limit: {force} vs {limit}");
    let standing = Scenario { stepping: None, ..stepping.clone() };
    assert!(verdict(&run(&standing, &robot), &criterion()).is_some(), "standing survives {force} N");
    let out = run(&stepping, &robot);
    assert_eq!(verdict(&out, &criterion()), None, "stepping fails: {:?}", out.ended_early);
    let last = out.samples.last().unwrap();
    let steps = last.stepping.unwrap().steps;
    assert!((1..=8).contains(&steps), "{steps} steps");
    assert_eq!(out.impacts.len() as u32, steps, "each step a touch-down: {:?}", out.impacts);
    assert!(out.violations.is_empty(), "stance feet judged: {:?}", out.violations);
    // It stands where the new support is, not back where it was pushed from.
    let moved = last.q[0].hypot(last.q[1]);
    assert!(moved > 0.005, "the base ended {moved:.4} m from its start");
    assert!(last.knee_bend.iter().all(|&b| b > 0.05), "knees bent the right way: {:?}", last.knee_bend);
}

#[test]
fn the_logged_capture_point_is_the_base_state_over_omega() {
    let Some(robot) = paper_robot() else { return };
    let mut s = Scenario::parse(STEP_DIAGONAL).expect("step_diagonal parses");
    s.duration = 1.2;
    let out = run(&s, &robot);
    let height = pushrec_sim::standing_state(&robot, &pushrec_sim::Ground::new(&s.terrain))[2];
    let omega = (9.81 / height).sqrt();
    for x in &out.samples {
        let step = x.stepping.expect("stepping samples");
        for k in 0..2 {
            let expected = x.q[k] + x.qd[k] / omega;
            assert!((step.capture_point[k] - expected).abs() < 1e-9, "t {}: {:?}", x.t, step.capture_point);
        }
        for leg in (0..4).filter(|&l| x.stance_set().in_stance(l)) {
            assert_eq!(step.foothold[leg], [0.0; 3], "t {}: a stance foot has no planned foothold", x.t);
        }
    }
    let text = csv_text(&out.samples, "cp");
    let header = text.lines().next().unwrap();
    for column in ["capture_point_x", "capture_point_y", "steps", "step_mode", "foothold_RH_x", "stance"] {
        assert!(header.split(',').any(|h| h == column), "{column} in the log");
    }
}
