//! The standing posture: feet under the hips, the base level at a height, the
//! knees bent one way, solved by each leg's inverse kinematics and checked
//! against the URDF's joint limits.
//!
//! Each leg is treated in its sagittal plane (the x-z plane of the root frame,
//! across the hip pitch axis y): `thigh` is the distance from the hip pitch
//! (HFE) axis to the knee (KFE) axis, `shank` from the knee axis to the foot,
//! both taken at the zero pose. The foot goes straight below the HFE joint's
//! origin, at its zero-pose lateral position (so the hip roll stays near 0),
//! and a Newton iteration on the full forward kinematics removes what the
//! planar solution leaves (axes not exactly along x and y).

use crate::algo::{forward_kinematics, point_jacobian, point_position};
use crate::error::RobotError;
use crate::linalg::{Mat3, Vec3};
use crate::model::{Model, NV};
use crate::robot::Robot;
use std::f64::consts::PI;
use std::path::Path;

/// Which way the knees point, seen from the side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Knees {
    /// Every knee in front of the line from its hip to its foot.
    Forward,
    /// Every knee behind that line.
    Backward,
    /// Front knees behind, hind knees in front (an X seen from the side).
    Inward,
    /// Front knees in front, hind knees behind.
    Outward,
}

impl Knees {
    /// All four, in the order the default tries them.
    pub const ALL: [Knees; 4] = [Knees::Inward, Knees::Outward, Knees::Backward, Knees::Forward];

    /// The option's name: `forward`, `backward`, `inward` or `outward`.
    pub fn name(self) -> &'static str {
        match self {
            Knees::Forward => "forward",
            Knees::Backward => "backward",
            Knees::Inward => "inward",
            Knees::Outward => "outward",
        }
    }

    /// Parses an option name.
    pub fn parse(name: &str) -> Option<Knees> {
        Knees::ALL.into_iter().find(|k| k.name() == name)
    }

    /// +1 if the knee of a front (`front`) or hind leg points forward, else −1.
    pub(crate) fn side(self, front: bool) -> f64 {
        let forward = match self {
            Knees::Forward => true,
            Knees::Backward => false,
            Knees::Inward => !front,
            Knees::Outward => front,
        };
        if forward {
            1.0
        } else {
            -1.0
        }
    }
}

/// The smallest and largest knee angle the stance accepts, rad: the angle at
/// the knee between thigh and shank (π = stretched, 0 = folded). Outside,
/// the leg Jacobian is close to singular.
pub const KNEE_ANGLE_RANGE: [f64; 2] = [20.0 * PI / 180.0, 160.0 * PI / 180.0];

/// A leg's geometry at the zero pose, root frame.
#[derive(Clone, Debug)]
pub(crate) struct LegGeometry {
    /// The HFE joint's origin, m.
    pub(crate) hip: [f64; 3],
    /// The foot point (a ball's centre) at the zero pose, m.
    pub(crate) foot: [f64; 3],
    /// Sagittal distance HFE axis → KFE axis, m.
    pub(crate) thigh: f64,
    /// Sagittal distance KFE axis → foot, m.
    pub(crate) shank: f64,
    /// Foot ball radius, m.
    pub(crate) radius: f64,
    /// Front leg (hip ahead of the root's origin).
    pub(crate) front: bool,
    /// Sagittal angles `atan2(x, z)` of the thigh and shank at the zero pose, rad.
    angles_zero: [f64; 2],
    /// Sign of the HFE and KFE axes along y.
    signs: [f64; 2],
    /// Signed bend of the zero pose, rad: + knee in front of the hip–foot line.
    pub(crate) zero_bend: f64,
}

impl LegGeometry {
    /// The leg `leg` (0..4) of `robot`, measured by forward kinematics at the zero pose.
    pub(crate) fn measure(robot: &Robot, leg: usize) -> LegGeometry {
        let model = &robot.model;
        let kin = forward_kinematics(model, &[0.0; NV]);
        let [_, hfe, kfe] = leg_bodies(model, leg);
        let at = |b: usize| kin.world[b].translation.0;
        let axis = |b: usize| match model.bodies[b].motion {
            crate::model::JointMotion::Revolute { axis } => kin.world[b].rotation.mul_vec(&Vec3(axis)).0,
            crate::model::JointMotion::Prismatic { axis } => axis,
        };
        let foot = &model.feet[leg];
        let (hip, knee) = (at(hfe), at(kfe));
        let tip = point_position(&kin, foot.body, foot.point).0;
        let (t, s) = (sagittal(hip, knee), sagittal(knee, tip));
        let cross = sagittal(hip, tip)[0] * t[1] - sagittal(hip, tip)[1] * t[0];
        let bend = PI - interior_angle(t, s);
        LegGeometry {
            hip,
            foot: tip,
            thigh: norm2(t),
            shank: norm2(s),
            radius: foot.radius,
            front: hip[0] > 0.0,
            angles_zero: [t[0].atan2(t[1]), s[0].atan2(s[1])],
            signs: [axis(hfe)[1].signum(), axis(kfe)[1].signum()],
            zero_bend: cross.signum() * bend,
        }
    }

    /// Base height (m) at which this leg's knee angle is `angle` (rad), feet under the hips.
    pub(crate) fn height_at_knee_angle(&self, angle: f64) -> f64 {
        let (a, b) = (self.thigh, self.shank);
        let reach = (a * a + b * b - 2.0 * a * b * angle.cos()).sqrt();
        self.radius - self.hip[2] + reach
    }

    /// The knee angle (rad) at base height `height`, if the leg reaches it.
    pub(crate) fn knee_angle_at(&self, height: f64) -> Option<f64> {
        let (a, b) = (self.thigh, self.shank);
        let d = self.hip[2] - (self.radius - height);
        let cos = (a * a + b * b - d * d) / (2.0 * a * b);
        (d > 0.0 && cos.abs() <= 1.0).then(|| cos.acos())
    }

    /// Foot target (ball centre, root frame, m) for base height `height`.
    fn target(&self, height: f64) -> [f64; 3] {
        [self.hip[0], self.foot[1], self.radius - height]
    }

    /// Planar first guess of [HAA, HFE, KFE] (rad) for the knee on side `side` (+1 forward).
    fn planar_guess(&self, height: f64, side: f64) -> [f64; 3] {
        let (a, b) = (self.thigh, self.shank);
        let d = self.hip[2] - (self.radius - height);
        let alpha = ((a * a + d * d - b * b) / (2.0 * a * d)).clamp(-1.0, 1.0).acos();
        let knee = [side * a * alpha.sin(), -a * alpha.cos()];
        let shank = [-knee[0], -d - knee[1]];
        let thigh_angle = knee[0].atan2(knee[1]);
        let shank_angle = shank[0].atan2(shank[1]);
        let [t0, s0] = self.angles_zero;
        let hfe = self.signs[0] * wrap(thigh_angle - t0);
        let kfe = self.signs[1] * wrap((shank_angle - thigh_angle) - (s0 - t0));
        [0.0, hfe, kfe]
    }
}

/// A solved leg: joint angles and how far from singular it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegStance {
    /// [HAA, HFE, KFE], rad, within the joint limits.
    pub angles: [f64; 3],
    /// Knee angle between thigh and shank, rad (π = stretched).
    pub knee_angle: f64,
    /// Condition number of the leg's 3×3 foot Jacobian.
    pub condition: f64,
}

/// Solves leg `leg` of `robot` for base height `height` (m) with knees `knees`.
pub(crate) fn solve_leg(
    robot: &Robot,
    leg: usize,
    geometry: &LegGeometry,
    height: f64,
    knees: Knees,
    file: &Path,
) -> Result<LegStance, RobotError> {
    let model = &robot.model;
    let joints = &model.legs[leg].joints;
    let knee_angle = reach(geometry, height, &model.legs[leg].name, &joints[2], file)?;
    let side = knees.side(geometry.front);
    let guess = geometry.planar_guess(height, side);
    let angles = newton(model, leg, guess, geometry.target(height)).ok_or_else(|| {
        RobotError::new(
            file,
            format!("joint '{}'", joints[0]),
            format!(
                "inverse kinematics of leg {} did not converge: are its HFE and KFE axes parallel?",
                model.legs[leg].name
            ),
        )
    })?;
    let angles = within_limits(robot, leg, angles, knees, file)?;
    Ok(LegStance { angles, knee_angle, condition: condition(model, leg, &angles) })
}

/// The knee angle (rad) of a leg at base height `height`, or an error naming its knee joint
/// if that angle is outside [`KNEE_ANGLE_RANGE`].
pub(crate) fn reach(
    geometry: &LegGeometry,
    height: f64,
    leg: &str,
    knee: &str,
    file: &Path,
) -> Result<f64, RobotError> {
    let knee_angle = geometry.knee_angle_at(height).unwrap_or(-1.0);
    if (KNEE_ANGLE_RANGE[0]..=KNEE_ANGLE_RANGE[1]).contains(&knee_angle) {
        return Ok(knee_angle);
    }
    let [low, high] = KNEE_ANGLE_RANGE.map(|k| geometry.height_at_knee_angle(k));
    Err(RobotError::new(
        file,
        format!("joint '{knee}'"),
        format!(
            "leg {leg} (thigh {:.4} m, shank {:.4} m) cannot stand with the base at {height:.4} m: with knee angles from {:.0}° to {:.0}° its feet reach base heights {low:.4} to {high:.4} m",
            geometry.thigh,
            geometry.shank,
            KNEE_ANGLE_RANGE[0].to_degrees(),
            KNEE_ANGLE_RANGE[1].to_degrees(),
        ),
    ))
}

/// Newton's method on the foot position (root frame) from `guess`; `None` if it does not converge to 1e-10 m.
fn newton(model: &Model, leg: usize, guess: [f64; 3], target: [f64; 3]) -> Option<[f64; 3]> {
    let mut angles = guess;
    for _ in 0..50 {
        let (position, jacobian) = foot_and_jacobian(model, leg, &angles);
        let error = Vec3(position).sub(&Vec3(target));
        if error.dot(&error).sqrt() < 1e-10 {
            return Some(angles);
        }
        let step = jacobian.inverse().mul_vec(&error);
        if !step.0.iter().all(|s| s.is_finite()) {
            return None;
        }
        for (angle, step) in angles.iter_mut().zip(step.0) {
            *angle -= step;
        }
    }
    None
}

/// Foot point (root frame) and its 3×3 Jacobian in the leg's joints.
fn foot_and_jacobian(model: &Model, leg: usize, angles: &[f64; 3]) -> ([f64; 3], Mat3<f64>) {
    let q = leg_q(model, leg, angles);
    let kin = forward_kinematics(model, &q);
    let foot = &model.feet[leg];
    let rows = point_jacobian(model, &kin, foot.body, foot.point);
    let columns = leg_bodies(model, leg).map(|b| model.bodies[b].v_index);
    let jacobian = Mat3(rows.map(|row| columns.map(|c| row[c])));
    (point_position(&kin, foot.body, foot.point).0, jacobian)
}

/// Condition number of the leg's foot Jacobian at `angles`.
fn condition(model: &Model, leg: usize, angles: &[f64; 3]) -> f64 {
    let (_, j) = foot_and_jacobian(model, leg, angles);
    let [low, _, high] = crate::spatial::symmetric_eigenvalues(&j.transpose().mul(&j).0);
    (high / low.max(f64::MIN_POSITIVE)).sqrt()
}

/// The angles moved by whole turns into the joint ranges, or an error naming the joint.
fn within_limits(
    robot: &Robot,
    leg: usize,
    angles: [f64; 3],
    knees: Knees,
    file: &Path,
) -> Result<[f64; 3], RobotError> {
    let mut out = angles;
    for (j, angle) in angles.into_iter().enumerate() {
        let Some([low, high]) = robot.joint_ranges[3 * leg + j] else { continue };
        let turns = (-2..=2).map(|k| wrap(angle) + 2.0 * PI * f64::from(k));
        match turns.filter(|a| (low..=high).contains(a)).min_by(|a, b| a.abs().total_cmp(&b.abs())) {
            Some(a) => out[j] = a,
            None => {
                return Err(RobotError::new(
                    file,
                    format!("joint '{}'", robot.model.legs[leg].joints[j]),
                    format!(
                        "the knees bent {} need {:.4} rad, outside its limits [{low:.4}, {high:.4}] rad",
                        knees.name(),
                        wrap(angle)
                    ),
                ))
            }
        }
    }
    Ok(out)
}

/// The full q (base at the origin, other legs at 0) with leg `leg` at `angles`.
fn leg_q(model: &Model, leg: usize, angles: &[f64; 3]) -> [f64; NV] {
    let mut q = [0.0; NV];
    for (b, a) in leg_bodies(model, leg).into_iter().zip(angles) {
        q[model.bodies[b].v_index] = *a;
    }
    q
}

/// The bodies moved by leg `leg`'s HAA, HFE and KFE.
pub(crate) fn leg_bodies(model: &Model, leg: usize) -> [usize; 3] {
    let names = &model.legs[leg].joints;
    names.clone().map(|name| {
        model
            .bodies
            .iter()
            .position(|b| b.joint_name == name)
            .unwrap_or_else(|| unreachable!("the loader made a body for every leg joint"))
    })
}

/// Projection onto the sagittal plane: `[x, z]` of `to − from`.
fn sagittal(from: [f64; 3], to: [f64; 3]) -> [f64; 2] {
    [to[0] - from[0], to[2] - from[2]]
}

fn norm2(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

/// The angle at the knee between the thigh `t` (hip → knee) and the shank `s` (knee → foot), rad.
fn interior_angle(t: [f64; 2], s: [f64; 2]) -> f64 {
    let cos = -(t[0] * s[0] + t[1] * s[1]) / (norm2(t) * norm2(s)).max(f64::MIN_POSITIVE);
    cos.clamp(-1.0, 1.0).acos()
}

/// An angle in (−π, π].
fn wrap(angle: f64) -> f64 {
    let a = angle.rem_euclid(2.0 * PI);
    if a > PI {
        a - 2.0 * PI
    } else {
        a
    }
}
