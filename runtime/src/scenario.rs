//! Scenario files (`scenarios/*.toml`): terrain, push, controller settings and
//! simulation timing, mapped onto the controller's and the simulator's own types. Unknown keys are rejected; every bad value is reported
//! with its field name and allowed range.

use pushrec_codegen::Robot;
use pushrec_control::limits::{JOINT_LIMIT_MARGIN, LIMIT_RATE, REACH_MARGIN};
use pushrec_control::{
    torque_limits, Backend, ControllerSettings, LimitRows, MissingTorqueLimit, StabilityModel, StateBounds,
    TorqueLaw, LEG_CONDITION_MAX,
};
use pushrec_sim::{Ground, Push, SimSettings, Terrain, TerrainKind};
use serde::Deserialize;
use std::path::Path;

/// A whole scenario.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name, used for output files.
    pub name: String,
    /// One line for the report.
    #[serde(default)]
    pub description: String,
    /// Simulated time, s.
    pub duration: f64,
    /// The controller.
    pub control: ControlSettings,
    /// The ground.
    pub terrain: Terrain,
    /// The external push (absent: none).
    #[serde(default)]
    pub push: Option<Push>,
    /// Integration settings.
    #[serde(default)]
    pub sim: SimSettings,
    /// Times (s) of the snapshot strip.
    #[serde(default = "default_snapshots")]
    pub snapshots: Vec<f64>,
    /// Paper figures to compare with in the report (optional).
    #[serde(default)]
    pub paper: Option<PaperFigures>,
    /// A scripted foot lift (absent: every foot stays down).
    #[serde(default)]
    pub lift: Option<LiftSettings>,
    /// The step supervisor (absent: the robot stands whatever the push).
    #[serde(default)]
    pub stepping: Option<pushrec_gait::StepSettings>,
    /// The crawl gait (absent: the robot does not walk).
    #[serde(default)]
    pub walking: Option<pushrec_gait::WalkSettings>,
    /// The walking command over time (`[[command]]`), in time order; before
    /// the first, and without any, the command is zero.
    #[serde(default, rename = "command")]
    pub commands: Vec<WalkCommand>,
}

/// `[[command]]`: from time `t` on, walk with `v`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WalkCommand {
    /// When the command starts, s.
    pub t: f64,
    /// `(v_x, v_y, ω_z)` in the base's heading frame, m/s and rad/s.
    pub v: [f64; 3],
}

/// `[lift]`: lift one foot, hold it up, put it down (see [`pushrec_gait::LiftPlan`]). Times in s.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiftSettings {
    /// The foot: `LF`, `LH`, `RH` or `RF`.
    pub leg: String,
    /// When the base starts to shift over the other three feet.
    pub shift_start: f64,
    /// How long the shift (and the shift back) takes.
    pub shift_duration: f64,
    /// How far the base goes towards the centroid of the other three feet (0–1).
    pub shift_fraction: f64,
    /// When the foot leaves the ground.
    pub lift_start: f64,
    /// How long it takes to rise.
    pub lift_duration: f64,
    /// How high it rises, m.
    pub height: f64,
    /// When it starts to come down.
    pub lower_start: f64,
    /// How long the lowering takes.
    pub lower_duration: f64,
    /// When the base shifts back.
    pub shift_back_start: f64,
}

impl LiftSettings {
    /// The plan, with the leg's name turned into its index.
    pub fn plan(&self) -> Result<pushrec_gait::LiftPlan, String> {
        let leg = LEG_NAMES
            .iter()
            .position(|&n| n == self.leg)
            .ok_or_else(|| format!("lift.leg = \"{}\" must be one of LF, LH, RH, RF", self.leg))?;
        let plan = pushrec_gait::LiftPlan {
            leg,
            shift_start: self.shift_start,
            shift_duration: self.shift_duration,
            shift_fraction: self.shift_fraction,
            lift_start: self.lift_start,
            lift_duration: self.lift_duration,
            height: self.height,
            lower_start: self.lower_start,
            lower_duration: self.lower_duration,
            shift_back_start: self.shift_back_start,
        };
        plan.validate().map_err(|e| e.0)?;
        Ok(plan)
    }
}

/// Leg names in leg order.
const LEG_NAMES: [&str; 4] = ["LF", "LH", "RH", "RF"];

/// Controller settings.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlSettings {
    /// Control rate, Hz.
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// `K_p`, order x, y, z, roll, pitch, yaw (1/s²).
    pub kp: [f64; 6],
    /// `K_v`, same order (1/s).
    pub kv: [f64; 6],
    /// Diagonal of the QP weight `W`.
    #[serde(default = "ones6")]
    pub weights: [f64; 6],
    /// Torque law.
    #[serde(default = "default_law")]
    pub torque_law: TorqueLaw,
    /// Stability model.
    #[serde(default = "default_stability")]
    pub stability: StabilityModel,
    /// Whether the friction-pyramid rows are in the QP.
    #[serde(default = "yes")]
    pub friction_rows: bool,
    /// QP backend.
    #[serde(default = "default_backend")]
    pub backend: Backend,
    /// Margin `m_min` of the edge moments, N·m (≥ 0).
    #[serde(default)]
    pub min_edge_moment: f64,
    /// Least normal force `f_min`, N (≥ 0).
    #[serde(default)]
    pub min_normal_force: f64,
    /// The fastest a stance foot's normal force may change, N/s (`optimal`
    /// law; default: no limit). The controller gets it per tick
    /// (`rate / rate_hz`); see `ControllerSettings::max_normal_force_step`.
    #[serde(default)]
    pub max_normal_force_rate: Option<f64>,
    /// Damping of the stance feet's motion, 1/s (default 0: the paper's held
    /// feet); see `ControllerSettings::foot_damping`.
    #[serde(default)]
    pub foot_damping: f64,
    /// Weight of the force-change regularisation of the `optimal` law, 1/N² relative to W.
    #[serde(default = "default_regularization")]
    pub force_regularization: f64,
    /// Friction coefficient the controller assumes (default: the terrain's).
    #[serde(default)]
    pub mu: Option<f64>,
    /// Rotation of the friction pyramid about the contact normal, degrees.
    /// 0 puts its faces across t1 and t2 as in the paper; 45 puts its edges
    /// along them, so the full μ is available along the slope.
    #[serde(default)]
    pub pyramid_rotation_deg: f64,
    /// Whether the QP keeps each knee short of straight and each joint inside
    /// its URDF range (position-limit rows); `false` is the paper's QP as published.
    #[serde(default = "yes")]
    pub reach_rows: bool,
    /// How far short of full extension the rows keep each leg's hip–foot distance, m.
    #[serde(default = "default_reach_margin")]
    pub reach_margin: f64,
    /// How far inside its URDF range the rows keep each joint, rad.
    #[serde(default = "default_joint_limit_margin")]
    pub joint_limit_margin: f64,
    /// Rate `ω` of the position-limit barrier `p̈ ≥ −2ω ṗ − ω² p`, 1/s.
    #[serde(default = "default_limit_rate")]
    pub limit_rate: f64,
    /// Largest condition number of a leg's foot Jacobian the controller acts on
    /// (`inf`: only an exactly singular leg is refused).
    #[serde(default = "default_leg_condition")]
    pub max_leg_condition: f64,
    /// A swing foot's tracking stiffness `K_p`, 1/s².
    #[serde(default = "default_swing_kp")]
    pub swing_kp: f64,
    /// A swing foot's tracking damping `K_v`, 1/s.
    #[serde(default = "default_swing_kv")]
    pub swing_kv: f64,
    /// Weight of a swing foot's tracking in the QP's cost, relative to `weights`.
    #[serde(default = "default_swing_weight")]
    pub swing_weight: f64,
}

/// The paper's Table II-style figures, for side-by-side reporting.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct PaperFigures {
    /// RMS and max of the base x error, m.
    pub x: [f64; 2],
    /// RMS and max of the base z error, m.
    pub z: [f64; 2],
    /// RMS and max of the pitch error, rad.
    pub pitch: [f64; 2],
}

fn default_snapshots() -> Vec<f64> {
    vec![0.0, 0.5, 0.6, 0.8, 1.2, 2.0]
}
fn default_rate() -> f64 {
    1000.0
}
fn ones6() -> [f64; 6] {
    [1.0; 6]
}
fn default_law() -> TorqueLaw {
    TorqueLaw::Paper
}
fn default_stability() -> StabilityModel {
    StabilityModel::Full
}
fn default_backend() -> Backend {
    Backend::Dense
}
fn yes() -> bool {
    true
}
fn default_regularization() -> f64 {
    1e-6
}
fn default_reach_margin() -> f64 {
    REACH_MARGIN
}
fn default_joint_limit_margin() -> f64 {
    JOINT_LIMIT_MARGIN
}
fn default_limit_rate() -> f64 {
    LIMIT_RATE
}
fn default_leg_condition() -> f64 {
    LEG_CONDITION_MAX
}
fn default_swing_kp() -> f64 {
    pushrec_control::SWING_KP
}
fn default_swing_kv() -> f64 {
    pushrec_control::SWING_KV
}
fn default_swing_weight() -> f64 {
    pushrec_control::SWING_WEIGHT
}

/// A scenario that cannot be used: the file, the field and the problem.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {message}")]
pub struct ScenarioError {
    /// The scenario file.
    pub file: String,
    /// What is wrong (field name and allowed range).
    pub message: String,
}

impl Scenario {
    /// Reads and checks a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let err = |message: String| ScenarioError { file: path.display().to_string(), message };
        let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read: {e}")))?;
        Self::parse(&text).map_err(|e| err(e.message))
    }

    /// Parses and checks scenario text.
    pub fn parse(text: &str) -> Result<Scenario, ScenarioError> {
        let err = |message: String| ScenarioError { file: "<scenario>".into(), message };
        let mut scenario: Scenario = toml::from_str(text).map_err(|e| err(e.to_string()))?;
        scenario.validate().map_err(err)?;
        if let Some(push) = &mut scenario.push {
            let n = push.direction.iter().map(|d| d * d).sum::<f64>().sqrt();
            push.direction = push.direction.map(|d| d / n);
        }
        Ok(scenario)
    }

    /// The contact frames the controller's friction pyramid uses: the ground's,
    /// turned by `control.pyramid_rotation_deg` about the normal.
    pub fn pyramid_frames(&self, ground: &Ground) -> [nalgebra::Matrix3<f64>; 4] {
        let turn = nalgebra::Rotation3::from_axis_angle(
            &nalgebra::Vector3::z_axis(),
            self.control.pyramid_rotation_deg.to_radians(),
        );
        [ground.frame * turn.matrix(); 4]
    }

    /// The controller settings this scenario asks for, with the robot's torque limits and mass.
    pub fn controller_settings(&self, robot: &Robot) -> Result<ControllerSettings, MissingTorqueLimit> {
        let c = &self.control;
        Ok(ControllerSettings {
            kp: c.kp,
            kv: c.kv,
            weights: c.weights,
            torque_law: c.torque_law,
            stability: c.stability,
            friction_rows: c.friction_rows,
            backend: c.backend,
            min_edge_moment: c.min_edge_moment,
            min_normal_force: c.min_normal_force,
            max_normal_force_step: c.max_normal_force_rate.map_or(f64::INFINITY, |rate| rate / c.rate_hz),
            force_regularization: c.force_regularization,
            foot_damping: c.foot_damping,
            mu: self.controller_mu(),
            torque_limits: torque_limits(robot)?,
            total_mass: robot.model.total_mass(),
            state_bounds: StateBounds::for_robot(robot),
            limits: self.limit_rows(robot),
            max_leg_condition: c.max_leg_condition,
            swing: pushrec_control::SwingGains { kp: c.swing_kp, kv: c.swing_kv, weight: c.swing_weight },
        })
    }

    /// The position-limit rows this scenario asks for (off unless `control.reach_rows`).
    pub fn limit_rows(&self, robot: &Robot) -> LimitRows {
        let c = &self.control;
        let rows = LimitRows::for_robot(robot, c.reach_margin, c.joint_limit_margin, c.limit_rate);
        LimitRows { enabled: c.reach_rows, ..rows }
    }

    /// The friction coefficient the controller uses.
    pub fn controller_mu(&self) -> f64 {
        self.control.mu.unwrap_or(self.terrain.mu)
    }

    /// Control period, s.
    pub fn control_dt(&self) -> f64 {
        1.0 / self.control.rate_hz
    }

    fn validate(&self) -> Result<(), String> {
        let c = &self.control;
        let t = &self.terrain;
        check("duration", self.duration, 1e-3, 600.0)?;
        check("control.rate_hz", c.rate_hz, 10.0, 100_000.0)?;
        for i in 0..6 {
            check(&format!("control.kp[{i}]"), c.kp[i], 0.0, 1e6)?;
            check(&format!("control.kv[{i}]"), c.kv[i], 0.0, 1e6)?;
            check(&format!("control.weights[{i}]"), c.weights[i], 1e-9, 1e9)?;
        }
        check("control.min_edge_moment", c.min_edge_moment, 0.0, 1e4)?;
        check("control.min_normal_force", c.min_normal_force, 0.0, 1e4)?;
        check("control.force_regularization", c.force_regularization, 0.0, 1e3)?;
        check("control.foot_damping", c.foot_damping, 0.0, 1e4)?;
        if let Some(rate) = c.max_normal_force_rate {
            check("control.max_normal_force_rate", rate, 1.0, 1e9)?;
        }
        check("control.pyramid_rotation_deg", c.pyramid_rotation_deg, -90.0, 90.0)?;
        check("control.reach_margin", c.reach_margin, 0.0, 1.0)?;
        check("control.joint_limit_margin", c.joint_limit_margin, 0.0, 1.0)?;
        check("control.limit_rate", c.limit_rate, 0.1, 1e4)?;
        if c.max_leg_condition.is_nan() || c.max_leg_condition < 1.0 {
            return Err(format!(
                "control.max_leg_condition = {} must be at least 1 (inf: no limit)",
                c.max_leg_condition
            ));
        }
        if let Some(mu) = c.mu {
            check("control.mu", mu, 0.0, 10.0)?;
        }
        check("control.swing_kp", c.swing_kp, 0.0, 1e6)?;
        check("control.swing_kv", c.swing_kv, 0.0, 1e4)?;
        check("control.swing_weight", c.swing_weight, 1e-9, 1e9)?;
        if let Some(lift) = &self.lift {
            let plan = lift.plan()?;
            if plan.shift_back_start + plan.shift_duration > self.duration {
                return Err(format!(
                    "lift: the shift back ends at {} s, after the run's duration {} s",
                    plan.shift_back_start + plan.shift_duration,
                    self.duration
                ));
            }
        }
        if let Some(stepping) = &self.stepping {
            stepping.validate().map_err(|e| e.0)?;
            if self.lift.is_some() {
                return Err("a scenario has either [lift] or [stepping], not both".into());
            }
        }
        self.validate_walking()?;
        check("terrain.mu", t.mu, 0.0, 10.0)?;
        check("terrain.incline_deg", t.incline_deg, -45.0, 45.0)?;
        check("terrain.stiffness", t.stiffness, 1.0, 1e9)?;
        check("terrain.damping", t.damping, 0.0, 1e7)?;
        if t.kind != TerrainKind::Incline && t.incline_deg != 0.0 {
            return Err("terrain.incline_deg is only allowed with kind = \"incline\"".into());
        }
        if let Some(p) = &self.push {
            check("push.force", p.force, 0.0, 1e5)?;
            check("push.start", p.start, 0.0, self.duration)?;
            check("push.duration", p.duration, 0.0, self.duration)?;
            for i in 0..3 {
                check(&format!("push.direction[{i}]"), p.direction[i], -1e3, 1e3)?;
                check(&format!("push.point[{i}]"), p.point[i], -10.0, 10.0)?;
            }
            if p.direction.iter().map(|d| d * d).sum::<f64>() < 1e-12 {
                return Err("push.direction must not be the zero vector".into());
            }
        }
        let s = &self.sim;
        if !(1..=1000).contains(&s.substeps) {
            return Err(format!("sim.substeps = {} is out of range [1, 1000]", s.substeps));
        }
        check("sim.baumgarte_hz", s.baumgarte_hz, 0.0, 1e4)?;
        check("sim.noise_q", s.noise_q, 0.0, 1.0)?;
        check("sim.noise_qd", s.noise_qd, 0.0, 10.0)?;
        for (i, &t) in self.snapshots.iter().enumerate() {
            check(&format!("snapshots[{i}]"), t, 0.0, self.duration)?;
        }
        Ok(())
    }
}

impl Scenario {
    fn validate_walking(&self) -> Result<(), String> {
        if let Some(walking) = &self.walking {
            walking.validate().map_err(|e| e.0)?;
            if self.lift.is_some() || self.stepping.is_some() {
                return Err("a scenario with [walking] has neither [lift] nor [stepping]".into());
            }
        } else if !self.commands.is_empty() {
            return Err("[[command]] needs [walking]".into());
        }
        for (i, c) in self.commands.iter().enumerate() {
            check(&format!("command[{i}].t"), c.t, 0.0, self.duration)?;
            for (k, name) in ["v_x", "v_y", "ω_z"].iter().enumerate() {
                check(&format!("command[{i}].v[{k}] ({name})"), c.v[k], -10.0, 10.0)?;
            }
            if i > 0 && c.t <= self.commands[i - 1].t {
                return Err(format!("command[{i}].t = {} is not after command[{}].t", c.t, i - 1));
            }
        }
        Ok(())
    }
}

fn check(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), String> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(format!("{field} = {value} is out of range [{lo}, {hi}]"))
    }
}
