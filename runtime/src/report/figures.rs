//! The Fig. 6-style figures of one run.

use super::draw::{render, time_range, Figure, Panel, Trace, COLORS, GREY};
use super::{create_dir, push_interval, ReportError, JOINTS, LEGS};
use crate::record::Sample;
use std::path::Path;

/// File stems written by [`write_figures`] (each as `.png` and `.svg`).
pub const FIGURE_STEMS: [&str; 7] =
    ["fig_base", "fig_acc", "fig_stability", "fig_normal", "fig_tangential", "fig_torques", "fig_reach"];

/// Plotted base coordinates: index into q, name, unit.
const BASE_PLOTTED: [(usize, &str, &str); 3] = [(0, "x", "m"), (2, "z", "m"), (4, "pitch", "rad")];

/// Builds a figure's title, panels and panels per row from a run.
type PanelBuilder = fn(&[Sample]) -> (String, Vec<Panel>, usize);

/// Writes the six figures of Fig. 6 into `dir` (created if missing), PNG and
/// SVG: base pose, accelerations, stability margin, normal forces,
/// tangential forces and joint torques; and a seventh, each stance leg's
/// reach and knee bend. The push interval is shaded.
pub fn write_figures(samples: &[Sample], dir: &Path) -> Result<(), ReportError> {
    create_dir(dir)?;
    let builders: [PanelBuilder; 7] = [
        base_panels,
        acc_panels,
        stability_panels,
        normal_panels,
        tangential_panels,
        torque_panels,
        reach_panels,
    ];
    for (stem, build) in FIGURE_STEMS.iter().zip(builders) {
        let stem = dir.join(stem);
        let (first, last) = match (samples.first(), samples.last()) {
            (Some(f), Some(l)) => (f, l),
            _ => return Err(ReportError::empty(&super::draw::with_ext(&stem, "png"))),
        };
        let (title, panels, cols) = build(samples);
        let fig = Figure {
            title,
            x_label: "time t (s)".into(),
            x_range: time_range(first.t, last.t),
            panels,
            cols,
            shade: push_interval(samples),
        };
        render(&fig, &stem)?;
    }
    Ok(())
}

/// Points `(t, f(sample))`.
pub(crate) fn series(samples: &[Sample], f: impl Fn(&Sample) -> f64) -> Vec<(f64, f64)> {
    samples.iter().map(|s| (s.t, f(s))).collect()
}

fn base_panels(samples: &[Sample]) -> (String, Vec<Panel>, usize) {
    let panels = BASE_PLOTTED
        .iter()
        .map(|&(i, name, unit)| {
            let traces = vec![
                Trace::new(name, COLORS[0], false, series(samples, |s| s.q[i])),
                Trace::new(format!("{name} desired"), GREY, true, series(samples, |s| s.base_desired[i])),
            ];
            Panel::new(format!("Base {name}"), format!("{name} ({unit})"), traces)
        })
        .collect();
    ("(a) Base position and pitch against desired".into(), panels, 1)
}

fn acc_panels(samples: &[Sample]) -> (String, Vec<Panel>, usize) {
    let panels = BASE_PLOTTED
        .iter()
        .map(|&(i, name, unit)| {
            let traces = vec![
                Trace::new("desired", GREY, true, series(samples, |s| s.acc_desired[i])),
                Trace::new("admissible", COLORS[0], false, series(samples, |s| s.acc_admissible[i])),
            ];
            Panel::new(format!("Base acceleration {name}"), format!("{name}'' ({unit}/s²)"), traces)
        })
        .collect();
    ("(b) Desired and admissible base accelerations".into(), panels, 1)
}

fn stability_panels(samples: &[Sample]) -> (String, Vec<Panel>, usize) {
    let traces =
        vec![Trace::new("min edge moment", COLORS[0], false, series(samples, |s| s.min_edge_moment()))];
    let mut panel = Panel::new("Minimum tumbling moment over all support edges", "moment (N·m)", traces);
    panel.zero_line = true;
    ("(c) Stability margin".into(), vec![panel], 1)
}

fn normal_panels(samples: &[Sample]) -> (String, Vec<Panel>, usize) {
    let group = |title: &str, legs: [usize; 2]| {
        let traces = legs
            .iter()
            .flat_map(|&l| {
                [
                    Trace::new(
                        format!("{} true", LEGS[l]),
                        COLORS[l],
                        false,
                        series(samples, |s| s.force_true_local[l][2]),
                    ),
                    Trace::new(
                        format!("{} predicted", LEGS[l]),
                        COLORS[l],
                        true,
                        series(samples, |s| s.force_predicted_local[l][2]),
                    ),
                ]
            })
            .collect();
        let mut p = Panel::new(title, "f_n (N)", traces);
        p.zero_line = true;
        p
    };
    let panels = vec![group("Front legs (LF, RF)", [0, 3]), group("Hind legs (LH, RH)", [1, 2])];
    ("(d) Normal contact forces (solid: true, dashed: predicted)".into(), panels, 1)
}

fn tangential_panels(samples: &[Sample]) -> (String, Vec<Panel>, usize) {
    let panel = |l: usize| {
        let limit = move |s: &Sample| s.mu * s.force_true_local[l][2];
        let traces = vec![
            Trace::new("f_t1 true", COLORS[0], false, series(samples, |s| s.force_true_local[l][0])),
            Trace::new("f_t1 predicted", COLORS[0], true, series(samples, |s| s.force_predicted_local[l][0])),
            Trace::new("f_t2 true", COLORS[2], false, series(samples, |s| s.force_true_local[l][1])),
            Trace::new("f_t2 predicted", COLORS[2], true, series(samples, |s| s.force_predicted_local[l][1])),
            Trace::new("±μ f_n (true)", COLORS[3], false, series(samples, limit)),
            Trace::new("", COLORS[3], false, series(samples, |s| -limit(s))).unlabelled(),
        ];
        Panel::new(format!("Leg {} ({})", l + 1, LEGS[l]), "tangential force (N)", traces)
    };
    ("(e) Tangential contact forces and slip limits".into(), (0..4).map(panel).collect(), 2)
}

fn torque_panels(samples: &[Sample]) -> (String, Vec<Panel>, usize) {
    let panel = |j: usize| {
        let limit = move |s: &Sample| (0..4).map(|l| s.tau_limit[3 * l + j]).fold(f64::INFINITY, f64::min);
        let mut traces: Vec<Trace> = (0..4)
            .map(|l| Trace::new(LEGS[l], COLORS[l], false, series(samples, |s| s.tau[3 * l + j])))
            .collect();
        traces.push(Trace::new("±limit", GREY, true, series(samples, limit)));
        traces.push(Trace::new("", GREY, true, series(samples, |s| -limit(s))).unlabelled());
        Panel::new(format!("{} joints", JOINTS[j]), "torque (N·m)", traces)
    };
    ("(f) Joint torques against their limits".into(), (0..3).map(panel).collect(), 1)
}

fn reach_panels(samples: &[Sample]) -> (String, Vec<Panel>, usize) {
    let per_leg = |f: fn(&Sample, usize) -> f64| -> Vec<Trace> {
        (0..4).map(|l| Trace::new(LEGS[l], COLORS[l], false, series(samples, move |s| f(s, l)))).collect()
    };
    let mut reach = per_leg(|s, l| s.leg_reach[l]);
    reach.push(Trace::new("full extension", GREY, true, series(samples, |_| 1.0)));
    let mut bend = Panel::new(
        "Knee bend from straight (negative: bent the wrong way)",
        "bend (rad)",
        per_leg(|s, l| s.knee_bend[l]),
    );
    bend.zero_line = true;
    let panels =
        vec![Panel::new("Hip–foot distance over the leg's full extension", "d / d_max", reach), bend];
    ("(g) The stance legs' reach and knee bend".into(), panels, 1)
}
