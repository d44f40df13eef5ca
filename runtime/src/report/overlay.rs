//! Several runs' base x, z and pitch over each other (torque laws, gain sets,
//! full vs ZMP stability).

use super::draw::{render, time_range, with_ext, Figure, Panel, Trace, COLORS, GREY};
use super::figures::series;
use super::{push_interval, ReportError};
use crate::record::Sample;
use plotters::style::RGBColor;
use std::path::Path;

/// Colours of runs beyond the four of `COLORS`.
const MORE: [RGBColor; 4] =
    [RGBColor(148, 103, 189), RGBColor(140, 86, 75), RGBColor(227, 119, 194), RGBColor(23, 190, 207)];

/// Plots base x (m), z (m) and pitch (rad) of each `(label, samples)` run in
/// three stacked panels, with the first run's desired values dashed and its
/// push shaded, to `<path_stem>.png` and `<path_stem>.svg`. No runs, or a
/// run without samples, is an error.
pub fn plot_overlay(runs: &[(&str, &[Sample])], path_stem: &Path) -> Result<(), ReportError> {
    overlay_of(runs, &[(0, "x", "m"), (2, "z", "m"), (4, "pitch", "rad")], false, path_stem)
}

/// The same for a sideways push: base y and roll against their targets, and
/// each run's least edge moment (of the stability model it used).
pub fn plot_overlay_lateral(runs: &[(&str, &[Sample])], path_stem: &Path) -> Result<(), ReportError> {
    overlay_of(runs, &[(1, "y", "m"), (3, "roll", "rad")], true, path_stem)
}

/// Base coordinates `axes` (index into q, name, unit) of `runs`, one panel
/// each, and (if `edge_moments`) a panel of each run's least edge moment.
fn overlay_of(
    runs: &[(&str, &[Sample])],
    axes: &[(usize, &str, &str)],
    edge_moments: bool,
    path_stem: &Path,
) -> Result<(), ReportError> {
    let png = with_ext(path_stem, "png");
    let first = runs.first().ok_or_else(|| ReportError::empty(&png))?.1;
    if runs.iter().any(|(_, s)| s.is_empty()) {
        return Err(ReportError::empty(&png));
    }
    let t0 = runs.iter().map(|(_, s)| s[0].t).fold(f64::INFINITY, f64::min);
    let t1 = runs.iter().map(|(_, s)| s[s.len() - 1].t).fold(f64::NEG_INFINITY, f64::max);
    let mut panels: Vec<Panel> =
        axes.iter().map(|&(i, name, unit)| overlay_panel(runs, first, i, name, unit)).collect();
    if edge_moments {
        panels.push(edge_moment_panel(runs));
    }
    let labels: Vec<&str> = runs.iter().map(|(l, _)| *l).collect();
    let fig = Figure {
        title: format!("Base motion: {}", labels.join(" vs ")),
        x_label: "time t (s)".into(),
        x_range: time_range(t0, t1),
        panels,
        cols: 1,
        shade: push_interval(first),
    };
    render(&fig, path_stem)
}

fn edge_moment_panel(runs: &[(&str, &[Sample])]) -> Panel {
    let color = |k: usize| if k < 4 { COLORS[k] } else { MORE[(k - 4) % MORE.len()] };
    let traces = runs
        .iter()
        .enumerate()
        .map(|(k, (label, samples))| {
            Trace::new(*label, color(k), false, series(samples, |s| s.min_edge_moment()))
        })
        .collect();
    Panel::new("Least edge moment of the run's own model".to_string(), "M_e (N·m)".to_string(), traces)
}

fn overlay_panel(runs: &[(&str, &[Sample])], first: &[Sample], i: usize, name: &str, unit: &str) -> Panel {
    let color = |k: usize| if k < 4 { COLORS[k] } else { MORE[(k - 4) % MORE.len()] };
    let mut traces: Vec<Trace> = runs
        .iter()
        .enumerate()
        .map(|(k, (label, samples))| Trace::new(*label, color(k), false, series(samples, |s| s.q[i])))
        .collect();
    traces.push(Trace::new("desired", GREY, true, series(first, |s| s.base_desired[i])));
    Panel::new(format!("Base {name}"), format!("{name} ({unit})"), traces)
}
