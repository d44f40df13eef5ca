//! The solves of [`super::Kernels::forward_dynamics_derivatives`]: `M X = B`
//! for all 57 right-hand sides at once, with the sparse factors `M = Lᵀ D L`
//! (Featherstone, *RBDA* Table 6.4): a backward pass with `Lᵀ`, the scaling
//! by `D⁻¹` and a forward pass with `L`, walking the tree, each step a whole
//! row of right-hand sides in vectors of four ([`F4`]).
//!
//! A row holds the columns in the output's order, in aligned blocks of
//! vectors: `∂q̈/∂q`'s three of the base orientation (its first three, of the
//! base position, are zero), its twelve of the legs, `∂q̈/∂q̇`'s six of the
//! base and twelve of the legs, the twelve of `∂q̈/∂τ` and those of `∂q̈/∂F`.
//!
//! Every leg is a chain of three joints from the base, so a leg joint's rows
//! of `∂τ/∂q`, `∂(JᵀF)/∂q`, `∂τ/∂q̇`, `[0; I]` and `Jᵀ` are zero in the other
//! legs' columns, and nothing depends on where the base is (the first three
//! columns of `∂τ/∂q` and `∂(JᵀF)/∂q` are zero); `tests/tests/optimal_control.rs`
//! checks both. The backward pass only moves a row into its ancestors', so
//! until the forward pass a leg joint's row stays zero outside its leg's and
//! the base's columns, and the backward pass and the scaling skip those vectors.

use super::{FdDerivativeOutputs, ForwardDynamicsParts, RneaDerivativeOutputs, BASE_CHAIN, F4};
use crate::model::{LEGS, NV};

/// Where each block of a row starts, in vectors: `∂q̈/∂q` of the base
/// orientation (three columns and one unused) and of the legs, `∂q̈/∂q̇` of the
/// base (six and two unused) and of the legs, `∂q̈/∂τ` and `∂q̈/∂F`.
const DQ_BASE: usize = 0;
const DQ_LEGS: usize = 1;
const DQD_BASE: usize = 4;
const DQD_LEGS: usize = 6;
const TAU: usize = 9;
const FORCE: usize = 12;
/// Vectors in a row (60 columns, 57 used).
const WIDTH: usize = 15;

/// One coordinate's row of right-hand sides.
type Row<const F: bool> = [F4<F>; WIDTH];
type Matrix = [[f64; NV]; NV];
type Lower = [[f64; super::MAX_ANCESTORS]; NV];

/// Permission to make vectors `F4<F>`: with `F`, the CPU has AVX and FMA.
#[derive(Clone, Copy)]
struct Lanes<const F: bool>(());

impl<const F: bool> Lanes<F> {
    /// # Safety
    /// With `F`, the CPU must have AVX and FMA.
    unsafe fn new() -> Self {
        Lanes(())
    }
    #[inline(always)]
    fn splat(self, x: f64) -> F4<F> {
        // SAFETY: `self` exists only where `F4<F>` may be made (see `new`).
        unsafe { F4::splat(x) }
    }
    #[inline(always)]
    fn vector(self, x: [f64; 4]) -> F4<F> {
        // SAFETY: as in `splat`.
        unsafe { F4::new(x) }
    }
}

/// Writes `out` from the kernels' outputs (see the module documentation).
/// Runs an AVX + FMA build when the CPU has both, like the generated kernels.
pub(super) fn forward_dynamics_derivatives(
    factors: &ForwardDynamicsParts,
    rnea: &RneaDerivativeOutputs,
    out: &mut FdDerivativeOutputs,
) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx") && std::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU supports AVX and FMA, checked just above.
        return unsafe { solve_avx_fma(factors, rnea, out) };
    }
    // SAFETY: without `F`, vectors need no target feature.
    solve(unsafe { Lanes::<false>::new() }, factors, rnea, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,fma")]
unsafe fn solve_avx_fma(
    factors: &ForwardDynamicsParts,
    rnea: &RneaDerivativeOutputs,
    out: &mut FdDerivativeOutputs,
) {
    // SAFETY: the caller checked that the CPU has AVX and FMA.
    solve(unsafe { Lanes::<true>::new() }, factors, rnea, out)
}

/// The rows by coordinate, solved in place.
#[inline(always)]
fn solve<const F: bool>(
    v: Lanes<F>,
    factors: &ForwardDynamicsParts,
    rnea: &RneaDerivativeOutputs,
    out: &mut FdDerivativeOutputs,
) {
    let lower = &factors.lower;
    let mut rows = [[v.splat(0.0); WIDTH]; NV];
    // `Jᵀ`, for the force columns.
    let mut jt = [[0.0; 12]; NV];
    for (r, j) in factors.foot_jacobian.iter().enumerate() {
        for (c, &x) in j.iter().enumerate() {
            jt[c][r] = x;
        }
    }
    for (i, row) in rows.iter_mut().enumerate() {
        right_hand_side(v, &jt, rnea, &factors.contact_force_derivatives, i, row);
    }
    backward_leg::<0, F>(v, lower, &factors.inv_diagonal, &mut rows);
    backward_leg::<1, F>(v, lower, &factors.inv_diagonal, &mut rows);
    backward_leg::<2, F>(v, lower, &factors.inv_diagonal, &mut rows);
    backward_leg::<3, F>(v, lower, &factors.inv_diagonal, &mut rows);
    base(v, lower, &factors.inv_diagonal, &mut rows);
    for l in 0..LEGS {
        forward_leg(v, lower, l, &mut rows);
    }
    out.qdd = factors.qdd;
    for (i, row) in rows.iter().enumerate() {
        store(i, row, out);
    }
}

/// Row `i` of `B`: `−(∂τ/∂q − ∂(JᵀF)/∂q)`, `−∂τ/∂q̇`, `[0; I]` and `Jᵀ`.
#[inline(always)]
fn right_hand_side<const F: bool>(
    v: Lanes<F>,
    jt: &[[f64; 12]; NV],
    rnea: &RneaDerivativeOutputs,
    contact: &Matrix,
    i: usize,
    row: &mut Row<F>,
) {
    let four = |x: &[f64], c: usize| -> [f64; 4] { x[c..c + 4].try_into().expect("four entries") };
    let dq = |c: usize| v.vector(four(&contact[i], c)) - v.vector(four(&rnea.dtau_dq[i], c));
    let dqd = |c: usize| -v.vector(four(&rnea.dtau_dqd[i], c));
    // The unused lanes of the base's blocks hold other columns' values; the
    // lanes never mix and they are not stored.
    row[DQ_BASE] = dq(3);
    row[DQD_BASE] = dqd(0);
    row[DQD_BASE + 1] = dqd(4);
    for w in 0..3 {
        row[DQ_LEGS + w] = dq(6 + 4 * w);
        row[DQD_LEGS + w] = dqd(6 + 4 * w);
        row[TAU + w] = v.splat(0.0);
        row[FORCE + w] = v.vector(four(&jt[i], 4 * w));
    }
    if i >= 6 {
        let mut unit = [0.0; 4];
        unit[(i - 6) % 4] = 1.0;
        row[TAU + (i - 6) / 4] = v.vector(unit);
    }
}

/// Calls `f` with the vectors of a row where leg `L`'s joints' rows can be
/// nonzero before the forward pass: the base's columns and the leg's own.
#[inline(always)]
fn leg_support<const L: usize>(mut f: impl FnMut(usize)) {
    f(DQ_BASE);
    f(DQD_BASE);
    f(DQD_BASE + 1);
    for block in [DQ_LEGS, DQD_LEGS, TAU, FORCE] {
        for w in 3 * L / 4..=(3 * L + 2) / 4 {
            f(block + w);
        }
    }
}

/// Leg `L`'s part of the backward pass (`Lᵀ z = y`, knee to hip, each row
/// once final taken out of its ancestors' rows: `z_a −= L_ia z_i`) and of the
/// scaling by `D⁻¹`, on the leg's support only.
#[inline(always)]
fn backward_leg<const L: usize, const F: bool>(
    v: Lanes<F>,
    lower: &Lower,
    inv_diagonal: &[f64; NV],
    rows: &mut [Row<F>; NV],
) {
    let joint = |k: usize| 6 + 3 * L + k;
    for (k, a) in [(2, 1), (2, 0), (1, 0)] {
        let c = v.splat(-lower[joint(k)][6 + a]);
        leg_support::<L>(|w| rows[joint(a)][w] = F4::madd(c, rows[joint(k)][w], rows[joint(a)][w]));
    }
    for (p, &b) in BASE_CHAIN.iter().enumerate() {
        let c: [F4<F>; 3] = std::array::from_fn(|k| v.splat(-lower[joint(k)][p]));
        leg_support::<L>(|w| {
            let acc = F4::madd(c[0], rows[joint(0)][w], rows[b][w]);
            let acc = F4::madd(c[1], rows[joint(1)][w], acc);
            rows[b][w] = F4::madd(c[2], rows[joint(2)][w], acc);
        });
    }
    for k in 0..3 {
        let d = v.splat(inv_diagonal[joint(k)]);
        leg_support::<L>(|w| rows[joint(k)][w] = rows[joint(k)][w] * d);
    }
}

/// The base's rows, after the legs' backward passes: the rest of the
/// backward pass, the scaling and the forward pass (`L x = z`, from the world
/// in: `x_i −= L_ia x_a`).
#[inline(always)]
fn base<const F: bool>(v: Lanes<F>, lower: &Lower, inv_diagonal: &[f64; NV], rows: &mut [Row<F>; NV]) {
    for (p, &b) in BASE_CHAIN.iter().enumerate().rev() {
        for &child in &BASE_CHAIN[p + 1..] {
            axpy(v.splat(-lower[child][p]), child, b, rows);
        }
    }
    for &b in &BASE_CHAIN {
        let d = v.splat(inv_diagonal[b]);
        rows[b].iter_mut().for_each(|x| *x = *x * d);
    }
    for (p, &b) in BASE_CHAIN.iter().enumerate() {
        for (q, &ancestor) in BASE_CHAIN[..p].iter().enumerate() {
            axpy(v.splat(-lower[b][q]), ancestor, b, rows);
        }
    }
}

/// Row `y` += `c` · row `x`, vector by vector.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // `w` indexes two rows of `rows`, one written
fn axpy<const F: bool>(c: F4<F>, x: usize, y: usize, rows: &mut [Row<F>; NV]) {
    for w in 0..WIDTH {
        rows[y][w] = F4::madd(c, rows[x][w], rows[y][w]);
    }
}

/// Leg `l`'s rows of the forward pass, hip to knee, a vector at a time:
/// over the six base ancestors, then the leg's joints above.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // `w` indexes nine rows of `rows`, three written
fn forward_leg<const F: bool>(v: Lanes<F>, lower: &Lower, l: usize, rows: &mut [Row<F>; NV]) {
    let [hip, thigh, knee] = [6 + 3 * l, 7 + 3 * l, 8 + 3 * l];
    let c = |i: usize| -> [F4<F>; 8] { std::array::from_fn(|d| v.splat(-lower[i][d])) };
    let (c0, c1, c2) = (c(hip), c(thigh), c(knee));
    for w in 0..WIDTH {
        let base = |c: &[F4<F>; 8], i: usize| {
            c[..6].iter().zip(&BASE_CHAIN).fold(rows[i][w], |acc, (c, &b)| F4::madd(*c, rows[b][w], acc))
        };
        let x0 = base(&c0, hip);
        let x1 = F4::madd(c1[6], x0, base(&c1, thigh));
        let x2 = F4::madd(c2[7], x1, F4::madd(c2[6], x0, base(&c2, knee)));
        (rows[hip][w], rows[thigh][w], rows[knee][w]) = (x0, x1, x2);
    }
}

/// Coordinate `i`'s row of the solution into `out`'s four matrices.
#[inline(always)]
fn store<const F: bool>(i: usize, row: &Row<F>, out: &mut FdDerivativeOutputs) {
    let lanes = |from: usize, to: usize, dst: &mut [f64]| {
        for (w, dst) in (from..to).zip(dst.chunks_mut(4)) {
            dst.copy_from_slice(&row[w].lanes()[..dst.len()]);
        }
    };
    let (dq, dqd) = (&mut out.dqdd_dq[i], &mut out.dqdd_dqd[i]);
    dq[..3].fill(0.0);
    lanes(DQ_BASE, DQ_LEGS, &mut dq[3..6]);
    lanes(DQ_LEGS, DQD_BASE, &mut dq[6..]);
    lanes(DQD_BASE, DQD_LEGS, &mut dqd[..6]);
    lanes(DQD_LEGS, TAU, &mut dqd[6..]);
    lanes(TAU, FORCE, &mut out.dqdd_dtau[i]);
    lanes(FORCE, WIDTH, &mut out.dqdd_dforces[i]);
}
