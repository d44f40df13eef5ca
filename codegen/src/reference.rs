//! The generic `f64` reference: the same algorithms the kernels are generated
//! from, run numerically over the model (they allocate; use them to check and
//! to compare, not in a control loop).

use crate::algo::{self, Dynamics};
use crate::kernels::{
    FdDerivativeOutputs, ForwardDynamicsParts, KernelOutputs, Kernels, LegVector, Normals,
    RneaDerivativeOutputs, StanceMapDerivativeOutputs, State,
};
use crate::linalg::Vec3;
use crate::model::{Model, GRAVITY, NV};
use crate::robot::Robot;

/// Kernels evaluated by the generic algorithms on a loaded [`Robot`].
#[derive(Clone, Debug)]
pub struct GenericKernels {
    /// The model the algorithms run on.
    pub model: Model,
}

impl GenericKernels {
    /// The reference for `robot`.
    pub fn new(robot: &Robot) -> Self {
        GenericKernels { model: robot.model.clone() }
    }

    fn dynamics(&self, q: &State, qd: &State, normals: &Normals) -> Dynamics<f64> {
        algo::dynamics(&self.model, q, qd, &vectors(normals))
    }
}

fn vectors(normals: &Normals) -> [Vec3<f64>; 4] {
    normals.map(Vec3)
}

fn copy_rows<const C: usize>(rows: &[Vec<f64>], out: &mut [[f64; C]]) {
    for (dst, src) in out.iter_mut().zip(rows) {
        dst.copy_from_slice(&src[..C]);
    }
}

impl Kernels for GenericKernels {
    fn mass_matrix(&self, q: &State, out: &mut [[f64; NV]; NV]) {
        copy_rows(&algo::crba(&self.model, &algo::forward_kinematics(&self.model, q)), out);
    }
    fn coriolis(&self, q: &State, qd: &State, out: &mut [f64; NV]) {
        let kin = algo::forward_kinematics(&self.model, q);
        out.copy_from_slice(&algo::rnea(&self.model, &kin, qd, &[0.0; NV], [0.0; 3]));
    }
    fn gravity(&self, q: &State, out: &mut [f64; NV]) {
        let kin = algo::forward_kinematics(&self.model, q);
        out.copy_from_slice(&algo::rnea(&self.model, &kin, &[0.0; NV], &[0.0; NV], GRAVITY));
    }
    fn feet(&self, q: &State, normals: &Normals, out: &mut [[f64; 3]; 4]) {
        let kin = algo::forward_kinematics(&self.model, q);
        for ((dst, foot), n) in out.iter_mut().zip(&self.model.feet).zip(vectors(normals)) {
            *dst = algo::contact_point(&kin, foot, &n).0;
        }
    }
    fn foot_jacobian(&self, q: &State, normals: &Normals, out: &mut [[f64; NV]; 12]) {
        let kin = algo::forward_kinematics(&self.model, q);
        for ((l, foot), n) in self.model.feet.iter().enumerate().zip(vectors(normals)) {
            copy_rows(&algo::contact_jacobian(&self.model, &kin, foot, &n), &mut out[3 * l..3 * l + 3]);
        }
    }
    fn foot_bias(&self, q: &State, qd: &State, normals: &Normals, out: &mut [f64; 12]) {
        let kin = algo::forward_kinematics(&self.model, q);
        out.copy_from_slice(&algo::foot_bias(&self.model, &kin, qd, &vectors(normals)));
    }
    fn stance_map(
        &self,
        q: &State,
        qd: &State,
        normals: &Normals,
        s: &mut [[f64; 6]; NV],
        c: &mut [f64; NV],
    ) {
        let mut jac = [[0.0; NV]; 12];
        let mut bias = [0.0; 12];
        self.foot_jacobian(q, normals, &mut jac);
        self.foot_bias(q, qd, normals, &mut bias);
        let rows: Vec<Vec<f64>> = jac.iter().map(|r| r.to_vec()).collect();
        let (map, offset) = algo::stance_map(&rows, &bias);
        s.copy_from_slice(&map);
        c.copy_from_slice(&offset);
    }
    fn edge_rows(
        &self,
        q: &State,
        qd: &State,
        normals: &Normals,
        gain: &mut [[f64; 6]; 4],
        offset: &mut [f64; 4],
    ) {
        let d = self.dynamics(q, qd, normals);
        *gain = d.edge_gain;
        *offset = d.edge_offset;
    }
    fn all(&self, q: &State, qd: &State, normals: &Normals, out: &mut KernelOutputs) {
        let d = self.dynamics(q, qd, normals);
        copy_rows(&d.mass_matrix, &mut out.mass_matrix);
        out.coriolis.copy_from_slice(&d.coriolis);
        out.gravity.copy_from_slice(&d.gravity);
        out.feet = d.feet.map(|f| f.0);
        copy_rows(&d.foot_jacobian, &mut out.foot_jacobian);
        out.foot_bias.copy_from_slice(&d.foot_bias);
        out.stance_map.copy_from_slice(&d.stance_map);
        out.stance_offset.copy_from_slice(&d.stance_offset);
        out.edge_gain = d.edge_gain;
        out.edge_offset = d.edge_offset;
        out.wrench_gain = d.wrench_gain;
        out.wrench_offset = d.wrench_offset;
    }
    fn mass_matrix_inverse(&self, q: &State, out: &mut [[f64; NV]; NV]) {
        copy_rows(&algo::mass_matrix_inverse(&self.model, q), out);
    }
    fn forward_dynamics(
        &self,
        q: &State,
        qd: &State,
        tau: &LegVector,
        forces: &LegVector,
        normals: &Normals,
        out: &mut State,
    ) {
        let fd = algo::forward_dynamics(&self.model, q, qd, tau, forces, &vectors(normals));
        out.copy_from_slice(&fd.qdd);
    }
    fn forward_dynamics_parts(
        &self,
        q: &State,
        qd: &State,
        tau: &LegVector,
        forces: &LegVector,
        normals: &Normals,
        out: &mut ForwardDynamicsParts,
    ) {
        let fd = algo::forward_dynamics(&self.model, q, qd, tau, forces, &vectors(normals));
        let (lower, inv_diagonal) = fd.factor.by_coordinate();
        out.qdd.copy_from_slice(&fd.qdd);
        out.lower.copy_from_slice(&lower);
        out.inv_diagonal.copy_from_slice(&inv_diagonal);
        copy_rows(&fd.foot_jacobian, &mut out.foot_jacobian);
        let contact = algo::contact_force_derivatives(&self.model, q, forces, &vectors(normals));
        copy_rows(&contact, &mut out.contact_force_derivatives);
    }
    /// By dual numbers through the RNEA ([`algo::rnea_derivatives`]): a second
    /// derivation, independent of the generated kernel's analytic one.
    fn rnea_derivatives(&self, q: &State, qd: &State, qdd: &State, out: &mut RneaDerivativeOutputs) {
        let d = algo::rnea_derivatives(&self.model, q, qd, qdd, GRAVITY);
        out.tau.copy_from_slice(&d.tau);
        copy_rows(&d.dtau_dq, &mut out.dtau_dq);
        copy_rows(&d.dtau_dqd, &mut out.dtau_dqd);
    }
    fn contact_force_derivatives(
        &self,
        q: &State,
        forces: &LegVector,
        normals: &Normals,
        out: &mut [[f64; NV]; NV],
    ) {
        copy_rows(&algo::contact_force_derivatives(&self.model, q, forces, &vectors(normals)), out);
    }
    fn stance_map_derivatives(
        &self,
        q: &State,
        qd: &State,
        betadd: &[f64; 6],
        normals: &Normals,
        out: &mut StanceMapDerivativeOutputs,
    ) {
        let d = algo::stance_map_derivatives(&self.model, q, qd, betadd, &vectors(normals));
        out.qdd.copy_from_slice(&d.qdd);
        copy_rows(&d.dqdd_dq, &mut out.dqdd_dq);
        copy_rows(&d.dc_dqd, &mut out.dc_dqd);
    }
    /// The dual-number algorithm [`algo::forward_dynamics_derivatives`] (one
    /// `LᵀDL` solve per column), not the trait's composition of kernels.
    fn forward_dynamics_derivatives(
        &self,
        q: &State,
        qd: &State,
        tau: &LegVector,
        forces: &LegVector,
        normals: &Normals,
        out: &mut FdDerivativeOutputs,
    ) {
        let d = algo::forward_dynamics_derivatives(&self.model, q, qd, tau, forces, &vectors(normals));
        out.qdd.copy_from_slice(&d.qdd);
        copy_rows(&d.dqdd_dq, &mut out.dqdd_dq);
        copy_rows(&d.dqdd_dqd, &mut out.dqdd_dqd);
        copy_rows(&d.dqdd_dtau, &mut out.dqdd_dtau);
        copy_rows(&d.dqdd_dforces, &mut out.dqdd_dforces);
    }
}
