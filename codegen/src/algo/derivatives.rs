//! Derivatives of inverse and forward dynamics, by forward-mode dual numbers
//! ([`Dual`]) through the same RNEA and contact Jacobians: one pass per
//! coordinate of `q` and of `q̇`, each seeding that coordinate's tangent.
//! On the expression graph the passes share every value node and drop every
//! structurally zero tangent.

use super::forward::{forward_dynamics, jacobian_transpose_times};
use super::{contact_jacobian, foot_bias, forward_kinematics, rnea, stance_map, Kinematics};
use crate::dual::Dual;
use crate::linalg::{Mat3, Vec3};
use crate::model::{Model, GRAVITY, LEGS, NV};
use crate::scalar::Scalar;

/// `τ = RNEA(q, q̇, q̈)` and its partial derivatives (rows: τ, columns: q or q̇).
/// `∂τ/∂q̈` is `M`, the `mass_matrix` kernel.
#[derive(Clone, Debug)]
pub struct RneaDerivatives<S> {
    /// `τ = M q̈ + V + G`, 18, the base's rows included.
    pub tau: Vec<S>,
    /// `∂τ/∂q`, 18×18.
    pub dtau_dq: Vec<Vec<S>>,
    /// `∂τ/∂q̇`, 18×18.
    pub dtau_dqd: Vec<Vec<S>>,
}

/// Partial derivatives of `q̈ = FD(q, q̇, τ, F)`.
#[derive(Clone, Debug)]
pub struct ForwardDynamicsDerivatives<S> {
    /// `q̈`, 18.
    pub qdd: Vec<S>,
    /// `∂q̈/∂q = −M⁻¹ (∂RNEA/∂q − ∂(JᵀF)/∂q)` at that `q̈`, 18×18.
    pub dqdd_dq: Vec<Vec<S>>,
    /// `∂q̈/∂q̇ = −M⁻¹ ∂RNEA/∂q̇`, 18×18.
    pub dqdd_dqd: Vec<Vec<S>>,
    /// `∂q̈/∂τ`, the joint columns of `M⁻¹`, 18×12.
    pub dqdd_dtau: Vec<Vec<S>>,
    /// `∂q̈/∂F = M⁻¹ Jᵀ`, 18×12.
    pub dqdd_dforces: Vec<Vec<S>>,
}

/// The four-foot stance map's `q̈ = S β̈ + c` and its partial derivatives.
#[derive(Clone, Debug)]
pub struct StanceMapDerivatives<S> {
    /// `q̈ = S β̈ + c`, 18.
    pub qdd: Vec<S>,
    /// `∂(S β̈ + c)/∂q` with `β̈` held, 18×18 (the base rows are zero).
    pub dqdd_dq: Vec<Vec<S>>,
    /// `∂c/∂q̇` (`S` does not depend on `q̇`, so this is `∂q̈/∂q̇`), 18×18.
    pub dc_dqd: Vec<Vec<S>>,
}

fn constants<S: Scalar>(x: &[S]) -> Vec<Dual<S>> {
    x.iter().map(|&v| Dual::constant(v)).collect()
}

fn seeded<S: Scalar>(x: &[S], j: usize) -> Vec<Dual<S>> {
    let mut d = constants(x);
    d[j] = Dual::variable(x[j]);
    d
}

/// Transposes columns (one per seeded direction) into rows × columns.
fn by_rows<S: Scalar>(columns: &[Vec<S>]) -> Vec<Vec<S>> {
    (0..columns[0].len()).map(|r| columns.iter().map(|c| c[r]).collect()).collect()
}

/// `τ`, `∂τ/∂q` and `∂τ/∂q̇` of RNEA with gravity `gravity` (world, m/s²).
pub fn rnea_derivatives<S: Scalar>(
    model: &Model,
    q: &[S],
    qd: &[S],
    qdd: &[S],
    gravity: [f64; 3],
) -> RneaDerivatives<S> {
    let (qd_c, qdd_c) = (constants(qd), constants(qdd));
    let along_q: Vec<Vec<Dual<S>>> = (0..NV)
        .map(|j| rnea(model, &forward_kinematics(model, &seeded(q, j)), &qd_c, &qdd_c, gravity))
        .collect();
    let kin = forward_kinematics(model, &constants(q));
    let along_qd: Vec<Vec<Dual<S>>> =
        (0..NV).map(|j| rnea(model, &kin, &seeded(qd, j), &qdd_c, gravity)).collect();
    let tangents = |c: &[Vec<Dual<S>>]| {
        by_rows(&c.iter().map(|t| t.iter().map(|d| d.tangent).collect()).collect::<Vec<_>>())
    };
    RneaDerivatives {
        tau: along_q[0].iter().map(|d| d.value).collect(),
        dtau_dq: tangents(&along_q),
        dtau_dqd: tangents(&along_qd),
    }
}

/// `∂(Jᵀ F)/∂q` (18×18) for contact forces `forces` (12, N, world) held fixed
/// in the world while the contact points move with q.
pub fn contact_force_derivatives<S: Scalar>(
    model: &Model,
    q: &[S],
    forces: &[S],
    normals: &[Vec3<S>; LEGS],
) -> Vec<Vec<S>> {
    let forces_c = constants(forces);
    let normals_c: [Vec3<Dual<S>>; LEGS] = std::array::from_fn(|l| Vec3(normals[l].0.map(Dual::constant)));
    let columns: Vec<Vec<S>> = (0..NV)
        .map(|j| {
            let kin = forward_kinematics(model, &seeded(q, j));
            let jac: Vec<Vec<Dual<S>>> = model
                .feet
                .iter()
                .zip(&normals_c)
                .flat_map(|(f, n)| contact_jacobian(model, &kin, f, n))
                .collect();
            jacobian_transpose_times(&jac, &forces_c).iter().map(|d| d.tangent).collect()
        })
        .collect();
    by_rows(&columns)
}

/// `q̈` of [`forward_dynamics`] and its derivatives. With `q̈*` the forward
/// dynamics, `RNEA(q, q̇, q̈*) − Jᵀ F = [0; τ]` holds for every state, so its
/// derivative gives `M ∂q̈/∂q = −(∂RNEA/∂q − ∂(JᵀF)/∂q)` at `q̈*` and
/// `M ∂q̈/∂q̇ = −∂RNEA/∂q̇`; each column is one solve with `M`'s factors.
pub fn forward_dynamics_derivatives<S: Scalar>(
    model: &Model,
    q: &[S],
    qd: &[S],
    tau: &[S],
    forces: &[S],
    normals: &[Vec3<S>; LEGS],
) -> ForwardDynamicsDerivatives<S> {
    let fd = forward_dynamics(model, q, qd, tau, forces, normals);
    let solve_negated = |g: Vec<S>| fd.factor.solve(&g.into_iter().map(|x| -x).collect::<Vec<_>>());
    let rnea = rnea_derivatives(model, q, qd, &fd.qdd, GRAVITY);
    let contact = contact_force_derivatives(model, q, forces, normals);
    let dq: Vec<Vec<S>> = (0..NV)
        .map(|j| solve_negated((0..NV).map(|i| rnea.dtau_dq[i][j] - contact[i][j]).collect()))
        .collect();
    let dqd: Vec<Vec<S>> =
        (0..NV).map(|j| solve_negated((0..NV).map(|i| rnea.dtau_dqd[i][j]).collect())).collect();
    let unit = |k: usize| (0..NV).map(|i| if i == k { S::one() } else { S::zero() }).collect::<Vec<S>>();
    let dtau: Vec<Vec<S>> = (6..NV).map(|k| fd.factor.solve(&unit(k))).collect();
    let dforces: Vec<Vec<S>> = fd.foot_jacobian.iter().map(|row| fd.factor.solve(row)).collect();
    ForwardDynamicsDerivatives {
        qdd: fd.qdd.clone(),
        dqdd_dq: by_rows(&dq),
        dqdd_dqd: by_rows(&dqd),
        dqdd_dtau: by_rows(&dtau),
        dqdd_dforces: by_rows(&dforces),
    }
}

/// `q̈ = S β̈ + c` of the four-foot stance map ([`stance_map`]) with its
/// derivatives along `q` (β̈ held) and `q̇`, for the ground normals `normals`
/// held fixed in the world.
///
/// `S` and `c` keep every foot still: `J(q) q̈ + J̇(q, q̇) q̇ = 0` holds for
/// every state with `q̈ = S β̈ + c`, whose base rows are `β̈` itself.
/// Differentiating it along a coordinate `x` of `q` or `q̇` gives, for each
/// leg, `J_L ∂q̈_L/∂x = −∂(J q̈* + J̇ q̇)/∂x` at the fixed `q̈*`: one dual-number
/// pass per coordinate through the contact Jacobians and `J̇ q̇` (no
/// derivative of the 3×3 inverse), then the same closed-form inverse of `J_L`
/// as the stance map.
pub fn stance_map_derivatives<S: Scalar>(
    model: &Model,
    q: &[S],
    qd: &[S],
    betadd: &[S],
    normals: &[Vec3<S>; LEGS],
) -> StanceMapDerivatives<S> {
    let kin = forward_kinematics(model, q);
    let jacobian: Vec<Vec<S>> =
        model.feet.iter().zip(normals).flat_map(|(f, n)| contact_jacobian(model, &kin, f, n)).collect();
    let (s, c) = stance_map(&jacobian, &foot_bias(model, &kin, qd, normals));
    let qdd: Vec<S> = (0..NV).map(|i| (0..6).fold(c[i], |acc, b| acc + s[i][b] * betadd[b])).collect();
    let (qdd_c, qd_c) = (constants(&qdd), constants(qd));
    let normals_c: [Vec3<Dual<S>>; LEGS] = std::array::from_fn(|l| Vec3(normals[l].0.map(Dual::constant)));
    // The tangent of `J q̈* + J̇ q̇` (12) along the seeded direction.
    let residual = |kin: &Kinematics<Dual<S>>, qd: &[Dual<S>], with_jacobian: bool| -> Vec<S> {
        let bias = foot_bias(model, kin, qd, &normals_c);
        if !with_jacobian {
            return bias.iter().map(|d| d.tangent).collect();
        }
        let jac: Vec<Vec<Dual<S>>> =
            model.feet.iter().zip(&normals_c).flat_map(|(f, n)| contact_jacobian(model, kin, f, n)).collect();
        jac.iter()
            .zip(&bias)
            .map(|(row, &b)| row.iter().zip(&qdd_c).fold(b, |acc, (&j, &a)| acc + j * a).tangent)
            .collect()
    };
    let inverses: [Mat3<S>; LEGS] = std::array::from_fn(|leg| {
        let (rows, cols) = (&jacobian[3 * leg..3 * leg + 3], 6 + 3 * leg);
        Mat3([0, 1, 2].map(|r| [0, 1, 2].map(|k| rows[r][cols + k]))).inverse()
    });
    // One column of the derivative: zero base rows, `−J_L⁻¹ r_L` per leg.
    let column = |r: Vec<S>| -> Vec<S> {
        let mut col = vec![S::zero(); NV];
        for (leg, inv) in inverses.iter().enumerate() {
            for i in 0..3 {
                col[6 + 3 * leg + i] = -(0..3).fold(S::zero(), |acc, k| acc + inv.0[i][k] * r[3 * leg + k]);
            }
        }
        col
    };
    let dq: Vec<Vec<S>> =
        (0..NV).map(|j| column(residual(&forward_kinematics(model, &seeded(q, j)), &qd_c, true))).collect();
    let kin_c = forward_kinematics(model, &constants(q));
    let dqd: Vec<Vec<S>> = (0..NV).map(|j| column(residual(&kin_c, &seeded(qd, j), false))).collect();
    StanceMapDerivatives { qdd, dqdd_dq: by_rows(&dq), dc_dqd: by_rows(&dqd) }
}
