//! Sampler state: how texel indices wrap and which filter runs, with
//! three.js's defaults (`textures/Texture.js`).

/// Which colour space 8-bit texel values are in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "snake_case"))]
pub enum ColorSpace {
    /// Colour maps: decoded to linear with the exact sRGB EOTF before mips and
    /// filtering, as WebGL does for `SRGB8_ALPHA8` textures.
    #[default]
    Srgb,
    /// Data maps (normal, bump, roughness ...): values are used as stored.
    Linear,
}

/// What happens to texel indices outside the image (GL 4.6 core §8.14.2).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "snake_case"))]
pub enum Wrap {
    /// `RepeatWrapping` / `GL_REPEAT`: the index modulo the size.
    Repeat,
    /// `ClampToEdgeWrapping` / `GL_CLAMP_TO_EDGE`, three.js's default.
    #[default]
    Clamp,
    /// `MirroredRepeatWrapping` / `GL_MIRRORED_REPEAT`: every other tile flipped.
    Mirror,
}

/// Filter used when a texel covers more than a pixel (λ ≤ 0).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "snake_case"))]
pub enum MagFilter {
    /// three.js `NearestFilter`: the texel the point falls in (blocky).
    Nearest,
    /// three.js's default `LinearFilter`: bilinear.
    #[default]
    Linear,
}

/// Filter used when a pixel covers more than a texel (λ > 0). The first word
/// is the filter within a level, the second how levels are chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "snake_case"))]
pub enum MinFilter {
    /// Level 0 only, nearest texel.
    Nearest,
    /// Level 0 only, bilinear.
    Linear,
    /// three.js `NearestMipmapNearestFilter`: nearest texel of the nearest level.
    NearestMipmapNearest,
    /// three.js `LinearMipmapNearestFilter`: bilinear within the nearest level.
    LinearMipmapNearest,
    /// three.js `NearestMipmapLinearFilter`: nearest texel of the two nearest
    /// levels, blended.
    NearestMipmapLinear,
    /// three.js's default `LinearMipmapLinearFilter`: trilinear.
    #[default]
    #[cfg_attr(feature = "serde", serde(alias = "trilinear"))]
    LinearMipmapLinear,
}

impl MinFilter {
    /// Whether texels within a level are blended bilinearly.
    #[inline]
    pub(crate) fn is_linear_within_level(self) -> bool {
        matches!(self, MinFilter::Linear | MinFilter::LinearMipmapNearest | MinFilter::LinearMipmapLinear)
    }
}

/// The sampler state of one texture map. `Default` is three.js's
/// `Texture` defaults: clamp-to-edge, linear magnification, trilinear
/// minification, anisotropy 1 (off).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Sampler {
    /// Wrap along u (three.js `wrapS`).
    pub wrap_s: Wrap,
    /// Wrap along v (three.js `wrapT`).
    pub wrap_t: Wrap,
    /// Filter when magnified (three.js `magFilter`, default [`MagFilter::Linear`]).
    pub mag_filter: MagFilter,
    /// Filter when minified (three.js `minFilter`, default
    /// [`MinFilter::LinearMipmapLinear`]).
    pub min_filter: MinFilter,
    /// Maximum anisotropic probes, 1..=16 (three.js `anisotropy`); used only
    /// with [`MinFilter::LinearMipmapLinear`]. Values outside are clamped.
    pub anisotropy: u32,
}

impl Default for Sampler {
    fn default() -> Self {
        Sampler {
            wrap_s: Wrap::Clamp,
            wrap_t: Wrap::Clamp,
            mag_filter: MagFilter::Linear,
            min_filter: MinFilter::LinearMipmapLinear,
            anisotropy: 1,
        }
    }
}

impl Sampler {
    /// The largest anisotropy ratio honoured (`MAX_TEXTURE_MAX_ANISOTROPY`
    /// on common GPUs).
    pub const MAX_ANISOTROPY: u32 = 16;

    /// A sampler with the same filters wrapping `wrap` on both axes.
    pub fn with_wrap(self, wrap: Wrap) -> Self {
        Sampler { wrap_s: wrap, wrap_t: wrap, ..self }
    }

    /// `anisotropy` clamped to 1..=16.
    #[inline]
    pub(crate) fn max_anisotropy(&self) -> u32 {
        self.anisotropy.clamp(1, Self::MAX_ANISOTROPY)
    }
}

/// Wraps an integer texel index into `0..size` (GL 4.6 core §8.14.2).
/// `size` is at most 16384, so `2*size` cannot overflow.
#[inline]
pub(crate) fn wrap_index(i: i64, size: u32, wrap: Wrap) -> usize {
    let n = size as i64;
    let wrapped = match wrap {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::Clamp => i.clamp(0, n - 1),
        Wrap::Mirror => {
            // (size - 1) - mirror((i mod 2*size) - size), mirror(a) = a ≥ 0 ? a : -(1 + a).
            let a = i.rem_euclid(2 * n) - n;
            let mirrored = if a >= 0 { a } else { -(1 + a) };
            n - 1 - mirrored
        }
    };
    wrapped as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_threejs_defaults() {
        let s = Sampler::default();
        assert_eq!(s.wrap_s, Wrap::Clamp);
        assert_eq!(s.wrap_t, Wrap::Clamp);
        assert_eq!(s.mag_filter, MagFilter::Linear);
        assert_eq!(s.min_filter, MinFilter::LinearMipmapLinear);
        assert_eq!(s.anisotropy, 1);
        assert_eq!(ColorSpace::default(), ColorSpace::Srgb);
    }

    #[test]
    fn wrap_indices_by_hand() {
        // Size 4: indices -5..=8.
        let idx: Vec<i64> = (-5..=8).collect();
        let repeat: Vec<usize> = idx.iter().map(|&i| wrap_index(i, 4, Wrap::Repeat)).collect();
        assert_eq!(repeat, [3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0]);
        let clamp: Vec<usize> = idx.iter().map(|&i| wrap_index(i, 4, Wrap::Clamp)).collect();
        assert_eq!(clamp, [0, 0, 0, 0, 0, 0, 1, 2, 3, 3, 3, 3, 3, 3]);
        let mirror: Vec<usize> = idx.iter().map(|&i| wrap_index(i, 4, Wrap::Mirror)).collect();
        // ... 3 2 1 0 | 0 1 2 3 | 3 2 1 0 | 0 ...
        assert_eq!(mirror, [3, 3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0]);
    }

    #[test]
    fn wrap_extremes_do_not_overflow() {
        for wrap in [Wrap::Repeat, Wrap::Clamp, Wrap::Mirror] {
            for i in [i64::MIN, i64::MIN + 1, -1, 0, i64::MAX - 1, i64::MAX] {
                assert!(wrap_index(i, 16384, wrap) < 16384);
                assert_eq!(wrap_index(i, 1, wrap), 0);
            }
        }
    }
}
