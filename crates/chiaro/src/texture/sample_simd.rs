//! Packet texture sampling: the GL filters of [`Texture::sample`] for N lanes
//! at once (structure of arrays). Coordinates, level of detail, packet_anisotropic
//! probe placement, weights and blends are vector operations; the texel
//! fetches are per lane (each lane may read another mip level). The level of
//! detail uses the vector `log2`, so results differ from the scalar reference
//! only by that polynomial's rounding (tests compare the two).

// Lane loops index several parallel arrays by lane on purpose.
#![allow(clippy::needless_range_loop)]

use glam::{Affine2, Vec4};

use super::mip::{Texels, UNORM16_SCALE, wrap_pair};
use super::sampler::{MagFilter, MinFilter, Sampler, Wrap, wrap_index};
use super::{Texture, TextureMap, UV_LIMIT};
use crate::simd::math::log2;
use crate::simd::vector::{F, I, M};

/// uv and its screen derivatives for N lanes.
#[derive(Clone, Copy, Debug)]
pub struct UvPacket<const N: usize> {
    pub u: F<N>,
    pub v: F<N>,
    pub dudx: F<N>,
    pub dvdx: F<N>,
    pub dudy: F<N>,
    pub dvdy: F<N>,
}

/// RGBA for N lanes.
pub type Rgba<const N: usize> = [F<N>; 4];

/// A texture map prepared for packets: its uv transform as an affine matrix,
/// computed once per triangle instead of once per pixel.
#[derive(Clone, Copy, Debug)]
pub struct PacketMap<'a> {
    pub map: &'a TextureMap,
    transform: Option<Affine2>,
}

impl<'a> PacketMap<'a> {
    pub fn new(map: &'a TextureMap) -> Self {
        let transform = (!map.transform.is_identity()).then(|| map.transform.matrix());
        PacketMap { map, transform }
    }

    /// [`TextureMap::sample`] for the lanes of `mask` (others read as 0).
    #[inline(always)]
    pub fn sample<const N: usize>(&self, uv: &UvPacket<N>, mask: M<N>) -> Rgba<N> {
        match self.transform {
            None => self.map.texture.sample_packet(&self.map.sampler, uv, mask),
            Some(a) => self.map.texture.sample_packet(&self.map.sampler, &transformed(a, uv), mask),
        }
    }

    /// Whether `other` reads the same texel positions with the same weights
    /// for every uv: the same uv set and transform, sampler and level sizes
    /// (an albedo map and its normal map usually do).
    pub fn shares_footprint(&self, other: &PacketMap) -> bool {
        let (a, b) = (self.map, other.map);
        a.channel == b.channel
            && a.sampler == b.sampler
            && a.transform == b.transform
            && a.texture.same_levels(&b.texture)
    }

    /// `(self.sample(uv), other.sample(uv))` for maps that
    /// [`PacketMap::shares_footprint`]: the level of detail, wraps and weights
    /// once for both; the same bits as the two samples.
    #[inline(always)]
    pub fn sample_pair<const N: usize>(&self, other: &PacketMap, uv: &UvPacket<N>, mask: M<N>) -> (Rgba<N>, Rgba<N>) {
        let (a, b, s) = (&self.map.texture, &other.map.texture, &self.map.sampler);
        match self.transform {
            None => a.sample_pair_packet(b, s, uv, mask),
            Some(t) => a.sample_pair_packet(b, s, &transformed(t, uv), mask),
        }
    }

    /// The map's uv transform, if it has one (as an affine matrix).
    #[inline(always)]
    pub(super) fn transform(&self) -> Option<Affine2> {
        self.transform
    }
}

/// uv through an affine uv transform, its linear part applied to the
/// derivatives (the chain rule), in glam's `transform_point2` /
/// `transform_vector2` order.
#[inline(always)]
pub(super) fn transformed<const N: usize>(a: Affine2, uv: &UvPacket<N>) -> UvPacket<N> {
    let (m, t) = (a.matrix2, a.translation);
    let (ax, ay) = (m.x_axis, m.y_axis);
    UvPacket {
        u: uv.u * ax.x + uv.v * ay.x + F::splat(t.x),
        v: uv.u * ax.y + uv.v * ay.y + F::splat(t.y),
        dudx: uv.dudx * ax.x + uv.dvdx * ay.x,
        dvdx: uv.dudx * ax.y + uv.dvdx * ay.y,
        dudy: uv.dudy * ax.x + uv.dvdy * ay.x,
        dvdy: uv.dudy * ax.y + uv.dvdy * ay.y,
    }
}

/// NaN -> 0 and ±∞ -> ±2^24 (as the scalar `sanitize_uv`).
#[inline(always)]
pub(super) fn sanitize<const N: usize>(x: F<N>) -> F<N> {
    x.is_nan().select(F::ZERO, x.clamp(-UV_LIMIT, UV_LIMIT))
}

/// Texel indices into each lane's level: the four bilinear neighbours
/// (x0 y0, x1 y0, x0 y1, x1 y1, rows counted from the top) and the weights.
struct Bilinear<const N: usize> {
    level: I<N>,
    index: [I<N>; 4],
    a: F<N>,
    b: F<N>,
}

/// Wrapped indices i and i + 1 along one axis for each lane (`wrap_pair`):
/// clamp and power-of-two repeat as vector operations, the rest per lane.
#[inline(always)]
pub(super) fn wrap_pairs<const N: usize>(i: F<N>, size: I<N>, pow2: bool, wrap: Wrap) -> (I<N>, I<N>) {
    // Far-out coordinates saturate (beyond ±2^30 texels, single precision has no fraction left).
    let i = i.clamp(-1_073_741_824.0, 1_073_741_824.0).to_i32();
    let last = size - I::splat(1);
    match wrap {
        Wrap::Clamp => (i.max(I::splat(0)).min(last), (i + I::splat(1)).max(I::splat(0)).min(last)),
        Wrap::Repeat if pow2 => {
            let a = i.and(last);
            (a, (a + I::splat(1)).and(last))
        }
        _ => {
            let (mut a, mut b) = ([0i32; N], [0i32; N]);
            for k in 0..N {
                let (x, y) = wrap_pair(i.0[k] as i64, size.0[k] as u32, wrap);
                a[k] = x as i32;
                b[k] = y as i32;
            }
            (I(a), I(b))
        }
    }
}

/// One wrapped index along an axis (`wrap_index`), for nearest filtering.
#[inline(always)]
fn wrap_one<const N: usize>(i: F<N>, size: I<N>, pow2: bool, wrap: Wrap) -> I<N> {
    let i = i.clamp(-1_073_741_824.0, 1_073_741_824.0).to_i32();
    let last = size - I::splat(1);
    match wrap {
        Wrap::Clamp => i.max(I::splat(0)).min(last),
        Wrap::Repeat if pow2 => i.and(last),
        _ => {
            let mut a = [0i32; N];
            for k in 0..N {
                a[k] = wrap_index(i.0[k] as i64, size.0[k] as u32, wrap) as i32;
            }
            I(a)
        }
    }
}

/// The lower level shared by every lane of `mask` (the first lane's when
/// the mask is empty), or `None` when the lanes differ.
#[inline(always)]
fn uniform_level<const N: usize>(di: I<N>, mask: M<N>) -> Option<usize> {
    let mut first = None;
    let mut uniform = true;
    for i in 0..N {
        if mask.lane(i) {
            let l = *first.get_or_insert(di.0[i]);
            uniform &= di.0[i] == l;
        }
    }
    uniform.then_some(first.unwrap_or(0) as usize)
}

/// A mask of N lanes as one of K lanes (N == K, checked by the caller).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) fn cast_mask<const N: usize, const K: usize>(m: M<N>) -> M<K> {
    let mut r = [0u32; K];
    r.copy_from_slice(&m.0);
    M(r)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn sample_avx2(t: &Texture, s: &Sampler, uv: &UvPacket<8>, mask: M<8>) -> Rgba<8> {
    t.sample_body::<8, true>(s, uv, mask)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn sample_avx512(t: &Texture, s: &Sampler, uv: &UvPacket<16>, mask: M<16>) -> Rgba<16> {
    t.sample_body::<16, true>(s, uv, mask)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn sample_pair_avx2(t: &Texture, o: &Texture, s: &Sampler, uv: &UvPacket<8>, mask: M<8>) -> [Rgba<8>; 2] {
    t.sample_pair_body::<8, true>(o, s, uv, mask)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn sample_pair_avx512(t: &Texture, o: &Texture, s: &Sampler, uv: &UvPacket<16>, mask: M<16>) -> [Rgba<16>; 2] {
    t.sample_pair_body::<16, true>(o, s, uv, mask)
}

/// `base[offset[i]]` for every lane: one vector gather on AVX2 (N = 8) and
/// AVX-512 (N = 16) when `GATHER`, else lane by lane; the same values either way.
///
/// # Safety
/// Every `base + offset[i]` must be a readable f32; `GATHER` only where the
/// CPU has AVX2 (N = 8) or AVX-512 F (N = 16).
#[inline(always)]
pub(super) unsafe fn gather<const N: usize, const GATHER: bool>(base: *const f32, offset: I<N>) -> F<N> {
    #[cfg(target_arch = "x86_64")]
    if GATHER {
        use std::arch::x86_64::*;
        if N == 8 {
            // SAFETY: the caller's contract; I<8> / F<8> are [i32; 8] / [f32; 8].
            return unsafe {
                let v = gather8(base, std::mem::transmute_copy::<I<N>, __m256i>(&offset));
                std::mem::transmute_copy::<__m256, F<N>>(&v)
            };
        }
        if N == 16 {
            // SAFETY: as above, 16 lanes.
            return unsafe {
                let v = gather16(base, std::mem::transmute_copy::<I<N>, __m512i>(&offset));
                std::mem::transmute_copy::<__m512, F<N>>(&v)
            };
        }
    }
    let mut out = [0f32; N];
    for i in 0..N {
        // SAFETY: the caller's contract.
        out[i] = unsafe { *base.add(offset.0[i] as usize) };
    }
    F(out)
}

/// The unorm16 texels `base[index[i]]` of every lane, decoded to linear RGBA
/// channels (`mip::decode16`'s multiply, so the same bits as the scalar
/// sampler). With `GATHER` and N = 8 each texel is one 64-bit gather element
/// (two `vpgatherdq`), split into channels by shuffles; else lane by lane.
///
/// # Safety
/// Every `index[i]` must be inside the buffer at `base`; `GATHER` only where
/// the CPU has AVX2.
#[inline(always)]
unsafe fn gather_unorm16<const N: usize, const GATHER: bool>(base: *const [u16; 4], index: I<N>) -> [F<N>; 4] {
    #[cfg(target_arch = "x86_64")]
    if GATHER && N == 8 {
        // SAFETY: the caller's contract; I<8> / F<8> are [i32; 8] / [f32; 8].
        return unsafe {
            let c = unorm16_gather8(base.cast::<i64>(), std::mem::transmute_copy(&index));
            std::mem::transmute_copy::<[[f32; 8]; 4], [F<N>; 4]>(&c)
        };
    }
    let mut out = [[0f32; N]; 4];
    for i in 0..N {
        // SAFETY: the caller's contract.
        let t = unsafe { *base.add(index.0[i] as usize) };
        for c in 0..4 {
            out[c][i] = t[c] as f32 * UNORM16_SCALE;
        }
    }
    [F(out[0]), F(out[1]), F(out[2]), F(out[3])]
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn unorm16_gather8(base: *const i64, index: [i32; 8]) -> [[f32; 8]; 4] {
    use std::arch::x86_64::*;
    // SAFETY: the caller's contract (see `gather_unorm16`).
    unsafe {
        // Each texel is r | g << 16 (even word) and b | a << 16 (odd word).
        let (rg, ba) = word_pairs8::<8>(base, std::mem::transmute::<[i32; 8], __m256i>(index));
        let low16 = _mm256_set1_epi32(0xffff);
        let scale = _mm256_set1_ps(UNORM16_SCALE);
        let channel = |v: __m256i| std::mem::transmute::<__m256, [f32; 8]>(_mm256_mul_ps(_mm256_cvtepi32_ps(v), scale));
        [
            channel(_mm256_and_si256(rg, low16)),
            channel(_mm256_srli_epi32::<16>(rg)),
            channel(_mm256_and_si256(ba, low16)),
            channel(_mm256_srli_epi32::<16>(ba)),
        ]
    }
}

/// The 8 bytes at `base + SCALE · index[i]` bytes for 8 lanes as two
/// vectors, their low 32-bit words and their high ones, in lane order: two
/// `vpgatherdq` (four lanes each) and three shuffles.
///
/// # Safety
/// Every `base + SCALE · index[i]` must be a readable 8 bytes; the CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn word_pairs8<const SCALE: i32>(
    base: *const i64,
    index: std::arch::x86_64::__m256i,
) -> (std::arch::x86_64::__m256i, std::arch::x86_64::__m256i) {
    use std::arch::x86_64::*;
    // SAFETY: the caller's contract.
    unsafe {
        let lo = _mm256_i32gather_epi64::<SCALE>(base, _mm256_castsi256_si128(index));
        let hi = _mm256_i32gather_epi64::<SCALE>(base, _mm256_extracti128_si256::<1>(index));
        // Low words to the low 128 bits, high words to the high 128 bits.
        let split = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
        let (lo, hi) = (_mm256_permutevar8x32_epi32(lo, split), _mm256_permutevar8x32_epi32(hi, split));
        (_mm256_permute2x128_si256::<0x20>(lo, hi), _mm256_permute2x128_si256::<0x31>(lo, hi))
    }
}

/// `(values[index[i]], values[index[i] + 1])` for every lane, bounds-checked
/// once for the packet (panics unless every index + 1 is inside `values`):
/// each pair is one 64-bit gather element where the CPU has AVX2 and N = 8
/// (half the elements of two 32-bit gathers), else lane by lane; the same
/// values either way.
#[inline(always)]
pub fn gather_pairs_checked<const N: usize>(values: &[f32], index: I<N>) -> (F<N>, F<N>) {
    assert_in_range(&[index], values.len().saturating_sub(1));
    #[cfg(target_arch = "x86_64")]
    if N == 8 && crate::simd::Isa::Avx2.supported() {
        // SAFETY: index and index + 1 are inside `values` (asserted); AVX2 is present;
        // I<8> / F<8> are [i32; 8] / [f32; 8].
        return unsafe {
            use std::arch::x86_64::*;
            let (a, b) =
                word_pairs8::<4>(values.as_ptr().cast::<i64>(), std::mem::transmute_copy::<I<N>, __m256i>(&index));
            (std::mem::transmute_copy::<__m256i, F<N>>(&a), std::mem::transmute_copy::<__m256i, F<N>>(&b))
        };
    }
    let (mut a, mut b) = ([0f32; N], [0f32; N]);
    for i in 0..N {
        let k = index.0[i] as usize;
        (a[i], b[i]) = (values[k], values[k + 1]);
    }
    (F(a), F(b))
}

/// Panics unless every lane of every index vector is in 0..len: one check per
/// packet in place of one per load.
#[inline(always)]
pub(super) fn assert_in_range<const N: usize>(indices: &[I<N>], len: usize) {
    // Vector compares (the scalar min/max reduction cost 7% of a shadowed frame).
    let last = I::splat(len.min(i32::MAX as usize) as i32 - 1);
    let mut bad = M::NONE;
    for &index in indices {
        bad = bad | index.lt(I::splat(0)) | index.gt(last);
    }
    assert!(len > 0 && !bad.any(), "texel index outside its image");
}

/// `values[index[i]]` for every lane, bounds-checked once for the packet
/// (panics on an index outside `values`), with the vector gather where the
/// running CPU has it for this width (checked at run time: a cached flag).
#[inline(always)]
pub fn gather_checked<const N: usize>(values: &[f32], index: I<N>) -> F<N> {
    assert_in_range(&[index], values.len());
    #[cfg(target_arch = "x86_64")]
    {
        use crate::simd::Isa;
        if (N == 8 && Isa::Avx2.supported()) || (N == 16 && Isa::Avx512.supported()) {
            // SAFETY: every index is inside `values` (asserted); the width's ISA is present.
            return unsafe { gather::<N, true>(values.as_ptr(), index) };
        }
    }
    // SAFETY: as above.
    unsafe { gather::<N, false>(values.as_ptr(), index) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn gather8(base: *const f32, offset: std::arch::x86_64::__m256i) -> std::arch::x86_64::__m256 {
    // SAFETY: the caller's contract (see `gather`).
    unsafe { std::arch::x86_64::_mm256_i32gather_ps::<4>(base, offset) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn gather16(base: *const f32, offset: std::arch::x86_64::__m512i) -> std::arch::x86_64::__m512 {
    // SAFETY: the caller's contract (see `gather`).
    unsafe { std::arch::x86_64::_mm512_i32gather_ps::<4>(offset, base) }
}

/// AoS lanes back to structure of arrays.
#[inline(always)]
fn to_soa<const N: usize>(t: &[Vec4; N]) -> Rgba<N> {
    let mut out = [[0f32; N]; 4];
    for (i, v) in t.iter().enumerate() {
        for c in 0..4 {
            out[c][i] = v[c];
        }
    }
    [F(out[0]), F(out[1]), F(out[2]), F(out[3])]
}

impl Texture {
    /// [`Texture::sample`] for the lanes of `mask`; lanes outside it read 0.
    ///
    /// Out of line (inlined into every map slot of every kernel it
    /// multiplied compile time), so the 8- and 16-lane forms are compiled for
    /// AVX2 / AVX-512 here and chosen by width, each only where the CPU has it.
    #[inline]
    pub fn sample_packet<const N: usize>(&self, sampler: &Sampler, uv: &UvPacket<N>, mask: M<N>) -> Rgba<N> {
        #[cfg(target_arch = "x86_64")]
        {
            use crate::simd::Isa;
            if N == 8 && Isa::Avx2.supported() {
                // SAFETY: N == 8, so the types have the same layout; AVX2 is present.
                let r =
                    unsafe { sample_avx2(self, sampler, &*(uv as *const _ as *const UvPacket<8>), cast_mask(mask)) };
                return unsafe { std::mem::transmute_copy(&r) };
            }
            if N == 16 && Isa::Avx512.supported() {
                // SAFETY: N == 16, as above; AVX-512 is present.
                let r =
                    unsafe { sample_avx512(self, sampler, &*(uv as *const _ as *const UvPacket<16>), cast_mask(mask)) };
                return unsafe { std::mem::transmute_copy(&r) };
            }
        }
        self.sample_lanes(sampler, uv, mask)
    }

    #[inline(never)]
    fn sample_lanes<const N: usize>(&self, sampler: &Sampler, uv: &UvPacket<N>, mask: M<N>) -> Rgba<N> {
        self.sample_body::<N, false>(sampler, uv, mask)
    }

    /// Whether `other`'s mip chain has the same level sizes as this one's:
    /// every level's size follows from level 0's (GL's halving), so the same
    /// level 0 and the same number of levels.
    #[inline]
    pub fn same_levels(&self, other: &Texture) -> bool {
        self.levels.len() == other.levels.len()
            && self.levels[0].width == other.levels[0].width
            && self.levels[0].height == other.levels[0].height
    }

    /// `(self.sample_packet(uv), other.sample_packet(uv))` for a texture with
    /// the same level sizes ([`Texture::same_levels`], checked), one sampler
    /// and one uv: the trilinear footprint is computed once for both.
    #[inline]
    pub fn sample_pair_packet<const N: usize>(
        &self,
        other: &Texture,
        sampler: &Sampler,
        uv: &UvPacket<N>,
        mask: M<N>,
    ) -> (Rgba<N>, Rgba<N>) {
        assert!(self.same_levels(other), "paired textures need the same level sizes");
        #[cfg(target_arch = "x86_64")]
        {
            use crate::simd::Isa;
            if N == 8 && Isa::Avx2.supported() {
                // SAFETY: N == 8, so the types have the same layout; AVX2 is present.
                let [a, b] = unsafe {
                    sample_pair_avx2(self, other, sampler, &*(uv as *const _ as *const UvPacket<8>), cast_mask(mask))
                };
                return unsafe { (std::mem::transmute_copy(&a), std::mem::transmute_copy(&b)) };
            }
            if N == 16 && Isa::Avx512.supported() {
                // SAFETY: N == 16, as above; AVX-512 is present.
                let [a, b] = unsafe {
                    sample_pair_avx512(self, other, sampler, &*(uv as *const _ as *const UvPacket<16>), cast_mask(mask))
                };
                return unsafe { (std::mem::transmute_copy(&a), std::mem::transmute_copy(&b)) };
            }
        }
        let [a, b] = self.sample_pair_lanes(other, sampler, uv, mask);
        (a, b)
    }

    #[inline(never)]
    fn sample_pair_lanes<const N: usize>(
        &self,
        other: &Texture,
        sampler: &Sampler,
        uv: &UvPacket<N>,
        mask: M<N>,
    ) -> [Rgba<N>; 2] {
        self.sample_pair_body::<N, false>(other, sampler, uv, mask)
    }

    /// The pair's body: trilinear packets whose lanes share their lower
    /// level take one footprint for both textures; anything else samples
    /// each texture on its own.
    #[inline(always)]
    fn sample_pair_body<const N: usize, const GATHER: bool>(
        &self,
        other: &Texture,
        sampler: &Sampler,
        uv: &UvPacket<N>,
        mask: M<N>,
    ) -> [Rgba<N>; 2] {
        if Self::is_trilinear(sampler) {
            let (u, v, lambda) = self.trilinear_lod(uv);
            let (di, f) = self.level_pair(lambda);
            if let Some(level) = uniform_level(di, mask) {
                let taps = self.bilinear_taps(I::splat(level as i32), sampler, u, v);
                let mut a = self.blend_level::<N, GATHER>(level, &taps);
                let mut b = other.blend_level::<N, GATHER>(level, &taps);
                let blend = f.gt(F::ZERO) & mask;
                if blend.any() {
                    let taps = self.bilinear_taps(I::splat(level as i32 + 1), sampler, u, v);
                    let upper_a = self.blend_level::<N, GATHER>(level + 1, &taps);
                    let upper_b = other.blend_level::<N, GATHER>(level + 1, &taps);
                    let g = F::ONE - f;
                    for c in 0..4 {
                        a[c] = blend.select(a[c] * g + upper_a[c] * f, a[c]);
                        b[c] = blend.select(b[c] * g + upper_b[c] * f, b[c]);
                    }
                }
                for c in 0..4 {
                    a[c] = mask.select(a[c], F::ZERO);
                    b[c] = mask.select(b[c], F::ZERO);
                }
                return [a, b];
            }
        }
        [self.sample_body::<N, GATHER>(sampler, uv, mask), other.sample_body::<N, GATHER>(sampler, uv, mask)]
    }

    /// Trilinear with linear magnification and no anisotropy: the path of
    /// [`Texture::trilinear`].
    #[inline(always)]
    fn is_trilinear(sampler: &Sampler) -> bool {
        sampler.min_filter == MinFilter::LinearMipmapLinear
            && sampler.mag_filter == MagFilter::Linear
            && sampler.max_anisotropy() == 1
    }

    /// The sanitised uv and the trilinear path's λ (0 where magnified: λ = 0
    /// is exactly bilinear level 0), as `sample_body` computes them.
    #[inline(always)]
    fn trilinear_lod<const N: usize>(&self, uv: &UvPacket<N>) -> (F<N>, F<N>, F<N>) {
        let (u, v) = (sanitize(uv.u), sanitize(uv.v));
        let (_, _, lambda) = self.footprint(uv);
        let magnify = lambda.is_nan() | lambda.le(F::ZERO);
        (u, v, magnify.select(F::ZERO, lambda))
    }

    /// The footprint's side lengths in texels along x and y (px, py) and λ = log2(max).
    #[inline(always)]
    fn footprint<const N: usize>(&self, uv: &UvPacket<N>) -> (F<N>, F<N>, F<N>) {
        let (w, h) = (self.size.x, self.size.y);
        let (ax, ay) = (uv.dudx * w, uv.dvdx * h);
        let (bx, by) = (uv.dudy * w, uv.dvdy * h);
        let px = (ax * ax + ay * ay).sqrt();
        let py = (bx * bx + by * by).sqrt();
        (px, py, log2(px.max(py)))
    }

    #[inline(always)]
    /// `GATHER`: the caller runs with AVX2 (N = 8) or AVX-512 (N = 16), so
    /// texel loads may use the vector gathers.
    fn sample_body<const N: usize, const GATHER: bool>(
        &self,
        sampler: &Sampler,
        uv: &UvPacket<N>,
        mask: M<N>,
    ) -> Rgba<N> {
        let (u, v) = (sanitize(uv.u), sanitize(uv.v));
        let (px, py, lambda) = self.footprint(uv);
        // λ ≤ 0 or NaN magnifies (GL 4.6 core §8.15).
        let magnify = lambda.is_nan() | lambda.le(F::ZERO);
        let linear = sampler.min_filter.is_linear_within_level();
        if Self::is_trilinear(sampler) {
            // Trilinear with linear magnification: λ = 0 is exactly bilinear level 0.
            return self.trilinear::<N, GATHER>(magnify.select(F::ZERO, lambda), sampler, u, v, mask);
        }
        let mut out = [Vec4::ZERO; N];
        let mag = magnify & mask;
        if mag.any() {
            let linear = sampler.mag_filter == MagFilter::Linear;
            out = self.packet_filter_level(I::splat(0), linear, sampler, u, v, mag);
        }
        let minify = !magnify & mask;
        if minify.any() {
            let min = match sampler.min_filter {
                MinFilter::Nearest | MinFilter::Linear => {
                    self.packet_filter_level(I::splat(0), linear, sampler, u, v, minify)
                }
                MinFilter::NearestMipmapNearest | MinFilter::LinearMipmapNearest => {
                    let last = (self.levels.len() - 1) as f32;
                    let d = ((lambda + F::splat(0.5)).ceil() - F::ONE).min(F::splat(last));
                    let d = lambda.le(F::splat(0.5)).select(F::ZERO, d).to_i32();
                    self.packet_filter_level(d, linear, sampler, u, v, minify)
                }
                MinFilter::NearestMipmapLinear => self.packet_between_levels(lambda, false, sampler, u, v, minify),
                MinFilter::LinearMipmapLinear => {
                    if sampler.max_anisotropy() > 1 {
                        self.packet_anisotropic::<N, GATHER>(sampler, u, v, uv, px, py, minify)
                    } else {
                        self.packet_between_levels(lambda, true, sampler, u, v, minify)
                    }
                }
            };
            for i in 0..N {
                if minify.lane(i) {
                    out[i] = min[i];
                }
            }
        }
        to_soa(&out)
    }

    /// `LINEAR_MIPMAP_LINEAR` ([`Texture::packet_between_levels`] with
    /// linear filtering) in structure-of-arrays form when the packet's lanes
    /// share their lower level (the common case: λ varies slowly across 8 or
    /// 16 neighbouring pixels): texels loaded per channel and blended 8 or 16
    /// lanes at a time, with `Vec4::lerp`'s arithmetic (a·(1 − s) + b·s), so
    /// the same bits as the lane-by-lane path.
    #[inline(always)]
    fn trilinear<const N: usize, const GATHER: bool>(
        &self,
        lambda: F<N>,
        sampler: &Sampler,
        u: F<N>,
        v: F<N>,
        mask: M<N>,
    ) -> Rgba<N> {
        let (di, f) = self.level_pair(lambda);
        let Some(level) = uniform_level(di, mask) else {
            return to_soa(&self.packet_between_levels(lambda, true, sampler, u, v, mask));
        };
        let lower = self.bilinear_soa::<N, GATHER>(level, sampler, u, v);
        let blend = f.gt(F::ZERO) & mask;
        let mut out = lower;
        if blend.any() {
            // Blending lanes have λ < last, so level + 1 exists.
            let upper = self.bilinear_soa::<N, GATHER>(level + 1, sampler, u, v);
            let g = F::ONE - f;
            for c in 0..4 {
                out[c] = blend.select(lower[c] * g + upper[c] * f, lower[c]);
            }
        }
        for c in &mut out {
            *c = mask.select(*c, F::ZERO);
        }
        out
    }

    /// Bilinear filtering of every lane within one level, as SoA: the
    /// footprint of [`Texture::bilinear_taps`], texels loaded per channel.
    #[inline(always)]
    fn bilinear_soa<const N: usize, const GATHER: bool>(
        &self,
        level: usize,
        sampler: &Sampler,
        u: F<N>,
        v: F<N>,
    ) -> Rgba<N> {
        let taps = self.bilinear_taps(I::splat(level as i32), sampler, u, v);
        self.blend_level::<N, GATHER>(level, &taps)
    }

    /// The bilinear blend of footprint `taps` within level `level` (its
    /// texels loaded per channel).
    #[inline(always)]
    fn blend_level<const N: usize, const GATHER: bool>(&self, level: usize, taps: &Bilinear<N>) -> Rgba<N> {
        // Channel c of tap k for every lane (no closures or array maps here:
        // those are compiled out of line, without the caller's target features).
        let mut t = [[F::<N>::ZERO; 4]; 4];
        match self.levels[level].storage() {
            Texels::F32(texels) => {
                // Every index is wrapped into the level, so in range; checked
                // once here instead of per load.
                assert_in_range(&taps.index, texels.len());
                let base = texels.as_ptr().cast::<f32>();
                for k in 0..4 {
                    // Float offsets of each lane's texel (< 4 · 16384² · 4/3 < 2^31).
                    let offset = taps.index[k].shift_left(2);
                    for c in 0..4 {
                        // SAFETY: every offset is a texel inside the level (asserted
                        // above) and c < 4; GATHER only from AVX2 / AVX-512 callers.
                        t[k][c] = unsafe { gather::<N, GATHER>(base.add(c), offset) };
                    }
                }
            }
            Texels::Unorm16(texels) => {
                assert_in_range(&taps.index, texels.len());
                for k in 0..4 {
                    // SAFETY: every index is a texel inside the level (asserted above).
                    t[k] = unsafe { gather_unorm16::<N, GATHER>(texels.as_ptr(), taps.index[k]) };
                }
            }
        }
        let (a, b) = (taps.a, taps.b);
        let (a1, b1) = (F::ONE - a, F::ONE - b);
        let mut out = [F::ZERO; 4];
        for c in 0..4 {
            let lower = t[0][c] * a1 + t[1][c] * a;
            let upper = t[2][c] * a1 + t[3][c] * a;
            out[c] = lower * b1 + upper * b;
        }
        out
    }

    /// `*_MIPMAP_LINEAR` per lane: levels floor(λ) and floor(λ)+1 blended by
    /// fract(λ), the last level alone past it (as the scalar `between_levels`).
    #[inline(always)]
    fn packet_between_levels<const N: usize>(
        &self,
        lambda: F<N>,
        linear: bool,
        sampler: &Sampler,
        u: F<N>,
        v: F<N>,
        mask: M<N>,
    ) -> [Vec4; N] {
        let (di, f) = self.level_pair(lambda);
        let blend = f.gt(F::ZERO) & mask;
        if linear && blend.any() {
            // Both levels' footprints in vector form, then one pass per lane.
            let lo = self.bilinear_taps(di, sampler, u, v);
            let hi = self.bilinear_taps(di + I::splat(1), sampler, u, v);
            let mut out = [Vec4::ZERO; N];
            for i in 0..N {
                if !mask.lane(i) {
                    continue;
                }
                let lower = self.bilinear_lane(&lo, i);
                out[i] = if blend.lane(i) { lower.lerp(self.bilinear_lane(&hi, i), f.0[i]) } else { lower };
            }
            return out;
        }
        let mut lower = self.packet_filter_level(di, linear, sampler, u, v, mask);
        if blend.any() {
            let upper = self.packet_filter_level(di + I::splat(1), linear, sampler, u, v, blend);
            for i in 0..N {
                if blend.lane(i) {
                    lower[i] = lower[i].lerp(upper[i], f.0[i]);
                }
            }
        }
        lower
    }

    /// Anisotropic probes (EXT_texture_filter_anisotropic), as the scalar
    /// `anisotropic`: N = min(ceil(Pmax/Pmin), max) trilinear probes along the
    /// major axis at λ = log2(Pmax/N). Lanes take as many probes as they need.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn packet_anisotropic<const N: usize, const GATHER: bool>(
        &self,
        sampler: &Sampler,
        u: F<N>,
        v: F<N>,
        uv: &UvPacket<N>,
        px: F<N>,
        py: F<N>,
        mask: M<N>,
    ) -> [Vec4; N] {
        let max_aniso = sampler.max_anisotropy() as f32;
        let x_major = px.ge(py);
        let p_max = x_major.select(px, py);
        let p_min = x_major.select(py, px);
        let (mu, mv) = (x_major.select(uv.dudx, uv.dudy), x_major.select(uv.dvdx, uv.dvdy));
        let ratio = (p_max / p_min).ceil();
        let n = ratio.is_nan().select(F::splat(max_aniso), ratio.min(F::splat(max_aniso)));
        let single = n.le(F::ONE);
        let n = single.select(F::ONE, n);
        let lambda = log2(p_max / n);
        let inv_n = F::ONE / n;
        let count = n.0.iter().zip(mask.0).filter(|&(_, m)| m != 0).map(|(&n, _)| n as usize).max().unwrap_or(0);
        // Each probe through the structure-of-arrays trilinear path (the lane
        // path's bits, see `trilinear`), summed per channel.
        let mut sum = [F::<N>::ZERO; 4];
        for i in 0..count {
            let active = F::splat(i as f32).lt(n) & mask;
            let t = (F::splat(i as f32 + 0.5)) * inv_n - F::splat(0.5);
            let pu = single.select(u, sanitize(u + mu * t));
            let pv = single.select(v, sanitize(v + mv * t));
            let s = self.trilinear::<N, GATHER>(lambda, sampler, pu, pv, active);
            for c in 0..4 {
                sum[c] = active.select(sum[c] + s[c], sum[c]);
            }
        }
        let mut out = [Vec4::ZERO; N];
        for k in 0..N {
            out[k] = Vec4::new(sum[0].0[k], sum[1].0[k], sum[2].0[k], sum[3].0[k]) * inv_n.0[k];
        }
        out
    }

    /// The `*_MIPMAP_LINEAR` level split of λ per lane: floor(λ) and the
    /// fraction towards the next level; the last level alone past it.
    #[inline(always)]
    pub(super) fn level_pair<const N: usize>(&self, lambda: F<N>) -> (I<N>, F<N>) {
        let last = (self.levels.len() - 1) as f32;
        let lambda = lambda.max(F::ZERO);
        let beyond = lambda.ge(F::splat(last));
        let d = beyond.select(F::splat(last), lambda.floor());
        (d.to_i32(), beyond.select(F::ZERO, lambda - d))
    }

    /// Whether both sides are powers of two, so every level's are and repeat
    /// wraps by a mask.
    #[inline(always)]
    fn power_of_two(&self) -> bool {
        (self.size.x as u32).is_power_of_two() && (self.size.y as u32).is_power_of_two()
    }

    /// Each lane's level size, clamped to the chain.
    #[inline(always)]
    fn level_sizes<const N: usize>(&self, level: I<N>) -> (I<N>, I<N>, I<N>) {
        let last = self.levels.len() as i32 - 1;
        let level = level.clamp(0, last);
        let (mut w, mut h) = ([0i32; N], [0i32; N]);
        for i in 0..N {
            let l = &self.levels[level.0[i] as usize];
            w[i] = l.width as i32;
            h[i] = l.height as i32;
        }
        (level, I(w), I(h))
    }

    /// The bilinear footprint of each lane at its level (`MipLevel::bilinear`).
    #[inline(always)]
    fn bilinear_taps<const N: usize>(&self, level: I<N>, sampler: &Sampler, u: F<N>, v: F<N>) -> Bilinear<N> {
        let (level, w, h) = self.level_sizes(level);
        let pow2 = self.power_of_two();
        let s = u * w.to_f32() - F::splat(0.5);
        let t = v * h.to_f32() - F::splat(0.5);
        let (s0, t0) = (s.floor(), t.floor());
        let (a, b) = (s - s0, t - t0);
        let (x0, x1) = wrap_pairs(s0, w, pow2, sampler.wrap_s);
        let (y0, y1) = wrap_pairs(t0, h, pow2, sampler.wrap_t);
        // Rows counted from the top: t' = H − 1 − t.
        let last_row = h - I::splat(1);
        let (r0, r1) = ((last_row - y0) * w, (last_row - y1) * w);
        Bilinear { level, index: [r0 + x0, r0 + x1, r1 + x0, r1 + x1], a, b }
    }

    /// Nearest or bilinear filtering within level `level` of each lane.
    #[inline(always)]
    fn packet_filter_level<const N: usize>(
        &self,
        level: I<N>,
        linear: bool,
        sampler: &Sampler,
        u: F<N>,
        v: F<N>,
        mask: M<N>,
    ) -> [Vec4; N] {
        let mut out = [Vec4::ZERO; N];
        if !linear {
            let (level, w, h) = self.level_sizes(level);
            let pow2 = self.power_of_two();
            let x = wrap_one((u * w.to_f32()).floor(), w, pow2, sampler.wrap_s);
            let y = wrap_one((v * h.to_f32()).floor(), h, pow2, sampler.wrap_t);
            let index = (h - I::splat(1) - y) * w + x;
            for i in 0..N {
                if mask.lane(i) {
                    out[i] = self.levels[level.0[i] as usize].at_index(index.0[i] as usize);
                }
            }
            return out;
        }
        let taps = self.bilinear_taps(level, sampler, u, v);
        for i in 0..N {
            if mask.lane(i) {
                out[i] = self.bilinear_lane(&taps, i);
            }
        }
        out
    }

    /// Lane `i` of a bilinear footprint: its four texels blended
    /// (`MipLevel::bilinear`'s arithmetic).
    #[inline(always)]
    fn bilinear_lane<const N: usize>(&self, taps: &Bilinear<N>, i: usize) -> Vec4 {
        let level = &self.levels[taps.level.0[i] as usize];
        // No array `map` here: its closure is compiled out of line, without the kernel's target features.
        let at = |k: usize| level.at_index(taps.index[k].0[i] as usize);
        let (i00, i10, i01, i11) = (at(0), at(1), at(2), at(3));
        let (a, b) = (taps.a.0[i], taps.b.0[i]);
        let lower = i00.lerp(i10, a);
        let upper = i01.lerp(i11, a);
        lower.lerp(upper, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::{ColorSpace, UvTransform};
    use glam::Vec2;

    struct Rng(u64);
    impl Rng {
        fn unit(&mut self) -> f32 {
            crate::test_rng::unit(&mut self.0)
        }
    }

    fn texture(w: u32, h: u32, space: ColorSpace, rng: &mut Rng) -> Texture {
        let rgba: Vec<u8> = (0..w * h * 4).map(|_| (rng.unit() * 255.0) as u8).collect();
        Texture::from_rgba8(w, h, &rgba, space).unwrap()
    }

    /// Every filter pair, wrap, colour space and anisotropy against the scalar
    /// `Texture::sample`, lane by lane, with partial masks, on random uvs and
    /// footprints from magnification to heavy minification and anisotropy.
    #[test]
    fn packets_match_the_scalar_sampler() {
        let mut rng = Rng(0x1234_5678_9abc_def1);
        let sizes = [(64, 64), (37, 20), (1, 1), (128, 16)];
        let mut checked = 0;
        for (w, h) in sizes {
            for space in [ColorSpace::Srgb, ColorSpace::Linear] {
                let tex = texture(w, h, space, &mut rng);
                for wrap in [Wrap::Repeat, Wrap::Clamp, Wrap::Mirror] {
                    for mag in [MagFilter::Nearest, MagFilter::Linear] {
                        for min in [
                            MinFilter::Nearest,
                            MinFilter::Linear,
                            MinFilter::NearestMipmapNearest,
                            MinFilter::LinearMipmapNearest,
                            MinFilter::NearestMipmapLinear,
                            MinFilter::LinearMipmapLinear,
                        ] {
                            for anisotropy in [1, 4, 16] {
                                let sampler = Sampler {
                                    wrap_s: wrap,
                                    wrap_t: wrap,
                                    mag_filter: mag,
                                    min_filter: min,
                                    anisotropy,
                                };
                                checked += check(&tex, &sampler, &mut rng);
                            }
                        }
                    }
                }
            }
        }
        assert!(checked > 100_000, "{checked}");
    }

    fn check(tex: &Texture, sampler: &Sampler, rng: &mut Rng) -> usize {
        let mut n = 0;
        for round in 0..24 {
            let mut uv =
                UvPacket { u: F::<8>::ZERO, v: F::ZERO, dudx: F::ZERO, dvdx: F::ZERO, dudy: F::ZERO, dvdy: F::ZERO };
            for i in 0..8 {
                // Footprints from 1/64 texel to 64 texels per pixel, some anisotropic.
                let scale = (2.0f32).powf(rng.unit() * 12.0 - 6.0) / 64.0;
                let stretch = if rng.unit() < 0.5 { 1.0 } else { 1.0 + rng.unit() * 20.0 };
                let angle = rng.unit() * std::f32::consts::TAU;
                uv.u.0[i] = rng.unit() * 6.0 - 3.0;
                uv.v.0[i] = rng.unit() * 6.0 - 3.0;
                uv.dudx.0[i] = scale * stretch * angle.cos();
                uv.dvdx.0[i] = scale * stretch * angle.sin();
                uv.dudy.0[i] = -scale * angle.sin();
                uv.dvdy.0[i] = scale * angle.cos();
            }
            let mask = M::first(if round % 3 == 0 { 5 } else { 8 });
            let got = tex.sample_packet(sampler, &uv, mask);
            for i in 0..8 {
                let want = tex.sample(
                    sampler,
                    Vec2::new(uv.u.0[i], uv.v.0[i]),
                    Vec2::new(uv.dudx.0[i], uv.dvdx.0[i]),
                    Vec2::new(uv.dudy.0[i], uv.dvdy.0[i]),
                );
                for c in 0..4 {
                    let g = got[c].0[i];
                    if !mask.lane(i) {
                        assert_eq!(g, 0.0, "masked lane {i} must read 0");
                        continue;
                    }
                    // The vector log2 moves the level fraction by < 1e-6, and a
                    // level or texel choice at an exact boundary may go the other way.
                    let tol = 2e-4;
                    if (g - want[c]).abs() > tol {
                        let near_boundary = {
                            // Recheck with the footprint nudged: a boundary case flips too.
                            let e = 1.0 + 1e-5;
                            let a = tex.sample(
                                sampler,
                                Vec2::new(uv.u.0[i], uv.v.0[i]),
                                Vec2::new(uv.dudx.0[i] * e, uv.dvdx.0[i] * e),
                                Vec2::new(uv.dudy.0[i] * e, uv.dvdy.0[i] * e),
                            );
                            (a[c] - want[c]).abs() > tol || (a[c] - g).abs() <= tol
                        };
                        assert!(near_boundary, "{sampler:?} lane {i} channel {c}: packet {g} vs scalar {}", want[c]);
                    }
                    n += 1;
                }
            }
        }
        n
    }

    /// Two textures with the same level sizes sampled as a pair give the
    /// bits of two separate samples, for every filter (trilinear shares the
    /// footprint, the others fall back), wrap and storage pairing (unorm16 and
    /// f32 texels), on packets within one level and across several, with
    /// partial masks; and a texture of other sizes is refused.
    #[test]
    fn paired_samples_equal_separate_samples() {
        let mut rng = Rng(0x0dd_ba11_5eed);
        let (w, h) = (64, 32);
        let srgb = texture(w, h, ColorSpace::Srgb, &mut rng);
        let linear = texture(w, h, ColorSpace::Linear, &mut rng);
        let texels = (0..w * h).map(|_| Vec4::new(rng.unit() * 4.0, rng.unit(), rng.unit(), rng.unit())).collect();
        let float = Texture::from_linear_rgba(w, h, texels).unwrap();
        assert!(matches!(float.levels[0].storage(), Texels::F32(_)));
        let mut shared = 0;
        for (a, b) in [(&srgb, &linear), (&linear, &float), (&float, &srgb)] {
            assert!(a.same_levels(b));
            for wrap in [Wrap::Repeat, Wrap::Clamp, Wrap::Mirror] {
                for (min, anisotropy) in
                    [(MinFilter::LinearMipmapLinear, 1), (MinFilter::LinearMipmapLinear, 4), (MinFilter::Linear, 1)]
                {
                    let sampler = Sampler { min_filter: min, anisotropy, ..Sampler::default().with_wrap(wrap) };
                    for round in 0..100 {
                        let mut uv = UvPacket {
                            u: F::<8>::ZERO,
                            v: F::ZERO,
                            dudx: F::ZERO,
                            dvdx: F::ZERO,
                            dudy: F::ZERO,
                            dvdy: F::ZERO,
                        };
                        let base = rng.unit() * 8.0 - 4.0;
                        for i in 0..8 {
                            // Odd rounds spread the lanes' levels; even ones keep them close.
                            let lod = if round % 2 == 0 { base + rng.unit() * 0.2 } else { rng.unit() * 9.0 - 3.0 };
                            let scale = 2f32.powf(lod) / w as f32;
                            uv.u.0[i] = rng.unit() * 4.0 - 2.0;
                            uv.v.0[i] = rng.unit() * 4.0 - 2.0;
                            uv.dudx.0[i] = scale;
                            uv.dvdy.0[i] = scale * (0.5 + rng.unit());
                        }
                        let mask = M::first(if round % 3 == 0 { 5 } else { 8 });
                        let (pa, pb) = a.sample_pair_packet(b, &sampler, &uv, mask);
                        let (sa, sb) = (a.sample_packet(&sampler, &uv, mask), b.sample_packet(&sampler, &uv, mask));
                        for c in 0..4 {
                            assert_eq!(pa[c].0.map(f32::to_bits), sa[c].0.map(f32::to_bits), "{sampler:?} channel {c}");
                            assert_eq!(pb[c].0.map(f32::to_bits), sb[c].0.map(f32::to_bits), "{sampler:?} channel {c}");
                        }
                        let (di, _) = a.level_pair(a.trilinear_lod(&uv).2);
                        shared += usize::from(Texture::is_trilinear(&sampler) && uniform_level(di, mask).is_some());
                    }
                }
            }
        }
        // The shared-footprint path itself ran, not only the fallback.
        assert!(shared > 300, "{shared}");
        let other = texture(32, 32, ColorSpace::Srgb, &mut rng);
        assert!(!srgb.same_levels(&other));
        let refused = std::panic::catch_unwind(|| {
            let uv =
                UvPacket { u: F::<8>::ZERO, v: F::ZERO, dudx: F::ZERO, dvdx: F::ZERO, dudy: F::ZERO, dvdy: F::ZERO };
            srgb.sample_pair_packet(&other, &Sampler::default(), &uv, M::ALL)
        });
        assert!(refused.is_err());
    }

    /// The structure-of-arrays trilinear path (with and without the vector
    /// gathers) gives the lane-by-lane path's bits, for every wrap, on
    /// packets whose lanes share a level and packets that do not, for both
    /// storages (unorm16 from 8-bit images, f32 from linear texels).
    #[test]
    fn soa_trilinear_is_bit_identical_to_the_lane_path() {
        let mut rng = Rng(0x5eed_1234);
        for (w, h, f32_texels) in [(64, 64, false), (37, 20, false), (128, 16, false), (64, 32, true), (21, 40, true)] {
            let tex = if f32_texels {
                let texels =
                    (0..w * h).map(|_| Vec4::new(rng.unit() * 4.0, rng.unit(), rng.unit(), rng.unit())).collect();
                Texture::from_linear_rgba(w, h, texels).unwrap()
            } else {
                texture(w, h, ColorSpace::Srgb, &mut rng)
            };
            assert_eq!(matches!(tex.levels[0].storage(), Texels::F32(_)), f32_texels);
            for wrap in [Wrap::Repeat, Wrap::Clamp, Wrap::Mirror] {
                let sampler = Sampler::default().with_wrap(wrap);
                for round in 0..200 {
                    let base = rng.unit() * 5.0;
                    let mut lambda = F::<8>::ZERO;
                    let (mut u, mut v) = (F::<8>::ZERO, F::<8>::ZERO);
                    for i in 0..8 {
                        // Every other round spreads the lanes over several levels.
                        lambda.0[i] = if round % 2 == 0 { base.floor() + rng.unit() } else { rng.unit() * 7.0 };
                        u.0[i] = rng.unit() * 4.0 - 2.0;
                        v.0[i] = rng.unit() * 4.0 - 2.0;
                    }
                    let mask = M::first(if round % 3 == 0 { 5 } else { 8 });
                    let lanes = to_soa(&tex.packet_between_levels(lambda.max(F::ZERO), true, &sampler, u, v, mask));
                    let plain = tex.trilinear::<8, false>(lambda, &sampler, u, v, mask);
                    for c in 0..4 {
                        assert_eq!(plain[c].0.map(f32::to_bits), lanes[c].0.map(f32::to_bits), "channel {c}");
                    }
                    if crate::simd::Isa::Avx2.supported() {
                        let gathered = tex.trilinear::<8, true>(lambda, &sampler, u, v, mask);
                        for c in 0..4 {
                            assert_eq!(gathered[c].0.map(f32::to_bits), lanes[c].0.map(f32::to_bits), "channel {c}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn uv_transforms_are_applied_once_per_packet() {
        let mut rng = Rng(99);
        let mut map = TextureMap::new(std::sync::Arc::new(texture(32, 32, ColorSpace::Srgb, &mut rng)));
        map.sampler = map.sampler.with_wrap(Wrap::Repeat);
        map.transform = UvTransform {
            offset: Vec2::new(0.3, -0.2),
            repeat: Vec2::new(3.0, 2.0),
            rotation: 0.7,
            ..Default::default()
        };
        let packet = PacketMap::new(&map);
        let uv = UvPacket {
            u: F::<4>([0.1, 0.5, 0.9, 0.33]),
            v: F([0.2, 0.7, 0.4, 0.05]),
            dudx: F::splat(0.01),
            dvdx: F::splat(0.0),
            dudy: F::splat(0.0),
            dvdy: F::splat(0.01),
        };
        let got = packet.sample(&uv, M::ALL);
        for i in 0..4 {
            let want = map.sample(Vec2::new(uv.u.0[i], uv.v.0[i]), Vec2::new(0.01, 0.0), Vec2::new(0.0, 0.01));
            for c in 0..4 {
                assert!((got[c].0[i] - want[c]).abs() < 1e-4, "lane {i}: {} vs {}", got[c].0[i], want[c]);
            }
        }
    }
}
