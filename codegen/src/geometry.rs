//! Link shapes for drawing a robot, not for its dynamics: the URDF's
//! `<visual>` geometry (else its `<collision>` geometry) as boxes, cylinders
//! and spheres, each placed in the frame of the body its link is welded to.
//! Meshes are skipped. A body with mass but no such geometry gets a shape from
//! its inertia (see [`inertia_shape`]).

use crate::error::RobotError;
use crate::model::Model;
use crate::spatial::{MassProperties, Transform};
use crate::urdf::{JointType, Urdf};
use std::collections::HashMap;
use std::path::Path;

/// A primitive solid in its own frame; cylinders lie along their local z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShapeKind {
    /// Box of side lengths `size`, m, centred on its frame.
    Box {
        /// Side lengths along x, y, z, m.
        size: [f64; 3],
    },
    /// Cylinder along z, centred on its frame.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Length, m.
        length: f64,
    },
    /// Sphere centred on its frame.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
}

/// Where a shape came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShapeSource {
    /// A `<visual>` element.
    Visual,
    /// A `<collision>` element (the link has no usable `<visual>`).
    Collision,
    /// The body's mass properties (no geometry in the URDF).
    Inertia,
}

/// One shape of a body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shape {
    /// The solid.
    pub kind: ShapeKind,
    /// Its frame in the body frame.
    pub pose: Transform,
    /// Where it came from.
    pub source: ShapeSource,
}

/// The shapes of every body of `model` (same order as `model.bodies`), read
/// from the URDF text the model was built from; `file` names it in errors.
pub fn body_shapes(model: &Model, urdf_text: &str, file: &Path) -> Result<Vec<Vec<Shape>>, RobotError> {
    let urdf = Urdf::parse(urdf_text, file)?;
    let doc = roxmltree::Document::parse(urdf_text).map_err(|e| RobotError::new(file, "document", e))?;
    let body_of: HashMap<&str, usize> =
        model.bodies.iter().enumerate().map(|(k, b)| (b.name.as_str(), k)).collect();
    let mut shapes = vec![Vec::new(); model.bodies.len()];
    for link in doc.root_element().children().filter(|n| n.has_tag_name("link")) {
        let name = link.attribute("name").unwrap_or("");
        let (frame_link, welded) = welded(&urdf, name);
        let Some(&body) = body_of.get(frame_link.as_str()) else { continue };
        let element = format!("link '{name}'");
        let own = link_shapes(link, "visual", ShapeSource::Visual, file, &element)?;
        let own = if own.is_empty() {
            link_shapes(link, "collision", ShapeSource::Collision, file, &element)?
        } else {
            own
        };
        shapes[body].extend(own.into_iter().map(|s| Shape { pose: welded.compose(&s.pose), ..s }));
    }
    for (k, body) in model.bodies.iter().enumerate() {
        if shapes[k].is_empty() && body.mass.mass > 0.0 {
            shapes[k].push(inertia_shape(&body.mass, &next_points(model, k)));
        }
    }
    Ok(shapes)
}

/// The link a link is welded to through fixed joints, and its pose there.
fn welded(urdf: &Urdf, link: &str) -> (String, Transform) {
    let mut pose = Transform::IDENTITY;
    let mut current = link.to_string();
    for _ in 0..=urdf.joints.len() {
        let Some(joint) = urdf.joints.iter().find(|j| j.child == current && j.kind == JointType::Fixed)
        else {
            break;
        };
        pose = Transform::from_xyz_rpy(joint.origin.xyz, joint.origin.rpy).compose(&pose);
        current = joint.parent.clone();
    }
    (current, pose)
}

/// Origins of the child bodies and the foot points of body `k`, in its frame.
fn next_points(model: &Model, k: usize) -> Vec<[f64; 3]> {
    let children = model.bodies.iter().filter(|b| b.parent == Some(k)).map(|b| b.placement.translation);
    let feet = model.feet.iter().filter(|f| f.body == k).map(|f| f.point);
    children.chain(feet).collect()
}

/// The shapes under `<tag>` elements of a link (meshes skipped).
fn link_shapes(
    link: roxmltree::Node,
    tag: &str,
    source: ShapeSource,
    file: &Path,
    element: &str,
) -> Result<Vec<Shape>, RobotError> {
    let mut out = Vec::new();
    for node in link.children().filter(|n| n.has_tag_name(tag)) {
        let Some(geometry) = node.children().find(|n| n.has_tag_name("geometry")) else { continue };
        let Some(solid) = geometry.children().find(|n| n.is_element()) else { continue };
        let number = |key: &str| -> Result<f64, RobotError> {
            let text = solid.attribute(key).unwrap_or("");
            text.trim().parse::<f64>().ok().filter(|v| v.is_finite() && *v >= 0.0).ok_or_else(|| {
                RobotError::new(file, element, format!("<{tag}> {key}=\"{text}\" is not a length"))
            })
        };
        let kind = match solid.tag_name().name() {
            "box" => ShapeKind::Box { size: triple(solid.attribute("size"), file, element)? },
            "cylinder" => ShapeKind::Cylinder { radius: number("radius")?, length: number("length")? },
            "sphere" => ShapeKind::Sphere { radius: number("radius")? },
            _ => continue,
        };
        let origin = node.children().find(|n| n.has_tag_name("origin"));
        let xyz = origin.map(|o| triple(o.attribute("xyz"), file, element)).transpose()?;
        let rpy = origin.map(|o| triple(o.attribute("rpy"), file, element)).transpose()?;
        let pose = Transform::from_xyz_rpy(xyz.unwrap_or_default(), rpy.unwrap_or_default());
        out.push(Shape { kind, pose, source });
    }
    Ok(out)
}

/// Three numbers from an attribute (absent: zeros).
fn triple(text: Option<&str>, file: &Path, element: &str) -> Result<[f64; 3], RobotError> {
    let Some(text) = text else { return Ok([0.0; 3]) };
    let values: Vec<f64> = text.split_whitespace().filter_map(|t| t.parse().ok()).collect();
    match values.as_slice() {
        [a, b, c] if values.iter().all(|v| v.is_finite()) => Ok([*a, *b, *c]),
        _ => Err(RobotError::new(file, element, format!("\"{text}\" is not three numbers"))),
    }
}

/// A shape from mass properties (principal axes taken as the body axes;
/// off-diagonal products of inertia are ignored).
///
/// An inertia with two equal moments is a solid cylinder about the third axis:
/// radius `√(2 I_a / m)`. If one of `next` (the child joints and feet, body
/// frame) lies on that axis through the body origin, the cylinder spans from
/// the origin to it, like a bone; otherwise it is centred on the CoM with the
/// length `√(12 I_⊥ / m − 3 r²)`. Any other inertia is the uniform box with
/// the same moments, sides `√(6 (I_j + I_k − I_i) / m)`, centred on the CoM.
pub fn inertia_shape(mass: &MassProperties, next: &[[f64; 3]]) -> Shape {
    let m = mass.mass;
    let d = [mass.inertia[0][0], mass.inertia[1][1], mass.inertia[2][2]];
    let near = |a: f64, b: f64| (a - b).abs() <= 0.01 * a.abs().max(b.abs());
    let axis = (0..3).find(|&i| near(d[(i + 1) % 3], d[(i + 2) % 3]) && d[i] < d[(i + 1) % 3]);
    let com = Transform { translation: mass.com, ..Transform::IDENTITY };
    let Some(i) = axis else {
        let side = |i: usize| (6.0 * (d[(i + 1) % 3] + d[(i + 2) % 3] - d[i]) / m).max(0.0).sqrt();
        return Shape {
            kind: ShapeKind::Box { size: [side(0), side(1), side(2)] },
            pose: com,
            source: ShapeSource::Inertia,
        };
    };
    let radius = (2.0 * d[i] / m).sqrt();
    let on_axis = next.iter().find(|p| {
        let off: f64 = (0..3).filter(|&j| j != i).map(|j| p[j] * p[j]).sum();
        off.sqrt() < 1e-9 && p[i].abs() > 1e-9
    });
    let (length, centre) = match on_axis {
        Some(p) => (p[i].abs(), p.map(|v| 0.5 * v)),
        None => ((12.0 * d[(i + 1) % 3] / m - 3.0 * radius * radius).max(0.0).sqrt(), mass.com),
    };
    // Turn the cylinder's local z onto body axis i.
    let rotation = match i {
        0 => [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]],
        1 => [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]],
        _ => Transform::IDENTITY.rotation,
    };
    Shape {
        kind: ShapeKind::Cylinder { radius, length },
        pose: Transform { rotation, translation: centre },
        source: ShapeSource::Inertia,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_box_inertia_gives_back_its_sides() {
        let (m, [a, b, c]) = (40.0, [0.5, 0.37, 0.1]);
        let i = |p: f64, q: f64| m * (p * p + q * q) / 12.0;
        let mass = MassProperties {
            mass: m,
            com: [0.0; 3],
            inertia: [[i(b, c), 0.0, 0.0], [0.0, i(a, c), 0.0], [0.0, 0.0, i(a, b)]],
        };
        let ShapeKind::Box { size } = inertia_shape(&mass, &[]).kind else { panic!("not a box") };
        for (got, want) in size.iter().zip([a, b, c]) {
            assert!((got - want).abs() < 1e-12, "{size:?}");
        }
    }

    #[test]
    fn cylinder_inertia_spans_to_the_next_joint() {
        let (m, r, l) = (2.0, 0.02, 0.2);
        let perp = m * (3.0 * r * r + l * l) / 12.0;
        let mass = MassProperties {
            mass: m,
            com: [0.0, 0.0, -0.1],
            inertia: [[perp, 0.0, 0.0], [0.0, perp, 0.0], [0.0, 0.0, m * r * r / 2.0]],
        };
        let free = inertia_shape(&mass, &[]);
        let ShapeKind::Cylinder { radius, length } = free.kind else { panic!("not a cylinder") };
        assert!((radius - r).abs() < 1e-12 && (length - l).abs() < 1e-12);
        let bone = inertia_shape(&mass, &[[0.0, 0.0, -0.3]]);
        let ShapeKind::Cylinder { length, .. } = bone.kind else { panic!("not a cylinder") };
        assert!((length - 0.3).abs() < 1e-12 && (bone.pose.translation[2] + 0.15).abs() < 1e-12);
    }
}
