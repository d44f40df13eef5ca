//! A minimal URDF reader: links with their inertials and collision spheres,
//! joints with origin, axis and limits. Other geometry and meshes are ignored.

use crate::error::RobotError;
use std::collections::HashMap;
use std::path::Path;

/// A rigid transform read from an `<origin xyz rpy>`: rotation `R = Rz·Ry·Rx`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Origin {
    /// Translation, m.
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw, rad (fixed-axis X-Y-Z, as URDF defines them).
    pub rpy: [f64; 3],
}

/// An `<inertial>`: mass (kg), centre of mass frame, inertia about the CoM in that frame (kg·m²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertial {
    /// Pose of the CoM frame in the link frame.
    pub origin: Origin,
    /// Mass, kg.
    pub mass: f64,
    /// `[ixx, ixy, ixz, iyy, iyz, izz]`, kg·m².
    pub inertia: [f64; 6],
}

/// A `<link>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// Its name.
    pub name: String,
    /// Its inertial, absent for a massless link.
    pub inertial: Option<Inertial>,
    /// Its `<collision>` spheres, in document order.
    pub spheres: Vec<Sphere>,
}

/// A `<collision>` whose geometry is a `<sphere>`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Pose of the sphere's centre in the link frame.
    pub origin: Origin,
    /// Radius, m (positive).
    pub radius: f64,
}

/// The joint types of URDF.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointType {
    /// `revolute` or `continuous`.
    Revolute,
    /// `prismatic`.
    Prismatic,
    /// `fixed`.
    Fixed,
    /// `floating` or `planar`: never supported inside a leg.
    Other,
}

/// A `<joint>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Its name.
    pub name: String,
    /// Its type.
    pub kind: JointType,
    /// The type as written, for messages.
    pub type_name: String,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Pose of the joint frame in the parent link frame.
    pub origin: Origin,
    /// Unit axis in the joint frame.
    pub axis: [f64; 3],
    /// `<limit effort>`, N·m (or N), if given.
    pub effort: Option<f64>,
    /// `<limit lower upper>`, rad (or m), if given.
    pub range: Option<[f64; 2]>,
}

/// A parsed URDF.
#[derive(Clone, Debug)]
pub struct Urdf {
    /// `<robot name>`.
    pub name: String,
    /// Links by name.
    pub links: HashMap<String, Link>,
    /// Joints in document order.
    pub joints: Vec<Joint>,
}

impl Urdf {
    /// Every `<origin rpy>` angle within [`crate::spatial::QUARTER_TURN_TOLERANCE`] of a multiple of π/2 made
    /// that multiple ([`crate::spatial::snap_quarter_turn`]): the joints', the
    /// inertials' and the collision spheres'. Returns how many angles changed.
    pub fn snap_quarter_turns(&mut self) -> usize {
        let mut changed = 0;
        let mut snap = |o: &mut Origin| {
            for a in &mut o.rpy {
                let snapped = crate::spatial::snap_quarter_turn(*a);
                changed += usize::from(snapped != *a);
                *a = snapped;
            }
        };
        self.joints.iter_mut().for_each(|j| snap(&mut j.origin));
        for link in self.links.values_mut() {
            link.inertial.iter_mut().for_each(|i| snap(&mut i.origin));
            link.spheres.iter_mut().for_each(|s| snap(&mut s.origin));
        }
        changed
    }

    /// Parses URDF text; `file` only names the source in errors.
    pub fn parse(text: &str, file: &Path) -> Result<Self, RobotError> {
        let doc = roxmltree::Document::parse(text).map_err(|e| RobotError::new(file, "document", e))?;
        let root = doc.root_element();
        if root.tag_name().name() != "robot" {
            return Err(RobotError::new(file, "document", "the root element is not <robot>"));
        }
        let name = root.attribute("name").unwrap_or("robot").to_string();
        let mut links = HashMap::new();
        for node in root.children().filter(|n| n.has_tag_name("link")) {
            let link = parse_link(node, file)?;
            let element = format!("link '{}'", link.name);
            if links.insert(link.name.clone(), link).is_some() {
                return Err(RobotError::new(file, element, "defined twice"));
            }
        }
        let joints = root
            .children()
            .filter(|n| n.has_tag_name("joint"))
            .map(|n| parse_joint(n, file))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Urdf { name, links, joints })
    }
}

fn parse_link(node: roxmltree::Node, file: &Path) -> Result<Link, RobotError> {
    let name = required_attr(node, "name", file, "link")?;
    let element = format!("link '{name}'");
    let inertial = match child(node, "inertial") {
        None => None,
        Some(inertial) => {
            let origin = parse_origin(child(inertial, "origin"), file, &element)?;
            let mass = match child(inertial, "mass") {
                Some(m) => number_attr(m, "value", file, &element)?,
                None => return Err(RobotError::new(file, element, "<inertial> without <mass>")),
            };
            let inertia = match child(inertial, "inertia") {
                Some(i) => {
                    let mut v = [0.0; 6];
                    for (k, key) in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"].iter().enumerate() {
                        v[k] = number_attr(i, key, file, &element)?;
                    }
                    v
                }
                None => [0.0; 6],
            };
            Some(Inertial { origin, mass, inertia })
        }
    };
    let spheres = collision_spheres(node, file, &element)?;
    Ok(Link { name, inertial, spheres })
}

fn collision_spheres(link: roxmltree::Node, file: &Path, element: &str) -> Result<Vec<Sphere>, RobotError> {
    let mut spheres = Vec::new();
    for collision in link.children().filter(|n| n.has_tag_name("collision")) {
        let Some(sphere) = child(collision, "geometry").and_then(|g| child(g, "sphere")) else {
            continue;
        };
        let radius = number_attr(sphere, "radius", file, element)?;
        if radius <= 0.0 {
            return Err(RobotError::new(
                file,
                element,
                format!("<sphere radius=\"{radius}\"> must be positive"),
            ));
        }
        spheres.push(Sphere { origin: parse_origin(child(collision, "origin"), file, element)?, radius });
    }
    Ok(spheres)
}

fn parse_joint(node: roxmltree::Node, file: &Path) -> Result<Joint, RobotError> {
    let name = required_attr(node, "name", file, "joint")?;
    let element = format!("joint '{name}'");
    let type_name = required_attr(node, "type", file, &element)?;
    let kind = match type_name.as_str() {
        "revolute" | "continuous" => JointType::Revolute,
        "prismatic" => JointType::Prismatic,
        "fixed" => JointType::Fixed,
        "floating" | "planar" => JointType::Other,
        other => {
            return Err(RobotError::new(file, element, format!("unknown joint type '{other}'")));
        }
    };
    let link_of = |tag: &str| -> Result<String, RobotError> {
        match child(node, tag) {
            Some(n) => required_attr(n, "link", file, &element),
            None => Err(RobotError::new(file, &element, format!("missing <{tag}>"))),
        }
    };
    let parent = link_of("parent")?;
    let child_link = link_of("child")?;
    let origin = parse_origin(child(node, "origin"), file, &element)?;
    // A fixed joint has no axis to use; some URDFs write `<axis xyz="0 0 0"/>` there (Go2).
    let axis = match child(node, "axis") {
        Some(a) if kind != JointType::Fixed => {
            unit_axis(parse_triple(a, "xyz", file, &element)?, file, &element)?
        }
        _ => [1.0, 0.0, 0.0],
    };
    let limit = child(node, "limit");
    let effort = limit.map(|l| optional_number(l, "effort", file, &element)).transpose()?.flatten();
    let lower = limit.map(|l| optional_number(l, "lower", file, &element)).transpose()?.flatten();
    let upper = limit.map(|l| optional_number(l, "upper", file, &element)).transpose()?.flatten();
    if let Some(e) = effort.filter(|e| *e < 0.0) {
        return Err(RobotError::new(file, element, format!("<limit effort=\"{e}\"> must not be negative")));
    }
    let range = match (lower, upper, type_name.as_str()) {
        (_, _, "continuous") => None,
        (Some(lo), Some(hi), _) => Some([lo, hi]),
        _ => None,
    };
    Ok(Joint { name, kind, type_name, parent, child: child_link, origin, axis, effort, range })
}

fn unit_axis(v: [f64; 3], file: &Path, element: &str) -> Result<[f64; 3], RobotError> {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n < 1e-9 {
        return Err(RobotError::new(file, element, "the joint axis has zero length"));
    }
    Ok(v.map(|x| x / n))
}

fn child<'a, 'i>(node: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children().find(|n| n.has_tag_name(tag))
}

fn parse_origin(node: Option<roxmltree::Node>, file: &Path, element: &str) -> Result<Origin, RobotError> {
    let Some(node) = node else {
        return Ok(Origin { xyz: [0.0; 3], rpy: [0.0; 3] });
    };
    let triple = |key| match node.attribute(key) {
        Some(_) => parse_triple(node, key, file, element),
        None => Ok([0.0; 3]),
    };
    Ok(Origin { xyz: triple("xyz")?, rpy: triple("rpy")? })
}

fn parse_triple(
    node: roxmltree::Node,
    key: &str,
    file: &Path,
    element: &str,
) -> Result<[f64; 3], RobotError> {
    let text = node.attribute(key).unwrap_or("");
    let values: Vec<f64> = text
        .split_whitespace()
        .map(|t| t.parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| RobotError::new(file, element, format!("{key}=\"{text}\" is not three numbers")))?;
    match values.as_slice() {
        [a, b, c] if values.iter().all(|v| v.is_finite()) => Ok([*a, *b, *c]),
        _ => Err(RobotError::new(file, element, format!("{key}=\"{text}\" is not three finite numbers"))),
    }
}

fn required_attr(node: roxmltree::Node, key: &str, file: &Path, element: &str) -> Result<String, RobotError> {
    node.attribute(key).map(str::to_string).ok_or_else(|| {
        RobotError::new(file, element, format!("<{}> has no '{key}' attribute", node.tag_name().name()))
    })
}

fn number_attr(node: roxmltree::Node, key: &str, file: &Path, element: &str) -> Result<f64, RobotError> {
    optional_number(node, key, file, element)?.ok_or_else(|| {
        RobotError::new(file, element, format!("<{}> has no '{key}' attribute", node.tag_name().name()))
    })
}

fn optional_number(
    node: roxmltree::Node,
    key: &str,
    file: &Path,
    element: &str,
) -> Result<Option<f64>, RobotError> {
    match node.attribute(key) {
        None => Ok(None),
        Some(text) => match text.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            _ => Err(RobotError::new(
                file,
                element,
                format!("<{}> {key}=\"{text}\" is not a finite number", node.tag_name().name()),
            )),
        },
    }
}
