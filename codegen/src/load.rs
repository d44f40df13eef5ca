//! A robot description, `robot.toml` plus its URDF, read, folded and checked.
//!
//! Fixed joints are folded into their parent body (as Pinocchio's URDF loader
//! does); every movable joint must belong to one of the four legs named in
//! `robot.toml`, each a chain of three revolute joints from the root body.

use crate::error::RobotError;
use crate::model::{Body, Foot, JointMotion, Leg, Model, BASE_JOINTS, LEGS};
use crate::robot::Robot;
use crate::spatial::{MassProperties, Transform};
use crate::urdf::{JointType, Urdf};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// `robot.toml`, as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotToml {
    /// Path of the URDF, relative to the folder of `robot.toml`.
    pub urdf: PathBuf,
    /// Foot radius of every leg, m (optional; a leg's own `foot_radius` wins).
    #[serde(default)]
    pub foot_radius: Option<f64>,
    /// Read the URDF's angles within [`crate::spatial::QUARTER_TURN_TOLERANCE`] of a multiple of π/2 as that
    /// multiple, with exact sines and cosines ([`Urdf::snap_quarter_turns`];
    /// optional, off by default: the URDF as written).
    #[serde(default)]
    pub exact_quarter_turns: bool,
    /// The four legs in the conventions' order LF, LH, RH, RF.
    pub legs: Vec<LegToml>,
}

/// One `[[legs]]` entry of `robot.toml`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegToml {
    /// Leg name, e.g. `LF`.
    pub name: String,
    /// Its joints from the body outward: HAA, HFE, KFE.
    pub joints: Vec<String>,
    /// The link whose origin is the contact point.
    pub foot: String,
    /// Nominal standing joint angles, rad (optional; zeros if absent).
    #[serde(default)]
    pub stance: Option<[f64; 3]>,
    /// Radius of this leg's spherical foot, m (optional; see [`foot_radius`]).
    #[serde(default)]
    pub foot_radius: Option<f64>,
}

/// Largest foot radius accepted, m.
pub const MAX_FOOT_RADIUS: f64 = 0.2;

/// The radius of a leg's spherical foot, m: the leg's `foot_radius`, else
/// robot.toml's top-level `foot_radius`, else the radius of the foot link's
/// first `<collision>` sphere if that sphere is centred on the foot link's
/// origin (a sphere off the foot frame, as ANYmal B's, is not the foot point
/// the kernels use and is not taken), else 0 (a point foot).
pub fn foot_radius(config: &RobotToml, leg: &LegToml, foot_link: &crate::urdf::Link) -> Option<f64> {
    let centred = |s: &&crate::urdf::Sphere| s.origin.xyz.iter().all(|x| x.abs() < 1e-12);
    let from_urdf = foot_link.spheres.first().filter(centred).map(|s| s.radius);
    leg.foot_radius.or(config.foot_radius).or(from_urdf)
}

impl Robot {
    /// Reads `robot.toml` and the URDF it names.
    pub fn load(toml_path: &Path) -> Result<Robot, RobotError> {
        Sources::read(toml_path)?.robot()
    }

    /// Builds a robot from the two texts; the paths only name the sources in errors.
    pub fn from_texts(
        toml_text: &str,
        toml_path: &Path,
        urdf_text: &str,
        urdf_path: &Path,
    ) -> Result<Robot, RobotError> {
        let config: RobotToml =
            toml::from_str(toml_text).map_err(|e| RobotError::new(toml_path, "toml", e))?;
        let mut urdf = Urdf::parse(urdf_text, urdf_path)?;
        if config.exact_quarter_turns {
            urdf.snap_quarter_turns();
        }
        Builder::new(&urdf, urdf_path)?.build(&config, toml_path, urdf_path)
    }
}

/// The two source texts of a robot, as read from disk.
#[derive(Debug, Clone)]
pub struct Sources {
    /// Path of robot.toml.
    pub toml_path: PathBuf,
    /// Its text.
    pub toml_text: String,
    /// Path of the URDF it names (relative to robot.toml's folder).
    pub urdf_path: PathBuf,
    /// Its text.
    pub urdf_text: String,
}

impl Sources {
    /// Reads robot.toml and the URDF it names.
    pub fn read(toml_path: &Path) -> Result<Sources, RobotError> {
        let toml_text = std::fs::read_to_string(toml_path)
            .map_err(|e| RobotError::new(toml_path, "file", format!("cannot read: {e}")))?;
        let config: RobotToml =
            toml::from_str(&toml_text).map_err(|e| RobotError::new(toml_path, "toml", e))?;
        let urdf_path = toml_path.parent().unwrap_or(Path::new(".")).join(&config.urdf);
        let urdf_text = std::fs::read_to_string(&urdf_path).map_err(|e| {
            RobotError::new(toml_path, "urdf", format!("cannot read {}: {e}", urdf_path.display()))
        })?;
        Ok(Sources { toml_path: toml_path.to_path_buf(), toml_text, urdf_path, urdf_text })
    }

    /// The robot these texts describe.
    pub fn robot(&self) -> Result<Robot, RobotError> {
        Robot::from_texts(&self.toml_text, &self.toml_path, &self.urdf_text, &self.urdf_path)
    }
}

/// The folded tree: every link mapped to the body it is welded to.
pub(crate) struct Builder<'a> {
    urdf: &'a Urdf,
    file: &'a Path,
    /// The root link (the one no joint points to).
    pub(crate) root: String,
    /// Joint index of each child link.
    parent_joint: HashMap<&'a str, usize>,
}

/// Where a link sits: the body's frame link and the link's pose in that frame.
pub(crate) struct Welded {
    /// The link that gives the body its frame (the root or a movable joint's child).
    pub(crate) frame_link: String,
    /// The link's pose in that frame.
    pub(crate) pose: Transform,
}

impl<'a> Builder<'a> {
    /// Checks the tree (links exist, one root, no loops).
    pub(crate) fn new(urdf: &'a Urdf, file: &'a Path) -> Result<Self, RobotError> {
        let mut parent_joint = HashMap::new();
        for (k, joint) in urdf.joints.iter().enumerate() {
            let element = format!("joint '{}'", joint.name);
            for link in [&joint.parent, &joint.child] {
                if !urdf.links.contains_key(link) {
                    return Err(RobotError::new(
                        file,
                        &element,
                        format!("names link '{link}', which does not exist"),
                    ));
                }
            }
            if parent_joint.insert(joint.child.as_str(), k).is_some() {
                return Err(RobotError::new(
                    file,
                    element,
                    format!("link '{}' has two parent joints", joint.child),
                ));
            }
        }
        let mut roots: Vec<&String> =
            urdf.links.keys().filter(|l| !parent_joint.contains_key(l.as_str())).collect();
        roots.sort();
        let root = match roots.as_slice() {
            [one] => one.to_string(),
            [] => {
                return Err(RobotError::new(file, "kinematic tree", "no root link: the joints form a loop"))
            }
            many => {
                let names: Vec<&str> = many.iter().map(|s| s.as_str()).collect();
                return Err(RobotError::new(
                    file,
                    "kinematic tree",
                    format!("several root links: {}", names.join(", ")),
                ));
            }
        };
        let builder = Builder { urdf, file, root, parent_joint };
        for link in urdf.links.keys() {
            builder.check_reaches_root(link)?;
        }
        Ok(builder)
    }

    fn check_reaches_root(&self, link: &str) -> Result<(), RobotError> {
        let mut current = link;
        for _ in 0..=self.urdf.joints.len() {
            match self.parent_joint.get(current) {
                None => return Ok(()),
                Some(&k) => current = &self.urdf.joints[k].parent,
            }
        }
        Err(RobotError::new(self.file, format!("link '{link}'"), "lies on a loop of joints"))
    }

    /// The body a link is welded to, through fixed joints only.
    pub(crate) fn welded(&self, link: &str) -> Welded {
        let mut pose = Transform::IDENTITY;
        let mut current = link.to_string();
        while let Some(&k) = self.parent_joint.get(current.as_str()) {
            let joint = &self.urdf.joints[k];
            if joint.kind != JointType::Fixed {
                break;
            }
            pose = Transform::from_xyz_rpy(joint.origin.xyz, joint.origin.rpy).compose(&pose);
            current = joint.parent.clone();
        }
        Welded { frame_link: current, pose }
    }

    fn mass_of(&self, frame_link: &str) -> Result<MassProperties, RobotError> {
        let mut names: Vec<&String> = self.urdf.links.keys().collect();
        names.sort();
        let mut total = MassProperties::ZERO;
        for name in names {
            let link = &self.urdf.links[name];
            let Some(inertial) = link.inertial else { continue };
            let element = format!("link '{name}'");
            if inertial.mass < 0.0 {
                return Err(RobotError::new(
                    self.file,
                    element,
                    format!("negative mass {} kg", inertial.mass),
                ));
            }
            let welded = self.welded(name);
            if welded.frame_link != frame_link {
                continue;
            }
            let [ixx, ixy, ixz, iyy, iyz, izz] = inertial.inertia;
            let own = MassProperties {
                mass: inertial.mass,
                com: [0.0; 3],
                inertia: [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]],
            };
            let com_frame = Transform::from_xyz_rpy(inertial.origin.xyz, inertial.origin.rpy);
            total = total.combined(&own.transformed(&welded.pose.compose(&com_frame)));
        }
        check_inertia(&total, self.file, frame_link)?;
        Ok(total)
    }

    /// The robot `config` describes, checked against the URDF.
    pub(crate) fn build(
        &self,
        config: &RobotToml,
        toml_path: &Path,
        urdf_path: &Path,
    ) -> Result<Robot, RobotError> {
        if config.legs.len() != 4 {
            return Err(RobotError::new(
                toml_path,
                "legs",
                format!("needs 4 [[legs]] (LF, LH, RH, RF), found {}", config.legs.len()),
            ));
        }
        let base_mass = self.mass_of(&self.root)?;
        let mut bodies = base_bodies(&self.root, base_mass);
        let base_body = bodies.len() - 1;
        let mut legs = Vec::new();
        let mut feet = Vec::new();
        let mut torque_limits = [None; 12];
        let mut joint_ranges = [None; 12];
        let mut stance = [0.0; 12];
        let mut leg_joints: Vec<&str> = Vec::new();
        for (i, leg) in config.legs.iter().enumerate() {
            let element = format!("legs[{i}] ('{}')", leg.name);
            if leg.joints.len() != 3 {
                return Err(RobotError::new(
                    toml_path,
                    element,
                    format!("needs 3 joints (HAA, HFE, KFE), found {}", leg.joints.len()),
                ));
            }
            let mut parent_body = base_body;
            let mut parent_frame_link = self.root.clone();
            for (j, joint_name) in leg.joints.iter().enumerate() {
                let joint = self.leg_joint(joint_name, toml_path, &element)?;
                let welded = self.welded(&joint.parent);
                if welded.frame_link != parent_frame_link {
                    return Err(RobotError::new(self.file, format!("joint '{joint_name}'"), format!(
                        "is not attached to the body of {} ({element} of {} must be a chain of three joints from the root)",
                        if j == 0 { format!("root link '{}'", self.root) } else { format!("joint '{}'", leg.joints[j - 1]) },
                        toml_path.display()
                    )));
                }
                let origin = Transform::from_xyz_rpy(joint.origin.xyz, joint.origin.rpy);
                let v_index = 6 + 3 * i + j;
                torque_limits[3 * i + j] = joint.effort;
                joint_ranges[3 * i + j] = joint.range;
                bodies.push(Body {
                    name: joint.child.clone(),
                    joint_name: joint.name.clone(),
                    parent: Some(parent_body),
                    placement: welded.pose.compose(&origin),
                    motion: JointMotion::Revolute { axis: joint.axis },
                    v_index,
                    mass: self.mass_of(&joint.child)?,
                });
                parent_body = bodies.len() - 1;
                parent_frame_link = joint.child.clone();
                leg_joints.push(joint_name);
            }
            let foot = self.foot(leg, &parent_frame_link, parent_body, toml_path, &element)?;
            let radius = self.checked_foot_radius(config, leg, toml_path, &element)?;
            feet.push(Foot { radius, ..foot });
            stance[3 * i..3 * i + 3].copy_from_slice(&leg.stance.unwrap_or([0.0; 3]));
            legs.push(Leg { name: leg.name.clone(), joints: [0, 1, 2].map(|j| leg.joints[j].clone()) });
        }
        self.check_no_stray_joints(&leg_joints)?;
        let model = Model::new(bodies, to_array4(feet), to_array4(legs));
        let name = self.urdf.name.clone();
        Ok(Robot {
            name,
            model,
            toml_path: toml_path.to_path_buf(),
            urdf_path: urdf_path.to_path_buf(),
            torque_limits,
            joint_ranges,
            stance,
        })
    }

    fn checked_foot_radius(
        &self,
        config: &RobotToml,
        leg: &LegToml,
        toml_path: &Path,
        element: &str,
    ) -> Result<f64, RobotError> {
        let radius = foot_radius(config, leg, &self.urdf.links[&leg.foot]).unwrap_or(0.0);
        if radius.is_finite() && (0.0..=MAX_FOOT_RADIUS).contains(&radius) {
            Ok(radius)
        } else {
            Err(RobotError::new(
                toml_path,
                element,
                format!("foot_radius = {radius} is out of range [0, {MAX_FOOT_RADIUS}] m"),
            ))
        }
    }

    fn leg_joint(
        &self,
        name: &str,
        toml_path: &Path,
        element: &str,
    ) -> Result<&'a crate::urdf::Joint, RobotError> {
        let joint = self.urdf.joints.iter().find(|j| j.name == name).ok_or_else(|| {
            RobotError::new(toml_path, element, format!("joint '{name}' is not in {}", self.file.display()))
        })?;
        match joint.kind {
            JointType::Revolute => Ok(joint),
            _ => Err(RobotError::new(
                self.file,
                format!("joint '{name}'"),
                format!("is of type '{}', but a leg joint must be revolute or continuous", joint.type_name),
            )),
        }
    }

    fn foot(
        &self,
        leg: &LegToml,
        last_link: &str,
        body: usize,
        toml_path: &Path,
        element: &str,
    ) -> Result<Foot, RobotError> {
        if !self.urdf.links.contains_key(&leg.foot) {
            return Err(RobotError::new(
                toml_path,
                element,
                format!("foot link '{}' is not in {}", leg.foot, self.file.display()),
            ));
        }
        let welded = self.welded(&leg.foot);
        if welded.frame_link != last_link {
            return Err(RobotError::new(
                toml_path,
                element,
                format!(
                    "foot link '{}' is not fixed to the link '{last_link}' moved by the leg's last joint",
                    leg.foot
                ),
            ));
        }
        Ok(Foot { name: leg.foot.clone(), body, point: welded.pose.translation, radius: 0.0 })
    }

    fn check_no_stray_joints(&self, leg_joints: &[&str]) -> Result<(), RobotError> {
        for joint in &self.urdf.joints {
            if joint.kind != JointType::Fixed && !leg_joints.contains(&joint.name.as_str()) {
                return Err(RobotError::new(
                    self.file,
                    format!("joint '{}'", joint.name),
                    format!("is a movable ({}) joint that belongs to no leg of robot.toml", joint.type_name),
                ));
            }
        }
        Ok(())
    }
}

/// The floating base as six single-axis joints PX, PY, PZ, RZ, RY, RX (massless
/// but for the last, which carries the root body): exactly the Euler-rate coordinates.
fn base_bodies(root: &str, mass: MassProperties) -> Vec<Body> {
    BASE_JOINTS
        .iter()
        .enumerate()
        .map(|(k, joint)| Body {
            name: if k == 5 { root.to_string() } else { format!("{root}_{}", joint.name) },
            joint_name: joint.name.to_string(),
            parent: k.checked_sub(1),
            placement: Transform::IDENTITY,
            motion: joint.motion,
            v_index: joint.v_index,
            mass: if k == 5 { mass } else { MassProperties::ZERO },
        })
        .collect()
}

fn check_inertia(body: &MassProperties, file: &Path, link: &str) -> Result<(), RobotError> {
    let element = format!("link '{link}' (with the links fixed to it)");
    let i = &body.inertia;
    let finite = body.mass.is_finite() && body.com.iter().chain(i.iter().flatten()).all(|v| v.is_finite());
    if !finite {
        return Err(RobotError::new(
            file,
            element,
            "folding the fixed joints gives a non-finite mass, centre of mass or inertia (origins or inertias too large)",
        ));
    }
    let asym = (i[0][1] - i[1][0]).abs() + (i[0][2] - i[2][0]).abs() + (i[1][2] - i[2][1]).abs();
    let [a, b, c] = body.principal_moments();
    let scale = (a.abs() + b.abs() + c.abs()).max(1e-12);
    let tol = 1e-9 * scale;
    if body.mass == 0.0 && scale > 1e-12 {
        return Err(RobotError::new(file, element, "has rotational inertia but no mass"));
    }
    if asym > tol || a < -tol {
        return Err(RobotError::new(file, element, format!("inertia about the CoM is not positive semi-definite (principal moments {a:.3e}, {b:.3e}, {c:.3e})")));
    }
    if a + b < c - tol {
        return Err(RobotError::new(
            file,
            element,
            format!("inertia breaks the triangle inequality (principal moments {a:.3e}, {b:.3e}, {c:.3e})"),
        ));
    }
    Ok(())
}

fn to_array4<T>(v: Vec<T>) -> [T; LEGS] {
    v.try_into().unwrap_or_else(|_| unreachable!("exactly four legs were checked"))
}
