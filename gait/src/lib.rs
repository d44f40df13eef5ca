//! # pushrec-gait
//!
//! What the feet do, tick by tick: which feet are on the ground, where each
//! swing foot should be, and where the base should go. It decides; the
//! controller ([`pushrec_control::Controller`]) balances. Robot-side like the
//! controller: no files, no drawing, no threads, and no allocation per tick.
//!
//! - [`swing`]: minimum-jerk (quintic) profiles for the swing feet and the base.
//! - [`lift`]: a scripted foot lift: shift the base over the other three feet,
//!   lift the foot, hold it up, put it down on contact, shift back.
//! - [`step`]: the step supervisor: stand while the controller can hold a
//!   push, step when it cannot.
//! - [`crawl`]: the crawl gait: a static walk driven by a velocity command.
//! - [`plane`]: the support polygon's geometry on the ground.
//! - [`foothold`]: where feet go: nominal places, reach, keep-out.

#![warn(missing_docs)]

pub mod crawl;
pub mod foothold;
pub mod lift;
pub mod plane;
pub mod step;
pub mod swing;

pub use crawl::{CrawlPhase, Crawler, WalkInput, WalkSettings};
pub use lift::{LiftPhase, LiftPlan, Lifter};
pub use step::{
    LegGeometry, StepGeometry, StepInput, StepMode, StepSettings, StepSupervisor, Swing, Trigger,
};
pub use swing::{Quintic, SwingPath};

/// What the feet and the base should do this tick: the parts of the
/// controller's [`pushrec_control::TickInput`] a gait decides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootCommand {
    /// The feet on the ground.
    pub stance: pushrec_control::StanceSet,
    /// Each swing foot's target (a stance foot's entry is unused), world.
    pub swing_targets: [pushrec_control::SwingTarget; 4],
    /// Desired base pose `β_d` (x, y, z, roll, pitch, yaw), m and rad.
    pub base_desired: [f64; 6],
    /// Desired base rates `β̇_d`, m/s and rad/s.
    pub base_rate_desired: [f64; 6],
}

/// A setting out of its range, or a plan or command the gait cannot carry
/// out: the scenario field (`table.name`) and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GaitError(pub String);

impl std::fmt::Display for GaitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for GaitError {}

/// The first of `fields` (`(name, value, lo, hi)`) outside `[lo, hi]` or not
/// finite, as "`table`.`name` = value is out of range [lo, hi]".
pub(crate) fn check_ranges(table: &str, fields: &[(&str, f64, f64, f64)]) -> Result<(), GaitError> {
    match fields.iter().find(|(_, value, lo, hi)| !(value.is_finite() && (*lo..=*hi).contains(value))) {
        Some((name, value, lo, hi)) => {
            Err(GaitError(format!("{table}.{name} = {value} is out of range [{lo}, {hi}]")))
        }
        None => Ok(()),
    }
}
