//! The three QP backends (dense Goldfarb–Idnani, Clarabel, quadprog) on the
//! controller's own problems: the 6-variable QP of the `paper` law and the
//! 12-variable QP of the `optimal` law (tiny force regularisation, pyramid
//! corners on the circular cone, nearly parallel rows), built with the
//! controller's row writer from the states of a pushed case A run.

#[path = "../../qp/tests/common/mod.rs"]
mod common;

use common::{kkt_error, quadprog_solve};
use nalgebra::SMatrix;
use pushrec::scenario::Scenario;
use pushrec_codegen::stance::{StanceRows, StanceSet};
use pushrec_codegen::{KernelOutputs, Kernels, FLAT_GROUND};
use pushrec_control::limits::LimitRowData;
use pushrec_control::qp_rows::{write_cost, write_rows, RowData, RowGroups, ROWS};
use pushrec_control::reduced::{Affine12, Reduced};
use pushrec_control::{pd_law, ControllerSettings, TickInput, TorqueLaw};
use pushrec_generated::Generated;
use pushrec_qp::{ClarabelQp, ClarabelQpSettings, DenseQp, DenseQpSettings, QpProblem, QpSolver, QpStatus};

/// Tick inputs of a pushed case A run (push 0.5–0.6 s), every 5th tick.
fn pushed_states(law: TorqueLaw) -> (Scenario, ControllerSettings, Vec<TickInput>) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/case_a.toml");
    let mut s = Scenario::load(std::path::Path::new(path)).expect("case A loads");
    s.duration = 1.2;
    s.control.torque_law = law;
    let robot = pushrec_generated::built_robot().expect("robot");
    let run = pushrec::run::simulate(&s, &robot, &mut |_| {}).expect("run");
    let inputs = pushrec::run::replay_inputs(&s, &run).into_iter().step_by(5).collect();
    let settings = s.controller_settings(&robot).expect("limits");
    (s, settings, inputs)
}

/// Widens a 6-variable force or torque map to `N` variables.
fn widen<const N: usize>(map: &Affine12<6>) -> Affine12<N> {
    let mut gain = SMatrix::<f64, 12, N>::zeros();
    gain.fixed_columns_mut::<6>(0).copy_from(&map.gain);
    Affine12 { gain, offset: map.offset }
}

/// The full QP (all row groups) the controller builds for `input`.
fn problem<const N: usize>(settings: &ControllerSettings, input: &TickInput) -> QpProblem<N, ROWS> {
    let mut k = Box::<KernelOutputs>::default();
    Generated.all(&input.q, &input.qd, &FLAT_GROUND, &mut k);
    let reduced = Reduced::new(&k);
    let min_norm = reduced.min_norm_forces().expect("support");
    let (forces, torques): (Affine12<N>, Affine12<N>) = if N == 12 {
        let basis = reduced.internal_force_basis::<6>().expect("basis");
        let mut forces = widen::<N>(&min_norm);
        forces.gain.fixed_columns_mut::<6>(6).copy_from(&basis);
        let torques = reduced.torques_realising(&forces);
        (forces, torques)
    } else {
        let torques = reduced.torques(settings.torque_law, &min_norm).expect("torques");
        (widen(&min_norm), widen(&torques))
    };
    let mut limit_rows = LimitRowData::off();
    let stance = StanceRows::new(&k, StanceSet::ALL);
    settings.limits.write(&stance, &input.q, &input.qd, &mut limit_rows);
    let data = RowData {
        beta: 6,
        stance: [true; 4],
        edges: (&stance.edge_gain, &stance.edge_offset),
        edge_count: 4,
        equality: None,
        min_edge_moment: settings.min_edge_moment,
        forces: &forces,
        frames: &input.contact_frames,
        mu_pyramid: settings.mu / std::f64::consts::SQRT_2,
        normal_force_range: [[settings.min_normal_force, f64::INFINITY]; 4],
        limits: &limit_rows,
        torques: &torques,
        torque_limits: &settings.torque_limits,
    };
    let mut p = QpProblem::<N, ROWS>::zeroed();
    write_cost(&mut p, &settings.weights, &pd_law(settings, input), settings.force_regularization, 6);
    write_rows(&mut p, &data, RowGroups { stability: true, friction: true, torque: true });
    p
}

/// Largest violation of an enabled row, in the row's units.
fn max_violation<const N: usize>(p: &QpProblem<N, ROWS>, x: &[f64; N]) -> f64 {
    (0..ROWS).filter(|&i| p.is_row_enabled(i)).map(|i| (-p.residual(i, x)).max(0.0)).fold(0.0, f64::max)
}

#[derive(Default, Debug)]
struct Worst {
    problems: usize,
    acc_diff_clarabel: f64,
    acc_diff_quadprog: f64,
    objective_gap: f64,
    violation: f64,
    kkt_dense: f64,
    most_active: usize,
}

/// Solves every problem with the three backends and compares β̈, the objective and feasibility.
fn compare<const N: usize>(law: TorqueLaw) -> Worst {
    let (_, settings, inputs) = pushed_states(law);
    let mut dense =
        DenseQp::<N, ROWS>::new(DenseQpSettings { warm_start: false, ..DenseQpSettings::default() });
    let mut clarabel =
        ClarabelQp::<N, ROWS>::new(ClarabelQpSettings { tolerance: 1e-12, ..ClarabelQpSettings::default() });
    let mut worst = Worst::default();
    for (case, input) in inputs.iter().enumerate() {
        let p = problem::<N>(&settings, input);
        let (mut xd, mut xc) = ([0.0; N], [0.0; N]);
        let info = dense.solve(&p, &mut xd);
        if info.status == QpStatus::Infeasible {
            // The controller falls back here; Clarabel and quadprog must agree it is infeasible.
            assert_ne!(
                clarabel.solve(&p, &mut xc).status,
                QpStatus::Solved,
                "{law:?} case {case}: Clarabel solved it"
            );
            assert!(quadprog_solve(&p).is_none(), "{law:?} case {case}: quadprog solved it");
            continue;
        }
        assert_eq!(info.status, QpStatus::Solved, "{law:?} case {case}");
        worst.problems += 1;
        worst.most_active = worst.most_active.max(info.active_set_size);
        worst.kkt_dense = worst.kkt_dense.max(kkt_error(&p, &xd, dense.multipliers()));
        assert_eq!(clarabel.solve(&p, &mut xc).status, QpStatus::Solved, "{law:?} case {case}: Clarabel");
        let xq: [f64; N] = quadprog_solve(&p)
            .unwrap_or_else(|| panic!("{law:?} case {case}: quadprog failed on a problem dense solved"))
            .try_into()
            .expect("N values");
        let acc_diff = |x: &[f64; N]| (0..6).map(|i| (x[i] - xd[i]).abs()).fold(0.0, f64::max);
        worst.acc_diff_clarabel = worst.acc_diff_clarabel.max(acc_diff(&xc));
        worst.acc_diff_quadprog = worst.acc_diff_quadprog.max(acc_diff(&xq));
        let best = p.objective(&xd);
        for x in [&xc, &xq] {
            worst.objective_gap = worst.objective_gap.max((p.objective(x) - best).abs() / (1.0 + best.abs()));
        }
        for x in [&xd, &xc, &xq] {
            worst.violation = worst.violation.max(max_violation(&p, x));
        }
    }
    println!("{law:?} (N = {N}): {worst:?}");
    assert!(worst.problems > 150, "{law:?}: only {} problems were solved", worst.problems);
    worst
}

#[test]
fn backends_agree_on_the_paper_laws_problems() {
    let w = compare::<6>(TorqueLaw::Paper);
    assert!(w.acc_diff_clarabel < 1e-6 && w.acc_diff_quadprog < 1e-6, "{w:?}");
    assert!(w.objective_gap < 1e-9 && w.violation < 1e-6 && w.kkt_dense < 1e-9, "{w:?}");
}

#[test]
fn backends_agree_on_the_optimal_laws_problems() {
    let w = compare::<12>(TorqueLaw::Optimal);
    // β̈ is what the controller applies; the internal forces are weighted by only 1e-6.
    assert!(w.acc_diff_clarabel < 1e-5 && w.acc_diff_quadprog < 1e-5, "{w:?}");
    assert!(w.objective_gap < 1e-8 && w.violation < 1e-6 && w.kkt_dense < 1e-8, "{w:?}");
    assert!(w.most_active >= 4, "the problems should have active rows: {w:?}");
}
