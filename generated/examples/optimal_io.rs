//! The kernels for optimal control on states read from stdin, for the Python
//! checks against Pinocchio (`verify/test_optimal_control.py`).
//!
//! Each input line holds 78 numbers: `q[18] qd[18] qdd[18] tau[12] forces[12]`
//! (project coordinates, SI units, forces in the world frame at the contact
//! points, level ground). Each output line holds, in this order: `M⁻¹` (324,
//! row-major), `forward_dynamics` (18), `rnea_derivatives`' τ (18), `∂τ/∂q`
//! (324), `∂τ/∂q̇` (324), then `forward_dynamics_derivatives`' `q̈` (18),
//! `∂q̈/∂q` (324), `∂q̈/∂q̇` (324), `∂q̈/∂τ` (216), `∂q̈/∂F` (216), each number
//! in Rust's shortest round-trip form.
//!
//!     cargo run --release -p pushrec-generated --example optimal_io [-- --generic] < states.txt
//!
//! `--generic` evaluates the generic `f64` reference instead of the generated kernels.

use pushrec_codegen::reference::GenericKernels;
use pushrec_codegen::{FdDerivativeOutputs, Kernels, RneaDerivativeOutputs, FLAT_GROUND};
use pushrec_generated::{kernels, Generated};
use std::io::{BufRead, Write};
use std::path::Path;

fn main() {
    let generic = std::env::args().any(|a| a == "--generic");
    let reference;
    let kernels: &dyn Kernels = if generic {
        let robot = pushrec_codegen::Robot::from_texts(
            kernels::ROBOT_TOML,
            Path::new(kernels::ROBOT_TOML_PATH),
            kernels::URDF,
            Path::new(kernels::URDF_PATH),
        )
        .expect("the robot the kernels were generated from loads");
        reference = GenericKernels::new(&robot);
        &reference
    } else {
        &Generated
    };
    let stdin = std::io::stdin();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let mut rnea = Box::<RneaDerivativeOutputs>::default();
    let mut fd = Box::<FdDerivativeOutputs>::default();
    for (n, line) in stdin.lock().lines().enumerate() {
        let line = line.expect("stdin is readable");
        if line.trim().is_empty() {
            continue;
        }
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|x| x.parse().unwrap_or_else(|_| panic!("line {}: not a number: {x}", n + 1)))
            .collect();
        assert_eq!(v.len(), 78, "line {}: 78 numbers expected", n + 1);
        let part = |a: usize, b: usize| &v[a..b];
        let (q, qd, qdd): ([f64; 18], [f64; 18], [f64; 18]) = (
            part(0, 18).try_into().unwrap(),
            part(18, 36).try_into().unwrap(),
            part(36, 54).try_into().unwrap(),
        );
        let (tau, forces): ([f64; 12], [f64; 12]) =
            (part(54, 66).try_into().unwrap(), part(66, 78).try_into().unwrap());
        let mut inverse = [[0.0; 18]; 18];
        kernels.mass_matrix_inverse(&q, &mut inverse);
        let mut qdd_fd = [0.0; 18];
        kernels.forward_dynamics(&q, &qd, &tau, &forces, &FLAT_GROUND, &mut qdd_fd);
        kernels.rnea_derivatives(&q, &qd, &qdd, &mut rnea);
        kernels.forward_dynamics_derivatives(&q, &qd, &tau, &forces, &FLAT_GROUND, &mut fd);
        let values = inverse
            .iter()
            .flatten()
            .chain(&qdd_fd)
            .chain(&rnea.tau)
            .chain(rnea.dtau_dq.iter().flatten())
            .chain(rnea.dtau_dqd.iter().flatten())
            .chain(&fd.qdd)
            .chain(fd.dqdd_dq.iter().flatten())
            .chain(fd.dqdd_dqd.iter().flatten())
            .chain(fd.dqdd_dtau.iter().flatten())
            .chain(fd.dqdd_dforces.iter().flatten());
        let text: Vec<String> = values.map(|x| format!("{x:?}")).collect();
        writeln!(out, "{}", text.join(" ")).expect("stdout is writable");
    }
}
