//! A stepping run's figures: the top view (`<stem>_top`: the support polygon
//! at each change of the stance set, each step's planned foothold and where the
//! foot touched down, the base's path and the capture point's) and the time
//! plots (`<stem>`: base x and y against the target with the capture point,
//! each foot's phase, the least edge moment of the support), the push shaded.

use super::draw::{draw_error, render, time_range, with_ext, Figure, Panel, Trace, COLORS, GREY};
use super::figures::series;
use super::ReportError;
use crate::record::Sample;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Colour of the capture point's path.
const CAPTURE: RGBColor = RGBColor(230, 120, 0);

/// One step: the leg, its planned foothold and where it touched down (x–y, m).
struct StepMark {
    leg: usize,
    planned: [f64; 2],
    landed: Option<[f64; 2]>,
}

/// Plots a stepping run to `<stem>.png/.svg` (time plots) and `<stem>_top.png/.svg`
/// (top view). A run without stepping samples is an error.
pub fn plot_steps(samples: &[Sample], stem: &Path) -> Result<(), ReportError> {
    let png = with_ext(stem, "png");
    if samples.is_empty() || samples.iter().all(|s| s.stepping.is_none()) {
        return Err(ReportError::Invalid { file: png, message: "no stepping samples in this run".into() });
    }
    render(&time_figure(samples), stem)?;
    let mut top = stem.as_os_str().to_owned();
    top.push("_top");
    let top = Path::new(&top);
    let steps = step_marks(samples);
    let top_png = with_ext(top, "png");
    let size = (900, 820);
    draw_top(BitMapBackend::new(&top_png, size).into_drawing_area(), samples, &steps)
        .map_err(draw_error(&top_png))?;
    let top_svg = with_ext(top, "svg");
    draw_top(SVGBackend::new(&top_svg, size).into_drawing_area(), samples, &steps)
        .map_err(draw_error(&top_svg))
}

fn time_figure(samples: &[Sample]) -> Figure {
    let capture = |k: usize| move |s: &Sample| s.stepping.map_or(f64::NAN, |x| x.capture_point[k]);
    let axis = |k: usize, name: &str| {
        Panel::new(
            format!("Base {name} against its target, and the capture point"),
            format!("{name} (m)"),
            vec![
                Trace::new("base", COLORS[0], false, series(samples, |s: &Sample| s.q[k])),
                Trace::new("target", GREY, true, series(samples, |s: &Sample| s.base_desired[k])),
                Trace::new("capture point", CAPTURE, true, series(samples, capture(k))),
            ],
        )
    };
    let phases = (0..4)
        .map(|l| {
            let points =
                series(samples, |s: &Sample| l as f64 + if s.stance_set().in_stance(l) { 0.0 } else { 0.7 });
            Trace::new(format!("{} (up: swing)", super::LEGS[l]), COLORS[l], false, points)
        })
        .collect();
    let (t0, t1) = (samples[0].t, samples[samples.len() - 1].t);
    Figure {
        title: format!(
            "Stepping: {} step(s)",
            samples.last().and_then(|s| s.stepping).map_or(0, |x| x.steps)
        ),
        x_label: "time t (s)".into(),
        x_range: time_range(t0, t1),
        panels: vec![
            axis(0, "x"),
            axis(1, "y"),
            Panel::new("Each foot's phase", "leg (0 LF … 3 RF)", phases),
            Panel::new(
                "Least edge moment of the tick's support",
                "M_e (N·m)",
                vec![Trace::new(
                    "min edge",
                    COLORS[0],
                    false,
                    series(samples, |s: &Sample| s.min_edge_moment()),
                )],
            ),
        ],
        cols: 1,
        shade: super::push_interval(samples),
    }
}

/// Each swing's planned foothold (from its first tick) and the foot's point at its first tick down again.
fn step_marks(samples: &[Sample]) -> Vec<StepMark> {
    let mut marks: Vec<StepMark> = vec![];
    for pair in samples.windows(2) {
        let (before, now) = (&pair[0], &pair[1]);
        for leg in 0..4 {
            let (was_down, is_down) = (before.stance_set().in_stance(leg), now.stance_set().in_stance(leg));
            if was_down && !is_down {
                let at = now.stepping.map_or([0.0; 3], |x| x.foothold[leg]);
                marks.push(StepMark { leg, planned: [at[0], at[1]], landed: None });
            } else if !was_down && is_down {
                if let Some(mark) = marks.iter_mut().rev().find(|m| m.leg == leg && m.landed.is_none()) {
                    mark.landed = Some([now.feet[leg][0], now.feet[leg][1]]);
                }
            }
        }
    }
    marks
}

/// The support polygons at the first tick and at each change of the stance set.
fn supports(samples: &[Sample]) -> Vec<Vec<(f64, f64)>> {
    let changed = samples.windows(2).filter(|p| p[0].stance != p[1].stance).map(|p| &p[1]);
    std::iter::once(&samples[0])
        .chain(changed)
        .map(|s| {
            let mut corners: Vec<(f64, f64)> =
                (0..4).filter(|&l| s.stance[l]).map(|l| (s.feet[l][0], s.feet[l][1])).collect();
            corners.push(corners[0]);
            corners
        })
        .collect()
}

/// A square range holding every point, padded.
fn square_range(points: impl Iterator<Item = (f64, f64)>) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (x, y) in points.filter(|(x, y)| x.is_finite() && y.is_finite()) {
        (lo[0], lo[1], hi[0], hi[1]) = (lo[0].min(x), lo[1].min(y), hi[0].max(x), hi[1].max(y));
    }
    let half = 0.55 * (hi[0] - lo[0]).max(hi[1] - lo[1]).max(0.1);
    let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    ((centre[0] - half)..(centre[0] + half), (centre[1] - half)..(centre[1] + half))
}

fn draw_top<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    samples: &[Sample],
    steps: &[StepMark],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let polygons = supports(samples);
    let base: Vec<(f64, f64)> = samples.iter().map(|s| (s.q[0], s.q[1])).collect();
    let capture: Vec<(f64, f64)> =
        samples.iter().filter_map(|s| s.stepping.map(|x| (x.capture_point[0], x.capture_point[1]))).collect();
    let marks = steps.iter().flat_map(|m| std::iter::once((m.planned[0], m.planned[1])));
    let all = polygons.iter().flatten().copied().chain(base.iter().copied()).chain(capture.iter().copied());
    let (xr, yr) = square_range(all.chain(marks));
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Top view: supports, footholds (× planned, ● landed), base and capture point",
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(xr, yr)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    let count = polygons.len().max(2) as f64;
    for (k, polygon) in polygons.iter().enumerate() {
        let shade = (200.0 - 150.0 * k as f64 / (count - 1.0)) as u8;
        let style = RGBColor(shade, shade, shade).stroke_width(if k == 0 { 2 } else { 1 });
        chart.draw_series(std::iter::once(PathElement::new(polygon.clone(), style))).map_err(e)?;
    }
    let base_series = chart.draw_series(LineSeries::new(base, BLACK.stroke_width(2))).map_err(e)?;
    base_series.label("base").legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    let cp = chart.draw_series(DashedLineSeries::new(capture, 6, 4, CAPTURE.stroke_width(2))).map_err(e)?;
    cp.label("capture point")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], CAPTURE.stroke_width(2)));
    for m in steps {
        let color = COLORS[m.leg];
        chart
            .draw_series(std::iter::once(Cross::new((m.planned[0], m.planned[1]), 7, color.stroke_width(2))))
            .map_err(e)?;
        if let Some(p) = m.landed {
            chart.draw_series(std::iter::once(Circle::new((p[0], p[1]), 5, color.filled()))).map_err(e)?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(GREY)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)
}
