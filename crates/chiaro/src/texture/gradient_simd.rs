//! The packet form of [`super::gradient`]: a bump map's filtered height and
//! its screen derivatives (dH/dx, dH/dy) for N lanes at once, with the scalar
//! code's formulas and operation order in lane operations, so the result
//! differs from [`TextureMap::red_with_screen_derivatives`] only by the
//! vector `log2` of the level of detail (which moves the mip blend by < 1e-6)
//! and, as the sampler's packets, by saturating texel indices beyond ±2^30
//! (uv of ±2^24 on big maps, where f32 has no fraction left).
//!
//! Every `BumpFilter`, wrap mode, uv transform and texel storage is vector
//! code: coordinates, weights, wrapped indices (clamp and power-of-two repeat
//! as vector operations, mirror and other repeats per lane) and texel loads
//! (vector gathers where the CPU has them). Lanes of one packet usually share
//! their mip level; where they do not, each distinct level is filtered for the
//! packet in turn and its lanes kept, so the bits are the same either way.
//!
//! [`TextureMap::red_with_screen_derivatives`]: super::TextureMap::red_with_screen_derivatives

// Lane loops index several parallel arrays by lane on purpose.
#![allow(clippy::needless_range_loop)]

use super::Texture;
use super::gradient::BumpFilter;
use super::mip::{MipLevel, Texels, UNORM16_SCALE};
use super::sample_simd::{PacketMap, UvPacket, assert_in_range, gather, sanitize, transformed, wrap_pairs};
use super::sampler::{Sampler, Wrap, wrap_index};
use crate::simd::math::log2;
use crate::simd::vector::{F, I, M};

/// A height sample for N lanes: the value and its screen derivatives.
#[derive(Clone, Copy, Debug)]
pub struct HeightPacket<const N: usize> {
    /// The height itself (the bump kernel needs only the derivatives; the tests compare it).
    #[allow(dead_code)]
    pub h: F<N>,
    pub dh_dx: F<N>,
    pub dh_dy: F<N>,
}

impl PacketMap<'_> {
    /// [`TextureMap::red_with_screen_derivatives`] for the lanes of `mask`
    /// (others read as 0): the red channel at mesh uv and its screen
    /// derivatives, through the map's uv transform (chain rule).
    ///
    /// [`TextureMap::red_with_screen_derivatives`]: super::TextureMap::red_with_screen_derivatives
    #[inline(always)]
    pub fn red_with_screen_derivatives<const N: usize>(
        &self,
        filter: BumpFilter,
        uv: &UvPacket<N>,
        mask: M<N>,
    ) -> HeightPacket<N> {
        let p = match self.transform() {
            None => *uv,
            Some(a) => transformed(a, uv),
        };
        let [h, gu, gv] = self.map.texture.red_gradient_packet(&self.map.sampler, filter, &p, mask);
        // grad · duv (glam's Vec2::dot: x·x' + y·y').
        HeightPacket { h, dh_dx: gu * p.dudx + gv * p.dvdx, dh_dy: gu * p.dudy + gv * p.dvdy }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn gradient_avx2(t: &Texture, s: &Sampler, filter: BumpFilter, uv: &UvPacket<8>, mask: M<8>) -> [F<8>; 3] {
    t.red_gradient_body::<8, true>(s, filter, uv, mask)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn gradient_avx512(t: &Texture, s: &Sampler, filter: BumpFilter, uv: &UvPacket<16>, mask: M<16>) -> [F<16>; 3] {
    t.red_gradient_body::<16, true>(s, filter, uv, mask)
}

/// Red channel of the texels at `index` of one level: a vector gather (32-bit
/// words; a unorm16 texel's red is the low half of its first word) with
/// `GATHER`, else lane by lane; `mip::decode16`'s multiply either way.
#[inline(always)]
fn red<const N: usize, const GATHER: bool>(level: &MipLevel, index: I<N>) -> F<N> {
    match level.storage() {
        Texels::F32(texels) => {
            assert_in_range(&[index], texels.len());
            // SAFETY: every index is a texel of the level (asserted); the red
            // float is at 4·index; GATHER only from AVX2 / AVX-512 callers.
            unsafe { gather::<N, GATHER>(texels.as_ptr().cast::<f32>(), index.shift_left(2)) }
        }
        Texels::Unorm16(texels) => {
            assert_in_range(&[index], texels.len());
            if GATHER {
                // SAFETY: as above; the 4 bytes at texel start (red, green) are
                // inside the texel. Gathers need no alignment.
                let words = unsafe { gather::<N, true>(texels.as_ptr().cast::<f32>(), index.shift_left(1)) };
                return words.to_bits().and(I::splat(0xffff)).to_f32() * UNORM16_SCALE;
            }
            let mut r = [0f32; N];
            for i in 0..N {
                r[i] = texels[index.0[i] as usize][0] as f32 * UNORM16_SCALE;
            }
            F(r)
        }
    }
}

/// Wrapped index `i` along an axis of `size` texels (`wrap_index`): clamp and
/// power-of-two repeat as vector operations, the rest per lane.
#[inline(always)]
fn wrap_lanes<const N: usize>(i: I<N>, size: u32, wrap: Wrap) -> I<N> {
    let last = I::splat(size as i32 - 1);
    match wrap {
        Wrap::Clamp => i.max(I::splat(0)).min(last),
        Wrap::Repeat if size.is_power_of_two() => i.and(last),
        _ => {
            let mut r = [0i32; N];
            for k in 0..N {
                r[k] = wrap_index(i.0[k] as i64, size, wrap) as i32;
            }
            I(r)
        }
    }
}

/// Uniform cubic B-spline weights for fraction `a` and their derivatives
/// (`gradient::bspline`'s expressions, in its order).
#[inline(always)]
fn bspline<const N: usize>(a: F<N>) -> ([F<N>; 4], [F<N>; 4]) {
    let (a2, a3) = (a * a, a * a * a);
    let m = F::ONE - a;
    let (six, two) = (F::splat(6.0), F::splat(2.0));
    let w = [
        m * m * m / six,
        (F::splat(3.0) * a3 - F::splat(6.0) * a2 + F::splat(4.0)) / six,
        (F::splat(-3.0) * a3 + F::splat(3.0) * a2 + F::splat(3.0) * a + F::ONE) / six,
        a3 / six,
    ];
    let d = [
        -m * m / two,
        (F::splat(3.0) * a2 - F::splat(4.0) * a) / two,
        (F::splat(-3.0) * a2 + F::splat(2.0) * a + F::ONE) / two,
        a2 / two,
    ];
    (w, d)
}

impl Texture {
    /// [`Texture::red_with_gradient`] for the lanes of `mask` (others 0):
    /// [value, ∂/∂u, ∂/∂v]. Compiled out of line for AVX2 / AVX-512 and chosen
    /// by width where the CPU has it, as [`Texture::sample_packet`].
    #[inline]
    pub fn red_gradient_packet<const N: usize>(
        &self,
        sampler: &Sampler,
        filter: BumpFilter,
        uv: &UvPacket<N>,
        mask: M<N>,
    ) -> [F<N>; 3] {
        #[cfg(target_arch = "x86_64")]
        {
            use super::sample_simd::cast_mask;
            use crate::simd::Isa;
            if N == 8 && Isa::Avx2.supported() {
                // SAFETY: N == 8, so the types have the same layout; AVX2 is present.
                let r = unsafe {
                    gradient_avx2(self, sampler, filter, &*(uv as *const _ as *const UvPacket<8>), cast_mask(mask))
                };
                return unsafe { std::mem::transmute_copy(&r) };
            }
            if N == 16 && Isa::Avx512.supported() {
                // SAFETY: N == 16, as above; AVX-512 is present.
                let r = unsafe {
                    gradient_avx512(self, sampler, filter, &*(uv as *const _ as *const UvPacket<16>), cast_mask(mask))
                };
                return unsafe { std::mem::transmute_copy(&r) };
            }
        }
        self.red_gradient_lanes(sampler, filter, uv, mask)
    }

    #[inline(never)]
    fn red_gradient_lanes<const N: usize>(
        &self,
        sampler: &Sampler,
        filter: BumpFilter,
        uv: &UvPacket<N>,
        mask: M<N>,
    ) -> [F<N>; 3] {
        self.red_gradient_body::<N, false>(sampler, filter, uv, mask)
    }

    /// The scalar `red_with_gradient`'s level choice and blend: λ from the
    /// footprint, level floor(λ) alone for λ ≤ 0 (or NaN) and past the last
    /// level, else floor(λ) and the next blended by fract(λ).
    #[inline(always)]
    fn red_gradient_body<const N: usize, const GATHER: bool>(
        &self,
        sampler: &Sampler,
        filter: BumpFilter,
        uv: &UvPacket<N>,
        mask: M<N>,
    ) -> [F<N>; 3] {
        let (u, v) = (sanitize(uv.u), sanitize(uv.v));
        let (w, h) = (self.size.x, self.size.y);
        let (ax, ay) = (uv.dudx * w, uv.dvdx * h);
        let (bx, by) = (uv.dudy * w, uv.dvdy * h);
        let px = (ax * ax + ay * ay).sqrt();
        let py = (bx * bx + by * by).sqrt();
        let lambda = log2(px.max(py));
        // NaN and λ ≤ 0 give level 0 with no blend, λ ≥ last the last level alone.
        let (d, f) = self.level_pair(lambda);
        let mut out = [F::<N>::ZERO; 3];
        let mut todo = mask;
        // Each distinct level of the packet's lanes in turn (usually one).
        while todo.any() {
            let mut level = 0;
            for i in 0..N {
                if todo.lane(i) {
                    level = d.0[i];
                    break;
                }
            }
            let here = d.eq(I::splat(level)) & todo;
            todo = todo & !here;
            let level = level as usize;
            let lower = self.red_at_level::<N, GATHER>(level, sampler, filter, u, v);
            let mut r = lower;
            let blend = f.gt(F::ZERO) & here;
            if blend.any() {
                // Blending lanes have λ < last, so level + 1 exists.
                let upper = self.red_at_level::<N, GATHER>(level + 1, sampler, filter, u, v);
                // v0 + (v1 − v0)·f for the value, Vec2::lerp (a·(1 − f) + b·f) for the gradient.
                let g = F::ONE - f;
                r[0] = blend.select(lower[0] + (upper[0] - lower[0]) * f, lower[0]);
                r[1] = blend.select(lower[1] * g + upper[1] * f, lower[1]);
                r[2] = blend.select(lower[2] * g + upper[2] * f, lower[2]);
            }
            for c in 0..3 {
                out[c] = here.select(r[c], out[c]);
            }
        }
        out
    }

    /// Value and uv gradient of the filtered height within one level, for
    /// every lane (`gradient::bilinear_red` / `bicubic_red`, texel-axis
    /// derivatives scaled to uv: s = u·W − 1/2, t = v·H − 1/2).
    #[inline(always)]
    fn red_at_level<const N: usize, const GATHER: bool>(
        &self,
        level: usize,
        sampler: &Sampler,
        filter: BumpFilter,
        u: F<N>,
        v: F<N>,
    ) -> [F<N>; 3] {
        let level = &self.levels[level];
        let (width, height) = (level.width, level.height);
        let s = u * width as f32 - F::splat(0.5);
        let t = v * height as f32 - F::splat(0.5);
        let (s0, t0) = (s.floor(), t.floor());
        let (value, ds, dt) = match filter {
            BumpFilter::Bilinear => {
                let (a, b) = (s - s0, t - t0);
                let (x0, x1) = wrap_pairs(s0, I::splat(width as i32), width.is_power_of_two(), sampler.wrap_s);
                let (y0, y1) = wrap_pairs(t0, I::splat(height as i32), height.is_power_of_two(), sampler.wrap_t);
                // Rows counted from the top.
                let (last_row, w) = (I::splat(height as i32 - 1), I::splat(width as i32));
                let (r0, r1) = ((last_row - y0) * w, (last_row - y1) * w);
                let h00 = red::<N, GATHER>(level, r0 + x0);
                let h10 = red::<N, GATHER>(level, r0 + x1);
                let h01 = red::<N, GATHER>(level, r1 + x0);
                let h11 = red::<N, GATHER>(level, r1 + x1);
                let bottom = h00 + (h10 - h00) * a;
                let top = h01 + (h11 - h01) * a;
                let value = bottom + (top - bottom) * b;
                let ds = (h10 - h00) * (F::ONE - b) + (h11 - h01) * b;
                (value, ds, top - bottom)
            }
            BumpFilter::Bicubic => {
                let (ws, dss) = bspline(s - s0);
                let (wt, dts) = bspline(t - t0);
                // Texel indices s0 − 1 .. s0 + 2 (saturated far out, as the sampler's).
                let i = s0.clamp(-1_073_741_824.0, 1_073_741_824.0).to_i32() - I::splat(1);
                let j = t0.clamp(-1_073_741_824.0, 1_073_741_824.0).to_i32() - I::splat(1);
                let (last_row, w) = (I::splat(height as i32 - 1), I::splat(width as i32));
                let mut columns = [I::<N>::splat(0); 4];
                for k in 0..4 {
                    columns[k] = wrap_lanes(i + I::splat(k as i32), width, sampler.wrap_s);
                }
                let (mut value, mut ds, mut dt) = (F::<N>::ZERO, F::<N>::ZERO, F::<N>::ZERO);
                for dj in 0..4 {
                    let row = (last_row - wrap_lanes(j + I::splat(dj as i32), height, sampler.wrap_t)) * w;
                    let (mut rv, mut rd) = (F::<N>::ZERO, F::<N>::ZERO);
                    for di in 0..4 {
                        let h = red::<N, GATHER>(level, row + columns[di]);
                        rv += ws[di] * h;
                        rd += dss[di] * h;
                    }
                    value += rv * wt[dj];
                    ds += rd * wt[dj];
                    dt += rv * dts[dj];
                }
                (value, ds, dt)
            }
        };
        [value, ds * width as f32, dt * height as f32]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::{ColorSpace, TextureMap, UvTransform};
    use glam::{Vec2, Vec4};
    use std::sync::Arc;

    struct Rng(u64);
    impl Rng {
        fn unit(&mut self) -> f32 {
            crate::test_rng::unit(&mut self.0)
        }
    }

    /// A random height texture: unorm16 (from 8-bit) or f32 texels.
    fn texture(w: u32, h: u32, f32_texels: bool, rng: &mut Rng) -> Texture {
        if f32_texels {
            let texels = (0..w * h).map(|_| Vec4::new(rng.unit() * 2.0 - 0.5, rng.unit(), 0.0, 1.0)).collect();
            Texture::from_linear_rgba(w, h, texels).unwrap()
        } else {
            let rgba: Vec<u8> = (0..w * h * 4).map(|_| (rng.unit() * 255.0) as u8).collect();
            Texture::from_rgba8(w, h, &rgba, ColorSpace::Linear).unwrap()
        }
    }

    /// Packets of 8 (and 4 and 16, the other packet widths) against the
    /// scalar `red_with_screen_derivatives`, lane by lane, with partial
    /// masks, for both filters, every wrap (the same or another along t),
    /// both storages, with and without a uv transform, power-of-two and other
    /// sizes, on random uvs and footprints from 1/64 texel per pixel
    /// (magnified) to 64 texels (minified across several levels) in random
    /// directions.
    ///
    /// Tolerance: the value within 1e-5 and each derivative within
    /// 1e-5 · (1 + |scalar|) (the vector log2 moves the mip blend fraction
    /// by < 1e-6): measured worst figures are printed. A lane whose λ sits
    /// within that of a level boundary may take the other level; it is
    /// rechecked against the scalar result with the footprint scaled by
    /// 1 ± 1e-5, and such lanes must stay under 0.1% of those checked.
    #[test]
    fn packets_match_the_scalar_gradient() {
        let mut rng = Rng(0xb0b0_1234_5678_9abc);
        let (mut checked, mut boundary) = (0, 0);
        let mut worst = [0.0f32; 3];
        for (w, h) in [(64, 64), (37, 20), (1, 1), (128, 16), (16, 64)] {
            for f32_texels in [false, true] {
                let tex = Arc::new(texture(w, h, f32_texels, &mut rng));
                let wraps = [Wrap::Repeat, Wrap::Clamp, Wrap::Mirror];
                for (k, wrap) in wraps.into_iter().enumerate() {
                    for filter in [BumpFilter::Bilinear, BumpFilter::Bicubic] {
                        for transform in [false, true] {
                            let mut map = TextureMap::new(tex.clone());
                            map.sampler = map.sampler.with_wrap(wrap);
                            if transform {
                                // Another wrap along t (the axes wrap independently).
                                map.sampler.wrap_t = wraps[(k + 1) % 3];
                                map.transform = UvTransform {
                                    offset: Vec2::new(0.3, -0.2),
                                    repeat: Vec2::new(2.5, 1.5),
                                    rotation: 0.7,
                                    center: Vec2::new(0.5, 0.25),
                                    ..Default::default()
                                };
                            }
                            for (n, b) in [
                                check::<8>(&map, filter, &mut rng, &mut worst),
                                check::<4>(&map, filter, &mut rng, &mut worst),
                                check::<16>(&map, filter, &mut rng, &mut worst),
                            ] {
                                checked += n;
                                boundary += b;
                            }
                        }
                    }
                }
            }
        }
        eprintln!("worst differences (value, dh/dx, dh/dy relative): {worst:?}; {boundary} boundary lanes");
        assert!(checked > 50_000, "{checked}");
        assert!(boundary * 1000 < checked, "{boundary} boundary lanes of {checked}");
    }

    /// Lanes checked, and of those the level-boundary ones.
    fn check<const N: usize>(
        map: &TextureMap,
        filter: BumpFilter,
        rng: &mut Rng,
        worst: &mut [f32; 3],
    ) -> (usize, usize) {
        let packet = PacketMap::new(map);
        let (mut n, mut boundary) = (0, 0);
        for round in 0..24 {
            let mut uv =
                UvPacket { u: F::<N>::ZERO, v: F::ZERO, dudx: F::ZERO, dvdx: F::ZERO, dudy: F::ZERO, dvdy: F::ZERO };
            // Every other round the lanes share a footprint scale (one level,
            // the common case); else each lane has its own.
            let shared = (2.0f32).powf(rng.unit() * 12.0 - 6.0) / 64.0;
            for i in 0..N {
                let scale = if round % 2 == 0 { shared } else { (2.0f32).powf(rng.unit() * 12.0 - 6.0) / 64.0 };
                let stretch = if rng.unit() < 0.5 { 1.0 } else { 1.0 + rng.unit() * 4.0 };
                let angle = rng.unit() * std::f32::consts::TAU;
                uv.u.0[i] = rng.unit() * 6.0 - 3.0;
                uv.v.0[i] = rng.unit() * 6.0 - 3.0;
                uv.dudx.0[i] = scale * stretch * angle.cos();
                uv.dvdx.0[i] = scale * stretch * angle.sin();
                uv.dudy.0[i] = -scale * angle.sin();
                uv.dvdy.0[i] = scale * angle.cos();
            }
            if round == 5 {
                // Degenerate footprints: zero (magnified), NaN and infinite derivatives.
                uv.dudx.0[0] = 0.0;
                uv.dvdx.0[0] = 0.0;
                uv.dudy.0[0] = 0.0;
                uv.dvdy.0[0] = 0.0;
                uv.dudx.0[1] = f32::NAN;
                uv.dudy.0[2] = f32::INFINITY;
                uv.u.0[3] = f32::NAN;
            }
            let mask = M::first(if round % 3 == 0 { N - 3 } else { N });
            let got = packet.red_with_screen_derivatives(filter, &uv, mask);
            for i in 0..N {
                let (g, gx, gy) = (got.h.0[i], got.dh_dx.0[i], got.dh_dy.0[i]);
                if !mask.lane(i) {
                    assert_eq!((g, gx, gy), (0.0, 0.0, 0.0), "masked lane {i} must read 0");
                    continue;
                }
                let lane = |e: f32| {
                    map.red_with_screen_derivatives(
                        filter,
                        Vec2::new(uv.u.0[i], uv.v.0[i]),
                        Vec2::new(uv.dudx.0[i], uv.dvdx.0[i]) * e,
                        Vec2::new(uv.dudy.0[i], uv.dvdy.0[i]) * e,
                    )
                };
                let want = lane(1.0);
                // |a − b| / scale; equal values (infinities included) and NaN
                // for NaN count as no difference (a NaN derivative must not
                // make the scale NaN and fail equal lanes).
                let diff = |a: f32, b: f32, scale: f32| {
                    if a == b || (a.is_nan() && b.is_nan()) { 0.0 } else { (a - b).abs() / scale }
                };
                let off = |w: (f32, f32, f32)| {
                    [diff(g, w.0, 1.0), diff(gx, w.1, 1.0 + w.1.abs()), diff(gy, w.2, 1.0 + w.2.abs())]
                };
                let d = off(want);
                let tol = 1e-5;
                if d.iter().any(|&x| x > tol || x.is_nan()) {
                    // A level boundary case flips with a nudged footprint too.
                    let nudged = [lane(1.0 + 1e-5), lane(1.0 - 1e-5)];
                    let nudged_matches = nudged.iter().any(|&w| off(w).iter().all(|&x| x <= tol));
                    assert!(
                        nudged_matches,
                        "{filter:?} {:?} lane {i} of {N}: packet {:?} vs scalar {want:?} (uv {:?}, footprint {:?} {:?})",
                        map.sampler,
                        (g, gx, gy),
                        (uv.u.0[i], uv.v.0[i]),
                        (uv.dudx.0[i], uv.dvdx.0[i]),
                        (uv.dudy.0[i], uv.dvdy.0[i])
                    );
                    boundary += 1;
                    n += 1;
                    continue;
                }
                for c in 0..3 {
                    worst[c] = worst[c].max(d[c]);
                }
                n += 1;
            }
        }
        (n, boundary)
    }

    /// The vector gathers give the lane-by-lane loads' bits (both storages).
    #[test]
    fn gathered_and_lane_loads_agree() {
        if !crate::simd::Isa::Avx2.supported() {
            return;
        }
        let mut rng = Rng(77);
        for f32_texels in [false, true] {
            let tex = texture(37, 21, f32_texels, &mut rng);
            let level = tex.level(0);
            for _ in 0..50 {
                let index = I::<8>(std::array::from_fn(|_| (rng.unit() * (37.0 * 21.0 - 1.0)) as i32));
                let a = red::<8, false>(level, index);
                // SAFETY-free: the gather form runs only where AVX2 is (checked above).
                let b = red::<8, true>(level, index);
                assert_eq!(a.0.map(f32::to_bits), b.0.map(f32::to_bits));
                for k in 0..8 {
                    assert_eq!(a.0[k], level.at_index(index.0[k] as usize).x);
                }
            }
        }
    }
}
