//! Alpha-tested (`AlphaMode::Mask`) and blended (`AlphaMode::Blend`) triangles.
//!
//! The visibility buffer keeps one triangle per sample, so these triangles are
//! taken out of the opaque pass and drawn after it, per tile, one triangle at a
//! time against the opaque depth:
//! - Mask triangles first, in submission order: a covered sample whose
//!   alpha ≥ cutoff replaces the colour and writes depth; below it, it is
//!   discarded (depth restored), so what is behind shows through.
//! - Blend triangles after, sorted back to front by the view distance of their
//!   centroid (stable, so ties keep submission order): `c = mix(c, src, alpha ×
//!   coverage)` without depth writes. Intersecting transparent surfaces are
//!   therefore ordered per triangle, not per pixel (as three.js sorts per object).
//!
//! Shading is per pixel centre; MSAA coverage weights the blend.

use glam::Vec3;

use crate::geometry::VertexBuffer;
use crate::raster::{NO_TRIANGLE, VisBuffer, raster_tile};
use crate::scene::{AlphaMode, Material, Object};
use crate::setup::{RasterTriangle, ShadeTriangle};
use crate::shade::{PassSet, ShadeContext, TileOutput};

fn mode_of(t: &ShadeTriangle, objects: &[Object], materials: &[Material]) -> AlphaMode {
    materials[objects[t.object as usize].material].alpha_mode
}

/// Removes mask and blend triangles from each tile's list and returns them per
/// tile in drawing order, or `None` when the scene has none (the common case).
pub fn take_layered(
    lists: &mut [Vec<u32>],
    triangles: &[ShadeTriangle],
    vertices: &VertexBuffer,
    objects: &[Object],
    materials: &[Material],
    camera: Vec3,
) -> Option<Vec<Vec<u32>>> {
    if materials.iter().all(|m| m.alpha_mode == AlphaMode::Opaque) {
        return None;
    }
    // Sort key per triangle: mask first (key -inf keeps order), blend by -distance.
    let key = |i: u32| -> (u8, f32) {
        let t = &triangles[i as usize];
        match mode_of(t, objects, materials) {
            AlphaMode::Opaque => (0, 0.0),
            AlphaMode::Mask { .. } => (1, 0.0),
            AlphaMode::Blend => {
                let c = t.vertices.iter().map(|&v| vertices.world[v as usize]).sum::<Vec3>() / 3.0;
                (2, -(c - camera).length())
            }
        }
    };
    let keys: Vec<(u8, f32)> = (0..triangles.len() as u32).map(key).collect();
    let mut layered = Vec::with_capacity(lists.len());
    for list in lists.iter_mut() {
        let mut taken: Vec<u32> = list.iter().copied().filter(|&i| keys[i as usize].0 != 0).collect();
        if !taken.is_empty() {
            list.retain(|&i| keys[i as usize].0 == 0);
            taken.sort_by(|&a, &b| {
                let (ka, kb) = (keys[a as usize], keys[b as usize]);
                ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
            });
        }
        layered.push(taken);
    }
    Some(layered)
}

/// Draws a tile's layered triangles over its shaded opaque output (in the
/// frame's images, before the tile's sRGB encode). `vis` holds
/// the opaque pass's depths (its ids are overwritten).
#[allow(clippy::too_many_arguments)]
pub fn composite_tile(
    ctx: &ShadeContext,
    vis: &mut VisBuffer,
    out: &mut TileOutput,
    x0: u32,
    y0: u32,
    raster: &[RasterTriangle],
    list: &[u32],
    offsets: &[(i8, i8)],
    passes: PassSet,
) {
    if list.is_empty() {
        return;
    }
    let samples = vis.samples as usize;
    let mut saved = vec![0.0f32; vis.depth.len()];
    for &index in list {
        let t = &ctx.triangles[index as usize];
        let mode = mode_of(t, ctx.objects, ctx.materials);
        vis.id.fill(NO_TRIANGLE);
        saved.copy_from_slice(&vis.depth);
        raster_tile(vis, x0, y0, raster, &[index], offsets);
        for y in 0..vis.height {
            for x in 0..vis.width {
                let p = (y * vis.width + x) as usize;
                let ids = &vis.id[p * samples..(p + 1) * samples];
                let covered = ids.iter().filter(|&&id| id == index).count();
                if covered == 0 {
                    continue;
                }
                let coverage = covered as f32 / samples as f32;
                let f = ctx.shade(index, (x0 + x) as f64 + 0.5, (y0 + y) as f64 + 0.5);
                let keep = match mode {
                    AlphaMode::Mask { cutoff } => f.alpha >= cutoff,
                    _ => false,
                };
                let weight = match mode {
                    AlphaMode::Mask { .. } if keep => coverage,
                    AlphaMode::Blend => coverage * f.alpha.clamp(0.0, 1.0),
                    _ => 0.0,
                };
                let color = out.color(x as usize, y as usize);
                *color = color.lerp(f.color, weight);
                out.cover_background(x as usize, y as usize, weight);
                if passes.albedo {
                    let albedo = out.albedo(x as usize, y as usize);
                    *albedo = albedo.lerp(f.albedo, weight);
                }
                if keep && coverage >= 0.5 {
                    if passes.depth {
                        *out.depth(x as usize, y as usize) = f.depth;
                    }
                    if passes.uv {
                        *out.uv(x as usize, y as usize) = f.uv;
                    }
                    if passes.normal {
                        *out.normal(x as usize, y as usize) = f.normal;
                    }
                    if passes.object_id {
                        *out.object_id(x as usize, y as usize) = t.object;
                    }
                }
                if !keep {
                    vis.depth[p * samples..(p + 1) * samples].copy_from_slice(&saved[p * samples..(p + 1) * samples]);
                }
            }
        }
    }
}
