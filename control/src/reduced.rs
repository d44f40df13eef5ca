//! The constraint-eliminated dynamics of the stance (paper Eqs. 6–23), as
//! affine maps of the QP variables: `β̈` (the base accelerations, then a swing
//! leg's joint accelerations) and, for the `optimal` law, the `3P − 6`
//! internal-force coordinates `z` of P stance feet.
//!
//! With `q̈ = S β̈ + c` the dynamics reads `M S β̈ + h = [0; τ] + Jᵀ F`,
//! `h = M c + V + G`. Its base rows fix the net contact wrench, its leg rows
//! give the torques.

use crate::TorqueLaw;
use nalgebra::{Matrix3, SMatrix, SVector};
use pushrec_codegen::stance::{StanceRows, StanceSet};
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

/// The reduced dynamics of one tick over the `B` entries of `β` (6 with four
/// feet down, 9 with three: the base, then each swing leg's joints).
///
/// Formed leg by leg: `S = [I₆ 0; S_a]` and `c = [0; c_a]` (the base
/// accelerations are β̈'s first six entries), and the leg–leg block of `M` is block
/// diagonal (the legs are separate branches of the tree), so `M S`, `h` and
/// `Sᵀ M S` skip the products with structural zeros. A swing foot's rows of
/// `J_ua` are zero: it carries no force.
#[derive(Clone, Debug, PartialEq)]
pub struct Reduced<const B: usize> {
    /// `M_β = Sᵀ M S`, B × B.
    pub mass: SMatrix<f64, B, B>,
    /// `V_β + G_β = Sᵀ h`, B.
    pub bias: SVector<f64, B>,
    /// `M S`, 18 × B.
    pub ms: SMatrix<f64, 18, B>,
    /// `h = M c + V + G`, 18.
    pub h: V18,
    /// Base columns of the stance feet's Jacobians `J_ua`, 12 × 6 (a swing foot's rows zero).
    pub j_base: SMatrix<f64, 12, 6>,
    /// Each leg's own 3 × 3 block of the foot Jacobians (`J_a` is block diagonal), leg order.
    pub j_legs: [Matrix3<f64>; LEGS],
    /// `S_a`, the leg rows of S, 12 × B.
    pub s_legs: SMatrix<f64, 12, B>,
    /// Which feet are in stance, leg order.
    pub stance: [bool; LEGS],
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

impl Reduced<6> {
    /// Forms the four-foot reduced dynamics from the kernels' outputs.
    pub fn new(k: &KernelOutputs) -> Reduced<6> {
        let mut r = Reduced::zeros();
        r.update(k, &StanceRows::new(k, StanceSet::ALL));
        r
    }
}

impl<const B: usize> Reduced<B> {
    /// All zeros (a workspace for [`Reduced::update`]).
    pub fn zeros() -> Reduced<B> {
        Reduced {
            mass: SMatrix::zeros(),
            bias: SVector::zeros(),
            ms: SMatrix::zeros(),
            h: V18::zeros(),
            j_base: SMatrix::zeros(),
            j_legs: [Matrix3::zeros(); LEGS],
            s_legs: SMatrix::zeros(),
            stance: [true; LEGS],
        }
    }

    /// Forms the reduced dynamics of the stance set of `rows` (whose `dim` must be `B`)
    /// from the kernels' outputs, in place.
    pub fn update(&mut self, k: &KernelOutputs, rows: &StanceRows) {
        debug_assert_eq!(rows.dim, B, "the stance set's β has B entries");
        let (m, s, c) = (&k.mass_matrix, &rows.stance_map, &rows.stance_offset);
        let mut ms = [[0.0; B]; 18];
        let mut h = [0.0; 18];
        for i in 0..18 {
            ms[i][..6].copy_from_slice(&m[i][..6]);
            h[i] = k.coriolis[i] + k.gravity[i];
            for a in coupled_joints(i) {
                h[i] += m[i][a] * c[a];
                axpy(&mut ms[i], m[i][a], &s[a]);
            }
        }
        let mut mass = [[0.0; B]; B];
        let mut bias = [0.0; B];
        mass[..6].copy_from_slice(&ms[..6]);
        bias[..6].copy_from_slice(&h[..6]);
        for a in 6..18 {
            for i in 0..B {
                bias[i] += s[a][i] * h[a];
                axpy(&mut mass[i], s[a][i], &ms[a]);
            }
        }
        self.stance = rows.set.feet();
        self.ms = SMatrix::from_fn(|i, j| ms[i][j]);
        self.h = V18::from_column_slice(&h);
        self.mass = SMatrix::from_fn(|i, j| mass[i][j]);
        self.bias = SVector::from_column_slice(&bias);
        self.j_base = SMatrix::from_fn(|i, j| if self.stance[i / 3] { k.foot_jacobian[i][j] } else { 0.0 });
        self.j_legs = std::array::from_fn(|leg| {
            Matrix3::from_fn(|r, col| k.foot_jacobian[3 * leg + r][6 + 3 * leg + col])
        });
        self.s_legs = SMatrix::from_fn(|i, j| s[6 + i][j]);
    }

    /// Minimum-norm contact forces of Eq. 23, `F = (J_uaᵀ)^# (M_ua q̈ + h_ua)`, as a map of β̈
    /// (zero on a swing foot). `None` if the stance feet do not span the base wrench
    /// (`J_uaᵀ J_ua` not positive definite).
    pub fn min_norm_forces(&self) -> Option<Affine12<B>> {
        let (x, b) = least_norm(
            &self.j_base,
            &self.ms.fixed_rows::<6>(0).into_owned(),
            &self.h.fixed_rows::<6>(0).into_owned(),
        )?;
        Some(Affine12 { gain: self.j_base * x, offset: self.j_base * b })
    }

    /// The line support of two stance feet ([`LineSupport`]), from their
    /// Jacobians. `None` unless exactly two feet are in stance and their base
    /// columns have rank five (two distinct contact points).
    pub fn line_support(&self) -> Option<LineSupport> {
        let feet = match self.stance_legs() {
            ([a, b, ..], 2) => [a, b],
            _ => return None,
        };
        let rows = |r: usize| 3 * feet[r / 3] + r % 3;
        let j = SMatrix::<f64, 6, 6>::from_fn(|r, c| self.j_base[(rows(r), c)]);
        let twist = null_direction(&(j.transpose() * j))?;
        let squeeze = null_direction(&(j * j.transpose()))?;
        let mut internal_force = V12::zeros();
        for r in 0..6 {
            internal_force[rows(r)] = squeeze[r];
        }
        let to_base = self.ms.fixed_rows::<6>(0).transpose() * twist;
        let equality_gain = std::array::from_fn(|i| if i < B { to_base[i] } else { 0.0 });
        let equality_bound = -twist.dot(&self.h.fixed_rows::<6>(0));
        Some(LineSupport { twist, internal_force, equality_gain, equality_bound })
    }

    /// The least-norm contact forces on a line support that realise the base
    /// rows `M_b S β̈ + h_b` for every β̈ satisfying [`LineSupport::equality_gain`]:
    /// `F = J_ua (J_uaᵀ J_ua + s u uᵀ)⁻¹ (M_b S β̈ + h_b)`, `u` the line's
    /// twist and `s` the mean diagonal of `J_uaᵀ J_ua` (the completion
    /// changes nothing on the wrenches the two feet can exert, which are orthogonal to `u`).
    pub fn line_forces(&self, line: &LineSupport) -> Option<Affine12<B>> {
        let gram = self.j_base.transpose() * self.j_base;
        let scale = gram.trace() / 6.0;
        let completed = gram + line.twist * line.twist.transpose() * scale;
        let (x, b) = solve_normal(
            &std::array::from_fn(|i| std::array::from_fn(|j| completed[(i, j)])),
            &self.ms.fixed_rows::<6>(0).into_owned(),
            &self.h.fixed_rows::<6>(0).into_owned(),
        )?;
        Some(Affine12 { gain: self.j_base * x, offset: self.j_base * b })
    }

    /// The stance legs in leg order, and how many there are.
    fn stance_legs(&self) -> ([usize; LEGS], usize) {
        let mut legs = [0; LEGS];
        let n = (0..LEGS).filter(|&l| self.stance[l]).fold(0, |n, l| {
            legs[n] = l;
            n + 1
        });
        (legs, n)
    }

    /// Torques of a law given the contact-force map `forces` (paper law ignores it).
    pub fn torques(&self, law: TorqueLaw, forces: &Affine12<B>) -> Option<Affine12<B>> {
        match law {
            TorqueLaw::Paper => {
                let (x, b) = least_norm(&self.s_legs, &self.mass, &self.bias)?;
                Some(Affine12 { gain: self.s_legs * x, offset: self.s_legs * b })
            }
            TorqueLaw::Consistent | TorqueLaw::Optimal => Some(self.torques_realising(forces)),
        }
    }

    /// `τ = M_a q̈ + h_a − J_aᵀ F`: the torques that realise exactly the forces
    /// `forces`, a map of `N ≥ B` variables whose first `B` are β̈.
    pub fn torques_realising<const N: usize>(&self, forces: &Affine12<N>) -> Affine12<N> {
        let mut map = Affine12::<N>::zeros();
        for (leg, j_leg) in self.j_legs.iter().enumerate() {
            let rows = 3 * leg;
            let jt = j_leg.transpose();
            let gain = -(jt * forces.gain.fixed_rows::<3>(rows));
            map.gain.fixed_rows_mut::<3>(rows).copy_from(&gain);
            let mut leg_ms = map.gain.fixed_view_mut::<3, B>(rows, 0);
            leg_ms += self.ms.fixed_view::<3, B>(6 + rows, 0);
            let offset = self.h.fixed_rows::<3>(6 + rows) - jt * forces.offset.fixed_rows::<3>(rows);
            map.offset.fixed_rows_mut::<3>(rows).copy_from(&offset);
        }
        map
    }

    /// An orthonormal basis (12 × Z, `Z = 3P − 6` for P stance feet) of the
    /// internal forces: the null space of `J_uaᵀ` among forces on the stance
    /// feet (no net wrench on the base, nothing on a swing foot), as the last
    /// columns of `Q` in the Householder QR `J_ua = Q R` of the stance feet's
    /// rows. `None` if `J_ua` does not have full column rank (a diagonal of `R`
    /// below 1e-9 of its norm).
    pub fn internal_force_basis<const Z: usize>(&self) -> Option<SMatrix<f64, 12, Z>> {
        let order = self.stance_rows_first();
        let stance_rows = 3 * self.stance.iter().filter(|&&s| s).count();
        assert_eq!(stance_rows, Z + 6, "Z = 3P − 6 internal forces");
        let mut r = SMatrix::<f64, 12, 6>::from_fn(|i, j| self.j_base[(order[i], j)]);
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
        let mut basis = SMatrix::<f64, 12, Z>::zeros();
        for i in 0..Z {
            let mut y = V12::ith(6 + i, 1.0);
            for v in reflectors.iter().rev() {
                let along = 2.0 * v.dot(&y);
                y.axpy(-along, v, 1.0);
            }
            for (row, &original) in order.iter().enumerate() {
                basis[(original, i)] = y[row];
            }
        }
        Some(basis)
    }

    /// The 12 force rows reordered with the stance feet's first (leg order
    /// within each group): `order[i]` is the original row of row `i`.
    fn stance_rows_first(&self) -> [usize; 12] {
        let mut order = [0; 12];
        let rows = (0..12).filter(|&r| self.stance[r / 3]).chain((0..12).filter(|&r| !self.stance[r / 3]));
        for (slot, r) in order.iter_mut().zip(rows) {
            *slot = r;
        }
        order
    }
}

/// Two feet down: the support is the segment between their contact points.
/// Their forces cannot exert a moment about it, so the base rows of the
/// dynamics hold only when β̈ satisfies one equality (the robot tips about the
/// line as gravity and inertia make it), and one force is internal (the feet
/// squeezing along the line).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineSupport {
    /// The base motion the two planted feet allow (`J_ua u = 0`, unit): a
    /// rotation about the line, in the base's coordinates.
    pub twist: V6,
    /// The internal force (unit, 12, world, leg order): equal and opposite
    /// along the line on the two feet, no net wrench on the base.
    pub internal_force: V12,
    /// `uᵀ M_b S` over the first `B` entries of β̈ (the rest 0): the equality
    /// row `uᵀ (M_b S β̈ + h_b) = 0`.
    pub equality_gain: [f64; pushrec_codegen::stance::MAX_BETA],
    /// Its right-hand side `−uᵀ h_b`, N·m.
    pub equality_bound: f64,
}

/// The unit null vector of a symmetric positive semi-definite 6 × 6 matrix of
/// rank five, by three steps of inverse iteration with a shift of 1e-12 of its
/// trace. `None` if the matrix has no such null direction (the residual
/// `|A x|` above 1e-6 of the trace, or the shifted matrix not positive
/// definite) or more than one (`A + tr(A) x xᵀ` has a Cholesky pivot² below 1e-9 of the trace).
fn null_direction(a: &SMatrix<f64, 6, 6>) -> Option<V6> {
    let trace = a.trace();
    let shifted: [[f64; 6]; 6] = std::array::from_fn(|i| {
        std::array::from_fn(|j| a[(i, j)] + if i == j { 1e-12 * trace } else { 0.0 })
    });
    let l = cholesky(&shifted)?;
    let mut x = [1.0, 0.9, 0.8, 0.7, 0.6, 0.5];
    for _ in 0..3 {
        cholesky_solve(&l, &mut x);
        let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        x = x.map(|v| v / norm);
    }
    let x = V6::from(x);
    let deflated = a + x * x.transpose() * trace;
    let l = cholesky::<6>(&std::array::from_fn(|i| std::array::from_fn(|j| deflated[(i, j)])))?;
    let rank_five = (0..6).all(|i| l[i][i] * l[i][i] >= 1e-9 * trace);
    ((a * x).norm() <= 1e-6 * trace && rank_five).then_some(x)
}

/// `y += w x` on the first `y.len()` entries of `x`.
fn axpy(y: &mut [f64], w: f64, x: &[f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += w * x;
    }
}

/// `(A_x, A_b)` with `A (AᵀA)⁻¹ [X | b] = A·A_x, A·A_b`: the right factors of the
/// least-norm solution `y = A (AᵀA)⁻¹ r` of `Aᵀ y = r` for `r = X β̈ + b`, by
/// Cholesky of `AᵀA`. `None` if `A` (12 × K) does not have full column rank
/// (`AᵀA` not positive definite).
fn least_norm<const K: usize, const C: usize>(
    a: &SMatrix<f64, 12, K>,
    x: &SMatrix<f64, K, C>,
    b: &SVector<f64, K>,
) -> Option<(SMatrix<f64, K, C>, SVector<f64, K>)> {
    let normal: [[f64; K]; K] = std::array::from_fn(|i| {
        std::array::from_fn(|j| if j <= i { a.column(i).dot(&a.column(j)) } else { 0.0 })
    });
    solve_normal(&normal, x, b)
}

/// `A⁻¹ [X | b]` for the symmetric positive definite K × K `A` whose lower
/// triangle is `lower`, by Cholesky. `None` unless positive definite.
fn solve_normal<const K: usize, const C: usize>(
    lower: &[[f64; K]; K],
    x: &SMatrix<f64, K, C>,
    b: &SVector<f64, K>,
) -> Option<(SMatrix<f64, K, C>, SVector<f64, K>)> {
    let l = cholesky(lower)?;
    let mut solved = SMatrix::<f64, K, C>::zeros();
    for j in 0..C {
        let mut column: [f64; K] = std::array::from_fn(|i| x[(i, j)]);
        cholesky_solve(&l, &mut column);
        solved.set_column(j, &SVector::from(column));
    }
    let mut offset: [f64; K] = std::array::from_fn(|i| b[i]);
    cholesky_solve(&l, &mut offset);
    Some((solved, SVector::from(offset)))
}

/// The lower Cholesky factor `L` (`A = L Lᵀ`) of the symmetric K × K matrix
/// whose lower triangle is `a`. `None` unless positive definite.
fn cholesky<const K: usize>(a: &[[f64; K]; K]) -> Option<[[f64; K]; K]> {
    let mut l = [[0.0; K]; K];
    for j in 0..K {
        let diagonal = a[j][j] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if diagonal.is_nan() || diagonal <= 0.0 {
            return None;
        }
        l[j][j] = diagonal.sqrt();
        let inverse = 1.0 / l[j][j];
        for i in j + 1..K {
            l[i][j] = (a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>()) * inverse;
        }
    }
    Some(l)
}

/// Solves `L Lᵀ x = b` in place.
fn cholesky_solve<const K: usize>(l: &[[f64; K]; K], b: &mut [f64; K]) {
    let inverse: [f64; K] = std::array::from_fn(|i| 1.0 / l[i][i]);
    for i in 0..K {
        b[i] = (b[i] - (0..i).map(|k| l[i][k] * b[k]).sum::<f64>()) * inverse[i];
    }
    for i in (0..K).rev() {
        b[i] = (b[i] - (i + 1..K).map(|k| l[k][i] * b[k]).sum::<f64>()) * inverse[i];
    }
}
