//! Errors of robot loading and generation.

use std::fmt::Display;
use std::path::{Path, PathBuf};

/// A robot description that cannot be used, with the file and element at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {element}: {problem}", file.display())]
pub struct RobotError {
    /// The URDF or robot.toml at fault.
    pub file: PathBuf,
    /// The element: `joint 'LF_KFE'`, `link 'base'`, `legs[2]` …
    pub element: String,
    /// What is wrong with it.
    pub problem: String,
}

impl RobotError {
    /// An error about `element` of `file`.
    pub fn new(file: &Path, element: impl Display, problem: impl Display) -> Self {
        RobotError { file: file.to_path_buf(), element: element.to_string(), problem: problem.to_string() }
    }
}
