//! One mip level's texels, the box-filtered chain built from level 0, and the
//! nearest / bilinear kernels that read a level.

use glam::{Vec2, Vec4};
use rayon::prelude::*;

use super::sampler::{Wrap, wrap_index};

/// One level of a mip chain: `width * height` linear RGBA texels, row-major,
/// row 0 = the image's top row (uv v = 1 with three.js `flipY`).
#[derive(Clone, Debug, PartialEq)]
pub struct MipLevel {
    /// Width in texels: max(1, level 0's width >> level).
    pub width: u32,
    /// Height in texels: max(1, level 0's height >> level).
    pub height: u32,
    texels: Texels,
}

/// How a level stores its linear texels.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Texels {
    /// f32 RGBA: HDR and computed images (`Texture::from_linear_rgba`).
    F32(Vec<Vec4>),
    /// 16-bit unsigned normalized RGBA (value / 65535), for images from 8-bit
    /// sources (`Texture::from_rgba8`): half the bytes of f32, so twice the
    /// texels per cache line and one 64-bit gather per texel instead of four
    /// 32-bit ones. An 8-bit linear code c is stored exactly (c · 257); an
    /// sRGB code's linear value within 2^-17, far below an 8-bit step.
    Unorm16(Vec<[u16; 4]>),
}

/// The unorm16 decode, the same multiply on the scalar and the packet paths.
pub(crate) const UNORM16_SCALE: f32 = 1.0 / 65535.0;

/// A unorm16 texel as linear RGBA.
#[inline(always)]
pub(crate) fn decode16(t: [u16; 4]) -> Vec4 {
    Vec4::new(
        t[0] as f32 * UNORM16_SCALE,
        t[1] as f32 * UNORM16_SCALE,
        t[2] as f32 * UNORM16_SCALE,
        t[3] as f32 * UNORM16_SCALE,
    )
}

/// A linear value in [0, 1] as unorm16, rounded to nearest.
#[inline]
fn encode16(v: f32) -> u16 {
    (v.clamp(0.0, 1.0) * 65535.0 + 0.5) as u16
}

impl MipLevel {
    /// Wraps a texel buffer; the caller guarantees `texels.len() == width * height`.
    pub(crate) fn new(width: u32, height: u32, texels: Vec<Vec4>) -> Self {
        debug_assert_eq!(texels.len(), width as usize * height as usize);
        MipLevel { width, height, texels: Texels::F32(texels) }
    }

    /// The same level stored as unorm16 (values clamped to [0, 1]).
    pub(crate) fn to_unorm16(&self) -> MipLevel {
        let texels = match &self.texels {
            Texels::F32(t) => t.iter().map(|v| [encode16(v.x), encode16(v.y), encode16(v.z), encode16(v.w)]).collect(),
            Texels::Unorm16(t) => t.clone(),
        };
        MipLevel { width: self.width, height: self.height, texels: Texels::Unorm16(texels) }
    }

    /// The texel in column `x`, row `y` counted from the top row.
    ///
    /// # Panics
    /// If `x >= width` or `y >= height`.
    #[inline]
    pub fn texel(&self, x: u32, y: u32) -> Vec4 {
        assert!(x < self.width && y < self.height, "texel out of range");
        self.at(x as usize, y as usize)
    }

    /// All texels as linear RGBA, row-major from the top row.
    pub fn texels(&self) -> Vec<Vec4> {
        match &self.texels {
            Texels::F32(t) => t.clone(),
            Texels::Unorm16(t) => t.iter().map(|&t| decode16(t)).collect(),
        }
    }

    /// The stored texels.
    #[inline]
    pub(crate) fn storage(&self) -> &Texels {
        &self.texels
    }

    /// Texel `i` of the row-major buffer, decoded.
    #[inline(always)]
    pub(crate) fn at_index(&self, i: usize) -> Vec4 {
        match &self.texels {
            Texels::F32(t) => t[i],
            Texels::Unorm16(t) => decode16(t[i]),
        }
    }

    #[inline]
    pub(super) fn at(&self, x: usize, row: usize) -> Vec4 {
        self.at_index(row * self.width as usize + x)
    }

    /// Wrapped column for texel index `i` along u.
    #[inline]
    pub(super) fn column(&self, i: i64, wrap: Wrap) -> usize {
        wrap_index(i, self.width, wrap)
    }

    /// Wrapped top-based row for texel index `j` counted from the bottom
    /// (GL's t axis). Wrapping commutes with the flip for all three modes.
    #[inline]
    pub(super) fn row(&self, j: i64, wrap: Wrap) -> usize {
        self.height as usize - 1 - wrap_index(j, self.height, wrap)
    }

    /// `GL_NEAREST` within this level: texel (floor(u*W), floor(v*H)) with v
    /// counted from the bottom (GL 4.6 core §8.14.2), then wrapped.
    #[inline]
    pub(crate) fn nearest(&self, uv: Vec2, wrap_s: Wrap, wrap_t: Wrap) -> Vec4 {
        let i = floor_index(uv.x * self.width as f32);
        let j = floor_index(uv.y * self.height as f32);
        self.at(self.column(i, wrap_s), self.row(j, wrap_t))
    }

    /// `GL_LINEAR` within this level: the four wrapped texels around
    /// (s, t) = (u*W - 0.5, v*H - 0.5), weighted by the fractions
    /// (GL 4.6 core §8.14.2). Counted from the top row this is
    /// t' = (1-v)*H - 0.5, the same lattice.
    #[inline]
    pub(crate) fn bilinear(&self, uv: Vec2, wrap_s: Wrap, wrap_t: Wrap) -> Vec4 {
        let s = uv.x * self.width as f32 - 0.5;
        let t = uv.y * self.height as f32 - 0.5;
        let (s0, t0) = (s.floor(), t.floor());
        let (a, b) = (s - s0, t - t0);
        let (i0, j0) = (s0 as i64, t0 as i64);
        let (x0, x1) = wrap_pair(i0, self.width, wrap_s);
        let (y0, y1) = wrap_pair(j0, self.height, wrap_t);
        let last_row = self.height as usize - 1;
        let (r0, r1) = (last_row - y0, last_row - y1);
        let lower = self.at(x0, r0).lerp(self.at(x1, r0), a);
        let upper = self.at(x0, r1).lerp(self.at(x1, r1), a);
        lower.lerp(upper, b)
    }
}

/// Wrapped indices of texels i and i+1, with one division at most (the
/// bilinear kernel's hot path: `rem_euclid` per index is measurable).
#[inline]
pub(super) fn wrap_pair(i: i64, size: u32, wrap: Wrap) -> (usize, usize) {
    let n = size as i64;
    match wrap {
        Wrap::Repeat => {
            let a = if size.is_power_of_two() { i & (n - 1) } else { i.rem_euclid(n) };
            let b = if a + 1 == n { 0 } else { a + 1 };
            (a as usize, b as usize)
        }
        Wrap::Clamp => (i.clamp(0, n - 1) as usize, i.saturating_add(1).clamp(0, n - 1) as usize),
        Wrap::Mirror => (wrap_index(i, size, wrap), wrap_index(i.saturating_add(1), size, wrap)),
    }
}

/// floor(x) as a texel index; `as` saturates (NaN gives 0), so even bad
/// coordinates give an index that wrapping can handle.
#[inline]
fn floor_index(x: f32) -> i64 {
    x.floor() as i64
}

/// The source texels (first index and weights) that one destination texel
/// of a downsampled axis averages.
#[derive(Clone, Copy, Debug)]
struct Taps {
    first: usize,
    count: usize,
    weights: [f32; 4],
}

/// Box-filter taps for shrinking an axis of `n` texels to `m`: destination
/// texel i covers source [i*n/m, (i+1)*n/m), and each source texel is
/// weighted by the fraction of that footprint it covers. Every source texel's
/// weights sum to m/n, so the mean is preserved for odd sizes too.
fn axis_taps(n: usize, m: usize) -> Vec<Taps> {
    (0..m)
        .map(|i| {
            // Work in units of 1/m source texels so everything stays integral.
            let (lo, hi) = (i * n, (i + 1) * n);
            let first = lo / m;
            let last = (hi - 1) / m;
            let mut weights = [0.0f32; 4];
            for (k, w) in weights.iter_mut().enumerate().take(last - first + 1) {
                let j = first + k;
                let overlap = hi.min((j + 1) * m) - lo.max(j * m);
                *w = (overlap as f64 / n as f64) as f32;
            }
            Taps { first, count: last - first + 1, weights }
        })
        .collect()
}

/// Destination levels at least this big are filtered on the rayon pool;
/// each row is computed the same way either way, so output is identical.
const PARALLEL_TEXELS: usize = 128 * 128;

/// The next level down with GL sizes max(1, floor(n/2)) (GL 4.6 core
/// §8.14.4, `glGenerateMipmap`), box-filtered in linear space.
fn downsample(src: &MipLevel) -> MipLevel {
    let (sw, sh) = (src.width as usize, src.height as usize);
    let (dw, dh) = ((sw / 2).max(1), (sh / 2).max(1));
    let xs = axis_taps(sw, dw);
    let ys = axis_taps(sh, dh);
    let mut texels = vec![Vec4::ZERO; dw * dh];
    // Chains are built from f32 levels; a stored unorm16 level is decoded first.
    let decoded;
    let source: &[Vec4] = match &src.texels {
        Texels::F32(t) => t,
        Texels::Unorm16(_) => {
            decoded = src.texels();
            &decoded
        }
    };
    let fill_row = |y: usize, row: &mut [Vec4]| {
        let ty = ys[y];
        for (x, out) in row.iter_mut().enumerate() {
            let tx = xs[x];
            let mut sum = Vec4::ZERO;
            for (ky, &wy) in ty.weights[..ty.count].iter().enumerate() {
                let src_row = &source[(ty.first + ky) * sw..][..sw];
                let mut row_sum = Vec4::ZERO;
                for (kx, &wx) in tx.weights[..tx.count].iter().enumerate() {
                    row_sum += src_row[tx.first + kx] * wx;
                }
                sum += row_sum * wy;
            }
            *out = sum;
        }
    };
    if dw * dh >= PARALLEL_TEXELS {
        texels.par_chunks_mut(dw).enumerate().for_each(|(y, row)| fill_row(y, row));
    } else {
        texels.chunks_mut(dw).enumerate().for_each(|(y, row)| fill_row(y, row));
    }
    MipLevel::new(dw as u32, dh as u32, texels)
}

/// The full chain from `base` down to 1x1; level count is
/// floor(log2(max(w, h))) + 1.
pub(crate) fn build_chain(base: MipLevel) -> Vec<MipLevel> {
    let mut levels = vec![base];
    loop {
        let last = levels.last().expect("chain starts with the base level");
        if last.width == 1 && last.height == 1 {
            return levels;
        }
        let next = downsample(last);
        levels.push(next);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn level_from_r(width: u32, height: u32, r: &[f32]) -> MipLevel {
        MipLevel::new(width, height, r.iter().map(|&v| Vec4::new(v, 0.0, 0.0, 1.0)).collect())
    }

    fn reds(level: &MipLevel) -> Vec<f32> {
        level.texels().iter().map(|t| t.x).collect()
    }

    #[test]
    fn taps_even_and_odd() {
        let even = axis_taps(4, 2);
        assert_eq!((even[1].first, even[1].count), (2, 2));
        assert_eq!(&even[1].weights[..2], &[0.5, 0.5]);
        // 5 -> 2: destination 0 covers source [0, 2.5): weights 1, 1, 0.5 over 2.5.
        let odd = axis_taps(5, 2);
        assert_eq!((odd[0].first, odd[0].count), (0, 3));
        assert_eq!(&odd[0].weights[..3], &[0.4, 0.4, 0.2]);
        assert_eq!((odd[1].first, odd[1].count), (2, 3));
        assert_eq!(&odd[1].weights[..3], &[0.2, 0.4, 0.4]);
    }

    #[test]
    fn chain_sizes_follow_gl() {
        let chain = build_chain(level_from_r(5, 3, &[0.0; 15]));
        let sizes: Vec<(u32, u32)> = chain.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, [(5, 3), (2, 1), (1, 1)]);
        let chain = build_chain(level_from_r(8, 1, &[0.0; 8]));
        assert_eq!(chain.len(), 4);
    }

    #[test]
    fn odd_row_keeps_mean() {
        // [0,0,0,0,10] -> [(0+0+0.5*0)/2.5, (0.5*0+0+10)/2.5] = [0, 4]; mean 2 stays 2.
        let chain = build_chain(level_from_r(5, 1, &[0.0, 0.0, 0.0, 0.0, 10.0]));
        assert_eq!(reds(&chain[1]), [0.0, 4.0]);
        assert_eq!(reds(&chain[2]), [2.0]);
    }

    #[test]
    fn large_levels_match_serial_filtering() {
        // 512x512 hits the parallel path for its first level; compare with a
        // direct 2x2 average computed here.
        let w = 512usize;
        let r: Vec<f32> = (0..w * w).map(|i| ((i * 7919) % 251) as f32).collect();
        let chain = build_chain(level_from_r(w as u32, w as u32, &r));
        let l1 = &chain[1];
        for (y, x) in [(0usize, 0usize), (17, 200), (255, 255)] {
            let want = (r[2 * y * w + 2 * x]
                + r[2 * y * w + 2 * x + 1]
                + r[(2 * y + 1) * w + 2 * x]
                + r[(2 * y + 1) * w + 2 * x + 1])
                / 4.0;
            assert_eq!(l1.texel(x as u32, y as u32).x, want);
        }
    }
}
