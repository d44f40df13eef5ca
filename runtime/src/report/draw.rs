//! A small description of multi-panel time plots and its rendering to PNG and
//! SVG with plotters. Non-finite points break a line and flag its panel.

use super::ReportError;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Line colours: legs LF, LH, RH, RF (and general series 0..3).
pub(crate) const COLORS: [RGBColor; 4] =
    [RGBColor(31, 119, 180), RGBColor(255, 127, 14), RGBColor(44, 160, 44), RGBColor(214, 39, 40)];
/// Grey of references (desired values, limits).
pub(crate) const GREY: RGBColor = RGBColor(90, 90, 90);
/// Colour of the push shading.
const SHADE: RGBColor = RGBColor(255, 190, 110);
/// Note appended to the title of a panel with non-finite values.
pub(crate) const NON_FINITE_NOTE: &str = " [non-finite values omitted]";

/// One line of a panel.
pub(crate) struct Trace {
    /// Legend entry (None: not in the legend).
    pub label: Option<String>,
    /// Colour.
    pub color: RGBColor,
    /// Dashed instead of solid.
    pub dashed: bool,
    /// Points `(t, value)`.
    pub points: Vec<(f64, f64)>,
}

impl Trace {
    /// A labelled trace.
    pub fn new(label: impl Into<String>, color: RGBColor, dashed: bool, points: Vec<(f64, f64)>) -> Self {
        Trace { label: Some(label.into()), color, dashed, points }
    }

    /// The same trace without a legend entry.
    pub fn unlabelled(mut self) -> Self {
        self.label = None;
        self
    }
}

/// One chart of a figure.
pub(crate) struct Panel {
    /// Title.
    pub title: String,
    /// Y axis label with unit.
    pub y_label: String,
    /// The lines.
    pub traces: Vec<Trace>,
    /// Whether to draw the line y = 0.
    pub zero_line: bool,
}

impl Panel {
    /// A panel without a zero line.
    pub fn new(title: impl Into<String>, y_label: impl Into<String>, traces: Vec<Trace>) -> Self {
        Panel { title: title.into(), y_label: y_label.into(), traces, zero_line: false }
    }

    fn has_non_finite(&self) -> bool {
        self.traces.iter().flat_map(|t| &t.points).any(|(x, y)| !(x.is_finite() && y.is_finite()))
    }
}

/// A figure: panels on a grid sharing the x axis range.
pub(crate) struct Figure {
    /// Title over all panels.
    pub title: String,
    /// X axis label with unit.
    pub x_label: String,
    /// X range.
    pub x_range: Range<f64>,
    /// Panels, row-major.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub cols: usize,
    /// Interval to shade (the push), in x units.
    pub shade: Option<(f64, f64)>,
}

/// `stem` + `.ext` (keeps dots already in the stem).
pub(crate) fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Renders `fig` to `<stem>.png` and `<stem>.svg`.
pub(crate) fn render(fig: &Figure, stem: &Path) -> Result<(), ReportError> {
    let rows = fig.panels.len().div_ceil(fig.cols.max(1)).max(1) as u32;
    let size = ((560 + LEGEND_WIDTH) * fig.cols.max(1) as u32, 60 + 300 * rows);
    let png = with_ext(stem, "png");
    draw_figure(BitMapBackend::new(&png, size).into_drawing_area(), fig).map_err(draw_error(&png))?;
    let svg = with_ext(stem, "svg");
    draw_figure(SVGBackend::new(&svg, size).into_drawing_area(), fig).map_err(draw_error(&svg))
}

/// Maps a plotters message to [`ReportError::Draw`] for `file`.
pub(crate) fn draw_error(file: &Path) -> impl Fn(String) -> ReportError + '_ {
    move |message| ReportError::Draw { file: file.to_path_buf(), message }
}

/// Draws a figure onto a drawing area (any backend) and presents it.
pub(crate) fn draw_figure<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    fig: &Figure,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let body = root.titled(&fig.title, ("sans-serif", 24)).map_err(|e| e.to_string())?;
    let rows = fig.panels.len().div_ceil(fig.cols.max(1)).max(1);
    let areas = body.split_evenly((rows, fig.cols.max(1)));
    for (panel, area) in fig.panels.iter().zip(&areas) {
        draw_panel(area, panel, fig).map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Width of the legend column right of each chart, pixels.
const LEGEND_WIDTH: u32 = 150;

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    fig: &Figure,
) -> DrawResult<DB> {
    let (w, _) = area.dim_in_pixel();
    let (plot_area, legend_area) = area.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
    let y = y_range(panel);
    let title = if panel.has_non_finite() {
        format!("{}{NON_FINITE_NOTE}", panel.title)
    } else {
        panel.title.clone()
    };
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(title, ("sans-serif", 17))
        .margin(8)
        .x_label_area_size(38)
        .y_label_area_size(70)
        .build_cartesian_2d(fig.x_range.clone(), y.clone())?;
    chart
        .configure_mesh()
        .x_desc(fig.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .light_line_style(RGBColor(246, 246, 246))
        .label_style(("sans-serif", 13))
        .draw()?;
    if let Some((a, b)) = fig.shade {
        let rect = Rectangle::new([(a, y.start), (b, y.end)], SHADE.mix(0.35).filled());
        chart.draw_series(std::iter::once(rect))?;
    }
    if panel.zero_line {
        let (x0, x1) = (fig.x_range.start, fig.x_range.end);
        chart.draw_series(LineSeries::new([(x0, 0.0), (x1, 0.0)], BLACK.stroke_width(1)))?;
    }
    for trace in &panel.traces {
        draw_trace(&mut chart, trace)?;
    }
    draw_legend(&legend_area, panel, fig.shade.is_some())
}

type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn draw_trace<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, trace: &Trace) -> DrawResult<DB> {
    let style = trace.color.stroke_width(2);
    for seg in finite_segments(&trace.points) {
        if trace.dashed {
            chart.draw_series(DashedLineSeries::new(seg, 6, 4, style))?;
        } else {
            chart.draw_series(LineSeries::new(seg, style))?;
        }
    }
    Ok(())
}

/// The legend in its own column: the push shading, then the labelled traces.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    shade: bool,
) -> DrawResult<DB> {
    let font = ("sans-serif", 13).into_font();
    let mut y = 40;
    if shade {
        area.draw(&Rectangle::new([(4, y - 5), (28, y + 5)], SHADE.mix(0.5).filled()))?;
        area.draw(&Text::new("push", (34, y - 7), font.clone()))?;
        y += 20;
    }
    for trace in panel.traces.iter().filter(|t| t.label.is_some()) {
        let style = trace.color.stroke_width(2);
        let (dash, gap) = if trace.dashed { (6, 4) } else { (40, 4) };
        area.draw(&DashedPathElement::new(vec![(4, y), (28, y)], dash, gap, style))?;
        area.draw(&Text::new(trace.label.clone().unwrap_or_default(), (34, y - 7), font.clone()))?;
        y += 20;
    }
    Ok(())
}

/// The runs of consecutive finite points.
pub(crate) fn finite_segments(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut segs = vec![];
    for chunk in points.split(|(x, y)| !(x.is_finite() && y.is_finite())) {
        if !chunk.is_empty() {
            segs.push(chunk.to_vec());
        }
    }
    segs
}

/// Y range over the finite points of a panel (and 0 with a zero line), padded 5 %.
fn y_range(panel: &Panel) -> Range<f64> {
    let ys = panel.traces.iter().flat_map(|t| &t.points).filter(|(x, y)| x.is_finite() && y.is_finite());
    let zero = panel.zero_line.then_some(0.0);
    let (lo, hi) = ys
        .map(|p| p.1)
        .chain(zero)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| (lo.min(y), hi.max(y)));
    padded(lo, hi)
}

/// `[lo, hi]` padded by 5 % (a usable range also when empty or flat).
pub(crate) fn padded(lo: f64, hi: f64) -> Range<f64> {
    if !(lo.is_finite() && hi.is_finite()) {
        return 0.0..1.0;
    }
    let span = hi - lo;
    let pad = if span > 1e-12 { 0.05 * span } else { (0.1 * lo.abs()).max(1e-3) };
    (lo - pad)..(hi + pad)
}

/// X range of sample times (a usable range also for one sample).
pub(crate) fn time_range(t0: f64, t1: f64) -> Range<f64> {
    if t0.is_finite() && t1.is_finite() && t1 > t0 {
        t0..t1
    } else {
        padded(t0, t1)
    }
}
