//! The CSV time series: one row per control tick, every quantity the paper
//! plots, deterministic, lossless formatting (`{:e}`: the shortest
//! text that reads back to the same f64), no wall-clock time.

use super::{ReportError, BASE, EDGES, JOINTS, LEGS};
use crate::record::Sample;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

const FORCE_AXES: [&str; 3] = ["t1", "t2", "n"];
const PUSH_AXES: [&str; 3] = ["x", "y", "z"];

/// The column names of [`write_csv`], in order.
///
/// Base pose `x..yaw` (m, rad, world), desired pose `<c>_d`, accelerations
/// `acc_desired_<c>` / `acc_admissible_<c>` (m/s², rad/s²), joint torques
/// `tau_<leg>_<joint>` and limits `tau_limit_<leg>_<joint>` (N·m), contact
/// forces `f_true_<leg>_{t1,t2,n}` / `f_pred_<leg>_{t1,t2,n}` (N, contact
/// frame), `mu`, edge moments `edge_<ij>` and `min_edge_moment` (N·m),
/// `push_{x,y,z}` (N, world), each leg's hip–foot distance over its full
/// extension `reach_<leg>` (1 = straight) and knee bend `knee_bend_<leg>` (rad,
/// positive the way the stance bends it), `qp_iterations`, `fallback` (0/1).
///
/// A run in which a foot leaves the ground has more columns ([`FEET_COLUMNS`]
/// after these), and its `edge_<ij>` columns hold the moments of the tick's
/// support edges in the conventions' order (`support_edges` names them; with
/// three feet the fourth is 0).
pub fn csv_header() -> Vec<String> {
    let mut h = vec!["t".to_string()];
    h.extend(BASE.iter().map(|c| c.to_string()));
    h.extend(BASE.iter().map(|c| format!("{c}_d")));
    h.extend(BASE.iter().map(|c| format!("acc_desired_{c}")));
    h.extend(BASE.iter().map(|c| format!("acc_admissible_{c}")));
    h.extend(leg_joint_names("tau"));
    h.extend(leg_joint_names("tau_limit"));
    h.extend(force_names("f_true"));
    h.extend(force_names("f_pred"));
    h.push("mu".into());
    h.extend(EDGES.iter().map(|e| format!("edge_{e}")));
    h.push("min_edge_moment".into());
    h.extend(PUSH_AXES.iter().map(|a| format!("push_{a}")));
    h.extend(LEGS.iter().map(|l| format!("reach_{l}")));
    h.extend(LEGS.iter().map(|l| format!("knee_bend_{l}")));
    h.push("qp_iterations".into());
    h.push("fallback".into());
    h
}

/// The columns a run with a swing foot adds: `stance` (legs on the ground,
/// e.g. `123`), `support_edges` (e.g. `31 23 12`), then per leg `swing_<leg>`
/// (0/1), the swing target `swing_target_<leg>_{x,y,z}` (m, world; 0 in
/// stance) and the touch-down impulse `impulse_<leg>_{x,y,z}` (N·s, world; 0
/// but in the tick whose period held the touch-down).
pub fn feet_header() -> Vec<String> {
    let mut h = vec!["stance".to_string(), "support_edges".to_string()];
    h.extend(LEGS.iter().map(|l| format!("swing_{l}")));
    for prefix in ["swing_target", "impulse"] {
        h.extend(LEGS.iter().flat_map(|l| PUSH_AXES.iter().map(move |a| format!("{prefix}_{l}_{a}"))));
    }
    h
}

/// How many columns [`feet_header`] adds.
pub const FEET_COLUMNS: usize = 2 + 4 + 24;

/// The columns a run with the step supervisor adds after [`feet_header`]'s
/// (which it always has): the capture point `capture_point_{x,y}` (m, world),
/// the steps completed `steps`, the supervisor's `step_mode` (`standing`,
/// `shifting`, `swinging`) and each leg's planned foothold while it swings
/// `foothold_<leg>_{x,y,z}` (m, world; else 0).
pub fn stepping_header() -> Vec<String> {
    let mut h =
        vec!["capture_point_x".to_string(), "capture_point_y".into(), "steps".into(), "step_mode".into()];
    h.extend(LEGS.iter().flat_map(|l| PUSH_AXES.iter().map(move |a| format!("foothold_{l}_{a}"))));
    h
}

fn leg_joint_names(prefix: &str) -> Vec<String> {
    LEGS.iter().flat_map(|l| JOINTS.iter().map(move |j| format!("{prefix}_{l}_{j}"))).collect()
}

fn force_names(prefix: &str) -> Vec<String> {
    LEGS.iter().flat_map(|l| FORCE_AXES.iter().map(move |a| format!("{prefix}_{l}_{a}"))).collect()
}

/// Writes the time series of `samples` to `path` (header row, then one row
/// per sample; columns as [`csv_header`]). The same samples always give a
/// byte-identical file. An empty run is an error.
pub fn write_csv(samples: &[Sample], path: &Path) -> Result<(), ReportError> {
    if samples.is_empty() {
        return Err(ReportError::empty(path));
    }
    let with_stepping = samples.iter().any(|s| s.stepping.is_some());
    let with_feet = with_stepping || samples.iter().any(|s| !s.stance_set().is_all());
    let mut header = csv_header();
    if with_feet {
        header.extend(feet_header());
    }
    if with_stepping {
        header.extend(stepping_header());
    }
    let mut text = header.join(",");
    text.push('\n');
    for s in samples {
        push_row(&mut text, s, with_feet);
        if with_stepping {
            push_stepping(&mut text, s);
        }
        text.push('\n');
    }
    let mut file = std::fs::File::create(path).map_err(|e| ReportError::io(path, e))?;
    file.write_all(text.as_bytes()).map_err(|e| ReportError::io(path, e))
}

fn push_row(out: &mut String, s: &Sample, with_feet: bool) {
    let mut values: Vec<f64> = Vec::with_capacity(120);
    values.push(s.t);
    values.extend_from_slice(&s.q[..6]);
    values.extend_from_slice(&s.base_desired);
    values.extend_from_slice(&s.acc_desired);
    values.extend_from_slice(&s.acc_admissible);
    values.extend_from_slice(&s.tau);
    values.extend_from_slice(&s.tau_limit);
    values.extend(s.force_true_local.iter().flatten());
    values.extend(s.force_predicted_local.iter().flatten());
    values.push(s.mu);
    values.extend_from_slice(&s.edge_moments);
    values.push(s.min_edge_moment());
    values.extend_from_slice(&s.push);
    values.extend_from_slice(&s.leg_reach);
    values.extend_from_slice(&s.knee_bend);
    for v in values {
        // Writing into a String cannot fail.
        let _ = write!(out, "{v:e},");
    }
    let _ = write!(out, "{},{}", s.qp_iterations, u8::from(s.fallback));
    if with_feet {
        let _ = write!(out, ",{},{}", s.stance_set(), s.edge_names().join(" "));
        for l in 0..4 {
            let _ = write!(out, ",{}", u8::from(!s.stance_set().in_stance(l)));
        }
        for v in s.swing_target.iter().chain(&s.impulse).flatten() {
            let _ = write!(out, ",{v:e}");
        }
    }
}

fn push_stepping(out: &mut String, s: &Sample) {
    let step = s.stepping.unwrap_or_default();
    let [x, y] = step.capture_point;
    let _ = write!(out, ",{x:e},{y:e},{},{}", step.steps, step.mode);
    for v in step.foothold.iter().flatten() {
        let _ = write!(out, ",{v:e}");
    }
}
