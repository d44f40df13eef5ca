//! Polar plots of the survivable impulse against the push direction, one
//! curve per variant, one figure (PNG and SVG) per terrain × duration.

use super::table::Row;
use super::SweepError;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Curve colours (the report's four, then six more); past ten, dashed.
const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
/// Grid colour.
const GRID: RGBColor = RGBColor(215, 215, 215);
/// Width of the legend column, pixels.
const LEGEND_WIDTH: u32 = 230;

/// The rows of one terrain × duration, grouped by variant in first-seen order.
pub struct Group<'a> {
    /// Terrain name.
    pub terrain: &'a str,
    /// Push duration, s.
    pub duration: f64,
    /// `(variant, rows sorted by direction)`.
    pub curves: Vec<(&'a str, Vec<&'a Row>)>,
}

/// Groups rows by terrain × duration (first-seen order), then by variant.
pub fn groups(rows: &[Row]) -> Vec<Group<'_>> {
    let mut out: Vec<Group<'_>> = vec![];
    for r in rows {
        let pos = out.iter().position(|g| g.terrain == r.terrain && g.duration == r.duration_s);
        let i = pos.unwrap_or_else(|| {
            out.push(Group { terrain: &r.terrain, duration: r.duration_s, curves: vec![] });
            out.len() - 1
        });
        let g = &mut out[i];
        match g.curves.iter_mut().find(|(v, _)| *v == r.variant) {
            Some((_, list)) => list.push(r),
            None => g.curves.push((&r.variant, vec![r])),
        }
    }
    for g in &mut out {
        for (_, list) in &mut g.curves {
            list.sort_by(|a, b| a.direction_deg.total_cmp(&b.direction_deg));
        }
    }
    out
}

/// File stem of a group's plot: `polar_<terrain>_<duration>s`.
pub fn stem(group: &Group<'_>) -> String {
    format!("polar_{}_{:.3}s", group.terrain, group.duration)
}

/// Draws every group's polar plot into `dir`; returns the files written.
pub fn write_plots(rows: &[Row], dir: &Path) -> Result<Vec<PathBuf>, SweepError> {
    let mut files = vec![];
    for g in groups(rows) {
        let stem = stem(&g);
        let (png, svg) = (dir.join(format!("{stem}.png")), dir.join(format!("{stem}.svg")));
        let size = (720 + LEGEND_WIDTH, 760.max(90 + 20 * g.curves.len() as u32));
        draw(BitMapBackend::new(&png, size).into_drawing_area(), &g).map_err(|m| draw_error(&png, m))?;
        draw(SVGBackend::new(&svg, size).into_drawing_area(), &g).map_err(|m| draw_error(&svg, m))?;
        files.extend([png, svg]);
    }
    Ok(files)
}

fn draw_error(file: &Path, message: String) -> SweepError {
    SweepError::Data { file: file.to_path_buf(), message: format!("cannot draw: {message}") }
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, g: &Group<'_>) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let title = format!("Survivable impulse (N·s) by push direction: {}, push {} s", g.terrain, g.duration);
    let body = root.titled(&title, ("sans-serif", 22)).map_err(|e| e.to_string())?;
    let (w, _) = body.dim_in_pixel();
    let (plot, legend) = body.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
    draw_polar(&plot, g).map_err(|e| e.to_string())?;
    draw_legend(&legend, g).map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// A round step for `n` rings up to `max`.
fn ring_step(max: f64) -> f64 {
    let raw = (max / 4.0).max(1e-9);
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag)
}

fn draw_polar<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, g: &Group<'_>) -> DrawResult<DB> {
    let max = g.curves.iter().flat_map(|(_, r)| r.iter().map(|r| r.impulse)).fold(0.0, f64::max);
    let step = ring_step(if max > 0.0 { max } else { 1.0 });
    let radius = step * (max / step).ceil().max(1.0);
    let r = radius * 1.12;
    let mut chart = ChartBuilder::on(area).margin(20).build_cartesian_2d(-r..r, -r..r)?;
    let circle = |rad: f64| (0..=180).map(move |k| polar(rad, 2.0 * k as f64)).collect::<Vec<_>>();
    let font = ("sans-serif", 13).into_font();
    for k in 1..=((radius / step).round() as usize) {
        let rad = step * k as f64;
        chart.draw_series(LineSeries::new(circle(rad), GRID.stroke_width(1)))?;
        chart.draw_series(std::iter::once(Text::new(format!("{rad}"), polar(rad, 80.0), font.clone())))?;
    }
    for k in 0..8 {
        let deg = 45.0 * k as f64;
        chart.draw_series(LineSeries::new([(0.0, 0.0), polar(radius, deg)], GRID.stroke_width(1)))?;
        let label = Text::new(format!("{deg}°"), polar(radius * 1.06, deg), font.clone());
        chart.draw_series(std::iter::once(label))?;
    }
    for (k, (_, rows)) in g.curves.iter().enumerate() {
        let mut pts: Vec<(f64, f64)> = rows.iter().map(|r| polar(r.impulse, r.direction_deg)).collect();
        pts.extend(pts.first().copied().filter(|_| rows.len() > 2));
        let style = COLORS[k % COLORS.len()].stroke_width(2);
        if k < COLORS.len() {
            chart.draw_series(LineSeries::new(pts.clone(), style))?;
        } else {
            chart.draw_series(DashedLineSeries::new(pts.clone(), 6, 4, style))?;
        }
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, style.filled())))?;
    }
    Ok(())
}

/// `(r cos θ, r sin θ)`, θ in degrees.
fn polar(r: f64, deg: f64) -> (f64, f64) {
    let a = deg.to_radians();
    (r * a.cos(), r * a.sin())
}

fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, g: &Group<'_>) -> DrawResult<DB> {
    let font = ("sans-serif", 13).into_font();
    area.draw(&Text::new("direction: +x = 0°, +y = 90°", (4, 20), font.clone()))?;
    let mut y = 50;
    for (k, (name, _)) in g.curves.iter().enumerate() {
        let style = COLORS[k % COLORS.len()].stroke_width(2);
        let (dash, gap) = if k < COLORS.len() { (40, 4) } else { (6, 4) };
        area.draw(&DashedPathElement::new(vec![(4, y), (28, y)], dash, gap, style))?;
        area.draw(&Text::new(name.to_string(), (34, y - 7), font.clone()))?;
        y += 20;
    }
    Ok(())
}
