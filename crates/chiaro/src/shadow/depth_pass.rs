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

/// Map rows per parallel job of the depth pass (a quarter of a tile: enough
/// jobs to balance two or more threads when casters fill only part of the map).
const BAND_ROWS: u32 = 16;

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

    // Each band of BAND_ROWS map rows is one job: its tiles' triangles are
    // rasterized tile by tile into a reused buffer (window depth), converted to
    // linear depth and written straight into the band. The map is filled with
    // +inf in parallel first (no serial fill, no zeroing) and every texel is
    // written by exactly one band, so the result does not depend on threads.
    let to_linear = LinearDepth::new(view);
    let tiles_x = bins.tiles_x as usize;
    let stride = size as usize;
    let mut depth = Vec::new();
    depth.par_extend(rayon::iter::repeat_n(f32::INFINITY, stride * stride).with_min_len(1 << 16));
    depth.par_chunks_mut(stride * BAND_ROWS as usize).enumerate().for_each(|(band_index, band)| {
        let y0 = band_index as u32 * BAND_ROWS;
        let th = band.len() / stride;
        let mut buffer = [f32::INFINITY; (TILE_SIZE * BAND_ROWS) as usize];
        for tx in 0..tiles_x {
            let list = &bins.lists[(y0 / TILE_SIZE) as usize * tiles_x + tx];
            if list.is_empty() {
                continue;
            }
            let x0 = tx as u32 * TILE_SIZE;
            let tw = TILE_SIZE.min(size - x0) as usize;
            let tile = &mut buffer[..tw * th];
            tile.fill(f32::INFINITY);
            let region = (x0, y0, tw as u32, th as u32);
            let mut drawn = false;
            for &index in list {
                let t = &triangles[index as usize];
                if t.min_y > (y0 as usize + th - 1) as i32 || t.max_y < y0 as i32 {
                    continue;
                }
                let cutout =
                    cutouts[index as usize].as_ref().map(|c| (c, &casters.cutout_materials[c.cutout as usize]));
                raster_depth(tile, region, t, cutout);
                drawn = true;
            }
            if drawn {
                let rows = band.chunks_exact_mut(stride).map(|row| &mut row[x0 as usize..x0 as usize + tw]);
                for (row, src) in rows.zip(tile.chunks_exact(tw)) {
                    to_linear.convert(src, row);
                }
            }
        }
    });
    ShadowMap { size, depth }
}

/// Window depth z in [0, 1] to linear depth along the view axis.
#[derive(Clone, Copy)]
struct LinearDepth {
    near: f64,
    far: f64,
    ortho: bool,
}

impl LinearDepth {
    fn new(view: &ShadowView) -> LinearDepth {
        LinearDepth {
            near: view.near as f64,
            far: view.far as f64,
            ortho: matches!(view.lens, ViewLens::Orthographic { .. }),
        }
    }

    /// Converts a row of window depths (`+inf` where empty, kept) into `dst`.
    /// One branch-free loop per lens, so both vectorise.
    #[inline]
    fn convert(self, src: &[f32], dst: &mut [f32]) {
        let (n, f) = (self.near, self.far);
        if self.ortho {
            for (d, &z) in dst.iter_mut().zip(src) {
                let linear = (n + z as f64 * (f - n)) as f32;
                *d = if z.is_finite() { linear } else { z };
            }
        } else {
            // Inverse of three.js `makePerspective`'s depth: ndc = (f+n)/(f-n) - 2fn/((f-n) d).
            for (d, &z) in dst.iter_mut().zip(src) {
                let ndc = 2.0 * z as f64 - 1.0;
                let linear = (2.0 * f * n / ((f + n) - ndc * (f - n))) as f32;
                *d = if z.is_finite() { linear } else { z };
            }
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
        let span = &mut depth[row + (first - x0) as usize..=row + (last - x0) as usize];
        match cutout {
            None => nearest_span(span, x, za, zy),
            Some((tri, c)) => {
                for (k, d) in span.iter_mut().enumerate() {
                    let z = (za * (x + k as f64) + zy).clamp(0.0, 1.0) as f32;
                    if z < *d && passes_alpha_test(tri, c, x + k as f64, py as f64 + 0.5) {
                        *d = z;
                    }
                }
            }
        }
    });
}

/// Keeps the nearer of each texel's depth and the plane `za·x + zy` at the
/// texel centres `x, x+1, ...`, in fixed chunks of 8 so the loop vectorises.
/// `x + k` is exact in f64, so this is bit-identical to the per-texel form.
#[inline(always)]
fn nearest_span(span: &mut [f32], x: f64, za: f64, zy: f64) {
    const LANES: usize = 8;
    const OFFSET: [f64; LANES] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
    let mut chunks = span.chunks_exact_mut(LANES);
    let mut xb = x;
    for chunk in &mut chunks {
        for j in 0..LANES {
            let z = (za * (xb + OFFSET[j]) + zy).clamp(0.0, 1.0) as f32;
            chunk[j] = if z < chunk[j] { z } else { chunk[j] };
        }
        xb += LANES as f64;
    }
    for (j, d) in chunks.into_remainder().iter_mut().enumerate() {
        let z = (za * (xb + OFFSET[j]) + zy).clamp(0.0, 1.0) as f32;
        *d = if z < *d { z } else { *d };
    }
}

/// The alpha test at a texel centre: opacity × map alpha (filtered with the
/// texel's exact uv footprint) against the cutoff, as the colour pass does.
fn passes_alpha_test(tri: &CutoutTriangle, cutout: &Cutout, x: f64, y: f64) -> bool {
    let mut alpha = cutout.opacity;
    if let Some(map) = &cutout.map {
        let (uv, dx, dy) = crate::interpolate::barycentrics(&tri.planes, x, y).interpolate(tri.uv);
        alpha *= map.sample(uv, dx, dy).w;
    }
    alpha >= cutout.cutoff
}
