//! Forward dynamics with the contact models, on the generated kernels.
//!
//! `M q̈ + V + G = [0₆; τ] + Jᵀ F + Q_push`. Held feet are bilateral
//! constraints on the foot acceleration with Baumgarte stabilisation,
//! `d·(J q̈ + J̇q̇) = −2ω d·(J q̇) − ω² d·(p − p_anchor)` for each held direction
//! `d`; the multipliers are the contact-force components along `d`. They are
//! found from the Cholesky factor of `M` and the Schur complement
//! `D M⁻¹ Dᵀ` (D: the held rows), then `q̈ = M⁻¹ (h + Dᵀ λ)`.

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

/// One held direction: a foot and a unit world vector.
struct Held {
    foot: usize,
    dir: Vector3<f64>,
}

/// The kernel values the evaluation needs.
struct Terms {
    mass: [[f64; 18]; 18],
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
    let mut t = Terms {
        mass: [[0.0; 18]; 18],
        rhs: [0.0; 18],
        jac: [[0.0; 18]; 12],
        bias: [0.0; 12],
        feet: [[0.0; 3]; 4],
    };
    k.mass_matrix(q, &mut t.mass);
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

/// The held directions of a contact model.
fn held_directions(c: &Contacts) -> Vec<Held> {
    let dirs: Vec<Vector3<f64>> = match c.model {
        ContactModel::Free => Vec::new(),
        ContactModel::Held => vec![Vector3::x(), Vector3::y(), Vector3::z()],
        ContactModel::Soft => {
            vec![c.ground.frame.column(0).into_owned(), c.ground.frame.column(1).into_owned()]
        }
    };
    (0..4)
        .filter(|&foot| c.phase[foot] == FootPhase::Stance)
        .flat_map(|foot| dirs.iter().map(move |&dir| Held { foot, dir }))
        .collect()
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
/// push's generalized force `q_push`; `time` (s) only labels errors.
pub(crate) fn evaluate(
    c: &Contacts,
    state: (&[f64; 18], &[f64; 18]),
    tau: &[f64; 12],
    q_push: &[f64; 18],
    time: f64,
) -> Result<([f64; 18], [[f64; 3]; 4]), SimError> {
    let (q, qd) = state;
    let ground = (c.model != ContactModel::Free).then_some(&c.ground);
    let mut t = terms(q, qd, tau, q_push, ground);
    let mut forces = match c.model {
        ContactModel::Soft => add_springs(c, &mut t, qd),
        _ => [[0.0; 3]; 4],
    };
    let mut chol = t.mass;
    if !cholesky(&mut chol, 18) {
        return Err(SimError::Singular { what: "mass matrix", time });
    }
    let mut qdd = t.rhs;
    solve(&chol, 18, &mut qdd);
    let held = held_directions(c);
    if held.is_empty() {
        return Ok((qdd, forces));
    }
    let lambda = multipliers(c, &t, &held, (&chol, &mut qdd), qd)
        .ok_or(SimError::Singular { what: "contact Schur complement", time })?;
    for (h, l) in held.iter().zip(lambda) {
        for (f, d) in forces[h.foot].iter_mut().zip(h.dir.iter()) {
            *f += d * l;
        }
    }
    Ok((qdd, forces))
}

/// Solves `(D M⁻¹ Dᵀ) λ = b − D M⁻¹ h` and turns `qdd` from `M⁻¹ h` into
/// `M⁻¹ (h + Dᵀ λ)`; returns `λ` (N), or None if the complement is singular.
fn multipliers(
    c: &Contacts,
    t: &Terms,
    held: &[Held],
    (chol, qdd): (&[[f64; 18]; 18], &mut [f64; 18]),
    qd: &[f64; 18],
) -> Option<Vec<f64>> {
    let m = held.len();
    let rows: Vec<[f64; 18]> = held.iter().map(|h| row(t, h)).collect();
    let minv_dt: Vec<[f64; 18]> = rows
        .iter()
        .map(|r| {
            let mut y = *r;
            solve(chol, 18, &mut y);
            y
        })
        .collect();
    let mut schur = [[0.0; 12]; 12];
    let mut lambda = [0.0; 12];
    for k in 0..m {
        for l in 0..m {
            schur[k][l] = dot(&rows[k], &minv_dt[l]);
        }
        lambda[k] = baumgarte_rhs(c, t, &held[k], &rows[k], qd) - dot(&rows[k], qdd);
    }
    if !cholesky(&mut schur, m) {
        return None;
    }
    solve(&schur, m, &mut lambda);
    for (y, l) in minv_dt.iter().zip(&lambda) {
        for i in 0..18 {
            qdd[i] += y[i] * l;
        }
    }
    Some(lambda[..m].to_vec())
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
/// `c` (every stance foot, the one touching down included). Returns `q̇⁺` and
/// the impulse the ground gives each foot (world, N·s), or None if the
/// complement is singular.
pub(crate) fn plastic_impact(
    c: &Contacts,
    q: &[f64; 18],
    qd: &[f64; 18],
) -> Option<([f64; 18], [[f64; 3]; 4])> {
    let mut t = terms(q, qd, &[0.0; 12], &[0.0; 18], Some(&c.ground));
    let mut chol = t.mass;
    if !cholesky(&mut chol, 18) {
        return None;
    }
    let held = held_directions(c);
    t.rhs = [0.0; 18];
    let rows: Vec<[f64; 18]> = held.iter().map(|h| row(&t, h)).collect();
    let minv_dt: Vec<[f64; 18]> = rows
        .iter()
        .map(|r| {
            let mut y = *r;
            solve(&chol, 18, &mut y);
            y
        })
        .collect();
    let m = held.len();
    let mut schur = [[0.0; 12]; 12];
    let mut impulse = [0.0; 12];
    for k in 0..m {
        for l in 0..m {
            schur[k][l] = dot(&rows[k], &minv_dt[l]);
        }
        impulse[k] = -dot(&rows[k], qd);
    }
    if !cholesky(&mut schur, m) {
        return None;
    }
    solve(&schur, m, &mut impulse);
    let mut after = *qd;
    let mut on_feet = [[0.0; 3]; 4];
    for ((h, y), p) in held.iter().zip(&minv_dt).zip(&impulse) {
        for i in 0..18 {
            after[i] += y[i] * p;
        }
        for (f, d) in on_feet[h.foot].iter_mut().zip(h.dir.iter()) {
            *f += d * p;
        }
    }
    Some((after, on_feet))
}
