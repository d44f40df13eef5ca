//! The kernel interface shared by the generated code and the generic reference.
//!
//! All quantities are in the conventions' coordinates: `q = [x, y, z, roll,
//! pitch, yaw, LF(3), LH(3), RH(3), RF(3)]`, `q̇ = dq/dt` (Euler rates), SI units,
//! world frame z up.

use crate::model::{BASE_JOINTS, NV};

mod solve;

/// `a·b + c`: one fused operation (one rounding) when `F` (the kernels' AVX +
/// FMA build), `a * b + c` otherwise. Used by the generated kernels.
#[inline(always)]
pub fn madd<const F: bool>(a: f64, b: f64, c: f64) -> f64 {
    if F {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64 as x86;

/// A vector of lanes, one per leg, for the generated kernels' leg-parallel
/// code, computed lane by lane.
///
/// `F` is the kernels' build: with `F` (AVX + FMA) the lanes are one vector
/// register and each operation is one instruction; without, each pair of
/// lanes is one SSE2 register (x86-64's baseline; scalars on other targets).
/// A vector with `F` exists only on a CPU with AVX and FMA: that is what its
/// constructors' safety contract asks, and what makes its operations sound.
macro_rules! lane_vector {
    ($(#[$doc:meta])* $name:ident, $n:literal, [$($i:literal)*], $reg:ident, $halves:tt,
     $add:ident, $sub:ident, $mul:ident, $div:ident, $fmadd:ident, $fnmadd:ident, $sqrt:ident, $xor:ident,
     $set1:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[repr(C, align(32))]
        pub struct $name<const F: bool>([f64; $n]);

        impl<const F: bool> $name<F> {
            /// The lanes `lanes`.
            ///
            /// # Safety
            /// With `F`, the CPU must have AVX and FMA.
            #[inline(always)]
            pub unsafe fn new(lanes: [f64; $n]) -> Self {
                $name(lanes)
            }
            /// The same value in every lane.
            ///
            /// # Safety
            /// With `F`, the CPU must have AVX and FMA.
            #[inline(always)]
            pub unsafe fn splat(v: f64) -> Self {
                $name([v; $n])
            }
            /// The lanes.
            #[inline(always)]
            pub fn lanes(self) -> [f64; $n] {
                self.0
            }
            /// `a·b + c` lane by lane, fused when `F` (see [`madd`]).
            #[inline(always)]
            pub fn madd(a: Self, b: Self, c: Self) -> Self {
                #[cfg(target_arch = "x86_64")]
                if F {
                    lane_vector!(@register $name, $n, $reg, [a, b, c] => x86::$fmadd(a, b, c));
                } else {
                    lane_vector!(@sse2 $halves, $name, [a, b, c] => x86::_mm_add_pd(x86::_mm_mul_pd(a, b), c));
                }
                #[allow(unreachable_code)]
                $name([$(madd::<F>(a.0[$i], b.0[$i], c.0[$i])),*])
            }
            /// `c − a·b` lane by lane, fused when `F` (the same as
            /// `madd(-a, b, c)`, negation being exact).
            #[inline(always)]
            pub fn nmadd(a: Self, b: Self, c: Self) -> Self {
                #[cfg(target_arch = "x86_64")]
                if F {
                    lane_vector!(@register $name, $n, $reg, [a, b, c] => x86::$fnmadd(a, b, c));
                } else {
                    lane_vector!(@sse2 $halves, $name, [a, b, c] => x86::_mm_sub_pd(c, x86::_mm_mul_pd(a, b)));
                }
                #[allow(unreachable_code)]
                $name([$(madd::<F>(-a.0[$i], b.0[$i], c.0[$i])),*])
            }
            /// Square root of each lane.
            #[inline(always)]
            pub fn sqrt(self) -> Self {
                #[cfg(target_arch = "x86_64")]
                {
                    let a = self;
                    if F {
                        lane_vector!(@register $name, $n, $reg, [a] => x86::$sqrt(a));
                    } else {
                        lane_vector!(@sse2 $halves, $name, [a] => x86::_mm_sqrt_pd(a));
                    }
                }
                #[allow(unreachable_code)]
                $name([$(self.0[$i].sqrt()),*])
            }
        }

        impl<const F: bool> std::ops::Neg for $name<F> {
            type Output = Self;
            #[inline(always)]
            fn neg(self) -> Self {
                #[cfg(target_arch = "x86_64")]
                {
                    let a = self;
                    if F {
                        lane_vector!(@register $name, $n, $reg, [a] => x86::$xor(a, x86::$set1(-0.0)));
                    } else {
                        lane_vector!(@sse2 $halves, $name, [a] => x86::_mm_xor_pd(a, x86::_mm_set1_pd(-0.0)));
                    }
                }
                #[allow(unreachable_code)]
                $name([$(-self.0[$i]),*])
            }
        }

        lane_vector!(@op $name, $n, $reg, $halves, [$($i)*], Add, add, +, $add, _mm_add_pd);
        lane_vector!(@op $name, $n, $reg, $halves, [$($i)*], Sub, sub, -, $sub, _mm_sub_pd);
        lane_vector!(@op $name, $n, $reg, $halves, [$($i)*], Mul, mul, *, $mul, _mm_mul_pd);
        lane_vector!(@op $name, $n, $reg, $halves, [$($i)*], Div, div, /, $div, _mm_div_pd);
    };
    // Returns `op` of the vectors `args`, each as one register.
    (@register $name:ident, $n:literal, $reg:ident, [$($a:ident),+] => $op:expr) => {
        // SAFETY: a vector with `F` exists only on a CPU with AVX and FMA (see
        // `new`); `[f64; N]` and the register have the same size, every bit pattern valid.
        #[allow(unused_unsafe)]
        unsafe {
            $(let $a = std::mem::transmute::<[f64; $n], x86::$reg>($a.0);)+
            return $name(std::mem::transmute::<x86::$reg, [f64; $n]>($op));
        }
    };
    // Returns `op` of each 128-bit half of the vectors `args` (SSE2, in every x86-64 CPU).
    (@sse2 1, $name:ident, [$($a:ident),+] => $op:expr) => {
        // SAFETY: SSE2 is part of x86-64's baseline; `[f64; 2]` and `__m128d`
        // have the same size, every bit pattern valid.
        #[allow(unused_unsafe)]
        unsafe {
            $(let $a = std::mem::transmute::<[f64; 2], x86::__m128d>($a.0);)+
            return $name(std::mem::transmute::<x86::__m128d, [f64; 2]>($op));
        }
    };
    (@sse2 2, $name:ident, [$($a:ident),+] => $op:expr) => {
        // SAFETY: as for one half.
        #[allow(unused_unsafe)]
        unsafe {
            $(let $a = std::mem::transmute::<[f64; 4], [x86::__m128d; 2]>($a.0);)+
            let low = { $(let $a = $a[0];)+ $op };
            let high = { $(let $a = $a[1];)+ $op };
            return $name(std::mem::transmute::<[x86::__m128d; 2], [f64; 4]>([low, high]));
        }
    };
    (@op $name:ident, $n:literal, $reg:ident, $halves:tt, [$($i:literal)*], $trait:ident, $method:ident, $op:tt,
     $intrinsic:ident, $sse2:ident) => {
        impl<const F: bool> std::ops::$trait for $name<F> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, o: Self) -> Self {
                #[cfg(target_arch = "x86_64")]
                {
                    let (a, b) = (self, o);
                    if F {
                        lane_vector!(@register $name, $n, $reg, [a, b] => x86::$intrinsic(a, b));
                    } else {
                        lane_vector!(@sse2 $halves, $name, [a, b] => x86::$sse2(a, b));
                    }
                }
                #[allow(unreachable_code)]
                $name([$(self.0[$i] $op o.0[$i]),*])
            }
        }
    };
}

lane_vector!(
    /// Four lanes, one per leg in leg order (LF, LH, RH, RF); with `F` one AVX register.
    F4, 4, [0 1 2 3], __m256d, 2,
    _mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd, _mm256_div_pd, _mm256_fmadd_pd, _mm256_fnmadd_pd, _mm256_sqrt_pd,
    _mm256_xor_pd, _mm256_set1_pd
);

impl<const F: bool> F4<F> {
    /// Lanes 0 and 1: the left legs.
    #[inline(always)]
    pub fn left(self) -> F2<F> {
        F2([self.0[0], self.0[1]])
    }
    /// Lanes 2 and 3: the right legs.
    #[inline(always)]
    pub fn right(self) -> F2<F> {
        F2([self.0[2], self.0[3]])
    }
    /// `[x[A], y[B], x[2 + A], y[2 + B]]` for `A`, `B` 0 or 1: a lane of `x`
    /// and one of `y` from each half, the same in both halves (with `F` one
    /// `vshufpd`, which stays within the halves), for [`F4::store_low`] and
    /// [`F4::store_high`] to write two outputs at a time.
    #[inline(always)]
    pub fn pairs<const A: usize, const B: usize>(x: Self, y: Self) -> Self {
        const { assert!(A < 2 && B < 2, "a lane of each half") };
        #[cfg(target_arch = "x86_64")]
        if F {
            // SAFETY: a vector with `F` exists only on a CPU with AVX and FMA
            // (see `new`); `[f64; 4]` and `__m256d` have the same size.
            unsafe {
                let a = std::mem::transmute::<[f64; 4], x86::__m256d>(x.0);
                let b = std::mem::transmute::<[f64; 4], x86::__m256d>(y.0);
                let v = match (A, B) {
                    (0, 0) => x86::_mm256_shuffle_pd::<0b0000>(a, b),
                    (1, 0) => x86::_mm256_shuffle_pd::<0b0101>(a, b),
                    (0, 1) => x86::_mm256_shuffle_pd::<0b1010>(a, b),
                    _ => x86::_mm256_shuffle_pd::<0b1111>(a, b),
                };
                return F4(std::mem::transmute::<x86::__m256d, [f64; 4]>(v));
            }
        }
        #[allow(unreachable_code)]
        F4([x.0[A], y.0[B], x.0[2 + A], y.0[2 + B]])
    }
    /// Writes lanes 0 and 1 to `out[0]` and `out[1]`.
    ///
    /// # Panics
    /// If `out` has fewer than two entries.
    #[inline(always)]
    pub fn store_low(self, out: &mut [f64]) {
        let out = &mut out[..2];
        #[cfg(target_arch = "x86_64")]
        if F {
            // SAFETY: as in `pairs`; `out` holds two `f64`, what `_mm_storeu_pd` writes.
            unsafe {
                let v = std::mem::transmute::<[f64; 4], x86::__m256d>(self.0);
                return x86::_mm_storeu_pd(out.as_mut_ptr(), x86::_mm256_castpd256_pd128(v));
            }
        }
        #[allow(unreachable_code)]
        out.copy_from_slice(&self.0[..2]);
    }
    /// Writes lanes 2 and 3 to `out[0]` and `out[1]`.
    ///
    /// # Panics
    /// If `out` has fewer than two entries.
    #[inline(always)]
    pub fn store_high(self, out: &mut [f64]) {
        let out = &mut out[..2];
        #[cfg(target_arch = "x86_64")]
        if F {
            // SAFETY: as in `store_low`.
            unsafe {
                let v = std::mem::transmute::<[f64; 4], x86::__m256d>(self.0);
                return x86::_mm_storeu_pd(out.as_mut_ptr(), x86::_mm256_extractf128_pd::<1>(v));
            }
        }
        #[allow(unreachable_code)]
        out.copy_from_slice(&self.0[2..]);
    }
}

lane_vector!(
    /// Two lanes, the left legs (LF, LH) or the right legs (RH, RF), for robots
    /// whose left and right legs differ; with `F` one SSE register.
    F2, 2, [0 1], __m128d, 1,
    _mm_add_pd, _mm_sub_pd, _mm_mul_pd, _mm_div_pd, _mm_fmadd_pd, _mm_fnmadd_pd, _mm_sqrt_pd, _mm_xor_pd, _mm_set1_pd
);

/// Generalized positions or velocities, 18.
pub type State = [f64; NV];

/// The unit ground normal under each foot, world frame, leg order. Ball feet
/// touch the ground at `p_centre − r n`; point feet ignore it.
pub type Normals = [[f64; 3]; 4];

/// Level ground: every normal is the world's z axis.
pub const FLAT_GROUND: Normals = [[0.0, 0.0, 1.0]; 4];

/// Every kernel's output for one state. Create it with `Default` and reuse it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct KernelOutputs {
    /// `M(q)`, 18×18, kg·m² / kg (mixed units per coordinate).
    pub mass_matrix: [[f64; NV]; NV],
    /// `V(q, q̇) = C q̇`, 18, Coriolis and centrifugal terms without gravity.
    pub coriolis: [f64; NV],
    /// `G(q)`, 18, gravity terms for `g = (0, 0, −9.81) m/s²`.
    pub gravity: [f64; NV],
    /// Foot contact points in the world frame, m, leg order.
    pub feet: [[f64; 3]; 4],
    /// Contact Jacobians `J`, 12×18: world velocity of each foot's material
    /// point at its contact point (`J_v + r [n]× J_ω` for a ball), leg order.
    pub foot_jacobian: [[f64; NV]; 12],
    /// `J̇ q̇`, 12, m/s², world frame (ground normals held fixed).
    pub foot_bias: [f64; 12],
    /// Stance map `S`, 18×6: `q̈ = S β̈ + c` with every foot held.
    pub stance_map: [[f64; 6]; NV],
    /// Stance offset `c`, 18.
    pub stance_offset: [f64; NV],
    /// Edge rows `L¹`, 4×6, edges 41, 34, 23, 12: `M_e = L¹_e β̈ + L²_e`, N·m per unit β̈.
    pub edge_gain: [[f64; 6]; 4],
    /// Edge offsets `L²`, 4, N·m.
    pub edge_offset: [f64; 4],
    /// The segments' gravito-inertial wrench `[Σ m_k (g − a_k); Σ p_k × m_k (g − a_k)]`
    /// (world; force in N, moment about the world origin in N·m) per unit `q̈`,
    /// 6×18: `W = wrench_gain · q̈ + wrench_offset`. Edge moments of any stance
    /// set follow from it ([`crate::stance`]).
    pub wrench_gain: [[f64; NV]; 6],
    /// `W` at `q̈ = 0`, 6.
    pub wrench_offset: [f64; 6],
}

/// Joint torques (12, N·m, leg order HAA, HFE, KFE) or contact forces (12, N,
/// world, on each foot's contact point, leg order).
pub type LegVector = [f64; 12];

/// The `rnea_derivatives` kernel's output. `∂τ/∂q̈` is `M` (the `mass_matrix` kernel).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RneaDerivativeOutputs {
    /// `τ = M q̈ + V + G`, 18 (base rows: the generalized force the base would need).
    pub tau: [f64; NV],
    /// `∂τ/∂q`, 18×18 (row: τ entry, column: q entry).
    pub dtau_dq: [[f64; NV]; NV],
    /// `∂τ/∂q̇`, 18×18.
    pub dtau_dqd: [[f64; NV]; NV],
}

/// The `stance_map_derivatives` kernel's output: the four-foot stance map's
/// `q̈ = S β̈ + c` and its derivatives (all feet held, ground normals fixed).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StanceMapDerivativeOutputs {
    /// `q̈ = S β̈ + c`, 18 (its first six entries are `β̈`).
    pub qdd: [f64; NV],
    /// `∂(S β̈ + c)/∂q`, 18×18, with `β̈` held (row: q̈ entry, column: q entry;
    /// the base rows are zero).
    pub dqdd_dq: [[f64; NV]; NV],
    /// `∂c/∂q̇`, 18×18 (= `∂q̈/∂q̇`: `S` does not depend on `q̇`).
    pub dc_dqd: [[f64; NV]; NV],
}

/// The base's coordinates in tree order, from the world in: x, y, z, yaw,
/// pitch, roll (the order of [`BASE_JOINTS`]).
pub const BASE_CHAIN: [usize; 6] = {
    let mut chain = [0; 6];
    let mut p = 0;
    while p < 6 {
        chain[p] = BASE_JOINTS[p].v_index;
        p += 1;
    }
    chain
};

/// The most ancestors a coordinate's body has: the base's six and the two
/// joints above a knee.
pub const MAX_ANCESTORS: usize = 8;

/// The coordinate of the body at depth `d` (0: the first base joint's) on the
/// chain from the world to coordinate `i`'s body, if it is a proper ancestor
/// of it: `BASE_CHAIN[d]` for `d < 6`, else joint `d − 6` of `i`'s leg. The
/// same for every robot, since the legs are chains of three from the base.
pub const fn ancestor(i: usize, d: usize) -> Option<usize> {
    let depth = if i < 6 { base_depth(i) } else { 6 + (i - 6) % 3 };
    if d >= depth {
        None
    } else if d < 6 {
        Some(BASE_CHAIN[d])
    } else {
        Some(i - (i - 6) % 3 + (d - 6))
    }
}

/// The position of base coordinate `i` in [`BASE_CHAIN`].
const fn base_depth(i: usize) -> usize {
    let mut p = 0;
    while BASE_CHAIN[p] != i {
        p += 1;
    }
    p
}

/// The `forward_dynamics_parts` kernel's output: the forward dynamics' `q̈`
/// with what its derivatives share with it (the sparse factors of `M`, the
/// contact Jacobians, their derivative along q), for
/// [`Kernels::forward_dynamics_derivatives`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ForwardDynamicsParts {
    /// `q̈`, 18: the `forward_dynamics` kernel's result.
    pub qdd: [f64; NV],
    /// `L` of `M = Lᵀ D L` (unit lower triangular in the tree's body order,
    /// Featherstone's *RBDA* Table 6.3) by coordinate: `lower[i][d]` is `L`
    /// between coordinate `i` and its ancestor at depth `d` ([`ancestor`]),
    /// 0 where there is none. Mixed units, as `M`'s.
    pub lower: [[f64; MAX_ANCESTORS]; NV],
    /// `1 / D_ii` by coordinate, 1/kg or 1/(kg·m²).
    pub inv_diagonal: [f64; NV],
    /// The contact Jacobians `J`, 12×18 (as the `foot_jacobian` kernel's).
    pub foot_jacobian: [[f64; NV]; 12],
    /// `∂(Jᵀ F)/∂q`, 18×18, the forces held in the world (as the
    /// `contact_force_derivatives` kernel's).
    pub contact_force_derivatives: [[f64; NV]; NV],
}

/// The `forward_dynamics_derivatives` kernel's output.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FdDerivativeOutputs {
    /// `q̈`, 18: the `forward_dynamics` kernel's result.
    pub qdd: [f64; NV],
    /// `∂q̈/∂q`, 18×18, with τ and the world-frame contact forces held.
    pub dqdd_dq: [[f64; NV]; NV],
    /// `∂q̈/∂q̇`, 18×18.
    pub dqdd_dqd: [[f64; NV]; NV],
    /// `∂q̈/∂τ`, 18×12: the joint columns of `M⁻¹`.
    pub dqdd_dtau: [[f64; 12]; NV],
    /// `∂q̈/∂F = M⁻¹ Jᵀ`, 18×12.
    pub dqdd_dforces: [[f64; 12]; NV],
}

/// The dynamics kernels of one robot. Implemented by the generated kernels
/// (`pushrec_generated::Generated`) and by the generic reference
/// ([`crate::reference::GenericKernels`]), so callers can swap them.
///
/// The foot kernels take the ground normal under each foot ([`Normals`], unit,
/// world; [`FLAT_GROUND`] on level ground): with ball feet the contact point,
/// its Jacobian and everything built on them depend on it.
pub trait Kernels {
    /// `M(q)`.
    fn mass_matrix(&self, q: &State, out: &mut [[f64; NV]; NV]);
    /// `V(q, q̇)`.
    fn coriolis(&self, q: &State, qd: &State, out: &mut [f64; NV]);
    /// `G(q)`.
    fn gravity(&self, q: &State, out: &mut [f64; NV]);
    /// Foot contact points, world, m.
    fn feet(&self, q: &State, normals: &Normals, out: &mut [[f64; 3]; 4]);
    /// Contact Jacobians, 12×18.
    fn foot_jacobian(&self, q: &State, normals: &Normals, out: &mut [[f64; NV]; 12]);
    /// `J̇ q̇`, 12.
    fn foot_bias(&self, q: &State, qd: &State, normals: &Normals, out: &mut [f64; 12]);
    /// `S` and `c`.
    fn stance_map(&self, q: &State, qd: &State, normals: &Normals, s: &mut [[f64; 6]; NV], c: &mut [f64; NV]);
    /// `L¹` and `L²`.
    fn edge_rows(
        &self,
        q: &State,
        qd: &State,
        normals: &Normals,
        gain: &mut [[f64; 6]; 4],
        offset: &mut [f64; 4],
    );
    /// Everything at once, sharing the kinematics.
    fn all(&self, q: &State, qd: &State, normals: &Normals, out: &mut KernelOutputs);
    /// `M(q)⁻¹`, 18×18.
    fn mass_matrix_inverse(&self, q: &State, out: &mut [[f64; NV]; NV]);
    /// Forward dynamics: `q̈` (18) from `M q̈ + V + G = [0₆; τ] + Jᵀ F` for the
    /// joint torques `tau` and the contact forces `forces` ([`LegVector`]).
    fn forward_dynamics(
        &self,
        q: &State,
        qd: &State,
        tau: &LegVector,
        forces: &LegVector,
        normals: &Normals,
        out: &mut State,
    );
    /// [`Kernels::forward_dynamics`]' `q̈` with the factors of `M`, the
    /// contact Jacobians and `∂(Jᵀ F)/∂q`, sharing the kinematics.
    fn forward_dynamics_parts(
        &self,
        q: &State,
        qd: &State,
        tau: &LegVector,
        forces: &LegVector,
        normals: &Normals,
        out: &mut ForwardDynamicsParts,
    );
    /// Inverse dynamics `τ(q, q̇, q̈)` with `∂τ/∂q` and `∂τ/∂q̇`.
    fn rnea_derivatives(&self, q: &State, qd: &State, qdd: &State, out: &mut RneaDerivativeOutputs);
    /// `∂(Jᵀ F)/∂q`, 18×18, for contact forces `forces` held fixed in the world.
    fn contact_force_derivatives(
        &self,
        q: &State,
        forces: &LegVector,
        normals: &Normals,
        out: &mut [[f64; NV]; NV],
    );
    /// The four-foot stance map's `q̈ = S β̈ + c` for the base accelerations
    /// `betadd` (6), with `∂(S β̈ + c)/∂q` and `∂c/∂q̇`.
    fn stance_map_derivatives(
        &self,
        q: &State,
        qd: &State,
        betadd: &[f64; 6],
        normals: &Normals,
        out: &mut StanceMapDerivativeOutputs,
    );
    /// Forward dynamics with `∂q̈/∂q`, `∂q̈/∂q̇`, `∂q̈/∂τ` and `∂q̈/∂F`.
    ///
    /// Provided as the composition of two kernels: `q̈`, the factors of `M`,
    /// `J` and `∂(JᵀF)/∂q` from [`Kernels::forward_dynamics_parts`], `∂τ/∂q`
    /// and `∂τ/∂q̇` from [`Kernels::rnea_derivatives`], then, differentiating
    /// `RNEA(q, q̇, q̈) − Jᵀ F = [0; τ]` at that `q̈`, the solves
    /// `M ∂q̈/∂q = −(∂τ/∂q − ∂(JᵀF)/∂q)`, `M ∂q̈/∂q̇ = −∂τ/∂q̇`,
    /// `M ∂q̈/∂τ = [0; I]` and `M ∂q̈/∂F = Jᵀ`, all 57 right-hand sides at
    /// once on the factors' sparsity, on fixed-size arrays on the stack (no
    /// heap allocation), skipping the right-hand sides' structural zeros.
    fn forward_dynamics_derivatives(
        &self,
        q: &State,
        qd: &State,
        tau: &LegVector,
        forces: &LegVector,
        normals: &Normals,
        out: &mut FdDerivativeOutputs,
    ) {
        let mut factors = ForwardDynamicsParts::default();
        self.forward_dynamics_parts(q, qd, tau, forces, normals, &mut factors);
        let mut rnea = RneaDerivativeOutputs::default();
        self.rnea_derivatives(q, qd, &factors.qdd, &mut rnea);
        solve::forward_dynamics_derivatives(&factors, &rnea, out);
    }
}

/// Cost of one generated kernel, counted on the expression graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KernelCost {
    /// Kernel (function) name.
    pub name: &'static str,
    /// Additions and subtractions.
    pub adds: usize,
    /// Multiplications.
    pub muls: usize,
    /// Divisions.
    pub divs: usize,
    /// Negations.
    pub negs: usize,
    /// Sines and cosines.
    pub trig: usize,
    /// Square roots.
    pub sqrts: usize,
    /// Lines of generated code.
    pub lines: usize,
    /// Of the operations, those computed in lanes (four or two legs at a time).
    pub in_lanes: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values with mixed signs and magnitudes, positive where a square root is taken.
    fn samples() -> Vec<[f64; 4]> {
        let mut s = 0x2545_f491_4f6c_dd1d_u64;
        (0..200)
            .map(|_| {
                std::array::from_fn(|_| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 10f64.powi((s % 7) as i32 - 3)
                })
            })
            .collect()
    }

    /// Every operation of `F4<F>` and `F2<F>` equals the scalar one, lane by lane.
    fn lanes_match_scalars<const F: bool>() {
        let s = samples();
        for w in s.windows(3) {
            let (a, b, c) = (w[0], w[1], w[2]);
            // SAFETY: callers run `F = true` only on a CPU with AVX and FMA.
            let (x, y, z) = unsafe { (F4::<F>::new(a), F4::<F>::new(b), F4::<F>::new(c)) };
            let each = |f: &dyn Fn(f64, f64, f64) -> f64| -> [f64; 4] {
                std::array::from_fn(|i| f(a[i], b[i], c[i]))
            };
            assert_eq!((x + y).lanes(), each(&|a, b, _| a + b));
            assert_eq!((x - y).lanes(), each(&|a, b, _| a - b));
            assert_eq!((x * y).lanes(), each(&|a, b, _| a * b));
            assert_eq!((x / y).lanes(), each(&|a, b, _| a / b));
            assert_eq!((-x).lanes(), each(&|a, _, _| -a));
            assert_eq!((x * x).sqrt().lanes(), each(&|a, _, _| (a * a).sqrt()));
            assert_eq!(F4::madd(x, y, z).lanes(), each(&|a, b, c| madd::<F>(a, b, c)));
            assert_eq!(F4::nmadd(x, y, z).lanes(), each(&|a, b, c| madd::<F>(-a, b, c)));
            assert_eq!(
                F2::nmadd(x.left(), y.left(), z.left()).lanes(),
                [madd::<F>(-a[0], b[0], c[0]), madd::<F>(-a[1], b[1], c[1])]
            );
            let (l, r) = (x.left() * y.left(), F2::madd(x.right(), y.right(), z.right()));
            assert_eq!(l.lanes(), [a[0] * b[0], a[1] * b[1]]);
            assert_eq!(r.lanes(), [madd::<F>(a[2], b[2], c[2]), madd::<F>(a[3], b[3], c[3])]);
            // SAFETY: as above.
            let k = unsafe { F2::<F>::splat(c[0]) };
            assert_eq!((-(l - k)).lanes(), [-(a[0] * b[0] - c[0]), -(a[1] * b[1] - c[0])]);
            assert_eq!(F4::pairs::<0, 0>(x, y).lanes(), [a[0], b[0], a[2], b[2]]);
            assert_eq!(F4::pairs::<1, 0>(x, y).lanes(), [a[1], b[0], a[3], b[2]]);
            assert_eq!(F4::pairs::<0, 1>(x, y).lanes(), [a[0], b[1], a[2], b[3]]);
            assert_eq!(F4::pairs::<1, 1>(x, y).lanes(), [a[1], b[1], a[3], b[3]]);
            let mut row = [0.0; 5];
            x.store_low(&mut row[1..]);
            x.store_high(&mut row[3..]);
            assert_eq!(row, [0.0, a[0], a[1], a[2], a[3]]);
        }
    }

    #[test]
    fn portable_lanes_match_scalars() {
        lanes_match_scalars::<false>();
    }

    #[test]
    fn avx_lanes_match_scalars() {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx") && std::is_x86_feature_detected!("fma") {
            lanes_match_scalars::<true>();
        }
    }
}
