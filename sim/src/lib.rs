//! # pushrec-sim
//!
//! The floating-base simulator: the 18-DOF robot on rigid or soft ground,
//! pushed, integrated on the generated kernels. It owns the contact model and
//! the truth (true forces, the push); a controller sees only the state.
//!
//! - **Dynamics**: `M q̈ + V + G = [0₆; τ] + Jᵀ F + Q_push` in the conventions'
//!   coordinates (Euler rates for the base).
//! - **Integrator**: classic explicit RK4 on `(q, q̇)`, `settings.substeps`
//!   steps per control period with `τ` held (zero-order hold). RK4 is
//!   deterministic (no adaptive step, no randomness: the same inputs give
//!   bit-identical states), fourth-order accurate (energy error ∝ h⁴), and
//!   stable for the soft-ground springs and Baumgarte terms at the default
//!   rates (`ω h` well inside RK4's stability region).
//! - **Push**: sampled once per integration step at its midpoint and held over
//!   the step, so an impulse whose window falls on the step grid is exact.
//! - **Contacts** ([`ContactModel`]): rigid ground holds all four feet
//!   (bilateral, as the paper's simulation does) with Baumgarte stabilisation
//!   `ω = 2π·baumgarte_hz` towards the foot positions at the start (anchors);
//!   soft ground puts a unilateral spring-damper
//!   `f_n = max(0, K·depth − C·v_n)` along the normal under each foot and holds
//!   the two tangential directions. Forces are solved exactly from the KKT
//!   system via the generated `M⁻¹` kernel and the Schur complement.
//! - **Judging**: at the start of every integration step (the RK4 stage-1
//!   evaluation) each foot's true force is expressed in its contact frame
//!   (t1, t2, n) and judged: lift-off if `f_n ≤ 0`, slip if `|f_t| > μ f_n`.
//!   Verdict changes are kept as [`ContactEvent`]s and summarised as
//!   [`ViolationInterval`]s. With `on_violation = "stop"` the first violation
//!   ends the run.

#![warn(missing_docs)]

mod contact;
mod dynamics;
mod energy;
mod error;
mod ground;
mod linalg;
mod push;
mod settings;
mod standing;

pub use contact::{
    judge, judge_with_slack, ContactEvent, ContactModel, FootPhase, Impact, Verdict, ViolationInterval,
    CONE_SLACK,
};
pub use dynamics::Evaluation;
#[doc(hidden)]
pub use dynamics::Method as MassMethod;
pub use energy::mechanical_energy;
pub use error::SimError;
pub use ground::Ground;
pub use push::{base_point, base_rotation, euler_rate_matrix, point_force};
pub use settings::{OnViolation, Push, SimSettings, Terrain, TerrainKind};
pub use standing::{feet_of, holding_torques, standing_state, static_share};

use contact::Monitor;
use dynamics::Contacts;
use nalgebra::Vector3;
use push::ActivePush;
use pushrec_codegen::Robot;
use pushrec_generated::{Generated, Kernels, Normals};

/// What one control period ([`Simulator::step`]) did to the contacts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepReport {
    /// Per foot: some integration step of the period judged a lift-off.
    pub lift_off: [bool; 4],
    /// Per foot: some integration step of the period judged a slip.
    pub slip: [bool; 4],
    /// The run failed (`on_violation = "stop"` and a violation occurred); the
    /// state is left at the start of the violating integration step.
    pub failed: bool,
    /// Per foot: a swing foot touched down during the period (see [`Simulator::impacts`]).
    pub touch_down: [bool; 4],
}

/// The simulated robot: state, time, contacts and the push.
#[derive(Debug, Clone)]
pub struct Simulator {
    contacts: Contacts,
    push: Option<ActivePush>,
    substeps: u32,
    on_violation: OnViolation,
    time: f64,
    q: [f64; 18],
    qd: [f64; 18],
    last: Evaluation,
    monitor: Monitor,
    stopped: Option<f64>,
    impacts: Vec<Impact>,
    /// Per foot: whether it has risen [`TOUCH_DOWN_CLEARANCE`] above the ground since it lifted.
    cleared: [bool; 4],
    /// How `M⁻¹` is applied ([`MassMethod::Inverse`] unless set for a comparison).
    method: MassMethod,
}

/// How far a lifted foot must rise before reaching the ground again counts as
/// a touch-down (or sink, if it never rose), m: it leaves the ground from on it,
/// and the first instants of a lift must not read as a landing.
pub const TOUCH_DOWN_CLEARANCE: f64 = 1e-3;

impl Simulator {
    /// A simulator at time 0 in state `(q0, q̇0)` (m, rad, m/s, rad/s). The
    /// contact model follows `ground.kind` (flat, incline: feet held; soft:
    /// springs); anchors are the foot positions at `q0`.
    pub fn new(
        robot: &Robot,
        ground: Ground,
        settings: &SimSettings,
        push: Option<Push>,
        q0: [f64; 18],
        qd0: [f64; 18],
    ) -> Result<Simulator, SimError> {
        let model = match ground.kind {
            TerrainKind::Soft => ContactModel::Soft,
            TerrainKind::Flat | TerrainKind::Incline => ContactModel::Held,
        };
        Self::with_model(robot, ground, model, settings, push, (q0, qd0))
    }

    /// Like [`Simulator::new`] with an explicit contact model (e.g.
    /// [`ContactModel::Free`] for flight tests; `ground` is then unused).
    /// `state` is `(q0, q̇0)`.
    pub fn with_model(
        robot: &Robot,
        ground: Ground,
        model: ContactModel,
        settings: &SimSettings,
        push: Option<Push>,
        state: ([f64; 18], [f64; 18]),
    ) -> Result<Simulator, SimError> {
        let (q0, qd0) = state;
        check_inputs(&ground, model, settings, &q0, &qd0)?;
        check_robot(robot, &q0, &ground.normals())?;
        let mut anchors = [[0.0; 3]; 4];
        Generated.feet(&q0, &ground.normals(), &mut anchors);
        let radius = robot.foot_radius();
        let omega = 2.0 * std::f64::consts::PI * settings.baumgarte_hz;
        Ok(Simulator {
            contacts: Contacts { model, ground, anchors, radius, omega, phase: [FootPhase::Stance; 4] },
            push: push.map(ActivePush::new).transpose()?,
            substeps: settings.substeps,
            on_violation: settings.on_violation,
            time: 0.0,
            q: q0,
            qd: qd0,
            last: Evaluation::default(),
            monitor: Monitor::default(),
            stopped: None,
            impacts: Vec::new(),
            cleared: [false; 4],
            method: MassMethod::Inverse,
        })
    }

    /// Applies `M⁻¹` by `method` from now on: [`MassMethod::Cholesky`] is the
    /// solve before the generated `M⁻¹`, kept for the tests and the bench that
    /// compare the two.
    #[doc(hidden)]
    pub fn set_mass_method(&mut self, method: MassMethod) {
        self.method = method;
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// True configuration `q` (18): m, rad.
    pub fn q(&self) -> &[f64; 18] {
        &self.q
    }

    /// True velocity `q̇` (18): m/s, rad/s (Euler rates).
    pub fn qd(&self) -> &[f64; 18] {
        &self.qd
    }

    /// The contact model in use.
    pub fn contact_model(&self) -> ContactModel {
        self.contacts.model
    }

    /// The ground.
    pub fn ground(&self) -> &Ground {
        &self.contacts.ground
    }

    /// Each foot's phase (on the ground or in the air).
    pub fn phases(&self) -> [FootPhase; 4] {
        self.contacts.phase
    }

    /// Lifts foot `foot` (0-based, leg order) off the ground: from now on it is
    /// free (no contact force, not judged) until it touches down again. A foot
    /// already in the air stays so. Meaningless, and refused, without contacts.
    pub fn lift(&mut self, foot: usize) -> Result<(), SimError> {
        if foot >= 4 || self.contacts.model == ContactModel::Free {
            return Err(SimError::Invalid(format!("lift: foot {foot} (0..4) with ground contact")));
        }
        self.contacts.phase[foot] = FootPhase::Swing;
        let height = self.contacts.ground.height(&Vector3::from(self.feet()[foot]));
        self.cleared[foot] = height > TOUCH_DOWN_CLEARANCE;
        Ok(())
    }

    /// What a touch-down of swing foot `foot` held at `anchor` would do now,
    /// the state left as it is: `q̇⁺` after the plastic impact (the
    /// inertia-weighted projection onto every stance foot's held directions,
    /// this one's included) and each foot's impulse (world, N·s). `t` labels errors.
    pub fn impact_if_down(
        &self,
        foot: usize,
        anchor: [f64; 3],
        t: f64,
    ) -> Result<([f64; 18], [[f64; 3]; 4]), SimError> {
        if foot >= 4 || self.contacts.model == ContactModel::Free {
            return Err(SimError::Invalid(format!("impact: foot {foot} (0..4) with ground contact")));
        }
        let mut contacts = self.contacts.clone();
        (contacts.phase[foot], contacts.anchors[foot]) = (FootPhase::Stance, anchor);
        dynamics::plastic_impact(&contacts, &self.q, &self.qd, self.method)
            .ok_or(SimError::Singular { what: "touch-down impact", time: t })
    }

    /// Every touch-down so far, in time order.
    pub fn impacts(&self) -> &[Impact] {
        &self.impacts
    }

    /// Foot anchors of the held directions (where each foot was at the start
    /// or touched down last), world, m.
    pub fn anchors(&self) -> &[[f64; 3]; 4] {
        &self.contacts.anchors
    }

    /// Current foot contact points on the ground's plane, world, m.
    pub fn feet(&self) -> [[f64; 3]; 4] {
        let mut feet = [[0.0; 3]; 4];
        Generated.feet(&self.q, &self.contacts.ground.normals(), &mut feet);
        feet
    }

    /// True contact forces (ground on robot) of the last [`step`](Self::step),
    /// world frame, N, leg order: evaluated at the state the step started from
    /// with its torques (the forces a controller's prediction for that tick
    /// should match). Zero before the first step.
    pub fn contact_forces(&self) -> [[f64; 3]; 4] {
        self.last.forces
    }

    /// [`contact_forces`](Self::contact_forces) in each foot's contact frame `[t1, t2, n]`, N.
    pub fn contact_forces_local(&self) -> [[f64; 3]; 4] {
        self.last.forces.map(|f| self.to_local(&f))
    }

    /// The full evaluation (q̈, forces, push) at the start of the last step.
    pub fn last_evaluation(&self) -> &Evaluation {
        &self.last
    }

    /// Push force acting at the start of the last step (sampled over its first
    /// integration step), world, N.
    pub fn push_force(&self) -> [f64; 3] {
        self.last.push
    }

    /// The push force at time `t` (s), world, N (zero without a push or outside its window).
    pub fn push_at(&self, t: f64) -> [f64; 3] {
        self.push.as_ref().map_or([0.0; 3], |p| p.force_at(t).into())
    }

    /// Accelerations and contact forces at the current state with torques `tau`
    /// (12, N·m) and the push at the current time; the state is not changed.
    pub fn evaluate(&self, tau: &[f64; 12]) -> Result<Evaluation, SimError> {
        let push = self.push_at(self.time);
        self.evaluate_at((&self.q, &self.qd), tau, push)
    }

    /// Every contact violation interval so far (closed ones, then open ones
    /// ending now).
    pub fn violations(&self) -> Vec<ViolationInterval> {
        self.monitor.intervals(self.time)
    }

    /// Every change of a foot's verdict so far.
    pub fn events(&self) -> &[ContactEvent] {
        self.monitor.events()
    }

    /// Whether the run was stopped by a violation (`on_violation = "stop"`).
    pub fn failed(&self) -> bool {
        self.stopped.is_some()
    }

    /// Advances one control period `dt` (s) in `substeps` RK4 steps with the
    /// joint torques `tau` (12, N·m) held. Fails on bad input, a singular
    /// system, a non-finite state, or when the run was already stopped.
    pub fn step(&mut self, tau: &[f64; 12], dt: f64) -> Result<StepReport, SimError> {
        if let Some(time) = self.stopped {
            return Err(SimError::Stopped { time });
        }
        if !(dt.is_finite() && dt > 0.0) || tau.iter().any(|t| !t.is_finite()) {
            return Err(SimError::Invalid(format!("step: dt = {dt} must be > 0 and tau finite")));
        }
        let h = dt / f64::from(self.substeps);
        let t0 = self.time;
        let mut report = StepReport::default();
        for k in 0..self.substeps {
            let t = t0 + f64::from(k) * h;
            let first = self.substep(tau, t, h)?;
            if k == 0 {
                self.last = first.clone();
            }
            if self.judge(t, &first, &mut report) {
                self.stopped = Some(t);
                self.time = t;
                report.failed = true;
                return Ok(report);
            }
            self.commit(first.qdd, tau, t, h)?;
            self.touch_down(t + h, &mut report)?;
        }
        self.time = t0 + dt;
        Ok(report)
    }

    /// Puts down every swing foot whose contact point has reached the ground
    /// (height ≤ 0 once it has been [`TOUCH_DOWN_CLEARANCE`] above it since it
    /// lifted, or that far below it if it never was) moving towards it (on
    /// soft ground, whichever way it moves): the plastic impact projects `q̇` onto
    /// the new set of held directions, and the foot is held from then on where
    /// it met the ground (its point at the end of the integration step, at most
    /// one step's travel below the surface: anchoring it on the surface instead
    /// would let the Baumgarte term pull it up, a force no controller predicts). On soft ground the spring acts by itself; the impact
    /// stops the foot along the held tangents only.
    fn touch_down(&mut self, t: f64, report: &mut StepReport) -> Result<(), SimError> {
        if !self.contacts.phase.contains(&FootPhase::Swing) {
            return Ok(());
        }
        let normals = self.contacts.ground.normals();
        let (mut feet, mut jac) = ([[0.0; 3]; 4], [[0.0; 18]; 12]);
        Generated.feet(&self.q, &normals, &mut feet);
        Generated.foot_jacobian(&self.q, &normals, &mut jac);
        let n = self.contacts.ground.normal();
        let swing = self.contacts.phase.map(|p| p == FootPhase::Swing);
        for foot in (0..4).filter(|&f| swing[f]) {
            let velocity: [f64; 3] =
                std::array::from_fn(|r| (0..18).map(|c| jac[3 * foot + r][c] * self.qd[c]).sum());
            let p = Vector3::from(feet[foot]);
            let height = self.contacts.ground.height(&p);
            self.cleared[foot] |= height > TOUCH_DOWN_CLEARANCE;
            let reached = if self.cleared[foot] { height <= 0.0 } else { height <= -TOUCH_DOWN_CLEARANCE };
            // On soft ground the spring acts from the first contact, and its damper can turn the foot
            // within an integration step: reaching the ground is the touch-down there.
            let into = n.dot(&Vector3::from(velocity)) < 0.0 || self.contacts.model == ContactModel::Soft;
            if !reached || !into {
                continue;
            }
            let anchor: [f64; 3] = p.into();
            let (after, impulses) = self.impact_if_down(foot, anchor, t)?;
            (self.contacts.phase[foot], self.contacts.anchors[foot], self.qd) =
                (FootPhase::Stance, anchor, after);
            self.impacts.push(Impact {
                time: t,
                foot,
                velocity_before: velocity,
                impulse: impulses[foot],
                anchor,
            });
            report.touch_down[foot] = true;
        }
        Ok(())
    }

    /// Stage-1 evaluation of the integration step from `t` of length `h`.
    fn substep(&self, tau: &[f64; 12], t: f64, h: f64) -> Result<Evaluation, SimError> {
        let push = self.push_at(t + 0.5 * h);
        self.evaluate_at((&self.q, &self.qd), tau, push)
    }

    /// Judges the stage-1 forces; true if the run must stop.
    fn judge(&mut self, t: f64, first: &Evaluation, report: &mut StepReport) -> bool {
        if self.contacts.model == ContactModel::Free {
            return false;
        }
        let local = first.forces.map(|f| self.to_local(&f));
        let verdicts = self.monitor.record(t, &local, self.contacts.ground.mu, &self.contacts.phase);
        for (foot, v) in verdicts.iter().enumerate() {
            report.lift_off[foot] |= v.lift_off;
            report.slip[foot] |= v.slip;
        }
        self.on_violation == OnViolation::Stop && verdicts.iter().any(Verdict::violated)
    }

    /// Finishes the RK4 step from `t` (stage-1 acceleration `a1`) and stores the state.
    fn commit(&mut self, a1: [f64; 18], tau: &[f64; 12], t: f64, h: f64) -> Result<(), SimError> {
        let push = self.push_at(t + 0.5 * h);
        let (q, qd) = (self.q, self.qd);
        let accel = |s: &([f64; 18], [f64; 18])| self.evaluate_at((&s.0, &s.1), tau, push).map(|e| e.qdd);
        let s2 = (axpy(&q, 0.5 * h, &qd), axpy(&qd, 0.5 * h, &a1));
        let a2 = accel(&s2)?;
        let s3 = (axpy(&q, 0.5 * h, &s2.1), axpy(&qd, 0.5 * h, &a2));
        let a3 = accel(&s3)?;
        let s4 = (axpy(&q, h, &s3.1), axpy(&qd, h, &a3));
        let a4 = accel(&s4)?;
        let next_q = rk4_combine(&q, h, [&qd, &s2.1, &s3.1, &s4.1]);
        let next_qd = rk4_combine(&qd, h, [&a1, &a2, &a3, &a4]);
        if next_q.iter().chain(&next_qd).any(|x| !x.is_finite()) {
            return Err(SimError::NonFinite { time: t + h });
        }
        (self.q, self.qd) = (next_q, next_qd);
        Ok(())
    }

    fn evaluate_at(
        &self,
        state: (&[f64; 18], &[f64; 18]),
        tau: &[f64; 12],
        push: [f64; 3],
    ) -> Result<Evaluation, SimError> {
        let q_push = match &self.push {
            Some(p) => point_force(state.0, &p.push.point, &Vector3::from(push)),
            None => [0.0; 18],
        };
        let (qdd, forces) = dynamics::evaluate(&self.contacts, state, tau, &q_push, self.time, self.method)?;
        Ok(Evaluation { qdd, forces, push })
    }

    fn to_local(&self, f: &[f64; 3]) -> [f64; 3] {
        (self.contacts.ground.frame.transpose() * Vector3::from(*f)).into()
    }
}

/// `x + s·y`.
fn axpy(x: &[f64; 18], s: f64, y: &[f64; 18]) -> [f64; 18] {
    std::array::from_fn(|i| x[i] + s * y[i])
}

/// `x + h/6 (k1 + 2 k2 + 2 k3 + k4)`.
fn rk4_combine(x: &[f64; 18], h: f64, k: [&[f64; 18]; 4]) -> [f64; 18] {
    std::array::from_fn(|i| x[i] + h / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]))
}

fn check_inputs(
    ground: &Ground,
    model: ContactModel,
    settings: &SimSettings,
    q0: &[f64; 18],
    qd0: &[f64; 18],
) -> Result<(), SimError> {
    let bad = |m: &str| Err(SimError::Invalid(m.to_string()));
    if q0.iter().chain(qd0).any(|x| !x.is_finite()) {
        return bad("q0 and qd0 must be finite");
    }
    if settings.substeps == 0 || !(settings.baumgarte_hz.is_finite() && settings.baumgarte_hz >= 0.0) {
        return bad("settings: substeps must be >= 1 and baumgarte_hz finite and >= 0");
    }
    if model == ContactModel::Free {
        return Ok(());
    }
    if ground.frame.iter().any(|x| !x.is_finite()) || !(ground.mu.is_finite() && ground.mu >= 0.0) {
        return bad("ground: frame must be finite and mu >= 0");
    }
    let soft_ok = ground.stiffness.is_finite()
        && ground.stiffness > 0.0
        && ground.damping.is_finite()
        && ground.damping >= 0.0;
    if model == ContactModel::Soft && !soft_ok {
        return bad("soft ground: stiffness must be > 0 and damping >= 0, both finite");
    }
    Ok(())
}

/// The simulator integrates the generated kernels: `robot` must be their robot.
fn check_robot(robot: &Robot, q0: &[f64; 18], normals: &Normals) -> Result<(), SimError> {
    let mut generated = [[0.0; 3]; 4];
    Generated.feet(q0, normals, &mut generated);
    let generic = feet_of(robot, q0, normals);
    let gap = (0..4).map(|l| (Vector3::from(generated[l]) - generic[l]).norm()).fold(0.0, f64::max);
    if gap > 1e-9 {
        return Err(SimError::RobotMismatch(format!("feet differ by {gap:.3e} m at q0")));
    }
    Ok(())
}
