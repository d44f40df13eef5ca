//! Sines and cosines of the joint angles, all of a kernel's at once.
//!
//! Every generated kernel starts with the sine and cosine of its 15 angles.
//! As 15 calls to libm's `sin_cos` they were most of the cheaper kernels' time
//! (`G`, the foot Jacobians). [`sin_cos`] evaluates them in one branch-free
//! loop that the compiler vectorises (four angles per AVX instruction):
//! Cody–Waite reduction by π/2 in three parts, then the Taylor series of sine
//! (to r¹⁷) and cosine (to r¹⁸) on |r| ≤ π/4, whose truncation error
//! (< 1e-19) is far below an ulp. Angles beyond [`FAST_RANGE`] rad,
//! infinities and NaN go to `f64::sin_cos`.

use crate::kernels::madd;

/// Largest |angle| (rad) of the polynomial path: quadrant numbers stay below
/// 2¹⁷, so the three-part reduction is exact to an ulp of the reduced angle.
pub const FAST_RANGE: f64 = 1e5;

/// π/2 in three parts: the first two with their low 21 mantissa bits zero, so
/// that `k · part` is exact for integers |k| < 2²¹; their sum is π/2 to about 1e-32.
const PI_2_PARTS: [f64; 3] =
    [1.570_796_326_734_125_6, 6.077_100_506_303_966e-11, 2.022_266_248_795_950_6e-21];

/// Adding and subtracting 1.5 · 2⁵² rounds an f64 below 2⁵¹ to the nearest integer;
/// after the addition, the mantissa's last bits are that integer's.
const ROUNDING: f64 = 6_755_399_441_055_744.0;

/// Angles the polynomial loop takes at a time: it runs on a multiple of
/// [`CHUNK`] angles (zeros after the last), so that the compiler vectorises it
/// into whole vectors. With 15 angles it otherwise folds the last partial vector
/// into masked loads and stores (`vmaskmovpd`), which AMD's Zen 1 runs as
/// dozens of micro-operations and cannot forward to the loads that follow.
const CHUNK: usize = 4;

/// Most angles [`sin_cos`] takes (a kernel has 15).
pub const MAX_ANGLES: usize = 32;

/// `(sin x, cos x)` for each angle `x` (rad), within an ulp or two of
/// `f64::sin_cos`. `F`: the polynomials with fused multiply-adds (the
/// kernels' AVX + FMA build) or with separate products (the portable build).
/// At most [`MAX_ANGLES`] angles (checked at compile time).
///
/// `#[inline(always)]` so that it is compiled with the caller's target features.
#[inline(always)]
pub fn sin_cos<const F: bool, const N: usize>(angles: [f64; N]) -> [(f64, f64); N] {
    const { assert!(N <= MAX_ANGLES, "sin_cos takes at most MAX_ANGLES angles") };
    let mut padded = [0.0; MAX_ANGLES];
    padded[..N].copy_from_slice(&angles);
    let (mut sines, mut cosines) = ([0.0; MAX_ANGLES], [0.0; MAX_ANGLES]);
    let whole = N.div_ceil(CHUNK) * CHUNK;
    for ((s, c), &x) in sines[..whole].iter_mut().zip(&mut cosines[..whole]).zip(&padded[..whole]) {
        (*s, *c) = reduced_sin_cos::<F>(x);
    }
    let mut out: [(f64, f64); N] = std::array::from_fn(|i| (sines[i], cosines[i]));
    for (o, &x) in out.iter_mut().zip(&angles) {
        if x.is_nan() || x.abs() > FAST_RANGE {
            *o = x.sin_cos();
        }
    }
    out
}

/// The polynomial path of [`sin_cos`] (meaningful for |x| ≤ [`FAST_RANGE`]).
#[inline(always)]
fn reduced_sin_cos<const F: bool>(x: f64) -> (f64, f64) {
    let shifted = x * std::f64::consts::FRAC_2_PI + ROUNDING;
    let k = shifted - ROUNDING;
    let r = ((x - k * PI_2_PARTS[0]) - k * PI_2_PARTS[1]) - k * PI_2_PARTS[2];
    let z = r * r;
    // sin r = r − r³/3! + … + r¹⁷/17!,  cos r = 1 − r²/2! + … + r¹⁸/18!
    let sin_tail = horner::<F, 8>(z, &SIN_COEFFICIENTS);
    let cos_tail = horner::<F, 9>(z, &COS_COEFFICIENTS);
    let (s, c) = (madd::<F>(r * z, sin_tail, r), madd::<F>(z, cos_tail, 1.0));
    // Quadrant k mod 4: the last mantissa bits of `shifted` are k's (two's
    // complement) low bits. A bit cast, unlike a float-to-int conversion, vectorises.
    let quadrant = shifted.to_bits() & 3;
    let (s, c) = if quadrant & 1 == 1 { (c, -s) } else { (s, c) };
    if quadrant & 2 == 2 {
        (-s, -c)
    } else {
        (s, c)
    }
}

/// Coefficients of the sine's Taylor series after `r`, in z = r², highest first:
/// `sin r = r + r z (−1/3! + z (1/5! − …))`.
const SIN_COEFFICIENTS: [f64; 8] = [
    1.0 / 355_687_428_096_000.0, // 1/17!
    -1.0 / 1_307_674_368_000.0,  // −1/15!
    1.0 / 6_227_020_800.0,       // 1/13!
    -1.0 / 39_916_800.0,         // −1/11!
    1.0 / 362_880.0,             // 1/9!
    -1.0 / 5_040.0,              // −1/7!
    1.0 / 120.0,                 // 1/5!
    -1.0 / 6.0,                  // −1/3!
];

/// Coefficients of the cosine's Taylor series after 1, in z = r², highest first:
/// `cos r = 1 + z (−1/2! + z (1/4! − …))`.
const COS_COEFFICIENTS: [f64; 9] = [
    -1.0 / 6_402_373_705_728_000.0, // −1/18!
    1.0 / 20_922_789_888_000.0,     // 1/16!
    -1.0 / 87_178_291_200.0,        // −1/14!
    1.0 / 479_001_600.0,            // 1/12!
    -1.0 / 3_628_800.0,             // −1/10!
    1.0 / 40_320.0,                 // 1/8!
    -1.0 / 720.0,                   // −1/6!
    1.0 / 24.0,                     // 1/4!
    -0.5,                           // −1/2!
];

/// `c[0] z^(n−1) + … + c[n−1]` by Horner's rule.
#[inline(always)]
fn horner<const F: bool, const N: usize>(z: f64, c: &[f64; N]) -> f64 {
    c[1..].iter().fold(c[0], |acc, &ci| madd::<F>(acc, z, ci))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Largest difference from `f64::sin_cos`, in units of 2⁻⁵³ (half an ulp of 1),
    /// of both builds (with and without fused multiply-adds).
    fn worst(angles: &[f64]) -> f64 {
        let mut worst = 0.0_f64;
        for chunk in angles.chunks(15) {
            let mut a = [0.0; 15];
            a[..chunk.len()].copy_from_slice(chunk);
            for ours in [sin_cos::<false, 15>(a), sin_cos::<true, 15>(a)] {
                for (&x, &(s, c)) in chunk.iter().zip(&ours) {
                    let (s0, c0) = x.sin_cos();
                    worst = worst.max((s - s0).abs()).max((c - c0).abs());
                }
            }
        }
        worst / f64::EPSILON * 2.0
    }

    #[test]
    fn matches_libm_over_the_joint_range() {
        let angles: Vec<f64> = (-200_000..=200_000).map(|i| i as f64 * 1e-4).collect();
        let w = worst(&angles);
        assert!(w <= 2.0, "worst {w} half-ulps of 1");
    }

    #[test]
    fn matches_libm_far_out_and_at_special_values() {
        let mut angles: Vec<f64> =
            (0..20_000).map(|i| (i as f64 * 0.618_033_988_75).sin() * FAST_RANGE).collect();
        angles.extend([0.0, -0.0, 1e-300, -1e-310, FAST_RANGE, -FAST_RANGE]);
        angles.extend((-8..=8).map(|k| k as f64 * std::f64::consts::FRAC_PI_2));
        let w = worst(&angles);
        assert!(w <= 4.0, "worst {w} half-ulps of 1");
    }

    #[test]
    fn non_finite_and_huge_angles_are_libm_exactly() {
        let angles = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e6, -3.7e12, 1e300];
        let both = sin_cos::<false, 6>(angles).into_iter().chain(sin_cos::<true, 6>(angles));
        for ((s, c), x) in both.zip(angles.iter().chain(&angles).copied()) {
            let (s0, c0) = x.sin_cos();
            assert!(s.to_bits() == s0.to_bits() || (s.is_nan() && s0.is_nan()), "sin {x}");
            assert!(c.to_bits() == c0.to_bits() || (c.is_nan() && c0.is_nan()), "cos {x}");
        }
    }
}
