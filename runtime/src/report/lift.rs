//! A foot lift's runs side by side (`fig_lift`): the base against its moving
//! target, the lifted foot's height against its target, the least edge moment
//! of each tick's support and the stance feet's friction use, the push shaded.

use super::draw::{render, time_range, with_ext, Figure, Panel, Trace, COLORS, GREY};
use super::figures::series;
use super::ReportError;
use crate::record::Sample;
use std::path::Path;

/// The leg that is in the air at some tick of `samples`.
pub fn lifted_leg(samples: &[Sample]) -> Option<usize> {
    (0..4).find(|&l| samples.iter().any(|s| !s.stance_set().in_stance(l)))
}

/// Plots `runs` (label, samples; the first run's targets dashed) to
/// `<path_stem>.png` and `.svg`. No runs, an empty run, or no lifted foot is an error.
pub fn plot_lift(runs: &[(&str, &[Sample])], path_stem: &Path) -> Result<(), ReportError> {
    let png = with_ext(path_stem, "png");
    let first = runs.first().ok_or_else(|| ReportError::empty(&png))?.1;
    if runs.iter().any(|(_, s)| s.is_empty()) {
        return Err(ReportError::empty(&png));
    }
    let leg = lifted_leg(first).ok_or_else(|| ReportError::Invalid {
        file: png.clone(),
        message: "no foot left the ground in this run".into(),
    })?;
    let swing: Vec<&Sample> = first.iter().filter(|s| !s.stance_set().in_stance(leg)).collect();
    let name = super::LEGS[leg];
    let per_run = |f: &dyn Fn(&Sample) -> f64| -> Vec<Trace> {
        runs.iter()
            .enumerate()
            .map(|(k, (label, s))| Trace::new(*label, COLORS[k % 4], false, series(s, f)))
            .collect()
    };
    let with_target = |mut traces: Vec<Trace>, target: &dyn Fn(&Sample) -> f64| {
        traces.push(Trace::new("target", GREY, true, series(first, target)));
        traces
    };
    let panels = vec![
        Panel::new(
            "Base x against its target",
            "x (m)",
            with_target(per_run(&|s| s.q[0]), &|s| s.base_desired[0]),
        ),
        Panel::new(
            "Base y against its target",
            "y (m)",
            with_target(per_run(&|s| s.q[1]), &|s| s.base_desired[1]),
        ),
        Panel::new(format!("{name} foot height against its target (in the air)"), "z (m)", {
            let mut traces = per_run(&|s| s.feet[leg][2]);
            let target = swing.iter().map(|s| (s.t, s.swing_target[leg][2])).collect();
            traces.push(Trace::new("target (in the air)", GREY, true, target));
            traces
        }),
        Panel::new("Least edge moment of the tick's support", "M_e (N·m)", per_run(&|s| s.min_edge_moment())),
        Panel::new(
            "Friction use of the stance feet (true forces)",
            "max |f_t| / f_n",
            per_run(&friction_use),
        ),
    ];
    let fig = Figure {
        title: format!(
            "{name} lifted (shaded), pushed on three feet, put down: {}",
            runs.iter().map(|r| r.0).collect::<Vec<_>>().join(" vs ")
        ),
        x_label: "time t (s)".into(),
        x_range: time_range(first[0].t, first[first.len() - 1].t),
        panels,
        cols: 1,
        shade: super::push_interval(first),
    };
    render(&fig, path_stem)
}

/// The largest `|f_t| / f_n` of the tick's stance feet (true forces; 0 where none is loaded).
pub fn friction_use(s: &Sample) -> f64 {
    (0..4)
        .filter(|&l| s.stance_set().in_stance(l) && s.force_true_local[l][2] > 0.0)
        .map(|l| {
            let f = s.force_true_local[l];
            f[0].hypot(f[1]) / f[2]
        })
        .fold(0.0, f64::max)
}
