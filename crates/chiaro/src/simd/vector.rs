//! `F<N>`, `I<N>` and `M<N>`: N lanes of f32, i32 and lane masks, as plain
//! arrays with one loop per operation. Inside a `#[target_feature]` function
//! (see [`super::dispatch`]) LLVM turns each loop into one vector instruction
//! of that ISA; on the baseline target it uses SSE. Every operation is an IEEE
//! basic operation done lane by lane in the same order on every path, and Rust
//! never contracts `a * b + c` into an FMA, so every path gives the same bits.

// Lane loops index several parallel arrays by lane on purpose.
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, AddAssign, BitAnd, BitOr, Div, Mul, MulAssign, Neg, Not, Sub, SubAssign};

/// N lanes of f32.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(transparent)]
pub struct F<const N: usize>(pub [f32; N]);

/// N lanes of i32.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(transparent)]
pub struct I<const N: usize>(pub [i32; N]);

/// N lane flags, all bits set (true) or clear (false), so selects are bit blends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(transparent)]
pub struct M<const N: usize>(pub [u32; N]);

macro_rules! lanewise {
    ($a:expr, $b:expr, |$x:ident, $y:ident| $body:expr) => {{
        let (a, b) = ($a, $b);
        let mut r = a;
        for i in 0..N {
            let ($x, $y) = (a[i], b[i]);
            r[i] = $body;
        }
        r
    }};
}

/// The basic arithmetic of 8-lane values as explicit 256-bit AVX
/// instructions. Written as lane loops, LLVM's SLP vectorizer split many of
/// them into two 128-bit halves with stack traffic between (callgrind: 15% of
/// a race frame's instructions). An 8-lane value exists only inside the AVX2
/// kernels (`#[target_feature]`, chosen when the CPU has AVX2; the baseline
/// path uses 4 lanes), where these inline. The operations are the same IEEE
/// operations, so the bits do not change.
#[cfg(target_arch = "x86_64")]
mod wide {
    use std::arch::x86_64::*;
    macro_rules! w {
        ($name:ident, $intr:ident) => {
            #[inline]
            #[target_feature(enable = "avx")]
            pub unsafe fn $name(a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
                unsafe {
                    let (a, b) = (std::mem::transmute::<[f32; 8], __m256>(a), std::mem::transmute::<[f32; 8], __m256>(b));
                    std::mem::transmute::<__m256, [f32; 8]>($intr(a, b))
                }
            }
        };
    }
    w!(add, _mm256_add_ps);
    w!(sub, _mm256_sub_ps);
    w!(mul, _mm256_mul_ps);
    w!(div, _mm256_div_ps);

    // The integer, mask and compare operations likewise (AVX2 for the
    // integer ones): as lane loops they were split into 128-bit halves
    // stored to and reloaded from the stack (`vinsertf128` from memory
    // ahead of every gather of an index vector).
    macro_rules! wi {
        ($name:ident, $intr:ident) => {
            #[inline]
            #[target_feature(enable = "avx2")]
            pub unsafe fn $name(a: [i32; 8], b: [i32; 8]) -> [i32; 8] {
                unsafe {
                    let (a, b) = (std::mem::transmute::<[i32; 8], __m256i>(a), std::mem::transmute::<[i32; 8], __m256i>(b));
                    std::mem::transmute::<__m256i, [i32; 8]>($intr(a, b))
                }
            }
        };
    }
    wi!(iadd, _mm256_add_epi32);
    wi!(isub, _mm256_sub_epi32);
    wi!(imul, _mm256_mullo_epi32);
    wi!(imin, _mm256_min_epi32);
    wi!(imax, _mm256_max_epi32);
    wi!(iand, _mm256_and_si256);
    wi!(ior, _mm256_or_si256);
    wi!(ieq, _mm256_cmpeq_epi32);
    wi!(igt, _mm256_cmpgt_epi32);

    /// Shifts by a run-time count (`wrapping_shl`/`shr` take it mod 32).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub unsafe fn ishl(a: [i32; 8], s: u32) -> [i32; 8] {
        unsafe {
            let a = std::mem::transmute::<[i32; 8], __m256i>(a);
            let c = _mm_cvtsi32_si128((s & 31) as i32);
            std::mem::transmute::<__m256i, [i32; 8]>(_mm256_sll_epi32(a, c))
        }
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    pub unsafe fn ishr(a: [i32; 8], s: u32) -> [i32; 8] {
        unsafe {
            let a = std::mem::transmute::<[i32; 8], __m256i>(a);
            let c = _mm_cvtsi32_si128((s & 31) as i32);
            std::mem::transmute::<__m256i, [i32; 8]>(_mm256_sra_epi32(a, c))
        }
    }

    /// Ordered compares (false for NaN), and `x != y` unordered (true for NaN),
    /// as Rust's `<`, `<=`, `>`, `>=`, `==` and `!=` on f32.
    #[inline]
    #[target_feature(enable = "avx")]
    pub unsafe fn fcmp<const P: i32>(a: [f32; 8], b: [f32; 8]) -> [u32; 8] {
        unsafe {
            let (a, b) = (std::mem::transmute::<[f32; 8], __m256>(a), std::mem::transmute::<[f32; 8], __m256>(b));
            std::mem::transmute::<__m256, [u32; 8]>(_mm256_cmp_ps::<P>(a, b))
        }
    }
    macro_rules! c {
        ($name:ident, $p:ident) => {
            #[inline]
            #[target_feature(enable = "avx")]
            pub unsafe fn $name(a: [f32; 8], b: [f32; 8]) -> [u32; 8] {
                unsafe { fcmp::<$p>(a, b) }
            }
        };
    }
    c!(flt, _CMP_LT_OQ);
    c!(fle, _CMP_LE_OQ);
    c!(fgt, _CMP_GT_OQ);
    c!(fge, _CMP_GE_OQ);
    c!(feq, _CMP_EQ_OQ);
    c!(fne, _CMP_NEQ_UQ);

    /// Whether any lane's mask is set (every mask lane is all ones or zero).
    #[inline]
    #[target_feature(enable = "avx")]
    pub unsafe fn any(m: [u32; 8]) -> bool {
        unsafe { _mm256_movemask_ps(std::mem::transmute::<[u32; 8], __m256>(m)) != 0 }
    }
    /// a where the mask is set, else b: a bit blend (masks are all ones or zero).
    #[inline]
    #[target_feature(enable = "avx")]
    pub unsafe fn select(m: [u32; 8], a: [f32; 8], b: [f32; 8]) -> [f32; 8] {
        unsafe {
            let m = std::mem::transmute::<[u32; 8], __m256>(m);
            let (a, b) = (std::mem::transmute::<[f32; 8], __m256>(a), std::mem::transmute::<[f32; 8], __m256>(b));
            std::mem::transmute::<__m256, [f32; 8]>(_mm256_blendv_ps(b, a, m))
        }
    }
    #[inline]
    #[target_feature(enable = "avx")]
    pub unsafe fn to_f32(a: [i32; 8]) -> [f32; 8] {
        unsafe { std::mem::transmute::<__m256, [f32; 8]>(_mm256_cvtepi32_ps(std::mem::transmute::<[i32; 8], __m256i>(a))) }
    }
}

/// Returns `wide::$f(args)` (its result of type `$out` reinterpreted as the
/// caller's return type) when N == 8, else evaluates `$fallback`.
macro_rules! wide8 {
    ($f:ident($($arg:expr),*) as $out:ty, $fallback:expr) => {{
        #[cfg(target_arch = "x86_64")]
        if N == 8 {
            // SAFETY: N == 8: same layout; AVX2 is present where 8 lanes run (see `wide`).
            return unsafe { std::mem::transmute_copy::<$out, _>(&wide::$f($(std::mem::transmute_copy(&$arg)),*)) };
        }
        $fallback
    }};
}

macro_rules! binop {
    ($ty:ident, $trait:ident, $f:ident, $assign:ident, $fa:ident, $op:tt) => {
        impl<const N: usize> $trait for $ty<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                #[cfg(target_arch = "x86_64")]
                if N == 8 {
                    // SAFETY: N == 8: same layout; AVX is present where 8 lanes run (see `wide`).
                    return unsafe {
                        let r = wide::$f(std::mem::transmute_copy(&self.0), std::mem::transmute_copy(&o.0));
                        $ty(std::mem::transmute_copy(&r))
                    };
                }
                $ty(lanewise!(self.0, o.0, |x, y| x $op y))
            }
        }
        impl<const N: usize> $trait<f32> for $ty<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: f32) -> Self {
                self $op $ty::splat(o)
            }
        }
        impl<const N: usize> $assign for $ty<N> {
            #[inline(always)]
            fn $fa(&mut self, o: Self) {
                *self = *self $op o;
            }
        }
    };
}

binop!(F, Add, add, AddAssign, add_assign, +);
binop!(F, Sub, sub, SubAssign, sub_assign, -);
binop!(F, Mul, mul, MulAssign, mul_assign, *);

impl<const N: usize> Div for F<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        #[cfg(target_arch = "x86_64")]
        if N == 8 {
            // SAFETY: N == 8: same layout; AVX is present where 8 lanes run (see `wide`).
            return unsafe {
                let r = wide::div(std::mem::transmute_copy(&self.0), std::mem::transmute_copy(&o.0));
                F(std::mem::transmute_copy(&r))
            };
        }
        F(lanewise!(self.0, o.0, |x, y| x / y))
    }
}

impl<const N: usize> Neg for F<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|x| -x)
    }
}

impl<const N: usize> F<N> {
    pub const ZERO: Self = F([0.0; N]);
    pub const ONE: Self = F([1.0; N]);

    #[inline(always)]
    pub fn splat(v: f32) -> Self {
        F([v; N])
    }

    #[inline(always)]
    pub fn map(self, f: impl Fn(f32) -> f32) -> Self {
        let mut r = self.0;
        for v in r.iter_mut() {
            *v = f(*v);
        }
        F(r)
    }

    #[inline(always)]
    fn cmp(self, o: Self, f: impl Fn(f32, f32) -> bool) -> M<N> {
        let mut r = [0u32; N];
        for i in 0..N {
            r[i] = if f(self.0[i], o.0[i]) { u32::MAX } else { 0 };
        }
        M(r)
    }

    #[inline(always)]
    pub fn lt(self, o: Self) -> M<N> {
        wide8!(flt(self.0, o.0) as [u32; 8], self.cmp(o, |a, b| a < b))
    }
    #[inline(always)]
    pub fn le(self, o: Self) -> M<N> {
        wide8!(fle(self.0, o.0) as [u32; 8], self.cmp(o, |a, b| a <= b))
    }
    #[inline(always)]
    pub fn gt(self, o: Self) -> M<N> {
        wide8!(fgt(self.0, o.0) as [u32; 8], self.cmp(o, |a, b| a > b))
    }
    #[inline(always)]
    pub fn ge(self, o: Self) -> M<N> {
        wide8!(fge(self.0, o.0) as [u32; 8], self.cmp(o, |a, b| a >= b))
    }
    #[inline(always)]
    pub fn eq(self, o: Self) -> M<N> {
        wide8!(feq(self.0, o.0) as [u32; 8], self.cmp(o, |a, b| a == b))
    }
    #[inline(always)]
    #[allow(clippy::eq_op)]
    pub fn is_nan(self) -> M<N> {
        // x != x (an unordered compare): one vector instruction, where
        // `f32::is_nan` per lane was kept scalar by LLVM.
        wide8!(fne(self.0, self.0) as [u32; 8], self.cmp(self, |a, b| a != b))
    }
    /// 0 < x < ∞ (false for NaN), as two integer compares on the bits: the
    /// float form was folded by LLVM into a per-lane class test.
    #[inline(always)]
    pub fn is_positive_finite(self) -> M<N> {
        let bits = self.to_bits();
        bits.gt(I::splat(0)) & bits.lt(I::splat(0x7f80_0000))
    }
    #[inline(always)]
    pub fn is_finite(self) -> M<N> {
        // |x| < ∞ (false for NaN), a vector compare; `f32::is_finite` fused
        // with neighbouring compares into per-lane integer tests.
        self.abs().lt(F::splat(f32::INFINITY))
    }

    /// `f32::min` per lane (a NaN lane takes the other operand).
    #[inline(always)]
    pub fn min(self, o: Self) -> Self {
        F(lanewise!(self.0, o.0, |x, y| x.min(y)))
    }
    /// `f32::max` per lane (a NaN lane takes the other operand).
    #[inline(always)]
    pub fn max(self, o: Self) -> Self {
        F(lanewise!(self.0, o.0, |x, y| x.max(y)))
    }
    /// glam's / `f32::clamp` order: max with the low bound, then min with the high.
    #[inline(always)]
    pub fn clamp(self, lo: f32, hi: f32) -> Self {
        self.max(F::splat(lo)).min(F::splat(hi))
    }
    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(f32::abs)
    }
    #[inline(always)]
    pub fn floor(self) -> Self {
        self.map(f32::floor)
    }
    #[inline(always)]
    pub fn trunc(self) -> Self {
        self.map(f32::trunc)
    }
    /// `f32::fract`: x − trunc(x).
    #[inline(always)]
    pub fn fract(self) -> Self {
        self - self.trunc()
    }
    #[inline(always)]
    pub fn ceil(self) -> Self {
        self.map(f32::ceil)
    }
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        self.map(f32::sqrt)
    }
    /// Truncation to i32 per lane with the x86 semantics on every path: NaN
    /// and values outside the i32 range give `i32::MIN` (`cvttps2dq`'s
    /// "integer indefinite"; Rust's saturating `as` costs several more
    /// instructions per vector). Callers clamp where the range matters.
    #[inline(always)]
    pub fn to_i32(self) -> I<N> {
        let mut r = [0i32; N];
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{__m128i, _mm_cvttps_epi32, _mm_loadu_ps, _mm_storeu_si128};
            let mut i = 0;
            while i + 4 <= N {
                // SAFETY: SSE2 is part of x86-64; the loads and stores stay inside the arrays.
                unsafe {
                    let v = _mm_cvttps_epi32(_mm_loadu_ps(self.0.as_ptr().add(i)));
                    _mm_storeu_si128(r.as_mut_ptr().add(i) as *mut __m128i, v);
                }
                i += 4;
            }
            while i < N {
                let x = self.0[i];
                r[i] = if (-2_147_483_648.0..2_147_483_648.0).contains(&x) { x as i32 } else { i32::MIN };
                i += 1;
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        for i in 0..N {
            let x = self.0[i];
            r[i] = if (-2_147_483_648.0..2_147_483_648.0).contains(&x) { x as i32 } else { i32::MIN };
        }
        I(r)
    }
    #[inline(always)]
    pub fn to_bits(self) -> I<N> {
        let mut r = [0i32; N];
        for i in 0..N {
            r[i] = self.0[i].to_bits() as i32;
        }
        I(r)
    }
    /// glam's `lerp`: a·(1 − t) + b·t.
    #[inline(always)]
    pub fn lerp(self, b: Self, t: Self) -> Self {
        self * (F::ONE - t) + b * t
    }
    /// The sign of each lane as ±1 (`f32::signum`; NaN stays NaN).
    #[inline(always)]
    pub fn signum(self) -> Self {
        // 1 with x's sign bit, NaN for NaN: `f32::signum`'s values, as bit operations.
        let mut r = [0f32; N];
        for i in 0..N {
            r[i] = f32::from_bits((self.0[i].to_bits() & 0x8000_0000) | 1f32.to_bits());
        }
        self.is_nan().select(F::splat(f32::NAN), F(r))
    }
}

impl<const N: usize> I<N> {
    #[inline(always)]
    pub fn splat(v: i32) -> Self {
        I([v; N])
    }
    #[inline(always)]
    pub fn to_f32(self) -> F<N> {
        wide8!(to_f32(self.0) as [f32; 8], ());
        let mut r = [0f32; N];
        for i in 0..N {
            r[i] = self.0[i] as f32;
        }
        F(r)
    }
    #[inline(always)]
    pub fn from_bits(self) -> F<N> {
        let mut r = [0f32; N];
        for i in 0..N {
            r[i] = f32::from_bits(self.0[i] as u32);
        }
        F(r)
    }
    #[inline(always)]
    pub fn min(self, o: Self) -> Self {
        wide8!(imin(self.0, o.0) as [i32; 8], I(lanewise!(self.0, o.0, |x, y| x.min(y))))
    }
    #[inline(always)]
    pub fn max(self, o: Self) -> Self {
        wide8!(imax(self.0, o.0) as [i32; 8], I(lanewise!(self.0, o.0, |x, y| x.max(y))))
    }
    #[inline(always)]
    pub fn clamp(self, lo: i32, hi: i32) -> Self {
        self.max(I::splat(lo)).min(I::splat(hi))
    }
    #[inline(always)]
    pub fn shift_left(self, s: u32) -> Self {
        wide8!(ishl(self.0, s) as [i32; 8], ());
        let mut r = self.0;
        for x in r.iter_mut() {
            *x = x.wrapping_shl(s);
        }
        I(r)
    }
    #[inline(always)]
    pub fn shift_right(self, s: u32) -> Self {
        wide8!(ishr(self.0, s) as [i32; 8], ());
        let mut r = self.0;
        for x in r.iter_mut() {
            *x = x.wrapping_shr(s);
        }
        I(r)
    }
    #[inline(always)]
    pub fn and(self, o: Self) -> Self {
        wide8!(iand(self.0, o.0) as [i32; 8], I(lanewise!(self.0, o.0, |x, y| x & y)))
    }
    #[inline(always)]
    pub fn eq(self, o: Self) -> M<N> {
        wide8!(ieq(self.0, o.0) as [i32; 8], ());
        let mut r = [0u32; N];
        for i in 0..N {
            r[i] = if self.0[i] == o.0[i] { u32::MAX } else { 0 };
        }
        M(r)
    }
    #[inline(always)]
    pub fn gt(self, o: Self) -> M<N> {
        wide8!(igt(self.0, o.0) as [i32; 8], ());
        let mut r = [0u32; N];
        for i in 0..N {
            r[i] = if self.0[i] > o.0[i] { u32::MAX } else { 0 };
        }
        M(r)
    }
    #[inline(always)]
    pub fn lt(self, o: Self) -> M<N> {
        o.gt(self)
    }
}

impl<const N: usize> Add for I<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        wide8!(iadd(self.0, o.0) as [i32; 8], I(lanewise!(self.0, o.0, |x, y| x.wrapping_add(y))))
    }
}
impl<const N: usize> Sub for I<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        wide8!(isub(self.0, o.0) as [i32; 8], I(lanewise!(self.0, o.0, |x, y| x.wrapping_sub(y))))
    }
}
impl<const N: usize> Mul for I<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        wide8!(imul(self.0, o.0) as [i32; 8], I(lanewise!(self.0, o.0, |x, y| x.wrapping_mul(y))))
    }
}

impl<const N: usize> M<N> {
    pub const NONE: Self = M([0; N]);
    pub const ALL: Self = M([u32::MAX; N]);

    /// Lanes below `count` set.
    #[inline(always)]
    pub fn first(count: usize) -> Self {
        let mut r = [0u32; N];
        for (i, v) in r.iter_mut().enumerate() {
            *v = if i < count { u32::MAX } else { 0 };
        }
        M(r)
    }
    #[inline(always)]
    pub fn any(self) -> bool {
        wide8!(any(self.0) as bool, ());
        self.0.iter().fold(0, |a, &b| a | b) != 0
    }
    #[inline(always)]
    pub fn all(self) -> bool {
        self.0.iter().fold(u32::MAX, |a, &b| a & b) == u32::MAX
    }
    #[inline(always)]
    pub fn lane(self, i: usize) -> bool {
        self.0[i] != 0
    }
    /// a where set, else b (a bit blend: exact for every value, NaN included).
    #[inline(always)]
    pub fn select(self, a: F<N>, b: F<N>) -> F<N> {
        wide8!(select(self.0, a.0, b.0) as [f32; 8], ());
        let mut r = [0f32; N];
        for i in 0..N {
            let m = self.0[i];
            r[i] = f32::from_bits((a.0[i].to_bits() & m) | (b.0[i].to_bits() & !m));
        }
        F(r)
    }
}

impl<const N: usize> BitAnd for M<N> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        wide8!(iand(self.0, o.0) as [i32; 8], M(lanewise!(self.0, o.0, |x, y| x & y)))
    }
}
impl<const N: usize> BitOr for M<N> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        wide8!(ior(self.0, o.0) as [i32; 8], M(lanewise!(self.0, o.0, |x, y| x | y)))
    }
}
impl<const N: usize> Not for M<N> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        M(self.0.map(|x| !x))
    }
}

/// Three f32 lanes sets: a packet of 3-vectors (structure of arrays).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3<const N: usize> {
    pub x: F<N>,
    pub y: F<N>,
    pub z: F<N>,
}

impl<const N: usize> V3<N> {
    pub const ZERO: Self = V3 { x: F::ZERO, y: F::ZERO, z: F::ZERO };

    #[inline(always)]
    pub fn splat(v: glam::Vec3) -> Self {
        V3 { x: F::splat(v.x), y: F::splat(v.y), z: F::splat(v.z) }
    }
    #[inline(always)]
    pub fn new(x: F<N>, y: F<N>, z: F<N>) -> Self {
        V3 { x, y, z }
    }
    /// glam's `Vec3::dot` order: (x·x') + (y·y') + (z·z').
    #[inline(always)]
    pub fn dot(self, o: Self) -> F<N> {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        V3 { x: self.y * o.z - o.y * self.z, y: self.z * o.x - o.z * self.x, z: self.x * o.y - o.x * self.y }
    }
    #[inline(always)]
    pub fn scale(self, s: F<N>) -> Self {
        V3 { x: self.x * s, y: self.y * s, z: self.z * s }
    }
    #[inline(always)]
    pub fn mul_elem(self, o: Self) -> Self {
        V3 { x: self.x * o.x, y: self.y * o.y, z: self.z * o.z }
    }
    #[inline(always)]
    pub fn length(self) -> F<N> {
        self.dot(self).sqrt()
    }
    /// glam's `normalize_or`: v · (1/|v|) where that reciprocal is finite and positive.
    #[inline(always)]
    pub fn normalize_or(self, fallback: Self) -> Self {
        let rcp = F::ONE / self.length();
        let ok = rcp.is_positive_finite();
        self.scale(rcp).select(ok, fallback)
    }
    #[inline(always)]
    pub fn normalize_or_zero(self) -> Self {
        self.normalize_or(V3::ZERO)
    }
    /// self where `m` is set, else `other`.
    #[inline(always)]
    pub fn select(self, m: M<N>, other: Self) -> Self {
        V3 { x: m.select(self.x, other.x), y: m.select(self.y, other.y), z: m.select(self.z, other.z) }
    }
    /// Σ w_i v_i in the order of `interpolate::lerp3`: v0·w0 + v1·w1 + v2·w2.
    #[inline(always)]
    pub fn lerp3(w: &[F<N>; 3], v: [glam::Vec3; 3]) -> Self {
        V3 {
            x: w[0] * v[0].x + w[1] * v[1].x + w[2] * v[2].x,
            y: w[0] * v[0].y + w[1] * v[1].y + w[2] * v[2].y,
            z: w[0] * v[0].z + w[1] * v[1].z + w[2] * v[2].z,
        }
    }
    /// Lane `i` as a glam vector.
    #[inline(always)]
    pub fn lane(&self, i: usize) -> glam::Vec3 {
        glam::Vec3::new(self.x.0[i], self.y.0[i], self.z.0[i])
    }
    #[inline(always)]
    pub fn set_lane(&mut self, i: usize, v: glam::Vec3) {
        self.x.0[i] = v.x;
        self.y.0[i] = v.y;
        self.z.0[i] = v.z;
    }
}

impl<const N: usize> Add for V3<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3 { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
}
impl<const N: usize> Sub for V3<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V3 { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
}
impl<const N: usize> Neg for V3<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        V3 { x: -self.x, y: -self.y, z: -self.z }
    }
}
impl<const N: usize> AddAssign for V3<N> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bit-operation forms of the lane tests give `f32`'s answers on
    /// every class of value (zeros, subnormals, normals, infinities, NaNs).
    #[test]
    fn lane_tests_match_f32() {
        let specials = [
            0.0,
            -0.0,
            1e-40,
            -1e-40,
            f32::MIN_POSITIVE,
            1.5,
            -2.0,
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            f32::from_bits(0x7f80_0001),
            f32::from_bits(0xffc0_1234),
        ];
        for chunk in specials.chunks(4) {
            let mut x = F::<4>::splat(0.25);
            x.0[..chunk.len()].copy_from_slice(chunk);
            let (nan, finite, sign) = (x.is_nan(), x.is_finite(), x.signum());
            let positive = x.is_positive_finite();
            for i in 0..4 {
                let v = x.0[i];
                assert_eq!(positive.lane(i), v.is_finite() && v > 0.0, "is_positive_finite({v:?})");
                assert_eq!(nan.lane(i), v.is_nan(), "is_nan({v:?})");
                assert_eq!(finite.lane(i), v.is_finite(), "is_finite({v:?})");
                assert_eq!(sign.0[i].to_bits(), v.signum().to_bits(), "signum({v:?})");
            }
        }
    }

    /// The explicit 8-lane AVX forms give the lane loops' bits: every
    /// operation of an 8-lane value against the same operation on two 4-lane
    /// halves (which run the loops), on special floats and random integers.
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn wide_forms_match_the_lane_loops() {
        if !crate::simd::Isa::Avx2.supported() {
            return;
        }
        let floats = [
            0.0,
            -0.0,
            1e-40,
            1.5,
            -2.0,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            3.0,
            -7.25,
            1.5,
            2.0,
            f32::MIN_POSITIVE,
            0.5,
        ];
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state as i32
        };
        for round in 0..64 {
            let pick = |k: usize| floats[(k * 7 + round * 3) % floats.len()];
            let a = F::<8>(std::array::from_fn(pick));
            let b = F::<8>(std::array::from_fn(|k| pick(k + round)));
            let (ia, ib) = (I::<8>(std::array::from_fn(|_| next())), I::<8>(std::array::from_fn(|_| next() % 64)));
            let half = |v: [f32; 8], h: usize| F::<4>(std::array::from_fn(|k| v[h * 4 + k]));
            let ihalf = |v: [i32; 8], h: usize| I::<4>(std::array::from_fn(|k| v[h * 4 + k]));
            let mask = a.lt(b);
            for h in 0..2 {
                let (a4, b4, ia4, ib4) = (half(a.0, h), half(b.0, h), ihalf(ia.0, h), ihalf(ib.0, h));
                let lanes = |m: M<8>| M::<4>(std::array::from_fn(|k| m.0[h * 4 + k]));
                assert_eq!(lanes(a.lt(b)), a4.lt(b4));
                assert_eq!(lanes(a.le(b)), a4.le(b4));
                assert_eq!(lanes(a.gt(b)), a4.gt(b4));
                assert_eq!(lanes(a.ge(b)), a4.ge(b4));
                assert_eq!(lanes(a.eq(b)), a4.eq(b4));
                assert_eq!(lanes(a.is_nan()), a4.is_nan());
                assert_eq!(lanes(a.is_finite()), a4.is_finite());
                assert_eq!(lanes(mask & b.ge(a)), lanes(mask) & b4.ge(a4));
                assert_eq!(lanes(mask | b.ge(a)), lanes(mask) | b4.ge(a4));
                let bits = |v: F<4>| v.0.map(f32::to_bits);
                assert_eq!(bits(half(mask.select(a, b).0, h)), bits(lanes(mask).select(a4, b4)));
                assert_eq!(ihalf((ia + ib).0, h), ia4 + ib4);
                assert_eq!(ihalf((ia - ib).0, h), ia4 - ib4);
                assert_eq!(ihalf((ia * ib).0, h), ia4 * ib4);
                assert_eq!(ihalf(ia.min(ib).0, h), ia4.min(ib4));
                assert_eq!(ihalf(ia.max(ib).0, h), ia4.max(ib4));
                assert_eq!(ihalf(ia.and(ib).0, h), ia4.and(ib4));
                let s = (round % 33) as u32;
                assert_eq!(ihalf(ia.shift_left(s).0, h), ia4.shift_left(s));
                assert_eq!(ihalf(ia.shift_right(s).0, h), ia4.shift_right(s));
                assert_eq!(
                    ihalf(ia.eq(ib).0.map(|m| m as i32), h),
                    I(ia4.eq(ib4).0.map(|m| m as i32)),
                    "eq"
                );
                assert_eq!(
                    ihalf(ia.gt(ib).0.map(|m| m as i32), h),
                    I(ia4.gt(ib4).0.map(|m| m as i32)),
                    "gt"
                );
                assert_eq!(bits(half(ia.to_f32().0, h)), bits(ia4.to_f32()));
            }
            assert_eq!(mask.any(), mask.0.iter().any(|&m| m != 0));
            assert!(!M::<8>::NONE.any() && M::<8>::first(1).any() && M::<8>::first(8).all());
        }
    }
}
