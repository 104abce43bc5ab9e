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
/// conversion), exactly as [`linear_to_srgb8_reference`] but by a binary search
/// over the 255 linear thresholds where the byte steps up (no `powf` per pixel).
#[inline]
pub fn linear_to_srgb8(c: f32) -> u8 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    let (buckets, thresholds) = srgb8_tables();
    // c * 4096 is exact, so bucket i starts at i/4096 <= c; step up past thresholds.
    let mut b = buckets[((c * 4096.0) as usize).min(4096)] as usize;
    while b < 255 && c >= thresholds[b] {
        b += 1;
    }
    b as u8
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
    &srgb8_tables().1
}

/// The byte at each of 4097 bucket starts i/4096, and the thresholds.
fn srgb8_tables() -> &'static ([u8; 4097], [f32; 255]) {
    static TABLES: std::sync::OnceLock<([u8; 4097], [f32; 255])> = std::sync::OnceLock::new();
    TABLES.get_or_init(|| {
        let thresholds = srgb8_threshold_search();
        let mut buckets = [0u8; 4097];
        for (i, b) in buckets.iter_mut().enumerate() {
            *b = thresholds.partition_point(|&t| t <= i as f32 / 4096.0) as u8;
        }
        (buckets, thresholds)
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
}
