//! The lecture's stone-wall textures, made procedurally: an albedo map and a
//! height map of offset rows of rounded stones in mortar (tiling), and the
//! normal map derived from the height exactly as `chiaro height-to-normal
//! --wrap --strength 7.68` derives it.

use chiaro::bake::encode_normal8;
use chiaro::bake::{HeightToNormal, height_to_normal};

use crate::demo::Procedural;

pub const SIZE: u32 = 256;
/// Relief depth in world units on a unit cube face (the scene's `bump_scale`).
pub const RELIEF: f32 = 0.03;
/// The matching height-to-normal strength: RELIEF * texels per world unit.
pub const STRENGTH: f32 = RELIEF * SIZE as f32;

/// A small deterministic hash to [0, 1).
fn hash(x: u32, y: u32, seed: u32) -> f32 {
    let mut h = x.wrapping_mul(0x8da6_b343) ^ y.wrapping_mul(0xd816_3841) ^ seed.wrapping_mul(0xcb1a_b31f);
    h ^= h >> 13;
    h = h.wrapping_mul(0x5bd1_e995);
    h ^= h >> 15;
    (h & 0xff_ffff) as f32 / (1u32 << 24) as f32
}

/// Smooth value noise with period `cells` across the texture (so it tiles).
fn noise(u: f32, v: f32, cells: u32, seed: u32) -> f32 {
    let (x, y) = (u * cells as f32, v * cells as f32);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
    let c = |i: f32, j: f32| hash((i as u32) % cells, (j as u32) % cells, seed);
    let a = c(x0, y0) + (c(x0 + 1.0, y0) - c(x0, y0)) * sx;
    let b = c(x0, y0 + 1.0) + (c(x0 + 1.0, y0 + 1.0) - c(x0, y0 + 1.0)) * sx;
    a + (b - a) * sy
}

/// Per texel: (height 0..1, stone id or None for mortar).
fn field(x: u32, y: u32) -> (f32, Option<(u32, u32)>) {
    let (rows, cols) = (6u32, 4u32);
    let (u, v) = ((x as f32 + 0.5) / SIZE as f32, (y as f32 + 0.5) / SIZE as f32);
    let row = (v * rows as f32).floor() as u32 % rows;
    let shift = if row % 2 == 1 { 0.5 } else { 0.0 };
    let cu = (u * cols as f32 + shift).rem_euclid(cols as f32);
    let col = cu.floor() as u32 % cols;
    let (fu, fv) = (cu.fract(), (v * rows as f32).fract());
    // Distance to the stone's edge in stone-height units.
    let aspect = rows as f32 / cols as f32;
    let edge = (fu.min(1.0 - fu) * aspect).min(fv.min(1.0 - fv));
    let mortar = 0.06;
    let grain = noise(u, v, 32, 7) * 0.6 + noise(u, v, 64, 11) * 0.4;
    if edge < mortar {
        return (0.05 * grain, None);
    }
    // Rounded shoulders, a per-stone tilt and surface grain.
    let shoulder = ((edge - mortar) / 0.12).min(1.0);
    let dome = (shoulder * std::f32::consts::FRAC_PI_2).sin();
    let tilt = (hash(row, col, 3) - 0.5) * 0.3 * (fu - 0.5);
    ((0.55 + 0.35 * dome + tilt + 0.15 * grain).clamp(0.0, 1.0), Some((row, col)))
}

pub fn textures() -> Vec<Procedural> {
    let n = SIZE;
    let mut albedo = Vec::with_capacity((n * n * 4) as usize);
    let mut height = Vec::with_capacity((n * n * 4) as usize);
    let mut heights = Vec::with_capacity((n * n) as usize);
    for y in 0..n {
        for x in 0..n {
            let (h, stone) = field(x, y);
            let (u, v) = (x as f32 / n as f32, y as f32 / n as f32);
            let speck = noise(u, v, 64, 5);
            let rgb = match stone {
                Some((r, c)) => {
                    let tone = 0.75 + 0.35 * hash(r, c, 1);
                    let warm = hash(r, c, 2) * 0.15;
                    [(150.0 + 40.0 * warm) * tone, 135.0 * tone, (115.0 - 30.0 * warm) * tone]
                        .map(|c| c * (0.8 + 0.3 * speck))
                }
                None => [175.0, 170.0, 160.0].map(|c| c * (0.85 + 0.2 * speck)),
            };
            albedo.extend(rgb.map(|c| c.clamp(0.0, 255.0) as u8));
            albedo.push(255);
            let g = (h * 255.0).round() as u8;
            height.extend([g, g, g, 255]);
            heights.push(g as f32 / 255.0);
        }
    }
    let options = HeightToNormal { strength: STRENGTH, wrap: true, ..Default::default() };
    let normals = height_to_normal(n as usize, n as usize, &heights, options);
    let normal: Vec<u8> = normals
        .iter()
        .flat_map(|&v| {
            let [r, g, b] = encode_normal8(v);
            [r, g, b, 255]
        })
        .collect();
    vec![
        Procedural { name: "stone_albedo.png", width: n, height: n, rgba: albedo },
        Procedural { name: "stone_height.png", width: n, height: n, rgba: height },
        Procedural { name: "stone_normal.png", width: n, height: n, rgba: normal },
    ]
}
