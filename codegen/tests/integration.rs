//! The integration tests of `pushrec-codegen` in one test binary (one link instead of one per file); each file is a module.

mod foot_radius;
mod fuzz_robot;
mod init;
mod leg_reach;
mod quarter_turns;
mod robot_errors;
