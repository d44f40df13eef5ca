//! The constraint-eliminated dynamics of the stance (paper Eqs. 6–23), as
//! affine maps of the QP variables: the base accelerations `β̈` and, for the
//! `optimal` law, six internal-force coordinates `z`.
//!
//! With `q̈ = S β̈ + c` the dynamics reads `M S β̈ + h = [0; τ] + Jᵀ F`,
//! `h = M c + V + G`. Its base rows fix the net contact wrench, its leg rows
//! give the torques.

use crate::TorqueLaw;
use nalgebra::{Matrix3, SMatrix, SVector};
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
///
/// Formed leg by leg: `S = [I₆; S_a]` and `c = [0; c_a]` (the base
/// accelerations are β̈ themselves), and the leg–leg block of `M` is block
/// diagonal (the legs are separate branches of the tree), so `M S`, `h` and
/// `Sᵀ M S` skip the products with structural zeros.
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
    /// Each leg's own 3 × 3 block of the foot Jacobians (`J_a` is block diagonal), leg order.
    pub j_legs: [Matrix3<f64>; LEGS],
    /// `S_a`, the leg rows of S, 12 × 6.
    pub s_legs: SMatrix<f64, 12, 6>,
}

/// Legs, each with 3 joints after the 6 base coordinates (conventions' order).
const LEGS: usize = 4;

/// The joint coordinates that couple with coordinate `i` in `M`: every leg's
/// (6..18) for a base coordinate, else its own leg's three.
fn coupled_joints(i: usize) -> std::ops::Range<usize> {
    match i {
        0..6 => 6..18,
        _ => {
            let first = 6 + 3 * ((i - 6) / 3);
            first..first + 3
        }
    }
}

impl Reduced {
    /// All zeros (a workspace for [`Reduced::update`]).
    pub fn zeros() -> Reduced {
        Reduced {
            mass: SMatrix::zeros(),
            bias: V6::zeros(),
            ms: SMatrix::zeros(),
            h: V18::zeros(),
            j_base: SMatrix::zeros(),
            j_legs: [Matrix3::zeros(); LEGS],
            s_legs: SMatrix::zeros(),
        }
    }

    /// Forms the reduced dynamics from the kernels' outputs.
    pub fn new(k: &KernelOutputs) -> Reduced {
        let mut r = Reduced::zeros();
        r.update(k);
        r
    }

    /// Forms the reduced dynamics from the kernels' outputs, in place.
    pub fn update(&mut self, k: &KernelOutputs) {
        let (m, s, c) = (&k.mass_matrix, &k.stance_map, &k.stance_offset);
        let mut ms = [[0.0; 6]; 18];
        let mut h = [0.0; 18];
        for i in 0..18 {
            ms[i].copy_from_slice(&m[i][..6]);
            h[i] = k.coriolis[i] + k.gravity[i];
            for a in coupled_joints(i) {
                h[i] += m[i][a] * c[a];
                axpy6(&mut ms[i], m[i][a], &s[a]);
            }
        }
        let (mut mass, mut bias): ([[f64; 6]; 6], [f64; 6]) = (std::array::from_fn(|i| ms[i]), [0.0; 6]);
        bias.copy_from_slice(&h[..6]);
        for a in 6..18 {
            for i in 0..6 {
                bias[i] += s[a][i] * h[a];
                axpy6(&mut mass[i], s[a][i], &ms[a]);
            }
        }
        self.ms = SMatrix::from_fn(|i, j| ms[i][j]);
        self.h = V18::from_column_slice(&h);
        self.mass = SMatrix::from_fn(|i, j| mass[i][j]);
        self.bias = V6::from_column_slice(&bias);
        self.j_base = SMatrix::from_fn(|i, j| k.foot_jacobian[i][j]);
        self.j_legs = std::array::from_fn(|leg| {
            Matrix3::from_fn(|r, col| k.foot_jacobian[3 * leg + r][6 + 3 * leg + col])
        });
        self.s_legs = SMatrix::from_fn(|i, j| s[6 + i][j]);
    }

    /// Minimum-norm contact forces of Eq. 23, `F = (J_uaᵀ)^# (M_ua q̈ + h_ua)`, as a map of β̈.
    /// `None` if the feet do not span the base wrench (`J_uaᵀ J_ua` not positive definite).
    pub fn min_norm_forces(&self) -> Option<Affine12<6>> {
        let (x, b) = least_norm(
            &self.j_base,
            &self.ms.fixed_rows::<6>(0).into_owned(),
            &self.h.fixed_rows::<6>(0).into_owned(),
        )?;
        Some(Affine12 { gain: self.j_base * x, offset: self.j_base * b })
    }

    /// Torques of a law given the contact-force map `forces` (paper law ignores it).
    pub fn torques(&self, law: TorqueLaw, forces: &Affine12<6>) -> Option<Affine12<6>> {
        match law {
            TorqueLaw::Paper => {
                let (x, b) = least_norm(&self.s_legs, &self.mass, &self.bias)?;
                Some(Affine12 { gain: self.s_legs * x, offset: self.s_legs * b })
            }
            TorqueLaw::Consistent | TorqueLaw::Optimal => Some(self.torques_realising(forces)),
        }
    }

    /// `τ = M_a q̈ + h_a − J_aᵀ F`: the torques that realise exactly the forces `forces`.
    pub fn torques_realising<const N: usize>(&self, forces: &Affine12<N>) -> Affine12<N> {
        let mut map = Affine12::<N>::zeros();
        for (leg, j_leg) in self.j_legs.iter().enumerate() {
            let rows = 3 * leg;
            let jt = j_leg.transpose();
            let gain = -(jt * forces.gain.fixed_rows::<3>(rows));
            map.gain.fixed_rows_mut::<3>(rows).copy_from(&gain);
            let mut leg_ms = map.gain.fixed_view_mut::<3, 6>(rows, 0);
            leg_ms += self.ms.fixed_view::<3, 6>(6 + rows, 0);
            let offset = self.h.fixed_rows::<3>(6 + rows) - jt * forces.offset.fixed_rows::<3>(rows);
            map.offset.fixed_rows_mut::<3>(rows).copy_from(&offset);
        }
        map
    }

    /// An orthonormal basis (12 × 6) of the internal forces: the null space
    /// of `J_uaᵀ` (forces with no net wrench on the base), as the last six
    /// columns of `Q` in the Householder QR `J_ua = Q R`. `None` if `J_ua`
    /// does not have full column rank (a diagonal of `R` below 1e-9 of its norm).
    pub fn internal_force_basis(&self) -> Option<SMatrix<f64, 12, 6>> {
        let mut r = self.j_base;
        let tolerance = 1e-9 * r.norm();
        let mut reflectors = [V12::zeros(); 6];
        for (k, v) in reflectors.iter_mut().enumerate() {
            let x = r.fixed_view::<12, 1>(0, k).map_with_location(|i, _, x| if i < k { 0.0 } else { x });
            let norm = x.norm();
            if norm.is_nan() || norm <= tolerance {
                return None;
            }
            *v = x;
            v[k] += norm.copysign(x[k]);
            v.normalize_mut();
            for j in k..6 {
                let along = 2.0 * v.dot(&r.column(j));
                r.column_mut(j).axpy(-along, v, 1.0);
            }
        }
        let mut basis = SMatrix::<f64, 12, 6>::zeros();
        for i in 0..6 {
            let mut y = V12::ith(6 + i, 1.0);
            for v in reflectors.iter().rev() {
                let along = 2.0 * v.dot(&y);
                y.axpy(-along, v, 1.0);
            }
            basis.set_column(i, &y);
        }
        Some(basis)
    }
}

/// `y += w x` on 6-vectors.
fn axpy6(y: &mut [f64; 6], w: f64, x: &[f64; 6]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += w * x;
    }
}

/// `(A_x, A_b)` with `A (AᵀA)⁻¹ [X | b] = A·A_x, A·A_b`: the right factors of the
/// least-norm solution `y = A (AᵀA)⁻¹ r` of `Aᵀ y = r` for `r = X β̈ + b`, by
/// Cholesky of `AᵀA`. `None` if `A` (12 × 6) does not have full column rank
/// (`AᵀA` not positive definite).
fn least_norm(a: &SMatrix<f64, 12, 6>, x: &SMatrix<f64, 6, 6>, b: &V6) -> Option<(SMatrix<f64, 6, 6>, V6)> {
    let normal: [[f64; 6]; 6] = std::array::from_fn(|i| {
        std::array::from_fn(|j| if j <= i { a.column(i).dot(&a.column(j)) } else { 0.0 })
    });
    let l = cholesky6(&normal)?;
    let mut columns: [[f64; 6]; 7] = std::array::from_fn(|j| match j {
        6 => std::array::from_fn(|i| b[i]),
        _ => std::array::from_fn(|i| x[(i, j)]),
    });
    cholesky_solve6(&l, &mut columns);
    Some((SMatrix::from_fn(|i, j| columns[j][i]), V6::from_column_slice(&columns[6])))
}

/// The lower Cholesky factor `L` (`A = L Lᵀ`) of the symmetric 6 × 6 matrix
/// whose lower triangle is `a`. `None` unless positive definite.
fn cholesky6(a: &[[f64; 6]; 6]) -> Option<[[f64; 6]; 6]> {
    let mut l = [[0.0; 6]; 6];
    for j in 0..6 {
        let diagonal = a[j][j] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if diagonal.is_nan() || diagonal <= 0.0 {
            return None;
        }
        l[j][j] = diagonal.sqrt();
        let inverse = 1.0 / l[j][j];
        for i in j + 1..6 {
            l[i][j] = (a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>()) * inverse;
        }
    }
    Some(l)
}

/// Solves `L Lᵀ x = b` in place for 7 right-hand sides `b`.
fn cholesky_solve6(l: &[[f64; 6]; 6], b: &mut [[f64; 6]; 7]) {
    let inverse: [f64; 6] = std::array::from_fn(|i| 1.0 / l[i][i]);
    for b in b.iter_mut() {
        for i in 0..6 {
            b[i] = (b[i] - (0..i).map(|k| l[i][k] * b[k]).sum::<f64>()) * inverse[i];
        }
        for i in (0..6).rev() {
            b[i] = (b[i] - (i + 1..6).map(|k| l[k][i] * b[k]).sum::<f64>()) * inverse[i];
        }
    }
}
