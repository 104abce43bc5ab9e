//! A shadow map: one light view's nearest caster depth per texel, and the
//! depth range of every 16×16 window of it, which lets a filter decide a
//! footprint that is wholly lit or wholly shadowed without its compares
//! (`lookup_simd`; a min/max "hierarchical" shadow map, after the
//! hierarchical-Z idea of Greene, Kass and Miller 1993).

/// Side, in texels, of the blocks whose windows [`ShadowMap::ranges`] keeps.
pub const RANGE_BLOCK: usize = 8;

/// Linear depth along the light view's axis (world units) per texel, row 0 at
/// the top of the light's view; `f32::INFINITY` where no caster was drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowMap {
    pub size: u32,
    pub depth: Vec<f32>,
    /// For block position (bx, by) (row-major, [`ShadowMap::blocks`] per
    /// row), the least and the greatest depth of texels
    /// [8bx, 8bx + 16) × [8by, 8by + 16) (clipped to the map), interleaved:
    /// any footprint up to 9 texels wide starting in block (bx, by) lies
    /// inside that window.
    pub ranges: Vec<f32>,
}

impl ShadowMap {
    /// A map from its texels and the (min, max) depth of each of its 8×8
    /// blocks ([`block_ranges`], row-major).
    pub fn new(size: u32, depth: Vec<f32>, blocks: &[[f32; 2]]) -> ShadowMap {
        let n = (size as usize).div_ceil(RANGE_BLOCK);
        debug_assert_eq!(blocks.len(), n * n);
        let mut ranges = vec![0f32; 2 * n * n];
        for by in 0..n {
            for bx in 0..n {
                let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    if bx + dx < n && by + dy < n {
                        let b = blocks[(by + dy) * n + bx + dx];
                        lo = lo.min(b[0]);
                        hi = hi.max(b[1]);
                    }
                }
                ranges[2 * (by * n + bx)] = lo;
                ranges[2 * (by * n + bx) + 1] = hi;
            }
        }
        ShadowMap { size, depth, ranges }
    }

    /// A map from its texels alone (the block ranges computed here).
    #[cfg(test)]
    pub fn from_depth(size: u32, depth: Vec<f32>) -> ShadowMap {
        let n = (size as usize).div_ceil(RANGE_BLOCK);
        let mut blocks = vec![[f32::INFINITY; 2]; n * n];
        block_ranges(&depth, size as usize, 0, size as usize, &mut blocks);
        ShadowMap::new(size, depth, &blocks)
    }

    /// Blocks per row (and per column) of [`ShadowMap::ranges`].
    #[inline]
    pub fn blocks(&self) -> usize {
        (self.size as usize).div_ceil(RANGE_BLOCK)
    }

    /// The depth at texel (x, y), clamped to the edge (GL `CLAMP_TO_EDGE`).
    #[inline]
    pub fn texel(&self, x: i32, y: i32) -> f32 {
        let m = self.size as i32 - 1;
        self.depth[(y.clamp(0, m) * self.size as i32 + x.clamp(0, m)) as usize]
    }

    /// Texels (x, y), (x+1, y), (x, y+1), (x+1, y+1), clamped to the edge; the
    /// interior (nearly every lookup) reads them without per-texel clamps.
    #[inline]
    pub fn quad(&self, x: i32, y: i32) -> [f32; 4] {
        let n = self.size as i32;
        if x >= 0 && y >= 0 && x < n - 1 && y < n - 1 {
            let i = (y * n + x) as usize;
            let row = self.size as usize;
            [self.depth[i], self.depth[i + 1], self.depth[i + row], self.depth[i + row + 1]]
        } else {
            let (x1, y1) = (x.saturating_add(1), y.saturating_add(1));
            [self.texel(x, y), self.texel(x1, y), self.texel(x, y1), self.texel(x1, y1)]
        }
    }
}

/// The (min, max) depth of each 8×8 block of columns x0..x0 + width of
/// `rows` (whole rows of `stride` texels, starting on a block row; x0 a
/// multiple of 8) into `blocks` (the band's block rows, `stride`/8 rounded up
/// per row). Depths are never NaN (a caster's linear depth, or +inf).
pub fn block_ranges(rows: &[f32], stride: usize, x0: usize, width: usize, blocks: &mut [[f32; 2]]) {
    debug_assert_eq!(x0 % RANGE_BLOCK, 0);
    let per_row = stride.div_ceil(RANGE_BLOCK);
    let height = rows.len() / stride;
    for br in 0..height.div_ceil(RANGE_BLOCK) {
        let (r0, r1) = (br * RANGE_BLOCK, ((br + 1) * RANGE_BLOCK).min(height));
        for bx in x0 / RANGE_BLOCK..(x0 + width).div_ceil(RANGE_BLOCK) {
            let (c0, c1) = (bx * RANGE_BLOCK, ((bx + 1) * RANGE_BLOCK).min(x0 + width));
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            for r in r0..r1 {
                for &d in &rows[r * stride + c0..r * stride + c1] {
                    lo = if d < lo { d } else { lo };
                    hi = if d > hi { d } else { hi };
                }
            }
            blocks[br * per_row + bx] = [lo, hi];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every window's range is the brute-force min and max of its texels,
    /// for sizes that are and are not multiples of the block.
    #[test]
    fn window_ranges_are_the_min_and_max_of_their_texels() {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        for size in [5u32, 8, 21, 64] {
            let n = size as usize;
            let depth: Vec<f32> = (0..n * n)
                .map(|_| {
                    let u = crate::test_rng::unit(&mut state);
                    if u < 0.3 { f32::INFINITY } else { u * 10.0 - 2.0 }
                })
                .collect();
            let map = ShadowMap::from_depth(size, depth.clone());
            let blocks = map.blocks();
            assert_eq!(map.ranges.len(), 2 * blocks * blocks);
            for by in 0..blocks {
                for bx in 0..blocks {
                    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
                    for y in 8 * by..(8 * by + 16).min(n) {
                        for x in 8 * bx..(8 * bx + 16).min(n) {
                            lo = lo.min(depth[y * n + x]);
                            hi = hi.max(depth[y * n + x]);
                        }
                    }
                    let i = 2 * (by * blocks + bx);
                    assert_eq!((map.ranges[i], map.ranges[i + 1]), (lo, hi), "size {size} window ({bx}, {by})");
                }
            }
        }
    }
}
