//! Finding the four legs, their joints and feet in a URDF's joint tree.

use crate::error::RobotError;
use crate::load::Builder;
use crate::urdf::{JointType, Urdf};
use std::collections::HashMap;
use std::path::Path;

/// One leg as found in the URDF, before it is named: three moving joints from
/// the root outward and the foot link.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Chain {
    /// Joint names from the root outward.
    pub(crate) joints: [String; 3],
    /// The link (fixed to the last joint's child) used as the foot.
    pub(crate) foot: String,
}

/// The chains of three moving joints that start at the root body, in URDF
/// document order, each with its foot. Fixed joints are folded: a joint hangs
/// from the body its parent link is welded to.
pub(crate) fn find_chains(urdf: &Urdf, builder: &Builder, file: &Path) -> Result<Vec<Chain>, RobotError> {
    let children = moving_children(urdf, builder, file)?;
    let starts = children.get(builder.root.as_str()).cloned().unwrap_or_default();
    if starts.len() != 4 {
        let names: Vec<&str> = starts.iter().map(|&k| urdf.joints[k].name.as_str()).collect();
        return Err(RobotError::new(
            file,
            format!("link '{}' (the root)", builder.root),
            format!(
                "{} chains of moving joints start from it ({}); a quadruped needs four legs",
                starts.len(),
                if names.is_empty() { "none".to_string() } else { names.join(", ") }
            ),
        ));
    }
    starts.iter().map(|&start| chain_from(urdf, builder, &children, start, file)).collect()
}

/// Moving joints by the link of the body they hang from; non-revolute moving joints are refused.
fn moving_children(
    urdf: &Urdf,
    builder: &Builder,
    file: &Path,
) -> Result<HashMap<String, Vec<usize>>, RobotError> {
    let mut children: HashMap<String, Vec<usize>> = HashMap::new();
    for (k, joint) in urdf.joints.iter().enumerate() {
        match joint.kind {
            JointType::Fixed => continue,
            JointType::Revolute => {}
            _ => {
                return Err(RobotError::new(
                    file,
                    format!("joint '{}'", joint.name),
                    format!("is of type '{}'; leg joints must be revolute or continuous", joint.type_name),
                ))
            }
        }
        children.entry(builder.welded(&joint.parent).frame_link).or_default().push(k);
    }
    Ok(children)
}

fn chain_from(
    urdf: &Urdf,
    builder: &Builder,
    children: &HashMap<String, Vec<usize>>,
    start: usize,
    file: &Path,
) -> Result<Chain, RobotError> {
    let mut joints = vec![start];
    loop {
        let child = &urdf.joints[*joints.last().unwrap_or(&start)].child;
        match children.get(child.as_str()).map(Vec::as_slice).unwrap_or_default() {
            [] => break,
            [next] => joints.push(*next),
            many => {
                let names: Vec<&str> = many.iter().map(|&k| urdf.joints[k].name.as_str()).collect();
                return Err(RobotError::new(
                    file,
                    format!("link '{child}'"),
                    format!(
                        "carries {} moving joints ({}); a leg must be a single chain",
                        many.len(),
                        names.join(", ")
                    ),
                ));
            }
        }
    }
    let names: Vec<String> = joints.iter().map(|&k| urdf.joints[k].name.clone()).collect();
    let Ok(three) = <[String; 3]>::try_from(names.clone()) else {
        return Err(RobotError::new(
            file,
            format!("joint '{}'", names[0]),
            format!(
                "the leg from the root through it has {} moving joints ({}); pushrec's legs have 3 (HAA, HFE, KFE)",
                names.len(),
                names.join(", ")
            ),
        ));
    };
    let last_link = &urdf.joints[joints[2]].child;
    let foot = foot_link(urdf, builder, last_link, &three[2], file)?;
    Ok(Chain { joints: three, foot })
}

/// The foot of a leg: of the links fixed to `last_link` (its own included),
/// the one farthest from the knee joint's origin; ties go to a name with
/// "foot" in it, then to the first in name order.
fn foot_link(
    urdf: &Urdf,
    builder: &Builder,
    last_link: &str,
    knee: &str,
    file: &Path,
) -> Result<String, RobotError> {
    let mut candidates: Vec<(f64, bool, &str)> = urdf
        .links
        .keys()
        .filter_map(|name| {
            let welded = builder.welded(name);
            (welded.frame_link == last_link).then(|| {
                let [x, y, z] = welded.pose.translation;
                ((x * x + y * y + z * z).sqrt(), name.to_lowercase().contains("foot"), name.as_str())
            })
        })
        .collect();
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)).then(a.2.cmp(b.2)));
    let far = candidates[0].0;
    let best = candidates.iter().filter(|c| far - c.0 < 1e-9).max_by_key(|c| c.1).unwrap_or(&candidates[0]);
    if best.0 < 1e-6 {
        return Err(RobotError::new(
            file,
            format!("link '{last_link}'"),
            format!(
                "moved by joint '{knee}', it has no link fixed to it away from the knee to use as the foot; add a foot link on a fixed joint at the contact point"
            ),
        ));
    }
    Ok(best.2.to_string())
}
