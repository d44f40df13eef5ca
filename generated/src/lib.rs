//! # pushrec-generated
//!
//! The dynamics kernels of the configured robot, generated at build time by
//! `pushrec-codegen` from `PUSHREC_ROBOT` (default
//! `robots/starleth18/robot.toml`). The source is written to
//! `target/<profile>/build/pushrec-generated-*/out/kernels.rs`; print it with
//! `pushrec codegen --print`.
//!
//! Every kernel is straight-line code: no loops over links, no heap
//! allocation. [`Generated`] exposes them through [`Kernels`].

#![allow(clippy::all, clippy::pedantic, unused_parens)]

pub use pushrec_codegen::{
    FdDerivativeOutputs, ForwardDynamicsParts, KernelCost, KernelOutputs, Kernels, LegVector, Normals,
    RneaDerivativeOutputs, StanceMapDerivativeOutputs, FLAT_GROUND,
};

/// The generated functions and robot constants.
pub mod kernels {
    include!(concat!(env!("OUT_DIR"), "/kernels.rs"));
}

/// The generated source, for `pushrec codegen --print`.
pub const SOURCE: &str = include_str!(concat!(env!("OUT_DIR"), "/kernels.rs"));

/// The robot the kernels were generated from, read from the robot.toml and
/// URDF texts embedded in the binary (so it works wherever the binary runs).
#[cfg(feature = "load")]
pub fn built_robot() -> Result<pushrec_codegen::Robot, pushrec_codegen::RobotError> {
    use std::path::Path;
    pushrec_codegen::Robot::from_texts(
        kernels::ROBOT_TOML,
        Path::new(kernels::ROBOT_TOML_PATH),
        kernels::URDF,
        Path::new(kernels::URDF_PATH),
    )
}

/// The generated kernels as a [`Kernels`] implementation (zero-sized).
#[derive(Clone, Copy, Debug, Default)]
pub struct Generated;

impl Kernels for Generated {
    #[inline]
    fn mass_matrix(&self, q: &[f64; 18], out: &mut [[f64; 18]; 18]) {
        kernels::mass_matrix(q, out)
    }
    #[inline]
    fn coriolis(&self, q: &[f64; 18], qd: &[f64; 18], out: &mut [f64; 18]) {
        kernels::coriolis(q, qd, out)
    }
    #[inline]
    fn gravity(&self, q: &[f64; 18], out: &mut [f64; 18]) {
        kernels::gravity(q, out)
    }
    #[inline]
    fn feet(&self, q: &[f64; 18], normals: &Normals, out: &mut [[f64; 3]; 4]) {
        kernels::feet(q, normals, out)
    }
    #[inline]
    fn foot_jacobian(&self, q: &[f64; 18], normals: &Normals, out: &mut [[f64; 18]; 12]) {
        kernels::foot_jacobian(q, normals, out)
    }
    #[inline]
    fn foot_bias(&self, q: &[f64; 18], qd: &[f64; 18], normals: &Normals, out: &mut [f64; 12]) {
        kernels::foot_bias(q, qd, normals, out)
    }
    #[inline]
    fn stance_map(
        &self,
        q: &[f64; 18],
        qd: &[f64; 18],
        normals: &Normals,
        s: &mut [[f64; 6]; 18],
        c: &mut [f64; 18],
    ) {
        kernels::stance_map(q, qd, normals, s, c)
    }
    #[inline]
    fn edge_rows(
        &self,
        q: &[f64; 18],
        qd: &[f64; 18],
        normals: &Normals,
        gain: &mut [[f64; 6]; 4],
        offset: &mut [f64; 4],
    ) {
        kernels::edge_rows(q, qd, normals, gain, offset)
    }
    #[inline]
    fn all(&self, q: &[f64; 18], qd: &[f64; 18], normals: &Normals, out: &mut KernelOutputs) {
        kernels::all(q, qd, normals, out)
    }
    #[inline]
    fn mass_matrix_inverse(&self, q: &[f64; 18], out: &mut [[f64; 18]; 18]) {
        kernels::mass_matrix_inverse(q, out)
    }
    #[inline]
    fn forward_dynamics(
        &self,
        q: &[f64; 18],
        qd: &[f64; 18],
        tau: &LegVector,
        forces: &LegVector,
        normals: &Normals,
        out: &mut [f64; 18],
    ) {
        kernels::forward_dynamics(q, qd, tau, forces, normals, out)
    }
    #[inline]
    fn forward_dynamics_parts(
        &self,
        q: &[f64; 18],
        qd: &[f64; 18],
        tau: &LegVector,
        forces: &LegVector,
        normals: &Normals,
        out: &mut ForwardDynamicsParts,
    ) {
        kernels::forward_dynamics_parts(q, qd, tau, forces, normals, out)
    }
    #[inline]
    fn rnea_derivatives(
        &self,
        q: &[f64; 18],
        qd: &[f64; 18],
        qdd: &[f64; 18],
        out: &mut RneaDerivativeOutputs,
    ) {
        kernels::rnea_derivatives(q, qd, qdd, out)
    }
    #[inline]
    fn contact_force_derivatives(
        &self,
        q: &[f64; 18],
        forces: &LegVector,
        normals: &Normals,
        out: &mut [[f64; 18]; 18],
    ) {
        kernels::contact_force_derivatives(q, forces, normals, out)
    }
    #[inline]
    fn stance_map_derivatives(
        &self,
        q: &[f64; 18],
        qd: &[f64; 18],
        betadd: &[f64; 6],
        normals: &Normals,
        out: &mut StanceMapDerivativeOutputs,
    ) {
        kernels::stance_map_derivatives(q, qd, betadd, normals, out)
    }
}
