//! The step supervisor: stand while the controller can hold the push, step
//! when it cannot.
//!
//! Called every tick before the controller with what the controller already
//! knows (the measured base state, the feet, the contact sensors, and the
//! normal forces its last tick predicted), it answers the tick's stance set,
//! swing target and base target ([`FootCommand`]). One leg swings at a time,
//! or with `pair_steps` a diagonal pair.
//!
//! - **Trigger** ([`Trigger`]). A capture step starts when, with four feet
//!   down, a foot is being unloaded (its predicted normal force, extrapolated
//!   `unload_lookahead` ahead from its last two ticks if both came from the
//!   same stance set, below `unload_fraction` of its static share
//!   `m g / 4`: the QP has reached the tumbling bound and that foot is about to
//!   leave the ground), or when the instantaneous capture point
//!   `ξ = x + ẋ/ω`, `ω = √(g/h)`, lies outside the support polygon shrunk by
//!   `capture_margin`.
//! - **Leg.** The unloaded foot itself, if every other foot carries at least
//!   `others_fraction` of its share ([`StepSupervisor::others_carry`]), or for the capture point the foot
//!   whose step puts it deepest inside the new polygon
//!   ([`StepSupervisor::leg_towards_capture`]; none if no step moves the
//!   polygon towards it). Either only if its lifting leaves a triangle that
//!   holds the base's ground projection by `support_margin` (the controller
//!   can then keep every edge moment of the triangle positive), and not a foot
//!   down for less than `min_stance_time`.
//! - **Foothold** ([`StepSupervisor::capture_foothold`]). The foot's nominal place
//!   around the capture point (`ξ` + its nominal offset from the base, turned by
//!   the base's yaw), clipped to the disc the leg reaches on the ground from
//!   its hip at the base's predicted position at touch-down, and kept
//!   `keep_out` from the other feet.
//! - **Swing.** A quintic in x–y from lift-off to the foothold over
//!   `swing_duration`; in z up to `apex_height` above the higher end in the
//!   first half and down to `touch_down_depth` (default [`crate::lift::PRESS_DEPTH`]) below the foothold in the second,
//!   so the foot meets the ground moving down. Touch-down is the contact
//!   sensor's, early or late.
//! - **Base target.** When a step starts the base target moves (a quintic
//!   over the swing) to the centre of the support the step will make (the
//!   base position whose nominal stance has the feet's centroid), and on
//!   touch-down to the centre of the support it made: the robot does not walk
//!   back to where it was pushed from.
//! - **Pair steps** (`pair_steps`, off by default). A capture point past an
//!   edge that no single step moves (along a body axis: the two feet of that
//!   edge carry the robot) steps a diagonal pair, each foot to its nominal
//!   place around the capture point predicted for touch-down on the other
//!   diagonal ([`line_capture_at_touch_down`]); the feet land one by one.
//! - **Restoring steps.** Once the base has settled (speed under
//!   `settle_speed`, four feet down for `settle_time`), each foot more than
//!   `restore_tolerance` from its nominal place around the (now fixed) base
//!   target is put back there: the base shifts towards the other three feet,
//!   the foot steps, the base shifts back.

use crate::foothold::{without, xy_corners, Placement};
use crate::lift::PRESS_DEPTH;
use crate::plane::{self, Point};
use crate::swing::{Quintic, SwingPath};
use crate::{FootCommand, GaitError};
use pushrec_control::{StanceSet, SwingTarget};

/// Gravity used for the capture point's `ω = √(g/h)`, m/s².
pub const GRAVITY: f64 = 9.81;

/// The linear inverted pendulum's rate `ω = √(g/h)` of a base `height` (m)
/// above the ground, 1/s.
pub fn pendulum_rate(height: f64) -> f64 {
    (GRAVITY / height).sqrt()
}

/// The instantaneous capture point `ξ = x + ẋ/ω` of a base at `base` moving
/// at `base_rate` (x–y of each, world, m and m/s), `omega` its [`pendulum_rate`].
pub fn capture_point(base: &[f64; 6], base_rate: &[f64; 6], omega: f64) -> Point {
    std::array::from_fn(|k| base[k] + base_rate[k] / omega)
}

/// `[stepping]`: how and when the supervisor steps. Lengths in m, times in s.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct StepSettings {
    /// How long a swing takes, s.
    pub swing_duration: f64,
    /// How high a swing foot rises above the higher of its lift-off and touch-down points, m.
    pub apex_height: f64,
    /// How far below its foothold a swing foot aims, so it meets the ground moving down, m.
    pub touch_down_depth: f64,
    /// The share of the swing over which the foot travels across (0–1; see
    /// `WalkSettings::swing_travel`): 1 moves it across until the swing's end.
    pub swing_travel: f64,
    /// A stance foot whose predicted normal force falls below this fraction of
    /// its static share `m g / 4` starts a step.
    pub unload_fraction: f64,
    /// How far ahead the normal force is extrapolated from its last two ticks, s.
    pub unload_lookahead: f64,
    /// An unloaded foot is lifted only if every other foot carries at least this fraction of its static share.
    pub others_fraction: f64,
    /// The capture point outside the support polygon shrunk by this starts a step, m.
    pub capture_margin: f64,
    /// A foot is lifted only if the base's ground projection lies this far inside the other three, m.
    pub support_margin: f64,
    /// The least distance of a foothold from the other feet, m.
    pub keep_out: f64,
    /// How far short of the leg's longest reach (hip to foot centre) a foothold stays, m.
    pub reach_margin: f64,
    /// A foot that touched down less than this ago is not lifted again, s.
    pub min_stance_time: f64,
    /// Most steps of a run (capture and restoring).
    pub max_steps: u32,
    /// Base speed under which the robot counts as settled, m/s.
    pub settle_speed: f64,
    /// How long four feet must be down before a restoring step, s.
    pub settle_time: f64,
    /// A settled foot farther than this from its nominal place is stepped back to it, m.
    pub restore_tolerance: f64,
    /// How long the base's shift over three feet (and back) around a restoring step takes, s.
    pub shift_duration: f64,
    /// How far the base shifts towards the centroid of the three feet before a restoring step (0–1).
    pub shift_fraction: f64,
    /// Whether a capture point past an edge no single step can move starts a
    /// pair step: two diagonal feet swing together while the controller
    /// balances on the other diagonal (a trot step; off: such a push takes no
    /// step). See [`StepSupervisor::pair_towards_capture`].
    pub pair_steps: bool,
}

impl Default for StepSettings {
    fn default() -> StepSettings {
        StepSettings {
            swing_duration: 0.25,
            apex_height: 0.06,
            touch_down_depth: PRESS_DEPTH,
            swing_travel: 1.0,
            unload_fraction: 0.05,
            unload_lookahead: 0.003,
            others_fraction: 0.2,
            capture_margin: 0.02,
            support_margin: 0.0,
            keep_out: 0.12,
            reach_margin: 0.02,
            min_stance_time: 0.1,
            max_steps: 8,
            settle_speed: 0.05,
            settle_time: 0.3,
            restore_tolerance: 0.05,
            shift_duration: 0.35,
            shift_fraction: 0.6,
            pair_steps: false,
        }
    }
}

impl StepSettings {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), GaitError> {
        let swing = crate::swing::shape_ranges(self.apex_height, self.touch_down_depth, self.swing_travel);
        crate::check_ranges("stepping", &swing)?;
        crate::check_ranges(
            "stepping",
            &[
                ("swing_duration", self.swing_duration, 0.1, 1.0),
                ("unload_fraction", self.unload_fraction, 0.0, 1.0),
                ("unload_lookahead", self.unload_lookahead, 0.0, 0.1),
                ("others_fraction", self.others_fraction, 0.0, 1.0),
                ("capture_margin", self.capture_margin, -0.5, 0.5),
                ("support_margin", self.support_margin, 0.0, 0.5),
                ("keep_out", self.keep_out, 0.0, 1.0),
                ("reach_margin", self.reach_margin, 0.0, 0.5),
                ("min_stance_time", self.min_stance_time, 0.0, 10.0),
                ("settle_speed", self.settle_speed, 0.0, 10.0),
                ("settle_time", self.settle_time, 0.0, 100.0),
                ("restore_tolerance", self.restore_tolerance, 0.0, 1.0),
                ("shift_duration", self.shift_duration, 0.01, 10.0),
                ("shift_fraction", self.shift_fraction, 0.0, 1.0),
            ],
        )?;
        if self.max_steps > 1000 {
            return Err(GaitError(format!("stepping.max_steps = {} is above 1000", self.max_steps)));
        }
        Ok(())
    }
}

/// On a line support (two feet down at `line`, x–y), where the capture point
/// and the base will be after `duration`, linear inverted pendulum about the
/// line (rate `omega`): across the line the capture point's distance grows as
/// `e^{ωT}` and the base's as `x⊥(T) = ξ⊥/2 e^{ωT} + (x⊥ − ξ⊥/2) e^{−ωT}`;
/// along it both keep their place (the feet can brake along the line). World x–y, m.
pub fn line_capture_at_touch_down(
    input: &StepInput,
    line: [Point; 2],
    omega: f64,
    duration: f64,
) -> (Point, Point) {
    let base = [input.base[0], input.base[1]];
    let xi = capture_point(&input.base, &input.base_rate, omega);
    let along = [line[0][0] - line[1][0], line[0][1] - line[1][1]];
    let length = along[0].hypot(along[1]);
    if length < 1e-9 {
        return (xi, base);
    }
    let across = [-along[1] / length, along[0] / length];
    let distance = |p: Point| (p[0] - line[1][0]) * across[0] + (p[1] - line[1][1]) * across[1];
    let (xi_across, base_across) = (distance(xi), distance(base));
    let grown = xi_across * (omega * duration).exp();
    let base_then = grown / 2.0 + (base_across - xi_across / 2.0) * (-omega * duration).exp();
    let moved =
        |p: Point, from: f64, to: f64| [p[0] + (to - from) * across[0], p[1] + (to - from) * across[1]];
    (moved(xi, xi_across, grown), moved(base, base_across, base_then))
}

/// One leg's geometry, from the robot's model at its nominal stance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegGeometry {
    /// The hip-pitch joint's origin from the base origin in the nominal stance, heading frame (world turned by the base's yaw), m.
    pub hip: [f64; 3],
    /// The foot's contact point from the base origin in the nominal stance, heading frame, m.
    pub nominal_foot: [f64; 3],
    /// The longest hip-to-foot-centre distance (full extension), m.
    pub reach: f64,
    /// The foot's ball radius (0: point foot), m.
    pub foot_radius: f64,
}

/// What the supervisor knows of the robot and the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepGeometry {
    /// Leg order LF, LH, RH, RF.
    pub legs: [LegGeometry; 4],
    /// The base origin's nominal height above the ground, m (the capture point's `h`).
    pub base_height: f64,
    /// The robot's weight `m g`, N.
    pub weight: f64,
    /// The ground's unit normal, world.
    pub ground_normal: [f64; 3],
}

/// What the supervisor reads each tick: measured state and the controller's last prediction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInput {
    /// Time, s.
    pub t: f64,
    /// Base pose (x, y, z, roll, pitch, yaw), m and rad.
    pub base: [f64; 6],
    /// Base rates, m/s and rad/s.
    pub base_rate: [f64; 6],
    /// Each foot's contact point, world, m.
    pub feet: [[f64; 3]; 4],
    /// Each foot's contact sensor (true: on the ground).
    pub in_contact: [bool; 4],
    /// The normal force the controller's last tick predicted for each foot, N (0 for a swing foot).
    pub normal_forces: [f64; 4],
}

/// Why a step started.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Trigger {
    /// A foot was being unloaded by the controller (the leg named).
    Unloaded(usize),
    /// The capture point left the shrunk support polygon.
    CapturePoint,
    /// A foot far from its nominal place after the robot settled (the leg named).
    Restore(usize),
}

/// Where the supervisor is.
// A pair step's two swing paths make `Swinging` large; boxing it would
// allocate at every step, and the tick must not.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepMode {
    /// Four feet down; stepping when a trigger fires.
    Standing,
    /// The base shifting over three feet before a restoring step of the leg named.
    Shifting(usize),
    /// A leg in the air.
    Swinging(Swing),
}

/// One swing: from lift-off to the foothold, of one leg or of a diagonal pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Swing {
    /// The leg, 0-based leg order.
    pub leg: usize,
    /// Why it steps.
    pub trigger: Trigger,
    /// Lift-off time, s.
    pub start: f64,
    /// The foothold it aims for, world, m.
    pub foothold: [f64; 3],
    path: SwingPath,
    left_ground: bool,
    landed: bool,
    /// In a pair step, the diagonal partner swinging with `leg`.
    pub partner: Option<PartnerSwing>,
}

/// The second leg of a pair step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PartnerSwing {
    /// The leg, 0-based leg order.
    pub leg: usize,
    /// The foothold it aims for, world, m.
    pub foothold: [f64; 3],
    path: SwingPath,
    left_ground: bool,
    landed: bool,
}

/// A leg's diagonal partner (LF–RH, LH–RF), leg order.
pub fn diagonal_partner(leg: usize) -> usize {
    (leg + 2) % 4
}

/// Decides, tick by tick, whether to stand or step, and where (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct StepSupervisor {
    settings: StepSettings,
    placement: Placement,
    omega: f64,
    /// The base target's fixed coordinates (z, roll, pitch, yaw and the x–y rest).
    target: [f64; 6],
    /// The base target's x–y profile.
    base_xy: [Quintic; 2],
    /// Where a restoring shift returns the base, x–y.
    home: Point,
    mode: StepMode,
    steps: u32,
    capture_point: Point,
    /// The previous tick's normal forces and time.
    last_normals: Option<(f64, [f64; 4])>,
    /// The stance sets the controller used for `last_normals` and for this tick's normals (the last command's).
    normals_stance: (Option<StanceSet>, StanceSet),
    /// When each foot last touched down (−∞: down since the start).
    landed: [f64; 4],
    last_trigger: Option<Trigger>,
}

impl StepSupervisor {
    /// A supervisor for a robot standing with its base target at `target`.
    pub fn new(
        settings: StepSettings,
        geometry: StepGeometry,
        target: [f64; 6],
    ) -> Result<StepSupervisor, GaitError> {
        settings.validate()?;
        if !(geometry.base_height > 0.0 && geometry.weight > 0.0) {
            return Err(GaitError("stepping: the base height and the weight must be positive".into()));
        }
        let hold = |k: usize| Quintic { start: 0.0, duration: 1.0, from: target[k], to: target[k] };
        Ok(StepSupervisor {
            settings,
            placement: Placement {
                geometry,
                reach_margin: settings.reach_margin,
                keep_out: settings.keep_out,
            },
            omega: pendulum_rate(geometry.base_height),
            target,
            base_xy: [hold(0), hold(1)],
            home: [target[0], target[1]],
            mode: StepMode::Standing,
            steps: 0,
            capture_point: [target[0], target[1]],
            last_normals: None,
            normals_stance: (None, StanceSet::ALL),
            landed: [f64::NEG_INFINITY; 4],
            last_trigger: None,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &StepSettings {
        &self.settings
    }

    /// Where the supervisor is.
    pub fn mode(&self) -> StepMode {
        self.mode
    }

    /// Steps completed (touched down) so far.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// The instantaneous capture point `x + ẋ/ω` of the last tick, world x–y, m.
    pub fn capture_point(&self) -> Point {
        self.capture_point
    }

    /// `ω = √(g/h)`, 1/s.
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// The foothold of each swinging leg, world, m (`None` for a foot down), leg order.
    pub fn planned_footholds(&self) -> [Option<[f64; 3]>; 4] {
        let mut footholds = [None; 4];
        if let StepMode::Swinging(swing) = &self.mode {
            footholds[swing.leg] = (!swing.landed).then_some(swing.foothold);
            if let Some(p) = &swing.partner {
                footholds[p.leg] = (!p.landed).then_some(p.foothold);
            }
        }
        footholds
    }

    /// Why the last step started.
    pub fn last_trigger(&self) -> Option<Trigger> {
        self.last_trigger
    }

    /// The command of this tick.
    pub fn tick(&mut self, input: &StepInput) -> FootCommand {
        let t = input.t;
        self.capture_point = self.capture_point_of(input);
        self.mode = match self.mode {
            StepMode::Standing => self.standing(input),
            StepMode::Shifting(leg) => self.shifting(leg, input),
            StepMode::Swinging(swing) => self.swinging(swing, input),
        };
        self.last_normals = Some((t, input.normal_forces));
        let command = self.command(t);
        self.normals_stance = (Some(self.normals_stance.1), command.stance);
        command
    }

    fn capture_point_of(&self, input: &StepInput) -> Point {
        capture_point(&input.base, &input.base_rate, self.omega)
    }

    fn standing(&mut self, input: &StepInput) -> StepMode {
        if self.steps >= self.settings.max_steps {
            return StepMode::Standing;
        }
        if let Some(trigger) = self.capture_trigger(input) {
            let leg = match trigger {
                Trigger::Unloaded(leg) => {
                    (self.can_lift(leg, input) && self.others_carry(leg, input)).then_some(leg)
                }
                _ => self.leg_towards_capture(input),
            };
            if let Some(leg) = leg {
                return self.start_swing(leg, trigger, self.capture_foothold(leg, input), input);
            }
            let pair = match trigger {
                Trigger::CapturePoint => self.pair_towards_capture(input),
                _ => None,
            };
            if let Some(leg) = pair {
                return self.start_pair_swing(leg, trigger, input);
            }
        }
        match self.restore_candidate(input) {
            Some(leg) => self.start_shift(leg, input),
            None => StepMode::Standing,
        }
    }

    /// Whether a capture step is due (see [`Trigger`]).
    pub fn capture_trigger(&self, input: &StepInput) -> Option<Trigger> {
        let threshold = self.settings.unload_fraction * self.placement.geometry.weight / 4.0;
        let trend = |leg: usize| {
            let now = input.normal_forces[leg];
            // Across a change of the stance set (a lift-off, a touch-down) the forces jump: no trend.
            let same_set = self.normals_stance.0 == Some(self.normals_stance.1);
            match self.last_normals {
                Some((t0, before)) if input.t > t0 && same_set => {
                    now + (now - before[leg]) / (input.t - t0) * self.settings.unload_lookahead
                }
                _ => now,
            }
        };
        let unloaded = (0..4)
            .filter(|&l| input.t - self.landed[l] >= self.settings.min_stance_time)
            .map(|l| (l, trend(l)))
            .filter(|&(_, f)| f < threshold)
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((leg, _)) = unloaded {
            return Some(Trigger::Unloaded(leg));
        }
        let corners = xy_corners(&input.feet, StanceSet::ALL);
        let outside =
            plane::margin(self.capture_point, &corners.0[..corners.1]) < self.settings.capture_margin;
        outside.then_some(Trigger::CapturePoint)
    }

    /// Whether every foot but `leg` carries at least `others_fraction` of its
    /// static share: lifting `leg` then leaves three loaded feet. Pushed along
    /// an axis of the body the two feet off the tipping edge unload together,
    /// and lifting one would only hasten the other's lift-off.
    pub fn others_carry(&self, leg: usize, input: &StepInput) -> bool {
        let floor = self.settings.others_fraction * self.placement.geometry.weight / 4.0;
        (0..4).filter(|&l| l != leg).all(|l| input.normal_forces[l] >= floor)
    }

    /// Whether `leg` may be lifted: down for `min_stance_time` and its
    /// triangle holding the base's ground projection by `support_margin`.
    pub fn can_lift(&self, leg: usize, input: &StepInput) -> bool {
        let base = [input.base[0], input.base[1]];
        input.t - self.landed[leg] >= self.settings.min_stance_time
            && self.triangle_margin(leg, base, &input.feet) >= self.settings.support_margin
    }

    /// For a capture point outside the polygon: the leg that may be lifted
    /// (`can_lift`) whose foothold puts the capture
    /// point deepest inside the new polygon, if deeper than now by 1 mm. None
    /// if no step moves the polygon towards it: a foot can move only the
    /// edges it spans, and the two feet of the edge the capture point has
    /// crossed carry the robot.
    pub fn leg_towards_capture(&self, input: &StepInput) -> Option<usize> {
        let depth = |feet: &[[f64; 3]; 4]| {
            let (corners, count) = xy_corners(feet, StanceSet::ALL);
            plane::margin(self.capture_point, &corners[..count])
        };
        let now = depth(&input.feet);
        let after = |leg: usize| {
            let mut feet = input.feet;
            feet[leg] = self.capture_foothold(leg, input);
            depth(&feet)
        };
        (0..4)
            .filter(|&leg| self.can_lift(leg, input))
            .map(|leg| (leg, after(leg)))
            .filter(|&(_, d)| d > now + 1e-3)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(leg, _)| leg)
    }

    /// With pair steps on and a capture point no single step can chase: the
    /// leg of the diagonal pair (the lower-numbered) whose two footholds
    /// ([`StepSupervisor::pair_footholds`]) put the capture point predicted
    /// for their touch-down deepest inside the new polygon, if deeper than the
    /// capture point is in the polygon now by 1 mm; both feet down for `min_stance_time`.
    pub fn pair_towards_capture(&self, input: &StepInput) -> Option<usize> {
        if !self.settings.pair_steps {
            return None;
        }
        let depth = |capture: Point, feet: &[[f64; 3]; 4]| {
            let (corners, count) = xy_corners(feet, StanceSet::ALL);
            plane::margin(capture, &corners[..count])
        };
        let now = depth(self.capture_point, &input.feet);
        let down_long = |l: usize| input.t - self.landed[l] >= self.settings.min_stance_time;
        let after = |leg: usize| {
            let (feet, capture, _) = self.pair_footholds(leg, input);
            depth(capture, &feet)
        };
        [0, 1]
            .into_iter()
            .filter(|&leg| down_long(leg) && down_long(diagonal_partner(leg)))
            .map(|leg| (leg, after(leg)))
            .filter(|&(_, d)| d > now + 1e-3)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(leg, _)| leg)
    }

    /// The feet after a pair step of `leg` and its diagonal partner: each at
    /// its nominal place around the capture point predicted for touch-down on
    /// the other diagonal ([`line_capture_at_touch_down`]), clipped to its
    /// reach from the base predicted then and kept off the other feet (the
    /// partner's off `leg`'s new foothold). Also that capture point and base, x–y.
    pub fn pair_footholds(&self, leg: usize, input: &StepInput) -> ([[f64; 3]; 4], Point, Point) {
        let partner = diagonal_partner(leg);
        let line = [input.feet[(leg + 1) % 4], input.feet[(leg + 3) % 4]].map(|f| [f[0], f[1]]);
        let (capture, base) =
            line_capture_at_touch_down(input, line, self.omega, self.settings.swing_duration);
        let mut feet = input.feet;
        for l in [leg, partner] {
            feet[l] = self.clip_foothold(l, self.around(l, capture), base, &StepInput { feet, ..*input });
        }
        (feet, capture, base)
    }

    /// How far `p` lies inside the triangle of the three feet other than `leg`, m.
    fn triangle_margin(&self, leg: usize, p: Point, feet: &[[f64; 3]; 4]) -> f64 {
        let (corners, count) = xy_corners(feet, without(leg));
        plane::margin(p, &corners[..count])
    }

    /// A capture step's foothold for `leg`: its nominal place around the
    /// capture point, clipped to the leg's reach from the base predicted at
    /// touch-down and kept off the other feet.
    pub fn capture_foothold(&self, leg: usize, input: &StepInput) -> [f64; 3] {
        let base = [input.base[0], input.base[1]];
        let travel: Point = std::array::from_fn(|k| input.base_rate[k] * self.settings.swing_duration);
        let to_capture: Point = std::array::from_fn(|k| self.capture_point[k] - base[k]);
        let limit = to_capture[0].hypot(to_capture[1]);
        let travel = plane::into_disc(travel, [0.0, 0.0], limit);
        let base_at_touch_down: Point = std::array::from_fn(|k| base[k] + travel[k]);
        let aim = self.around(leg, self.capture_point);
        self.clip_foothold(leg, aim, base_at_touch_down, input)
    }

    /// The foot's nominal place (x–y) with the base at `base`.
    fn around(&self, leg: usize, base: Point) -> Point {
        self.placement.nominal(leg, base, self.target[5])
    }

    /// `aim` clipped to the disc `leg` reaches on the ground from its hip with
    /// the base at `base`, kept `keep_out` from the other feet; on the ground's
    /// plane through the foot's current point ([`Placement::clip`]).
    pub fn clip_foothold(&self, leg: usize, aim: Point, base: Point, input: &StepInput) -> [f64; 3] {
        self.placement.clip(leg, aim, (base, self.target[5]), &input.feet)
    }

    fn start_swing(
        &mut self,
        leg: usize,
        trigger: Trigger,
        foothold: [f64; 3],
        input: &StepInput,
    ) -> StepMode {
        let (t, duration) = (input.t, self.settings.swing_duration);
        let path = self.swing_path(t, input.feet[leg], foothold);
        self.last_trigger = Some(trigger);
        if !matches!(trigger, Trigger::Restore(_)) {
            let mut feet = input.feet;
            feet[leg] = foothold;
            self.move_base(self.rest_point(&feet), t, duration);
        }
        StepMode::Swinging(Swing {
            leg,
            trigger,
            start: t,
            foothold,
            path,
            left_ground: false,
            landed: false,
            partner: None,
        })
    }

    /// A pair step of `leg` and its diagonal partner, each to its capture
    /// foothold (the partner's kept off `leg`'s), the base target moved to
    /// the rest point of the support they will make.
    fn start_pair_swing(&mut self, leg: usize, trigger: Trigger, input: &StepInput) -> StepMode {
        let (partner, t) = (diagonal_partner(leg), input.t);
        let (feet, _, _) = self.pair_footholds(leg, input);
        let partner_swing = PartnerSwing {
            leg: partner,
            foothold: feet[partner],
            path: self.swing_path(t, input.feet[partner], feet[partner]),
            left_ground: false,
            landed: false,
        };
        self.last_trigger = Some(trigger);
        self.move_base(self.rest_point(&feet), t, self.settings.swing_duration);
        StepMode::Swinging(Swing {
            leg,
            trigger,
            start: t,
            foothold: feet[leg],
            path: self.swing_path(t, input.feet[leg], feet[leg]),
            left_ground: false,
            landed: false,
            partner: Some(partner_swing),
        })
    }

    /// A swing from `from` to `to` starting at `t`.
    fn swing_path(&self, t: f64, from: [f64; 3], to: [f64; 3]) -> SwingPath {
        let s = &self.settings;
        SwingPath::with_travel(
            t,
            s.swing_duration,
            (from, to),
            s.apex_height,
            s.touch_down_depth,
            s.swing_travel,
        )
    }

    fn swinging(&mut self, mut swing: Swing, input: &StepInput) -> StepMode {
        let t = input.t;
        let mut land = |leg: usize, left_ground: &mut bool, landed: &mut bool| {
            *left_ground |= !input.in_contact[leg];
            if *left_ground && input.in_contact[leg] && !*landed {
                *landed = true;
                self.steps += 1;
                self.landed[leg] = t;
            }
        };
        land(swing.leg, &mut swing.left_ground, &mut swing.landed);
        if let Some(p) = &mut swing.partner {
            land(p.leg, &mut p.left_ground, &mut p.landed);
        }
        if !(swing.landed && swing.partner.is_none_or(|p| p.landed)) {
            return StepMode::Swinging(swing);
        }
        match swing.trigger {
            Trigger::Restore(_) => self.move_base(self.home, t, self.settings.shift_duration),
            _ => {
                self.home = self.rest_point(&input.feet);
                self.move_base(self.home, t, self.settings.swing_duration);
            }
        }
        StepMode::Standing
    }

    /// A foot to put back at its nominal place, once the robot has settled after a step.
    fn restore_candidate(&self, input: &StepInput) -> Option<usize> {
        let s = &self.settings;
        let settled = self.steps > 0
            && input.base_rate[0].hypot(input.base_rate[1]) < s.settle_speed
            && self.landed.iter().all(|&t| input.t - t >= s.settle_time)
            && input.t >= self.base_xy[0].start + self.base_xy[0].duration;
        if !settled {
            return None;
        }
        let deviation = |leg: usize| {
            let nominal = self.around(leg, self.home);
            (input.feet[leg][0] - nominal[0]).hypot(input.feet[leg][1] - nominal[1])
        };
        (0..4)
            .map(|l| (l, deviation(l)))
            .filter(|&(_, d)| d > s.restore_tolerance)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(l, _)| l)
    }

    fn start_shift(&mut self, leg: usize, input: &StepInput) -> StepMode {
        let others = (0..4).filter(|&l| l != leg);
        let centroid =
            others.fold([0.0; 2], |c, l| [c[0] + input.feet[l][0] / 3.0, c[1] + input.feet[l][1] / 3.0]);
        let f = self.settings.shift_fraction;
        let shifted = std::array::from_fn(|k| self.home[k] + f * (centroid[k] - self.home[k]));
        self.move_base(shifted, input.t, self.settings.shift_duration);
        StepMode::Shifting(leg)
    }

    fn shifting(&mut self, leg: usize, input: &StepInput) -> StepMode {
        let done = input.t >= self.base_xy[0].start + self.base_xy[0].duration;
        let base = [input.base[0], input.base[1]];
        if !done || self.triangle_margin(leg, base, &input.feet) < self.settings.support_margin {
            return StepMode::Shifting(leg);
        }
        let aim = self.around(leg, self.home);
        let foothold = self.clip_foothold(leg, aim, self.home, input);
        self.start_swing(leg, Trigger::Restore(leg), foothold, input)
    }

    /// Where the base should come to rest on `feet` ([`Placement::rest_point`]).
    fn rest_point(&self, feet: &[[f64; 3]; 4]) -> Point {
        self.placement.rest_point(feet, self.target[5])
    }

    /// Moves the base target's x–y from where it is at `t` to `to` over `duration`.
    fn move_base(&mut self, to: Point, t: f64, duration: f64) {
        for (k, profile) in self.base_xy.iter_mut().enumerate() {
            let from = profile.at(t)[0];
            *profile = Quintic { start: t, duration, from, to: to[k] };
        }
    }

    fn command(&self, t: f64) -> FootCommand {
        let mut feet = [true; 4];
        let mut swing_targets = [SwingTarget::default(); 4];
        if let StepMode::Swinging(swing) = &self.mode {
            feet[swing.leg] = swing.landed;
            swing_targets[swing.leg] = swing.path.target(t);
            if let Some(p) = &swing.partner {
                feet[p.leg] = p.landed;
                swing_targets[p.leg] = p.path.target(t);
            }
        }
        let (mut base_desired, mut base_rate_desired) = (self.target, [0.0; 6]);
        for k in 0..2 {
            [base_desired[k], base_rate_desired[k], _] = self.base_xy[k].at(t);
        }
        let stance = StanceSet::new(feet).expect("two feet or more");
        FootCommand { stance, swing_targets, base_desired, base_rate_desired }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FEET: [[f64; 3]; 4] =
        [[0.25, 0.18, 0.0], [-0.25, 0.18, 0.0], [-0.25, -0.18, 0.0], [0.25, -0.18, 0.0]];
    const LOADED: [f64; 4] = [122.6; 4];

    fn geometry() -> StepGeometry {
        let leg = |l: usize| LegGeometry {
            hip: [FEET[l][0], 0.6 * FEET[l][1], 0.0],
            nominal_foot: [FEET[l][0], FEET[l][1], -0.37],
            reach: 0.45,
            foot_radius: 0.0,
        };
        StepGeometry {
            legs: std::array::from_fn(leg),
            base_height: 0.37,
            weight: 490.5,
            ground_normal: [0.0, 0.0, 1.0],
        }
    }

    fn supervisor() -> StepSupervisor {
        StepSupervisor::new(StepSettings::default(), geometry(), [0.0, 0.0, 0.37, 0.0, 0.0, 0.0]).unwrap()
    }

    fn input(t: f64, base_xy: [f64; 2], velocity: [f64; 2], normals: [f64; 4]) -> StepInput {
        StepInput {
            t,
            base: [base_xy[0], base_xy[1], 0.37, 0.0, 0.0, 0.0],
            base_rate: [velocity[0], velocity[1], 0.0, 0.0, 0.0, 0.0],
            feet: FEET,
            in_contact: [true; 4],
            normal_forces: normals,
        }
    }

    fn swinging(s: &StepSupervisor) -> Option<Swing> {
        match s.mode() {
            StepMode::Swinging(swing) => Some(swing),
            _ => None,
        }
    }

    #[test]
    fn loaded_feet_and_a_capture_point_inside_keep_the_robot_standing() {
        let mut s = supervisor();
        for k in 0..100 {
            let command = s.tick(&input(0.001 * k as f64, [0.02, 0.01], [0.3, 0.2], LOADED));
            assert!(command.stance.is_all());
        }
        assert_eq!(s.mode(), StepMode::Standing);
        assert_eq!(s.last_trigger(), None);
    }

    #[test]
    fn a_foot_being_unloaded_is_lifted_before_its_force_reaches_zero() {
        let threshold = 0.05 * 490.5 / 4.0;
        let mut steady = supervisor();
        let low = [200.0, 200.0, threshold + 1.0, 100.0];
        steady.tick(&input(0.0, [0.0, 0.02], [0.0, 0.1], low));
        steady.tick(&input(0.001, [0.0, 0.02], [0.0, 0.1], low));
        assert_eq!(steady.mode(), StepMode::Standing, "low but steady: no step");

        let mut falling = supervisor();
        falling.tick(&input(0.0, [0.0, 0.02], [0.0, 0.1], [200.0, 200.0, threshold + 4.0, 100.0]));
        let command = falling.tick(&input(0.001, [0.0, 0.02], [0.0, 0.1], low));
        let swing = swinging(&falling).expect("falling by 3 N per ms: step now");
        assert_eq!((swing.leg, swing.trigger), (2, Trigger::Unloaded(2)));
        assert_eq!(command.stance.to_string(), "124");
    }

    #[test]
    fn a_capture_point_outside_the_shrunk_polygon_steps_the_foot_that_moves_the_polygon_towards_it() {
        let mut s = supervisor();
        // ξ = (0.019, 0.203): beyond the left edge at 0.18 m. Only a left foot moves that edge.
        s.tick(&input(0.0, [-0.02, -0.03], [0.2, 1.2], LOADED));
        assert_eq!(s.last_trigger(), Some(Trigger::CapturePoint));
        let swing = swinging(&s).expect("a step");
        assert!(swing.leg == 0 || swing.leg == 1, "a left foot: {}", swing.leg);
        let mut inside = supervisor();
        // ξ = 0.21 m ahead: inside by 0.04 m, more than the 0.02 m margin.
        inside.tick(&input(0.03, [0.03, 0.0], [0.93, 0.0], LOADED));
        assert_eq!(inside.mode(), StepMode::Standing);
    }

    #[test]
    fn no_step_is_taken_that_cannot_move_the_polygon_towards_the_capture_point() {
        let mut s = supervisor();
        // ξ = 0.263 m, past the front edge LF-RF: a hind foot moved forward leaves that edge
        // where it is, and neither front foot can leave the ground with the base ahead of
        // the other diagonal.
        s.tick(&input(0.0, [0.03, 0.0], [1.2, 0.0], LOADED));
        assert_eq!(s.mode(), StepMode::Standing);
        assert_eq!(s.leg_towards_capture(&input(0.0, [0.03, 0.0], [1.2, 0.0], LOADED)), None);
    }

    fn pair_supervisor() -> StepSupervisor {
        let settings = StepSettings { pair_steps: true, ..StepSettings::default() };
        StepSupervisor::new(settings, geometry(), [0.0, 0.0, 0.37, 0.0, 0.0, 0.0]).unwrap()
    }

    #[test]
    fn with_pair_steps_a_capture_point_past_an_edge_no_single_step_can_move_steps_a_diagonal() {
        // ξ = 0.263 m, past the front edge LF-RF (no_step_is_taken_that_cannot_move…): a
        // diagonal pair moves a front foot forward with the hind foot that frees it.
        let mut s = pair_supervisor();
        let pushed = input(0.0, [0.03, 0.0], [1.2, 0.0], LOADED);
        let command = s.tick(&pushed);
        let swing = swinging(&s).expect("a pair step");
        let partner = swing.partner.expect("its partner");
        assert_eq!(s.last_trigger(), Some(Trigger::CapturePoint));
        assert_eq!(partner.leg, diagonal_partner(swing.leg));
        assert_eq!(command.stance.count(), 2);
        assert!(!command.stance.in_stance(swing.leg) && !command.stance.in_stance(partner.leg));
        let footholds = s.planned_footholds();
        let front = [0, 3].into_iter().find_map(|l| footholds[l]).expect("a front foot swings");
        assert!(front[0] > FEET[0][0] + 0.01, "the front foot steps forward: {front:?}");
        let (a, b) = (swing.foothold, partner.foothold);
        assert!((a[0] - b[0]).hypot(a[1] - b[1]) >= 0.12 - 1e-9, "kept off each other: {a:?} {b:?}");
        // Both leave the ground and land one by one: three feet down while the other swings.
        let mut airborne = input(0.01, [0.04, 0.0], [1.2, 0.0], [230.0; 4]);
        airborne.in_contact = command.stance.feet();
        s.tick(&airborne);
        let mut one_down = input(0.2, [0.2, 0.0], [0.8, 0.0], [150.0; 4]);
        one_down.in_contact = command.stance.feet();
        one_down.in_contact[swing.leg] = true;
        let three = s.tick(&one_down);
        assert_eq!((three.stance.count(), s.steps()), (3, 1));
        assert!(!three.stance.in_stance(partner.leg) && swinging(&s).is_some(), "the partner still swings");
        let mut both_down = input(0.21, [0.2, 0.0], [0.8, 0.0], [150.0; 4]);
        both_down.in_contact = [true; 4];
        assert!(s.tick(&both_down).stance.is_all());
        assert_eq!((s.mode(), s.steps()), (StepMode::Standing, 2));
    }

    #[test]
    fn on_a_line_support_the_capture_point_runs_away_from_the_line() {
        // The base on the diagonal LH-RF through the origin, moving across it at 0.3 m/s.
        let line = [[-0.25, 0.18], [0.25, -0.18]];
        let norm = 0.25f64.hypot(0.18);
        let across = [0.18 / norm, 0.25 / norm];
        let pushed = input(0.0, [0.0, 0.0], [0.3 * across[0], 0.3 * across[1]], LOADED);
        let omega = pendulum_rate(0.37);
        let (xi, base) = line_capture_at_touch_down(&pushed, line, omega, 0.25);
        let distance = |p: Point| p[0] * across[0] + p[1] * across[1];
        let xi0 = 0.3 / omega;
        assert!((distance(xi) - xi0 * (omega * 0.25).exp()).abs() < 1e-9, "ξ across: {}", distance(xi));
        // The pendulum's own solution: x(T) = x0 cosh ωT + v0/ω sinh ωT.
        assert!(
            (distance(base) - xi0 * (omega * 0.25).sinh()).abs() < 1e-9,
            "base across: {}",
            distance(base)
        );
        // Along the line nothing moves.
        let along = |p: Point| p[0] * across[1] - p[1] * across[0];
        assert!(along(xi).abs() < 1e-9 && along(base).abs() < 1e-9);
    }

    #[test]
    fn with_pair_steps_two_feet_unloading_together_still_lift_neither() {
        let mut s = pair_supervisor();
        s.tick(&input(0.0, [0.0, 0.03], [0.0, 0.3], [230.0, 230.0, 2.0, 15.0]));
        assert_eq!(s.mode(), StepMode::Standing, "an unload trigger never starts a pair step");
    }

    #[test]
    fn two_feet_unloading_together_lift_neither() {
        // Pushed left along y: RH and RF unload together; lifting RH would leave RF at zero.
        let mut s = supervisor();
        s.tick(&input(0.0, [0.0, 0.03], [0.0, 0.3], [230.0, 230.0, 2.0, 15.0]));
        assert_eq!(s.mode(), StepMode::Standing);
        let mut alone = supervisor();
        alone.tick(&input(0.0, [0.0, 0.03], [0.0, 0.3], [230.0, 150.0, 2.0, 100.0]));
        assert_eq!(swinging(&alone).map(|swing| swing.leg), Some(2), "RH alone when RF carries load");
    }

    #[test]
    fn an_unloaded_foot_is_lifted_only_if_its_triangle_holds_the_base() {
        // LF being unloaded while the base leans towards it: the triangle LH-RH-RF does not hold it.
        let mut leaning = supervisor();
        leaning.tick(&input(1.0, [0.05, 0.05], [0.0, 0.0], [2.0, 150.0, 150.0, 150.0]));
        assert_eq!(leaning.mode(), StepMode::Standing);
        assert!(!leaning.can_lift(0, &input(1.0, [0.05, 0.05], [0.0, 0.0], LOADED)));
        let mut centred = supervisor();
        centred.tick(&input(1.0, [0.0, -0.05], [0.0, 0.0], [2.0, 150.0, 150.0, 150.0]));
        assert_eq!(swinging(&centred).map(|s| s.leg), Some(0));
    }

    #[test]
    fn footholds_stay_in_the_legs_reach_and_off_the_other_feet() {
        let s = supervisor();
        let base = [0.0, 0.0];
        let far = s.clip_foothold(3, [3.0, -0.18], base, &input(1.0, base, [0.0, 0.0], LOADED));
        let hip = [0.25, -0.108];
        let disc = (0.43f64.powi(2) - 0.37f64.powi(2)).sqrt();
        let distance = (far[0] - hip[0]).hypot(far[1] - hip[1]);
        assert!((distance - disc).abs() < 1e-9, "on the edge of the reach disc: {distance} vs {disc}");
        let onto_lf = s.clip_foothold(3, [0.25, 0.12], base, &input(1.0, base, [0.0, 0.0], LOADED));
        let gap = (onto_lf[0] - FEET[0][0]).hypot(onto_lf[1] - FEET[0][1]);
        assert!(gap >= 0.12 - 1e-9, "kept out of LF: {gap}");
    }

    #[test]
    fn a_second_step_follows_when_the_first_did_not_capture_the_push() {
        let mut s = supervisor();
        // Pushed left: RH unloads first and steps.
        s.tick(&input(0.0, [0.0, 0.03], [0.0, 0.3], [150.0, 150.0, 0.0, 150.0]));
        let first = swinging(&s).expect("RH unloaded: a first step");
        assert_eq!(first.leg, 2);
        let mut lifted = input(0.05, [-0.02, -0.03], [0.2, 1.2], LOADED);
        lifted.in_contact[first.leg] = false;
        s.tick(&lifted);
        let mut landed = input(0.2, [-0.02, -0.03], [0.2, 1.2], LOADED);
        landed.feet[first.leg] = first.foothold;
        s.tick(&landed);
        assert_eq!((s.steps(), s.mode()), (1, StepMode::Standing), "touched down");
        // The base now behind both diagonals' left ends and ξ = (0.019, 0.203) beyond the
        // left edge: a second step, by a left foot.
        landed.t = 0.201;
        s.tick(&landed);
        let second = swinging(&s).expect("the capture point is outside: a second step");
        assert_eq!(second.trigger, Trigger::CapturePoint);
        assert!(second.leg == 0 || second.leg == 1, "a left foot: {}", second.leg);
    }

    #[test]
    fn the_force_jump_of_a_touch_down_is_not_read_as_a_foot_unloading() {
        let mut s = supervisor();
        s.tick(&input(0.0, [0.0, 0.03], [0.0, 0.3], [150.0, 150.0, 0.0, 150.0]));
        let first = swinging(&s).expect("RH unloaded: a step");
        let mut state = input(0.05, [0.0, 0.03], [0.0, 0.0], [200.0, 140.0, 0.0, 150.0]);
        state.in_contact[first.leg] = false;
        s.tick(&state);
        (state.t, state.in_contact[first.leg]) = (0.2, true);
        s.tick(&state);
        assert_eq!((s.steps(), s.mode()), (1, StepMode::Standing), "touched down");
        // The first four-foot prediction: RF drops by 90 N in one tick as RH takes its share.
        (state.t, state.normal_forces) = (0.201, [160.0, 130.0, 100.0, 60.0]);
        s.tick(&state);
        assert_eq!(s.mode(), StepMode::Standing, "a jump across the change of stance set is no trend");
        // Within one stance set a fall is a trend: RF at 40 N falling 20 N per ms is lifted now.
        (state.t, state.normal_forces) = (0.202, [160.0, 130.0, 100.0, 40.0]);
        s.tick(&state);
        assert_eq!(swinging(&s).map(|swing| swing.leg), Some(3));
    }

    #[test]
    fn a_settled_robot_puts_a_displaced_foot_back() {
        let mut s = supervisor();
        s.tick(&input(0.0, [0.0, 0.03], [0.0, 0.5], [150.0, 150.0, 0.0, 150.0]));
        let first = swinging(&s).expect("RH unloaded: a step");
        let mut t = 0.001;
        let mut state = input(t, [0.0, 0.03], [0.0, 0.0], LOADED);
        state.in_contact[first.leg] = false;
        s.tick(&state);
        state.in_contact[first.leg] = true;
        state.feet[first.leg] = [-0.25, -0.05, 0.0];
        t += 0.001;
        state.t = t;
        s.tick(&state);
        assert_eq!(s.steps(), 1, "touched down");
        while t < 3.0 && !matches!(s.mode(), StepMode::Swinging(_)) {
            t += 0.001;
            state.t = t;
            s.tick(&state);
        }
        let restore = swinging(&s).expect("a restoring step");
        assert_eq!((restore.leg, restore.trigger), (2, Trigger::Restore(2)));
    }
}
