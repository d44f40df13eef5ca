//! How far each leg reaches: the distance from the hip (the hip-pitch joint's
//! origin) to the foot as a function of the knee angle alone.
//!
//! Turning the hip-roll or hip-pitch joint moves the hip-pitch origin and the
//! foot together (the hip-pitch axis passes through its origin), so the
//! distance depends on the knee angle θ only, and for a revolute knee
//! `d(θ)² = g₀ + g_c cos θ + g_s sin θ` exactly. The leg is at full extension,
//! `d = d_max = √(g₀ + √(g_c² + g_s²))`, at the straight-knee angle
//! `θ* = atan2(g_s, g_c)`: there its 3×3 foot Jacobian is singular.

use crate::algo::{forward_kinematics, point_position, Kinematics};
use crate::linalg::Vec3;
use crate::model::{Model, LEGS, NV};

/// The hip–foot distance of one leg as a function of its knee angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegReach {
    /// `g₀` of `d(θ)² = g₀ + g_c cos θ + g_s sin θ`, m².
    pub g0: f64,
    /// `g_c`, m².
    pub gc: f64,
    /// `g_s`, m².
    pub gs: f64,
}

impl LegReach {
    /// The reach of leg `leg` (conventions' order) of `model`, from its forward
    /// kinematics at three knee angles (0, π/2, π; every other joint at 0).
    pub fn of(model: &Model, leg: usize) -> LegReach {
        let squared = |knee: f64| {
            let distance = hip_foot_distance(model, leg, &knee_only(leg, knee));
            distance * distance
        };
        let (at_0, at_half, at_pi) =
            (squared(0.0), squared(std::f64::consts::FRAC_PI_2), squared(std::f64::consts::PI));
        let g0 = 0.5 * (at_0 + at_pi);
        LegReach { g0, gc: 0.5 * (at_0 - at_pi), gs: at_half - g0 }
    }

    /// The four legs' reaches, leg order.
    pub fn of_legs(model: &Model) -> [LegReach; LEGS] {
        std::array::from_fn(|leg| LegReach::of(model, leg))
    }

    /// Hip–foot distance at knee angle `knee` (rad), m.
    pub fn distance(&self, knee: f64) -> f64 {
        (self.g0 + self.gc * knee.cos() + self.gs * knee.sin()).max(0.0).sqrt()
    }

    /// The knee angle of full extension `θ*`, rad.
    pub fn straight_knee(&self) -> f64 {
        self.gs.atan2(self.gc)
    }

    /// The longest hip–foot distance `d_max` (full extension), m.
    pub fn max_distance(&self) -> f64 {
        (self.g0 + self.gc.hypot(self.gs)).max(0.0).sqrt()
    }

    /// The shortest hip–foot distance with the knee inside `range` (`[lower,
    /// upper]`, rad; `None`: any angle), m: how close to its hip the leg can
    /// bring its foot, folded as far as the range allows.
    pub fn min_distance(&self, range: Option<[f64; 2]>) -> f64 {
        let folded = self.straight_knee() + std::f64::consts::PI;
        let Some([lower, upper]) = range else {
            return self.distance(folded);
        };
        let turns = ((lower - folded) / std::f64::consts::TAU).ceil();
        let inside = folded + turns * std::f64::consts::TAU;
        let ends = self.distance(lower).min(self.distance(upper));
        if inside <= upper {
            ends.min(self.distance(inside))
        } else {
            ends
        }
    }

    /// How far the knee at `knee` is bent from straight, rad, in `(−π, π]`:
    /// `θ − θ*` wrapped. Its sign says which way the knee is bent.
    pub fn bend(&self, knee: f64) -> f64 {
        wrap_angle(knee - self.straight_knee())
    }

    /// `±1`: the way a knee at `knee` (rad) is bent, `+1` for a straight one.
    /// A leg's stance knee gives the side its knee is kept on.
    pub fn bend_sign(&self, knee: f64) -> f64 {
        if self.bend(knee) < 0.0 {
            -1.0
        } else {
            1.0
        }
    }

    /// The least bend magnitude (rad) at which the hip–foot distance is
    /// `d_max − margin` (`margin` in m; 0 rad for a margin ≤ 0, π when the
    /// leg can never be that short).
    pub fn bend_for_margin(&self, margin: f64) -> f64 {
        let amplitude = self.gc.hypot(self.gs);
        let shorter = (self.max_distance() - margin.max(0.0)).max(0.0);
        if amplitude <= 0.0 {
            return 0.0;
        }
        ((shorter * shorter - self.g0) / amplitude).clamp(-1.0, 1.0).acos()
    }
}

/// `angle` wrapped into `(−π, π]`, rad.
pub fn wrap_angle(angle: f64) -> f64 {
    let a = angle.rem_euclid(std::f64::consts::TAU);
    if a > std::f64::consts::PI {
        a - std::f64::consts::TAU
    } else {
        a
    }
}

/// `q` with every coordinate 0 but leg `leg`'s knee at `knee`.
fn knee_only(leg: usize, knee: f64) -> [f64; NV] {
    let mut q = [0.0; NV];
    q[knee_index(leg)] = knee;
    q
}

/// Index in `q` of leg `leg`'s knee (its third joint, conventions' order).
pub fn knee_index(leg: usize) -> usize {
    6 + 3 * leg + 2
}

/// World distance from leg `leg`'s hip-pitch origin to its foot point (the
/// ball's centre for a ball foot) at configuration `q`, m.
pub fn hip_foot_distance(model: &Model, leg: usize, q: &[f64; NV]) -> f64 {
    let kin: Kinematics<f64> = forward_kinematics(model, q);
    let foot = &model.feet[leg];
    let p_foot = point_position(&kin, foot.body, foot.point);
    let d = p_foot.sub(&hip_pitch_origin(model, &kin, leg));
    d.dot(&d).sqrt()
}

/// World position of leg `leg`'s hip-pitch joint origin at configuration `q`, m.
pub fn hip_position(model: &Model, leg: usize, q: &[f64; NV]) -> [f64; 3] {
    hip_pitch_origin(model, &forward_kinematics(model, q), leg).0
}

fn hip_pitch_origin(model: &Model, kin: &Kinematics<f64>, leg: usize) -> Vec3<f64> {
    let hip_pitch = 6 + 3 * leg + 1;
    model
        .bodies
        .iter()
        .position(|b| b.v_index == hip_pitch)
        .map_or(Vec3::zero(), |b| kin.world[b].translation)
}
