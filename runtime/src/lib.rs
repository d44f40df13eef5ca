//! # pushrec
//!
//! The runtime of pushrec: the push-recovery controller, the floating-base
//! simulator, and the command-line tools, all over the generated kernels of
//! the robot the crate was built for (`PUSHREC_ROBOT`).

#![warn(missing_docs)]

pub mod control;
pub mod kernels_cli;
pub mod outputs;
pub mod protocol;
pub mod record;
pub mod report;
pub mod reproduce;
pub mod robot;
pub mod run;
pub mod scenario;
pub mod serve;
pub mod sim;
pub mod sweep;
pub mod terrain;
