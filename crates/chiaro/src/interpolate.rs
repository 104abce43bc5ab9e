//! Attribute interpolation at a pixel, with exact screen derivatives.
//!
//! The setup stage gives three planes e_i(x, y); the weight of vertex i is
//! b_i = e_i / S with S = Σ e_j. In perspective mode e_i = λ_i / w_i (λ the
//! screen barycentrics), which is the lecture's u* = Σ λ_i u_i/z_i / Σ λ_i/z_i;
//! in affine mode S = 1 and b_i = λ_i. Derivatives follow from the quotient rule:
//! ∂b_i/∂x = (∂e_i/∂x − b_i ∂S/∂x) / S — exact per pixel, not 2x2 differences.

use std::ops::{Add, Mul};

/// Barycentric weights of a triangle's three vertices at a pixel, and their
/// derivatives along screen x and y.
#[derive(Clone, Copy, Debug)]
pub struct Bary {
    pub w: [f32; 3],
    pub dx: [f32; 3],
    pub dy: [f32; 3],
}

/// Evaluates the interpolation planes at pixel-space point (x, y).
#[inline]
pub fn barycentrics(planes: &[[f64; 3]; 3], x: f64, y: f64) -> Bary {
    let e = [
        planes[0][0] * x + planes[0][1] * y + planes[0][2],
        planes[1][0] * x + planes[1][1] * y + planes[1][2],
        planes[2][0] * x + planes[2][1] * y + planes[2][2],
    ];
    let s = e[0] + e[1] + e[2];
    let sx = planes[0][0] + planes[1][0] + planes[2][0];
    let sy = planes[0][1] + planes[1][1] + planes[2][1];
    let inv = 1.0 / s;
    let mut bary = Bary { w: [0.0; 3], dx: [0.0; 3], dy: [0.0; 3] };
    for i in 0..3 {
        let b = e[i] * inv;
        bary.w[i] = b as f32;
        bary.dx[i] = ((planes[i][0] - b * sx) * inv) as f32;
        bary.dy[i] = ((planes[i][1] - b * sy) * inv) as f32;
    }
    bary
}

/// Σ w_i v_i.
#[inline]
pub fn lerp3<T: Copy + Mul<f32, Output = T> + Add<Output = T>>(w: &[f32; 3], v: [T; 3]) -> T {
    v[0] * w[0] + v[1] * w[1] + v[2] * w[2]
}

impl Bary {
    /// An attribute's value and its screen derivatives (d/dx, d/dy).
    #[inline]
    pub fn interpolate<T: Copy + Mul<f32, Output = T> + Add<Output = T>>(&self, v: [T; 3]) -> (T, T, T) {
        (lerp3(&self.w, v), lerp3(&self.dx, v), lerp3(&self.dy, v))
    }
}
