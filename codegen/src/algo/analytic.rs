//! Analytic derivatives of the RNEA (Carpentier and Mansard, "Analytical
//! Derivatives of Rigid Body Dynamics Algorithms", RSS 2018; Pinocchio's
//! `computeRNEADerivatives`), for a tree of one-degree-of-freedom joints, in
//! the book's names: `S` (Pinocchio's `J` columns), `v`, `a` (with gravity),
//! `Ycrb`, `doYcrb`, `f`, `dVdq`, `dAdq`, `dAdv`, `dFdq`, `dFdv`.
//!
//! Every spatial vector is written in one frame at the current `q`. Pinocchio
//! takes the world's; here it is the root link's (the body of the last base
//! joint). The formulas are dot products, cross products and inertias applied
//! to motions, so any fixed frame gives the same numbers, and in the root's
//! frame the trunk's inertia is a constant and each leg's axes and inertias
//! depend on that leg's joints only.
//!
//! For joints `j ⪯ i` (`j` an ancestor of `i` or `i` itself), with `λ(j)` the
//! parent of `j`, `dVdq_j = v_λ × S_j`, `dAdq_j = a_λ × S_j + v_λ × dVdq_j`,
//! `dAdv_j = 2 dVdq_j` (since `v_j × S_j = v_λ × S_j`):
//! - `∂τ_i/∂q_j = S_i · (Ycrb_i dAdq_j + doYcrb_i dVdq_j)`,
//!   `∂τ_i/∂q̇_j = S_i · (Ycrb_i dAdv_j + doYcrb_i S_j)`;
//! - `∂τ_j/∂q_i = S_j · dFdq_i` with `dFdq_i = Ycrb_i dAdq_i + doYcrb_i dVdq_i
//!   + S_i ×* f_i`, and `∂τ_j/∂q̇_i = S_j · dFdv_i` with
//!   `dFdv_i = Ycrb_i dAdv_i + doYcrb_i S_i`,
//!
//! where `Ycrb_i`, `doYcrb_i` and `f_i` are summed over the subtree of `i`.

use super::{forward_kinematics, subspace, Force, Inertia, Kinematics, Motion, Pose, RneaDerivatives};
use crate::linalg::{Mat3, Vec3};
use crate::model::{Model, BASE_JOINTS, NV};
use crate::scalar::Scalar;

/// `doYcrb`, how a subtree's forces change when all its bodies' velocities
/// change by the same motion `δ` (their accelerations following, as when a
/// joint below the subtree's root moves): `Σ v_k ×* (Y_k δ) − Y_k (v_k × δ) +
/// δ ×* (Y_k v_k)`. It depends only on `δ`'s angular part `α`: it is
/// `(D α, 2 α × p)`, `p` the subtree's linear momentum (see [`variation`]).
#[derive(Clone, Copy, Debug)]
struct InertiaVariation<S> {
    /// `D`, the moment per unit `α`.
    moment: Mat3<S>,
    /// `p = Σ m_k u_k − h_k × ω_k`, the linear momentum.
    momentum: Vec3<S>,
}

impl<S: Scalar> InertiaVariation<S> {
    fn add(&self, o: &Self) -> Self {
        InertiaVariation { moment: self.moment.add(&o.moment), momentum: self.momentum.add(&o.momentum) }
    }
    /// `doYcrb δ`.
    fn apply(&self, delta: &Motion<S>) -> Force<S> {
        let alpha = &delta.angular;
        Force {
            moment: self.moment.mul_vec(alpha),
            force: alpha.cross(&self.momentum).scale(S::from_f64(2.0)),
        }
    }
    /// The covector `c` of row `S` with `S · (doYcrb δ) = c · α` (`α` the
    /// angular part of `δ`): `c = Dᵀ ω_S + 2 p × v_S`.
    fn covector(&self, s: &Motion<S>) -> Vec3<S> {
        let two = S::from_f64(2.0);
        self.moment.tr_mul_vec(&s.angular).add(&self.momentum.cross(&s.linear).scale(two))
    }
}

/// One body's [`InertiaVariation`] at velocity `v = (ω, u)`, inertia `Y`
/// (mass `m`, first moment `h`, rotational inertia `Ī` about the origin):
/// `D = [ω]×Ī − Ī[ω]× − [Īω]× − 2[h]×[u]×` (the first two terms are
/// `A + Aᵀ` with `A = [ω]×Ī`, as `Ī` is symmetric).
fn variation<S: Scalar>(y: &Inertia<S>, v: &Motion<S>) -> InertiaVariation<S> {
    let (w, u) = (&v.angular, &v.linear);
    let a = Mat3::skew(w).mul(&y.rotational);
    let hu = Mat3::skew(&y.first_moment).mul(&Mat3::skew(u));
    let two = S::from_f64(2.0);
    let iw = y.rotational.mul_vec(w);
    let moment = a.add(&a.transpose()).sub(&Mat3::skew(&iw)).sub(&Mat3(hu.0.map(|row| row.map(|x| x * two))));
    InertiaVariation { moment, momentum: u.scale(y.mass).sub(&y.first_moment.cross(w)) }
}

impl<S: Scalar> Pose<S> {
    /// `self ∘ child`: a frame given in this one, seen in this one's parent.
    fn compose(&self, child: &Pose<S>) -> Pose<S> {
        Pose {
            rotation: self.rotation.mul(&child.rotation),
            translation: self.translation.add(&self.rotation.mul_vec(&child.translation)),
        }
    }
    /// The parent's frame seen in this one.
    fn inverse(&self) -> Pose<S> {
        let rotation = self.rotation.transpose();
        Pose { translation: rotation.mul_vec(&self.translation).neg(), rotation }
    }
    /// A motion of this frame seen in the parent frame.
    fn motion_to_parent(&self, m: &Motion<S>) -> Motion<S> {
        let angular = self.rotation.mul_vec(&m.angular);
        Motion { linear: self.rotation.mul_vec(&m.linear).add(&self.translation.cross(&angular)), angular }
    }
}

impl<S: Scalar> Force<S> {
    fn dot(&self, m: &Motion<S>) -> S {
        m.dot(self)
    }
}

/// Each body's pose in the root link's frame, and the world's: the base
/// joints are a chain ending at the root, whose subtree holds the legs.
fn root_frame<S: Scalar>(model: &Model, kin: &Kinematics<S>) -> (Vec<Pose<S>>, Pose<S>) {
    let root = BASE_JOINTS.len() - 1;
    let identity = Pose { rotation: Mat3::identity(), translation: Vec3::zero() };
    let mut pose = vec![identity; model.bodies.len()];
    for k in (0..root).rev() {
        assert_eq!(model.bodies[k + 1].parent, Some(k), "the base joints are a chain");
        pose[k] = pose[k + 1].compose(&kin.local[k + 1].inverse());
    }
    for k in root + 1..model.bodies.len() {
        let parent = model.bodies[k].parent.expect("a leg body has a parent");
        assert!(parent >= root, "the legs hang from the root link");
        pose[k] = pose[parent].compose(&kin.local[k]);
    }
    let world = pose[0].compose(&kin.local[0].inverse());
    (pose, world)
}

/// The inertia with its rotational part's lower triangle taken from the upper
/// one: equal but for rounding, and then computed once.
fn symmetric<S: Scalar>(y: Inertia<S>) -> Inertia<S> {
    let r = y.rotational.0;
    Inertia { rotational: Mat3([r[0], [r[0][1], r[1][1], r[1][2]], [r[0][2], r[1][2], r[2][2]]]), ..y }
}

/// The forward pass's per-body quantities, in the root's frame.
struct Body<S> {
    /// The joint's motion subspace `S`.
    s: Motion<S>,
    /// The parent's velocity and acceleration `v_λ`, `a_λ`.
    v_parent: Motion<S>,
    a_parent: Motion<S>,
    /// The body's own inertia `Y`, then the subtree's `Ycrb` after the backward sums.
    ycrb: Inertia<S>,
    /// `doYcrb`, own then summed.
    doycrb: InertiaVariation<S>,
    /// The body's force `Y a + v ×* Y v`, then the subtree's.
    f: Force<S>,
}

/// `v`, `a`, `Y`, `doYcrb` and `f` of every body, parents first.
fn forward_pass<S: Scalar>(
    model: &Model,
    kin: &Kinematics<S>,
    qd: &[S],
    qdd: &[S],
    field: [f64; 3],
) -> Vec<Body<S>> {
    let (pose, world) = root_frame(model, kin);
    let gravity = Motion { angular: Vec3::zero(), linear: world.rotation.mul_vec(&Vec3::constant(field)) };
    let mut bodies: Vec<Body<S>> = Vec::with_capacity(model.bodies.len());
    let mut motion: Vec<(Motion<S>, Motion<S>)> = Vec::with_capacity(model.bodies.len());
    for (k, body) in model.bodies.iter().enumerate() {
        let (v_parent, a_parent) = body.parent.map_or((Motion::zero(), gravity), |p| motion[p]);
        let s = pose[k].motion_to_parent(&subspace(&body.motion));
        let (qd_k, qdd_k) = (qd[body.v_index], qdd[body.v_index]);
        let v = v_parent.add(&s.scale(qd_k));
        let a = a_parent.add(&s.scale(qdd_k)).add(&v.cross_motion(&s).scale(qd_k));
        let y = symmetric(pose[k].inertia_to_parent(&Inertia::of_body(model, k)));
        let f = y.apply(&a).add(&v.cross_force(&y.apply(&v)));
        bodies.push(Body { s, v_parent, a_parent, ycrb: y, doycrb: variation(&y, &v), f });
        motion.push((v, a));
    }
    bodies
}

/// Sums `Ycrb`, `doYcrb` and `f` over each subtree (children after parents).
fn backward_sums<S: Scalar>(model: &Model, bodies: &mut [Body<S>]) {
    for k in (0..bodies.len()).rev() {
        if let Some(p) = model.bodies[k].parent {
            let (ycrb, doycrb, f) = (bodies[k].ycrb, bodies[k].doycrb, bodies[k].f);
            let parent = &mut bodies[p];
            parent.ycrb = parent.ycrb.add(&ycrb);
            parent.doycrb = parent.doycrb.add(&doycrb);
            parent.f = parent.f.add(&f);
        }
    }
}

/// `dVdq_j` and `dAdq_j` of a body (`dAdv_j = 2 dVdq_j`).
fn column_motions<S: Scalar>(b: &Body<S>) -> (Motion<S>, Motion<S>) {
    let dvdq = b.v_parent.cross_motion(&b.s);
    let dadq = b.a_parent.cross_motion(&b.s).add(&b.v_parent.cross_motion(&dvdq));
    (dvdq, dadq)
}

/// `τ`, `∂τ/∂q` and `∂τ/∂q̇` of RNEA with gravity `gravity` (world, m/s²),
/// analytically (the module's formulas); the same quantities as
/// [`super::rnea_derivatives`], which differentiates the RNEA by dual numbers.
pub fn analytic_rnea_derivatives<S: Scalar>(
    model: &Model,
    q: &[S],
    qd: &[S],
    qdd: &[S],
    gravity: [f64; 3],
) -> RneaDerivatives<S> {
    let kin = forward_kinematics(model, q);
    let mut bodies = forward_pass(model, &kin, qd, qdd, gravity.map(|g| -g));
    backward_sums(model, &mut bodies);
    let columns: Vec<(Motion<S>, Motion<S>)> = bodies.iter().map(column_motions).collect();
    let mut tau = vec![S::zero(); NV];
    let (mut dtau_dq, mut dtau_dqd) = (vec![vec![S::zero(); NV]; NV], vec![vec![S::zero(); NV]; NV]);
    let two = S::from_f64(2.0);
    for (i, bi) in bodies.iter().enumerate() {
        let vi = model.bodies[i].v_index;
        tau[vi] = bi.f.dot(&bi.s);
        // Row i against its ancestors j (and itself): S_i · Ycrb_i and S_i · doYcrb_i.
        let (ys, covector) = (bi.ycrb.apply(&bi.s), bi.doycrb.covector(&bi.s));
        for j in model.chain(i) {
            let ((dvdq, dadq), vj) = (&columns[j], model.bodies[j].v_index);
            dtau_dq[vi][vj] = ys.dot(dadq) + covector.dot(&dvdq.angular);
            dtau_dqd[vi][vj] = two * ys.dot(dvdq) + covector.dot(&bodies[j].s.angular);
        }
        // Column i in its ancestors' rows: S_j · dFdq_i, S_j · dFdv_i.
        let (dvdq, dadq) = &columns[i];
        let dfdq = bi.ycrb.apply(dadq).add(&bi.doycrb.apply(dvdq)).add(&bi.s.cross_force(&bi.f));
        let dfdv = bi.ycrb.apply(&dvdq.scale(two)).add(&bi.doycrb.apply(&bi.s));
        let mut j = i;
        while let Some(p) = model.bodies[j].parent {
            j = p;
            let (sj, vj) = (&bodies[j].s, model.bodies[j].v_index);
            dtau_dq[vj][vi] = dfdq.dot(sj);
            dtau_dqd[vj][vi] = dfdv.dot(sj);
        }
    }
    RneaDerivatives { tau, dtau_dq, dtau_dqd }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::rnea_derivatives;
    use crate::model::GRAVITY;
    use crate::robot::Robot;

    /// Uniform numbers in [−1, 1) from a fixed seed (xorshift).
    fn numbers(seed: u64) -> impl FnMut() -> f64 {
        let mut x = seed;
        move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    #[test]
    fn the_variation_is_its_definition() {
        let mut r = numbers(7);
        let mut v3 = || Vec3([r(), r(), r()]);
        let (h, w, u, alpha, beta) = (v3(), v3(), v3(), v3(), v3());
        let b = Mat3([v3().0, v3().0, v3().0]);
        let rotational = b.mul(&b.transpose()).add(&Mat3::identity());
        let y = Inertia { mass: 2.5, first_moment: h, rotational };
        let (v, delta) = (Motion { angular: w, linear: u }, Motion { angular: alpha, linear: beta });
        let direct = v
            .cross_force(&y.apply(&delta))
            .add(&y.apply(&v.cross_motion(&delta)).scale_force(-1.0))
            .add(&delta.cross_force(&y.apply(&v)));
        let ours = variation(&y, &v).apply(&delta);
        for (a, b) in
            direct.moment.0.iter().chain(&direct.force.0).zip(ours.moment.0.iter().chain(&ours.force.0))
        {
            assert!((a - b).abs() < 1e-12, "{a} against {b}");
        }
    }

    impl Force<f64> {
        fn scale_force(&self, s: f64) -> Self {
            Force { moment: self.moment.scale(s), force: self.force.scale(s) }
        }
    }

    /// The analytic derivatives equal the dual numbers' on random states of
    /// every verified robot (the dual numbers differentiate the plain RNEA).
    #[test]
    fn analytic_equals_dual_numbers() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let robots =
            ["robots/starleth18", "verify/robots/anymal_b", "verify/robots/hyq", "verify/robots/solo12"];
        let mut r = numbers(11);
        for path in robots {
            let robot = Robot::load(&root.join(path).join("robot.toml")).expect("the robot loads");
            for _ in 0..8 {
                let mut q = robot.stance_q([0.1, -0.2, 0.4, 0.0, 0.0, 0.0]);
                q.iter_mut().for_each(|x| *x += 0.5 * r());
                let qd: Vec<f64> = (0..NV).map(|_| 5.0 * r()).collect();
                let qdd: Vec<f64> = (0..NV).map(|_| 10.0 * r()).collect();
                let dual = rnea_derivatives(&robot.model, &q, &qd, &qdd, GRAVITY);
                let ours = analytic_rnea_derivatives(&robot.model, &q, &qd, &qdd, GRAVITY);
                let rows = |d: &RneaDerivatives<f64>| {
                    [vec![d.tau.clone()], d.dtau_dq.clone(), d.dtau_dqd.clone()].concat()
                };
                let (a, b) = (rows(&dual), rows(&ours));
                let scale = a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
                for (i, (ra, rb)) in a.iter().zip(&b).enumerate() {
                    for (j, (x, y)) in ra.iter().zip(rb).enumerate() {
                        assert!(
                            (x - y).abs() <= 1e-12 * scale,
                            "{path}: row {i} column {j}: {x} against {y}"
                        );
                    }
                }
            }
        }
    }
}
