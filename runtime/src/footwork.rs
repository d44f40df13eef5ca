//! What decides the feet in a run: standing still, the scenario's scripted
//! lift (`[lift]`) or the step supervisor (`[stepping]`), built from the robot
//! and the ground once, then asked every tick.

use crate::run::RunError;
use crate::scenario::{LiftSettings, Scenario};
use nalgebra::Vector3;
use pushrec_codegen::reach::{hip_position, LegReach};
use pushrec_codegen::Robot;
use pushrec_control::{StanceSet, SwingTarget};
use pushrec_gait::{FootCommand, LegGeometry, Lifter, StepGeometry, StepInput, StepMode, StepSupervisor};
use pushrec_sim::{base_rotation, Ground};

/// The one source of a run's foot commands.
#[derive(Clone, Debug)]
pub enum Footwork {
    /// Four feet down, the base held at the target.
    Stand([f64; 6]),
    /// The scenario's scripted lift.
    Lift(Box<Lifter>),
    /// The step supervisor.
    Step(Box<StepSupervisor>),
}

/// What the supervisor said in a tick, for the log.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct StepSample {
    /// The instantaneous capture point `x + ẋ/ω`, world x–y, m.
    pub capture_point: [f64; 2],
    /// Each leg's planned foothold while it swings (else zero), world, m.
    pub foothold: [[f64; 3]; 4],
    /// Steps completed so far.
    pub steps: u32,
    /// `standing`, `shifting` or `swinging`.
    pub mode: &'static str,
}

impl Footwork {
    /// The footwork `scenario` asks for, for `robot` standing at `q0` with its
    /// base target `target` and its feet at `feet` on `ground`.
    pub fn of(
        scenario: &Scenario,
        robot: &Robot,
        ground: &Ground,
        (q0, target): (&[f64; 18], &[f64; 6]),
        feet: &[[f64; 3]; 4],
    ) -> Result<Footwork, RunError> {
        if let Some(lift) = &scenario.lift {
            return Ok(Footwork::Lift(Box::new(lifter(robot, scenario, lift, target, feet)?)));
        }
        match &scenario.stepping {
            Some(settings) => {
                let geometry = step_geometry(robot, ground, q0, feet);
                let supervisor =
                    StepSupervisor::new(*settings, geometry, *target).map_err(|e| RunError::Step(e.0))?;
                Ok(Footwork::Step(Box::new(supervisor)))
            }
            None => Ok(Footwork::Stand(*target)),
        }
    }

    /// This tick's command from the measured base state `(base, base_rate)`,
    /// the feet, the contact sensors and the controller's last predicted
    /// normal forces (N).
    pub fn tick(
        &mut self,
        t: f64,
        (base, base_rate): (&[f64; 6], &[f64; 6]),
        feet: &[[f64; 3]; 4],
        in_contact: &[bool; 4],
        normal_forces: &[f64; 4],
    ) -> FootCommand {
        match self {
            Footwork::Stand(target) => standing(target),
            Footwork::Lift(lifter) => lifter.tick(t, in_contact),
            Footwork::Step(supervisor) => {
                let input = StepInput {
                    t,
                    base: *base,
                    base_rate: *base_rate,
                    feet: *feet,
                    in_contact: *in_contact,
                    normal_forces: *normal_forces,
                };
                supervisor.tick(&input)
            }
        }
    }

    /// The supervisor's state after the last tick (`None` without stepping).
    pub fn step_sample(&self) -> Option<StepSample> {
        let Footwork::Step(supervisor) = self else { return None };
        let mut foothold = [[0.0; 3]; 4];
        if let Some((leg, at)) = supervisor.planned_foothold() {
            foothold[leg] = at;
        }
        let mode = match supervisor.mode() {
            StepMode::Standing => "standing",
            StepMode::Shifting(_) => "shifting",
            StepMode::Swinging(_) => "swinging",
        };
        Some(StepSample {
            capture_point: supervisor.capture_point(),
            foothold,
            steps: supervisor.steps(),
            mode,
        })
    }
}

/// Four feet down, the base held at `target`.
pub fn standing(target: &[f64; 6]) -> FootCommand {
    FootCommand {
        stance: StanceSet::ALL,
        swing_targets: [SwingTarget::default(); 4],
        base_desired: *target,
        base_rate_desired: [0.0; 6],
    }
}

/// The supervisor's view of `robot` standing at `q0` on `ground` with its feet at `feet`.
pub fn step_geometry(robot: &Robot, ground: &Ground, q0: &[f64; 18], feet: &[[f64; 3]; 4]) -> StepGeometry {
    let level = robot.stance_q([0.0; 6]);
    let to_base = base_rotation(q0).transpose();
    let base = Vector3::new(q0[0], q0[1], q0[2]);
    let radius = robot.foot_radius();
    let legs = std::array::from_fn(|leg| LegGeometry {
        hip: hip_position(&robot.model, leg, &level),
        nominal_foot: (to_base * (Vector3::from(feet[leg]) - base)).into(),
        reach: LegReach::of(&robot.model, leg).max_distance(),
        foot_radius: radius[leg],
    });
    let height = ground.height(&base);
    StepGeometry {
        legs,
        base_height: height,
        weight: robot.model.total_mass() * pushrec_gait::step::GRAVITY,
        ground_normal: ground.normal().into(),
    }
}

/// The scenario's lift for a robot standing at `base` on `feet`, with its swing
/// targets checked against the leg's reach from the shifted base.
fn lifter(
    robot: &Robot,
    scenario: &Scenario,
    lift: &LiftSettings,
    base: &[f64; 6],
    feet: &[[f64; 3]; 4],
) -> Result<Lifter, RunError> {
    let plan = lift.plan().map_err(RunError::Lift)?;
    let lifter = Lifter::new(plan, *base, feet).map_err(|e| RunError::Lift(e.0))?;
    let [x, y] = lifter.shifted_base();
    let q = robot.stance_q([x, y, base[2], base[3], base[4], base[5]]);
    let hip = hip_position(&robot.model, plan.leg, &q);
    let leg = LegReach::of(&robot.model, plan.leg);
    let reach = leg.max_distance() - scenario.control.reach_margin;
    let folded = leg.min_distance(robot.joint_ranges[3 * plan.leg + 2]);
    let (radius, normal) = (robot.foot_radius()[plan.leg], Ground::new(&scenario.terrain).normal());
    for target in lifter.swing_extremes() {
        let centre: [f64; 3] = std::array::from_fn(|k| target[k] + radius * normal[k]);
        let distance = (0..3).map(|k| (centre[k] - hip[k]).powi(2)).sum::<f64>().sqrt();
        let why = match distance {
            d if d > reach => {
                format!("beyond the leg's reach {reach:.3} m (full extension less control.reach_margin)")
            }
            d if d < folded => {
                format!("closer than the leg folds ({folded:.3} m, the knee at its URDF limit)")
            }
            _ => continue,
        };
        return Err(RunError::Lift(format!(
            "{}'s target ({:.3}, {:.3}, {:.3}) m is {distance:.3} m from its hip at the shifted base, {why}",
            lift.leg, target[0], target[1], target[2]
        )));
    }
    Ok(lifter)
}
