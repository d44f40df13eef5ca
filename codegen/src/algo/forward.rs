//! Forward dynamics and `M⁻¹` through a sparse factorisation of the mass
//! matrix (Featherstone, *Rigid Body Dynamics Algorithms*, §6.5).
//!
//! In the tree's body order (parents first), `M_ij` is nonzero only when `j`
//! is an ancestor of `i` or the other way round. The `LᵀDL` factorisation
//! (Table 6.3) keeps exactly that pattern: no fill-in, each leg's rows touch
//! only its own joints and the base's. Solving `M x = y` is a backward pass
//! `Lᵀ`, a scaling `D⁻¹` and a forward pass `L` over the same pattern (Table 6.4).

use super::{contact_jacobian, crba, forward_kinematics, rnea, Kinematics};
use crate::kernels::{ancestor, MAX_ANCESTORS};
use crate::linalg::Vec3;
use crate::model::{Model, GRAVITY, LEGS, NV};
use crate::scalar::Scalar;

/// `M = Lᵀ D L` with `L` unit lower triangular, in body order.
#[derive(Clone, Debug)]
pub struct Ltdl<S> {
    /// `L_ij` (body order), meaningful only for `j` a proper ancestor of `i`.
    lower: Vec<Vec<S>>,
    /// `1 / D_ii`.
    inv_diagonal: Vec<S>,
    /// `λ(i)`, the parent of body `i`.
    parent: Vec<Option<usize>>,
    /// The coordinate (q index) of body `i`'s joint.
    v_index: Vec<usize>,
}

impl<S: Scalar> Ltdl<S> {
    /// Featherstone's LTDL (Table 6.3): for `k` from the leaves up, divide row
    /// `k` left of the diagonal by `D_kk` and subtract its outer product from
    /// the ancestors' rows, walking the parent array only.
    pub fn new(model: &Model, mass_matrix: &[Vec<S>]) -> Self {
        let n = model.bodies.len();
        assert_eq!(n, NV, "one single-axis joint per body");
        let parent: Vec<Option<usize>> = model.bodies.iter().map(|b| b.parent).collect();
        let v_index: Vec<usize> = model.bodies.iter().map(|b| b.v_index).collect();
        let mut h: Vec<Vec<S>> =
            (0..n).map(|i| (0..n).map(|j| mass_matrix[v_index[i]][v_index[j]]).collect()).collect();
        let mut inv_diagonal = vec![S::zero(); n];
        for k in (0..n).rev() {
            let inv = S::one() / h[k][k];
            inv_diagonal[k] = inv;
            let mut i = parent[k];
            while let Some(a_i) = i {
                let a = h[k][a_i] * inv;
                let mut j = Some(a_i);
                while let Some(a_j) = j {
                    h[a_i][a_j] = h[a_i][a_j] - a * h[k][a_j];
                    j = parent[a_j];
                }
                h[k][a_i] = a;
                i = parent[a_i];
            }
        }
        Ltdl { lower: h, inv_diagonal, parent, v_index }
    }

    /// `L` and `1 / D` by coordinate, in the layout of
    /// [`crate::kernels::ForwardDynamicsParts`]: `lower[i][d]` is `L`
    /// between coordinate `i` and its ancestor at depth `d` ([`ancestor`]),
    /// zero where there is none.
    ///
    /// # Panics
    /// If the tree is not the base's chain with the legs' chains of three
    /// below it (the only trees the loader builds).
    pub fn by_coordinate(&self) -> (Vec<[S; MAX_ANCESTORS]>, Vec<S>) {
        let n = self.v_index.len();
        let (mut lower, mut inv_diagonal) = (vec![[S::zero(); MAX_ANCESTORS]; n], vec![S::zero(); n]);
        for i in 0..n {
            let c = self.v_index[i];
            inv_diagonal[c] = self.inv_diagonal[i];
            let chain = self.ancestors(i);
            assert_eq!(ancestor(c, chain.len()), None, "coordinate {c}: a body at depth {}", chain.len());
            for (d, &a) in chain.iter().rev().enumerate() {
                assert_eq!(
                    ancestor(c, d),
                    Some(self.v_index[a]),
                    "coordinate {c}: its ancestor at depth {d}"
                );
                lower[c][d] = self.lower[i][a];
            }
        }
        (lower, inv_diagonal)
    }

    /// The proper ancestors of body `i` (body order), its parent first.
    fn ancestors(&self, i: usize) -> Vec<usize> {
        std::iter::successors(self.parent[i], |&a| self.parent[a]).collect()
    }

    /// `x = M⁻¹ y` (Table 6.4), `y` and `x` in q order.
    pub fn solve(&self, y: &[S]) -> Vec<S> {
        let n = self.v_index.len();
        let mut x: Vec<S> = self.v_index.iter().map(|&v| y[v]).collect();
        for i in (0..n).rev() {
            let mut j = self.parent[i];
            while let Some(a) = j {
                x[a] = x[a] - self.lower[i][a] * x[i];
                j = self.parent[a];
            }
        }
        for (xi, &d) in x.iter_mut().zip(&self.inv_diagonal) {
            *xi = *xi * d;
        }
        for i in 0..n {
            let mut j = self.parent[i];
            while let Some(a) = j {
                x[i] = x[i] - self.lower[i][a] * x[a];
                j = self.parent[a];
            }
        }
        let mut out = vec![S::zero(); n];
        for (i, &v) in self.v_index.iter().enumerate() {
            out[v] = x[i];
        }
        out
    }

    /// `M⁻¹ = L⁻¹ D⁻¹ L⁻ᵀ` (18×18, q order). `X = L⁻¹` has `L`'s pattern
    /// (`X_ik ≠ 0` only for `k` an ancestor of `i` or `i` itself), row by row
    /// from `X_ik = δ_ik − Σ_m L_im X_mk` over the ancestors `m` of `i`; then
    /// `(M⁻¹)_ij = Σ_k X_ik X_jk / D_kk` over the common ancestors `k` of `i`
    /// and `j`: the base's six bodies for two different legs.
    pub fn inverse(&self) -> Vec<Vec<S>> {
        let n = self.v_index.len();
        // Body `i` and its ancestors.
        let ancestors = |i: usize| -> Vec<usize> { std::iter::once(i).chain(self.ancestors(i)).collect() };
        let mut x = vec![vec![S::zero(); n]; n];
        for i in 0..n {
            x[i][i] = S::one();
            for m in self.ancestors(i) {
                for k in ancestors(m) {
                    x[i][k] = x[i][k] - self.lower[i][m] * x[m][k];
                }
            }
        }
        let mut inv = vec![vec![S::zero(); n]; n];
        for i in 0..n {
            let of_i = ancestors(i);
            for j in 0..=i {
                let common = ancestors(j).into_iter().filter(|k| of_i.contains(k));
                let entry = common.fold(S::zero(), |acc, k| acc + x[i][k] * self.inv_diagonal[k] * x[j][k]);
                let (vi, vj) = (self.v_index[i], self.v_index[j]);
                inv[vi][vj] = entry;
                inv[vj][vi] = entry;
            }
        }
        inv
    }
}

/// `Jᵀ F` (18) of the contact Jacobians `jacobian` (12×18) and the contact forces `forces` (12).
pub fn jacobian_transpose_times<S: Scalar>(jacobian: &[Vec<S>], forces: &[S]) -> Vec<S> {
    (0..NV).map(|i| jacobian.iter().zip(forces).fold(S::zero(), |acc, (row, &f)| acc + row[i] * f)).collect()
}

/// `M⁻¹(q)`, 18×18.
pub fn mass_matrix_inverse<S: Scalar>(model: &Model, q: &[S]) -> Vec<Vec<S>> {
    let kin = forward_kinematics(model, q);
    Ltdl::new(model, &crba(model, &kin)).inverse()
}

/// The pieces of one forward-dynamics evaluation, for its derivatives.
#[derive(Clone, Debug)]
pub struct ForwardDynamics<S> {
    /// Body poses at q.
    pub kinematics: Kinematics<S>,
    /// `M = LᵀDL`.
    pub factor: Ltdl<S>,
    /// Contact Jacobians `J` (12×18).
    pub foot_jacobian: Vec<Vec<S>>,
    /// `q̈` (18).
    pub qdd: Vec<S>,
}

/// `q̈` from `M q̈ + V + G = [0₆; τ] + Jᵀ F`: the joint torques `tau` (12, N·m),
/// the contact forces `forces` (12, N, world, on each foot's contact point,
/// leg order) and the ground normals `normals` (unit, world; ball feet only).
/// `V + G` is one RNEA pass at `q̈ = 0`; the solve is [`Ltdl::solve`].
pub fn forward_dynamics<S: Scalar>(
    model: &Model,
    q: &[S],
    qd: &[S],
    tau: &[S],
    forces: &[S],
    normals: &[Vec3<S>; LEGS],
) -> ForwardDynamics<S> {
    let kinematics = forward_kinematics(model, q);
    let factor = Ltdl::new(model, &crba(model, &kinematics));
    let foot_jacobian: Vec<Vec<S>> = model
        .feet
        .iter()
        .zip(normals)
        .flat_map(|(f, n)| contact_jacobian(model, &kinematics, f, n))
        .collect();
    let bias = rnea(model, &kinematics, qd, &[S::zero(); NV], GRAVITY);
    let contact = jacobian_transpose_times(&foot_jacobian, forces);
    let rhs: Vec<S> = (0..NV)
        .map(|i| {
            let joint = if i >= 6 { tau[i - 6] } else { S::zero() };
            joint + contact[i] - bias[i]
        })
        .collect();
    let qdd = factor.solve(&rhs);
    ForwardDynamics { kinematics, factor, foot_jacobian, qdd }
}
