//! Textures: linear-space mip chains and GL-style sampling (nearest, bilinear,
//! trilinear, anisotropic), following three.js's texture conventions
//! (`reference/threejs-semantics.md` section 3).
//!
//! - [`Texture`] owns the mip chain, built once with a box filter in linear space.
//! - [`Sampler`] is the wrap / filter state; [`UvTransform`] the per-map
//!   offset, repeat, rotation and center; [`TextureMap`] ties the three together.
//! - uv (0,0) is the image's bottom-left (three.js `flipY`); texel rows are
//!   stored top row first, as images are.

mod gradient;
pub(crate) mod gradient_simd;
mod mip;
pub(crate) mod sample_simd;
mod sampler;
mod transform;

use std::sync::Arc;

use glam::{Vec2, Vec4};

pub use crate::color::{linear_to_srgb, srgb_to_linear};
pub use gradient::BumpFilter;
pub use mip::MipLevel;
pub use sampler::{ColorSpace, MagFilter, MinFilter, Sampler, Wrap};
pub use transform::UvTransform;

/// Why a texture could not be made.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TextureError {
    /// Width or height is 0.
    #[error("texture size {width}x{height} has a zero side")]
    ZeroSize {
        /// Requested width in texels.
        width: u32,
        /// Requested height in texels.
        height: u32,
    },
    /// A side exceeds [`Texture::MAX_SIZE`].
    #[error("texture size {width}x{height} exceeds the maximum of {max} texels per side")]
    TooLarge {
        /// Requested width in texels.
        width: u32,
        /// Requested height in texels.
        height: u32,
        /// The largest side accepted ([`Texture::MAX_SIZE`]).
        max: u32,
    },
    /// The buffer does not hold `width * height` texels (times 4 for RGBA8 bytes).
    #[error("texture {width}x{height} needs {expected} values but was given {actual}")]
    BufferLength {
        /// Width in texels.
        width: u32,
        /// Height in texels.
        height: u32,
        /// Values the size needs: texels, or bytes for [`Texture::from_rgba8`].
        expected: usize,
        /// Values given.
        actual: usize,
    },
}

/// An image with its mip chain, ready to sample. Texels are linear RGBA, in
/// f32 or (from 8-bit images) 16-bit unorm.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Level 0 is the full image; each next level is half the size (GL sizes).
    levels: Vec<MipLevel>,
    /// Level 0's size as floats, for the LOD computation in the hot loop.
    size: Vec2,
}

impl Texture {
    /// Largest side accepted: `GL_MAX_TEXTURE_SIZE` on common GPUs, and it
    /// keeps `16384^2` texels (4 GiB of f32 RGBA) the worst case.
    pub const MAX_SIZE: u32 = 16384;

    /// Makes a texture from 8-bit RGBA, row 0 = the image's top row, as image
    /// decoders give it. With [`ColorSpace::Srgb`] the colour channels are
    /// decoded to linear before the mips are built (alpha is always linear),
    /// as WebGL does for `SRGB8_ALPHA8` uploads. Levels are stored as 16-bit
    /// linear unorm (see `mip::Texels`).
    pub fn from_rgba8(width: u32, height: u32, rgba: &[u8], color_space: ColorSpace) -> Result<Texture, TextureError> {
        let expected = check_size(width, height)? * 4;
        if rgba.len() != expected {
            return Err(TextureError::BufferLength { width, height, expected, actual: rgba.len() });
        }
        let mut table = [0.0f32; 256];
        for (code, out) in table.iter_mut().enumerate() {
            *out = code as f32 / 255.0;
        }
        let alpha = table;
        if color_space == ColorSpace::Srgb {
            table = crate::color::srgb8_decode_table();
        }
        let texels = rgba
            .chunks_exact(4)
            .map(|p| Vec4::new(table[p[0] as usize], table[p[1] as usize], table[p[2] as usize], alpha[p[3] as usize]))
            .collect();
        // The chain is filtered in f32 and each level then stored as unorm16.
        let mut texture = Self::from_level(MipLevel::new(width, height, texels));
        for level in &mut texture.levels {
            *level = level.to_unorm16();
        }
        Ok(texture)
    }

    /// Makes a texture from linear RGBA texels, row 0 = the image's top row.
    pub fn from_linear_rgba(width: u32, height: u32, texels: Vec<Vec4>) -> Result<Texture, TextureError> {
        let expected = check_size(width, height)?;
        if texels.len() != expected {
            return Err(TextureError::BufferLength { width, height, expected, actual: texels.len() });
        }
        Ok(Self::from_level(MipLevel::new(width, height, texels)))
    }

    fn from_level(base: MipLevel) -> Texture {
        let size = Vec2::new(base.width as f32, base.height as f32);
        Texture { levels: mip::build_chain(base), size }
    }

    /// Width of level 0 in texels.
    #[inline]
    pub fn width(&self) -> u32 {
        self.levels[0].width
    }

    /// Height of level 0 in texels.
    #[inline]
    pub fn height(&self) -> u32 {
        self.levels[0].height
    }

    /// Number of mip levels, floor(log2(max(w, h))) + 1.
    #[inline]
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Mip level `i` (0 = full size).
    ///
    /// # Panics
    /// If `i >= level_count()`.
    #[inline]
    pub fn level(&self, i: usize) -> &MipLevel {
        &self.levels[i]
    }

    /// GL's level of detail λ = log2(ρ), ρ = max(|∂uv/∂x · size|, |∂uv/∂y · size|)
    /// (GL 4.6 core §8.14.1, with the exact per-pixel derivatives
    /// instead of quad differences). 1 texel per pixel is λ = 0; zero
    /// derivatives give -∞ (magnification).
    #[inline]
    pub fn lod(&self, duv_dx: Vec2, duv_dy: Vec2) -> f32 {
        let px = (duv_dx * self.size).length();
        let py = (duv_dy * self.size).length();
        px.max(py).log2()
    }

    /// Samples the texture at `uv` (texture space, after any uv transform;
    /// (0,0) = image bottom-left) with `duv_dx`, `duv_dy` the exact screen
    /// derivatives of uv, which choose magnification vs minification, the mip
    /// level and the anisotropic footprint. Never panics: non-finite inputs
    /// give a finite colour (NaN uv reads as 0).
    #[inline]
    pub fn sample(&self, sampler: &Sampler, uv: Vec2, duv_dx: Vec2, duv_dy: Vec2) -> Vec4 {
        let uv = sanitize_uv(uv);
        let px = (duv_dx * self.size).length();
        let py = (duv_dy * self.size).length();
        let lambda = px.max(py).log2();
        // λ ≤ 0 (or NaN from NaN derivatives) magnifies (GL 4.6 core §8.15,
        // with c = 0 for every filter pair, as three.js's shaders see it).
        if lambda.is_nan() || lambda <= 0.0 {
            return match sampler.mag_filter {
                MagFilter::Nearest => self.levels[0].nearest(uv, sampler.wrap_s, sampler.wrap_t),
                MagFilter::Linear => self.levels[0].bilinear(uv, sampler.wrap_s, sampler.wrap_t),
            };
        }
        let linear = sampler.min_filter.is_linear_within_level();
        match sampler.min_filter {
            MinFilter::Nearest | MinFilter::Linear => self.filter_level(0, sampler, linear, uv),
            MinFilter::NearestMipmapNearest | MinFilter::LinearMipmapNearest => {
                self.filter_level(self.nearest_level(lambda), sampler, linear, uv)
            }
            MinFilter::NearestMipmapLinear => self.between_levels(lambda, sampler, false, uv),
            MinFilter::LinearMipmapLinear => {
                let max_aniso = sampler.max_anisotropy();
                if max_aniso > 1 {
                    self.anisotropic(sampler, max_aniso, uv, duv_dx, duv_dy, px, py)
                } else {
                    self.between_levels(lambda, sampler, true, uv)
                }
            }
        }
    }

    /// Nearest or bilinear filtering within one level.
    #[inline]
    fn filter_level(&self, level: usize, sampler: &Sampler, linear: bool, uv: Vec2) -> Vec4 {
        let level = &self.levels[level];
        if linear {
            level.bilinear(uv, sampler.wrap_s, sampler.wrap_t)
        } else {
            level.nearest(uv, sampler.wrap_s, sampler.wrap_t)
        }
    }

    /// `*_MIPMAP_NEAREST` level choice: d = ceil(λ + 1/2) - 1 for λ > 1/2,
    /// else 0, clamped to the last level (GL 4.6 core §8.14.3);
    /// round(λ) with halves rounding down.
    #[inline]
    fn nearest_level(&self, lambda: f32) -> usize {
        let last = self.levels.len() - 1;
        if lambda <= 0.5 {
            0
        } else {
            // Clamp in float first: λ may be +∞ for an infinite footprint.
            ((lambda + 0.5).ceil() - 1.0).min(last as f32) as usize
        }
    }

    /// `*_MIPMAP_LINEAR`: filters levels floor(λ) and floor(λ)+1 and blends
    /// them by fract(λ); beyond the last level only it is read (GL 4.6 core
    /// §8.14.3). λ below 0 reads level 0 (an anisotropic probe may ask).
    #[inline]
    fn between_levels(&self, lambda: f32, sampler: &Sampler, linear: bool, uv: Vec2) -> Vec4 {
        let last = self.levels.len() - 1;
        let lambda = lambda.max(0.0);
        if lambda >= last as f32 {
            return self.filter_level(last, sampler, linear, uv);
        }
        let d = lambda.floor();
        let f = lambda - d;
        let d = d as usize;
        let lower = self.filter_level(d, sampler, linear, uv);
        if f == 0.0 {
            return lower;
        }
        lower.lerp(self.filter_level(d + 1, sampler, linear, uv), f)
    }

    /// Anisotropic filtering as EXT_texture_filter_anisotropic describes it:
    /// N = min(ceil(Pmax/Pmin), max_aniso) trilinear probes at
    /// λ = log2(Pmax/N), spread along the major axis's derivative and
    /// averaged. Probes sit at the centres of N equal segments of the
    /// footprint, (i + 1/2)/N - 1/2, so together they tile it exactly.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn anisotropic(
        &self,
        sampler: &Sampler,
        max_aniso: u32,
        uv: Vec2,
        duv_dx: Vec2,
        duv_dy: Vec2,
        px: f32,
        py: f32,
    ) -> Vec4 {
        let (p_max, p_min, major) = if px >= py { (px, py, duv_dx) } else { (py, px, duv_dy) };
        // p_max > 1 here; a zero or NaN minor axis means "as anisotropic as allowed".
        let ratio = (p_max / p_min).ceil();
        let n = if ratio.is_nan() { max_aniso } else { ratio.min(max_aniso as f32) as u32 };
        if n <= 1 {
            return self.between_levels(p_max.log2(), sampler, true, uv);
        }
        let lambda = (p_max / n as f32).log2();
        let inv_n = 1.0 / n as f32;
        let mut sum = Vec4::ZERO;
        for i in 0..n {
            let t = (i as f32 + 0.5) * inv_n - 0.5;
            let probe = sanitize_uv(uv + major * t);
            sum += self.between_levels(lambda, sampler, true, probe);
        }
        sum * inv_n
    }
}

/// Past this |uv| single precision has no fractional bits left to filter
/// with; clamping keeps texel indices far from i64 overflow.
const UV_LIMIT: f32 = (1u32 << 24) as f32;

/// NaN -> 0 and ±∞ -> ±2^24, so the filters never see non-finite values.
#[inline]
fn sanitize_uv(uv: Vec2) -> Vec2 {
    #[inline]
    fn one(x: f32) -> f32 {
        if x.is_nan() { 0.0 } else { x.clamp(-UV_LIMIT, UV_LIMIT) }
    }
    Vec2::new(one(uv.x), one(uv.y))
}

/// Checks a texture size and returns its texel count.
fn check_size(width: u32, height: u32) -> Result<usize, TextureError> {
    if width == 0 || height == 0 {
        return Err(TextureError::ZeroSize { width, height });
    }
    if width > Texture::MAX_SIZE || height > Texture::MAX_SIZE {
        return Err(TextureError::TooLarge { width, height, max: Texture::MAX_SIZE });
    }
    Ok(width as usize * height as usize)
}

/// A texture as one material slot uses it: the shared image, this slot's
/// sampler state and uv transform (three.js keeps both on the `Texture`).
#[derive(Clone, Debug)]
pub struct TextureMap {
    /// The image and its mip chain, shared between maps and materials.
    pub texture: Arc<Texture>,
    /// Wrap and filter state; default three.js's (clamp, linear, trilinear).
    pub sampler: Sampler,
    /// Offset, repeat, rotation and center applied to mesh uv; default identity.
    pub transform: UvTransform,
    /// The uv set the map reads: 0 = `Mesh::uvs` (the default), 1 =
    /// `Mesh::uvs1` (three.js `Texture.channel`, glTF `texCoord`). A mesh
    /// without a second set reads its first.
    pub channel: u32,
}

impl TextureMap {
    /// A map with three.js's default sampler and no uv transform.
    pub fn new(texture: Arc<Texture>) -> Self {
        TextureMap { texture, sampler: Sampler::default(), transform: UvTransform::default(), channel: 0 }
    }

    /// Samples at mesh uv: the uv transform maps the point, and its linear
    /// part maps the derivatives (the chain rule), then [`Texture::sample`].
    #[inline]
    pub fn sample(&self, uv: Vec2, duv_dx: Vec2, duv_dy: Vec2) -> Vec4 {
        if self.transform.is_identity() {
            return self.texture.sample(&self.sampler, uv, duv_dx, duv_dy);
        }
        let m = self.transform.matrix();
        self.texture.sample(
            &self.sampler,
            m.transform_point2(uv),
            m.transform_vector2(duv_dx),
            m.transform_vector2(duv_dy),
        )
    }
}

#[cfg(test)]
mod tests;
