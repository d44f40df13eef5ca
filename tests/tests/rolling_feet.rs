//! Ball feet against finite differences of a rolling sphere: the contact
//! Jacobian is the velocity of the shank's material point at the contact
//! point, its `J̇q̇` is the rate of that Jacobian with the ground fixed, and
//! moving along the stance map rolls every ball without slipping (the centre
//! keeps its height, the contact point moves by `r ω × n`).
//!
//! The generic reference runs with a radius given here (the generated kernels
//! of a ball-footed robot are checked against it and against Pinocchio in
//! `verify/check_kernels.py`).

use pushrec_codegen::algo::{forward_kinematics, point_position};
use pushrec_codegen::linalg::Vec3;
use pushrec_codegen::reference::GenericKernels;
use pushrec_codegen::{KernelOutputs, Kernels, Normals, Robot, FLAT_GROUND};

const RADIUS: f64 = 0.02;

fn robot() -> Robot {
    pushrec_generated::built_robot().expect("the built robot loads")
}

/// The generic reference with every foot a ball of `radius`.
fn with_balls(radius: f64) -> GenericKernels {
    let mut k = GenericKernels::new(&robot());
    k.model.feet.iter_mut().for_each(|f| f.radius = radius);
    k
}

/// A small deterministic generator (the test must not depend on a seed crate).
struct Lcg(u64);

impl Lcg {
    /// Uniform in [−1, 1).
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// States near the stance with random rates, and ground normals tilted up to ~0.5 rad.
fn states(n: usize) -> Vec<([f64; 18], [f64; 18], Normals)> {
    let mut rng = Lcg(20_240_611);
    let robot = robot();
    (0..n)
        .map(|_| {
            let mut q = robot.stance_q([0.0, 0.0, 0.4, 0.0, 0.0, 0.0]);
            let mut qd = [0.0; 18];
            for i in 0..18 {
                q[i] += if i < 6 { 0.3 } else { 0.5 } * rng.next();
                qd[i] = if i < 3 { 1.0 } else { 5.0 } * rng.next();
            }
            let normals = std::array::from_fn(|_| unit([0.5 * rng.next(), 0.5 * rng.next(), 1.0]));
            (q, qd, normals)
        })
        .collect()
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|x| x / n)
}

fn advance(q: &[f64; 18], qd: &[f64; 18], h: f64) -> [f64; 18] {
    std::array::from_fn(|i| q[i] + h * qd[i])
}

fn times(rows: &[[f64; 18]], v: &[f64; 18]) -> Vec<f64> {
    rows.iter().map(|r| r.iter().zip(v).map(|(a, b)| a * b).sum()).collect()
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[test]
fn the_contact_point_is_the_lowest_point_of_the_ball() {
    let (point, ball) = (with_balls(0.0), with_balls(RADIUS));
    for (q, _, normals) in states(20) {
        let (mut centre, mut contact) = ([[0.0; 3]; 4], [[0.0; 3]; 4]);
        point.feet(&q, &normals, &mut centre);
        ball.feet(&q, &normals, &mut contact);
        for l in 0..4 {
            for a in 0..3 {
                assert!((contact[l][a] - (centre[l][a] - RADIUS * normals[l][a])).abs() < 1e-15);
            }
        }
    }
}

/// `J_c q̇` is the velocity of the material point of the shank that is at the
/// contact point now: finite differences of that body-fixed point.
#[test]
fn contact_jacobian_is_the_velocity_of_the_material_contact_point() {
    let ball = with_balls(RADIUS);
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for (q, qd, normals) in states(50) {
        let (mut contact, mut jac) = ([[0.0; 3]; 4], [[0.0; 18]; 12]);
        ball.feet(&q, &normals, &mut contact);
        ball.foot_jacobian(&q, &normals, &mut jac);
        let jqd = times(&jac, &qd);
        let kin = forward_kinematics(&ball.model, &q);
        let (kp, km) = (
            forward_kinematics(&ball.model, &advance(&q, &qd, h)),
            forward_kinematics(&ball.model, &advance(&q, &qd, -h)),
        );
        for (l, foot) in ball.model.feet.iter().enumerate() {
            let pose = &kin.world[foot.body];
            let local = pose.rotation.tr_mul_vec(&Vec3(contact[l]).sub(&pose.translation)).0;
            let (pp, pm) = (point_position(&kp, foot.body, local), point_position(&km, foot.body, local));
            for a in 0..3 {
                let fd = (pp.0[a] - pm.0[a]) / (2.0 * h);
                worst = worst.max((fd - jqd[3 * l + a]).abs() / (1.0 + jqd[3 * l + a].abs()));
            }
        }
    }
    eprintln!("J_c q̇ vs FD of the material point: worst {worst:.3e}");
    assert!(worst < 1e-8, "J_c q̇ against finite differences of the material point: {worst:.3e}");
}

/// `J̇_c q̇` is `d/dt (J_c) q̇` with the ground (its normal) fixed.
#[test]
fn contact_bias_is_the_rate_of_the_contact_jacobian() {
    let ball = with_balls(RADIUS);
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for (q, qd, normals) in states(50) {
        let (mut jp, mut jm, mut bias) = ([[0.0; 18]; 12], [[0.0; 18]; 12], [0.0; 12]);
        ball.foot_jacobian(&advance(&q, &qd, h), &normals, &mut jp);
        ball.foot_jacobian(&advance(&q, &qd, -h), &normals, &mut jm);
        ball.foot_bias(&q, &qd, &normals, &mut bias);
        let (vp, vm) = (times(&jp, &qd), times(&jm, &qd));
        for r in 0..12 {
            let fd = (vp[r] - vm[r]) / (2.0 * h);
            worst = worst.max((fd - bias[r]).abs() / (1.0 + bias[r].abs()));
        }
    }
    eprintln!("J̇_c q̇ vs FD of J_c: worst {worst:.3e}");
    assert!(worst < 1e-6, "J̇_c q̇ against finite differences of J_c: {worst:.3e}");
}

/// Moving along `q̇ = S β̇` (all feet held) for 0.4 s on tilted ground rolls
/// each ball: its centre keeps its height above the ground, and its contact
/// point moves by `∫ r ω × n dt`, `ω` the shank's angular velocity from finite
/// differences of its rotation. A ball that slid would break the second.
#[test]
fn moving_along_the_stance_map_rolls_every_ball_without_slipping() {
    let ball = with_balls(RADIUS);
    let normals: Normals = std::array::from_fn(|l| unit([0.1 * l as f64 - 0.15, 0.05, 1.0]));
    let beta_rate = [0.05, -0.03, 0.02, 0.15, -0.2, 0.15];
    let rate = |q: &[f64; 18]| -> [f64; 18] {
        let mut out = Box::<KernelOutputs>::default();
        ball.all(q, &[0.0; 18], &normals, &mut out);
        std::array::from_fn(|i| (0..6).map(|b| out.stance_map[i][b] * beta_rate[b]).sum())
    };
    let rolled = |q: &[f64; 18], qd: &[f64; 18]| -> [[f64; 3]; 4] {
        // r ω × n, with ω = vee(Ṙ Rᵀ) by central differences along q̇.
        let h = 1e-6;
        let (kp, km) = (
            forward_kinematics(&ball.model, &advance(q, qd, h)),
            forward_kinematics(&ball.model, &advance(q, qd, -h)),
        );
        let kin = forward_kinematics(&ball.model, q);
        std::array::from_fn(|l| {
            let body = ball.model.feet[l].body;
            let (r, rp, rm) =
                (kin.world[body].rotation.0, kp.world[body].rotation.0, km.world[body].rotation.0);
            let w =
                |i: usize, j: usize| (0..3).map(|k| (rp[i][k] - rm[i][k]) / (2.0 * h) * r[j][k]).sum::<f64>();
            let omega = [w(2, 1), w(0, 2), w(1, 0)];
            cross(&omega, &normals[l]).map(|x| RADIUS * x)
        })
    };
    let mut q = robot().stance_q([0.0, 0.0, 0.4, 0.0, 0.0, 0.0]);
    let (mut start, mut now) = ([[0.0; 3]; 4], [[0.0; 3]; 4]);
    ball.feet(&q, &normals, &mut start);
    let mut predicted = start;
    let (steps, dt) = (400, 1e-3);
    for _ in 0..steps {
        // RK4 on q and on the predicted contact point together.
        let k1 = rate(&q);
        let r1 = rolled(&q, &k1);
        let q2 = advance(&q, &k1, dt / 2.0);
        let k2 = rate(&q2);
        let r2 = rolled(&q2, &k2);
        let q3 = advance(&q, &k2, dt / 2.0);
        let k3 = rate(&q3);
        let r3 = rolled(&q3, &k3);
        let q4 = advance(&q, &k3, dt);
        let k4 = rate(&q4);
        let r4 = rolled(&q4, &k4);
        q = std::array::from_fn(|i| q[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        for l in 0..4 {
            for a in 0..3 {
                predicted[l][a] += dt / 6.0 * (r1[l][a] + 2.0 * r2[l][a] + 2.0 * r3[l][a] + r4[l][a]);
            }
        }
    }
    ball.feet(&q, &normals, &mut now);
    for l in 0..4 {
        let moved: Vec<f64> = (0..3).map(|a| now[l][a] - start[l][a]).collect();
        let rise: f64 = (0..3).map(|a| moved[a] * normals[l][a]).sum();
        let slip = (0..3).map(|a| (now[l][a] - predicted[l][a]).powi(2)).sum::<f64>().sqrt();
        let distance = moved.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!(
            distance > 1e-3,
            "foot {l}: the ball must roll for the test to mean anything ({distance:.2e} m)"
        );
        eprintln!("foot {l}: moved {distance:.3e} m, rise {rise:.3e} m, slip {slip:.3e} m");
        assert!(rise.abs() < 1e-9, "foot {l}: the contact point left the ground by {rise:.3e} m");
        assert!(slip < 1e-9, "foot {l}: contact point {slip:.3e} m off the rolling prediction");
    }
}

/// With radius 0 the normals change nothing: the point-foot kernels.
#[test]
fn a_point_foot_ignores_the_normals() {
    let point = with_balls(0.0);
    for (q, qd, normals) in states(5) {
        let (mut tilted, mut flat) = (Box::<KernelOutputs>::default(), Box::<KernelOutputs>::default());
        point.all(&q, &qd, &normals, &mut tilted);
        point.all(&q, &qd, &FLAT_GROUND, &mut flat);
        assert_eq!(tilted, flat);
    }
}
