//! A shadow map: one light view's nearest caster depth per texel.

/// Linear depth along the light view's axis (world units) per texel, row 0 at
/// the top of the light's view; `f32::INFINITY` where no caster was drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowMap {
    pub size: u32,
    pub depth: Vec<f32>,
}

impl ShadowMap {
    pub fn empty(size: u32) -> ShadowMap {
        ShadowMap { size, depth: vec![f32::INFINITY; (size * size) as usize] }
    }

    /// The depth at texel (x, y), clamped to the edge (GL `CLAMP_TO_EDGE`).
    #[inline]
    pub fn texel(&self, x: i32, y: i32) -> f32 {
        let m = self.size as i32 - 1;
        self.depth[(y.clamp(0, m) * self.size as i32 + x.clamp(0, m)) as usize]
    }
}
