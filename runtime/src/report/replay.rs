//! `replay.html`: one self-contained page that plays a run (or two, overlaid)
//! back in 3D, offline. It holds three.js (pinned in `replay/package.json`,
//! vendored in `runtime/assets/replay/`), the page's script, the robot's
//! joint tree and shapes, and the run's frames as JSON. The page does forward
//! kinematics from `q` itself, which keeps the file small.
//!
//! The page exposes `window.replay` for tests: `seek(t)`, `basePose()`
//! (x, y, z, roll, pitch, yaw of the drawn base, from its own kinematics),
//! `footPositions()`, `support()` (the frame's support edges), `footLabels()`,
//! `time()` and `ready`.

use super::{ReportError, Tolerance, LEGS};
use crate::record::Sample;
use pushrec_codegen::geometry::{body_shapes, Shape, ShapeKind, ShapeSource};
use pushrec_codegen::model::{JointMotion, EDGES};
use pushrec_codegen::spatial::Transform;
use pushrec_codegen::Robot;
use serde_json::{json, Value};
use std::path::Path;

/// three.js 0.170.0, `build/three.module.min.js` (MIT, header kept).
const THREE_JS: &str = include_str!("../../assets/replay/three.module.min.js");
/// The page's script (an ES module that receives three.js as `THREE`).
const APP_JS: &str = include_str!("../../assets/replay/replay.js");
/// The page around it, with the placeholders `{{TITLE}}`, `{{STYLE}}`,
/// `{{THREE}}`, `{{DATA}}` and `{{APP}}`.
const PAGE_HTML: &str = include_str!("../../assets/replay/replay.html");
/// The page's style sheet.
const STYLE_CSS: &str = include_str!("../../assets/replay/replay.css");

/// Frames per second of the embedded playback data (every k-th tick).
pub const REPLAY_RATE_HZ: f64 = 200.0;

/// One run to replay.
pub struct ReplayRun<'a> {
    /// Name shown in the legend, e.g. `paper`.
    pub label: String,
    /// The run's samples, one per control tick, in time order.
    pub samples: &'a [Sample],
    /// Point where the push acts, base frame, m.
    pub push_point: [f64; 3],
    /// How far short of full extension the controller keeps each leg, m: a
    /// leg closer than this to it is marked (`control.reach_margin`).
    pub reach_margin: f64,
}

/// The ground plane through the world origin.
pub struct ReplayGround {
    /// `flat`, `incline` or `soft`.
    pub kind: String,
    /// Contact frame, world: columns tangent 1, tangent 2 and the outward normal.
    pub frame: [[f64; 3]; 3],
    /// Friction coefficient μ of the ground.
    pub mu: f64,
}

/// Writes `path` (a `replay.html`) for `runs` of `robot` on `ground`; `title`
/// heads the page. Slip and lift-off are judged as the report judges them
/// (`tolerance.cone_slack`).
pub fn write_replay(
    runs: &[ReplayRun],
    robot: &Robot,
    ground: &ReplayGround,
    tolerance: &Tolerance,
    title: &str,
    path: &Path,
) -> Result<(), ReportError> {
    if runs.is_empty() || runs.iter().any(|r| r.samples.is_empty()) {
        return Err(ReportError::empty(path));
    }
    let invalid = |message: String| ReportError::Invalid { file: path.to_path_buf(), message };
    let urdf = std::fs::read_to_string(&robot.urdf_path)
        .map_err(|e| invalid(format!("cannot read {}: {e}", robot.urdf_path.display())))?;
    let shapes = body_shapes(&robot.model, &urdf, &robot.urdf_path).map_err(|e| invalid(e.to_string()))?;
    let data = json!({
        "title": title,
        "robot": robot_json(robot, &shapes),
        "ground": {"kind": ground.kind, "frame": ground.frame, "mu": ground.mu},
        "legs": LEGS,
        "edges": EDGES.iter().map(|&(i, j)| [j, i]).collect::<Vec<_>>(),
        "edge_names": super::EDGES,
        "runs": runs.iter().map(|r| run_json(r, robot, tolerance.cone_slack)).collect::<Vec<_>>(),
    });
    let page = page(title, &data);
    std::fs::write(path, page).map_err(|e| ReportError::io(path, e))
}

/// The page text around `data`.
fn page(title: &str, data: &Value) -> String {
    // `<` escaped inside JSON and the title keeps `</script>` out of the data.
    let data = data.to_string().replace('<', "\\u003c");
    let title = title.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
    fill(
        PAGE_HTML,
        &[("TITLE", &title), ("STYLE", STYLE_CSS), ("DATA", &data), ("APP", APP_JS), ("THREE", THREE_JS)],
    )
}

/// `template` with each `{{NAME}}` replaced by its value, in one pass (so a
/// value is never searched for placeholders itself).
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut out = String::with_capacity(template.len() + values.iter().map(|(_, v)| v.len()).sum::<usize>());
    let mut rest = template;
    while let Some(start) = rest.find("{{") {
        let name_end = rest[start..].find("}}").map(|e| start + e);
        let value = name_end.and_then(|e| values.iter().find(|(n, _)| *n == &rest[start + 2..e]));
        match (name_end, value) {
            (Some(e), Some((_, v))) => {
                out.push_str(&rest[..start]);
                out.push_str(v);
                rest = &rest[e + 2..];
            }
            _ => {
                out.push_str(&rest[..start + 2]);
                rest = &rest[start + 2..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// The joint tree, the shapes and the feet.
fn robot_json(robot: &Robot, shapes: &[Vec<Shape>]) -> Value {
    let bodies: Vec<Value> = robot
        .model
        .bodies
        .iter()
        .zip(shapes)
        .map(|(b, s)| {
            let (kind, axis) = match b.motion {
                JointMotion::Revolute { axis } => ("revolute", axis),
                JointMotion::Prismatic { axis } => ("prismatic", axis),
            };
            json!({
                "name": b.name, "parent": b.parent, "placement": transform_json(&b.placement),
                "joint": kind, "axis": axis, "v": b.v_index,
                "shapes": s.iter().map(shape_json).collect::<Vec<_>>(),
            })
        })
        .collect();
    let feet: Vec<Value> =
        robot.model.feet.iter().map(|f| json!({"name": f.name, "body": f.body, "point": f.point})).collect();
    json!({"name": robot.name, "bodies": bodies, "feet": feet})
}

fn transform_json(t: &Transform) -> Value {
    json!({"rotation": t.rotation, "translation": t.translation})
}

fn shape_json(s: &Shape) -> Value {
    let source = match s.source {
        ShapeSource::Visual => "visual",
        ShapeSource::Collision => "collision",
        ShapeSource::Inertia => "inertia",
    };
    let kind = match s.kind {
        ShapeKind::Box { size } => json!({"type": "box", "size": size}),
        ShapeKind::Cylinder { radius, length } => {
            json!({"type": "cylinder", "radius": radius, "length": length})
        }
        ShapeKind::Sphere { radius } => json!({"type": "sphere", "radius": radius}),
    };
    json!({"kind": kind, "pose": transform_json(&s.pose), "source": source})
}

/// A run's frames at [`REPLAY_RATE_HZ`], column by column, rounded to what
/// the eye (and the browser test's tolerance) needs. Each foot's flags: 1
/// slip, 2 lift-off (as the report judges the true force), 4 its leg within
/// the reach margin of full extension, 8 its knee straight or bent the wrong
/// way, 16 in the air (swing), 32 it touched down since the last frame. A run
/// in which a foot leaves the ground also gives each frame's support edges
/// (`support`, `[from, to]` legs, in [`Sample::edge_names`] order), their
/// names, the swing targets and the touch-down impulses (N·s, world); a
/// stepping run also its capture point (x, y), each swinging leg's planned
/// foothold (12, 0 for a stance foot) and the steps so far.
fn run_json(run: &ReplayRun, robot: &Robot, slack: f64) -> Value {
    let reach = pushrec_codegen::reach::LegReach::of_legs(&robot.model);
    let near: [f64; 4] = std::array::from_fn(|l| 1.0 - run.reach_margin / reach[l].max_distance());
    let samples = run.samples;
    let dt = if samples.len() > 1 { (samples[1].t - samples[0].t).abs() } else { 1.0 };
    let stride = ((1.0 / REPLAY_RATE_HZ) / dt.max(1e-9)).round().max(1.0) as usize;
    let mut frames: Vec<&Sample> = samples.iter().step_by(stride).collect();
    if let Some(last) = samples.last().filter(|l| frames.last().is_some_and(|f| f.t != l.t)) {
        frames.push(last);
    }
    let col = |f: &dyn Fn(&Sample) -> Vec<f64>, decimals: usize| -> Value {
        frames.iter().map(|s| f(s).into_iter().map(|v| round(v, decimals)).collect::<Vec<_>>()).collect()
    };
    let flat = |a: &[[f64; 3]; 4]| a.iter().flatten().copied().collect::<Vec<_>>();
    let impulses = frame_impulses(samples, &frames);
    let flags: Vec<Vec<u8>> = frames
        .iter()
        .zip(&impulses)
        .map(|(s, impulse)| {
            s.force_true_local
                .iter()
                .enumerate()
                .map(|(l, f)| {
                    let swing = !s.stance_set().in_stance(l);
                    let v = pushrec_sim::judge_with_slack(f, s.mu, slack);
                    let (near, flipped) = (s.leg_reach[l] >= near[l], s.knee_bend[l] <= 0.0);
                    u8::from(v.slip && !swing)
                        | (u8::from(v.lift_off && !swing) << 1)
                        | (u8::from(near) << 2)
                        | (u8::from(flipped) << 3)
                        | (u8::from(swing) << 4)
                        | (u8::from(impulse[l] != [0.0; 3]) << 5)
                })
                .collect()
        })
        .collect();
    let mut data = json!({
        "label": run.label,
        "push_point": run.push_point,
        "t": frames.iter().map(|s| round(s.t, 6)).collect::<Vec<_>>(),
        "q": col(&|s| s.q.to_vec(), 6),
        "base_desired": col(&|s| s.base_desired.to_vec(), 6),
        "force_true": col(&|s| flat(&s.force_true), 2),
        "force_predicted": col(&|s| flat(&s.force_predicted), 2),
        "force_true_local": col(&|s| flat(&s.force_true_local), 2),
        "feet": col(&|s| flat(&s.feet), 5),
        "push": col(&|s| s.push.to_vec(), 2),
        "edge_moments": col(&|s| s.edge_moments.to_vec(), 2),
        "mu": col(&|s| vec![s.mu], 4),
        "flags": flags,
    });
    if samples.iter().any(|s| !s.stance_set().is_all()) {
        let support = |s: &&Sample| {
            let (edges, count) = s.stance_set().edges();
            edges[..count].iter().map(|&(i, j)| [j, i]).collect::<Vec<_>>()
        };
        data["support"] = json!(frames.iter().map(support).collect::<Vec<_>>());
        data["support_names"] = json!(frames.iter().map(|s| s.edge_names()).collect::<Vec<_>>());
        data["swing_target"] = col(&|s| flat(&s.swing_target), 4);
        let impulse_rows: Vec<Vec<f64>> =
            impulses.iter().map(|i| i.iter().flatten().map(|&v| round(v, 4)).collect()).collect();
        data["impulse"] = json!(impulse_rows);
    }
    if samples.iter().any(|s| s.stepping.is_some()) {
        let step = |s: &Sample| s.stepping.unwrap_or_default();
        data["capture_point"] = col(&|s| step(s).capture_point.to_vec(), 4);
        data["foothold"] = col(&|s| flat(&step(s).foothold), 4);
        data["steps"] = json!(frames.iter().map(|s| step(s).steps).collect::<Vec<_>>());
    }
    data
}

/// Each frame's touch-down impulses: a tick's impulse goes to the first frame at or after it.
fn frame_impulses(samples: &[Sample], frames: &[&Sample]) -> Vec<[[f64; 3]; 4]> {
    let mut out = vec![[[0.0; 3]; 4]; frames.len()];
    for s in samples.iter().filter(|s| s.impulse.iter().any(|i| *i != [0.0; 3])) {
        if let Some(f) = frames.iter().position(|f| f.t >= s.t).or(frames.len().checked_sub(1)) {
            for (o, i) in out[f].iter_mut().zip(&s.impulse) {
                *o = std::array::from_fn(|k| o[k] + i[k]);
            }
        }
    }
    out
}

/// `v` rounded to `decimals` places (printed as such in the JSON); non-finite
/// values become NaN (JSON null).
fn round(v: f64, decimals: usize) -> f64 {
    if v.is_finite() {
        format!("{v:.decimals$}").parse().unwrap_or(f64::NAN)
    } else {
        f64::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inlined_scripts_cannot_close_their_script_element() {
        for (name, text) in [("three.js", THREE_JS), ("replay.js", APP_JS)] {
            assert!(!text.to_ascii_lowercase().contains("</script"), "{name} contains </script");
        }
    }

    fn robot() -> Robot {
        let toml = Path::new(env!("CARGO_MANIFEST_DIR")).join("../robots/starleth18/robot.toml");
        Robot::load(&toml).expect("the paper's robot loads")
    }

    fn embedded_data(page: &str) -> Value {
        let start = page.find(r#"id="replay-data">"#).expect("data element") + r#"id="replay-data">"#.len();
        let end = start + page[start..].find("</script>").expect("end of data");
        serde_json::from_str(&page[start..end]).expect("the data is JSON")
    }

    #[test]
    fn page_embeds_frames_at_the_replay_rate_and_judges_the_cone() {
        let robot = robot();
        let samples: Vec<Sample> = (0..=100)
            .map(|k| {
                let mut s = Sample {
                    t: 0.001 * k as f64,
                    q: robot.stance_q([0.0, 0.0, 0.37, 0.0, 0.0, 0.0]),
                    mu: 0.25,
                    ..Sample::default()
                };
                s.q[0] = 1e-3 * k as f64;
                // Foot 1 pulls the ground tangentially beyond μ f_n from tick 50 on; foot 2 is off the ground.
                s.force_true_local = [
                    [0.0, 0.0, 100.0],
                    [if k >= 50 { 30.0 } else { 20.0 }, 0.0, 100.0],
                    [0.0, 0.0, 0.0],
                    [0.0, 0.0, 100.0],
                ];
                // Leg 4 (RF) comes within the 10 mm margin of its 420 mm reach from
                // tick 80 on; leg 1's knee is bent the wrong way at tick 100.
                s.leg_reach = [0.9, 0.9, 0.9, if k >= 80 { 1.0 - 0.009 / 0.42 } else { 1.0 - 0.011 / 0.42 }];
                s.knee_bend = [if k == 100 { -0.1 } else { 0.9 }, 0.9, 0.9, 0.9];
                s
            })
            .collect();
        let ground = ReplayGround { kind: "flat".into(), frame: Transform::IDENTITY.rotation, mu: 0.25 };
        let run =
            ReplayRun { label: "test".into(), samples: &samples, push_point: [0.0; 3], reach_margin: 0.01 };
        let path = std::env::temp_dir().join(format!("pushrec_replay_unit_{}.html", std::process::id()));
        write_replay(&[run], &robot, &ground, &Tolerance::default(), "unit", &path).expect("written");
        let data = embedded_data(&std::fs::read_to_string(&path).expect("readable"));
        std::fs::remove_file(&path).ok();
        let frames = &data["runs"][0];
        let t: Vec<f64> = frames["t"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert_eq!(t.len(), 21, "every 5th tick of 0..=100 at 1 kHz for 200 Hz");
        assert!(t.iter().enumerate().all(|(i, &ti)| (ti - 0.005 * i as f64).abs() < 1e-12));
        assert_eq!(frames["q"][10][0].as_f64(), Some(0.05));
        assert_eq!(frames["flags"][9], json!([0, 0, 2, 0]));
        assert_eq!(frames["flags"][10], json!([0, 1, 2, 0]));
        assert_eq!(frames["flags"][15], json!([0, 1, 2, 0]), "RF 11 mm short: outside the margin");
        assert_eq!(frames["flags"][16], json!([0, 1, 2, 4]), "RF 9 mm short: within the margin");
        assert_eq!(frames["flags"][20], json!([8, 1, 2, 4]), "LF's knee bent the wrong way");
        assert_eq!(data["robot"]["bodies"].as_array().unwrap().len(), robot.model.bodies.len());
    }

    #[test]
    fn an_empty_run_is_an_error() {
        let ground = ReplayGround { kind: "flat".into(), frame: Transform::IDENTITY.rotation, mu: 0.25 };
        let run = ReplayRun { label: "empty".into(), samples: &[], push_point: [0.0; 3], reach_margin: 0.01 };
        let err = write_replay(
            &[run],
            &robot(),
            &ground,
            &Tolerance::default(),
            "x",
            Path::new("/nonexistent/r.html"),
        );
        assert!(matches!(err, Err(ReportError::Empty { .. })));
    }

    #[test]
    fn data_and_title_are_escaped() {
        let page = page("a </script> b", &json!({"label": "</script><b>"}));
        assert_eq!(page.matches("</script>").count(), PAGE_HTML.matches("</script>").count());
    }
}
