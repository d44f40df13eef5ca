//! The external push as a generalized force in the conventions' coordinates.

use super::SimError;
use crate::settings::Push;
use nalgebra::{Matrix3, Vector3};

/// Base rotation `R = Rz(yaw)·Ry(pitch)·Rx(roll)` of `q` (world from base).
pub fn base_rotation(q: &[f64; 18]) -> Matrix3<f64> {
    let (sr, cr) = q[3].sin_cos();
    let (sp, cp) = q[4].sin_cos();
    let (sy, cy) = q[5].sin_cos();
    let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    rz * ry * rx
}

/// Euler-rate matrix `E(q)`: world angular velocity `ω = E·[roll_d, pitch_d, yaw_d]`,
/// columns `Rz Ry e_x`, `Rz e_y`, `e_z` (world frame, dimensionless).
pub fn euler_rate_matrix(q: &[f64; 18]) -> Matrix3<f64> {
    let (sp, cp) = q[4].sin_cos();
    let (sy, cy) = q[5].sin_cos();
    Matrix3::from_columns(&[
        Vector3::new(cy * cp, sy * cp, -sp),
        Vector3::new(-sy, cy, 0.0),
        Vector3::new(0.0, 0.0, 1.0),
    ])
}

/// World position of a point fixed in the base at `point` (base frame), m.
pub fn base_point(q: &[f64; 18], point: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(q[0], q[1], q[2]) + base_rotation(q) * Vector3::from(*point)
}

/// Generalized force (18) of a world force `force` (N) acting at `point` (base
/// frame, m): `Q = J_pointᵀ f`, i.e. `Q_lin = f` (N), `Q_ang = Eᵀ((R r) × f)`
/// (N·m per rad of each Euler angle), zero on the joints.
pub fn point_force(q: &[f64; 18], point: &[f64; 3], force: &Vector3<f64>) -> [f64; 18] {
    let arm = base_rotation(q) * Vector3::from(*point);
    let moment = euler_rate_matrix(q).transpose() * arm.cross(force);
    let mut out = [0.0; 18];
    out[..3].copy_from_slice(force.as_slice());
    out[3..6].copy_from_slice(moment.as_slice());
    out
}

/// A push ready to apply: unit direction and the active time window.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ActivePush {
    pub push: Push,
    pub unit: Vector3<f64>,
}

impl ActivePush {
    /// Checks a push and normalises its direction.
    pub fn new(push: Push) -> Result<ActivePush, SimError> {
        let numbers =
            [push.force, push.start, push.duration].into_iter().chain(push.direction).chain(push.point);
        if numbers.into_iter().any(|x| !x.is_finite()) {
            return Err(SimError::Invalid("push: every number must be finite".into()));
        }
        if push.force < 0.0 || push.duration < 0.0 {
            return Err(SimError::Invalid("push: force and duration must be >= 0".into()));
        }
        let d = Vector3::from(push.direction);
        let n = d.norm();
        if n < 1e-12 {
            return Err(SimError::Invalid("push: direction must not be the zero vector".into()));
        }
        Ok(ActivePush { unit: d / n, push })
    }

    /// The world force acting at time `t` (s): `force·direction` on
    /// `[start, start + duration)`, zero otherwise, N.
    pub fn force_at(&self, t: f64) -> Vector3<f64> {
        let p = &self.push;
        if t >= p.start && t < p.start + p.duration {
            self.unit * p.force
        } else {
            Vector3::zeros()
        }
    }
}
