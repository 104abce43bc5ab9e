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
    for &index in list {
        let t = &triangles[index as usize];
        match offsets.len() {
            1 => raster_spans(vis, x0, y0, t, index),
            4 => raster_samples::<4>(vis, x0, y0, t, index, offsets),
            8 => raster_samples::<8>(vis, x0, y0, t, index, offsets),
            16 => raster_samples::<16>(vis, x0, y0, t, index, offsets),
            _ => raster_per_sample(vis, x0, y0, t, index, offsets),
        }
    }
}

/// The reference kernel: the per-sample coverage test and the plane at each
/// sample. Any pattern size; the kernels above must match it bit for bit.
fn raster_per_sample(vis: &mut VisBuffer, x0: u32, y0: u32, t: &RasterTriangle, index: u32, offsets: &[(i8, i8)]) {
    let (tw, th) = (vis.width, vis.height);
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

/// Lanes of the depth-test loops: written over fixed chunks so they vectorise.
const LANES: usize = 8;
const LANE_OFFSET: [f64; LANES] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];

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
        depth_test_span(&mut vis.depth[a..=b], &mut vis.id[a..=b], first as f64 + 0.5, za, zy, index);
    });
}

/// The less-or-equal depth test of the plane `za·x + zy` at pixel centres
/// `x, x+1, ...` against a run of one-sample slots. `x + k` is exact in f64,
/// so every lane computes the same bits as the per-pixel expression.
#[inline(always)]
fn depth_test_span(depth: &mut [f32], id: &mut [u32], x: f64, za: f64, zy: f64, index: u32) {
    let mut depth_chunks = depth.chunks_exact_mut(LANES);
    let mut id_chunks = id.chunks_exact_mut(LANES);
    let mut xb = x;
    for (d, i) in (&mut depth_chunks).zip(&mut id_chunks) {
        for j in 0..LANES {
            let z = (za * (xb + LANE_OFFSET[j]) + zy).clamp(0.0, 1.0) as f32;
            let pass = z <= d[j];
            d[j] = if pass { z } else { d[j] };
            i[j] = if pass { index } else { i[j] };
        }
        xb += LANES as f64;
    }
    for (j, (d, i)) in depth_chunks.into_remainder().iter_mut().zip(id_chunks.into_remainder()).enumerate() {
        let z = (za * (xb + LANE_OFFSET[j]) + zy).clamp(0.0, 1.0) as f32;
        if z <= *d {
            *d = z;
            *i = index;
        }
    }
}

/// The MSAA kernel: [`for_each_covered_block`]'s fully covered runs get a
/// depth test over every sample with no edge tests, partly covered blocks the
/// per-sample test. Depth is the plane at each sample, `za·sx + zb·sy + zc`,
/// evaluated exactly as the per-sample form does.
fn raster_samples<const S: usize>(
    vis: &mut VisBuffer,
    x0: u32,
    y0: u32,
    t: &RasterTriangle,
    index: u32,
    offsets: &[(i8, i8)],
) {
    let tw = vis.width;
    let [za, zb, zc] = t.depth_plane;
    let ox: [f64; S] = std::array::from_fn(|s| offsets[s].0 as f64 / 16.0);
    let oy: [f64; S] = std::array::from_fn(|s| offsets[s].1 as f64 / 16.0);
    let region = (x0, y0, tw, vis.height);
    for_each_covered_block(
        t,
        region,
        offsets,
        vis,
        |vis, py, first, last| {
            let cy = py as f64 + 0.5;
            let zy: [f64; S] = std::array::from_fn(|s| zb * (cy + oy[s]));
            let row = ((py - y0) * tw) as usize;
            let (a, b) = ((row + (first - x0) as usize) * S, (row + (last - x0) as usize + 1) * S);
            let (depth, ids) = (&mut vis.depth[a..b], &mut vis.id[a..b]);
            for (k, (d, i)) in depth.chunks_exact_mut(S).zip(ids.chunks_exact_mut(S)).enumerate() {
                let cx = (first + k as u32) as f64 + 0.5;
                for s in 0..S {
                    let z = (za * (cx + ox[s]) + zy[s] + zc).clamp(0.0, 1.0) as f32;
                    let pass = z <= d[s];
                    d[s] = if pass { z } else { d[s] };
                    i[s] = if pass { index } else { i[s] };
                }
            }
        },
        |vis, px, py, s| {
            let sx = px as f64 + 0.5 + ox[s];
            let sy = py as f64 + 0.5 + oy[s];
            let z = (za * sx + zb * sy + zc).clamp(0.0, 1.0) as f32;
            let slot = ((py - y0) * tw + (px - x0)) as usize * S + s;
            if z <= vis.depth[slot] {
                vis.depth[slot] = z;
                vis.id[slot] = index;
            }
        },
    );
}

/// Pixels per side of the blocks [`for_each_covered_block`] classifies.
pub const BLOCK: i32 = 8;

/// The same coverage as [`for_each_covered_sample`], found hierarchically: the
/// region's part of the bounding box is cut into [`BLOCK`]² blocks and each
/// edge is bounded over a block's samples from its corners (edge functions are
/// linear, so the extremes are at corners, plus the extreme sample offsets).
/// A block outside an edge is skipped; a block inside all three calls
/// `full(state, y, first_x, last_x)` per row (every sample of those pixels
/// covered); any other block runs the per-sample test, calling
/// `covered(state, x, y, sample)`.
/// All in exact integer arithmetic, so the samples reported are exactly those
/// of [`for_each_covered_sample`] (checked by a test), each once.
#[inline(always)]
pub fn for_each_covered_block<C>(
    t: &RasterTriangle,
    region: (u32, u32, u32, u32),
    offsets: &[(i8, i8)],
    state: &mut C,
    full: impl Fn(&mut C, u32, u32, u32),
    covered: impl Fn(&mut C, u32, u32, usize),
) {
    let Some((min_x, max_x, min_y, max_y)) = clip_bounds(t, region) else { return };
    let edges = [t.edge(0), t.edge(1), t.edge(2)];
    let mut sample_de = [[0i64; 3]; 16];
    let (mut lo_de, mut hi_de) = ([i64::MAX; 3], [i64::MIN; 3]);
    for (s, &(ox, oy)) in offsets.iter().enumerate() {
        for k in 0..3 {
            let (a, b, _, _) = edges[k];
            let d = a * (ox as i64 * SUBPIXEL_ONE / 16) + b * (oy as i64 * SUBPIXEL_ONE / 16);
            sample_de[s][k] = d;
            lo_de[k] = lo_de[k].min(d);
            hi_de[k] = hi_de[k].max(d);
        }
    }
    let sample_de = &sample_de[..offsets.len()];
    let half = SUBPIXEL_ONE / 2;
    // The edge function at pixel (px, py)'s centre.
    let at = |k: usize, px: i32, py: i32| {
        let (a, b, c, bias) = edges[k];
        a * (px as i64 * SUBPIXEL_ONE + half) + b * (py as i64 * SUBPIXEL_ONE + half) + c + bias
    };
    let step = [edges[0].0 * SUBPIXEL_ONE, edges[1].0 * SUBPIXEL_ONE, edges[2].0 * SUBPIXEL_ONE];
    let mut by0 = min_y;
    while by0 <= max_y {
        let by1 = (by0 + BLOCK - 1).min(max_y);
        let mut bx0 = min_x;
        while bx0 <= max_x {
            let bx1 = (bx0 + BLOCK - 1).min(max_x);
            let (mut inside, mut outside) = (true, false);
            for k in 0..3 {
                let (a, b, _, _) = edges[k];
                // The corner where the edge function is least, and the one where it is greatest.
                let (lx, hx) = if a >= 0 { (bx0, bx1) } else { (bx1, bx0) };
                let (ly, hy) = if b >= 0 { (by0, by1) } else { (by1, by0) };
                inside &= at(k, lx, ly) + lo_de[k] >= 0;
                outside |= at(k, hx, hy) + hi_de[k] < 0;
            }
            if outside {
            } else if inside {
                for py in by0..=by1 {
                    full(state, py as u32, bx0 as u32, bx1 as u32);
                }
            } else {
                for py in by0..=by1 {
                    let mut e = [at(0, bx0, py), at(1, bx0, py), at(2, bx0, py)];
                    for px in bx0..=bx1 {
                        for (s, d) in sample_de.iter().enumerate() {
                            if ((e[0] + d[0]) | (e[1] + d[1]) | (e[2] + d[2])) >= 0 {
                                covered(state, px as u32, py as u32, s);
                            }
                        }
                        e[0] += step[0];
                        e[1] += step[1];
                        e[2] += step[2];
                    }
                }
            }
            bx0 = bx1 + 1;
        }
        by0 = by1 + 1;
    }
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

    use crate::test_rng::unit as next;

    /// A random triangle in a `size`² viewport: vertices spread over 1.3× the
    /// screen, small ones (a few pixels) half the time.
    fn random_triangle(state: &mut u64, size: u32) -> Option<RasterTriangle> {
        let viewport = Viewport { width: size, height: size };
        let small = next(state) < 0.5;
        let (cx, cy) = (next(state) * 2.6 - 1.3, next(state) * 2.6 - 1.3);
        let v: [ClipVertex; 3] = std::array::from_fn(|i| {
            let (x, y) = if small {
                (cx + (next(state) - 0.5) * 0.3, cy + (next(state) - 0.5) * 0.3)
            } else {
                (next(state) * 2.6 - 1.3, next(state) * 2.6 - 1.3)
            };
            ClipVertex { clip: Vec4::new(x, y, next(state) - 0.5, 1.0), bary: [Vec3::X, Vec3::Y, Vec3::Z][i] }
        });
        setup_triangle(v, None, 0, [0, 1, 2], viewport, |_| true).map(|(t, _)| t)
    }

    #[test]
    fn block_coverage_equals_the_per_sample_test() {
        let mut state = 0x2545_F491_4F6C_DD1D;
        for samples in [1, 4, 16] {
            let offsets = sample_offsets(samples);
            let s = samples as usize;
            for _ in 0..300 {
                let Some(t) = random_triangle(&mut state, 128) else { continue };
                // Whole tiles and an odd region, so blocks are cut by region and box.
                for region in [(0, 0, 64, 64), (64, 64, 64, 64), (64, 0, 64, 64), (13, 29, 61, 37)] {
                    let mut reference = vec![0u8; 128 * 128 * s];
                    for_each_covered_sample(&t, region, offsets, |x, y, k| {
                        reference[(y * 128 + x) as usize * s + k] += 1;
                    });
                    let mut blocks = vec![0u8; 128 * 128 * s];
                    for_each_covered_block(
                        &t,
                        region,
                        offsets,
                        &mut blocks,
                        |blocks, y, first, last| {
                            for x in first..=last {
                                for k in 0..s {
                                    blocks[(y * 128 + x) as usize * s + k] += 1;
                                }
                            }
                        },
                        |blocks, x, y, k| blocks[(y * 128 + x) as usize * s + k] += 1,
                    );
                    assert_eq!(blocks, reference, "{samples} samples, region {region:?}, {t:?}");
                }
            }
        }
    }

    #[test]
    fn msaa_kernels_match_the_per_sample_reference_bit_for_bit() {
        let mut state = 0x9E37_79B9_7F4A_7C15 ^ 0xABCD;
        for samples in [4, 8, 16] {
            let offsets = sample_offsets(samples);
            let triangles: Vec<RasterTriangle> = (0..200).filter_map(|_| random_triangle(&mut state, 128)).collect();
            let list: Vec<u32> = (0..triangles.len() as u32).collect();
            for (x0, y0) in [(0, 0), (64, 0), (0, 64), (64, 64)] {
                let mut fast = VisBuffer::new(64, 64, samples);
                raster_tile(&mut fast, x0, y0, &triangles, &list, offsets);
                let mut reference = VisBuffer::new(64, 64, samples);
                for &index in &list {
                    raster_per_sample(&mut reference, x0, y0, &triangles[index as usize], index, offsets);
                }
                assert_eq!(fast.id, reference.id, "{samples} samples, tile ({x0}, {y0})");
                let bits = |v: &VisBuffer| v.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&fast), bits(&reference), "{samples} samples, tile ({x0}, {y0})");
            }
        }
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
