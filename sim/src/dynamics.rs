//! Forward dynamics with the contact models, on the generated kernels.
//!
//! `M q̈ + V + G = [0₆; τ] + Jᵀ F + Q_push`. Held feet are bilateral
//! constraints on the foot acceleration with Baumgarte stabilisation,
//! `d·(J q̈ + J̇q̇) = −2ω d·(J q̇) − ω² d·(p − p_anchor)` for each held direction
//! `d`; the multipliers are the contact-force components along `d`. They are
//! found from `M⁻¹` (the generated `mass_matrix_inverse` kernel, from the
//! sparse `LᵀDL` factor of `M`) and the Schur complement `D M⁻¹ Dᵀ` (D: the
//! held rows), then `q̈ = M⁻¹ (h + Dᵀ λ)`. `Method::Cholesky`, a dense
//! Cholesky factor of the `mass_matrix` kernel (the solve before), is kept as
//! the reference the tests and the bench compare it with.

use super::contact::{ContactModel, FootPhase};
use super::linalg::{cholesky, dot, solve};
use super::SimError;
use crate::ground::Ground;
use nalgebra::Vector3;
use pushrec_generated::{Generated, Kernels};

/// Accelerations and true contact forces for one state and torque.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Evaluation {
    /// `q̈` (18), m/s² and rad/s² (Euler-angle accelerations for the base).
    pub qdd: [f64; 18],
    /// True contact forces on the feet (ground on robot), world, N, leg order.
    pub forces: [[f64; 3]; 4],
    /// Push force acting, world, N.
    pub push: [f64; 3],
}

/// Everything about the contacts that stays fixed during a run.
#[derive(Debug, Clone)]
pub(crate) struct Contacts {
    pub model: ContactModel,
    pub ground: Ground,
    pub anchors: [[f64; 3]; 4],
    /// Foot radii, m (leg order; 0 = point foot).
    pub radius: [f64; 4],
    /// Baumgarte natural frequency, rad/s.
    pub omega: f64,
    /// Each foot's phase: a swing foot has no held direction.
    pub phase: [FootPhase; 4],
}

/// How `M⁻¹` is applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The generated `mass_matrix_inverse` kernel, one matrix-vector product per vector.
    Inverse,
    /// A dense Cholesky factor of the `mass_matrix` kernel, two triangular solves per vector.
    Cholesky,
}

/// `M⁻¹` at one `q`, ready to apply.
enum MassSolve {
    /// `M⁻¹` (18×18, symmetric).
    Inverse([[f64; 18]; 18]),
    /// The lower Cholesky factor `L` of `M = L Lᵀ`.
    Cholesky([[f64; 18]; 18]),
}

impl MassSolve {
    /// None if `M` is not positive definite (noticed by the Cholesky factor only).
    fn new(q: &[f64; 18], method: Method) -> Option<MassSolve> {
        let mut m = [[0.0; 18]; 18];
        match method {
            Method::Inverse => {
                Generated.mass_matrix_inverse(q, &mut m);
                Some(MassSolve::Inverse(m))
            }
            Method::Cholesky => {
                Generated.mass_matrix(q, &mut m);
                cholesky(&mut m, 18).then_some(MassSolve::Cholesky(m))
            }
        }
    }

    /// `M⁻¹ b`.
    #[inline]
    fn apply(&self, b: &[f64; 18]) -> [f64; 18] {
        match self {
            // Row j of the symmetric M⁻¹ is its column j: a sum of rows, which vectorises.
            MassSolve::Inverse(inv) => {
                let mut x = [0.0; 18];
                for (row, b_j) in inv.iter().zip(b) {
                    for (x_i, m_ij) in x.iter_mut().zip(row) {
                        *x_i += m_ij * b_j;
                    }
                }
                x
            }
            MassSolve::Cholesky(l) => {
                let mut x = *b;
                solve(l, 18, &mut x);
                x
            }
        }
    }
}

/// One held direction: a foot and a unit world vector.
#[derive(Clone, Copy)]
struct Held {
    foot: usize,
    dir: Vector3<f64>,
}

/// The kernel values the evaluation needs.
struct Terms {
    /// `[0₆; τ] − V − G + Q`, then plus the spring forces.
    rhs: [f64; 18],
    jac: [[f64; 18]; 12],
    bias: [f64; 12],
    feet: [[f64; 3]; 4],
}

fn terms(
    q: &[f64; 18],
    qd: &[f64; 18],
    tau: &[f64; 12],
    q_push: &[f64; 18],
    contact: Option<&Ground>,
) -> Terms {
    let k = Generated;
    let (mut v, mut g) = ([0.0; 18], [0.0; 18]);
    let mut t = Terms { rhs: [0.0; 18], jac: [[0.0; 18]; 12], bias: [0.0; 12], feet: [[0.0; 3]; 4] };
    k.coriolis(q, qd, &mut v);
    k.gravity(q, &mut g);
    t.rhs = std::array::from_fn(|i| q_push[i] - v[i] - g[i] + if i >= 6 { tau[i - 6] } else { 0.0 });
    if let Some(ground) = contact {
        let normals = ground.normals();
        k.foot_jacobian(q, &normals, &mut t.jac);
        k.foot_bias(q, qd, &normals, &mut t.bias);
        k.feet(q, &normals, &mut t.feet);
    }
    t
}

/// The row `dᵀ J_foot` (18).
fn row(t: &Terms, h: &Held) -> [f64; 18] {
    let j = &t.jac[3 * h.foot..3 * h.foot + 3];
    std::array::from_fn(|i| h.dir[0] * j[0][i] + h.dir[1] * j[1][i] + h.dir[2] * j[2][i])
}

/// At most three held directions for each of the four feet.
const MAX_HELD: usize = 12;

/// The held directions of a contact model, in foot order: the first `n` of the array.
struct HeldSet {
    held: [Held; MAX_HELD],
    n: usize,
}

impl HeldSet {
    fn new(c: &Contacts) -> HeldSet {
        let frame = &c.ground.frame;
        let (dirs, count): ([Vector3<f64>; 3], usize) = match c.model {
            ContactModel::Free => ([Vector3::zeros(); 3], 0),
            ContactModel::Held => ([Vector3::x(), Vector3::y(), Vector3::z()], 3),
            ContactModel::Soft => {
                ([frame.column(0).into_owned(), frame.column(1).into_owned(), Vector3::zeros()], 2)
            }
        };
        let mut set = HeldSet { held: [Held { foot: 0, dir: Vector3::zeros() }; MAX_HELD], n: 0 };
        for foot in (0..4).filter(|&foot| c.phase[foot] == FootPhase::Stance) {
            for &dir in &dirs[..count] {
                set.held[set.n] = Held { foot, dir };
                set.n += 1;
            }
        }
        set
    }

    fn as_slice(&self) -> &[Held] {
        &self.held[..self.n]
    }

    /// Each held direction's row `dᵀJ` of the foot Jacobian.
    fn rows(&self, t: &Terms) -> [[f64; 18]; MAX_HELD] {
        let mut rows = [[0.0; 18]; MAX_HELD];
        for (r, h) in rows.iter_mut().zip(self.as_slice()) {
            *r = row(t, h);
        }
        rows
    }

    /// Adds each direction's component `values[k]` (N or N·s) along it to its foot's vector in `feet` (world).
    fn add_to_feet(&self, values: &[f64; MAX_HELD], feet: &mut [[f64; 3]; 4]) {
        for (h, v) in self.as_slice().iter().zip(values) {
            for (f, d) in feet[h.foot].iter_mut().zip(h.dir.iter()) {
                *f += d * v;
            }
        }
    }
}

/// Adds the soft-ground spring-damper forces to `t.rhs`; returns them (world, N).
fn add_springs(c: &Contacts, t: &mut Terms, qd: &[f64; 18]) -> [[f64; 3]; 4] {
    let n = c.ground.normal();
    let mut forces = [[0.0; 3]; 4];
    for (foot, force) in forces.iter_mut().enumerate() {
        let normal = row(t, &Held { foot, dir: n });
        let depth = -c.ground.height(&Vector3::from(t.feet[foot]));
        // Only a foot in the ground feels the spring and its damper (a damper reaching out
        // above the surface would push a foot that comes down before it arrives).
        let f_n = match depth > 0.0 {
            true => (c.ground.stiffness * depth - c.ground.damping * dot(&normal, qd)).max(0.0),
            false => 0.0,
        };
        for (r, n_i) in t.rhs.iter_mut().zip(&normal) {
            *r += f_n * n_i;
        }
        *force = (n * f_n).into();
    }
    forces
}

/// `q̈` and the true contact forces at `(q, q̇)` with torques `tau` (N·m) and the
/// push's generalized force `q_push`, `M⁻¹` applied by `method`; `time` (s) only labels errors.
pub(crate) fn evaluate(
    c: &Contacts,
    state: (&[f64; 18], &[f64; 18]),
    tau: &[f64; 12],
    q_push: &[f64; 18],
    time: f64,
    method: Method,
) -> Result<([f64; 18], [[f64; 3]; 4]), SimError> {
    let (q, qd) = state;
    let ground = (c.model != ContactModel::Free).then_some(&c.ground);
    let mut t = terms(q, qd, tau, q_push, ground);
    let mut forces = match c.model {
        ContactModel::Soft => add_springs(c, &mut t, qd),
        _ => [[0.0; 3]; 4],
    };
    let mass = MassSolve::new(q, method).ok_or(SimError::Singular { what: "mass matrix", time })?;
    let mut qdd = mass.apply(&t.rhs);
    let held = HeldSet::new(c);
    if held.n == 0 {
        return Ok((qdd, forces));
    }
    let rows = held.rows(&t);
    let mut target = [0.0; MAX_HELD];
    for ((b, h), r) in target.iter_mut().zip(held.as_slice()).zip(&rows) {
        *b = baumgarte_rhs(c, &t, h, r, qd);
    }
    let lambda = constrain(&mass, (&rows, held.n), &target, &mut qdd)
        .ok_or(SimError::Singular { what: "contact Schur complement", time })?;
    held.add_to_feet(&lambda, &mut forces);
    Ok((qdd, forces))
}

/// Makes `v` (18) satisfy `D v = b` (`D`: the first `m` of `rows`, `b`: the
/// first `m` entries of `target`) by the inertia-weighted correction
/// `v += M⁻¹ Dᵀ λ` with `(D M⁻¹ Dᵀ) λ = b − D v`; returns `λ` (its first `m` entries), or
/// None if the complement is singular. With `v = M⁻¹ h` this is the
/// constrained `q̈` and `λ` the force components (N); with `v = q̇⁻` and
/// `b = 0`, the plastic impact and its impulses (N·s).
fn constrain(
    mass: &MassSolve,
    (rows, m): (&[[f64; 18]; MAX_HELD], usize),
    target: &[f64; MAX_HELD],
    v: &mut [f64; 18],
) -> Option<[f64; MAX_HELD]> {
    let mut minv_dt = [[0.0; 18]; MAX_HELD];
    for (y, r) in minv_dt.iter_mut().zip(&rows[..m]) {
        *y = mass.apply(r);
    }
    let mut schur = [[0.0; MAX_HELD]; MAX_HELD];
    let mut lambda = [0.0; MAX_HELD];
    for k in 0..m {
        // The lower triangle: all that `cholesky` reads of the symmetric complement.
        for l in 0..=k {
            schur[k][l] = dot(&rows[k], &minv_dt[l]);
        }
        lambda[k] = target[k] - dot(&rows[k], v);
    }
    if !cholesky(&mut schur, m) {
        return None;
    }
    solve(&schur, m, &mut lambda);
    for (y, l) in minv_dt[..m].iter().zip(&lambda) {
        for i in 0..18 {
            v[i] += y[i] * l;
        }
    }
    Some(lambda)
}

/// `−d·J̇q̇ − 2ω d·(J q̇) − ω² d·e` for one held direction with row `dᵀJ`, with
/// the position error `e = p − p_anchor` of the contact point. A rolling ball's
/// contact point moves along the ground by `r·Δθ` while its material point is
/// held (`J q̇ = 0`), so for a ball only the error along the normal is
/// corrected and the tangential constraint is held at the velocity level.
fn baumgarte_rhs(c: &Contacts, t: &Terms, h: &Held, row: &[f64; 18], qd: &[f64; 18]) -> f64 {
    let f = h.foot;
    let bias: f64 = (0..3).map(|r| h.dir[r] * t.bias[3 * f + r]).sum();
    let error: f64 = if c.radius[f] == 0.0 {
        (0..3).map(|r| h.dir[r] * (t.feet[f][r] - c.anchors[f][r])).sum()
    } else {
        let n = c.ground.normal();
        let e = Vector3::from(t.feet[f]) - Vector3::from(c.anchors[f]);
        h.dir.dot(&(n * n.dot(&e)))
    };
    let w = c.omega;
    -bias - 2.0 * w * dot(row, qd) - w * w * error
}

/// The plastic impact of a touch-down: `q̇⁺ = q̇⁻ − M⁻¹Dᵀ(D M⁻¹ Dᵀ)⁻¹ D q̇⁻`,
/// the inertia-weighted projection of `q̇⁻` onto the held directions `D` of
/// `c` (every stance foot, the one touching down included), `M⁻¹` applied by
/// `method`. Returns `q̇⁺` and the impulse the ground gives each foot (world,
/// N·s), or None if `M` or the complement is singular.
pub(crate) fn plastic_impact(
    c: &Contacts,
    q: &[f64; 18],
    qd: &[f64; 18],
    method: Method,
) -> Option<([f64; 18], [[f64; 3]; 4])> {
    let t = terms(q, qd, &[0.0; 12], &[0.0; 18], Some(&c.ground));
    let mass = MassSolve::new(q, method)?;
    let held = HeldSet::new(c);
    let mut after = *qd;
    let impulse = constrain(&mass, (&held.rows(&t), held.n), &[0.0; MAX_HELD], &mut after)?;
    let mut on_feet = [[0.0; 3]; 4];
    held.add_to_feet(&impulse, &mut on_feet);
    Some((after, on_feet))
}
