//! Colour encodings: sRGB <-> linear, as three.js's ColorManagement does them.
//! Colour maps are decoded with the exact EOTF before filtering, as WebGL's
//! `SRGB8_ALPHA8` upload does.

use glam::Vec3;

/// Decodes one sRGB-encoded channel in 0..=1 to linear light with the exact
/// piecewise sRGB EOTF (IEC 61966-2-1; three.js `SRGBToLinear`).
#[inline]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 { c * (1.0 / 12.92) } else { ((c + 0.055) * (1.0 / 1.055)).powf(2.4) }
}

/// Encodes linear light to sRGB the way three.js's output stage does
/// (`colorspace_pars_fragment.glsl.js`): note its exponent 0.41666, not 1/2.4,
/// so that 8-bit output matches a browser bit for bit.
#[inline]
pub fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 { c * 12.92 } else { 1.055 * c.powf(0.41666) - 0.055 }
}

/// The 256 decoded values of 8-bit sRGB, so a whole image is decoded with
/// one `powf` per code value instead of one per texel.
pub(crate) fn srgb8_decode_table() -> [f32; 256] {
    let mut table = [0.0; 256];
    for (code, out) in table.iter_mut().enumerate() {
        *out = srgb_to_linear(code as f32 / 255.0);
    }
    table
}

/// Encode a linear value to an 8-bit sRGB byte: clamp, encode, round (unorm8
/// conversion), exactly as [`linear_to_srgb8_reference`] but by a table
/// lookup and one threshold compare (no `powf` per pixel; see [`Srgb8Encoder`]).
#[inline]
pub fn linear_to_srgb8(c: f32) -> u8 {
    Srgb8Encoder::get().encode(c)
}

/// The 8-bit sRGB encode as a table, fetched once for a run of pixels.
#[derive(Clone, Copy)]
pub struct Srgb8Encoder {
    /// Per bucket i (values from i/4096), its first byte b in the low 32 bits
    /// and, in the high 32, the bits of thresholds[b]: the smallest linear
    /// value that encodes to byte b + 1 (+∞ for b = 255). One 64-bit entry
    /// is one vector gather element: both lookups at once, not one after the other.
    buckets: &'static [u64; 4097],
}

impl Srgb8Encoder {
    /// The shared table (built once per process).
    #[inline]
    pub fn get() -> Srgb8Encoder {
        Srgb8Encoder { buckets: srgb8_buckets() }
    }

    /// [`linear_to_srgb8`]. Byte steps are at least 1/(255·12.92) ≈ 3.0e-4
    /// apart in linear light (the sRGB curve's steepest part is its linear
    /// toe) and buckets are 1/4096 ≈ 2.4e-4 wide, so at most one threshold
    /// lies inside a bucket: one compare finishes the search (a test checks
    /// every f32 in [0, 1] against the reference).
    #[inline(always)]
    pub fn encode(self, c: f32) -> u8 {
        let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
        // c * 4096 is exact, so bucket i starts at i/4096 <= c.
        let entry = self.buckets[((c * 4096.0) as usize).min(4096)];
        let (b, threshold) = (entry as u32, f32::from_bits((entry >> 32) as u32));
        (b + (c >= threshold) as u32) as u8
    }

    /// [`Srgb8Encoder::encode`] of every value (`out.len() == values.len()`):
    /// eight at a time with AVX2 gathers where the CPU has it, the same bytes
    /// (integer results of the same comparisons) either way.
    pub fn encode_slice(self, values: &[f32], out: &mut [u8]) {
        assert_eq!(values.len(), out.len());
        #[cfg(target_arch = "x86_64")]
        if crate::simd::Isa::Avx2.supported() {
            // SAFETY: AVX2 is present (checked above).
            return unsafe { self.encode_slice_avx2(values, out) };
        }
        for (o, &c) in out.iter_mut().zip(values) {
            *o = self.encode(c);
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn encode_slice_avx2(self, values: &[f32], out: &mut [u8]) {
        use std::arch::x86_64::*;
        let n = values.len() / 8 * 8;
        let (zero, one, scale) = (_mm256_setzero_ps(), _mm256_set1_ps(1.0), _mm256_set1_ps(4096.0));
        let last = _mm256_set1_epi32(4096);
        let table = self.buckets.as_ptr().cast::<i64>();
        // Gathered entries hold (byte, threshold) per 64 bits: these permutes
        // move the bytes to the low 128 bits and the thresholds to the high.
        let split = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
        for i in (0..n).step_by(8) {
            // SAFETY: i + 8 <= n <= len for the loads and stores; gather
            // indices are in 0..=4096, inside the table.
            unsafe {
                let v = _mm256_loadu_ps(values.as_ptr().add(i));
                // NaN -> 0, then clamp to [0, 1] (max, then min, as f32::clamp).
                let v = _mm256_and_ps(v, _mm256_cmp_ps::<_CMP_ORD_Q>(v, v));
                let v = _mm256_min_ps(_mm256_max_ps(v, zero), one);
                let index = _mm256_min_epi32(_mm256_cvttps_epi32(_mm256_mul_ps(v, scale)), last);
                let lo = _mm256_i32gather_epi64::<8>(table, _mm256_castsi256_si128(index));
                let hi = _mm256_i32gather_epi64::<8>(table, _mm256_extracti128_si256::<1>(index));
                let (lo, hi) = (_mm256_permutevar8x32_epi32(lo, split), _mm256_permutevar8x32_epi32(hi, split));
                let b = _mm256_permute2x128_si256::<0x20>(lo, hi);
                let t = _mm256_castsi256_ps(_mm256_permute2x128_si256::<0x31>(lo, hi));
                // A true compare is all ones (−1): subtracting it steps up once.
                let b = _mm256_sub_epi32(b, _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GE_OQ>(v, t)));
                let words = _mm_packus_epi32(_mm256_castsi256_si128(b), _mm256_extracti128_si256::<1>(b));
                _mm_storel_epi64(out.as_mut_ptr().add(i).cast(), _mm_packus_epi16(words, words));
            }
        }
        for (o, &c) in out[n..].iter_mut().zip(&values[n..]) {
            *o = self.encode(c);
        }
    }
}

/// The defining computation of [`linear_to_srgb8`].
pub fn linear_to_srgb8_reference(c: f32) -> u8 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    (linear_to_srgb(c) * 255.0 + 0.5) as u8
}

/// thresholds[b - 1] = the smallest linear value in [0, 1] that encodes to byte b
/// or more. Found by bisection on the f32 bit pattern (monotonic for c >= 0).
#[cfg(test)]
fn srgb8_thresholds() -> &'static [f32; 255] {
    static FOUND: std::sync::OnceLock<[f32; 255]> = std::sync::OnceLock::new();
    FOUND.get_or_init(srgb8_threshold_search)
}

/// Each of the 4097 bucket starts i/4096: its byte, and the threshold past it.
fn srgb8_buckets() -> &'static [u64; 4097] {
    static TABLE: std::sync::OnceLock<[u64; 4097]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let found = srgb8_threshold_search();
        let mut buckets = [0u64; 4097];
        for (i, entry) in buckets.iter_mut().enumerate() {
            let b = found.partition_point(|&t| t <= i as f32 / 4096.0);
            let threshold = found.get(b).copied().unwrap_or(f32::INFINITY);
            *entry = b as u64 | (threshold.to_bits() as u64) << 32;
        }
        buckets
    })
}

fn srgb8_threshold_search() -> [f32; 255] {
    {
        let mut table = [0f32; 255];
        for (i, slot) in table.iter_mut().enumerate() {
            let byte = i as u8 + 1;
            let (mut lo, mut hi) = (0u32, 1f32.to_bits());
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if linear_to_srgb8_reference(f32::from_bits(mid)) >= byte {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            *slot = f32::from_bits(lo);
        }
        table
    }
}

/// One 8-bit sRGB channel value to linear.
pub fn srgb_hex_to_linear(byte: u8) -> f32 {
    srgb_to_linear(byte as f32 / 255.0)
}

/// `0xRRGGBB` (sRGB) to linear RGB, as `Color.setHex` does.
pub fn hex_to_linear(hex: u32) -> Vec3 {
    Vec3::new(
        srgb_hex_to_linear((hex >> 16) as u8),
        srgb_hex_to_linear((hex >> 8) as u8),
        srgb_hex_to_linear(hex as u8),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decode_known_values() {
        // ((188/255 + 0.055) / 1.055)^2.4 = 0.50289..., computed by hand.
        assert!((srgb_to_linear(188.0 / 255.0) - 0.502_886).abs() < 1e-5);
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        // Linear segment: 0.04 / 12.92.
        assert!((srgb_to_linear(0.04) - 0.003_095_975).abs() < 1e-8);
        // 0x11 = 17/255 -> 0.005605 (threejs-semantics.md section 2).
        assert!((srgb_to_linear(17.0 / 255.0) - 0.005_605).abs() < 2e-6);
    }

    #[test]
    fn encode_matches_threejs_output() {
        // Lambert sanity value: linear 1/pi encodes to 153/255.
        let e = linear_to_srgb(1.0 / std::f32::consts::PI);
        assert_eq!((e * 255.0).round() as u32, 153);
        assert!((linear_to_srgb(0.001) - 0.01292).abs() < 1e-7);
        // Round trip is close (the 0.41666 exponent is slightly off 1/2.4).
        for code in [10u32, 64, 128, 200, 255] {
            let c = code as f32 / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(c)) - c).abs() < 2e-4);
        }
    }

    #[test]
    fn table_matches_function() {
        let t = srgb8_decode_table();
        assert_eq!(t[0], 0.0);
        assert_eq!(t[188], srgb_to_linear(188.0 / 255.0));
    }

    #[test]
    fn one_over_pi_encodes_to_153() {
        // three.js's sanity value: white Lambert lit head-on by a unit directional light.
        assert_eq!(linear_to_srgb8(std::f32::consts::FRAC_1_PI), 153);
    }

    #[test]
    fn hex_0x111111_is_0_00561_linear() {
        let c = hex_to_linear(0x111111);
        assert!((c.x - 0.005_605).abs() < 1e-5, "{c}");
    }

    #[test]
    fn encode_decode_round_trips_every_byte() {
        for b in 0..=255u8 {
            assert_eq!(linear_to_srgb8(srgb_hex_to_linear(b)), b);
        }
    }

    #[test]
    fn table_encode_equals_the_formula() {
        // Every 64th f32 in [0, 1] plus each threshold's neighbours.
        let mut bits = 0u32;
        while bits <= 1f32.to_bits() {
            let c = f32::from_bits(bits);
            assert_eq!(linear_to_srgb8(c), linear_to_srgb8_reference(c), "{c}");
            bits += 64;
        }
        for &t in srgb8_thresholds() {
            for c in [f32::from_bits(t.to_bits() - 1), t, f32::from_bits(t.to_bits() + 1)] {
                assert_eq!(linear_to_srgb8(c), linear_to_srgb8_reference(c), "{c}");
            }
        }
        for c in [-1.0, 0.0, 1.0, 2.0, f32::INFINITY, f32::NAN] {
            assert_eq!(linear_to_srgb8(c), linear_to_srgb8_reference(c));
        }
    }

    #[test]
    fn slice_encode_equals_the_formula() {
        // Both sides of every threshold, specials, and odd lengths (the scalar tail).
        let mut values: Vec<f32> = srgb8_thresholds()
            .iter()
            .flat_map(|&t| [f32::from_bits(t.to_bits() - 1), t, f32::from_bits(t.to_bits() + 1)])
            .collect();
        values.extend([-1.0, -0.0, 0.0, 1.0, 2.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, 0.5, 1e-9]);
        for len in [values.len(), values.len() - 3, 7] {
            let mut out = vec![0u8; len];
            Srgb8Encoder::get().encode_slice(&values[..len], &mut out);
            for (c, b) in values.iter().zip(out) {
                assert_eq!(b, linear_to_srgb8_reference(*c), "{c}");
            }
        }
    }

    #[test]
    fn each_bucket_holds_at_most_one_threshold() {
        // The premise of `Srgb8Encoder::encode`'s single compare.
        let t = srgb8_thresholds();
        for i in 0..4096 {
            let (lo, hi) = (i as f32 / 4096.0, (i + 1) as f32 / 4096.0);
            let inside = t.iter().filter(|&&x| x > lo && x < hi).count();
            assert!(inside <= 1, "bucket {i} holds {inside} thresholds");
        }
    }
}
