//! The shadow pass: casters rendered depth-only into a light view. It reuses the
//! main pipeline's clipping, fixed-point setup and binning, then rasterizes each
//! 64² map tile in parallel with a lean kernel that only keeps the nearest depth.

use glam::{Mat4, Vec2, Vec3, Vec4};
use rayon::prelude::*;

use crate::bin::{TILE_SIZE, bin_triangles};
use crate::geometry::{ClipVertex, MAX_CLIPPED, clip_triangle};
use crate::scene::{AlphaMode, Material, Object};
use crate::setup::{RasterTriangle, Viewport, perspective_planes, setup_triangle};
use crate::shadow::camera::{ShadowView, ViewLens};
use crate::shadow::map::ShadowMap;

/// World-space triangles of every visible shadow-casting object, in scene order.
#[derive(Default)]
pub struct Casters {
    pub world: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle, the alpha-test cut-out it is drawn with, if its material
    /// has one (three.js's depth material copies `map` and `alphaTest`, so
    /// masked foliage casts cut-out shadows).
    pub cutouts: Vec<Option<u32>>,
    /// The cut-outs: a masked material's alpha source and threshold.
    pub cutout_materials: Vec<Cutout>,
    /// Per vertex uv, for the cut-out triangles' alpha lookups.
    pub uvs: Vec<Vec2>,
}

/// What an alpha-tested caster needs per texel: opacity × map alpha ≥ cutoff.
#[derive(Clone, Debug)]
pub struct Cutout {
    pub opacity: f32,
    pub map: Option<crate::texture::TextureMap>,
    pub cutoff: f32,
}

impl Casters {
    /// `with_receivers` adds receivers too: VSM needs them in the map (as three.js
    /// does), or a receiver's neighbourhood averages in empty, far texels.
    pub fn gather(objects: &[Object], materials: &[Material], with_receivers: bool) -> Casters {
        let mut casters = Casters::default();
        let mut cutout_of_material: Vec<Option<u32>> = vec![None; materials.len()];
        for object in objects.iter().filter(|o| o.visible && (o.cast_shadow || (with_receivers && o.receive_shadow))) {
            let model = object.transform.matrix();
            let base = casters.world.len() as u32;
            casters.world.extend(object.mesh.positions.iter().map(|&p| model.transform_point3(p)));
            casters.uvs.extend(object.mesh.uvs.iter().copied());
            casters.uvs.resize(casters.world.len(), Vec2::ZERO);
            let cutout = match materials.get(object.material) {
                Some(m) => match m.alpha_mode {
                    AlphaMode::Mask { cutoff } => Some(*cutout_of_material[object.material].get_or_insert_with(|| {
                        casters.cutout_materials.push(Cutout { opacity: m.opacity, map: m.map.clone(), cutoff });
                        casters.cutout_materials.len() as u32 - 1
                    })),
                    _ => None,
                },
                None => None,
            };
            let count = object.mesh.indices.len() / 3;
            casters
                .triangles
                .extend(object.mesh.indices.chunks_exact(3).map(|t| [base + t[0], base + t[1], base + t[2]]));
            casters.cutouts.extend(std::iter::repeat_n(cutout, count));
        }
        casters
    }
}

/// Interpolation planes are not needed for opaque casters' depth.
const NO_PLANES: [[f64; 3]; 3] = [[0.0; 3]; 3];

/// A set-up cut-out triangle: which cut-out, its vertices' uvs, and the
/// perspective-correct barycentric planes that locate a texel's uv.
struct CutoutTriangle {
    cutout: u32,
    uv: [Vec2; 3],
    planes: [[f64; 3]; 3],
}

/// Renders the casters' nearest depth into a map of `view.size`² texels.
/// Both faces of every caster are drawn whatever its material's side: the
/// surface nearest the light casts, so open meshes and one-sided planes cast
/// too, and contacts do not leak light (three.js's back-face rule does).
pub fn render_depth(casters: &Casters, view: &ShadowView) -> ShadowMap {
    let size = view.size;
    let viewport = Viewport { width: size, height: size };
    let view_proj: Mat4 = view.view_proj();
    let clip: Vec<Vec4> = casters.world.par_iter().map(|&p| view_proj * p.extend(1.0)).collect();

    const CHUNK: usize = 4096;
    type Part = (Vec<RasterTriangle>, Vec<Option<CutoutTriangle>>);
    let parts: Vec<Part> = casters
        .triangles
        .par_chunks(CHUNK)
        .zip(casters.cutouts.par_chunks(CHUNK))
        .map(|(chunk, cutouts)| {
            let mut out = Vec::with_capacity(chunk.len());
            let mut cut = Vec::with_capacity(chunk.len());
            let mut poly = [ClipVertex { clip: Vec4::ZERO, bary: Vec3::ZERO }; MAX_CLIPPED + 3];
            for (t, &cutout) in chunk.iter().zip(cutouts) {
                let tri_clip = t.map(|v| clip[v as usize]);
                let n = clip_triangle(tri_clip, &mut poly);
                // Only cut-out triangles need interpolation planes.
                let planes = match cutout {
                    Some(_) => match perspective_planes(tri_clip, viewport) {
                        Some(p) => p,
                        None => continue,
                    },
                    None => NO_PLANES,
                };
                for k in 1..n.saturating_sub(1) {
                    let sub = [poly[0], poly[k], poly[k + 1]];
                    if let Some((r, _)) = setup_triangle(sub, Some(&planes), 0, [0; 3], viewport, |_| true) {
                        out.push(r);
                        cut.push(cutout.map(|cutout| CutoutTriangle {
                            cutout,
                            uv: t.map(|v| casters.uvs[v as usize]),
                            planes,
                        }));
                    }
                }
            }
            (out, cut)
        })
        .collect();
    let mut triangles: Vec<RasterTriangle> = Vec::new();
    let mut cutouts: Vec<Option<CutoutTriangle>> = Vec::new();
    for (r, c) in parts {
        triangles.extend(r);
        cutouts.extend(c);
    }
    let bins = bin_triangles(&triangles, size, size);

    let to_linear = linear_depth(view);
    let tiles: Vec<Vec<f32>> = (0..bins.tile_count())
        .into_par_iter()
        .map(|tile| {
            let (x0, y0) = ((tile as u32 % bins.tiles_x) * TILE_SIZE, (tile as u32 / bins.tiles_x) * TILE_SIZE);
            let (tw, th) = (TILE_SIZE.min(size - x0), TILE_SIZE.min(size - y0));
            let mut depth = vec![f32::INFINITY; (tw * th) as usize];
            for &index in &bins.lists[tile] {
                let cutout =
                    cutouts[index as usize].as_ref().map(|c| (c, &casters.cutout_materials[c.cutout as usize]));
                raster_depth(&mut depth, (x0, y0, tw, th), &triangles[index as usize], cutout);
            }
            for d in &mut depth {
                if d.is_finite() {
                    *d = to_linear(*d);
                }
            }
            depth
        })
        .collect();

    let mut map = ShadowMap::empty(size);
    for (tile, depth) in tiles.into_iter().enumerate() {
        let (x0, y0) = ((tile as u32 % bins.tiles_x) * TILE_SIZE, (tile as u32 / bins.tiles_x) * TILE_SIZE);
        let tw = TILE_SIZE.min(size - x0) as usize;
        for (row, src) in depth.chunks_exact(tw).enumerate() {
            let dst = (y0 as usize + row) * size as usize + x0 as usize;
            map.depth[dst..dst + tw].copy_from_slice(src);
        }
    }
    map
}

/// Window depth z in [0, 1] to linear depth along the view axis.
fn linear_depth(view: &ShadowView) -> impl Fn(f32) -> f32 + use<> {
    let (n, f) = (view.near as f64, view.far as f64);
    let ortho = matches!(view.lens, ViewLens::Orthographic { .. });
    move |z: f32| {
        let z = z as f64;
        if ortho {
            (n + z * (f - n)) as f32
        } else {
            // Inverse of three.js `makePerspective`'s depth: ndc = (f+n)/(f-n) - 2fn/((f-n) d).
            let ndc = 2.0 * z - 1.0;
            (2.0 * f * n / ((f + n) - ndc * (f - n))) as f32
        }
    }
}

/// The depth-only span kernel: per row the covered span comes straight from the
/// three integer edge functions (top-left rule, pixel centres), then only the
/// nearest window depth is kept. No ids, no samples, no shading.
fn raster_depth(
    depth: &mut [f32],
    region: (u32, u32, u32, u32),
    t: &RasterTriangle,
    cutout: Option<(&CutoutTriangle, &Cutout)>,
) {
    let (x0, y0, tw, _) = region;
    let [za, zb, zc] = t.depth_plane;
    crate::raster::for_each_span(t, region, |py, first, last| {
        let row = ((py - y0) * tw) as usize;
        let zy = zb * (py as f64 + 0.5) + zc;
        let x = first as f64 + 0.5;
        for (k, d) in depth[row + (first - x0) as usize..=row + (last - x0) as usize].iter_mut().enumerate() {
            let z = (za * (x + k as f64) + zy).clamp(0.0, 1.0) as f32;
            if z < *d && cutout.is_none_or(|(tri, c)| passes_alpha_test(tri, c, x + k as f64, py as f64 + 0.5)) {
                *d = z;
            }
        }
    });
}

/// The alpha test at a texel centre: opacity × map alpha (filtered with the
/// texel's exact uv footprint) against the cutoff, as the colour pass does.
fn passes_alpha_test(tri: &CutoutTriangle, cutout: &Cutout, x: f64, y: f64) -> bool {
    let mut alpha = cutout.opacity;
    if let Some(map) = &cutout.map {
        let (uv, dx, dy) = crate::shade::interpolate::barycentrics(&tri.planes, x, y).interpolate(tri.uv);
        alpha *= map.sample(uv, dx, dy).w;
    }
    alpha >= cutout.cutoff
}
