//! What can go wrong in the simulator.

/// A simulator failure: bad input, a singular system, or a stopped run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// An argument is out of range or not finite (which one and why).
    #[error("invalid simulator input: {0}")]
    Invalid(String),
    /// The robot given is not the one the generated kernels were built for.
    #[error("the robot does not match the generated kernels: {0}")]
    RobotMismatch(String),
    /// A linear system could not be solved (mass matrix or contact Schur complement
    /// not positive definite) at time `time`, s.
    #[error("singular {what} at t = {time} s")]
    Singular {
        /// Which matrix.
        what: &'static str,
        /// Simulated time, s.
        time: f64,
    },
    /// The state became NaN or infinite at time `time`, s.
    #[error("the state is no longer finite at t = {time} s")]
    NonFinite {
        /// Simulated time, s.
        time: f64,
    },
    /// The run was stopped by a contact violation (`on_violation = "stop"`) at `time`, s.
    #[error("the run was stopped by a contact violation at t = {time} s")]
    Stopped {
        /// Simulated time of the violation, s.
        time: f64,
    },
}
