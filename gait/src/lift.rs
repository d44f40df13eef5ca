//! A scripted foot lift (the stance-set scenario `lift_leg`): the base shifts
//! its weight over the other three feet, the foot rises and is held up, comes
//! down, and is on the ground again when it touches it; then the base shifts
//! back.
//!
//! The times are the plan's; touch-down is the contact sensor's: the foot is
//! back in stance from the first tick its contact is reported, early or late.

use crate::swing::Quintic;
use crate::{FootCommand, GaitError};
use pushrec_control::{StanceSet, SwingTarget};

/// How far below the ground the lowering aims (m), so the foot meets it
/// moving down before the profile ends.
pub const PRESS_DEPTH: f64 = 0.02;

/// The lift's script. Times in s from the start of the run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiftPlan {
    /// The foot to lift, 0-based leg order (0 LF, 1 LH, 2 RH, 3 RF).
    pub leg: usize,
    /// When the base starts to shift over the other three feet.
    pub shift_start: f64,
    /// How long the shift (and the shift back) takes.
    pub shift_duration: f64,
    /// How far the base goes from its start towards the centroid of the other
    /// three feet (0: not at all, 1: all the way).
    pub shift_fraction: f64,
    /// When the foot leaves the ground.
    pub lift_start: f64,
    /// How long it takes to rise.
    pub lift_duration: f64,
    /// How high it rises above where it stood, m.
    pub height: f64,
    /// When it starts to come down.
    pub lower_start: f64,
    /// How long the lowering profile takes (it aims [`PRESS_DEPTH`] below the ground).
    pub lower_duration: f64,
    /// When the base shifts back to where it started (after the lowering).
    pub shift_back_start: f64,
}

impl LiftPlan {
    /// Checks the ranges and the order of the phases.
    pub fn validate(&self) -> Result<(), GaitError> {
        let err = |m: String| Err(GaitError(m));
        if self.leg >= 4 {
            return err(format!("lift.leg = {} must be a leg number 1-4", self.leg + 1));
        }
        crate::check_ranges(
            "lift",
            &[
                ("shift_start", self.shift_start, 0.0, 1e4),
                ("shift_duration", self.shift_duration, 1e-3, 1e3),
                ("shift_fraction", self.shift_fraction, 0.0, 1.0),
                ("lift_duration", self.lift_duration, 1e-3, 1e3),
                ("height", self.height, 1e-3, 0.5),
                ("lower_duration", self.lower_duration, 1e-3, 1e3),
            ],
        )?;
        for (before, after, earlier, later) in [
            (
                "shift_start + shift_duration",
                "lift_start",
                self.shift_start + self.shift_duration,
                self.lift_start,
            ),
            (
                "lift_start + lift_duration",
                "lower_start",
                self.lift_start + self.lift_duration,
                self.lower_start,
            ),
            (
                "lower_start + lower_duration",
                "shift_back_start",
                self.lower_start + self.lower_duration,
                self.shift_back_start,
            ),
        ] {
            if earlier > later || later.is_nan() {
                return err(format!("lift: {after} = {later} must come after {before} = {earlier}"));
            }
        }
        Ok(())
    }

    /// The base's shifted position (x, y): `shift_fraction` of the way from
    /// `base` towards the centroid of the other three feet `feet` (world, m).
    pub fn shifted_base(&self, base: [f64; 2], feet: &[[f64; 3]; 4]) -> [f64; 2] {
        let others = (0..4).filter(|&l| l != self.leg);
        let centroid = others.fold([0.0; 2], |c, l| [c[0] + feet[l][0] / 3.0, c[1] + feet[l][1] / 3.0]);
        std::array::from_fn(|k| base[k] + self.shift_fraction * (centroid[k] - base[k]))
    }
}

/// Where a lift is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LiftPhase {
    /// Four feet down (before the lift, while the base shifts).
    Before,
    /// The foot in the air (rising, held up or coming down).
    Swing,
    /// Four feet down again after the touch-down.
    After,
}

/// Carries out a [`LiftPlan`] tick by tick.
#[derive(Clone, Debug, PartialEq)]
pub struct Lifter {
    plan: LiftPlan,
    base: [f64; 6],
    shift: [Quintic; 2],
    back: [Quintic; 2],
    foot: [f64; 3],
    rise: Quintic,
    lower: Quintic,
    phase: LiftPhase,
    /// Time of the touch-down, s.
    touch_down: Option<f64>,
    /// Whether the contact sensor has reported the foot off the ground since the
    /// lift (a foot still reported down just after the lift has not landed).
    left_ground: bool,
}

impl Lifter {
    /// The lift of `plan` for a robot standing with its base at `base` (x, y,
    /// z, roll, pitch, yaw) on its feet at `feet` (contact points, world, m).
    pub fn new(plan: LiftPlan, base: [f64; 6], feet: &[[f64; 3]; 4]) -> Result<Lifter, GaitError> {
        plan.validate()?;
        let shifted = plan.shifted_base([base[0], base[1]], feet);
        let shift = std::array::from_fn(|k| Quintic {
            start: plan.shift_start,
            duration: plan.shift_duration,
            from: base[k],
            to: shifted[k],
        });
        let back = std::array::from_fn(|k| Quintic {
            start: plan.shift_back_start,
            duration: plan.shift_duration,
            from: shifted[k],
            to: base[k],
        });
        let foot = feet[plan.leg];
        let up = foot[2] + plan.height;
        let rise = Quintic { start: plan.lift_start, duration: plan.lift_duration, from: foot[2], to: up };
        let lower = Quintic {
            start: plan.lower_start,
            duration: plan.lower_duration,
            from: up,
            to: foot[2] - PRESS_DEPTH,
        };
        Ok(Lifter {
            plan,
            base,
            shift,
            back,
            foot,
            rise,
            lower,
            phase: LiftPhase::Before,
            touch_down: None,
            left_ground: false,
        })
    }

    /// The plan.
    pub fn plan(&self) -> &LiftPlan {
        &self.plan
    }

    /// Where the lift is.
    pub fn phase(&self) -> LiftPhase {
        self.phase
    }

    /// When the foot touched down, s.
    pub fn touch_down_time(&self) -> Option<f64> {
        self.touch_down
    }

    /// The highest and lowest targets of the swing foot, world, m.
    pub fn swing_extremes(&self) -> [[f64; 3]; 2] {
        let [x, y, _] = self.foot;
        [[x, y, self.rise.to], [x, y, self.lower.to]]
    }

    /// The shifted base position (x, y), m.
    pub fn shifted_base(&self) -> [f64; 2] {
        [self.shift[0].to, self.shift[1].to]
    }

    /// The command of the tick at time `t` (s); `in_contact` is each foot's
    /// contact sensor (true: on the ground).
    pub fn tick(&mut self, t: f64, in_contact: &[bool; 4]) -> FootCommand {
        let leg = self.plan.leg;
        self.phase = match self.phase {
            LiftPhase::Before if t >= self.plan.lift_start => LiftPhase::Swing,
            LiftPhase::Swing if in_contact[leg] && self.left_ground => {
                self.touch_down = Some(t);
                LiftPhase::After
            }
            phase => phase,
        };
        self.left_ground |= self.phase == LiftPhase::Swing && !in_contact[leg];
        let mut feet = [true; 4];
        feet[leg] = self.phase != LiftPhase::Swing;
        let stance = StanceSet::new(feet).expect("three or four feet");
        let mut swing_targets = [SwingTarget::default(); 4];
        let [z, vz, az] = if t < self.plan.lower_start { self.rise.at(t) } else { self.lower.at(t) };
        swing_targets[leg] = SwingTarget {
            position: [self.foot[0], self.foot[1], z],
            velocity: [0.0, 0.0, vz],
            acceleration: [0.0, 0.0, az],
        };
        let profile = if t < self.plan.shift_back_start { &self.shift } else { &self.back };
        let (mut base_desired, mut base_rate_desired) = (self.base, [0.0; 6]);
        for k in 0..2 {
            [base_desired[k], base_rate_desired[k], _] = profile[k].at(t);
        }
        FootCommand { stance, swing_targets, base_desired, base_rate_desired }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> LiftPlan {
        LiftPlan {
            leg: 3,
            shift_start: 0.2,
            shift_duration: 1.0,
            shift_fraction: 0.5,
            lift_start: 1.3,
            lift_duration: 0.3,
            height: 0.08,
            lower_start: 3.0,
            lower_duration: 0.4,
            shift_back_start: 3.6,
        }
    }

    const FEET: [[f64; 3]; 4] =
        [[0.25, 0.18, 0.0], [-0.25, 0.18, 0.0], [-0.25, -0.18, 0.0], [0.25, -0.18, 0.0]];

    #[test]
    fn the_script_lifts_holds_and_puts_the_foot_down_on_contact() {
        let mut lifter = Lifter::new(plan(), [0.0, 0.0, 0.4, 0.0, 0.0, 0.0], &FEET).unwrap();
        let down = [true; 4];
        let mut up = [true; 4];
        up[3] = false;
        assert!(lifter.tick(0.0, &down).stance.is_all());
        let shifted = lifter.tick(1.25, &down).base_desired;
        assert!((shifted[0] - 0.5 * (-0.25 / 3.0)).abs() < 1e-12 && (shifted[1] - 0.5 * 0.06).abs() < 1e-12);
        let lifted = lifter.tick(1.3, &down);
        assert_eq!(lifted.stance.to_string(), "123");
        assert_eq!(lifter.tick(1.301, &down).stance.to_string(), "123", "still reported down: not landed");
        let held = lifter.tick(2.0, &up);
        assert!((held.swing_targets[3].position[2] - 0.08).abs() < 1e-12);
        assert_eq!(lifter.tick(3.2, &up).stance.to_string(), "123");
        assert!(lifter.tick(3.25, &down).stance.is_all(), "back on four feet on contact");
        assert_eq!(lifter.touch_down_time(), Some(3.25));
        assert!(lifter.tick(10.0, &down).base_desired[..2].iter().all(|x| x.abs() < 1e-12), "shifted back");
    }

    #[test]
    fn plans_out_of_order_are_refused() {
        let bad = LiftPlan { lower_start: 1.4, ..plan() };
        assert!(bad.validate().unwrap_err().0.contains("lower_start"));
        let bad = LiftPlan { leg: 4, ..plan() };
        assert!(bad.validate().is_err());
    }
}
