//! The crawl gait: a statically stable walk, one leg in the air at a time,
//! driven by a velocity command `(v_x, v_y, ω_z)` in the base's heading frame.
//!
//! - **Order** LH, LF, RH, RF: a hind leg, then the front leg of its side.
//!   Of the six one-leg-at-a-time orders this is the crawl whose support
//!   triangles keep the largest longitudinal stability margin (McGhee and
//!   Frank, 1968); the base sways to one side for the two legs of the other
//!   side, then back: two sideways shifts per cycle.
//! - **Reference base.** The command integrated from the start: x–y and yaw,
//!   world. It is kept within `max_lead` of the measured base, so a robot held
//!   back (by a push, a slope) is not asked to catch up a runaway reference.
//! - **A beat per leg: shift, then swing.** The shift moves the base target
//!   (a quintic over `shift_duration`, so smooth in acceleration) to the point
//!   of the other three feet's triangle, shrunk by `stability_margin`, nearest
//!   to where the reference base will be at the beat's end. The leg lifts
//!   once the shift has ended, or earlier once the controller has unloaded
//!   it (its predicted normal force below `unload_fraction` of its static
//!   share: a foot left on the ground without load would count as lifting
//!   off unplanned), and the measured base lies inside the triangle by half
//!   the margin; the controller then balances on that triangle with its
//!   tumbling, friction and torque rows.
//! - **Footholds** (the footstep planner). The foot's nominal place around the
//!   reference base predicted for the middle of its coming stance (three
//!   beats long), turned by the reference yaw then; clipped to the disc its
//!   leg reaches from its hip at the shifted base, and kept `keep_out` from
//!   the other feet. The swing is a [`SwingPath`] over `swing_duration`;
//!   touch-down is the contact sensor's.
//! - **Standing.** With a zero command the gait steps on until every foot is
//!   within `stand_tolerance` of its nominal place around the reference base,
//!   then stands with the base at the feet's rest point.
//! - **The speed limit** ([`Crawler::speed_limit`]). A foot is down for three
//!   beats; meanwhile the body moves over it by `|v + ω × p| · 3 T_beat`
//!   (`p` the foot's nominal offset), centred on its nominal place. Half of
//!   that must fit in the reach disc around the hip, less the nominal foot's
//!   offset from the hip. A command beyond it is refused with the limit, or
//!   scaled down to it if `clip_command` is set.

use crate::foothold::{turn, without, xy_corners, Placement};
use crate::plane::{self, Point};
use crate::step::StepGeometry;
use crate::swing::{Quintic, SwingPath};
use crate::{FootCommand, GaitError};
use pushrec_control::{StanceSet, SwingTarget};

/// The legs in the order they step: LH, LF, RH, RF.
pub const ORDER: [usize; 4] = [1, 0, 2, 3];

/// How many beats a foot stays down in a cycle of four.
const STANCE_BEATS: f64 = 3.0;

/// `[walking]`: the crawl gait's settings. Lengths in m, times in s.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct WalkSettings {
    /// How long the base's shift over the next triangle takes, s.
    pub shift_duration: f64,
    /// How long a swing takes, s.
    pub swing_duration: f64,
    /// How high a swing foot rises above the higher of its lift-off and touch-down points, m.
    pub apex_height: f64,
    /// How far below its foothold a swing foot aims, so it meets the ground moving down, m.
    pub touch_down_depth: f64,
    /// How high above its foothold (less `touch_down_depth`) the swing's
    /// lowering ends, m; from there the foot goes on down at `approach_speed`
    /// until it touches down, so it lands at about that speed. 0: no
    /// approach, the lowering ends at the depth (fine on rigid ground, whose
    /// impact is plastic; a compliant ground bounces a fast foot back).
    pub approach_height: f64,
    /// How fast the foot approaches the ground after the lowering, m/s.
    pub approach_speed: f64,
    /// The share of the swing over which the foot travels across (0–1): it
    /// touches down about 0.84 of the way through (aiming `touch_down_depth`
    /// below its foothold), so with 1 it would still move across the ground.
    pub swing_travel: f64,
    /// How far inside the support triangle the base's target lies during a swing, m.
    pub stability_margin: f64,
    /// How far short of the leg's longest reach (hip to foot centre) a foothold stays, m.
    pub reach_margin: f64,
    /// The least distance of a foothold from the other feet, m.
    pub keep_out: f64,
    /// How far the reference base may run ahead of the measured base, m.
    pub max_lead: f64,
    /// The shift ends early once the controller unloads the foot to below this fraction of its static share `m g / 4`.
    pub unload_fraction: f64,
    /// With a zero command, the gait stands once every foot is this close to its nominal place, m.
    pub stand_tolerance: f64,
    /// Scale a command beyond the gait's speed limit down to it instead of refusing it.
    pub clip_command: bool,
}

impl Default for WalkSettings {
    fn default() -> WalkSettings {
        WalkSettings {
            shift_duration: 0.25,
            swing_duration: 0.25,
            apex_height: 0.05,
            touch_down_depth: 0.01,
            approach_height: 0.0,
            approach_speed: 0.05,
            swing_travel: 0.75,
            stability_margin: 0.03,
            reach_margin: 0.03,
            keep_out: 0.1,
            max_lead: 0.1,
            unload_fraction: 0.1,
            stand_tolerance: 0.02,
            clip_command: false,
        }
    }
}

impl WalkSettings {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), GaitError> {
        let swing = crate::swing::shape_ranges(self.apex_height, self.touch_down_depth, self.swing_travel);
        crate::check_ranges("walking", &swing)?;
        crate::check_ranges(
            "walking",
            &[
                ("shift_duration", self.shift_duration, 0.05, 5.0),
                ("swing_duration", self.swing_duration, 0.1, 2.0),
                ("approach_height", self.approach_height, 0.0, 0.1),
                ("approach_speed", self.approach_speed, 0.001, 2.0),
                ("stability_margin", self.stability_margin, 0.0, 0.3),
                ("reach_margin", self.reach_margin, 0.0, 0.5),
                ("keep_out", self.keep_out, 0.0, 1.0),
                ("max_lead", self.max_lead, 0.0, 1.0),
                ("unload_fraction", self.unload_fraction, 0.0, 1.0),
                ("stand_tolerance", self.stand_tolerance, 0.001, 0.5),
            ],
        )
    }

    /// One beat (a shift and a swing), s.
    pub fn beat(&self) -> f64 {
        self.shift_duration + self.swing_duration
    }
}

/// Where the gait is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CrawlPhase {
    /// Four feet down, the base at rest.
    Standing,
    /// The base shifting over the triangle without `leg`; the leg lifts at `lift_at` (s) at the earliest.
    Shifting {
        /// The leg about to swing.
        leg: usize,
        /// Its planned foothold, world, m.
        foothold: [f64; 3],
        /// When the shift ends, s.
        lift_at: f64,
    },
    /// `leg` in the air.
    Swinging {
        /// The swinging leg.
        leg: usize,
        /// Its foothold, world, m.
        foothold: [f64; 3],
        /// Its path.
        path: SwingPath,
        /// Whether its contact sensor has opened since lift-off.
        left_ground: bool,
    },
}

/// What the crawl gait reads each tick: the measured base and feet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WalkInput {
    /// Time, s.
    pub t: f64,
    /// Base pose (x, y, z, roll, pitch, yaw), m and rad.
    pub base: [f64; 6],
    /// Each foot's contact point, world, m.
    pub feet: [[f64; 3]; 4],
    /// Each foot's contact sensor (true: on the ground).
    pub in_contact: [bool; 4],
    /// The normal force the controller's last tick predicted for each foot, N (0 for a swing foot).
    pub normal_forces: [f64; 4],
}

/// The crawl gait (see the module docs). Allocation-free per tick.
#[derive(Clone, Debug, PartialEq)]
pub struct Crawler {
    settings: WalkSettings,
    placement: Placement,
    /// The standing base target: z, roll, pitch (and the start's x, y, yaw).
    start: [f64; 6],
    /// The command `(v_x, v_y, ω_z)`, heading frame, m/s and rad/s.
    command: [f64; 3],
    /// The reference base (x, y, yaw) at `reference_t`.
    reference: [f64; 3],
    reference_t: f64,
    base_xy: [Quintic; 2],
    phase: CrawlPhase,
    /// Index into [`ORDER`] of the next leg to step.
    next: usize,
    steps: u32,
}

impl Crawler {
    /// A crawl gait for a robot standing with its base target at `target` on `geometry`'s ground.
    pub fn new(
        settings: WalkSettings,
        geometry: StepGeometry,
        target: [f64; 6],
    ) -> Result<Crawler, GaitError> {
        settings.validate()?;
        let hold = |k: usize| Quintic { start: 0.0, duration: 1.0, from: target[k], to: target[k] };
        Ok(Crawler {
            settings,
            placement: Placement {
                geometry,
                reach_margin: settings.reach_margin,
                keep_out: settings.keep_out,
            },
            start: target,
            command: [0.0; 3],
            reference: [target[0], target[1], target[5]],
            reference_t: 0.0,
            base_xy: [hold(0), hold(1)],
            phase: CrawlPhase::Standing,
            next: 0,
            steps: 0,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &WalkSettings {
        &self.settings
    }

    /// Where the gait is.
    pub fn phase(&self) -> CrawlPhase {
        self.phase
    }

    /// Steps completed (touched down) so far.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// The command walked, `(v_x, v_y, ω_z)`, heading frame, m/s and rad/s.
    pub fn command(&self) -> [f64; 3] {
        self.command
    }

    /// The reference base (x, y, yaw), world, m and rad.
    pub fn reference(&self) -> [f64; 3] {
        self.reference
    }

    /// The planned foothold of the leg about to swing or swinging, world, m,
    /// leg order (`None` for the others; as [`crate::StepSupervisor::planned_footholds`]).
    pub fn planned_footholds(&self) -> [Option<[f64; 3]>; 4] {
        let mut footholds = [None; 4];
        if let CrawlPhase::Shifting { leg, foothold, .. } | CrawlPhase::Swinging { leg, foothold, .. } =
            self.phase
        {
            footholds[leg] = Some(foothold);
        }
        footholds
    }

    /// The largest multiple (≤ 1) of `command` the gait can walk: for each
    /// leg, half the distance the body moves over the foot during its stance
    /// must fit in the reach disc around the hip (see the module docs).
    pub fn speed_limit(&self, command: [f64; 3]) -> f64 {
        let stance = STANCE_BEATS * self.settings.beat();
        let mut scale = 1.0_f64;
        for (leg, g) in self.placement.geometry.legs.iter().enumerate() {
            let p = g.nominal_foot;
            let travel = (command[0] - command[2] * p[1]).hypot(command[1] + command[2] * p[0]) * stance;
            let hip = self.placement.hip(leg, [0.0, 0.0], 0.0);
            let offset = (p[0] - hip[0]).hypot(p[1] - hip[1]);
            let room = (self.placement.reach_radius(leg) - offset).max(0.0);
            if 0.5 * travel > room {
                scale = scale.min(2.0 * room / travel);
            }
        }
        scale
    }

    /// Sets the command `(v_x, v_y, ω_z)` (heading frame, m/s and rad/s); a
    /// command beyond [`Crawler::speed_limit`] is refused with the limit, or
    /// scaled to it with `clip_command`.
    pub fn set_command(&mut self, command: [f64; 3]) -> Result<(), GaitError> {
        if !command.iter().all(|v| v.is_finite()) {
            return Err(GaitError(format!("walking command {command:?} is not finite")));
        }
        let scale = self.speed_limit(command);
        if scale < 1.0 && !self.settings.clip_command {
            let limit = command.map(|v| v * scale);
            return Err(GaitError(format!(
                "walking command (v_x, v_y, ω_z) = ({:.3} m/s, {:.3} m/s, {:.3} rad/s) is beyond the gait: \
                 at most ({:.3}, {:.3}, {:.3}) in this direction ({:.0} % of it) with a {:.2} s beat \
                 (the feet's stance would outrun the legs' reach; set walking.clip_command to scale it)",
                command[0],
                command[1],
                command[2],
                limit[0],
                limit[1],
                limit[2],
                100.0 * scale,
                self.settings.beat()
            )));
        }
        self.command = command.map(|v| v * scale);
        Ok(())
    }

    /// The command of this tick.
    pub fn tick(&mut self, input: &WalkInput) -> FootCommand {
        let t = input.t;
        self.advance_reference(t, [input.base[0], input.base[1]]);
        self.phase = match self.phase {
            CrawlPhase::Standing => self.standing(input),
            CrawlPhase::Shifting { leg, foothold, lift_at } => self.shifting(leg, foothold, lift_at, input),
            CrawlPhase::Swinging { leg, foothold, path, left_ground } => {
                self.swinging(leg, (foothold, path), left_ground, input)
            }
        };
        self.command_at(t)
    }

    /// The reference base `tau` s after `reference_t` with the command held, (x, y, yaw).
    fn reference_after(&self, tau: f64) -> [f64; 3] {
        let [x, y, yaw] = self.reference;
        let [vx, vy, w] = self.command;
        let yaw1 = yaw + w * tau;
        let (s0, c0, s1, c1) = (yaw.sin(), yaw.cos(), yaw1.sin(), yaw1.cos());
        let (ds, dc) = match w.abs() > 1e-9 {
            true => ((s1 - s0) / w, (c1 - c0) / w),
            false => (c0 * tau, -s0 * tau),
        };
        [x + vx * ds + vy * dc, y - vx * dc + vy * ds, yaw1]
    }

    fn advance_reference(&mut self, t: f64, base: Point) {
        let [x, y, yaw] = self.reference_after((t - self.reference_t).max(0.0));
        let [x, y] = plane::into_disc([x, y], base, self.settings.max_lead);
        (self.reference, self.reference_t) = ([x, y, yaw], t);
    }

    fn standing(&mut self, input: &WalkInput) -> CrawlPhase {
        match self.needs_steps(input) {
            true => self.start_beat(input),
            false => CrawlPhase::Standing,
        }
    }

    /// Whether the gait must step: a command, or a foot off its nominal place.
    fn needs_steps(&self, input: &WalkInput) -> bool {
        let moving = self.command.iter().any(|v| v.abs() > 1e-9);
        let [x, y, yaw] = self.reference;
        let off = |leg: usize| {
            let nominal = self.placement.nominal(leg, [x, y], yaw);
            (input.feet[leg][0] - nominal[0]).hypot(input.feet[leg][1] - nominal[1])
        };
        moving || (0..4).any(|leg| off(leg) > self.settings.stand_tolerance)
    }

    /// Plans the next leg's beat: its foothold and the base's shift over the other three.
    fn start_beat(&mut self, input: &WalkInput) -> CrawlPhase {
        let (t, s) = (input.t, self.settings);
        let leg = ORDER[self.next];
        let (corners, count) = xy_corners(&input.feet, without(leg));
        let triangle = &corners[..count];
        let [ax, ay, _] = self.reference_after(s.beat());
        let shifted = self.shift_point([ax, ay], triangle, &input.feet);
        self.move_base(shifted, t, s.shift_duration);
        let [mx, my, myaw] = self.reference_after(s.beat() + 0.5 * STANCE_BEATS * s.beat());
        let aim = self.placement.nominal(leg, [mx, my], myaw);
        let touch_down_yaw = self.reference_after(s.beat())[2];
        let foothold = self.placement.clip(leg, aim, (shifted, touch_down_yaw), &input.feet);
        CrawlPhase::Shifting { leg, foothold, lift_at: t + s.shift_duration }
    }

    /// The base position nearest `aim` that lies in the triangle without
    /// `leg` shrunk by `stability_margin` and from which every foot (`leg`'s
    /// too, until it lifts) is in its leg's reach (alternating projections
    /// onto these convex sets).
    fn shift_point(&self, aim: Point, triangle: &[Point], feet: &[[f64; 3]; 4]) -> Point {
        let Some((inner, n)) = plane::shrunk(triangle, self.settings.stability_margin) else {
            return centroid(triangle);
        };
        let yaw = self.reference[2];
        let mut p = aim;
        for _ in 0..8 {
            p = plane::nearest_inside(p, &inner[..n]);
            for (other, foot) in feet.iter().enumerate() {
                let hip = turn(&self.placement.geometry.legs[other].hip, yaw);
                p = plane::into_disc(
                    p,
                    [foot[0] - hip[0], foot[1] - hip[1]],
                    self.placement.reach_radius(other),
                );
            }
        }
        plane::nearest_inside(p, &inner[..n])
    }

    fn shifting(&mut self, leg: usize, foothold: [f64; 3], lift_at: f64, input: &WalkInput) -> CrawlPhase {
        let (corners, count) = xy_corners(&input.feet, without(leg));
        let inside = plane::margin([input.base[0], input.base[1]], &corners[..count]);
        let unloaded =
            input.normal_forces[leg] < self.settings.unload_fraction * self.placement.geometry.weight / 4.0;
        if !(input.t >= lift_at || unloaded) || inside < 0.5 * self.settings.stability_margin {
            return CrawlPhase::Shifting { leg, foothold, lift_at };
        }
        let s = &self.settings;
        let path = SwingPath::with_travel(
            input.t,
            s.swing_duration,
            (input.feet[leg], foothold),
            s.apex_height,
            s.touch_down_depth,
            s.swing_travel,
        )
        .with_approach(s.approach_height, s.approach_speed);
        CrawlPhase::Swinging { leg, foothold, path, left_ground: false }
    }

    fn swinging(
        &mut self,
        leg: usize,
        (foothold, path): ([f64; 3], SwingPath),
        left_ground: bool,
        input: &WalkInput,
    ) -> CrawlPhase {
        let left_ground = left_ground || !input.in_contact[leg];
        if !(left_ground && input.in_contact[leg]) {
            return CrawlPhase::Swinging { leg, foothold, path, left_ground };
        }
        self.steps += 1;
        self.next = (self.next + 1) % 4;
        if self.needs_steps(input) {
            return self.start_beat(input);
        }
        let rest = self.placement.rest_point(&input.feet, self.reference[2]);
        self.move_base(rest, input.t, self.settings.shift_duration);
        CrawlPhase::Standing
    }

    /// Moves the base target's x–y from where it is at `t` to `to` over `duration`.
    fn move_base(&mut self, to: Point, t: f64, duration: f64) {
        for (k, profile) in self.base_xy.iter_mut().enumerate() {
            let from = profile.at(t)[0];
            *profile = Quintic { start: t, duration, from, to: to[k] };
        }
    }

    fn command_at(&self, t: f64) -> FootCommand {
        let mut feet = [true; 4];
        let mut swing_targets = [SwingTarget::default(); 4];
        if let CrawlPhase::Swinging { leg, path, .. } = &self.phase {
            feet[*leg] = false;
            swing_targets[*leg] = path.target(t);
        }
        let (mut base_desired, mut base_rate_desired) = (self.start, [0.0; 6]);
        for k in 0..2 {
            [base_desired[k], base_rate_desired[k], _] = self.base_xy[k].at(t);
        }
        // The base keeps its height above the ground's plane as it moves over it.
        let start = [self.start[0], self.start[1], self.start[2]];
        base_desired[2] = self.placement.ground_height([base_desired[0], base_desired[1]], &start);
        let n = self.placement.geometry.ground_normal;
        base_rate_desired[2] = -(n[0] * base_rate_desired[0] + n[1] * base_rate_desired[1]) / n[2].max(1e-6);
        base_desired[5] = self.reference[2];
        base_rate_desired[5] = self.command[2];
        let stance = StanceSet::new(feet).expect("three or four feet");
        FootCommand { stance, swing_targets, base_desired, base_rate_desired }
    }
}

/// The centroid of a polygon's corners.
fn centroid(corners: &[Point]) -> Point {
    let n = corners.len().max(1) as f64;
    let sum = corners.iter().fold([0.0; 2], |s, c| [s[0] + c[0], s[1] + c[1]]);
    [sum[0] / n, sum[1] / n]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::step::LegGeometry;

    const FEET: [[f64; 3]; 4] =
        [[0.25, 0.18, 0.0], [-0.25, 0.18, 0.0], [-0.25, -0.18, 0.0], [0.25, -0.18, 0.0]];
    const TARGET: [f64; 6] = [0.0, 0.0, 0.37, 0.0, 0.0, 0.0];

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

    fn crawler() -> Crawler {
        Crawler::new(WalkSettings::default(), geometry(), TARGET).unwrap()
    }

    /// A kinematic robot: the base on its target, a swing foot on its path,
    /// touching down when the path reaches the ground.
    struct Walk {
        crawler: Crawler,
        base: [f64; 6],
        feet: [[f64; 3]; 4],
        t: f64,
    }

    impl Walk {
        fn new(command: [f64; 3]) -> Walk {
            let mut crawler = crawler();
            crawler.set_command(command).unwrap();
            Walk { crawler, base: TARGET, feet: FEET, t: 0.0 }
        }

        /// One 1 ms tick; the command and the lifted leg, if any.
        fn tick(&mut self) -> (FootCommand, Option<usize>) {
            let in_contact = std::array::from_fn(|l| self.feet[l][2] <= 1e-9);
            let input = WalkInput {
                t: self.t,
                base: self.base,
                feet: self.feet,
                in_contact,
                normal_forces: [122.6; 4],
            };
            let command = self.crawler.tick(&input);
            self.base = command.base_desired;
            let swinging = (0..4).find(|&l| !command.stance.in_stance(l));
            if let Some(leg) = swinging {
                let p = command.swing_targets[leg].position;
                self.feet[leg] = [p[0], p[1], p[2].max(0.0)];
            }
            self.t += 0.001;
            (command, swinging)
        }
    }

    #[test]
    fn the_legs_step_in_crawl_order_with_the_base_inside_the_triangle() {
        let mut walk = Walk::new([0.1, 0.0, 0.0]);
        let mut order = Vec::new();
        for _ in 0..6000 {
            let (command, swinging) = walk.tick();
            let Some(leg) = swinging else { continue };
            if order.last() != Some(&leg) {
                order.push(leg);
            }
            let (corners, n) = xy_corners(&walk.feet, without(leg));
            let inside = plane::margin([command.base_desired[0], command.base_desired[1]], &corners[..n]);
            assert!(
                inside >= 0.5 * WalkSettings::default().stability_margin - 1e-9,
                "t {:.3}: {inside}",
                walk.t
            );
        }
        assert_eq!(order[..8], [1, 0, 2, 3, 1, 0, 2, 3], "LH, LF, RH, RF");
    }

    #[test]
    fn the_base_advances_at_the_commanded_speed_and_the_feet_stay_in_reach() {
        let mut walk = Walk::new([0.1, 0.0, 0.0]);
        let placement = walk.crawler.placement;
        for _ in 0..10_000 {
            let (command, _) = walk.tick();
            for leg in 0..4 {
                let hip = placement.hip(leg, [walk.base[0], walk.base[1]], walk.base[5]);
                let reach = (walk.feet[leg][0] - hip[0]).hypot(walk.feet[leg][1] - hip[1]);
                assert!(
                    reach <= placement.reach_radius(leg) + 0.005,
                    "t {:.3} leg {leg}: {reach} base {:?} feet {:?} phase {:?}",
                    walk.t,
                    walk.base,
                    walk.feet,
                    walk.crawler.phase()
                );
            }
            assert!(command.base_desired[1].abs() < 0.1);
        }
        let speed = walk.base[0] / walk.t;
        assert!((0.08..0.11).contains(&speed), "mean speed {speed} m/s over {} s", walk.t);
        assert!(walk.crawler.steps() >= 14, "{} steps", walk.crawler.steps());
    }

    #[test]
    fn a_turn_in_place_turns_the_base_and_the_feet_around_it() {
        let mut walk = Walk::new([0.0, 0.0, 0.3]);
        for _ in 0..6000 {
            walk.tick();
        }
        assert!((walk.base[5] - 0.3 * (walk.t - 0.001)).abs() < 1e-9, "yaw {}", walk.base[5]);
        // Mid-beat the base target lies in a support triangle, a few cm off the centre.
        assert!(walk.base[0].hypot(walk.base[1]) < 0.08, "the base stays near its start: {:?}", walk.base);
        walk.crawler.set_command([0.0; 3]).unwrap();
        for _ in 0..6000 {
            walk.tick();
        }
        assert_eq!(walk.crawler.phase(), CrawlPhase::Standing);
        for leg in 0..4 {
            let nominal = walk.crawler.placement.nominal(leg, [walk.base[0], walk.base[1]], walk.base[5]);
            let off = (walk.feet[leg][0] - nominal[0]).hypot(walk.feet[leg][1] - nominal[1]);
            assert!(off < 0.03, "leg {leg} {off} m from its nominal place after the turn");
        }
    }

    #[test]
    fn a_zero_command_stands_still() {
        let mut walk = Walk::new([0.0; 3]);
        for _ in 0..2000 {
            let (command, swinging) = walk.tick();
            assert!(swinging.is_none() && command.base_desired == TARGET);
        }
        assert_eq!(walk.crawler.steps(), 0);
    }

    #[test]
    fn a_command_beyond_the_reach_is_refused_with_its_limit_or_clipped() {
        let mut c = crawler();
        // Reach disc 0.199 m, the nominal foot 0.072 m off the hip, stance 1.5 s: 0.169 m/s.
        let scale = c.speed_limit([1.0, 0.0, 0.0]);
        assert!((scale - 2.0 * (0.0395f64.sqrt() - 0.072) / 1.5).abs() < 1e-9, "{scale}");
        assert!(c.set_command([0.16, 0.0, 0.0]).is_ok());
        let err = c.set_command([0.3, 0.0, 0.0]).unwrap_err().0;
        assert!(err.contains("at most (0.169, 0.000, 0.000)"), "{err}");
        assert_eq!(c.command(), [0.16, 0.0, 0.0], "a refused command leaves the last one");
        let mut clipping = WalkSettings { clip_command: true, ..WalkSettings::default() };
        clipping.clip_command = true;
        let mut c = Crawler::new(clipping, geometry(), TARGET).unwrap();
        c.set_command([0.3, 0.0, 0.0]).unwrap();
        assert!((c.command()[0] - 0.3 * c.speed_limit([0.3, 0.0, 0.0])).abs() < 1e-12);
        assert!(c.set_command([f64::NAN, 0.0, 0.0]).is_err());
    }
}
