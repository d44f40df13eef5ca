//! The constraint-eliminated dynamics of the stance (paper Eqs. 6–23), as
//! affine maps of the QP variables: the base accelerations `β̈` and, for the
//! `optimal` law, six internal-force coordinates `z`.
//!
//! With `q̈ = S β̈ + c` the dynamics reads `M S β̈ + h = [0; τ] + Jᵀ F`,
//! `h = M c + V + G`. Its base rows fix the net contact wrench, its leg rows
//! give the torques.

use crate::TorqueLaw;
use nalgebra::{SMatrix, SVector};
use pushrec_codegen::KernelOutputs;

/// 6-vector.
pub type V6 = SVector<f64, 6>;
/// 12-vector.
pub type V12 = SVector<f64, 12>;
/// 18-vector.
pub type V18 = SVector<f64, 18>;

/// An affine map `x ↦ A x + b` from the `N` QP variables to 12 values
/// (contact forces, world, N; or joint torques, N·m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Affine12<const N: usize> {
    /// `A`, 12 × N.
    pub gain: SMatrix<f64, 12, N>,
    /// `b`, 12.
    pub offset: V12,
}

impl<const N: usize> Affine12<N> {
    /// All zeros.
    pub fn zeros() -> Self {
        Affine12 { gain: SMatrix::zeros(), offset: V12::zeros() }
    }
    /// Evaluates the map.
    pub fn at(&self, x: &SVector<f64, N>) -> V12 {
        self.gain * x + self.offset
    }
}

/// The reduced dynamics of one tick.
#[derive(Clone, Debug, PartialEq)]
pub struct Reduced {
    /// `M_β = Sᵀ M S`, 6 × 6.
    pub mass: SMatrix<f64, 6, 6>,
    /// `V_β + G_β = Sᵀ h`, 6.
    pub bias: V6,
    /// `M S`, 18 × 6.
    pub ms: SMatrix<f64, 18, 6>,
    /// `h = M c + V + G`, 18.
    pub h: V18,
    /// Base columns of the foot Jacobians `J_ua`, 12 × 6.
    pub j_base: SMatrix<f64, 12, 6>,
    /// Leg columns of the foot Jacobians `J_a`, 12 × 12 (block diagonal).
    pub j_legs: SMatrix<f64, 12, 12>,
    /// `S_a`, the leg rows of S, 12 × 6.
    pub s_legs: SMatrix<f64, 12, 6>,
}

impl Reduced {
    /// Forms the reduced dynamics from the kernels' outputs.
    pub fn new(k: &KernelOutputs) -> Reduced {
        let m = SMatrix::<f64, 18, 18>::from_fn(|i, j| k.mass_matrix[i][j]);
        let s = SMatrix::<f64, 18, 6>::from_fn(|i, j| k.stance_map[i][j]);
        let c = V18::from_fn(|i, _| k.stance_offset[i]);
        let h = m * c + V18::from_fn(|i, _| k.coriolis[i] + k.gravity[i]);
        let ms = m * s;
        Reduced {
            mass: s.transpose() * ms,
            bias: s.transpose() * h,
            ms,
            h,
            j_base: SMatrix::from_fn(|i, j| k.foot_jacobian[i][j]),
            j_legs: SMatrix::from_fn(|i, j| k.foot_jacobian[i][6 + j]),
            s_legs: SMatrix::from_fn(|i, j| k.stance_map[6 + i][j]),
        }
    }

    /// Minimum-norm contact forces of Eq. 23, `F = (J_uaᵀ)^# (M_ua q̈ + h_ua)`, as a map of β̈.
    /// `None` if the feet do not span the base wrench (`J_uaᵀ J_ua` singular).
    pub fn min_norm_forces(&self) -> Option<Affine12<6>> {
        let pinv = self.j_base * (self.j_base.transpose() * self.j_base).try_inverse()?;
        let gain = pinv * self.ms.fixed_rows::<6>(0);
        let offset = pinv * self.h.fixed_rows::<6>(0);
        Some(Affine12 { gain, offset })
    }

    /// Torques of a law given the contact-force map `forces` (paper law ignores it).
    pub fn torques(&self, law: TorqueLaw, forces: &Affine12<6>) -> Option<Affine12<6>> {
        match law {
            TorqueLaw::Paper => {
                let pinv = self.s_legs * (self.s_legs.transpose() * self.s_legs).try_inverse()?;
                Some(Affine12 { gain: pinv * self.mass, offset: pinv * self.bias })
            }
            TorqueLaw::Consistent | TorqueLaw::Optimal => Some(self.torques_realising(forces)),
        }
    }

    /// `τ = M_a q̈ + h_a − J_aᵀ F`: the torques that realise exactly the forces `forces`.
    pub fn torques_realising<const N: usize>(&self, forces: &Affine12<N>) -> Affine12<N> {
        let jt = self.j_legs.transpose();
        let mut legs_gain = SMatrix::<f64, 12, N>::zeros();
        legs_gain.fixed_columns_mut::<6>(0).copy_from(&self.ms.fixed_rows::<12>(6));
        Affine12 {
            gain: legs_gain - jt * forces.gain,
            offset: self.h.fixed_rows::<12>(6) - jt * forces.offset,
        }
    }

    /// An orthonormal basis (12 × 6) of the internal forces: the null space
    /// of `J_uaᵀ` (forces with no net wrench on the base), by pivoted
    /// Gram–Schmidt on the columns of the projector onto it.
    pub fn internal_force_basis(&self) -> Option<SMatrix<f64, 12, 6>> {
        let jb = &self.j_base;
        let projector =
            SMatrix::<f64, 12, 12>::identity() - jb * (jb.transpose() * jb).try_inverse()? * jb.transpose();
        let mut residual = projector;
        let mut basis = SMatrix::<f64, 12, 6>::zeros();
        for k in 0..6 {
            let (best, norm) = (0..12)
                .map(|j| (j, residual.column(j).norm()))
                .fold((0, -1.0), |acc, (j, n)| if n > acc.1 { (j, n) } else { acc });
            if norm < 1e-9 {
                return None;
            }
            let v = residual.column(best) / norm;
            basis.set_column(k, &v);
            for j in 0..12 {
                let proj = v.dot(&residual.column(j));
                let updated = residual.column(j) - v * proj;
                residual.set_column(j, &updated);
            }
        }
        Some(basis)
    }
}
