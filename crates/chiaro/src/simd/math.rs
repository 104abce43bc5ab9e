//! Vector `exp2`, `log2`, `pow`, `sin_cos`, `atan2` and `asin` from
//! polynomials built of the lane operations only, so every ISA path and packet
//! width gives the same bits. Accuracy is far below half an 8-bit step of the
//! final colour (tests: `exp2` and `log2` within 4e-7 relative / absolute of
//! libm, `atan2` and `asin` within 4e-7 radians of f64).

use super::vector::{F, I};

/// 2^x. Relative error < 4e-7; 0 below 2^-126 (and for NaN), +∞ from 128 up.
#[inline(always)]
pub fn exp2<const N: usize>(x: F<N>) -> F<N> {
    let tiny = !x.ge(F::splat(-126.0)); // also NaN
    let huge = x.ge(F::splat(128.0));
    let x = x.clamp(-126.0, 127.0);
    let xi = x.floor();
    let f = x - xi;
    // 2^f on [0, 1): relative least squares fit, degree 6 (max error 3.6e-9).
    let p = F::splat(0.000_216_906_09);
    let p = p * f + F::splat(0.001_244_308_2);
    let p = p * f + F::splat(0.009_678_473);
    let p = p * f + F::splat(0.055_483_525);
    let p = p * f + F::splat(0.240_229_8);
    let p = p * f + F::splat(std::f32::consts::LN_2);
    let p = p * f + F::splat(1.0);
    let scale = (xi.to_i32() + I::splat(127)).shift_left(23).from_bits();
    let r = p * scale;
    huge.select(F::splat(f32::INFINITY), tiny.select(F::ZERO, r))
}

/// log2(x). Error < 2e-7 · max(1, |log2 x|) for normal x; −∞ for x ≤ 0 (and for
/// subnormals), NaN for NaN, +∞ for +∞.
#[inline(always)]
pub fn log2<const N: usize>(x: F<N>) -> F<N> {
    let bits = x.to_bits();
    // Split x = 2^e · m with m in [√½, √2): t = (m − 1)/(m + 1) is then at most 0.1716.
    let offset = I::splat(0x3f35_04f3); // bits of √½
    let shifted = bits - offset;
    let e = shifted.shift_right(23); // arithmetic shift: the exponent relative to √½'s
    let m = (bits - e.shift_left(23)).from_bits();
    let t = (m - F::ONE) / (m + F::ONE);
    let t2 = t * t;
    // 2/ln 2 · atanh(t) = log2(m): the odd series through t^9 (error < 1e-9).
    const K: f32 = std::f32::consts::LOG2_E * 2.0;
    let p = F::splat(K / 9.0);
    let p = p * t2 + F::splat(K / 7.0);
    let p = p * t2 + F::splat(K / 5.0);
    let p = p * t2 + F::splat(K / 3.0);
    let p = p * t2 + F::splat(K);
    let r = e.to_f32() + t * p;
    let positive_normal = x.ge(F::splat(f32::MIN_POSITIVE));
    let r = positive_normal.select(r, F::splat(f32::NEG_INFINITY));
    let r = x.eq(F::splat(f32::INFINITY)).select(F::splat(f32::INFINITY), r);
    x.is_nan().select(x, r)
}

/// x^y for x ≥ 0 as exp2(y · log2 x): 0^y = 0 for y > 0, x^0 = 1.
#[inline(always)]
pub fn pow<const N: usize>(x: F<N>, y: F<N>) -> F<N> {
    let r = exp2(y * log2(x));
    y.eq(F::ZERO).select(F::ONE, r)
}

/// (sin x, cos x), error < 3e-7 for |x| up to a few thousand (Cody–Waite
/// reduction by π/2, Taylor polynomials on [−π/4, π/4]).
#[inline(always)]
pub fn sin_cos<const N: usize>(x: F<N>) -> (F<N>, F<N>) {
    use std::f32::consts::FRAC_2_PI;
    let k = (x * FRAC_2_PI + F::splat(0.5)).floor();
    // π/2 in two parts: the high part has few bits so k·hi is exact.
    const HI: f32 = 1.570_312_5;
    const LO: f32 = 4.838_268e-4;
    let r = (x - k * HI) - k * LO;
    let r2 = r * r;
    let s = F::splat(1.0 / 362_880.0);
    let s = s * r2 - F::splat(1.0 / 5040.0);
    let s = s * r2 + F::splat(1.0 / 120.0);
    let s = s * r2 - F::splat(1.0 / 6.0);
    let s = (s * r2) * r + r;
    let c = F::splat(-1.0 / 3_628_800.0);
    let c = c * r2 + F::splat(1.0 / 40320.0);
    let c = c * r2 - F::splat(1.0 / 720.0);
    let c = c * r2 + F::splat(1.0 / 24.0);
    let c = c * r2 - F::splat(0.5);
    let c = c * r2 + F::ONE;
    let q = k.to_i32().and(I::splat(3));
    let swap = q.and(I::splat(1)).eq(I::splat(1));
    let (sin, cos) = (swap.select(c, s), swap.select(s, c));
    // Quadrants 2, 3 negate sine; 1, 2 negate cosine.
    let neg_sin = q.and(I::splat(2)).eq(I::splat(2));
    let neg_cos = (q + I::splat(1)).and(I::splat(2)).eq(I::splat(2));
    (neg_sin.select(-sin, sin), neg_cos.select(-cos, cos))
}

/// atan2(y, x) in [−π, π], error < 4e-7 radians (atan2(±0, ±0) = 0; finite
/// inputs). Cephes `atanf`'s reduction and polynomial on the octant ratio
/// min(|x|, |y|) / max(|x|, |y|) in [0, 1], then the octant and quadrant by selects.
#[inline(always)]
pub fn atan2<const N: usize>(y: F<N>, x: F<N>) -> F<N> {
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = (ax.min(ay), ax.max(ay));
    let a = hi.gt(F::ZERO).select(lo / hi, F::ZERO);
    // Above tan(π/8): atan a = π/4 + atan((a − 1)/(a + 1)), the argument within ±tan(π/8).
    let big = a.gt(F::splat(0.414_213_57));
    let t = big.select((a - F::ONE) / (a + F::ONE), a);
    let z = t * t;
    let p = F::splat(8.053_744_5e-2);
    let p = p * z - F::splat(1.387_768_6e-1);
    let p = p * z + F::splat(1.997_771_1e-1);
    let p = p * z - F::splat(3.333_295e-1);
    let r = (p * z) * t + t;
    let r = big.select(r + F::splat(FRAC_PI_4), r);
    let r = ay.gt(ax).select(F::splat(FRAC_PI_2) - r, r);
    let r = x.lt(F::ZERO).select(F::splat(PI) - r, r);
    // The sign of y (its sign bit, so −0 gives −π on the negative x axis as libm).
    y.to_bits().lt(I::splat(0)).select(-r, r)
}

/// asin(x) for x in [−1, 1] (clamped), error < 4e-7 radians: atan2(x, √((1 − x)(1 + x))),
/// whose factors are exact near ±1 where 1 − x² would cancel.
#[inline(always)]
pub fn asin<const N: usize>(x: F<N>) -> F<N> {
    let x = x.clamp(-1.0, 1.0);
    atan2(x, ((F::ONE - x) * (F::ONE + x)).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lanes(f: impl Fn(F<8>) -> F<8>, x: f32) -> f32 {
        f(F::splat(x)).0[3]
    }

    #[test]
    fn exp2_matches_libm() {
        let mut worst = 0.0f64;
        for i in -12_000..12_000 {
            let x = i as f32 * 0.01;
            let got = lanes(exp2, x) as f64;
            let want = (x as f64).exp2();
            worst = worst.max((got / want - 1.0).abs());
        }
        assert!(worst < 4e-7, "exp2 relative error {worst}");
        assert_eq!(lanes(exp2, 0.0), 1.0);
        assert_eq!(lanes(exp2, 3.0), 8.0);
        assert_eq!(lanes(exp2, -200.0), 0.0);
        assert_eq!(lanes(exp2, f32::NEG_INFINITY), 0.0);
        assert_eq!(lanes(exp2, 200.0), f32::INFINITY);
    }

    #[test]
    fn log2_matches_libm() {
        let mut worst = 0.0f64;
        let mut x = 1e-30f32;
        while x < 1e30 {
            let got = lanes(log2, x) as f64;
            let want = (x as f64).log2();
            // Absolute near 1, relative (in f32 ulps of the result) far from it.
            worst = worst.max((got - want).abs() / want.abs().max(1.0));
            x *= 1.0137;
        }
        assert!(worst < 2e-7, "log2 error {worst}");
        for x in [0.25f32, 0.5, 1.0, 2.0, 1024.0] {
            assert_eq!(lanes(log2, x), x.log2());
        }
        assert_eq!(lanes(log2, 0.0), f32::NEG_INFINITY);
        assert_eq!(lanes(log2, -1.0), f32::NEG_INFINITY);
        assert_eq!(lanes(log2, f32::INFINITY), f32::INFINITY);
        assert!(lanes(log2, f32::NAN).is_nan());
    }

    #[test]
    fn pow_on_blinn_phong_range() {
        let mut worst = 0.0f32;
        for i in 0..=1000 {
            let x = i as f32 / 1000.0;
            for y in [1.0f32, 2.0, 30.0, 100.0, 1000.0] {
                let got = pow(F::<4>::splat(x), F::splat(y)).0[0];
                worst = worst.max((got - x.powf(y)).abs());
            }
        }
        assert!(worst < 1e-5, "pow absolute error {worst}");
        assert_eq!(pow(F::<4>::splat(0.0), F::splat(2.0)).0[0], 0.0);
        assert_eq!(pow(F::<4>::splat(5.0), F::splat(0.0)).0[0], 1.0);
    }

    #[test]
    fn sin_cos_matches_libm() {
        let mut worst = 0.0f32;
        for i in -20_000..20_000 {
            let x = i as f32 * 0.001;
            let (s, c) = sin_cos(F::<4>::splat(x));
            worst = worst.max((s.0[0] - x.sin()).abs()).max((c.0[0] - x.cos()).abs());
        }
        assert!(worst < 3e-7, "sin_cos error {worst}");
    }

    #[test]
    fn atan2_matches_f64() {
        let mut worst = 0.0f64;
        // Every direction on a fine circle at several radii, and the axes.
        for r in [1e-3f32, 0.7, 1.0, 3.0, 1e4] {
            for i in 0..=20_000 {
                let phi = (i as f64 / 20_000.0 - 0.5) * 2.0 * std::f64::consts::PI;
                let (y, x) = ((phi.sin() * r as f64) as f32, (phi.cos() * r as f64) as f32);
                let got = atan2(F::<4>::splat(y), F::splat(x)).0[0] as f64;
                let want = (y as f64).atan2(x as f64);
                worst = worst.max((got - want).abs());
            }
        }
        assert!(worst < 4e-7, "atan2 error {worst}");
        let at = |y: f32, x: f32| atan2(F::<4>::splat(y), F::splat(x)).0[0];
        assert_eq!(at(0.0, 0.0), 0.0);
        assert_eq!(at(0.0, 1.0), 0.0);
        assert!((at(1.0, 0.0) - std::f32::consts::FRAC_PI_2).abs() < 1e-7);
        assert!((at(0.0, -1.0) - std::f32::consts::PI).abs() < 1e-7);
        assert!((at(-0.0, -1.0) + std::f32::consts::PI).abs() < 1e-7);
    }

    #[test]
    fn asin_matches_f64() {
        let mut worst = 0.0f64;
        for i in -100_000..=100_000 {
            let x = i as f32 / 100_000.0;
            let got = asin(F::<4>::splat(x)).0[0] as f64;
            worst = worst.max((got - (x as f64).asin()).abs());
        }
        // Near ±1, where asin is steepest.
        for i in 0..10_000 {
            let x = 1.0 - i as f32 * 1e-7;
            for x in [x, -x] {
                let got = asin(F::<4>::splat(x)).0[0] as f64;
                worst = worst.max((got - (x as f64).asin()).abs());
            }
        }
        assert!(worst < 4e-7, "asin error {worst}");
        assert_eq!(asin(F::<4>::splat(2.0)).0[0], std::f32::consts::FRAC_PI_2);
    }
}
