//! # pushrec
//!
//! The `pushrec` application: scenario files, closed-loop runs of the
//! controller (`pushrec-control`) on the simulator (`pushrec-sim`), the
//! report, the envelope sweeps and the line protocols, for the robot the
//! kernels were built for (`PUSHREC_ROBOT`).

#![warn(missing_docs)]

pub mod footwork;
pub mod kernels_cli;
pub mod outputs;
pub mod progress;
pub mod protocol;
pub mod record;
pub mod report;
pub mod reproduce;
pub mod reproduce_stepping;
pub mod reproduce_walking;
pub mod robot_init;
pub mod run;
pub mod scenario;
pub mod serve;
pub mod sweep;
