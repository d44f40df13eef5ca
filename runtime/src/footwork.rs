//! What decides the feet in a run: standing still, the scenario's scripted
//! lift (`[lift]`), the step supervisor (`[stepping]`) or the crawl gait
//! (`[walking]` with its `[[command]]` schedule), built from the robot and the
//! ground once, then asked every tick.

use crate::run::RunError;
use crate::scenario::{LiftSettings, Scenario, WalkCommand};
use nalgebra::Vector3;
use pushrec_codegen::reach::{hip_position, LegReach};
use pushrec_codegen::Robot;
use pushrec_control::{StanceSet, SwingTarget};
use pushrec_gait::{
    CrawlPhase, Crawler, FootCommand, LegGeometry, Lifter, StepGeometry, StepInput, StepMode, StepSupervisor,
    WalkInput,
};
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
    /// The crawl gait.
    Walk(Box<Walker>),
}

/// The crawl gait and the scenario's command schedule.
#[derive(Clone, Debug)]
pub struct Walker {
    crawler: Crawler,
    commands: Vec<WalkCommand>,
    /// How many of `commands` have been given to the crawler.
    given: usize,
    omega: f64,
    capture_point: [f64; 2],
}

impl Walker {
    /// The crawl gait on `geometry` with its base target `target`, walking
    /// `commands`; a command beyond the gait's speed limit is an error unless
    /// the settings clip it.
    pub fn new(
        settings: pushrec_gait::WalkSettings,
        geometry: StepGeometry,
        target: &[f64; 6],
        commands: &[WalkCommand],
    ) -> Result<Walker, RunError> {
        let mut crawler = Crawler::new(settings, geometry, *target).map_err(|e| RunError::Walk(e.0))?;
        for (i, c) in commands.iter().enumerate() {
            let mut probe = crawler.clone();
            probe.set_command(c.v).map_err(|e| RunError::Walk(format!("command[{i}] at {} s: {e}", c.t)))?;
        }
        crawler.set_command([0.0; 3]).map_err(|e| RunError::Walk(e.0))?;
        let omega = pushrec_gait::step::pendulum_rate(geometry.base_height);
        Ok(Walker {
            crawler,
            commands: commands.to_vec(),
            given: 0,
            omega,
            capture_point: [target[0], target[1]],
        })
    }

    /// The crawl gait.
    pub fn crawler(&self) -> &Crawler {
        &self.crawler
    }

    /// The instantaneous capture point `x + ẋ/ω` of the last tick, world x–y, m.
    pub fn capture_point(&self) -> [f64; 2] {
        self.capture_point
    }

    /// Walks `v` (`(v_x, v_y, ω_z)`, heading frame, m/s and rad/s) from now
    /// on, in place of the schedule's command (which goes on at its next entry).
    pub fn set_command(&mut self, v: [f64; 3]) -> Result<(), String> {
        self.crawler.set_command(v).map_err(|e| e.0)
    }

    /// This tick's command from the measured base `(base, base_rate)`, the
    /// feet, the contact sensors and the controller's last predicted normal forces (N).
    pub fn tick(
        &mut self,
        t: f64,
        (base, base_rate): (&[f64; 6], &[f64; 6]),
        feet: &[[f64; 3]; 4],
        (in_contact, normal_forces): (&[bool; 4], &[f64; 4]),
    ) -> FootCommand {
        while self.given < self.commands.len() && self.commands[self.given].t <= t {
            // Checked against the speed limit when the walker was made.
            let _ = self.crawler.set_command(self.commands[self.given].v);
            self.given += 1;
        }
        self.capture_point = pushrec_gait::step::capture_point(base, base_rate, self.omega);
        let input =
            WalkInput { t, base: *base, feet: *feet, in_contact: *in_contact, normal_forces: *normal_forces };
        self.crawler.tick(&input)
    }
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
            None => match &scenario.walking {
                Some(settings) => {
                    let geometry = step_geometry(robot, ground, q0, feet);
                    let walker = Walker::new(*settings, geometry, target, &scenario.commands)?;
                    Ok(Footwork::Walk(Box::new(walker)))
                }
                None => Ok(Footwork::Stand(*target)),
            },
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
            Footwork::Walk(walker) => walker.tick(t, (base, base_rate), feet, (in_contact, normal_forces)),
        }
    }

    /// The supervisor's state after the last tick (`None` without stepping).
    pub fn step_sample(&self) -> Option<StepSample> {
        if let Footwork::Walk(walker) = self {
            return Some(walk_sample(walker));
        }
        let Footwork::Step(supervisor) = self else { return None };
        let foothold = supervisor.planned_footholds().map(|f| f.unwrap_or([0.0; 3]));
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

/// What the crawl gait said in a tick, in the stepping log's columns.
fn walk_sample(walker: &Walker) -> StepSample {
    let crawler = walker.crawler();
    let foothold = crawler.planned_footholds().map(|f| f.unwrap_or([0.0; 3]));
    let mode = match crawler.phase() {
        CrawlPhase::Standing => "standing",
        CrawlPhase::Shifting { .. } => "shifting",
        CrawlPhase::Swinging { .. } => "swinging",
    };
    StepSample { capture_point: walker.capture_point, foothold, steps: crawler.steps(), mode }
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

/// The supervisor's view of `robot` standing at `q0` on `ground` with its
/// feet at `feet`. The hips and the nominal feet are given in the heading
/// frame (world turned by the base's yaw), so their x–y are where they lie
/// on the ground whatever the slope pitches the base by.
pub fn step_geometry(robot: &Robot, ground: &Ground, q0: &[f64; 18], feet: &[[f64; 3]; 4]) -> StepGeometry {
    let level = robot.stance_q([0.0; 6]);
    let to_heading = *nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), -q0[5]).matrix();
    let base_to_heading = to_heading * base_rotation(q0);
    let base = Vector3::new(q0[0], q0[1], q0[2]);
    let radius = robot.foot_radius();
    let legs = std::array::from_fn(|leg| LegGeometry {
        hip: (base_to_heading * Vector3::from(hip_position(&robot.model, leg, &level))).into(),
        nominal_foot: (to_heading * (Vector3::from(feet[leg]) - base)).into(),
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
