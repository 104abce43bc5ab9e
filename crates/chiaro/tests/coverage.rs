//! Watertightness and the top-left fill rule: meshes that tile the screen
//! cover every sample exactly once, through the real setup and coverage code.

mod common;

use chiaro::geometry::ClipVertex;
use chiaro::raster::{for_each_covered_sample, sample_offsets};
use chiaro::setup::{RasterTriangle, Viewport, setup_triangle};
use common::Rng;
use glam::{Vec3, Vec4};

/// Sets up a triangle given in pixel coordinates (y down) as the pipeline would.
fn tri(viewport: Viewport, p: [(f64, f64); 3]) -> Option<RasterTriangle> {
    let corners = [Vec3::X, Vec3::Y, Vec3::Z];
    let sub: [ClipVertex; 3] = std::array::from_fn(|i| {
        let (nx, ny) = common::pixel_ndc(viewport.width, viewport.height, p[i].0, p[i].1);
        ClipVertex { clip: Vec4::new(nx as f32, ny as f32, 0.5, 1.0), bary: corners[i] }
    });
    setup_triangle(sub, None, 0, [0, 1, 2], viewport, |_| true).map(|(r, _)| r)
}

/// Per-sample coverage counts, accumulated over 16x16 regions (as tiles do).
fn counts(viewport: Viewport, tris: &[RasterTriangle], samples: u32) -> Vec<u32> {
    let offsets = sample_offsets(samples);
    assert_eq!(offsets.len(), samples as usize);
    let (w, h) = (viewport.width, viewport.height);
    let mut count = vec![0u32; (w * h * samples) as usize];
    for y0 in (0..h).step_by(16) {
        for x0 in (0..w).step_by(16) {
            let region = (x0, y0, 16.min(w - x0), 16.min(h - y0));
            for t in tris {
                for_each_covered_sample(t, region, offsets, |x, y, s| {
                    assert!(x >= region.0 && x < region.0 + region.2 && y >= region.1 && y < region.1 + region.3);
                    count[((y * w + x) * samples) as usize + s] += 1;
                });
            }
        }
    }
    count
}

fn assert_exactly_once(viewport: Viewport, tris: &[RasterTriangle], what: &str) {
    for samples in [1, 4, 16] {
        let c = counts(viewport, tris, samples);
        let bad: Vec<_> = c.iter().enumerate().filter(|(_, n)| **n != 1).take(5).collect();
        assert!(
            bad.is_empty(),
            "{what}, {samples} samples: samples covered != 1 time (index, count): {bad:?}, pixel {:?}",
            bad.first().map(|(i, _)| {
                let p = *i as u32 / samples;
                (p % viewport.width, p / viewport.width)
            })
        );
    }
}

/// Points around the screen border, counter-clockwise, including the corners,
/// points level with pixel centres and arbitrary sub-pixel ones.
fn border_points(w: f64, h: f64, rng: &mut Rng) -> Vec<(f64, f64)> {
    let mut pts = vec![(0.0, 0.0)];
    // Left edge going down, bottom going right, right going up, top going left.
    let along = |n: usize, rng: &mut Rng| {
        let mut t: Vec<f64> = (0..n).map(|_| rng.unit()).collect();
        t.sort_by(f64::total_cmp);
        t
    };
    for t in along(6, rng) {
        pts.push((0.0, t * h));
    }
    pts.push((0.0, 20.5));
    pts.push((0.0, h));
    for t in along(6, rng) {
        pts.push((t * w, h));
    }
    pts.push((w, h));
    for t in along(6, rng) {
        pts.push((w, h - t * h));
    }
    pts.push((w, 0.0));
    for t in along(6, rng) {
        pts.push((w - t * w, 0.0));
    }
    // Order each side monotonically (the sides were filled in order; sort within).
    let mut sides: [Vec<(f64, f64)>; 4] = Default::default();
    for p in pts {
        let k = if p.0 == 0.0 && p.1 < h {
            0
        } else if p.1 == h && p.0 < w {
            1
        } else if p.0 == w && p.1 > 0.0 {
            2
        } else {
            3
        };
        sides[k].push(p);
    }
    sides[0].sort_by(|a, b| a.1.total_cmp(&b.1));
    sides[1].sort_by(|a, b| a.0.total_cmp(&b.0));
    sides[2].sort_by(|a, b| b.1.total_cmp(&a.1));
    sides[3].sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut out: Vec<(f64, f64)> = sides.concat();
    out.dedup();
    out
}

#[test]
fn fans_tile_the_screen_exactly_once() {
    let viewport = Viewport { width: 64, height: 48 };
    let (w, h) = (64.0, 48.0);
    let mut rng = Rng::new(1);
    // A centre at an exact pixel centre: spokes to (0, 20.5) are horizontal
    // through pixel centres, to (32.5, 0) / (32.5, 48) vertical, to (12.5, 0)
    // diagonal through pixel centres.
    let mut centres = vec![(32.5, 20.5), (20.3, 31.77), (40.0, 24.0), (7.0 + 1.0 / 256.0, 3.5)];
    for _ in 0..3 {
        centres.push((1.0 + rng.unit() * 62.0, 1.0 + rng.unit() * 46.0));
    }
    for (ci, &c) in centres.iter().enumerate() {
        let mut pts = border_points(w, h, &mut rng);
        // Extra spokes through pixel centres along rows, columns and diagonals.
        for extra in [(0.0, c.1), (c.0, 0.0), (c.0, h), (w, c.1), (c.0 - c.1.min(c.0), c.1 - c.1.min(c.0))] {
            pts.push(extra);
        }
        // Re-sort the border by angle around the centre so the fan is simple.
        pts.sort_by(|a, b| (a.1 - c.1).atan2(a.0 - c.0).total_cmp(&(b.1 - c.1).atan2(b.0 - c.0)));
        pts.dedup();
        let tris: Vec<RasterTriangle> =
            (0..pts.len()).filter_map(|i| tri(viewport, [c, pts[i], pts[(i + 1) % pts.len()]])).collect();
        assert!(tris.len() >= 28);
        assert_exactly_once(viewport, &tris, &format!("fan {ci} around {c:?}"));
    }
}

#[test]
fn jittered_grid_tiles_the_screen_exactly_once() {
    // A size that is not a multiple of any tile size.
    let viewport = Viewport { width: 97, height: 61 };
    let (w, h) = (97.0, 61.0);
    for seed in 0..4u64 {
        let mut rng = Rng::new(100 + seed);
        let (nx, ny) = (9usize, 7usize);
        let mut grid = vec![(0.0f64, 0.0f64); (nx + 1) * (ny + 1)];
        for j in 0..=ny {
            for i in 0..=nx {
                let mut x = i as f64 * w / nx as f64;
                let mut y = j as f64 * h / ny as f64;
                // Jitter interior coordinates; keep border vertices on the border.
                if i > 0 && i < nx {
                    x += (rng.unit() - 0.5) * 0.5 * w / nx as f64;
                }
                if j > 0 && j < ny {
                    y += (rng.unit() - 0.5) * 0.5 * h / ny as f64;
                }
                // Some vertices at exact pixel centres, some at 1/256 sub-pixel steps.
                match rng.next_u64() % 4 {
                    0 if i > 0 && i < nx && j > 0 && j < ny => {
                        x = x.floor() + 0.5;
                        y = y.floor() + 0.5;
                    }
                    1 => {
                        x = (x * 256.0).round() / 256.0;
                        y = (y * 256.0).round() / 256.0;
                    }
                    _ => {}
                }
                grid[j * (nx + 1) + i] = (x, y);
            }
        }
        let mut tris = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let a = grid[j * (nx + 1) + i];
                let b = grid[j * (nx + 1) + i + 1];
                let c = grid[(j + 1) * (nx + 1) + i + 1];
                let d = grid[(j + 1) * (nx + 1) + i];
                // Alternate the diagonal and the winding (both faces are kept).
                let pair = if (i + j) % 2 == 0 { [[a, b, c], [a, c, d]] } else { [[a, b, d], [d, c, b]] };
                // The input must be a valid tiling: both halves of the cell have
                // the orientation of their vertex order (no fold-over).
                let area =
                    |t: [(f64, f64); 3]| (t[1].0 - t[0].0) * (t[2].1 - t[0].1) - (t[1].1 - t[0].1) * (t[2].0 - t[0].0);
                let want = if (i + j) % 2 == 0 { [1.0, 1.0] } else { [1.0, -1.0] };
                for (t, sign) in pair.iter().zip(want) {
                    assert!(area(*t) * sign > 0.0, "test grid folds over at cell ({i},{j})");
                }
                tris.extend(pair.into_iter().filter_map(|p| tri(viewport, p)));
            }
        }
        assert!(tris.len() >= 2 * nx * ny - 2, "degenerate triangles in the grid");
        assert_exactly_once(viewport, &tris, &format!("grid seed {seed}"));
    }
}

/// Which of two triangles covers each listed pixel centre (0, 1 or both = 2).
fn owner(viewport: Viewport, a: RasterTriangle, b: RasterTriangle, pixels: &[(u32, u32)]) -> Vec<u8> {
    let offsets = sample_offsets(1);
    let region = (0, 0, viewport.width, viewport.height);
    let mut hit = vec![[false; 2]; (viewport.width * viewport.height) as usize];
    for (k, t) in [a, b].iter().enumerate() {
        for_each_covered_sample(t, region, offsets, |x, y, _| hit[(y * viewport.width + x) as usize][k] = true);
    }
    pixels
        .iter()
        .map(|&(x, y)| match hit[(y * viewport.width + x) as usize] {
            [true, false] => 0,
            [false, true] => 1,
            [true, true] => 2,
            [false, false] => 3,
        })
        .collect()
}

/// A pixel centre exactly on an edge shared by two triangles belongs to exactly
/// one of them, and the top-left rule says which: a horizontal edge goes to the
/// triangle below it (it is that triangle's top edge), any other edge to the
/// triangle on its right (its left edge).
#[test]
fn shared_edges_through_pixel_centres_follow_top_left_rule() {
    let viewport = Viewport { width: 64, height: 64 };
    // Horizontal edge y = 20.5 from x = 5.5 to 50.5.
    let (p, q) = ((5.5, 20.5), (50.5, 20.5));
    let above = tri(viewport, [p, q, (30.0, 2.0)]).unwrap();
    let below = tri(viewport, [q, p, (30.0, 40.0)]).unwrap();
    let pixels: Vec<(u32, u32)> = (6..50).map(|x| (x, 20)).collect();
    assert!(owner(viewport, above, below, &pixels).iter().all(|&o| o == 1), "horizontal edge -> triangle below");

    // Vertical edge x = 30.5 from y = 3.5 to 60.5.
    let (p, q) = ((30.5, 3.5), (30.5, 60.5));
    let left = tri(viewport, [p, q, (2.0, 30.0)]).unwrap();
    let right = tri(viewport, [q, p, (60.0, 30.0)]).unwrap();
    let pixels: Vec<(u32, u32)> = (4..60).map(|y| (30, y)).collect();
    assert!(owner(viewport, left, right, &pixels).iter().all(|&o| o == 1), "vertical edge -> triangle on the right");

    // Diagonals through pixel centres: slope +1 and slope -1 (and a steep 2:1).
    for (p, q, step) in [
        ((4.5, 4.5), (58.5, 58.5), (1u32, 1i32)),
        ((4.5, 58.5), (58.5, 4.5), (1, -1)),
        ((10.5, 2.5), (36.5, 54.5), (1, 2)),
    ] {
        let mid = ((p.0 + q.0) / 2.0, (p.1 + q.1) / 2.0);
        // Offset perpendicular to the edge, to the right (+x side) and left.
        let (dx, dy): (f64, f64) = (q.0 - p.0, q.1 - p.1);
        let len = (dx * dx + dy * dy).sqrt();
        // The perpendicular with positive x: points to the right of the (non-horizontal) edge.
        let (mut nx, mut ny) = (dy / len * 20.0, -dx / len * 20.0);
        if nx < 0.0 {
            (nx, ny) = (-nx, -ny);
        }
        let right_apex = (mid.0 + nx, mid.1 + ny);
        let left_apex = (mid.0 - nx, mid.1 - ny);
        let right = tri(viewport, [p, q, right_apex]).unwrap();
        let left = tri(viewport, [q, p, left_apex]).unwrap();
        let mut pixels = Vec::new();
        let (mut x, mut y) = ((p.0 - 0.5) as i32, (p.1 - 0.5) as i32);
        loop {
            x += step.0 as i32;
            y += step.1;
            let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
            if (cx - q.0).abs() < 1e-9 || (cy - q.1).abs() < 1e-9 || cx > q.0 {
                break;
            }
            pixels.push((x as u32, y as u32));
        }
        assert!(pixels.len() >= 20);
        let o = owner(viewport, left, right, &pixels);
        assert!(o.iter().all(|&o| o == 1), "edge {p:?}-{q:?}: owners {o:?} (want all 1 = right)");
    }
}
