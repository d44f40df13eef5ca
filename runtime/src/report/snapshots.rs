//! The snapshot strip: side views (world x–z) of the robot at chosen times,
//! body as a rectangle, legs as hip–knee–foot polylines, the ground line and
//! the push arrow.

use super::draw::{draw_error, padded, with_ext, NON_FINITE_NOTE};
use super::ReportError;
use crate::record::Sample;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

/// Hip, knee and foot world positions (m) of each leg, leg order.
pub type LegPoints = [[[f64; 3]; 3]; 4];

/// The robot at one snapshot time, world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotPose {
    /// Time, s.
    pub time: f64,
    /// Base pose x, y, z (m), roll, pitch, yaw (rad, Z-Y-X Euler).
    pub base: [f64; 6],
    /// Hip, knee and foot positions of each leg, m.
    pub legs: LegPoints,
    /// Push force acting, N (zero: no arrow).
    pub push: [f64; 3],
}

/// How to draw the strip.
#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotParams {
    /// Body length, width and height along the body x, y, z axes, m.
    pub body_size: [f64; 3],
    /// Ground slope, degrees, rising along +x; the plane passes through the origin.
    pub slope_deg: f64,
    /// Length of the push arrow per newton of push, m/N.
    pub push_scale: f64,
    /// Title of the strip.
    pub title: String,
}

impl Default for SnapshotParams {
    /// The paper's body (0.5 × 0.37 × 0.1 m), level ground, 0.3 m per 250 N.
    fn default() -> Self {
        SnapshotParams {
            body_size: [0.5, 0.37, 0.1],
            slope_deg: 0.0,
            push_scale: 0.3 / 250.0,
            title: "Snapshots (side view)".into(),
        }
    }
}

/// The poses at `times`, each from the sample nearest in time, legs from
/// `legs` (e.g. the robot's forward kinematics of `sample.q`). Non-finite
/// times are skipped; no samples give no poses.
pub fn snapshot_poses(
    samples: &[Sample],
    times: &[f64],
    legs: impl Fn(&Sample) -> LegPoints,
) -> Vec<SnapshotPose> {
    let nearest = |time: f64| samples.iter().min_by(|a, b| (a.t - time).abs().total_cmp(&(b.t - time).abs()));
    times
        .iter()
        .filter(|t| t.is_finite())
        .filter_map(|&t| nearest(t))
        .map(|s| SnapshotPose {
            time: s.t,
            base: s.q[..6].try_into().unwrap_or([0.0; 6]),
            legs: legs(s),
            push: s.push,
        })
        .collect()
}

/// Draws the strip (one panel per pose, left to right, equal scale in x and
/// z) to `<path_stem>.png` and `<path_stem>.svg`. No poses, or a body size
/// that is not positive, is an error; non-finite points are left out and
/// flagged in the panel title.
pub fn plot_snapshots(
    poses: &[SnapshotPose],
    params: &SnapshotParams,
    path_stem: &Path,
) -> Result<(), ReportError> {
    let png = with_ext(path_stem, "png");
    if poses.is_empty() {
        return Err(ReportError::empty(&png));
    }
    if !params.body_size.iter().all(|&d| d.is_finite() && d > 0.0) || !params.slope_deg.is_finite() {
        let message = format!("body size {:?} must be positive, slope finite", params.body_size);
        return Err(ReportError::Invalid { file: png, message });
    }
    let size = (PANEL.0 * poses.len() as u32, PANEL.1 + 50);
    draw_strip(BitMapBackend::new(&png, size).into_drawing_area(), poses, params)
        .map_err(draw_error(&png))?;
    let svg = with_ext(path_stem, "svg");
    draw_strip(SVGBackend::new(&svg, size).into_drawing_area(), poses, params).map_err(draw_error(&svg))
}

/// Pixel size of one panel.
const PANEL: (u32, u32) = (320, 340);
/// Pixel size of a panel's plotting area (panel less caption and label areas).
const PLOT: (f64, f64) = (320.0 - 55.0 - 16.0, 340.0 - 30.0 - 40.0 - 16.0);

const BODY: RGBColor = RGBColor(70, 110, 170);
const NEAR_LEG: RGBColor = RGBColor(30, 30, 30);
const FAR_LEG: RGBColor = RGBColor(160, 160, 160);
const GROUND: RGBColor = RGBColor(150, 110, 70);
const PUSH: RGBColor = RGBColor(214, 39, 40);

fn draw_strip<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    poses: &[SnapshotPose],
    params: &SnapshotParams,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let body = root.titled(&params.title, ("sans-serif", 22)).map_err(|e| e.to_string())?;
    let (half_width, z_range) = extent(poses, params);
    for (pose, area) in poses.iter().zip(body.split_evenly((1, poses.len()))) {
        let cx = if pose.base[0].is_finite() { pose.base[0] } else { 0.0 };
        draw_pose(&area, pose, params, (cx - half_width)..(cx + half_width), z_range.clone())
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// World x–z points of a pose: body outline, then legs (hip, knee, foot).
fn body_outline(pose: &SnapshotPose, params: &SnapshotParams) -> Vec<(f64, f64)> {
    let [l, _, h] = params.body_size;
    let corners = [(0.5 * l, 0.5 * h), (0.5 * l, -0.5 * h), (-0.5 * l, -0.5 * h), (-0.5 * l, 0.5 * h)];
    corners.iter().map(|&(bx, bz)| project(&rotate(&pose.base, [bx, 0.0, bz]), &pose.base)).collect()
}

/// `R(roll, pitch, yaw) v` with `R = Rz(yaw) Ry(pitch) Rx(roll)`.
fn rotate(base: &[f64; 6], v: [f64; 3]) -> [f64; 3] {
    let (sr, cr) = base[3].sin_cos();
    let (sp, cp) = base[4].sin_cos();
    let (sy, cy) = base[5].sin_cos();
    let (x, y, z) = (v[0], v[1] * cr - v[2] * sr, v[1] * sr + v[2] * cr);
    let (x, z) = (x * cp + z * sp, -x * sp + z * cp);
    [x * cy - y * sy, x * sy + y * cy, z]
}

/// World x–z of a body-frame offset `r` (already rotated) from the base.
fn project(r: &[f64; 3], base: &[f64; 6]) -> (f64, f64) {
    (base[0] + r[0], base[2] + r[2])
}

fn finite(p: &(f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

/// Every finite point a pose draws, x relative to the base.
fn pose_points(pose: &SnapshotPose, params: &SnapshotParams) -> Vec<(f64, f64)> {
    let mut pts = body_outline(pose, params);
    pts.extend(pose.legs.iter().flatten().map(|p| (p[0], p[2])));
    if let Some((start, _)) = push_arrow(pose, params) {
        pts.push(start);
    }
    pts.into_iter().filter(finite).map(|(x, z)| (x - pose.base[0], z)).filter(finite).collect()
}

/// Half width of the x window and the z range shared by all panels, with the
/// x/z ratio of the plotting area (equal scale).
fn extent(poses: &[SnapshotPose], params: &SnapshotParams) -> (f64, Range<f64>) {
    let pts: Vec<(f64, f64)> = poses.iter().flat_map(|p| pose_points(p, params)).collect();
    let half = pts.iter().map(|p| p.0.abs()).fold(0.1, f64::max) * 1.15;
    let slope = params.slope_deg.to_radians().tan();
    let grounds = poses
        .iter()
        .filter(|p| p.base[0].is_finite())
        .flat_map(|p| [p.base[0] - half, p.base[0] + half].map(|x| x * slope));
    let zs = pts.iter().map(|p| p.1).chain(grounds);
    let (lo, hi) = zs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), z| (lo.min(z), hi.max(z)));
    let z = padded(lo, hi);
    let (mut width, mut height) = (2.0 * half, (z.end - z.start) * 1.1);
    if width / height > PLOT.0 / PLOT.1 {
        height = width * PLOT.1 / PLOT.0;
    } else {
        width = height * PLOT.0 / PLOT.1;
    }
    let mid = 0.5 * (z.start + z.end);
    (0.5 * width, (mid - 0.5 * height)..(mid + 0.5 * height))
}

/// Start and end of the push arrow (ending at the base origin), if pushed.
fn push_arrow(pose: &SnapshotPose, params: &SnapshotParams) -> Option<((f64, f64), (f64, f64))> {
    let [fx, _, fz] = pose.push;
    if fx == 0.0 && fz == 0.0 {
        return None;
    }
    let end = (pose.base[0], pose.base[2]);
    Some(((end.0 - fx * params.push_scale, end.1 - fz * params.push_scale), end))
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;
type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn draw_pose<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pose: &SnapshotPose,
    params: &SnapshotParams,
    x: Range<f64>,
    z: Range<f64>,
) -> DrawResult<DB> {
    let flagged = !(pose.base.iter().chain(pose.legs.iter().flatten().flatten()).all(|v| v.is_finite()));
    let note = if flagged { NON_FINITE_NOTE } else { "" };
    let mut chart = ChartBuilder::on(area)
        .caption(format!("t = {:.2} s{note}", pose.time), ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(x.clone(), z.clone())?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("z (m)")
        .x_labels(4)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .light_line_style(RGBColor(238, 238, 238))
        .label_style(("sans-serif", 12))
        .draw()?;
    draw_ground(&mut chart, params, &x, &z)?;
    draw_legs(&mut chart, pose, &[0, 1], FAR_LEG)?;
    let outline: Vec<(f64, f64)> = body_outline(pose, params).into_iter().filter(finite).collect();
    if outline.len() == 4 {
        chart.draw_series(std::iter::once(Polygon::new(outline.clone(), BODY.mix(0.6).filled())))?;
        let closed: Vec<(f64, f64)> = outline.iter().chain(outline.first()).copied().collect();
        chart.draw_series(std::iter::once(PathElement::new(closed, BODY.stroke_width(2))))?;
    }
    draw_legs(&mut chart, pose, &[3, 2], NEAR_LEG)?;
    draw_push(&mut chart, pose, params)
}

/// Tick label with two decimals and no "-0.00".
fn tick(v: f64) -> String {
    let s = format!("{v:.2}");
    if s == "-0.00" {
        "0.00".into()
    } else {
        s
    }
}

fn draw_ground<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    params: &SnapshotParams,
    x: &Range<f64>,
    z: &Range<f64>,
) -> DrawResult<DB> {
    let slope = params.slope_deg.to_radians().tan();
    let (a, b) = ((x.start, x.start * slope), (x.end, x.end * slope));
    let fill = vec![a, b, (x.end, z.start), (x.start, z.start)];
    chart.draw_series(std::iter::once(Polygon::new(fill, GROUND.mix(0.25).filled())))?;
    chart.draw_series(std::iter::once(PathElement::new(vec![a, b], GROUND.stroke_width(2))))?;
    Ok(())
}

fn draw_legs<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    pose: &SnapshotPose,
    legs: &[usize],
    color: RGBColor,
) -> DrawResult<DB> {
    for &l in legs {
        let pts: Vec<(f64, f64)> = pose.legs[l].iter().map(|p| (p[0], p[2])).filter(finite).collect();
        chart.draw_series(std::iter::once(PathElement::new(pts.clone(), color.stroke_width(3))))?;
        chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 3, color.filled())))?;
    }
    Ok(())
}

fn draw_push<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    pose: &SnapshotPose,
    params: &SnapshotParams,
) -> DrawResult<DB> {
    let Some((start, end)) = push_arrow(pose, params).filter(|(s, e)| finite(s) && finite(e)) else {
        return Ok(());
    };
    let (dx, dz) = (end.0 - start.0, end.1 - start.1);
    let len = dx.hypot(dz).max(1e-9);
    let head = 0.25 * len.min(0.2);
    let (ux, uz) = (dx / len, dz / len);
    let barb = |sign: f64| {
        let (c, s) = (0.906_f64, 0.423 * sign); // cos/sin of 25°
        (end.0 - head * (c * ux - s * uz), end.1 - head * (s * ux + c * uz))
    };
    let style = PUSH.stroke_width(3);
    chart.draw_series(std::iter::once(PathElement::new(vec![start, end], style)))?;
    chart.draw_series(std::iter::once(PathElement::new(vec![barb(1.0), end, barb(-1.0)], style)))?;
    let magnitude = pose.push.iter().map(|f| f * f).sum::<f64>().sqrt();
    let label = format!("{magnitude:.0} N");
    let font = ("sans-serif", 13).into_font().color(&PUSH);
    chart.draw_series(std::iter::once(EmptyElement::at(start) + Text::new(label, (0, -20), font)))?;
    Ok(())
}
