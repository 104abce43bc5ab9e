//! Raster stage: per tile, coverage by integer edge functions and a depth test
//! into a visibility buffer (depth and triangle id per sample). No shading here:
//! the shade stage later visits each visible pixel once, whatever the overdraw.

use crate::setup::{RasterTriangle, SUBPIXEL_ONE};

/// Id stored where no triangle covers a sample.
pub const NO_TRIANGLE: u32 = u32::MAX;

/// Sample offsets from the pixel centre in 1/16 pixel (Direct3D's standard
/// multisample patterns, which spread samples over distinct rows and columns).
pub fn sample_offsets(samples: u32) -> &'static [(i8, i8)] {
    const S1: [(i8, i8); 1] = [(0, 0)];
    const S4: [(i8, i8); 4] = [(-2, -6), (6, -2), (-6, 2), (2, 6)];
    const S8: [(i8, i8); 8] = [(1, -3), (-1, 3), (5, 1), (-3, -5), (-5, 5), (-7, -1), (3, 7), (7, -7)];
    const S16: [(i8, i8); 16] = [
        (1, 1),
        (-1, -3),
        (-3, 2),
        (4, -1),
        (-5, -2),
        (2, 5),
        (5, 3),
        (3, -5),
        (-2, 6),
        (0, -7),
        (-4, -6),
        (-6, 4),
        (-8, 0),
        (7, -4),
        (6, 7),
        (-7, -8),
    ];
    match samples {
        4 => &S4,
        8 => &S8,
        16 => &S16,
        _ => &S1,
    }
}

/// A tile's visibility buffer: for each pixel (row-major) and sample, the nearest
/// depth so far and the id of the triangle that produced it.
pub struct VisBuffer {
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    pub depth: Vec<f32>,
    pub id: Vec<u32>,
}

impl VisBuffer {
    pub fn new(width: u32, height: u32, samples: u32) -> Self {
        let n = (width * height * samples) as usize;
        VisBuffer { width, height, samples, depth: vec![f32::INFINITY; n], id: vec![NO_TRIANGLE; n] }
    }

    /// Ids of the samples of the pixel at tile-local (x, y).
    #[inline]
    pub fn pixel_ids(&self, x: u32, y: u32) -> &[u32] {
        let s = self.samples as usize;
        let i = (y * self.width + x) as usize * s;
        &self.id[i..i + s]
    }
}

/// Rasterizes the listed triangles into the tile whose top-left pixel is (x0, y0).
/// Triangles are visited in submission order and the depth test is less-or-equal
/// (three.js's `LessEqualDepth`), so of coplanar surfaces the later one shows;
/// either way the result never depends on threads.
pub fn raster_tile(
    vis: &mut VisBuffer,
    x0: u32,
    y0: u32,
    triangles: &[RasterTriangle],
    list: &[u32],
    offsets: &[(i8, i8)],
) {
    let (tw, th) = (vis.width, vis.height);
    for &index in list {
        let t = &triangles[index as usize];
        if offsets.len() == 1 {
            raster_spans(vis, x0, y0, t, index);
            continue;
        }
        let [za, zb, zc] = t.depth_plane;
        for_each_covered_sample(t, (x0, y0, tw, th), offsets, |px, py, s| {
            let (ox, oy) = offsets[s];
            let sx = px as f64 + 0.5 + ox as f64 / 16.0;
            let sy = py as f64 + 0.5 + oy as f64 / 16.0;
            let z = (za * sx + zb * sy + zc).clamp(0.0, 1.0) as f32;
            let slot = (((py - y0) * tw + (px - x0)) * offsets.len() as u32) as usize + s;
            if z <= vis.depth[slot] {
                vis.depth[slot] = z;
                vis.id[slot] = index;
            }
        });
    }
}

/// The one-sample kernel: per row, the covered span is solved exactly from the
/// three integer edge functions (E + k·step ≥ 0 for pixels k), so the inner loop
/// is only the depth test. Same coverage as [`for_each_covered_sample`] with the
/// centre sample (checked by a test), several times faster.
fn raster_spans(vis: &mut VisBuffer, x0: u32, y0: u32, t: &RasterTriangle, index: u32) {
    let tw = vis.width;
    let [za, zb, zc] = t.depth_plane;
    for_each_span(t, (x0, y0, vis.width, vis.height), |py, first, last| {
        let row = ((py - y0) * tw) as usize;
        let (a, b) = (row + (first - x0) as usize, row + (last - x0) as usize);
        let zy = zb * (py as f64 + 0.5) + zc;
        let x = first as f64 + 0.5;
        for (k, (d, id)) in vis.depth[a..=b].iter_mut().zip(&mut vis.id[a..=b]).enumerate() {
            let z = (za * (x + k as f64) + zy).clamp(0.0, 1.0) as f32;
            if z <= *d {
                *d = z;
                *id = index;
            }
        }
    });
}

/// Calls `span(y, first_x, last_x)` for each row of the region (x0, y0, w, h)
/// with the inclusive run of pixel centres the triangle covers under the
/// top-left rule, solved per row from the integer edge functions. Shared by the
/// colour pass's one-sample kernel and the shadow pass's depth-only kernel.
#[inline(always)]
pub fn for_each_span(t: &RasterTriangle, (x0, y0, w, h): (u32, u32, u32, u32), mut span: impl FnMut(u32, u32, u32)) {
    let Some((min_x, max_x, min_y, max_y)) = clip_bounds(t, (x0, y0, w, h)) else { return };
    let edges = [t.edge(0), t.edge(1), t.edge(2)];
    let half = SUBPIXEL_ONE / 2;
    let count = (max_x - min_x) as i64;
    for py in min_y..=max_y {
        let cy = py as i64 * SUBPIXEL_ONE + half;
        let cx = min_x as i64 * SUBPIXEL_ONE + half;
        let (mut lo, mut hi) = (0i64, count);
        for &(a, b, c, bias) in &edges {
            let e = a * cx + b * cy + c + bias;
            let step = a * SUBPIXEL_ONE;
            if step > 0 {
                lo = lo.max(div_ceil(-e, step));
            } else if step < 0 {
                hi = hi.min(e.div_euclid(-step));
            } else if e < 0 {
                hi = -1;
            }
        }
        if lo <= hi {
            span(py as u32, (min_x as i64 + lo) as u32, (min_x as i64 + hi) as u32);
        }
    }
}

/// The triangle's pixel bounding box cut to the region (x0, y0, w, h):
/// (min_x, max_x, min_y, max_y), inclusive, or `None` if they do not meet.
#[inline(always)]
fn clip_bounds(t: &RasterTriangle, (x0, y0, w, h): (u32, u32, u32, u32)) -> Option<(i32, i32, i32, i32)> {
    let min_x = t.min_x.max(x0 as i32);
    let max_x = t.max_x.min((x0 + w) as i32 - 1);
    let min_y = t.min_y.max(y0 as i32);
    let max_y = t.max_y.min((y0 + h) as i32 - 1);
    (min_x <= max_x && min_y <= max_y).then_some((min_x, max_x, min_y, max_y))
}

/// ⌈n / d⌉ for d > 0.
#[inline]
fn div_ceil(n: i64, d: i64) -> i64 {
    -((-n).div_euclid(d))
}

/// Calls `covered(x, y, sample)` for every sample of the region (x0, y0, w, h)
/// that the triangle covers under the top-left fill rule. This is the coverage
/// test itself; `raster_tile` adds the depth test, and tests count with it.
#[inline(always)]
pub fn for_each_covered_sample(
    t: &RasterTriangle,
    (x0, y0, w, h): (u32, u32, u32, u32),
    offsets: &[(i8, i8)],
    mut covered: impl FnMut(u32, u32, usize),
) {
    let Some((min_x, max_x, min_y, max_y)) = clip_bounds(t, (x0, y0, w, h)) else { return };
    let edges = [t.edge(0), t.edge(1), t.edge(2)];
    // Per-sample edge offsets: a sample at (dx, dy)/16 px from the centre.
    let mut sample_de = [[0i64; 3]; 16];
    for (s, &(ox, oy)) in offsets.iter().enumerate() {
        for k in 0..3 {
            let (a, b, _, _) = edges[k];
            sample_de[s][k] = a * (ox as i64 * SUBPIXEL_ONE / 16) + b * (oy as i64 * SUBPIXEL_ONE / 16);
        }
    }
    let half = SUBPIXEL_ONE / 2;
    let step = [edges[0].0 * SUBPIXEL_ONE, edges[1].0 * SUBPIXEL_ONE, edges[2].0 * SUBPIXEL_ONE];
    for py in min_y..=max_y {
        let cy = py as i64 * SUBPIXEL_ONE + half;
        let cx = min_x as i64 * SUBPIXEL_ONE + half;
        let mut e = [0i64; 3];
        for k in 0..3 {
            let (a, b, c, bias) = edges[k];
            e[k] = a * cx + b * cy + c + bias;
        }
        for px in min_x..=max_x {
            for (s, d) in sample_de[..offsets.len()].iter().enumerate() {
                // All three edge values non-negative: the sign bit of their OR is clear.
                if ((e[0] + d[0]) | (e[1] + d[1]) | (e[2] + d[2])) >= 0 {
                    covered(px as u32, py as u32, s);
                }
            }
            e[0] += step[0];
            e[1] += step[1];
            e[2] += step[2];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::ClipVertex;
    use crate::setup::{Viewport, setup_triangle};
    use glam::{Vec3, Vec4};

    /// A tiny deterministic generator (xorshift), so the test needs no crate.
    fn next(state: &mut u64) -> f32 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 40) as f32 / (1u64 << 24) as f32
    }

    #[test]
    fn span_kernel_matches_the_per_sample_coverage_test() {
        let viewport = Viewport { width: 64, height: 64 };
        let mut state = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..400 {
            let v: [ClipVertex; 3] = std::array::from_fn(|i| ClipVertex {
                clip: Vec4::new(
                    next(&mut state) * 2.6 - 1.3,
                    next(&mut state) * 2.6 - 1.3,
                    next(&mut state) - 0.5,
                    1.0,
                ),
                bary: [Vec3::X, Vec3::Y, Vec3::Z][i],
            });
            let Some((t, _)) = setup_triangle(v, None, 0, [0, 1, 2], viewport, |_| true) else { continue };
            let mut fast = VisBuffer::new(64, 64, 1);
            raster_tile(&mut fast, 0, 0, std::slice::from_ref(&t), &[0], sample_offsets(1));
            let mut reference = vec![false; 64 * 64];
            for_each_covered_sample(&t, (0, 0, 64, 64), sample_offsets(1), |x, y, _| {
                reference[(y * 64 + x) as usize] = true;
            });
            for (i, &covered) in reference.iter().enumerate() {
                assert_eq!(fast.id[i] == 0, covered, "pixel {i} of {t:?}");
            }
            // Depth is the plane at the pixel centre.
            for (i, &d) in fast.depth.iter().enumerate() {
                if reference[i] {
                    let (x, y) = ((i % 64) as f64 + 0.5, (i / 64) as f64 + 0.5);
                    let [a, b, c] = t.depth_plane;
                    assert_eq!(d, (a * x + b * y + c).clamp(0.0, 1.0) as f32);
                }
            }
        }
    }
}
