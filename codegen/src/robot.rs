//! A loaded robot: the algorithm model plus what the controller needs to know.
//!
//! Reading one from `robot.toml` and its URDF is [`crate::load`] (feature `load`).

use crate::model::{Model, NV};
use std::path::PathBuf;

/// A loaded robot: the algorithm model plus what the controller needs to know.
#[derive(Debug, Clone)]
pub struct Robot {
    /// `<robot name>` of the URDF.
    pub name: String,
    /// The kinematic tree the algorithms run on.
    pub model: Model,
    /// The robot.toml path as given.
    pub toml_path: PathBuf,
    /// The URDF path, resolved.
    pub urdf_path: PathBuf,
    /// Joint effort limits from the URDF, N·m, in q order of the legs (12).
    pub torque_limits: [Option<f64>; 12],
    /// Joint position ranges from the URDF, rad, in leg order (12).
    pub joint_ranges: [Option<[f64; 2]>; 12],
    /// Nominal standing joint angles, rad (12).
    pub stance: [f64; 12],
}

impl Robot {
    /// The nominal standing configuration with the base at `base` = `[x, y, z, roll, pitch, yaw]`.
    pub fn stance_q(&self, base: [f64; 6]) -> [f64; NV] {
        let mut q = [0.0; NV];
        q[..6].copy_from_slice(&base);
        q[6..].copy_from_slice(&self.stance);
        q
    }

    /// Radius of each leg's spherical foot, m (leg order; 0 = a point foot).
    pub fn foot_radius(&self) -> [f64; crate::model::LEGS] {
        std::array::from_fn(|l| self.model.feet[l].radius)
    }
}
