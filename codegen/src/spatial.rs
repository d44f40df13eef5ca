//! Constant rigid transforms and inertias used while reading a robot (plain `f64`).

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

/// `Rz(yaw)·Ry(pitch)·Rx(roll)`.
pub fn rotation_rpy([roll, pitch, yaw]: [f64; 3]) -> [[f64; 3]; 3] {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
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
