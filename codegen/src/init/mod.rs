//! `pushrec robot init`: a `robot.toml` from a URDF alone.
//!
//! - **Legs:** the four chains of three moving joints from the root body
//!   (fixed joints folded, so rotor or sensor links on fixed joints are part
//!   of their body), in the conventions' cycle order LF, LH, RH, RF from the
//!   position of each leg's HFE joint in the root frame at the zero pose
//!   (y > 0 left, x > 0 front). Their joints are HAA, HFE, KFE in chain order;
//!   the first must turn about the root's x axis, the other two about y.
//! - **Feet:** of the links fixed to the last joint's child, the one farthest
//!   from the knee. The loader's rule gives the radius (a collision sphere
//!   centred on it).
//! - **Stance:** see [`stance`]. The default base height puts the knee angle
//!   at 90°, where a two-link leg's Jacobian determinant `thigh·shank·sin(knee)`
//!   is largest: as far from stretched as from folded.

mod legs;
pub mod stance;

use crate::error::RobotError;
use crate::load::{Builder, LegToml, RobotToml};
use crate::robot::Robot;
use crate::urdf::Urdf;
use legs::Chain;
use stance::{solve_leg, LegGeometry};
pub use stance::{Knees, LegStance, KNEE_ANGLE_RANGE};
use std::f64::consts::FRAC_PI_2;
use std::fmt::Write as _;
use std::path::Path;

/// The conventions' leg names in cycle order.
pub const LEG_NAMES: [&str; 4] = ["LF", "LH", "RH", "RF"];

/// Zero-pose bends smaller than this (rad, 5°) do not suggest a knee direction.
const BEND_HINT: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// What `init` may be told.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InitOptions {
    /// Base height above the ground, m (default: knees at 90°).
    pub height: Option<f64>,
    /// Knee direction (default: from the joint limits, else the zero pose, else inward).
    pub knees: Option<Knees>,
}

/// One leg as `init` found and solved it.
#[derive(Clone, Debug, PartialEq)]
pub struct InitLeg {
    /// `LF`, `LH`, `RH` or `RF`.
    pub name: &'static str,
    /// URDF joint names HAA, HFE, KFE.
    pub joints: [String; 3],
    /// Foot link.
    pub foot: String,
    /// Foot ball radius from the URDF, m (0 = point foot).
    pub foot_radius: f64,
    /// HFE joint origin, root frame, zero pose, m.
    pub hip: [f64; 3],
    /// Sagittal thigh and shank lengths, m.
    pub lengths: [f64; 2],
    /// The solved stance.
    pub stance: LegStance,
}

/// A robot description found in a URDF, with its stance.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotInit {
    /// `<robot name>`.
    pub robot_name: String,
    /// The root link.
    pub root: String,
    /// Total mass, kg.
    pub mass: f64,
    /// The legs in cycle order LF, LH, RH, RF.
    pub legs: [InitLeg; 4],
    /// The knee direction chosen.
    pub knees: Knees,
    /// Why that direction.
    pub knees_reason: String,
    /// Base height above the ground, m.
    pub height: f64,
    /// Why that height.
    pub height_reason: String,
    /// The URDF's angles printed short of a multiple of π/2 (within
    /// [`crate::spatial::QUARTER_TURN_TOLERANCE`], what [`Urdf::snap_quarter_turns`] would change).
    pub inexact_quarter_turns: usize,
}

/// Finds the legs and feet of the URDF and solves a stance; `urdf_path` names it in errors.
pub fn init_robot(urdf_text: &str, urdf_path: &Path, options: &InitOptions) -> Result<RobotInit, RobotError> {
    let urdf = Urdf::parse(urdf_text, urdf_path)?;
    let builder = Builder::new(&urdf, urdf_path)?;
    let chains = legs::find_chains(&urdf, &builder, urdf_path)?;
    let unordered = build(&builder, &chains, &["1", "2", "3", "4"], urdf_path)?;
    let ordered = cycle_order(&unordered, chains, urdf_path)?;
    let robot = build(&builder, &ordered, &LEG_NAMES, urdf_path)?;
    check_axes(&robot, urdf_path)?;
    let geometry: [LegGeometry; 4] = std::array::from_fn(|l| LegGeometry::measure(&robot, l));
    let (height, height_reason) = height(options.height, &geometry, urdf_path)?;
    for (l, g) in geometry.iter().enumerate() {
        stance::reach(g, height, LEG_NAMES[l], &ordered[l].joints[2], urdf_path)?;
    }
    let (knees, knees_reason, stances) = choose_knees(&robot, &geometry, height, options.knees, urdf_path)?;
    let legs = std::array::from_fn(|l| InitLeg {
        name: LEG_NAMES[l],
        joints: ordered[l].joints.clone(),
        foot: ordered[l].foot.clone(),
        foot_radius: geometry[l].radius,
        hip: geometry[l].hip,
        lengths: [geometry[l].thigh, geometry[l].shank],
        stance: stances[l],
    });
    Ok(RobotInit {
        robot_name: robot.name.clone(),
        root: builder.root.clone(),
        mass: robot.model.total_mass(),
        legs,
        knees,
        knees_reason,
        height,
        height_reason,
        inexact_quarter_turns: urdf.clone().snap_quarter_turns(),
    })
}

/// The loaded robot with `chains` as legs named `names` (zero stance).
fn build(builder: &Builder, chains: &[Chain], names: &[&str], file: &Path) -> Result<Robot, RobotError> {
    let legs = chains
        .iter()
        .zip(names)
        .map(|(c, name)| LegToml {
            name: name.to_string(),
            joints: c.joints.to_vec(),
            foot: c.foot.clone(),
            stance: None,
            foot_radius: None,
        })
        .collect();
    let config = RobotToml { urdf: file.to_path_buf(), foot_radius: None, exact_quarter_turns: false, legs };
    builder.build(&config, file, file)
}

/// The chains sorted into LF, LH, RH, RF by their HFE joints' positions in the root frame.
fn cycle_order(robot: &Robot, chains: Vec<Chain>, file: &Path) -> Result<Vec<Chain>, RobotError> {
    let mut slots: [Option<Chain>; 4] = Default::default();
    for (l, chain) in chains.into_iter().enumerate() {
        let hip = LegGeometry::measure(robot, l).hip;
        let element = format!("joint '{}'", chain.joints[1]);
        if hip[0].abs() < 1e-6 || hip[1].abs() < 1e-6 {
            return Err(RobotError::new(
                file,
                element,
                format!("its origin ({:.4}, {:.4}, {:.4}) m in the root frame lies on the root's x = 0 or y = 0 plane: cannot tell front from hind and left from right", hip[0], hip[1], hip[2]),
            ));
        }
        let slot = match (hip[0] > 0.0, hip[1] > 0.0) {
            (true, true) => 0,
            (false, true) => 1,
            (false, false) => 2,
            (true, false) => 3,
        };
        if let Some(other) = &slots[slot] {
            return Err(RobotError::new(
                file,
                element,
                format!(
                    "its leg and the leg of joint '{}' are both on the {} of the root frame: pushrec needs one leg at each corner",
                    other.joints[1], LEG_NAMES[slot]
                ),
            ));
        }
        slots[slot] = Some(chain);
    }
    Ok(slots.into_iter().flatten().collect())
}

/// The first joint of each leg turns about the root's x axis, the others about y (zero pose).
fn check_axes(robot: &Robot, file: &Path) -> Result<(), RobotError> {
    let kin = crate::algo::forward_kinematics(&robot.model, &[0.0; crate::model::NV]);
    for (leg, leg_name) in LEG_NAMES.iter().enumerate() {
        for (j, body) in stance::leg_bodies(&robot.model, leg).into_iter().enumerate() {
            let crate::model::JointMotion::Revolute { axis } = robot.model.bodies[body].motion else {
                continue;
            };
            let a = kin.world[body].rotation.mul_vec(&crate::linalg::Vec3(axis)).0;
            let along = if j == 0 { 0 } else { 1 };
            if a[along].abs() < a[(along + 1) % 3].abs().max(a[(along + 2) % 3].abs()) {
                let role = ["hip roll (HAA) about x", "hip pitch (HFE) about y", "knee (KFE) about y"][j];
                return Err(RobotError::new(
                    file,
                    format!("joint '{}'", robot.model.legs[leg].joints[j]),
                    format!(
                        "joint {} of leg {} from the root turns about ({:.3}, {:.3}, {:.3}) in the root frame at the zero pose; pushrec's legs need it to be the {role}",
                        j + 1,
                        leg_name,
                        a[0],
                        a[1],
                        a[2]
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The base height (m): `asked`, checked, or the lowest leg's 90°-knee height, to 0.1 mm.
fn height(asked: Option<f64>, geometry: &[LegGeometry; 4], file: &Path) -> Result<(f64, String), RobotError> {
    match asked {
        Some(h) if h.is_finite() && h > 0.0 => Ok((h, "as asked (--height)".to_string())),
        Some(h) => {
            Err(RobotError::new(file, "--height", format!("{h} m: must be a positive number of metres")))
        }
        None => {
            let h = geometry.iter().map(|g| g.height_at_knee_angle(FRAC_PI_2)).fold(f64::INFINITY, f64::min);
            let h = (h * 1e4).round() / 1e4;
            Ok((h, "knees at 90°: the leg Jacobian's thigh·shank·sin(knee) is largest there, as far from stretched as from folded".to_string()))
        }
    }
}

type Solved = (Knees, String, [LegStance; 4]);

/// The knee direction: `asked`, or the only one the joint limits admit, or
/// the one the zero pose bends the knees, or inward.
fn choose_knees(
    robot: &Robot,
    geometry: &[LegGeometry; 4],
    height: f64,
    asked: Option<Knees>,
    file: &Path,
) -> Result<Solved, RobotError> {
    let solve = |k: Knees| -> Result<[LegStance; 4], RobotError> {
        let legs = (0..4)
            .map(|l| solve_leg(robot, l, &geometry[l], height, k, file))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(legs.try_into().unwrap_or_else(|_| unreachable!("four legs")))
    };
    let attempts: Vec<(Knees, Result<[LegStance; 4], RobotError>)> = Knees::ALL.map(|k| (k, solve(k))).into();
    let admitted: Vec<Knees> = attempts.iter().filter(|(_, r)| r.is_ok()).map(|(k, _)| *k).collect();
    let names = |ks: &[Knees]| ks.iter().map(|k| k.name()).collect::<Vec<_>>().join(", ");
    let take = |k: Knees| {
        attempts.iter().find(|(a, _)| *a == k).map(|(_, r)| r.clone()).unwrap_or_else(|| unreachable!())
    };
    if let Some(k) = asked {
        return match take(k) {
            Ok(s) => Ok((k, "as asked (--knees)".to_string(), s)),
            Err(mut e) => {
                if !admitted.is_empty() {
                    let _ = write!(e.problem, " (the limits admit --knees {})", names(&admitted));
                }
                Err(e)
            }
        };
    }
    let reason_and_pick = match admitted.as_slice() {
        [] => {
            let mut e = take(Knees::ALL[0]).err().unwrap_or_else(|| unreachable!());
            e.problem += " (no knee direction fits the joint limits at this height)";
            return Err(e);
        }
        [only] => (*only, "the only direction the URDF's joint limits admit at this height".to_string()),
        several => match zero_pose_hint(geometry, several) {
            Some(k) => (k, format!("the URDF's zero pose bends every knee this way (the limits admit {})", names(several))),
            None if several.contains(&Knees::Inward) => (
                Knees::Inward,
                format!("the limits admit {} and the zero pose bends no knee by {:.0}°: inward, as the paper's robot stands", names(several), BEND_HINT.to_degrees()),
            ),
            None => (several[0], format!("the first of {} the limits admit", names(several))),
        },
    };
    let (k, reason) = reason_and_pick;
    Ok((k, reason, take(k)?))
}

/// The admitted direction that the zero pose's bend suggests for every leg, if it bends them all.
fn zero_pose_hint(geometry: &[LegGeometry; 4], admitted: &[Knees]) -> Option<Knees> {
    if geometry.iter().any(|g| g.zero_bend.abs() < BEND_HINT) {
        return None;
    }
    admitted.iter().copied().find(|k| geometry.iter().all(|g| k.side(g.front) == g.zero_bend.signum()))
}

impl RobotInit {
    /// robot.toml's commented `exact_quarter_turns` line, with why.
    fn quarter_turns_hint(&self) -> String {
        format!(
            "# {} of the URDF's angles are within {:e} rad of a multiple of π/2 but\n\
             # printed short of it (as 1.57079632679). Read as exact quarter turns,\n\
             # the kernels skip their 5e-12 products and mirrored legs share the\n\
             # leg lanes (README, *Choosing the robot*):\n\
             # exact_quarter_turns = true",
            self.inexact_quarter_turns,
            crate::spatial::QUARTER_TURN_TOLERANCE
        )
    }

    /// The `robot.toml` text, naming the URDF as `urdf_ref` (relative to the toml's folder).
    pub fn robot_toml(&self, urdf_ref: &str) -> String {
        let mut t = String::new();
        let _ =
            writeln!(t, "# Written by `pushrec robot init` from {urdf_ref} (robot '{}').", self.robot_name);
        let _ = writeln!(t, "# Legs in the conventions' cycle order LF, LH, RH, RF; joints HAA, HFE, KFE.");
        let _ = writeln!(t, "# Stance by inverse kinematics, within the URDF's joint limits: feet under the");
        let _ =
            writeln!(t, "# HFE joints at their zero-pose width, base {:.4} m above the ground,", self.height);
        let _ = writeln!(t, "#   {};", self.height_reason);
        let _ = writeln!(t, "# knees {},\n#   {}.", self.knees.name(), self.knees_reason);
        let _ = writeln!(t, "urdf = {}", toml_string(urdf_ref));
        if self.inexact_quarter_turns > 0 {
            let _ = writeln!(t, "{}", self.quarter_turns_hint());
        }
        for leg in &self.legs {
            let [a, b, c] = leg.stance.angles;
            let joints: Vec<String> = leg.joints.iter().map(|j| toml_string(j)).collect();
            let _ = writeln!(t, "\n[[legs]]\nname = \"{}\"\njoints = [{}]", leg.name, joints.join(", "));
            let _ = writeln!(t, "foot = {}\nstance = [{a:.6}, {b:.6}, {c:.6}]", toml_string(&leg.foot));
        }
        t
    }

    /// What was found and chosen, for people.
    pub fn summary(&self) -> String {
        let mut t = String::new();
        let _ = writeln!(t, "robot '{}': root link '{}', {:.3} kg", self.robot_name, self.root, self.mass);
        let _ = writeln!(t, "legs (cycle order), joints HAA HFE KFE, foot, HFE origin in the root frame:");
        for leg in &self.legs {
            let [x, y, z] = leg.hip;
            let foot = if leg.foot_radius > 0.0 {
                format!("ball r = {} m", leg.foot_radius)
            } else {
                "point".into()
            };
            let _ = writeln!(
                t,
                "  {}  {}  foot {} ({foot})  hip ({x:.4}, {y:.4}, {z:.4}) m  thigh {:.4} m  shank {:.4} m",
                leg.name,
                leg.joints.join(" "),
                leg.foot,
                leg.lengths[0],
                leg.lengths[1]
            );
        }
        let _ = writeln!(t, "height: {:.4} m ({})", self.height, self.height_reason);
        if self.inexact_quarter_turns > 0 {
            let n = self.inexact_quarter_turns;
            let _ = writeln!(
                t,
                "angles printed short of a quarter turn: {n} (see robot.toml's exact_quarter_turns)"
            );
        }
        let _ = writeln!(t, "knees: {} ({})", self.knees.name(), self.knees_reason);
        let _ = writeln!(t, "stance (rad), knee angle, leg Jacobian condition number:");
        for leg in &self.legs {
            let [a, b, c] = leg.stance.angles;
            let _ = writeln!(
                t,
                "  {}  [{a:.4}, {b:.4}, {c:.4}]  {:.1}°  {:.1}",
                leg.name,
                leg.stance.knee_angle.to_degrees(),
                leg.stance.condition
            );
        }
        t
    }
}

/// A TOML basic string.
fn toml_string(s: &str) -> String {
    let mut out = String::from('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}
