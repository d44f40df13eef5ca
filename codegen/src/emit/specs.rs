//! The kernels to emit: each function's name, documentation, parameters and
//! output slots, over the recorded expression graph.

use super::ident_text;
use crate::algo;
use crate::linalg::Vec3;
use crate::model::{EDGE_NAMES, GRAVITY, LEGS, NV};
use crate::robot::Robot;
use crate::sym::{Expr, Graph};
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// An output slot of a kernel, assigned an expression.
#[derive(Clone)]
pub(super) struct Output {
    pub(super) target: TokenStream,
    pub(super) expr: Expr,
    /// Matrix outputs: where the target is ([`Cell`]), for stores of two columns at a time.
    pub(super) cell: Option<Cell>,
}

/// An entry of an output matrix: the matrix's expression (`out`, `out.dtau_dq`) as text, row, column.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(super) struct Cell {
    pub(super) matrix: String,
    pub(super) row: usize,
    pub(super) col: usize,
}

/// One function to emit.
pub(super) struct KernelSpec {
    pub(super) name: &'static str,
    pub(super) doc: String,
    pub(super) params: TokenStream,
    /// The parameter names, to pass them on.
    pub(super) args: TokenStream,
    pub(super) outputs: Vec<Output>,
}

/// The recorded outputs of the kernels for optimal control.
pub(super) struct Optimal {
    mass_matrix_inverse: Vec<Vec<Expr>>,
    forward_dynamics: algo::ForwardDynamics<Expr>,
    /// `forward_dynamics`' factors by coordinate (`L`'s rows, `1/D`).
    factors: (Vec<Vec<Expr>>, Vec<Expr>),
    rnea: algo::RneaDerivatives<Expr>,
    contact_force: Vec<Vec<Expr>>,
    stance: algo::StanceMapDerivatives<Expr>,
}

/// Records `M⁻¹`, the forward dynamics and the derivatives, with the new
/// inputs `tau` and `forces` (12 each, leg order), `qdd` (18) and `betadd` (6).
pub(super) fn record_optimal(
    robot: &Robot,
    q: &[Expr],
    qd: &[Expr],
    normals: &[Vec3<Expr>; LEGS],
) -> Optimal {
    let model = &robot.model;
    let names = model.coordinate_names();
    let tau: Vec<Expr> =
        (0..12).map(|i| Graph::input(&format!("tau_{}", ident_text(&names[6 + i])), "tau", &[i])).collect();
    let forces: Vec<Expr> = (0..12)
        .map(|i| {
            let leg = ident_text(&model.legs[i / 3].name);
            Graph::input(&format!("f_{leg}_{}", ["x", "y", "z"][i % 3]), "forces", &[i])
        })
        .collect();
    let qdd: Vec<Expr> =
        (0..NV).map(|i| Graph::input(&format!("qdd_{}", ident_text(&names[i])), "qdd", &[i])).collect();
    let betadd: Vec<Expr> =
        (0..6).map(|i| Graph::input(&format!("betadd_{}", ident_text(&names[i])), "betadd", &[i])).collect();
    let mass_matrix_inverse = algo::mass_matrix_inverse(model, q);
    let forward_dynamics = algo::forward_dynamics(model, q, qd, &tau, &forces, normals);
    // Recorded here: the zeros off the pattern are nodes of this graph too.
    let (lower, inv_diagonal) = forward_dynamics.factor.by_coordinate();
    Optimal {
        mass_matrix_inverse,
        forward_dynamics,
        factors: (lower.iter().map(|r| r.to_vec()).collect(), inv_diagonal),
        rnea: algo::analytic_rnea_derivatives(model, q, qd, &qdd, GRAVITY),
        contact_force: algo::contact_force_derivatives(model, q, &forces, normals),
        stance: algo::stance_map_derivatives(model, q, qd, &betadd, normals),
    }
}

/// `out[i][j] = rows[i][j]` for every entry.
fn matrix_outputs(prefix: TokenStream, rows: &[Vec<Expr>]) -> Vec<Output> {
    rows.iter()
        .enumerate()
        .flat_map(|(i, row)| {
            let prefix = prefix.clone();
            row.iter().enumerate().map(move |(j, &e)| {
                let (i, j) = (Literal::usize_unsuffixed(i), Literal::usize_unsuffixed(j));
                Output { target: quote!(#prefix[#i][#j]), expr: e, cell: None }
            })
        })
        .collect()
}

/// [`matrix_outputs`] with each entry's [`Cell`], so that the emitter may store
/// lane values two columns at a time (`M⁻¹`; in the other kernels for optimal
/// control the paired stores measured no faster).
fn paired_matrix_outputs(prefix: TokenStream, rows: &[Vec<Expr>]) -> Vec<Output> {
    let matrix = prefix.to_string();
    let width = rows.first().map_or(0, Vec::len);
    let mut outputs = matrix_outputs(prefix, rows);
    for (k, o) in outputs.iter_mut().enumerate() {
        o.cell = Some(Cell { matrix: matrix.clone(), row: k / width, col: k % width });
    }
    outputs
}

/// `out[i] = v[i]` for every entry.
fn vector_outputs(prefix: TokenStream, v: &[Expr]) -> Vec<Output> {
    v.iter()
        .enumerate()
        .map(|(i, &e)| {
            let i = Literal::usize_unsuffixed(i);
            Output { target: quote!(#prefix[#i]), expr: e, cell: None }
        })
        .collect()
}

pub(super) fn optimal_specs(o: &Optimal) -> Vec<KernelSpec> {
    let q_param = quote!(q: &[f64; 18]);
    let qd_param = quote!(qd: &[f64; 18]);
    let n_param = quote!(normals: &[[f64; 3]; 4]);
    let load = quote!(tau: &[f64; 12], forces: &[f64; 12]);
    let r = &o.rnea;
    let (fd, (lower, inv_diagonal)) = (&o.forward_dynamics, &o.factors);
    vec![
        KernelSpec {
            name: "mass_matrix_inverse",
            doc: "`M(q)⁻¹` (18×18), from the sparse `LᵀDL` factors of `M`.".into(),
            params: quote!(#q_param, out: &mut [[f64; 18]; 18]),
            args: quote!(q, out),
            outputs: paired_matrix_outputs(quote!(out), &o.mass_matrix_inverse),
        },
        KernelSpec {
            name: "forward_dynamics",
            doc: "Forward dynamics `q̈` (18) from `M q̈ + V + G = [0₆; τ] + Jᵀ F`: joint torques `tau` (12, N·m), contact forces `forces` (12, N, world, leg order).".into(),
            params: quote!(#q_param, #qd_param, #load, #n_param, out: &mut [f64; 18]),
            args: quote!(q, qd, tau, forces, normals, out),
            outputs: vector_outputs(quote!(out), &o.forward_dynamics.qdd),
        },
        KernelSpec {
            name: "forward_dynamics_parts",
            doc: "`forward_dynamics`' `q̈` (18) with what its derivatives share with it: the factors of `M = Lᵀ D L` by coordinate (`L` between each coordinate and its ancestors, `1/D`), the contact Jacobians `J` (12×18) and `∂(Jᵀ F)/∂q` (18×18).".into(),
            params: quote!(#q_param, #qd_param, #load, #n_param, out: &mut pushrec_codegen::ForwardDynamicsParts),
            args: quote!(q, qd, tau, forces, normals, out),
            outputs: [
                vector_outputs(quote!(out.qdd), &fd.qdd),
                matrix_outputs(quote!(out.lower), lower),
                vector_outputs(quote!(out.inv_diagonal), inv_diagonal),
                matrix_outputs(quote!(out.foot_jacobian), &fd.foot_jacobian),
                matrix_outputs(quote!(out.contact_force_derivatives), &o.contact_force),
            ]
            .concat(),
        },
        KernelSpec {
            name: "rnea_derivatives",
            doc: "Inverse dynamics `τ(q, q̇, q̈)` (18) with `∂τ/∂q` and `∂τ/∂q̇` (18×18), by Carpentier and Mansard's analytic derivatives.".into(),
            params: quote!(#q_param, #qd_param, qdd: &[f64; 18], out: &mut pushrec_codegen::RneaDerivativeOutputs),
            args: quote!(q, qd, qdd, out),
            outputs: [
                vector_outputs(quote!(out.tau), &r.tau),
                matrix_outputs(quote!(out.dtau_dq), &r.dtau_dq),
                matrix_outputs(quote!(out.dtau_dqd), &r.dtau_dqd),
            ]
            .concat(),
        },
        KernelSpec {
            name: "contact_force_derivatives",
            doc: "`∂(Jᵀ F)/∂q` (18×18) for contact forces `forces` (12, N, world, leg order) held fixed in the world.".into(),
            params: quote!(#q_param, forces: &[f64; 12], #n_param, out: &mut [[f64; 18]; 18]),
            args: quote!(q, forces, normals, out),
            outputs: matrix_outputs(quote!(out), &o.contact_force),
        },
        KernelSpec {
            name: "stance_map_derivatives",
            doc: "All four feet held: `q̈ = S β̈ + c` (18) for base accelerations `betadd` (6), `∂(S β̈ + c)/∂q` with `β̈` held and `∂c/∂q̇` (18×18 each), the ground normals fixed.".into(),
            params: quote!(#q_param, #qd_param, betadd: &[f64; 6], #n_param, out: &mut pushrec_codegen::StanceMapDerivativeOutputs),
            args: quote!(q, qd, betadd, normals, out),
            outputs: [
                vector_outputs(quote!(out.qdd), &o.stance.qdd),
                matrix_outputs(quote!(out.dqdd_dq), &o.stance.dqdd_dq),
                matrix_outputs(quote!(out.dc_dqd), &o.stance.dc_dqd),
            ]
            .concat(),
        },
    ]
}

pub(super) fn kernel_specs(d: &algo::Dynamics<Expr>) -> Vec<KernelSpec> {
    let q_param = quote!(q: &[f64; 18]);
    let qd_param = quote!(qd: &[f64; 18]);
    let n_param = quote!(normals: &[[f64; 3]; 4]);
    let matrix = |prefix: TokenStream, rows: &[Vec<Expr>]| -> Vec<Output> {
        rows.iter()
            .enumerate()
            .flat_map(|(i, row)| {
                let prefix = prefix.clone();
                row.iter().enumerate().map(move |(j, &e)| {
                    let (i, j) = (Literal::usize_unsuffixed(i), Literal::usize_unsuffixed(j));
                    Output { target: quote!(#prefix[#i][#j]), expr: e, cell: None }
                })
            })
            .collect()
    };
    let vector = |prefix: TokenStream, v: &[Expr]| -> Vec<Output> {
        v.iter()
            .enumerate()
            .map(|(i, &e)| {
                let i = Literal::usize_unsuffixed(i);
                Output { target: quote!(#prefix[#i]), expr: e, cell: None }
            })
            .collect()
    };
    let feet: Vec<Vec<Expr>> = d.feet.iter().map(|f| f.0.to_vec()).collect();
    let s_rows: Vec<Vec<Expr>> = d.stance_map.iter().map(|r| r.to_vec()).collect();
    let gain_rows: Vec<Vec<Expr>> = d.edge_gain.iter().map(|r| r.to_vec()).collect();
    let wrench_rows: Vec<Vec<Expr>> = d.wrench_gain.iter().map(|r| r.to_vec()).collect();
    let all_outputs = [
        matrix(quote!(out.mass_matrix), &d.mass_matrix),
        vector(quote!(out.coriolis), &d.coriolis),
        vector(quote!(out.gravity), &d.gravity),
        matrix(quote!(out.feet), &feet),
        matrix(quote!(out.foot_jacobian), &d.foot_jacobian),
        vector(quote!(out.foot_bias), &d.foot_bias),
        matrix(quote!(out.stance_map), &s_rows),
        vector(quote!(out.stance_offset), &d.stance_offset),
        matrix(quote!(out.edge_gain), &gain_rows),
        vector(quote!(out.edge_offset), &d.edge_offset),
        matrix(quote!(out.wrench_gain), &wrench_rows),
        vector(quote!(out.wrench_offset), &d.wrench_offset),
    ]
    .concat();
    let edges = EDGE_NAMES.join(", ");
    vec![
        KernelSpec {
            name: "mass_matrix",
            doc: "Mass matrix `M(q)` (18×18) in the conventions' coordinates.".into(),
            params: quote!(#q_param, out: &mut [[f64; 18]; 18]),
            args: quote!(q, out),
            outputs: matrix(quote!(out), &d.mass_matrix),
        },
        KernelSpec {
            name: "coriolis",
            doc: "Coriolis and centrifugal terms `V(q, q̇) = C q̇` (18), gravity excluded.".into(),
            params: quote!(#q_param, #qd_param, out: &mut [f64; 18]),
            args: quote!(q, qd, out),
            outputs: vector(quote!(out), &d.coriolis),
        },
        KernelSpec {
            name: "gravity",
            doc: "Gravity terms `G(q)` (18) for g = (0, 0, −9.81) m/s².".into(),
            params: quote!(#q_param, out: &mut [f64; 18]),
            args: quote!(q, out),
            outputs: vector(quote!(out), &d.gravity),
        },
        KernelSpec {
            name: "feet",
            doc: "Foot contact points in the world frame (m), leg order, for the ground normals `normals` (unit, world).".into(),
            params: quote!(#q_param, #n_param, out: &mut [[f64; 3]; 4]),
            args: quote!(q, normals, out),
            outputs: matrix(quote!(out), &feet),
        },
        KernelSpec {
            name: "foot_jacobian",
            doc: "Contact Jacobians `J` (12×18): world velocity of each foot's material contact point (`J_v + r [n]× J_ω`).".into(),
            params: quote!(#q_param, #n_param, out: &mut [[f64; 18]; 12]),
            args: quote!(q, normals, out),
            outputs: matrix(quote!(out), &d.foot_jacobian),
        },
        KernelSpec {
            name: "foot_bias",
            doc: "`J̇ q̇` (12, m/s², world) of the contact Jacobians, the ground normals held fixed.".into(),
            params: quote!(#q_param, #qd_param, #n_param, out: &mut [f64; 12]),
            args: quote!(q, qd, normals, out),
            outputs: vector(quote!(out), &d.foot_bias),
        },
        KernelSpec {
            name: "stance_map",
            doc: "Stance map `S` (18×6) and offset `c` (18): `q̈ = S β̈ + c` with all feet held.".into(),
            params: quote!(#q_param, #qd_param, #n_param, s: &mut [[f64; 6]; 18], c: &mut [f64; 18]),
            args: quote!(q, qd, normals, s, c),
            outputs: [matrix(quote!(s), &s_rows), vector(quote!(c), &d.stance_offset)].concat(),
        },
        KernelSpec {
            name: "edge_rows",
            doc: format!(
                "Edge-moment rows `L¹` (4×6) and `L²` (4, N·m), edges {edges}: `M_e = L¹_e β̈ + L²_e`."
            ),
            params: quote!(#q_param, #qd_param, #n_param, gain: &mut [[f64; 6]; 4], offset: &mut [f64; 4]),
            args: quote!(q, qd, normals, gain, offset),
            outputs: [matrix(quote!(gain), &gain_rows), vector(quote!(offset), &d.edge_offset)].concat(),
        },
        KernelSpec {
            name: "all",
            doc: "Every kernel at once, sharing the kinematics between them.".into(),
            params: quote!(#q_param, #qd_param, #n_param, out: &mut pushrec_codegen::KernelOutputs),
            args: quote!(q, qd, normals, out),
            outputs: all_outputs,
        },
    ]
}
