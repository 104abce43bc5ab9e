//! A grayscale height map to a tangent-space normal map: central differences
//! of height per texel, scaled by `strength`, give the slope; the normal is
//! normalize(-S ∂h/∂u, -S ∂h/∂v, 1) with u to the right and v up the image
//! (OpenGL convention; `GreenAxis::Down` writes DirectX maps).
//!
//! Borders: with `wrap` the neighbours come from the opposite edge (for
//! tiling textures); without, a one-sided difference is used, so a ramp
//! stays a ramp up to the edge.

use glam::Vec3;

/// Which way green points in the written map.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GreenAxis {
    /// +v is +green (OpenGL, three.js, glTF, Blender).
    #[default]
    Up,
    /// +v is -green (DirectX, Unreal).
    Down,
}

/// Options for [`height_to_normal`]; `Default` is strength 1, no wrap,
/// green up (OpenGL).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeightToNormal {
    /// Slope multiplier: heights are in [0, 1] and one texel is one unit.
    pub strength: f32,
    /// Take border neighbours from the opposite edge (tiling textures);
    /// `false` uses one-sided differences at the borders.
    pub wrap: bool,
    /// Which way the written map's green channel points.
    pub green: GreenAxis,
}

impl Default for HeightToNormal {
    fn default() -> Self {
        HeightToNormal { strength: 1.0, wrap: false, green: GreenAxis::Up }
    }
}

/// Unit normals, row 0 at the top, from heights in [0, 1] (row 0 at the top).
pub fn height_to_normal(width: usize, height: usize, heights: &[f32], options: HeightToNormal) -> Vec<Vec3> {
    assert_eq!(heights.len(), width * height, "height buffer size");
    let h = |x: usize, y: usize| heights[y * width + x];
    // The difference quotient along one axis at index i of n, or 0 for n = 1.
    let neighbours = |i: usize, n: usize| -> Option<(usize, usize, f32)> {
        if n == 1 {
            return None;
        }
        if options.wrap {
            return Some(((i + n - 1) % n, (i + 1) % n, 2.0));
        }
        let lo = i.saturating_sub(1);
        let hi = (i + 1).min(n - 1);
        Some((lo, hi, (hi - lo) as f32))
    };
    let mut out = Vec::with_capacity(width * height);
    for y in 0..height {
        for x in 0..width {
            let du = neighbours(x, width).map_or(0.0, |(a, b, d)| (h(b, y) - h(a, y)) / d);
            // Rows run down the image, v up: ∂h/∂v = (h(row above) - h(row below)) / d.
            let dv = neighbours(y, height).map_or(0.0, |(a, b, d)| (h(x, a) - h(x, b)) / d);
            let mut n = Vec3::new(-options.strength * du, -options.strength * dv, 1.0).normalize();
            if options.green == GreenAxis::Down {
                n.y = -n.y;
            }
            out.push(n);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shade::normal_map::encode8;

    #[test]
    fn flat_is_straight_up() {
        let n = height_to_normal(4, 3, &[0.5; 12], HeightToNormal::default());
        assert!(n.iter().all(|&n| encode8(n) == [128, 128, 255]));
    }

    #[test]
    fn ramp_gives_constant_slope_and_wrap_changes_borders() {
        // Height rises 0.1 per texel to the right.
        let (w, h) = (8, 4);
        let heights: Vec<f32> = (0..w * h).map(|k| (k % w) as f32 * 0.1).collect();
        let opts = HeightToNormal { strength: 2.0, ..Default::default() };
        let n = height_to_normal(w, h, &heights, opts);
        let expect = Vec3::new(-0.2, 0.0, 1.0).normalize();
        assert!(n.iter().all(|&n| (n - expect).length() < 1e-6));
        let wrapped = height_to_normal(w, h, &heights, HeightToNormal { wrap: true, ..opts });
        assert!((wrapped[3] - expect).length() < 1e-6, "interior unchanged");
        assert!(wrapped[0].x > 0.0 && wrapped[w - 1].x > 0.0, "the wrap-around drop faces +u");
        // v up: a height rising towards the top row leans the normal to -v (green < 128).
        let up: Vec<f32> = (0..w * h).map(|k| (h - 1 - k / w) as f32 * 0.1).collect();
        let n = height_to_normal(w, h, &up, HeightToNormal::default());
        assert!(n[w + 1].y < 0.0 && n[w + 1].x.abs() < 1e-6);
        let dx = height_to_normal(w, h, &up, HeightToNormal { green: GreenAxis::Down, ..Default::default() });
        assert!((dx[w + 1].y + n[w + 1].y).abs() < 1e-6);
    }
}
