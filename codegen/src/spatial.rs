//! Constant rigid transforms and inertias used while reading a robot (plain `f64`).

use std::f64::consts::FRAC_PI_2;

/// A rigid transform `x_parent = rotation · x_child + translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Rotation of the child frame in the parent frame, row-major.
    pub rotation: [[f64; 3]; 3],
    /// Origin of the child frame in the parent frame, m.
    pub translation: [f64; 3],
}

impl Transform {
    /// The identity transform.
    pub const IDENTITY: Transform =
        Transform { rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], translation: [0.0; 3] };

    /// From URDF `xyz` and `rpy` (R = Rz(yaw)·Ry(pitch)·Rx(roll)).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Transform { rotation: rotation_rpy(rpy), translation: xyz }
    }

    /// `self ∘ other`: first `other`, then `self`.
    pub fn compose(&self, other: &Transform) -> Transform {
        Transform {
            rotation: mat_mul(&self.rotation, &other.rotation),
            translation: add(&self.apply_rotation(&other.translation), &self.translation),
        }
    }

    /// A point of the child frame in the parent frame.
    pub fn apply(&self, p: &[f64; 3]) -> [f64; 3] {
        add(&self.apply_rotation(p), &self.translation)
    }

    /// A direction of the child frame in the parent frame.
    pub fn apply_rotation(&self, v: &[f64; 3]) -> [f64; 3] {
        self.rotation.map(|row| row[0] * v[0] + row[1] * v[1] + row[2] * v[2])
    }
}

/// `Rz(yaw)·Ry(pitch)·Rx(roll)`, angles in rad (see [`quarter_turn_sin_cos`]).
pub fn rotation_rpy([roll, pitch, yaw]: [f64; 3]) -> [[f64; 3]; 3] {
    let (sr, cr) = quarter_turn_sin_cos(roll);
    let (sp, cp) = quarter_turn_sin_cos(pitch);
    let (sy, cy) = quarter_turn_sin_cos(yaw);
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// An angle within this of a multiple of π/2 is that multiple, rad, for a
/// robot read with `exact_quarter_turns` ([`snap_quarter_turn`]).
pub const QUARTER_TURN_TOLERANCE: f64 = 1e-9;

/// `angle` (rad) as the nearest multiple of π/2 if within
/// [`QUARTER_TURN_TOLERANCE`] of it, else unchanged.
///
/// URDF exporters print π/2 and π with 11 or 12 digits (`1.57079632679`,
/// `3.14159265359`), so a frame meant to be turned by a quarter has a cosine
/// of `5e-12` where `0` was meant. Read as written, every product with it
/// stays in the generated code, and a leg turned by `3.14159265359` no longer
/// has the structure of its mirror image turned by `0`, so the two cannot
/// share the leg lanes.
pub fn snap_quarter_turn(angle: f64) -> f64 {
    let turns = (angle / FRAC_PI_2).round();
    if (angle - turns * FRAC_PI_2).abs() <= QUARTER_TURN_TOLERANCE {
        turns * FRAC_PI_2
    } else {
        angle
    }
}

/// `(sin a, cos a)`; exactly `0` and `±1` for `a` a multiple of π/2 as
/// [`snap_quarter_turn`] gives it (libm's cosine of `FRAC_PI_2` is `6e-17`).
pub fn quarter_turn_sin_cos(a: f64) -> (f64, f64) {
    let turns = (a / FRAC_PI_2).round();
    if a != turns * FRAC_PI_2 {
        return a.sin_cos();
    }
    match (turns as i64).rem_euclid(4) {
        0 => (0.0, 1.0),
        1 => (1.0, 0.0),
        2 => (0.0, -1.0),
        _ => (-1.0, 0.0),
    }
}

fn add(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn mat_mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

fn transpose(a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|i| [a[0][i], a[1][i], a[2][i]])
}

/// Mass properties of a rigid body in its own frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the body frame, m.
    pub com: [f64; 3],
    /// Rotational inertia about the CoM, in body-frame axes, kg·m².
    pub inertia: [[f64; 3]; 3],
}

impl MassProperties {
    /// No mass.
    pub const ZERO: MassProperties = MassProperties { mass: 0.0, com: [0.0; 3], inertia: [[0.0; 3]; 3] };

    /// The same body seen from a parent frame: `placement` maps this frame into it.
    pub fn transformed(&self, placement: &Transform) -> MassProperties {
        let r = &placement.rotation;
        MassProperties {
            mass: self.mass,
            com: placement.apply(&self.com),
            inertia: mat_mul(&mat_mul(r, &self.inertia), &transpose(r)),
        }
    }

    /// Two bodies welded together (parallel-axis theorem), in the same frame.
    pub fn combined(&self, other: &MassProperties) -> MassProperties {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            let inertia = [0, 1, 2].map(|i| [0, 1, 2].map(|j| self.inertia[i][j] + other.inertia[i][j]));
            return MassProperties { mass: 0.0, com: [0.0; 3], inertia };
        }
        let com = [0, 1, 2].map(|i| (self.mass * self.com[i] + other.mass * other.com[i]) / mass);
        let shifted = |b: &MassProperties| {
            let d = [b.com[0] - com[0], b.com[1] - com[1], b.com[2] - com[2]];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            [0, 1, 2].map(|i| {
                [0, 1, 2].map(|j| b.inertia[i][j] + b.mass * (if i == j { d2 } else { 0.0 } - d[i] * d[j]))
            })
        };
        let (a, b) = (shifted(self), shifted(other));
        MassProperties { mass, com, inertia: [0, 1, 2].map(|i| [0, 1, 2].map(|j| a[i][j] + b[i][j])) }
    }

    /// Principal moments of inertia (eigenvalues of the symmetric inertia), ascending.
    pub fn principal_moments(&self) -> [f64; 3] {
        symmetric_eigenvalues(&self.inertia)
    }
}

/// Eigenvalues of a symmetric 3×3 matrix, ascending (closed form, trigonometric).
pub fn symmetric_eigenvalues(a: &[[f64; 3]; 3]) -> [f64; 3] {
    let p1 = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
    let q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    let p2 = (a[0][0] - q).powi(2) + (a[1][1] - q).powi(2) + (a[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    if p < 1e-300 {
        return [q; 3];
    }
    let b = [0, 1, 2].map(|i| [0, 1, 2].map(|j| (a[i][j] - if i == j { q } else { 0.0 }) / p));
    let det_b = b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1])
        - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0])
        + b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0]);
    let phi = (det_b / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
    let largest = q + 2.0 * p * phi.cos();
    let smallest = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    [smallest, 3.0 * q - largest - smallest, largest]
}

#[cfg(test)]
// The angles as URDF exporters print them, short of the constants on purpose.
#[allow(clippy::approx_constant)]
mod tests {
    use super::*;

    #[test]
    fn quarter_turns_printed_with_few_digits_snap_to_exact_ones() {
        for (printed, turns) in [
            (0.0, 0.0),
            (1.57079632679, 1.0),
            (-1.57079632679, -1.0),
            (3.14159265359, 2.0),
            (-3.14159265359, -2.0),
            (4.71238898038, 3.0),
            (6.28318530718, 4.0),
        ] {
            let a = snap_quarter_turn(printed);
            assert_eq!(a, turns * FRAC_PI_2, "angle {printed}");
            let (s, c) = quarter_turn_sin_cos(a);
            assert!(s.fract() == 0.0 && c.fract() == 0.0, "angle {printed}: ({s}, {c})");
            let (s_libm, c_libm) = f64::sin_cos(printed);
            assert!((s - s_libm).abs() < 1e-11 && (c - c_libm).abs() < 1e-11, "angle {printed}");
        }
    }

    #[test]
    fn other_angles_are_read_as_written() {
        for a in [1.5708, 1.5707963, 0.145, -1.71579632679, 3.1416, 1e-6, 1.57079632679] {
            assert_eq!(quarter_turn_sin_cos(a), a.sin_cos(), "angle {a}");
        }
        for a in [1.5708, 1.5707963, 0.145, -1.71579632679, 3.1416, 1e-6] {
            assert_eq!(snap_quarter_turn(a), a, "angle {a}");
        }
    }

    #[test]
    fn a_snapped_half_turn_about_z_is_exact() {
        let r = rotation_rpy([0.0, snap_quarter_turn(1.57079632679), snap_quarter_turn(3.14159265359)]);
        assert_eq!(r, [[0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]]);
    }
}
