//! Rigid-body algorithms, written once over any [`Scalar`]: forward
//! kinematics, RNEA, CRBA, point Jacobians and `J̇q̇`, the stance map and the
//! edge-moment rows; forward dynamics and `M⁻¹` by a sparse `LᵀDL` of `M`
//! ([`Ltdl`]); the derivatives of inverse and forward dynamics by dual
//! numbers, and the RNEA's analytically ([`analytic_rnea_derivatives`], the
//! generated kernel; the dual numbers are its generic reference). Motion and force vectors are in body coordinates
//! (Featherstone's conventions); kinematic outputs are in the world frame.

mod analytic;
mod derivatives;
mod forward;

pub use analytic::analytic_rnea_derivatives;
pub use derivatives::{
    contact_force_derivatives, forward_dynamics_derivatives, rnea_derivatives, stance_map_derivatives,
    ForwardDynamicsDerivatives, RneaDerivatives, StanceMapDerivatives,
};
pub use forward::{forward_dynamics, jacobian_transpose_times, mass_matrix_inverse, ForwardDynamics, Ltdl};

use crate::linalg::{Mat3, Vec3};
use crate::model::{Foot, JointMotion, Model, EDGES, GRAVITY, LEGS, NV};
use crate::scalar::Scalar;

/// A body frame's pose in its parent (or the world): `x_parent = rotation·x + translation`.
#[derive(Clone, Copy, Debug)]
pub struct Pose<S> {
    /// Rotation, columns are the body axes in parent coordinates.
    pub rotation: Mat3<S>,
    /// Origin in parent coordinates, m.
    pub translation: Vec3<S>,
}

/// A spatial motion vector (angular, linear at the frame origin).
#[derive(Clone, Copy, Debug)]
pub struct Motion<S> {
    /// Angular part, rad/s (or rad/s²).
    pub angular: Vec3<S>,
    /// Linear part at the origin, m/s (or m/s²).
    pub linear: Vec3<S>,
}

/// A spatial force vector (moment about the frame origin, force).
#[derive(Clone, Copy, Debug)]
pub struct Force<S> {
    /// Moment, N·m.
    pub moment: Vec3<S>,
    /// Force, N.
    pub force: Vec3<S>,
}

/// A spatial inertia about a frame origin: mass, first moment `h = m·c` and
/// rotational inertia about the origin.
#[derive(Clone, Copy, Debug)]
pub struct Inertia<S> {
    /// Mass, kg.
    pub mass: S,
    /// First mass moment `m·c`, kg·m.
    pub first_moment: Vec3<S>,
    /// Rotational inertia about the frame origin, kg·m².
    pub rotational: Mat3<S>,
}

/// Body poses for one configuration.
#[derive(Clone, Debug)]
pub struct Kinematics<S> {
    /// Each body in its parent.
    pub local: Vec<Pose<S>>,
    /// Each body in the world.
    pub world: Vec<Pose<S>>,
}

/// Everything the generated kernels compute, for one state (see the conventions).
#[derive(Clone, Debug)]
pub struct Dynamics<S> {
    /// Mass matrix `M(q)`, 18×18.
    pub mass_matrix: Vec<Vec<S>>,
    /// Coriolis and centrifugal terms `V(q, q̇)`, 18.
    pub coriolis: Vec<S>,
    /// Gravity terms `G(q)`, 18.
    pub gravity: Vec<S>,
    /// Foot contact points, world, m.
    pub feet: [Vec3<S>; LEGS],
    /// Contact Jacobians, 12×18 (world velocity of each foot's material contact point).
    pub foot_jacobian: Vec<Vec<S>>,
    /// `J̇ q̇` of the contact Jacobians, 12, m/s².
    pub foot_bias: Vec<S>,
    /// Stance map `S`, 18×6.
    pub stance_map: Vec<[S; 6]>,
    /// Stance offset `c`, 18: `q̈ = S β̈ + c`.
    pub stance_offset: Vec<S>,
    /// Edge rows `L¹`, 4×6, edge order 41, 34, 23, 12.
    pub edge_gain: [[S; 6]; 4],
    /// Edge offsets `L²`, 4, N·m.
    pub edge_offset: [S; 4],
    /// The segments' gravito-inertial wrench per unit `q̈`, 6×18: force (N), then
    /// moment about the world origin (N·m); see [`WrenchMap`].
    pub wrench_gain: [[S; NV]; 6],
    /// The wrench at `q̈ = 0`, 6.
    pub wrench_offset: [S; 6],
}

impl<S: Scalar> Motion<S> {
    fn zero() -> Self {
        Motion { angular: Vec3::zero(), linear: Vec3::zero() }
    }
    fn add(&self, o: &Self) -> Self {
        Motion { angular: self.angular.add(&o.angular), linear: self.linear.add(&o.linear) }
    }
    fn scale(&self, s: S) -> Self {
        Motion { angular: self.angular.scale(s), linear: self.linear.scale(s) }
    }
    /// Motion cross product `self ×ₘ m`.
    fn cross_motion(&self, m: &Motion<S>) -> Motion<S> {
        Motion {
            angular: self.angular.cross(&m.angular),
            linear: self.angular.cross(&m.linear).add(&self.linear.cross(&m.angular)),
        }
    }
    /// Force cross product `self ×f f`.
    fn cross_force(&self, f: &Force<S>) -> Force<S> {
        Force {
            moment: self.angular.cross(&f.moment).add(&self.linear.cross(&f.force)),
            force: self.angular.cross(&f.force),
        }
    }
    /// Power pairing with a force.
    fn dot(&self, f: &Force<S>) -> S {
        self.angular.dot(&f.moment) + self.linear.dot(&f.force)
    }
}

impl<S: Scalar> Force<S> {
    fn add(&self, o: &Self) -> Self {
        Force { moment: self.moment.add(&o.moment), force: self.force.add(&o.force) }
    }
}

impl<S: Scalar> Pose<S> {
    /// A motion of the parent frame seen in this frame.
    fn motion_from_parent(&self, m: &Motion<S>) -> Motion<S> {
        Motion {
            angular: self.rotation.tr_mul_vec(&m.angular),
            linear: self.rotation.tr_mul_vec(&m.linear.add(&m.angular.cross(&self.translation))),
        }
    }
    /// A force of this frame seen in the parent frame.
    fn force_to_parent(&self, f: &Force<S>) -> Force<S> {
        let force = self.rotation.mul_vec(&f.force);
        Force { moment: self.rotation.mul_vec(&f.moment).add(&self.translation.cross(&force)), force }
    }
    /// An inertia about this frame seen about the parent frame.
    fn inertia_to_parent(&self, i: &Inertia<S>) -> Inertia<S> {
        let r = &self.rotation;
        let rh = r.mul_vec(&i.first_moment);
        let (p, rhx) = (Mat3::skew(&self.translation), Mat3::skew(&rh));
        let rotated = r.mul(&i.rotational).mul(&r.transpose());
        let coupling = p.mul(&rhx).add(&rhx.mul(&p));
        let pp = p.mul(&p);
        let shift = Mat3(pp.0.map(|row| row.map(|x| x * i.mass)));
        Inertia {
            mass: i.mass,
            first_moment: rh.add(&self.translation.scale(i.mass)),
            rotational: rotated.sub(&coupling).sub(&shift),
        }
    }
}

impl<S: Scalar> Inertia<S> {
    fn of_body(model: &Model, body: usize) -> Inertia<S> {
        let mp = &model.bodies[body].mass;
        let c = Vec3::<S>::constant(mp.com);
        let m = S::from_f64(mp.mass);
        let cx = Mat3::<S>::skew(&c);
        let cc = cx.mul(&cx);
        let rotational = Mat3::constant(mp.inertia).sub(&Mat3(cc.0.map(|r| r.map(|x| x * m))));
        Inertia { mass: m, first_moment: c.scale(m), rotational }
    }
    fn add(&self, o: &Self) -> Self {
        Inertia {
            mass: self.mass + o.mass,
            first_moment: self.first_moment.add(&o.first_moment),
            rotational: self.rotational.add(&o.rotational),
        }
    }
    /// Momentum `I·v` of a motion.
    fn apply(&self, v: &Motion<S>) -> Force<S> {
        Force {
            moment: self.rotational.mul_vec(&v.angular).add(&self.first_moment.cross(&v.linear)),
            force: v.linear.scale(self.mass).sub(&self.first_moment.cross(&v.angular)),
        }
    }
}

/// The joint's motion subspace in its body's coordinates.
fn subspace<S: Scalar>(motion: &JointMotion) -> Motion<S> {
    match *motion {
        JointMotion::Revolute { axis } => Motion { angular: Vec3::constant(axis), linear: Vec3::zero() },
        JointMotion::Prismatic { axis } => Motion { angular: Vec3::zero(), linear: Vec3::constant(axis) },
    }
}

/// Each body's pose in its parent and in the world.
pub fn forward_kinematics<S: Scalar>(model: &Model, q: &[S]) -> Kinematics<S> {
    let mut local = Vec::with_capacity(model.bodies.len());
    let mut world: Vec<Pose<S>> = Vec::with_capacity(model.bodies.len());
    for body in &model.bodies {
        let angle = q[body.v_index];
        let placement = Pose {
            rotation: Mat3::constant(body.placement.rotation),
            translation: Vec3::constant(body.placement.translation),
        };
        let pose = match body.motion {
            JointMotion::Revolute { axis } => {
                let sin = angle.sin().label(&format!("s_{}", body.joint_name));
                let cos = angle.cos().label(&format!("c_{}", body.joint_name));
                Pose { rotation: placement.rotation.mul(&Mat3::axis_angle(axis, sin, cos)), ..placement }
            }
            JointMotion::Prismatic { axis } => Pose {
                translation: placement
                    .translation
                    .add(&placement.rotation.mul_vec(&Vec3::constant(axis).scale(angle))),
                ..placement
            },
        };
        let in_world = match body.parent {
            None => pose,
            Some(p) => Pose {
                rotation: world[p].rotation.mul(&pose.rotation),
                translation: world[p].translation.add(&world[p].rotation.mul_vec(&pose.translation)),
            },
        };
        world.push(Pose { translation: in_world.translation.label(&format!("p_{}", body.name)), ..in_world });
        local.push(pose);
    }
    Kinematics { local, world }
}

/// Body velocities and accelerations (body coordinates) for `qd`, `qdd` and a
/// uniform field `field` (the world's acceleration, `-g` for gravity).
fn motion_pass<S: Scalar>(
    model: &Model,
    kin: &Kinematics<S>,
    qd: &[S],
    qdd: &[S],
    field: [f64; 3],
) -> (Vec<Motion<S>>, Vec<Motion<S>>) {
    let world_acc = Motion { angular: Vec3::zero(), linear: Vec3::constant(field) };
    let (mut vel, mut acc): (Vec<Motion<S>>, Vec<Motion<S>>) = (Vec::new(), Vec::new());
    for (i, body) in model.bodies.iter().enumerate() {
        let (v_parent, a_parent) = match body.parent {
            None => (Motion::zero(), world_acc),
            Some(p) => (vel[p], acc[p]),
        };
        let s = subspace::<S>(&body.motion);
        let joint_vel = s.scale(qd[body.v_index]);
        let v = kin.local[i].motion_from_parent(&v_parent).add(&joint_vel);
        let a = kin.local[i]
            .motion_from_parent(&a_parent)
            .add(&s.scale(qdd[body.v_index]))
            .add(&v.cross_motion(&joint_vel));
        vel.push(v);
        acc.push(a);
    }
    (vel, acc)
}

/// Inverse dynamics (RNEA): `τ = M q̈ + V + G` with gravity `gravity` (world, m/s²).
pub fn rnea<S: Scalar>(model: &Model, kin: &Kinematics<S>, qd: &[S], qdd: &[S], gravity: [f64; 3]) -> Vec<S> {
    rnea_with_external(model, kin, qd, qdd, gravity, &[])
}

/// [`rnea`] with external forces `external` (body, force on it in its own
/// frame): `τ = M q̈ + V + G − Σ Jᵀ f`, each force taken off its body's
/// before the backward pass carries it to the root.
pub fn rnea_with_external<S: Scalar>(
    model: &Model,
    kin: &Kinematics<S>,
    qd: &[S],
    qdd: &[S],
    gravity: [f64; 3],
    external: &[(usize, Force<S>)],
) -> Vec<S> {
    let (vel, acc) = motion_pass(model, kin, qd, qdd, gravity.map(|g| -g));
    let mut forces: Vec<Force<S>> = (0..model.bodies.len())
        .map(|i| {
            let inertia = Inertia::of_body(model, i);
            inertia.apply(&acc[i]).add(&vel[i].cross_force(&inertia.apply(&vel[i])))
        })
        .collect();
    for (body, f) in external {
        forces[*body] =
            Force { moment: forces[*body].moment.sub(&f.moment), force: forces[*body].force.sub(&f.force) };
    }
    let mut tau = vec![S::zero(); NV];
    for (i, body) in model.bodies.iter().enumerate().rev() {
        tau[body.v_index] = subspace::<S>(&body.motion).dot(&forces[i]);
        if let Some(p) = body.parent {
            forces[p] = forces[p].add(&kin.local[i].force_to_parent(&forces[i]));
        }
    }
    tau
}

/// The mass matrix by the composite-rigid-body algorithm.
pub fn crba<S: Scalar>(model: &Model, kin: &Kinematics<S>) -> Vec<Vec<S>> {
    let mut composite: Vec<Inertia<S>> =
        (0..model.bodies.len()).map(|i| Inertia::of_body(model, i)).collect();
    for (i, body) in model.bodies.iter().enumerate().rev() {
        if let Some(p) = body.parent {
            composite[p] = composite[p].add(&kin.local[i].inertia_to_parent(&composite[i]));
        }
    }
    let mut m = vec![vec![S::zero(); NV]; NV];
    for (i, body) in model.bodies.iter().enumerate() {
        let mut f = composite[i].apply(&subspace(&body.motion));
        let vi = body.v_index;
        m[vi][vi] = subspace::<S>(&body.motion).dot(&f);
        let mut j = i;
        while let Some(p) = model.bodies[j].parent {
            f = kin.local[j].force_to_parent(&f);
            j = p;
            let vj = model.bodies[j].v_index;
            m[vj][vi] = subspace::<S>(&model.bodies[j].motion).dot(&f);
            m[vi][vj] = m[vj][vi];
        }
    }
    m
}

/// World position of a point fixed in `body` at `point` (body frame).
pub fn point_position<S: Scalar>(kin: &Kinematics<S>, body: usize, point: [f64; 3]) -> Vec3<S> {
    let pose = &kin.world[body];
    pose.translation.add(&pose.rotation.mul_vec(&Vec3::constant(point)))
}

/// World linear-velocity Jacobian (3 × 18) of a point fixed in `body`.
pub fn point_jacobian<S: Scalar>(
    model: &Model,
    kin: &Kinematics<S>,
    body: usize,
    point: [f64; 3],
) -> [Vec<S>; 3] {
    world_point_jacobian(model, kin, body, &point_position(kin, body, point))
}

/// World linear-velocity Jacobian (3 × 18) of the material point of `body`
/// that is at the world position `p` now.
fn world_point_jacobian<S: Scalar>(
    model: &Model,
    kin: &Kinematics<S>,
    body: usize,
    p: &Vec3<S>,
) -> [Vec<S>; 3] {
    let mut jac: [Vec<S>; 3] = std::array::from_fn(|_| vec![S::zero(); NV]);
    for j in model.chain(body) {
        let pose = &kin.world[j];
        let column = match model.bodies[j].motion {
            JointMotion::Revolute { axis } => {
                pose.rotation.mul_vec(&Vec3::constant(axis)).cross(&p.sub(&pose.translation))
            }
            JointMotion::Prismatic { axis } => pose.rotation.mul_vec(&Vec3::constant(axis)),
        };
        for (r, row) in jac.iter_mut().enumerate() {
            row[model.bodies[j].v_index] = column.at(r);
        }
    }
    jac
}

/// World position of a foot's contact point, m: the foot point, less `r n` for
/// a ball of radius `r` on ground of unit normal `normal` (world).
pub fn contact_point<S: Scalar>(kin: &Kinematics<S>, foot: &Foot, normal: &Vec3<S>) -> Vec3<S> {
    let centre = point_position(kin, foot.body, foot.point);
    if foot.radius == 0.0 {
        centre
    } else {
        centre.sub(&normal.scale(S::from_f64(foot.radius)))
    }
}

/// Contact Jacobian `J_c` (3 × 18, world) of a foot: the velocity of the
/// foot's material point at the contact point. For a ball this is
/// `J_v + r [n]× J_ω` (`J_v` of the centre, `J_ω` the foot body's angular
/// Jacobian), the rolling-without-slipping constraint; for a point foot `J_v`.
pub fn contact_jacobian<S: Scalar>(
    model: &Model,
    kin: &Kinematics<S>,
    foot: &Foot,
    normal: &Vec3<S>,
) -> [Vec<S>; 3] {
    // J_v + r [n]× J_ω has, per revolute joint of axis a at o, the column
    // a × (p − o) + r n × a = a × (p − r n − o): the point Jacobian at p_c.
    world_point_jacobian(model, kin, foot.body, &contact_point(kin, foot, normal))
}

/// `J̇ q̇` of a point fixed in `body`: its classical acceleration (world) at `q̈ = 0`,
/// from the body velocities `vel` and zero-`q̈` accelerations `bias` of [`motion_pass`].
fn point_bias<S: Scalar>(
    kin: &Kinematics<S>,
    vel: &[Motion<S>],
    bias: &[Motion<S>],
    body: usize,
    point: [f64; 3],
) -> Vec3<S> {
    let (v, a) = (&vel[body], &bias[body]);
    let r = Vec3::constant(point);
    let point_vel = v.linear.add(&v.angular.cross(&r));
    let local = a.linear.add(&a.angular.cross(&r)).add(&v.angular.cross(&point_vel));
    kin.world[body].rotation.mul_vec(&local)
}

/// `J̇_c q̇` of every foot, 12 (world, m/s²), for the ground normals `normals`
/// (fixed in the world): `J̇_v q̇ + r n × (J̇_ω q̇)`, where `J̇_ω q̇` is the foot
/// body's angular acceleration at `q̈ = 0`.
pub fn foot_bias<S: Scalar>(
    model: &Model,
    kin: &Kinematics<S>,
    qd: &[S],
    normals: &[Vec3<S>; LEGS],
) -> Vec<S> {
    let (vel, bias) = motion_pass(model, kin, qd, &[S::zero(); NV], [0.0; 3]);
    model
        .feet
        .iter()
        .zip(normals)
        .flat_map(|(f, n)| {
            let centre = point_bias(kin, &vel, &bias, f.body, f.point);
            if f.radius == 0.0 {
                return centre.0;
            }
            let angular = kin.world[f.body].rotation.mul_vec(&bias[f.body].angular);
            centre.add(&n.scale(S::from_f64(f.radius)).cross(&angular)).0
        })
        .collect()
}

/// The stance map `S` (18 × 6) and offset `c` (18) with every foot held:
/// `q̈ = S β̈ + c`, each leg's 3×3 Jacobian inverted in closed form.
pub fn stance_map<S: Scalar>(foot_jacobian: &[Vec<S>], foot_bias: &[S]) -> (Vec<[S; 6]>, Vec<S>) {
    let mut s = vec![[S::zero(); 6]; NV];
    let mut c = vec![S::zero(); NV];
    for (k, row) in s.iter_mut().enumerate().take(6) {
        row[k] = S::one();
    }
    for leg in 0..LEGS {
        let rows = &foot_jacobian[3 * leg..3 * leg + 3];
        let cols = 6 + 3 * leg;
        let leg_jac = Mat3([0, 1, 2].map(|r| [0, 1, 2].map(|k| rows[r][cols + k])));
        let inv = leg_jac.inverse();
        for r in 0..3 {
            for b in 0..6 {
                s[cols + r][b] = -(0..3).fold(S::zero(), |acc, k| acc + inv.0[r][k] * rows[k][b]);
            }
            c[cols + r] = -(0..3).fold(S::zero(), |acc, k| acc + inv.0[r][k] * foot_bias[3 * leg + k]);
        }
    }
    (s, c)
}

/// Mass moments of a set of point masses (the segments' CoMs), world frame.
#[derive(Clone, Copy, Debug)]
struct MassMoments<S> {
    /// `Σ m_k`, kg.
    mass: f64,
    /// `Σ m_k p_k`, kg·m.
    first: Vec3<S>,
    /// `Σ m_k (|p_k|² I − p_k p_kᵀ)`, kg·m²: the point masses' inertia about the world origin.
    inertia: Mat3<S>,
}

impl<S: Scalar> MassMoments<S> {
    fn zero() -> Self {
        MassMoments { mass: 0.0, first: Vec3::zero(), inertia: Mat3([[S::zero(); 3]; 3]) }
    }
    fn point(mass: f64, p: &Vec3<S>) -> Self {
        let mp = p.scale(S::from_f64(mass));
        let [x, y, z] = p.0;
        let [mx, my, mz] = mp.0;
        let (xy, xz, yz) = (-(mx * y), -(mx * z), -(my * z));
        let inertia = Mat3([[my * y + mz * z, xy, xz], [xy, mx * x + mz * z, yz], [xz, yz, mx * x + my * y]]);
        MassMoments { mass, first: mp, inertia }
    }
    fn add(&self, o: &Self) -> Self {
        MassMoments {
            mass: self.mass + o.mass,
            first: self.first.add(&o.first),
            inertia: self.inertia.add(&o.inertia),
        }
    }
}

/// The gravito-inertial wrench of the segments as an affine map of `q̈`:
/// `Σ m_k (g − a_k)` (N) and `Σ p_k × m_k (g − a_k)` about the world origin
/// (N·m), with `a_k = J_k q̈ + J̇_k q̇` (rotational inertia left out, as in the
/// conventions' edge moment).
#[derive(Clone, Debug)]
pub struct WrenchMap<S> {
    /// `Σ m_k J_k`, one 3-vector per coordinate (so `∂F/∂q̈ = −Σ m_k J_k`), kg.
    pub force_jacobian: [Vec3<S>; NV],
    /// `Σ m_k p_k × J_k`, one 3-vector per coordinate (`∂M_o/∂q̈` with a minus), kg·m.
    pub moment_jacobian: [Vec3<S>; NV],
    /// `Σ m_k (g − J̇_k q̇)`, N.
    pub force_offset: Vec3<S>,
    /// `Σ p_k × m_k (g − J̇_k q̇)`, N·m.
    pub moment_offset: Vec3<S>,
}

/// The segments' wrench map. `Σ m_k J_k` and `Σ m_k p_k × J_k` come from the
/// mass moments of each joint's subtree (one backward pass, like CRBA's
/// composite inertias). The Jacobians are stored with a positive sign
/// (`Σ m_k J_k`), the wrench being `offset − jacobian · q̈`.
pub fn wrench_map<S: Scalar>(model: &Model, kin: &Kinematics<S>, qd: &[S]) -> WrenchMap<S> {
    let (vel, bias) = motion_pass(model, kin, qd, &[S::zero(); NV], [0.0; 3]);
    let mut subtree = vec![MassMoments::<S>::zero(); model.bodies.len()];
    let mut force_offset = Vec3::<S>::zero();
    let mut moment_offset = Vec3::<S>::zero();
    for &k in &model.segments {
        let com = model.bodies[k].mass.com;
        let m = model.bodies[k].mass.mass;
        let p = point_position(kin, k, com).label(&format!("com_{}", model.bodies[k].name));
        subtree[k] = MassMoments::point(m, &p);
        let net =
            Vec3::<S>::constant(GRAVITY).sub(&point_bias(kin, &vel, &bias, k, com)).scale(S::from_f64(m));
        force_offset = force_offset.add(&net);
        moment_offset = moment_offset.add(&p.cross(&net));
    }
    for (i, body) in model.bodies.iter().enumerate().rev() {
        if let Some(p) = body.parent {
            subtree[p] = subtree[p].add(&subtree[i]);
        }
    }
    let mut force_jacobian = [Vec3::<S>::zero(); NV];
    let mut moment_jacobian = [Vec3::<S>::zero(); NV];
    for (j, body) in model.bodies.iter().enumerate() {
        let (v, sub, pose) = (body.v_index, &subtree[j], &kin.world[j]);
        let m = S::from_f64(sub.mass);
        (force_jacobian[v], moment_jacobian[v]) = match body.motion {
            JointMotion::Revolute { axis } => {
                let a = pose.rotation.mul_vec(&Vec3::constant(axis));
                let o = &pose.translation;
                let force = a.cross(&sub.first.sub(&o.scale(m)));
                (force, sub.inertia.mul_vec(&a).sub(&sub.first.cross(&a.cross(o))))
            }
            JointMotion::Prismatic { axis } => {
                let a = pose.rotation.mul_vec(&Vec3::constant(axis));
                (a.scale(m), sub.first.cross(&a))
            }
        };
    }
    WrenchMap { force_jacobian, moment_jacobian, force_offset, moment_offset }
}

/// The edge-moment rows: `M_e = L¹_e β̈ + L²_e` for the edges 41, 34, 23, 12.
///
/// The wrench map ([`wrench_map`]) is multiplied by `S` and `c` once. That gives
/// `Σ m_k A_k`, `Σ m_k p_k × A_k`, `Σ m_k (g − d_k)` and `Σ m_k p_k × (g − d_k)`;
/// each edge then takes moments about its start foot `P_j`.
pub fn edge_rows<S: Scalar>(
    wrench: &WrenchMap<S>,
    feet: &[Vec3<S>; LEGS],
    stance: &(Vec<[S; 6]>, Vec<S>),
) -> ([[S; 6]; 4], [S; 4]) {
    let (s, c) = stance;
    let WrenchMap { force_jacobian: force_jac, moment_jacobian: moment_jac, .. } = wrench;
    let times = |jac: &[Vec3<S>; NV], col: &dyn Fn(usize) -> S| {
        (0..NV).fold(Vec3::<S>::zero(), |acc, v| acc.add(&jac[v].scale(col(v))))
    };
    let force_gain: [Vec3<S>; 6] = std::array::from_fn(|b| times(force_jac, &|v| s[v][b]));
    let moment_gain: [Vec3<S>; 6] = std::array::from_fn(|b| times(moment_jac, &|v| s[v][b]));
    let force_offset = wrench.force_offset.sub(&times(force_jac, &|v| c[v]));
    let moment_offset = wrench.moment_offset.sub(&times(moment_jac, &|v| c[v]));
    let mut gain = [[S::zero(); 6]; 4];
    let mut offset = [S::zero(); 4];
    for (e, &(i, j)) in EDGES.iter().enumerate() {
        let d = feet[i].sub(&feet[j]);
        let dir = d.scale(S::one() / d.dot(&d).sqrt());
        let about_foot = |moment: &Vec3<S>, force: &Vec3<S>| dir.dot(&moment.sub(&feet[j].cross(force)));
        for b in 0..6 {
            gain[e][b] = -about_foot(&moment_gain[b], &force_gain[b]);
        }
        offset[e] = about_foot(&moment_offset, &force_offset);
    }
    (gain, offset)
}

/// Every kernel for one state `(q, q̇)` and the ground normals under the feet
/// (unit, world; they matter only for ball feet).
pub fn dynamics<S: Scalar>(model: &Model, q: &[S], qd: &[S], normals: &[Vec3<S>; LEGS]) -> Dynamics<S> {
    let kin = forward_kinematics(model, q);
    let zero = [S::zero(); NV];
    let feet = std::array::from_fn(|l| contact_point(&kin, &model.feet[l], &normals[l]));
    let foot_jacobian: Vec<Vec<S>> =
        model.feet.iter().zip(normals).flat_map(|(f, n)| contact_jacobian(model, &kin, f, n)).collect();
    let foot_bias = foot_bias(model, &kin, qd, normals);
    let stance = stance_map(&foot_jacobian, &foot_bias);
    let wrench = wrench_map(model, &kin, qd);
    let (edge_gain, edge_offset) = edge_rows(&wrench, &feet, &stance);
    Dynamics {
        mass_matrix: crba(model, &kin),
        coriolis: rnea(model, &kin, qd, &zero, [0.0; 3]),
        gravity: rnea(model, &kin, &zero, &zero, GRAVITY),
        feet,
        foot_jacobian,
        foot_bias,
        stance_map: stance.0,
        stance_offset: stance.1,
        edge_gain,
        edge_offset,
        wrench_gain: wrench_rows(&wrench),
        wrench_offset: std::array::from_fn(|r| {
            if r < 3 {
                wrench.force_offset.0[r]
            } else {
                wrench.moment_offset.0[r - 3]
            }
        }),
    }
}

/// The wrench map as 6 rows of 18 (force, then moment about the world origin)
/// with the wrench's sign: `[F; M_o] = rows · q̈ + offset`.
fn wrench_rows<S: Scalar>(w: &WrenchMap<S>) -> [[S; NV]; 6] {
    std::array::from_fn(|r| {
        std::array::from_fn(|v| {
            let column = if r < 3 { &w.force_jacobian[v] } else { &w.moment_jacobian[v] };
            -column.0[r % 3]
        })
    })
}
