//! A shadow map: one light view's nearest caster depth per texel.

/// Linear depth along the light view's axis (world units) per texel, row 0 at
/// the top of the light's view; `f32::INFINITY` where no caster was drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowMap {
    pub size: u32,
    pub depth: Vec<f32>,
}

impl ShadowMap {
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
