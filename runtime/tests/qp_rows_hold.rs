//! The rows the controller's QP was given hold on what it applied, checked
//! on closed-loop runs of case A against quantities computed here from the
//! kernel outputs, not from the QP's own matrices: the μ/√2 pyramid in each
//! foot's contact frame (also turned by `pyramid_rotation_deg`),
//! `f_n ≥ f_min`, `|τ| ≤ τ_max`, `L¹β̈ + L² ≥ m_min`, and the equations of
//! motion that tie β̈, the predicted forces and the torques together. The
//! point-mass (`zmp`) rows are checked against a direct moment computation.
//! The position-limit rows: each knee's bend and each joint's distance to
//! its range obey `p̈ ≥ −2ω ṗ − ω² p`, with `p̈` from `q̈ = S β̈ + c` and the
//! knee's straight angle from the leg's forward kinematics.

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Vector3};
use proptest::prelude::*;
use pushrec::scenario::Scenario;
use pushrec_codegen::model::GRAVITY;
use pushrec_codegen::reach::LegReach;
use pushrec_codegen::{KernelOutputs, Robot};
use pushrec_control::{Controller, Fallback, TickInput, TickOutput, TorqueLaw};
use pushrec_generated::Generated;

/// Feasibility tolerance of a solved QP row, in the row's units (N, N·m).
const TOL: f64 = 1e-6;

fn case_a() -> Scenario {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/case_a.toml");
    let mut s = Scenario::load(std::path::Path::new(path)).expect("case A loads");
    s.duration = 1.2;
    s.control.min_edge_moment = 10.0;
    s.control.min_normal_force = 5.0;
    s
}

/// How close each row group came to binding over a run (largest ratio to its limit).
#[derive(Default, Debug)]
struct Worst {
    solved_ticks: usize,
    friction_ratio: f64,
    torque_ratio: f64,
}

/// Runs `s` closed-loop, replays its ticks through a fresh controller and
/// checks every tick where the full QP was solved.
fn check_run(s: &Scenario, frame: Matrix3<f64>) -> Worst {
    let robot = pushrec_generated::built_robot().expect("robot");
    let run = pushrec::run::simulate(s, &robot, &mut |_| {}).expect("run");
    let settings = s.controller_settings(&robot).expect("limits");
    let limits = settings.torque_limits;
    let mut controller = Controller::new(settings, Generated, [0.0; 12]);
    let mut worst = Worst::default();
    for input in pushrec::run::replay_inputs(s, &run) {
        for f in 0..4 {
            assert!((input.contact_frames[f] - frame).amax() < 1e-12, "contact frame {f}");
        }
        let out = controller.tick(&input);
        if out.diagnostics.fallback != Fallback::None || out.diagnostics.error.is_some() {
            continue;
        }
        worst.solved_ticks += 1;
        let k = controller.kernel_outputs();
        check_dynamics(k, &out, s.control.torque_law);
        check_stability(k, &out, s.control.min_edge_moment);
        check_limits(k, &out, &input, s, &robot);
        let mu_n = s.controller_mu() / 2f64.sqrt();
        let ratio = check_friction(&out, &frame, mu_n, s.control.min_normal_force);
        worst.friction_ratio = worst.friction_ratio.max(ratio);
        for (j, (t, limit)) in out.tau.iter().zip(&limits).enumerate() {
            assert!(t.abs() <= limit + TOL, "τ[{j}] = {t} beyond ±{limit}");
            worst.torque_ratio = worst.torque_ratio.max(t.abs() / limit);
        }
    }
    worst
}

/// `M q̈ + V + G = [0; τ] + Jᵀ F` with `q̈ = S β̈ + c`: the base rows for every
/// law (the predicted forces balance the base), all rows for the laws whose
/// torques realise those forces.
fn check_dynamics(k: &KernelOutputs, out: &TickOutput, law: TorqueLaw) {
    let m = SMatrix::<f64, 18, 18>::from_fn(|r, c| k.mass_matrix[r][c]);
    let s = SMatrix::<f64, 18, 6>::from_fn(|r, c| k.stance_map[r][c]);
    let j = SMatrix::<f64, 12, 18>::from_fn(|r, c| k.foot_jacobian[r][c]);
    let acc = SVector::<f64, 6>::from(out.diagnostics.acc_admissible);
    let qdd = s * acc + SVector::<f64, 18>::from(k.stance_offset);
    let f = SVector::<f64, 12>::from_fn(|i, _| out.diagnostics.forces_predicted[i / 3][i % 3]);
    let mut tau = SVector::<f64, 18>::zeros();
    tau.fixed_rows_mut::<12>(6).copy_from(&SVector::<f64, 12>::from(out.tau));
    let residual = m * qdd + SVector::from(k.coriolis) + SVector::from(k.gravity) - tau - j.transpose() * f;
    let rows = if law == TorqueLaw::Paper { 6 } else { 18 };
    let scale = 1.0 + f.amax();
    for r in 0..rows {
        assert!(
            residual[r].abs() < 1e-8 * scale,
            "{law:?}: equation of motion row {r} off by {}",
            residual[r]
        );
    }
}

/// `L¹β̈ + L² ≥ m_min` with the full model's rows, and the diagnostics report those moments.
fn check_stability(k: &KernelOutputs, out: &TickOutput, min_edge_moment: f64) {
    for e in 0..4 {
        let moment: f64 = (0..6).map(|i| k.edge_gain[e][i] * out.diagnostics.acc_admissible[i]).sum::<f64>()
            + k.edge_offset[e];
        assert!(moment >= min_edge_moment - TOL, "edge {e}: moment {moment} < {min_edge_moment}");
        assert!((moment - out.diagnostics.edge_moments[e]).abs() < 1e-9 * (1.0 + moment.abs()));
    }
}

/// The applied β̈ keeps each knee's bend `b` (beyond the least bend of the
/// margin) and each joint's distance to its shrunk URDF range `p` on the
/// barrier `p̈ ≥ −2ω ṗ − ω² p`, with `q̈ = S β̈ + c` from the kernels.
fn check_limits(k: &KernelOutputs, out: &TickOutput, input: &TickInput, s: &Scenario, robot: &Robot) {
    let c = &s.control;
    if !c.reach_rows {
        return;
    }
    let qdd = |i: usize| -> f64 {
        (0..6).map(|j| k.stance_map[i][j] * out.diagnostics.acc_admissible[j]).sum::<f64>()
            + k.stance_offset[i]
    };
    let (w, tol) = (c.limit_rate, 1e-6);
    let holds = |p: f64, pd: f64, pdd: f64| pdd >= -2.0 * w * pd - w * w * p - tol * (1.0 + w * w * p.abs());
    for leg in 0..4 {
        let reach = LegReach::of(&robot.model, leg);
        let i = 8 + 3 * leg;
        let sign = reach.bend_sign(robot.stance[3 * leg + 2]);
        let bend = sign * reach.bend(input.q[i]) - reach.bend_for_margin(c.reach_margin);
        assert!(holds(bend, sign * input.qd[i], sign * qdd(i)), "knee {leg}: bend {bend} rad");
    }
    for (j, range) in robot.joint_ranges.iter().enumerate() {
        let Some([lo, hi]) = *range else { continue };
        let (lo, hi, i) = (lo + c.joint_limit_margin, hi - c.joint_limit_margin, 6 + j);
        assert!(holds(hi - input.q[i], -input.qd[i], -qdd(i)), "joint {j} upper");
        assert!(holds(input.q[i] - lo, input.qd[i], qdd(i)), "joint {j} lower");
    }
}

/// The predicted forces in the contact frame: `|f_t1|, |f_t2| ≤ μ_n f_n` and
/// `f_n ≥ f_min`. Returns the largest `|f_t|/(μ_n f_n)` over the feet.
fn check_friction(out: &TickOutput, frame: &Matrix3<f64>, mu_n: f64, min_normal_force: f64) -> f64 {
    let mut ratio: f64 = 0.0;
    for (foot, f) in out.diagnostics.forces_predicted.iter().enumerate() {
        let local = frame.transpose() * Vector3::from(*f);
        let (t1, t2, n) = (local.x, local.y, local.z);
        assert!(n >= min_normal_force - TOL, "foot {foot}: f_n = {n} < {min_normal_force}");
        assert!(t1.abs() <= mu_n * n + TOL, "foot {foot}: |f_t1| = {} > μ_n f_n = {}", t1.abs(), mu_n * n);
        assert!(t2.abs() <= mu_n * n + TOL, "foot {foot}: |f_t2| = {} > μ_n f_n = {}", t2.abs(), mu_n * n);
        ratio = ratio.max(t1.abs().max(t2.abs()) / (mu_n * n));
    }
    ratio
}

#[test]
fn every_law_keeps_the_rows_it_was_given_on_a_pushed_run() {
    for law in [TorqueLaw::Paper, TorqueLaw::Consistent, TorqueLaw::Optimal] {
        let mut s = case_a();
        s.control.torque_law = law;
        let worst = check_run(&s, Matrix3::identity());
        println!("{law:?}: {worst:?}");
        assert!(worst.solved_ticks > 1000, "{law:?}: only {} ticks solved the full QP", worst.solved_ticks);
        // The push drives the rows to their limits, so the checks above bite.
        assert!(
            worst.friction_ratio > 0.999 || worst.torque_ratio > 0.999,
            "{law:?}: no row bound: {worst:?}"
        );
    }
}

#[test]
fn the_turned_pyramid_holds_in_the_turned_frames() {
    for law in [TorqueLaw::Consistent, TorqueLaw::Optimal] {
        let mut s = case_a();
        s.control.torque_law = law;
        s.control.pyramid_rotation_deg = 30.0;
        let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), 30f64.to_radians());
        let worst = check_run(&s, *turn.matrix());
        println!("{law:?} turned 30°: {worst:?}");
        assert!(worst.solved_ticks > 1000, "{law:?}: only {} ticks solved the full QP", worst.solved_ticks);
    }
}

/// Moment about the support edge from `a` to `b` of the gravito-inertial force
/// `m (g − a_base)` acting at the base origin `p`, signed positive when it
/// turns the mass towards `inside` (a point inside the support).
fn point_mass_edge_moment(
    a: Vector3<f64>,
    b: Vector3<f64>,
    inside: Vector3<f64>,
    p: Vector3<f64>,
    force: Vector3<f64>,
) -> f64 {
    let mut axis = (b - a).normalize();
    // Gravity at `inside` must give a positive (restoring) moment.
    if (inside - a).cross(&Vector3::from(GRAVITY)).dot(&axis) < 0.0 {
        axis = -axis;
    }
    (p - a).cross(&force).dot(&axis)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn zmp_rows_are_the_point_mass_moments_about_the_edges(
        shift in prop::array::uniform12(-0.05..0.05f64),
        base in prop::array::uniform6(-0.1..0.1f64),
        acc in prop::array::uniform6(-20.0..20.0f64),
        mass in 1.0..100.0f64,
    ) {
        // A rectangle of feet (LF, LH, RH, RF), moved a little, and a base above it.
        let corners = [[0.25, 0.185], [-0.25, 0.185], [-0.25, -0.185], [0.25, -0.185]];
        let feet: [[f64; 3]; 4] =
            std::array::from_fn(|f| [corners[f][0] + shift[3 * f], corners[f][1] + shift[3 * f + 1], shift[3 * f + 2]]);
        let mut q = [0.0; 18];
        q[..6].copy_from_slice(&base);
        q[2] += 0.4;
        let (gain, offset) = pushrec_control::zmp_rows(&feet, &q, mass);
        let inside = feet.iter().map(|f| Vector3::from(*f)).sum::<Vector3<f64>>() / 4.0;
        let p = Vector3::new(q[0], q[1], q[2]);
        let force = mass * (Vector3::from(GRAVITY) - Vector3::new(acc[0], acc[1], acc[2]));
        // Edges 41, 34, 23, 12 (LF = 1, LH = 2, RH = 3, RF = 4).
        for (e, (a, b)) in [(3, 0), (2, 3), (1, 2), (0, 1)].into_iter().enumerate() {
            let direct = point_mass_edge_moment(Vector3::from(feet[a]), Vector3::from(feet[b]), inside, p, force);
            let rows: f64 = (0..6).map(|i| gain[e][i] * acc[i]).sum::<f64>() + offset[e];
            prop_assert!((rows - direct).abs() < 1e-9 * (1.0 + direct.abs()), "edge {}: rows {} direct {}", e, rows, direct);
            prop_assert!(gain[e][3..].iter().all(|g| *g == 0.0), "a point mass has no rotational inertia");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    /// Each of the 48 rows `write_rows` writes is, at any x, its constraint
    /// computed here from the maps: `L¹x + L² − m_min`, the five pyramid faces
    /// `∓f_t + μ_n f_n` and `f_n − f_min` in each foot's frame, and
    /// `τ_max − τ`, `τ + τ_max` (row residual = value, to rounding). With a
    /// group off, its rows are disabled.
    #[test]
    fn each_row_is_its_constraint_on_random_maps(
        v in prop::collection::vec(-2.0..2.0f64, 12 * 6 * 2 + 24 + 24 + 4 + 12 + 28 * 7),
        x in prop::array::uniform6(-5.0..5.0f64),
        angles in prop::array::uniform12(-1.0..1.0f64),
        (mu_n, f_min, m_min) in (0.05..1.0f64, 0.0..5.0f64, 0.0..5.0f64),
        limits in prop::array::uniform12(1.0..40.0f64),
        headroom in prop::array::uniform4(0.0..200.0f64),
    ) {
        use pushrec_control::limits::{LimitRowData, LIMIT_ROWS};
        use pushrec_control::qp_rows::{write_rows, RowData, RowGroups, FRICTION, LIMITS, NORMAL_UPPER, ROWS, TORQUE};
        use pushrec_control::reduced::Affine12;
        let mut it = v.iter().copied();
        let mut next = || it.next().expect("enough values");
        let forces = Affine12::<6> { gain: SMatrix::from_fn(|_, _| next()), offset: SVector::from_fn(|_, _| 10.0 * next()) };
        let torques = Affine12::<6> { gain: SMatrix::from_fn(|_, _| next()), offset: SVector::from_fn(|_, _| 10.0 * next()) };
        let gain: [[f64; 12]; 4] = std::array::from_fn(|_| std::array::from_fn(|b| if b < 6 { next() } else { 0.0 }));
        let offset: [f64; 4] = std::array::from_fn(|_| next());
        let limit_rows = LimitRowData {
            gain: std::array::from_fn(|_| std::array::from_fn(|b| if b < 6 { next() } else { 0.0 })),
            bound: std::array::from_fn(|_| 10.0 * next()),
        };
        let frames: [Matrix3<f64>; 4] = std::array::from_fn(|f| {
            *Rotation3::from_euler_angles(angles[3 * f], angles[3 * f + 1], angles[3 * f + 2]).matrix()
        });
        let mut data = RowData {
            beta: 6,
            stance: [true; 4],
            edges: (&gain, &offset),
            edge_count: 4,
            equality: None,
            min_edge_moment: m_min,
            forces: &forces,
            frames: &frames,
            mu_pyramid: mu_n,
            normal_force_range: headroom.map(|h| [f_min, f_min + h]),
            limits: &limit_rows,
            torques: &torques,
            torque_limits: &limits,
        };
        let mut p = pushrec_qp::QpProblem::<6, ROWS>::zeroed();
        write_rows(&mut p, &data, RowGroups { stability: true, friction: true, torque: true });
        let xv = SVector::<f64, 6>::from(x);
        let (f, tau) = (forces.gain * xv + forces.offset, torques.gain * xv + torques.offset);
        let mut expected = [0.0; ROWS];
        for e in 0..4 {
            expected[e] = (0..6).map(|i| gain[e][i] * x[i]).sum::<f64>() + offset[e] - m_min;
        }
        for foot in 0..4 {
            let local = frames[foot].transpose() * Vector3::new(f[3 * foot], f[3 * foot + 1], f[3 * foot + 2]);
            let (t1, t2, n) = (local.x, local.y, local.z);
            let faces = [mu_n * n - t1, mu_n * n + t1, mu_n * n - t2, mu_n * n + t2, n - f_min];
            expected[FRICTION + 5 * foot..FRICTION + 5 * foot + 5].copy_from_slice(&faces);
            expected[NORMAL_UPPER + foot] = f_min + headroom[foot] - n;
        }
        for j in 0..12 {
            (expected[TORQUE + j], expected[TORQUE + 12 + j]) = (limits[j] - tau[j], tau[j] + limits[j]);
        }
        for r in 0..LIMIT_ROWS {
            expected[LIMITS + r] = (0..6).map(|i| limit_rows.gain[r][i] * x[i]).sum::<f64>() - limit_rows.bound[r];
        }
        for (r, want) in expected.iter().enumerate() {
            prop_assert!(p.is_row_enabled(r), "row {}", r);
            let got = p.residual(r, &x);
            prop_assert!((got - want).abs() <= 1e-9 * (1.0 + want.abs()), "row {}: residual {} vs {}", r, got, want);
        }
        let off = LimitRowData::off();
        data.limits = &off;
        data.normal_force_range = [[f_min, f64::INFINITY]; 4];
        write_rows(&mut p, &data, RowGroups { stability: false, friction: false, torque: false });
        prop_assert!((0..ROWS).all(|r| !p.is_row_enabled(r)), "a group off disables its rows");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// The cost `write_cost` writes is `Σ wᵢ (xᵢ − aᵢ)² + ρ |z|²` up to its
    /// constant `Σ wᵢ aᵢ²` (β̈ = x[..6], internal forces z = x[6..]).
    #[test]
    fn the_cost_is_the_weighted_distance_plus_the_regularisation(
        w in prop::array::uniform6(0.1..10.0f64),
        a in prop::array::uniform6(-5.0..5.0f64),
        rho in 1e-6..2.0f64,
        x in prop::array::uniform12(-3.0..3.0f64),
    ) {
        use pushrec_control::qp_rows::{write_cost, ROWS};
        let mut p = pushrec_qp::QpProblem::<12, ROWS>::zeroed();
        write_cost(&mut p, &w, &a, rho, 6);
        let direct: f64 = (0..6).map(|i| w[i] * (x[i] - a[i]).powi(2) - w[i] * a[i] * a[i]).sum::<f64>()
            + rho * x[6..].iter().map(|z| z * z).sum::<f64>();
        prop_assert!((p.objective(&x) - direct).abs() <= 1e-9 * (1.0 + direct.abs()), "{} vs {}", p.objective(&x), direct);
    }
}

/// The elastic QP: every stability row (0–3) gets its own slack with the
/// stability weights, every friction row (4–23) one with the friction weights,
/// the position-limit rows (24–51) share one with the limit weights while any
/// of them is enabled and a free one (`H` 1, no linear cost) while all are
/// off, each slack is bounded below by 0, the torque rows get none, and a
/// foot's upper normal-force row (76–79) shares its `f_n ≥ f_min` row's slack.
#[test]
fn the_elastic_rows_give_each_soft_row_its_slack_and_weights() {
    use pushrec_control::qp_rows::{
        write_elastic, ELASTIC_ROWS, FRICTION, LIMITS, NORMAL_UPPER, ROWS, SLACKS, TORQUE,
    };
    use pushrec_control::qp_rows::{FRICTION_SLACK_LINEAR, FRICTION_SLACK_QUADRATIC};
    use pushrec_control::qp_rows::{LIMIT_SLACK_LINEAR, LIMIT_SLACK_QUADRATIC};
    use pushrec_control::qp_rows::{STABILITY_SLACK_LINEAR, STABILITY_SLACK_QUADRATIC};
    const NE: usize = 6 + SLACKS;
    for limits_on in [true, false] {
        let mut plain = pushrec_qp::QpProblem::<6, ROWS>::zeroed();
        for r in 0..ROWS {
            plain.rows[r] = std::array::from_fn(|k| (r * 7 + k) as f64 * 0.1);
            let off = (LIMITS..TORQUE).contains(&r) && (!limits_on || r == LIMITS + 3);
            plain.bounds[r] = if off { f64::NEG_INFINITY } else { r as f64 };
        }
        let mut elastic = pushrec_qp::QpProblem::<NE, ELASTIC_ROWS>::zeroed();
        write_elastic(&plain, &mut elastic);
        for r in 0..ROWS {
            assert_eq!(&elastic.rows[r][..6], &plain.rows[r][..], "row {r}");
            assert_eq!(elastic.bounds[r], plain.bounds[r]);
            let slacks: Vec<usize> = (6..NE).filter(|&k| elastic.rows[r][k] != 0.0).collect();
            match r {
                0..LIMITS => assert_eq!(slacks, vec![6 + r], "row {r}"),
                LIMITS..TORQUE => assert_eq!(slacks, vec![6 + LIMITS], "row {r}"),
                TORQUE..NORMAL_UPPER => assert!(slacks.is_empty(), "torque row {r} got a slack"),
                _ => assert_eq!(
                    slacks,
                    vec![6 + FRICTION + 5 * (r - NORMAL_UPPER) + 4],
                    "upper normal-force row {r}"
                ),
            }
        }
        for s in 0..SLACKS {
            let (h, l) = match s {
                _ if s < 4 => (STABILITY_SLACK_QUADRATIC, STABILITY_SLACK_LINEAR),
                _ if s < LIMITS => (FRICTION_SLACK_QUADRATIC, FRICTION_SLACK_LINEAR),
                _ if limits_on => (LIMIT_SLACK_QUADRATIC, LIMIT_SLACK_LINEAR),
                _ => (1.0, 0.0),
            };
            assert_eq!((elastic.hessian[6 + s][6 + s], elastic.linear[6 + s]), (h, l), "slack {s}");
            let bound_row = ROWS + s;
            assert_eq!(elastic.bounds[bound_row], 0.0);
            assert!(
                (0..NE).all(|k| elastic.rows[bound_row][k] == if k == 6 + s { 1.0 } else { 0.0 }),
                "s_{s} ≥ 0"
            );
        }
    }
}
