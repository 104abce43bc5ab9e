//! Tone mapping before the sRGB encode, with three.js's formulas
//! (`tonemapping_pars_fragment.glsl.js`). Exposure multiplies first.

#![allow(clippy::excessive_precision)] // three.js's constants, kept as written there.

use glam::{Mat3, Vec3};

/// The tone-mapping operator (three.js `renderer.toneMapping`, default
/// `NoToneMapping`), applied after exposure and before the sRGB encode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "snake_case"))]
pub enum ToneMapping {
    /// `NoToneMapping`: values are clamped by the encode (exposure still applies).
    #[default]
    None,
    /// `ReinhardToneMapping`: x / (1 + x).
    Reinhard,
    /// `ACESFilmicToneMapping` (Stephen Hill's fit, with three.js's 1/0.6 exposure).
    Aces,
    /// `AgXToneMapping` (three.js's port of Blender / Filament AgX).
    Agx,
    /// `NeutralToneMapping` (Khronos PBR Neutral).
    Neutral,
}

impl ToneMapping {
    /// The operator for a scene-file name: `none`, `reinhard`, `aces`, `agx`
    /// or `neutral` (lowercase); `None` for anything else.
    pub fn parse(name: &str) -> Option<ToneMapping> {
        Some(match name {
            "none" => ToneMapping::None,
            "reinhard" => ToneMapping::Reinhard,
            "aces" => ToneMapping::Aces,
            "agx" => ToneMapping::Agx,
            "neutral" => ToneMapping::Neutral,
            _ => return None,
        })
    }

    /// Maps a linear colour (after exposure is applied here) to display-linear [0, 1].
    pub fn apply(self, color: Vec3, exposure: f32) -> Vec3 {
        let c = color * exposure;
        match self {
            ToneMapping::None => c,
            ToneMapping::Reinhard => (c / (Vec3::ONE + c)).clamp(Vec3::ZERO, Vec3::ONE),
            ToneMapping::Aces => aces(c),
            ToneMapping::Agx => agx(c),
            ToneMapping::Neutral => neutral(c),
        }
    }
}

fn rrt_and_odt_fit(v: Vec3) -> Vec3 {
    let a = v * (v + Vec3::splat(0.0245786)) - Vec3::splat(0.000090537);
    let b = v * (v * 0.983729 + Vec3::splat(0.4329510)) + Vec3::splat(0.238081);
    a / b
}

/// three.js `ACESFilmicToneMapping`.
fn aces(color: Vec3) -> Vec3 {
    // Matrices are column-major as in GLSL.
    let input = Mat3::from_cols(
        Vec3::new(0.59719, 0.07600, 0.02840),
        Vec3::new(0.35458, 0.90834, 0.13383),
        Vec3::new(0.04823, 0.01566, 0.83777),
    );
    let output = Mat3::from_cols(
        Vec3::new(1.60475, -0.10208, -0.00327),
        Vec3::new(-0.53108, 1.10813, -0.07276),
        Vec3::new(-0.07367, -0.00605, 1.07602),
    );
    let c = input * (color / 0.6);
    let c = output * rrt_and_odt_fit(c);
    c.clamp(Vec3::ZERO, Vec3::ONE)
}

fn agx_contrast(x: Vec3) -> Vec3 {
    let x2 = x * x;
    let x4 = x2 * x2;
    x4 * x2 * 15.5 - x4 * x * 40.14 + x4 * 31.96 - x2 * x * 6.868 + x2 * 0.4298 + x * 0.1191 - Vec3::splat(0.00232)
}

/// three.js `AgXToneMapping`.
fn agx(color: Vec3) -> Vec3 {
    let linear_srgb_to_rec2020 = Mat3::from_cols(
        Vec3::new(0.6274, 0.0691, 0.0164),
        Vec3::new(0.3293, 0.9195, 0.0880),
        Vec3::new(0.0433, 0.0113, 0.8956),
    );
    let rec2020_to_linear_srgb = Mat3::from_cols(
        Vec3::new(1.6605, -0.1246, -0.0182),
        Vec3::new(-0.5876, 1.1329, -0.1006),
        Vec3::new(-0.0728, -0.0083, 1.1187),
    );
    let inset = Mat3::from_cols(
        Vec3::new(0.856627153315983, 0.137318972929847, 0.11189821299995),
        Vec3::new(0.0951212405381588, 0.761241990602591, 0.0767994186031903),
        Vec3::new(0.0482516061458583, 0.101439036467562, 0.811302368396859),
    );
    let outset = Mat3::from_cols(
        Vec3::new(1.1271005818144368, -0.1413297634984383, -0.14132976349843826),
        Vec3::new(-0.11060664309660323, 1.157823702216272, -0.11060664309660294),
        Vec3::new(-0.016493938717834573, -0.016493938717834257, 1.2519364065950405),
    );
    let (min_ev, max_ev) = (-12.47393f32, 4.026069f32);
    let mut c = linear_srgb_to_rec2020 * color;
    c = inset * c;
    c = c.max(Vec3::splat(1e-10));
    c = Vec3::new(c.x.log2(), c.y.log2(), c.z.log2());
    c = (c - Vec3::splat(min_ev)) / (max_ev - min_ev);
    c = c.clamp(Vec3::ZERO, Vec3::ONE);
    c = agx_contrast(c);
    c = outset * c;
    c = c.max(Vec3::ZERO).powf(2.2);
    c = rec2020_to_linear_srgb * c;
    c.clamp(Vec3::ZERO, Vec3::ONE)
}

/// three.js `NeutralToneMapping` (Khronos PBR Neutral).
fn neutral(mut color: Vec3) -> Vec3 {
    const START_COMPRESSION: f32 = 0.8 - 0.04;
    const DESATURATION: f32 = 0.15;
    let x = color.min_element();
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    color -= Vec3::splat(offset);
    let peak = color.max_element();
    if peak < START_COMPRESSION {
        return color;
    }
    let d = 1.0 - START_COMPRESSION;
    let new_peak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    color *= new_peak / peak;
    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    color.lerp(Vec3::splat(new_peak), g)
}

/// A flat background colour and, per pixel, the weight it has in the
/// pixel's colour (the share of MSAA samples it covers, less what blended
/// layers cover of it).
#[derive(Clone, Copy)]
pub(crate) struct FlatBackground<'a> {
    pub color: Vec3,
    pub weights: &'a [f32],
}

/// Encodes linear colours to 8-bit sRGB RGB (3 bytes each), tone mapping and
/// exposure applied first: the one definition of the frame's 8-bit output.
/// three.js clears to a flat background colour untouched by tone mapping and
/// exposure (`WebGLBackground` sets the clear colour; only fragments run
/// `tonemapping_fragment`), so with `background` the surfaces' share of a
/// pixel is tone-mapped and the background's share is not.
pub(crate) fn encode_srgb8(
    colors: &[Vec3],
    bytes: &mut [u8],
    tone_mapping: ToneMapping,
    exposure: f32,
    background: Option<FlatBackground>,
) {
    let encoder = crate::color::Srgb8Encoder::get();
    let tone = tone_mapping != ToneMapping::None || exposure != 1.0;
    let map = |c: Vec3, i: usize| match (tone, background) {
        (false, _) => c,
        (true, None) => tone_mapping.apply(c, exposure),
        (true, Some(bg)) => {
            let w = bg.weights[i];
            if w <= 0.0 {
                tone_mapping.apply(c, exposure)
            } else if w >= 1.0 {
                bg.color
            } else {
                // The surfaces' mean colour, tone-mapped, blended with the background.
                let surfaces = (c - bg.color * w) / (1.0 - w);
                tone_mapping.apply(surfaces, exposure) * (1.0 - w) + bg.color * w
            }
        }
    };
    if !tone {
        // Untouched colours go straight through the vector encoder as one flat run of channels.
        // SAFETY: glam's Vec3 is `#[repr(C)]` { x, y, z: f32 }, 12 bytes, align 4,
        // so n of them are exactly 3n consecutive f32.
        let flat = unsafe { std::slice::from_raw_parts(colors.as_ptr().cast::<f32>(), 3 * colors.len()) };
        return encoder.encode_slice(flat, &mut bytes[..flat.len()]);
    }
    // Every channel is encoded alike, so runs of pixels go as flat runs of
    // channels through the vector encoder (tone mapped first, in a row buffer).
    const RUN: usize = 64;
    let mut mapped = [0f32; 3 * RUN];
    for (k, (bytes, colors)) in bytes.chunks_mut(3 * RUN).zip(colors.chunks(RUN)).enumerate() {
        let flat = &mut mapped[..3 * colors.len()];
        for (j, (m, &c)) in flat.chunks_exact_mut(3).zip(colors).enumerate() {
            let c = map(c, k * RUN + j);
            m.copy_from_slice(&[c.x, c.y, c.z]);
        }
        encoder.encode_slice(flat, &mut bytes[..flat.len()]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn operators_are_monotonic_and_bounded() {
        for op in [ToneMapping::Reinhard, ToneMapping::Aces, ToneMapping::Agx, ToneMapping::Neutral] {
            let mut last = -1.0;
            for i in 0..200 {
                let x = i as f32 * 0.05;
                let y = op.apply(Vec3::splat(x), 1.0);
                assert!(y.x >= last - 1e-4 && y.x <= 1.0 + 1e-4, "{op:?} at {x}: {y}");
                last = y.x;
            }
        }
        assert_eq!(ToneMapping::None.apply(Vec3::splat(0.5), 2.0), Vec3::ONE);
        assert!((ToneMapping::Reinhard.apply(Vec3::ONE, 1.0).x - 0.5).abs() < 1e-6);
        // Neutral leaves mid-grey values nearly untouched.
        assert!((ToneMapping::Neutral.apply(Vec3::splat(0.5), 1.0).x - 0.46).abs() < 0.01);
    }
}
