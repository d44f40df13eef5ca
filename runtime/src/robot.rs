//! The robot the binary was built for: generated kernels plus its model.

use pushrec_codegen::reference::GenericKernels;
use pushrec_codegen::{Robot, RobotError};
use pushrec_generated::kernels as generated;
use std::path::Path;

/// Loads the robot the kernels were generated from (its texts are embedded
/// in the binary, so this works wherever the binary runs).
pub fn built_robot() -> Result<Robot, RobotError> {
    Robot::from_texts(
        generated::ROBOT_TOML,
        Path::new(generated::ROBOT_TOML_PATH),
        generated::URDF,
        Path::new(generated::URDF_PATH),
    )
}

/// The generic `f64` reference for the built robot.
pub fn generic_kernels() -> Result<GenericKernels, RobotError> {
    Ok(GenericKernels::new(&built_robot()?))
}
