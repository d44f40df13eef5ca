//! A closed-loop run: the controller ticks on the simulator's (optionally
//! noisy) state, the simulator integrates with the torques held for one
//! control period. The push is known only to the simulator.

use crate::footwork::{standing, Footwork};
use crate::record::Sample;
use crate::scenario::Scenario;
use nalgebra::{Matrix3, Vector3};
use pushrec_codegen::reach::LegReach;
use pushrec_codegen::Robot;
use pushrec_control::{Controller, Fallback, MissingTorqueLimit, SwingTarget, TickInput};
use pushrec_gait::FootCommand;
use pushrec_generated::Generated;
use pushrec_sim::Ground;
use pushrec_sim::{standing_state, FootPhase, Impact, SimError, Simulator, ViolationInterval};

/// Base height loss (m) or tilt (rad) beyond which the robot has fallen.
pub const FALL_HEIGHT: f64 = 0.15;
/// See [`FALL_HEIGHT`].
pub const FALL_TILT: f64 = 0.6;

/// Why a run could not be carried out at all.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The robot lacks torque limits.
    #[error(transparent)]
    Robot(#[from] MissingTorqueLimit),
    /// The simulator refused the set-up.
    #[error("simulator: {0}")]
    Sim(#[from] SimError),
    /// The scenario's foot lift cannot be carried out on this robot.
    #[error("lift: {0}")]
    Lift(String),
    /// The scenario's step settings cannot be used on this robot.
    #[error("{0}")]
    Step(String),
    /// The scenario's walking settings or commands cannot be walked by this robot.
    #[error("walking: {0}")]
    Walk(String),
}

/// The result of a run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// One sample per control tick.
    pub samples: Vec<Sample>,
    /// True-force cone violations per foot.
    pub violations: Vec<ViolationInterval>,
    /// Why the run ended early (fall, simulator stop or error), if it did.
    pub ended_early: Option<String>,
    /// Every touch-down of a swing foot.
    pub impacts: Vec<Impact>,
}

/// Runs `scenario` on `robot`; `progress` is called with the fraction done.
pub fn simulate(
    scenario: &Scenario,
    robot: &Robot,
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutput, RunError> {
    let ground = Ground::new(&scenario.terrain);
    let q0 = standing_state(robot, &ground);
    let mut sim = Simulator::new(robot, ground.clone(), &scenario.sim, scenario.push.clone(), q0, [0.0; 18])?;
    let settings = scenario.controller_settings(robot)?;
    let limits = settings.torque_limits;
    let mut controller = Controller::new(settings, Generated, [0.0; 12]);
    let frames = scenario.pyramid_frames(&ground);
    let target: [f64; 6] = std::array::from_fn(|i| q0[i]);
    let nominal = controller.tick(&tick_input(&q0, &[0.0; 18], &standing(&target), &frames));
    controller.set_safe_torques(nominal.tau);
    let mut footwork = Footwork::of(scenario, robot, &ground, (&q0, &target), &sim.feet())?;
    let mut normals = normal_forces(&nominal.diagnostics.forces_predicted, &ground);
    let dt = scenario.control_dt();
    let ticks = (scenario.duration / dt).round() as usize;
    let mut noise = Noise::new(scenario.sim.seed, scenario.sim.noise_q, scenario.sim.noise_qd);
    let knees = Knees::of(robot);
    let mut samples = Vec::with_capacity(ticks);
    let mut ended_early = None;
    for k in 0..ticks {
        let (q, qd) = (*sim.q(), *sim.qd());
        let (qm, qdm) = noise.measure(&q, &qd);
        let t = dt * k as f64;
        let in_contact = sim.phases().map(|p| p == FootPhase::Stance);
        let base = (&first6(&qm), &first6(&qdm));
        let command = footwork.tick(t, base, &sim.feet(), &in_contact, &normals);
        for leg in (0..4).filter(|&l| in_contact[l] && !command.stance.in_stance(l)) {
            sim.lift(leg)?;
        }
        let out = controller.tick(&tick_input(&qm, &qdm, &command, &frames));
        normals = normal_forces(&out.diagnostics.forces_predicted, &ground);
        let impacts_before = sim.impacts().len();
        let step = sim.step(&out.tau, dt);
        let mut sample = sample(&sim, &out, (&q, &qd, &knees), &command, &limits, &ground, t);
        for impact in &sim.impacts()[impacts_before..] {
            sample.impulse[impact.foot] = impact.impulse;
        }
        sample.stepping = footwork.step_sample();
        samples.push(sample);
        match step {
            Err(e) => ended_early = Some(format!("simulator stopped at t = {:.3} s: {e}", sim.time())),
            Ok(report) if report.failed => {
                ended_early = Some(format!("contact violation at t = {:.3} s", sim.time()))
            }
            Ok(_) => {
                ended_early =
                    fallen(&q, &q0, &ground).map(|why| format!("fell at t = {:.3} s: {why}", sim.time()))
            }
        }
        if ended_early.is_some() {
            break;
        }
        if k % 100 == 0 {
            progress(k as f64 / ticks as f64);
        }
    }
    progress(1.0);
    Ok(RunOutput { samples, violations: sim.violations(), ended_early, impacts: sim.impacts().to_vec() })
}

/// The controller inputs of every tick of a run (true state, the run's
/// target, the scenario's pyramid frames), for replaying it in tests and benchmarks.
pub fn replay_inputs(scenario: &Scenario, run: &RunOutput) -> Vec<TickInput> {
    let frames = scenario.pyramid_frames(&Ground::new(&scenario.terrain));
    let command = |x: &Sample| FootCommand {
        stance: x.stance_set(),
        swing_targets: x.swing_target.map(|position| SwingTarget { position, ..SwingTarget::default() }),
        base_desired: x.base_desired,
        base_rate_desired: x.base_rate_desired,
    };
    run.samples.iter().map(|x| tick_input(&x.q, &x.qd, &command(x), &frames)).collect()
}

/// Each foot's normal force of `forces` (world), N.
fn normal_forces(forces: &[[f64; 3]; 4], ground: &Ground) -> [f64; 4] {
    let n = ground.normal();
    forces.map(|f| n.dot(&Vector3::from(f)))
}

/// The base's six entries of a configuration or velocity.
fn first6(v: &[f64; 18]) -> [f64; 6] {
    std::array::from_fn(|i| v[i])
}

fn tick_input(q: &[f64; 18], qd: &[f64; 18], command: &FootCommand, frames: &[Matrix3<f64>; 4]) -> TickInput {
    TickInput {
        q: *q,
        qd: *qd,
        base_desired: command.base_desired,
        base_rate_desired: command.base_rate_desired,
        contact_frames: *frames,
        stance: command.stance,
        swing_targets: command.swing_targets,
    }
}

/// Whether the base has fallen: more than [`FALL_HEIGHT`] lower above the
/// ground (along its normal) than at the start, or tilted by [`FALL_TILT`].
fn fallen(q: &[f64; 18], q0: &[f64; 18], ground: &Ground) -> Option<String> {
    let height = |q: &[f64; 18]| ground.height(&Vector3::new(q[0], q[1], q[2]));
    let sunk = height(q0) - height(q);
    if sunk > FALL_HEIGHT {
        return Some(format!("base {sunk:.3} m nearer the ground than at its start"));
    }
    let tilt = (q[3] - q0[3]).abs().max((q[4] - q0[4]).abs());
    (tilt > FALL_TILT || !q.iter().all(|v| v.is_finite())).then(|| format!("base tilted by {tilt:.3} rad"))
}

fn sample(
    sim: &Simulator,
    out: &pushrec_control::TickOutput,
    (q, qd, knees): (&[f64; 18], &[f64; 18], &Knees),
    command: &FootCommand,
    limits: &[f64; 12],
    ground: &Ground,
    t: f64,
) -> Sample {
    let d = &out.diagnostics;
    let to_local = |f: &[f64; 3]| -> [f64; 3] { (ground.frame.transpose() * Vector3::from(*f)).into() };
    Sample {
        t,
        q: *q,
        qd: *qd,
        base_desired: command.base_desired,
        base_rate_desired: command.base_rate_desired,
        acc_desired: d.acc_desired,
        acc_admissible: d.acc_admissible,
        tau: out.tau,
        tau_limit: *limits,
        force_predicted: d.forces_predicted,
        force_true: sim.contact_forces(),
        force_true_local: sim.contact_forces_local(),
        force_predicted_local: d.forces_predicted.map(|f| to_local(&f)),
        edge_moments: d.edge_moments,
        mu: ground.mu,
        feet: sim.feet(),
        push: sim.push_at(t),
        qp_iterations: d.qp.iterations,
        fallback: d.fallback != Fallback::None,
        qp_time_us: d.qp_time_ns as f64 * 1e-3,
        leg_reach: knees.reach(q),
        knee_bend: knees.bend(q),
        stance: command.stance.feet(),
        swing_target: std::array::from_fn(|l| match command.stance.in_stance(l) {
            true => [0.0; 3],
            false => command.swing_targets[l].position,
        }),
        impulse: [[0.0; 3]; 4],
        stepping: None,
    }
}

/// Each leg's reach and the way its stance bends its knee.
pub struct Knees {
    reach: [LegReach; 4],
    sign: [f64; 4],
}

impl Knees {
    /// The knees of `robot`.
    pub fn of(robot: &Robot) -> Knees {
        let reach = LegReach::of_legs(&robot.model);
        let sign = std::array::from_fn(|l| reach[l].bend_sign(robot.stance[3 * l + 2]));
        Knees { reach, sign }
    }

    /// Each leg's hip–foot distance over its full extension at `q`.
    pub fn reach(&self, q: &[f64; 18]) -> [f64; 4] {
        std::array::from_fn(|l| self.reach[l].distance(q[8 + 3 * l]) / self.reach[l].max_distance())
    }

    /// Each leg's knee bend at `q`, rad, positive the way the stance bends it.
    pub fn bend(&self, q: &[f64; 18]) -> [f64; 4] {
        std::array::from_fn(|l| self.sign[l] * self.reach[l].bend(q[8 + 3 * l]))
    }
}

/// Deterministic Gaussian measurement noise (xorshift64* and Box–Muller).
struct Noise {
    state: u64,
    sigma_q: f64,
    sigma_qd: f64,
}

impl Noise {
    fn new(seed: u64, sigma_q: f64, sigma_qd: f64) -> Noise {
        Noise { state: seed ^ 0x9e37_79b9_7f4a_7c15, sigma_q, sigma_qd }
    }

    fn uniform(&mut self) -> f64 {
        self.state ^= self.state >> 12;
        self.state ^= self.state << 25;
        self.state ^= self.state >> 27;
        let bits = self.state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
        (bits as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn gaussian(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }

    fn measure(&mut self, q: &[f64; 18], qd: &[f64; 18]) -> ([f64; 18], [f64; 18]) {
        if self.sigma_q == 0.0 && self.sigma_qd == 0.0 {
            return (*q, *qd);
        }
        let qm = q.map(|v| v + self.sigma_q * self.gaussian());
        let qdm = qd.map(|v| v + self.sigma_qd * self.gaussian());
        (qm, qdm)
    }
}
