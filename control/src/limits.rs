//! Position limits as rows on the accelerations: each leg's knee kept short of
//! straight (the leg's full extension) and each joint inside its URDF range.
//!
//! A limit is a distance `p(q) ≥ 0` to its boundary (a knee's bend beyond the
//! least bend, a joint's distance to its range shrunk by a margin). It is kept
//! by the critically damped barrier
//!
//! `p̈ ≥ −2ω ṗ − ω² p`,
//!
//! with `p̈` linear in `β̈` through `q̈ = S β̈ + c`. If the row holds at every
//! instant and `p ≥ 0`, `ṗ + ω p ≥ 0` at the start, then `ṗ + ω p` and `p`
//! stay non-negative (`h = ṗ + ω p` obeys `ḣ + ω h ≥ 0`): the joint can
//! approach its limit no faster than `ω` times its distance to it, and never
//! crosses it. `ω` is [`LimitRows::rate`].

use pushrec_codegen::reach::{wrap_angle, LegReach};
use pushrec_codegen::stance::{StanceRows, MAX_BETA};
use pushrec_codegen::Robot;

/// Rows of the knee limits, one per leg.
pub const KNEE_ROWS: usize = 4;
/// Rows of the joint ranges: the upper bound of each of the 12 joints, then the lower bounds.
pub const JOINT_RANGE_ROWS: usize = 24;
/// All position-limit rows.
pub const LIMIT_ROWS: usize = KNEE_ROWS + JOINT_RANGE_ROWS;

/// Default [`LimitRows::rate`] `ω`, 1/s.
pub const LIMIT_RATE: f64 = 20.0;
/// Default margin of the hip–foot distance below full extension, m.
pub const REACH_MARGIN: f64 = 0.01;
/// Default margin inside each joint's URDF range, rad.
pub const JOINT_LIMIT_MARGIN: f64 = 0.05;

/// One leg's knee limit: the bend `σ (θ − θ*)` (wrapped) stays at or above `least_bend`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KneeLimit {
    /// Knee angle of full extension `θ*`, rad.
    pub straight: f64,
    /// `σ = ±1`: the way the nominal stance bends the knee.
    pub sign: f64,
    /// Least bend `σ (θ − θ*)`, rad: where the hip–foot distance is its maximum less the margin.
    pub least_bend: f64,
}

/// The position-limit rows of the QP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitRows {
    /// Whether the rows take part; off, the QP is the paper's as published.
    pub enabled: bool,
    /// Barrier rate `ω`, 1/s.
    pub rate: f64,
    /// Each leg's knee limit, leg order.
    pub knees: [KneeLimit; 4],
    /// Each joint's allowed range `[lower, upper]`, rad (the URDF's range shrunk
    /// by the margin); `None` where the URDF gives none.
    pub joints: [Option<[f64; 2]>; 12],
}

impl LimitRows {
    /// The rows for `robot`: each knee kept `reach_margin` (m) short of full
    /// extension on the side its stance bends it, each joint `joint_margin`
    /// (rad) inside its URDF range, barrier rate `rate` (1/s).
    pub fn for_robot(robot: &Robot, reach_margin: f64, joint_margin: f64, rate: f64) -> LimitRows {
        let knees = std::array::from_fn(|leg| {
            let reach = LegReach::of(&robot.model, leg);
            let sign = reach.bend_sign(robot.stance[3 * leg + 2]);
            KneeLimit {
                straight: reach.straight_knee(),
                sign,
                least_bend: reach.bend_for_margin(reach_margin),
            }
        });
        let joints = robot.joint_ranges.map(|range| {
            range.map(|[lo, hi]| {
                let shrink = joint_margin.min(0.5 * (hi - lo)).max(0.0);
                [lo + shrink, hi - shrink]
            })
        });
        LimitRows { enabled: true, rate, knees, joints }
    }

    /// No rows (every bound `−∞`): the paper's QP.
    pub fn off() -> LimitRows {
        let knee = KneeLimit { straight: 0.0, sign: 1.0, least_bend: 0.0 };
        LimitRows { enabled: false, rate: LIMIT_RATE, knees: [knee; 4], joints: [None; 12] }
    }

    /// The rows `gain · β̈ ≥ bound` of this tick for the stance set of
    /// `stance` (its `S_P`, `c_P`), knees first (leg order), then the joints'
    /// upper and lower bounds. With the rows off every bound is `−∞` and the
    /// gains are left as they were.
    pub fn write(&self, stance: &StanceRows, q: &[f64; 18], qd: &[f64; 18], rows: &mut LimitRowData) {
        if !self.enabled {
            rows.bound = [f64::NEG_INFINITY; LIMIT_ROWS];
            return;
        }
        let barrier = |distance: f64, rate: f64| -2.0 * self.rate * rate - self.rate * self.rate * distance;
        let mut put = |r: usize, i: usize, sign: f64, bound: f64| {
            rows.gain[r] = stance.stance_map[i].map(|s| sign * s);
            rows.bound[r] = bound - sign * stance.stance_offset[i];
        };
        for (leg, knee) in self.knees.iter().enumerate() {
            let i = 6 + 3 * leg + 2;
            let bend = knee.sign * wrap_angle(q[i] - knee.straight);
            put(leg, i, knee.sign, barrier(bend - knee.least_bend, knee.sign * qd[i]));
        }
        for (j, range) in self.joints.iter().enumerate() {
            let i = 6 + j;
            let (upper_bound, lower_bound) = match *range {
                Some([lower, upper]) => (barrier(upper - q[i], -qd[i]), barrier(q[i] - lower, qd[i])),
                None => (f64::NEG_INFINITY, f64::NEG_INFINITY),
            };
            put(KNEE_ROWS + j, i, -1.0, upper_bound);
            put(KNEE_ROWS + 12 + j, i, 1.0, lower_bound);
        }
    }
}

/// The position-limit rows of one tick, `gain · β̈ ≥ bound`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitRowData {
    /// Row gains over `β̈` (the first `dim β` entries of each).
    pub gain: [[f64; MAX_BETA]; LIMIT_ROWS],
    /// Bounds (`−∞`: the row is off), rad/s².
    pub bound: [f64; LIMIT_ROWS],
}

impl LimitRowData {
    /// All rows off.
    pub fn off() -> LimitRowData {
        LimitRowData { gain: [[0.0; MAX_BETA]; LIMIT_ROWS], bound: [f64::NEG_INFINITY; LIMIT_ROWS] }
    }
}
