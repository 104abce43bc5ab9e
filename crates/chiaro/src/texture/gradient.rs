//! A filtered scalar (the red channel) together with its analytic uv gradient,
//! for bump mapping: dH/dx = ∇H · ∂uv/∂x with the exact per-pixel uv
//! derivatives, instead of three.js's forward differences of three texture
//! reads (which go blocky when magnified).
//!
//! Bilinear: the gradient of the bilinear patch (continuous value, gradient
//! jumps at texel boundaries). Bicubic: the uniform cubic B-spline through the
//! 4x4 texels around the point (C² value, so the gradient, and with it the
//! shading, is smooth across texels; it reproduces linear ramps exactly).

use glam::{Vec2, Vec3};

use super::mip::MipLevel;
use super::{Sampler, Texture, TextureMap, sanitize_uv};

/// How a bump map's height field is reconstructed between texels
/// (material key `bump_filter`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "snake_case"))]
pub enum BumpFilter {
    /// Bilinear patch: continuous height, gradient steps at texel edges
    /// (the default).
    #[default]
    Bilinear,
    /// Uniform cubic B-spline over 4x4 texels: smooth height and gradient,
    /// so magnified bumps shade without texel-sized facets.
    Bicubic,
}

/// Value and derivatives along the level's texel axes (s right, t up).
#[inline]
fn bilinear_red(level: &MipLevel, uv: Vec2, sampler: &Sampler) -> Vec3 {
    let s = uv.x * level.width as f32 - 0.5;
    let t = uv.y * level.height as f32 - 0.5;
    let (s0, t0) = (s.floor(), t.floor());
    let (a, b) = (s - s0, t - t0);
    let (i, j) = (s0 as i64, t0 as i64);
    let h = |di: i64, dj: i64| level.at(level.column(i + di, sampler.wrap_s), level.row(j + dj, sampler.wrap_t)).x;
    let (h00, h10, h01, h11) = (h(0, 0), h(1, 0), h(0, 1), h(1, 1));
    let bottom = h00 + (h10 - h00) * a;
    let top = h01 + (h11 - h01) * a;
    let value = bottom + (top - bottom) * b;
    let ds = (h10 - h00) * (1.0 - b) + (h11 - h01) * b;
    let dt = top - bottom;
    Vec3::new(value, ds, dt)
}

/// Uniform cubic B-spline weights for fraction `a`, and their derivatives.
#[inline]
fn bspline(a: f32) -> ([f32; 4], [f32; 4]) {
    let (a2, a3) = (a * a, a * a * a);
    let m = 1.0 - a;
    let w =
        [m * m * m / 6.0, (3.0 * a3 - 6.0 * a2 + 4.0) / 6.0, (-3.0 * a3 + 3.0 * a2 + 3.0 * a + 1.0) / 6.0, a3 / 6.0];
    let d = [-m * m / 2.0, (3.0 * a2 - 4.0 * a) / 2.0, (-3.0 * a2 + 2.0 * a + 1.0) / 2.0, a2 / 2.0];
    (w, d)
}

#[inline]
fn bicubic_red(level: &MipLevel, uv: Vec2, sampler: &Sampler) -> Vec3 {
    let s = uv.x * level.width as f32 - 0.5;
    let t = uv.y * level.height as f32 - 0.5;
    let (s0, t0) = (s.floor(), t.floor());
    let (ws, ds) = bspline(s - s0);
    let (wt, dt) = bspline(t - t0);
    let (i, j) = (s0 as i64 - 1, t0 as i64 - 1);
    let mut out = Vec3::ZERO;
    for (dj, (&wtj, &dtj)) in wt.iter().zip(&dt).enumerate() {
        let row = level.row(j + dj as i64, sampler.wrap_t);
        let (mut v, mut d) = (0.0, 0.0);
        for (di, (&wsi, &dsi)) in ws.iter().zip(&ds).enumerate() {
            let h = level.at(level.column(i + di as i64, sampler.wrap_s), row).x;
            v += wsi * h;
            d += dsi * h;
        }
        out += Vec3::new(v * wtj, d * wtj, v * dtj);
    }
    out
}

impl Texture {
    /// The red channel at `uv` and its gradient with respect to uv, filtered
    /// by `filter` within a level and blended linearly between the two mip
    /// levels the footprint (`duv_dx`, `duv_dy`) selects, as trilinear does.
    pub fn red_with_gradient(
        &self,
        sampler: &Sampler,
        filter: BumpFilter,
        uv: Vec2,
        duv_dx: Vec2,
        duv_dy: Vec2,
    ) -> (f32, Vec2) {
        let uv = sanitize_uv(uv);
        let lambda = self.lod(duv_dx, duv_dy);
        let at_level = |index: usize| {
            let level = &self.levels[index];
            let r = match filter {
                BumpFilter::Bilinear => bilinear_red(level, uv, sampler),
                BumpFilter::Bicubic => bicubic_red(level, uv, sampler),
            };
            // Texel-axis derivatives to uv: s = u W - 1/2, t = v H - 1/2.
            (r.x, Vec2::new(r.y * level.width as f32, r.z * level.height as f32))
        };
        let last = self.levels.len() - 1;
        if lambda.is_nan() || lambda <= 0.0 {
            return at_level(0);
        }
        if lambda >= last as f32 {
            return at_level(last);
        }
        let d = lambda.floor();
        let f = lambda - d;
        let (v0, g0) = at_level(d as usize);
        if f == 0.0 {
            return (v0, g0);
        }
        let (v1, g1) = at_level(d as usize + 1);
        (v0 + (v1 - v0) * f, g0.lerp(g1, f))
    }
}

impl TextureMap {
    /// The red channel at mesh uv and its screen derivatives (dH/dx, dH/dy),
    /// through this map's uv transform (chain rule).
    pub fn red_with_screen_derivatives(
        &self,
        filter: BumpFilter,
        uv: Vec2,
        duv_dx: Vec2,
        duv_dy: Vec2,
    ) -> (f32, f32, f32) {
        let (uv, dx, dy) = if self.transform.is_identity() {
            (uv, duv_dx, duv_dy)
        } else {
            let m = self.transform.matrix();
            (m.transform_point2(uv), m.transform_vector2(duv_dx), m.transform_vector2(duv_dy))
        };
        let (h, grad) = self.texture.red_with_gradient(&self.sampler, filter, uv, dx, dy);
        (h, grad.dot(dx), grad.dot(dy))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::Wrap;
    use glam::Vec4;

    /// A 16x16 texture whose red channel is f(column, row-from-bottom).
    fn texture(f: impl Fn(f32, f32) -> f32) -> Texture {
        let n = 16;
        let texels = (0..n * n)
            .map(|k| {
                let (x, y) = ((k % n) as f32, (n - 1 - k / n) as f32);
                Vec4::new(f(x, y), 0.0, 0.0, 1.0)
            })
            .collect();
        Texture::from_linear_rgba(n as u32, n as u32, texels).unwrap()
    }

    #[test]
    fn ramp_gradient_is_exact_for_both_filters() {
        // Red = texel column / 16 grows by 1/16 per texel = 1 per unit u.
        let t = texture(|x, _| x / 16.0);
        let s = Sampler::default().with_wrap(Wrap::Clamp);
        for filter in [BumpFilter::Bilinear, BumpFilter::Bicubic] {
            for u in [0.3f32, 0.41, 0.5, 0.66] {
                let (h, g) = t.red_with_gradient(&s, filter, Vec2::new(u, 0.5), Vec2::ZERO, Vec2::ZERO);
                assert!((h - (u * 16.0 - 0.5) / 16.0).abs() < 1e-5, "{filter:?} {h}");
                assert!((g - Vec2::new(1.0, 0.0)).length() < 1e-4, "{filter:?} {g}");
            }
        }
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let t = texture(|x, y| ((x * 0.7).sin() + (y * 0.4).cos()) * 0.5 + 0.5);
        let s = Sampler::default();
        let e = 1e-3;
        for filter in [BumpFilter::Bilinear, BumpFilter::Bicubic] {
            for uv in [Vec2::new(0.33, 0.52), Vec2::new(0.61, 0.27)] {
                let f = |p: Vec2| t.red_with_gradient(&s, filter, p, Vec2::ZERO, Vec2::ZERO).0;
                let (_, g) = t.red_with_gradient(&s, filter, uv, Vec2::ZERO, Vec2::ZERO);
                let fd = Vec2::new(
                    (f(uv + Vec2::X * e) - f(uv - Vec2::X * e)) / (2.0 * e),
                    (f(uv + Vec2::Y * e) - f(uv - Vec2::Y * e)) / (2.0 * e),
                );
                assert!((g - fd).length() < 0.02 * fd.length().max(1.0), "{filter:?} {g} {fd}");
            }
        }
    }
}
