//! The solves of [`super::Kernels::forward_dynamics_derivatives`]: `M X = B`
//! for all 57 right-hand sides at once, with the sparse factors `M = Lᵀ D L`
//! (Featherstone, *RBDA* Table 6.4): a backward pass with `Lᵀ`, the scaling
//! by `D⁻¹` and a forward pass with `L`, walking the tree, on rows of
//! right-hand sides in vectors of four ([`F4`]).
//!
//! A row holds the columns in the output's order, in aligned blocks of
//! vectors: `∂q̈/∂q`'s three of the base orientation (its first three, of the
//! base position, are zero), its twelve of the legs, `∂q̈/∂q̇`'s six of the
//! base and twelve of the legs, the twelve of `∂q̈/∂τ` and those of `∂q̈/∂F`.
//! Each pass goes a vector at a time through the rows it touches, so that
//! one pass over memory does a leg's whole backward pass, or the base's six
//! rows (in registers), and the forward pass writes its results straight
//! into the output.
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
use std::mem::MaybeUninit;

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

/// The rows by coordinate, solved in place, then written into `out`.
#[inline(always)]
fn solve<const F: bool>(
    v: Lanes<F>,
    factors: &ForwardDynamicsParts,
    rnea: &RneaDerivativeOutputs,
    out: &mut FdDerivativeOutputs,
) {
    let lower = &factors.lower;
    let mut rows = [const { MaybeUninit::<Row<F>>::uninit() }; NV];
    for (i, row) in rows.iter_mut().enumerate() {
        right_hand_side(v, factors, rnea, i, row);
    }
    // SAFETY: `right_hand_side` wrote every vector of every row (it writes
    // a whole `Row`), and `MaybeUninit<Row<F>>` has the layout of `Row<F>`.
    let rows = unsafe { &mut *rows.as_mut_ptr().cast::<[Row<F>; NV]>() };
    backward_leg::<0, F>(v, lower, &factors.inv_diagonal, rows);
    backward_leg::<1, F>(v, lower, &factors.inv_diagonal, rows);
    backward_leg::<2, F>(v, lower, &factors.inv_diagonal, rows);
    backward_leg::<3, F>(v, lower, &factors.inv_diagonal, rows);
    base(v, lower, &factors.inv_diagonal, rows);
    out.qdd = factors.qdd;
    forward(v, lower, rows, out);
}

/// Row `i` of `B`: `−(∂τ/∂q − ∂(JᵀF)/∂q)`, `−∂τ/∂q̇`, `[0; I]` and `Jᵀ`.
#[inline(always)]
fn right_hand_side<const F: bool>(
    v: Lanes<F>,
    factors: &ForwardDynamicsParts,
    rnea: &RneaDerivativeOutputs,
    i: usize,
    row: &mut MaybeUninit<Row<F>>,
) {
    let four = |x: &[f64], c: usize| -> [f64; 4] { x[c..c + 4].try_into().expect("four entries") };
    let contact = &factors.contact_force_derivatives[i];
    let dq = |c: usize| v.vector(four(contact, c)) - v.vector(four(&rnea.dtau_dq[i], c));
    let dqd = |c: usize| -v.vector(four(&rnea.dtau_dqd[i], c));
    let j = &factors.foot_jacobian;
    let jt = |r: usize| v.vector([j[r][i], j[r + 1][i], j[r + 2][i], j[r + 3][i]]);
    let tau = |w: usize| match i.checked_sub(6 + 4 * w) {
        Some(k) if k < 4 => v.vector(UNITS[k]),
        _ => v.splat(0.0),
    };
    // In the order of the blocks (`DQ_BASE`, ...). The unused lanes of the
    // base's blocks hold other columns' values; the lanes never mix and they
    // are overwritten in the output.
    row.write([
        dq(3),
        dq(6),
        dq(10),
        dq(14),
        dqd(0),
        dqd(4),
        dqd(6),
        dqd(10),
        dqd(14),
        tau(0),
        tau(1),
        tau(2),
        jt(0),
        jt(4),
        jt(8),
    ]);
}

/// The unit vectors of four lanes, for `[0; I]`: a constant to load, not
/// lanes stored one by one and loaded as a vector (which stalls the load).
const UNITS: [[f64; 4]; 4] =
    [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];

/// The vectors of a row where each leg's joints' rows can be nonzero
/// before the forward pass: the base's columns and the leg's own.
const SUPPORT: [[bool; WIDTH]; LEGS] = {
    let mut support = [[false; WIDTH]; LEGS];
    let mut l = 0;
    while l < LEGS {
        support[l][DQ_BASE] = true;
        support[l][DQD_BASE] = true;
        support[l][DQD_BASE + 1] = true;
        let blocks = [DQ_LEGS, DQD_LEGS, TAU, FORCE];
        let mut b = 0;
        while b < blocks.len() {
            let mut w = 3 * l / 4;
            while w <= (3 * l + 2) / 4 {
                support[l][blocks[b] + w] = true;
                w += 1;
            }
            b += 1;
        }
        l += 1;
    }
    support
};

/// Leg `L`'s part of the backward pass (`Lᵀ z = y`, knee to hip, each row
/// once final taken out of its ancestors' rows: `z_a −= L_ia z_i`) and of the
/// scaling by `D⁻¹`, on the leg's support only, a vector at a time.
#[inline(always)]
fn backward_leg<const L: usize, const F: bool>(
    v: Lanes<F>,
    lower: &Lower,
    inv_diagonal: &[f64; NV],
    rows: &mut [Row<F>; NV],
) {
    let [hip, thigh, knee] = [6 + 3 * L, 7 + 3 * L, 8 + 3 * L];
    let c = |i: usize| -> [F4<F>; 8] { std::array::from_fn(|d| v.splat(lower[i][d])) };
    let (c0, c1, c2) = (c(hip), c(thigh), c(knee));
    let d = |i: usize| v.splat(inv_diagonal[i]);
    let (d0, d1, d2) = (d(hip), d(thigh), d(knee));
    for w in (0..WIDTH).filter(|&w| SUPPORT[L][w]) {
        let z2 = rows[knee][w];
        let z1 = F4::nmadd(c2[7], z2, rows[thigh][w]);
        let z0 = F4::nmadd(c1[6], z1, F4::nmadd(c2[6], z2, rows[hip][w]));
        for (p, &b) in BASE_CHAIN.iter().enumerate() {
            rows[b][w] = F4::nmadd(c0[p], z0, F4::nmadd(c1[p], z1, F4::nmadd(c2[p], z2, rows[b][w])));
        }
        (rows[hip][w], rows[thigh][w], rows[knee][w]) = (z0 * d0, z1 * d1, z2 * d2);
    }
}

/// The base's rows, after the legs' backward passes: the rest of the
/// backward pass, the scaling and the forward pass (`L x = z`, from the world
/// in: `x_i −= L_ia x_a`), a vector of the six rows at a time in registers,
/// each row's latest term added last (the shortest chain of dependent steps).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // `w` indexes six rows of `rows`, each read and written
fn base<const F: bool>(v: Lanes<F>, lower: &Lower, inv_diagonal: &[f64; NV], rows: &mut [Row<F>; NV]) {
    let b = BASE_CHAIN;
    for w in 0..WIDTH {
        let mut x = [v.splat(0.0); 6];
        for p in 0..6 {
            x[p] = rows[b[p]][w];
        }
        for p in (0..6).rev() {
            for c in (p + 1..6).rev() {
                x[p] = F4::nmadd(v.splat(lower[b[c]][p]), x[c], x[p]);
            }
        }
        for p in 0..6 {
            x[p] = x[p] * v.splat(inv_diagonal[b[p]]);
        }
        for p in 0..6 {
            for a in 0..p {
                x[p] = F4::nmadd(v.splat(lower[b[p]][a]), x[a], x[p]);
            }
            rows[b[p]][w] = x[p];
        }
    }
}

/// The legs' forward pass, written into `out` with the base's rows, block
/// by block (see [`forward_block`]).
#[inline(always)]
fn forward<const F: bool>(v: Lanes<F>, lower: &Lower, rows: &[Row<F>; NV], out: &mut FdDerivativeOutputs) {
    for row in &mut out.dqdd_dq {
        row[..3].fill(0.0);
    }
    // The base's blocks first: their unused lanes land on the legs' first
    // columns, which the legs' blocks then overwrite.
    forward_block(v, lower, rows, DQ_BASE..DQ_LEGS, &mut out.dqdd_dq, 3);
    forward_block(v, lower, rows, DQ_LEGS..DQD_BASE, &mut out.dqdd_dq, 6);
    forward_block(v, lower, rows, DQD_BASE..DQD_LEGS, &mut out.dqdd_dqd, 0);
    forward_block(v, lower, rows, DQD_LEGS..TAU, &mut out.dqdd_dqd, 6);
    forward_block(v, lower, rows, TAU..FORCE, &mut out.dqdd_dtau, 0);
    forward_block(v, lower, rows, FORCE..WIDTH, &mut out.dqdd_dforces, 0);
}

/// The vectors `ws` of every row into `dst` from column `col` on, four
/// columns a vector: the base's rows as they are, the legs' after their
/// forward pass (`L x = z`, hip to knee: over the six base ancestors, then
/// the leg's joints above).
#[inline(always)]
fn forward_block<const F: bool, const N: usize>(
    v: Lanes<F>,
    lower: &Lower,
    rows: &[Row<F>; NV],
    ws: std::ops::Range<usize>,
    dst: &mut [[f64; N]; NV],
    col: usize,
) {
    let mut put = |i: usize, c: usize, x: F4<F>| dst[i][c..c + 4].copy_from_slice(&x.lanes());
    for (k, w) in ws.clone().enumerate() {
        for &b in &BASE_CHAIN {
            put(b, col + 4 * k, rows[b][w]);
        }
    }
    for l in 0..LEGS {
        let [hip, thigh, knee] = [6 + 3 * l, 7 + 3 * l, 8 + 3 * l];
        let c = |i: usize| -> [F4<F>; 8] { std::array::from_fn(|d| v.splat(lower[i][d])) };
        let (c0, c1, c2) = (c(hip), c(thigh), c(knee));
        for (k, w) in ws.clone().enumerate() {
            let less_base = |c: &[F4<F>; 8], i: usize| {
                let mut acc = rows[i][w];
                for p in 0..6 {
                    acc = F4::nmadd(c[p], rows[BASE_CHAIN[p]][w], acc);
                }
                acc
            };
            let x0 = less_base(&c0, hip);
            let x1 = F4::nmadd(c1[6], x0, less_base(&c1, thigh));
            let x2 = F4::nmadd(c2[7], x1, F4::nmadd(c2[6], x0, less_base(&c2, knee)));
            put(hip, col + 4 * k, x0);
            put(thigh, col + 4 * k, x1);
            put(knee, col + 4 * k, x2);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::{ancestor, MAX_ANCESTORS};

    /// Uniform in `[-1, 1)` from a xorshift state.
    fn uniform(s: &mut u64) -> f64 {
        *s ^= *s << 13;
        *s ^= *s >> 7;
        *s ^= *s << 17;
        (*s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// Whether column `c` (a coordinate) can be nonzero in row `i`: the
    /// base's columns everywhere, a leg's in the base's and its own rows.
    fn coupled(i: usize, c: usize) -> bool {
        i < 6 || c < 6 || (i - 6) / 3 == (c - 6) / 3
    }

    /// Random factors and right-hand sides with the kernels' structural zeros.
    fn inputs(seed: u64) -> (ForwardDynamicsParts, RneaDerivativeOutputs) {
        let mut s = seed;
        let mut f = ForwardDynamicsParts::default();
        let mut r = RneaDerivativeOutputs::default();
        for i in 0..NV {
            for d in 0..MAX_ANCESTORS {
                if ancestor(i, d).is_some() {
                    f.lower[i][d] = 0.5 * uniform(&mut s);
                }
            }
            f.inv_diagonal[i] = 1.0 / (1.5 + uniform(&mut s));
            f.qdd[i] = uniform(&mut s);
            for c in 3..NV {
                if coupled(i, c) {
                    r.dtau_dq[i][c] = uniform(&mut s);
                    f.contact_force_derivatives[i][c] = uniform(&mut s);
                }
            }
            for c in 0..NV {
                if coupled(i, c) {
                    r.dtau_dqd[i][c] = uniform(&mut s);
                }
            }
        }
        for (k, row) in f.foot_jacobian.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate() {
                if coupled(6 + k, c) {
                    *x = uniform(&mut s);
                }
            }
        }
        (f, r)
    }

    /// `M = Lᵀ D L` from the factors, dense.
    fn mass_matrix(f: &ForwardDynamicsParts) -> [[f64; NV]; NV] {
        let mut l = [[0.0; NV]; NV];
        for (i, l) in l.iter_mut().enumerate() {
            l[i] = 1.0;
            for d in 0..MAX_ANCESTORS {
                if let Some(a) = ancestor(i, d) {
                    l[a] = f.lower[i][d];
                }
            }
        }
        std::array::from_fn(|r| {
            std::array::from_fn(|c| (0..NV).map(|k| l[k][r] * l[k][c] / f.inv_diagonal[k]).sum())
        })
    }

    /// `M X = B` column by column, `B` built from the inputs as the kernel
    /// documents it, for the portable build and, on a CPU with them, AVX + FMA.
    #[test]
    fn solves_the_system() {
        for seed in 1..20 {
            let (f, r) = inputs(0x9E37_79B9_7F4A_7C15 ^ seed);
            let m = mass_matrix(&f);
            let mut outs = vec![];
            let mut out = FdDerivativeOutputs::default();
            // SAFETY: without `F`, vectors need no target feature.
            solve(unsafe { Lanes::<false>::new() }, &f, &r, &mut out);
            outs.push(out.clone());
            #[cfg(target_arch = "x86_64")]
            if std::is_x86_feature_detected!("avx") && std::is_x86_feature_detected!("fma") {
                // SAFETY: the CPU has AVX and FMA, checked just above.
                unsafe { solve_avx_fma(&f, &r, &mut out) };
                outs.push(out.clone());
            }
            for out in &outs {
                assert_eq!(out.qdd, f.qdd);
                let check = |x: &dyn Fn(usize) -> f64, b: &dyn Fn(usize) -> f64| {
                    for (i, m) in m.iter().enumerate() {
                        let mx: f64 = (0..NV).map(|k| m[k] * x(k)).sum();
                        assert!((mx - b(i)).abs() <= 1e-11 * (1.0 + b(i).abs()), "row {i}: {mx} vs {}", b(i));
                    }
                };
                for c in 0..NV {
                    check(&|k| out.dqdd_dq[k][c], &|i| f.contact_force_derivatives[i][c] - r.dtau_dq[i][c]);
                    check(&|k| out.dqdd_dqd[k][c], &|i| -r.dtau_dqd[i][c]);
                }
                for c in 0..12 {
                    check(&|k| out.dqdd_dtau[k][c], &|i| if i == 6 + c { 1.0 } else { 0.0 });
                    check(&|k| out.dqdd_dforces[k][c], &|i| f.foot_jacobian[c][i]);
                }
            }
        }
    }
}
