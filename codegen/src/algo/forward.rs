//! Forward dynamics and `M⁻¹` through a sparse factorisation of the mass
//! matrix (Featherstone, *Rigid Body Dynamics Algorithms*, §6.5).
//!
//! In the tree's body order (parents first), `M_ij` is nonzero only when `j`
//! is an ancestor of `i` or the other way round. The `LᵀDL` factorisation
//! (Table 6.3) keeps exactly that pattern: no fill-in, each leg's rows touch
//! only its own joints and the base's. Solving `M x = y` is a backward pass
//! `Lᵀ`, a scaling `D⁻¹` and a forward pass `L` over the same pattern (Table 6.4).

use super::{contact_jacobian, crba, forward_kinematics, rnea_with_external, Force, Kinematics};
use crate::kernels::{ancestor, MAX_ANCESTORS};
use crate::linalg::Vec3;
use crate::model::{Model, GRAVITY, LEGS, NV};
use crate::scalar::Scalar;
use std::collections::HashMap;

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
    /// the ancestors' rows, walking the parent array only. A leg's updates of
    /// the base's rows are summed within the leg first and subtracted once
    /// (the legs' sums added together): the same sums in every leg, so the
    /// generated code computes them in the leg lanes, where subtracting each
    /// leg's update in turn was a chain of scalar operations across the legs.
    pub fn new(model: &Model, mass_matrix: &[Vec<S>]) -> Self {
        let n = model.bodies.len();
        assert_eq!(n, NV, "one single-axis joint per body");
        let parent: Vec<Option<usize>> = model.bodies.iter().map(|b| b.parent).collect();
        let v_index: Vec<usize> = model.bodies.iter().map(|b| b.v_index).collect();
        let mut h: Vec<Vec<S>> =
            (0..n).map(|i| (0..n).map(|j| mass_matrix[v_index[i]][v_index[j]]).collect()).collect();
        let mut inv_diagonal = vec![S::zero(); n];
        let branch = branches(&parent);
        // A branch's updates of the entries above it (the base's), summed
        // within the branch first: one sum per leg, the same in every leg
        // (the leg lanes), then the legs' sums together, subtracted once.
        let mut pending: HashMap<(usize, usize), Vec<(usize, S)>> = HashMap::new();
        for k in (0..n).rev() {
            for j in std::iter::once(k).chain(proper_ancestors(&parent, k)) {
                if let Some(sums) = pending.remove(&(k, j)) {
                    let total = branch_sums_total(sums).expect("one sum or more");
                    h[k][j] = h[k][j] - total;
                }
            }
            let inv = S::one() / h[k][k];
            inv_diagonal[k] = inv;
            let mut i = parent[k];
            while let Some(a_i) = i {
                let a = h[k][a_i] * inv;
                let deferred = above_branch(&parent, branch[k], a_i);
                let mut j = Some(a_i);
                while let Some(a_j) = j {
                    match deferred {
                        None => h[a_i][a_j] = h[a_i][a_j] - a * h[k][a_j],
                        Some(b) => {
                            add_to_branch_sum(pending.entry((a_i, a_j)).or_default(), b, a * h[k][a_j])
                        }
                    }
                    j = parent[a_j];
                }
                h[k][a_i] = a;
                i = parent[a_i];
            }
        }
        assert!(pending.is_empty(), "every update applied");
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
        proper_ancestors(&self.parent, i).collect()
    }

    /// `x = M⁻¹ y` (Table 6.4), `y` and `x` in q order.
    pub fn solve(&self, y: &[S]) -> Vec<S> {
        let n = self.v_index.len();
        let mut x: Vec<S> = self.v_index.iter().map(|&v| y[v]).collect();
        // As in the factorisation, a leg's updates of the base's entries are
        // summed within the leg (in the leg lanes) and subtracted once.
        let branch = branches(&self.parent);
        let mut pending: Vec<Vec<(usize, S)>> = vec![Vec::new(); n];
        for i in (0..n).rev() {
            if let Some(total) = branch_sums_total(std::mem::take(&mut pending[i])) {
                x[i] = x[i] - total;
            }
            let mut j = self.parent[i];
            while let Some(a) = j {
                let update = self.lower[i][a] * x[i];
                match above_branch(&self.parent, branch[i], a) {
                    None => x[a] = x[a] - update,
                    Some(b) => add_to_branch_sum(&mut pending[a], b, update),
                }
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
        let self_and_ancestors =
            |i: usize| -> Vec<usize> { std::iter::once(i).chain(self.ancestors(i)).collect() };
        let mut x = vec![vec![S::zero(); n]; n];
        for i in 0..n {
            x[i][i] = S::one();
            for m in self.ancestors(i) {
                for k in self_and_ancestors(m) {
                    x[i][k] = x[i][k] - self.lower[i][m] * x[m][k];
                }
            }
        }
        let mut inv = vec![vec![S::zero(); n]; n];
        for i in 0..n {
            let of_i = self_and_ancestors(i);
            for j in 0..=i {
                let common = self_and_ancestors(j).into_iter().filter(|k| of_i.contains(k));
                let entry = common.fold(S::zero(), |acc, k| acc + x[i][k] * self.inv_diagonal[k] * x[j][k]);
                let (vi, vj) = (self.v_index[i], self.v_index[j]);
                inv[vi][vj] = entry;
                inv[vj][vi] = entry;
            }
        }
        inv
    }
}

/// Each body's branch: its ancestor (or itself) whose parent has more than
/// one child (a leg's first body); `None` on the base's chain.
fn branches(parent: &[Option<usize>]) -> Vec<Option<usize>> {
    let children = |b: usize| parent.iter().filter(|&&p| p == Some(b)).count();
    (0..parent.len())
        .map(|i| {
            std::iter::successors(Some(i), |&a| parent[a])
                .find(|&a| parent[a].is_some_and(|p| children(p) > 1))
        })
        .collect()
}

/// `branch` if body `a` is above it (an ancestor of the branch's first body),
/// `None` if `a` is in it or there is no branch: whether an update of `a`'s
/// entries from within `branch` is summed with the branch's others first.
fn above_branch(parent: &[Option<usize>], branch: Option<usize>, a: usize) -> Option<usize> {
    branch.filter(|&b| !std::iter::successors(Some(a), |&c| parent[c]).any(|c| c == b))
}

/// Adds `update` to branch `b`'s sum in `sums` (one sum per branch, in the
/// order the branches first update).
fn add_to_branch_sum<S: Scalar>(sums: &mut Vec<(usize, S)>, b: usize, update: S) {
    match sums.iter_mut().find(|(branch, _)| *branch == b) {
        Some((_, s)) => *s = *s + update,
        None => sums.push((b, update)),
    }
}

/// The branches' sums added together, in their order; `None` if there are none.
fn branch_sums_total<S: Scalar>(sums: Vec<(usize, S)>) -> Option<S> {
    sums.into_iter().map(|(_, s)| s).reduce(|a, b| a + b)
}

/// The proper ancestors of body `i` in the parent array `parent`, its parent first.
fn proper_ancestors(parent: &[Option<usize>], i: usize) -> impl Iterator<Item = usize> + '_ {
    std::iter::successors(parent[i], |&a| parent[a])
}

/// `Jᵀ F` (18) of the contact Jacobians `jacobian` (12×18) and the contact forces `forces` (12).
pub fn jacobian_transpose_times<S: Scalar>(jacobian: &[Vec<S>], forces: &[S]) -> Vec<S> {
    (0..NV).map(|i| jacobian.iter().zip(forces).fold(S::zero(), |acc, (row, &f)| acc + row[i] * f)).collect()
}

/// A world vector in the frame of `body`, rotated down the chain from the
/// world by each joint's own rotation (`Rᵀ` of every local pose): for a leg,
/// the base's three axis rotations and its three joints', no world rotation formed.
fn world_to_body<S: Scalar>(model: &Model, kin: &Kinematics<S>, body: usize, v: &Vec3<S>) -> Vec3<S> {
    model.chain(body).into_iter().fold(*v, |v, j| kin.local[j].rotation.tr_mul_vec(&v))
}

/// Leg `leg`'s contact force (`forces[3 leg..3 leg + 3]`, world) as a spatial
/// force on its foot's body in that body's frame, at the contact point (the
/// foot point, less `r n` for a ball): what `Jᵀ F` gives that leg's force.
fn contact_force<S: Scalar>(
    model: &Model,
    kin: &Kinematics<S>,
    foot: &crate::model::Foot,
    normal: &Vec3<S>,
    forces: &[S],
    leg: usize,
) -> (usize, Force<S>) {
    let force = world_to_body(model, kin, foot.body, &Vec3([0, 1, 2].map(|a| forces[3 * leg + a])));
    let centre = Vec3::constant(foot.point);
    let point = if foot.radius == 0.0 {
        centre
    } else {
        centre.sub(&world_to_body(model, kin, foot.body, normal).scale(S::from_f64(foot.radius)))
    };
    (foot.body, Force { moment: point.cross(&force), force })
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
/// `V + G − Jᵀ F` is one RNEA pass at `q̈ = 0` with each contact force taken
/// off its foot's body ([`rnea_with_external`]: no `J`, no product with it);
/// the solve is [`Ltdl::solve`].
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
    // `V + G − Jᵀ F`: each contact force enters the RNEA's backward pass as an
    // external force on its foot's body instead of through `J`.
    let external: Vec<(usize, Force<S>)> = model
        .feet
        .iter()
        .enumerate()
        .map(|(l, foot)| contact_force(model, &kinematics, foot, &normals[l], forces, l))
        .collect();
    let bias = rnea_with_external(model, &kinematics, qd, &[S::zero(); NV], GRAVITY, &external);
    let rhs: Vec<S> = (0..NV)
        .map(|i| {
            let joint = if i >= 6 { tau[i - 6] } else { S::zero() };
            joint - bias[i]
        })
        .collect();
    let qdd = factor.solve(&rhs);
    ForwardDynamics { kinematics, factor, foot_jacobian, qdd }
}
