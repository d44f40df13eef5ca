//! The kernel interface shared by the generated code and the generic reference.
//!
//! All quantities are in the conventions' coordinates: `q = [x, y, z, roll,
//! pitch, yaw, LF(3), LH(3), RH(3), RF(3)]`, `q̇ = dq/dt` (Euler rates), SI units,
//! world frame z up.

use crate::model::NV;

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

/// Four values, one per leg in leg order: the lanes of the generated kernels'
/// leg-parallel code, computed lane by lane.
///
/// `F` is the kernels' build: with `F` (AVX + FMA) the four lanes are one
/// AVX register and each operation is one instruction. An `F4<true>` exists
/// only on a CPU with AVX and FMA: that is what its constructors' safety
/// contract asks, and what makes its operations sound.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct F4<const F: bool>([f64; 4]);

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64 as avx;

/// The four lanes of a vector and back as an AVX register.
#[cfg(target_arch = "x86_64")]
macro_rules! with_avx {
    ($($a:ident),+ => $op:expr) => {{
        // SAFETY: `F4<true>` values exist only on CPUs with AVX and FMA (see `F4::new`).
        #[allow(unused_unsafe)]
        let r: avx::__m256d = unsafe {
            $(let $a: avx::__m256d = std::mem::transmute($a.0);)+
            $op
        };
        // SAFETY: `__m256d` and `[f64; 4]` have the same size, every bit pattern valid.
        return F4(unsafe { std::mem::transmute::<avx::__m256d, [f64; 4]>(r) });
    }};
}

impl<const F: bool> F4<F> {
    /// The four lanes `lanes`.
    ///
    /// # Safety
    /// With `F`, the CPU must have AVX and FMA.
    #[inline(always)]
    pub unsafe fn new(lanes: [f64; 4]) -> Self {
        F4(lanes)
    }
    /// The same value in every lane.
    ///
    /// # Safety
    /// With `F`, the CPU must have AVX and FMA.
    #[inline(always)]
    pub unsafe fn splat(v: f64) -> Self {
        F4([v; 4])
    }
    /// The four lanes.
    #[inline(always)]
    pub fn lanes(self) -> [f64; 4] {
        self.0
    }
    /// `a·b + c` lane by lane, fused when `F` (see [`madd`]).
    #[inline(always)]
    pub fn madd(a: Self, b: Self, c: Self) -> Self {
        #[cfg(target_arch = "x86_64")]
        if F {
            with_avx!(a, b, c => avx::_mm256_fmadd_pd(a, b, c));
        }
        let (a, b, c) = (a.0, b.0, c.0);
        F4([
            madd::<F>(a[0], b[0], c[0]),
            madd::<F>(a[1], b[1], c[1]),
            madd::<F>(a[2], b[2], c[2]),
            madd::<F>(a[3], b[3], c[3]),
        ])
    }
    /// Square root of each lane.
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        #[cfg(target_arch = "x86_64")]
        if F {
            let a = self;
            with_avx!(a => avx::_mm256_sqrt_pd(a));
        }
        let a = self.0;
        F4([a[0].sqrt(), a[1].sqrt(), a[2].sqrt(), a[3].sqrt()])
    }
}

/// The arithmetic operators of `F4`, lane by lane.
macro_rules! lane_op {
    ($trait:ident, $method:ident, $op:tt, $avx:ident) => {
        impl<const F: bool> std::ops::$trait for F4<F> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, o: Self) -> Self {
                #[cfg(target_arch = "x86_64")]
                if F {
                    let (a, b) = (self, o);
                    with_avx!(a, b => avx::$avx(a, b));
                }
                let (a, b) = (self.0, o.0);
                F4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
    };
}
lane_op!(Add, add, +, _mm256_add_pd);
lane_op!(Sub, sub, -, _mm256_sub_pd);
lane_op!(Mul, mul, *, _mm256_mul_pd);
lane_op!(Div, div, /, _mm256_div_pd);

impl<const F: bool> std::ops::Neg for F4<F> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        #[cfg(target_arch = "x86_64")]
        if F {
            let a = self;
            with_avx!(a => avx::_mm256_xor_pd(a, avx::_mm256_set1_pd(-0.0)));
        }
        let a = self.0;
        F4([-a[0], -a[1], -a[2], -a[3]])
    }
}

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
    /// Of the operations, those computed four at a time, one leg per lane.
    pub in_lanes: usize,
}
