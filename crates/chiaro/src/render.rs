//! The whole pipeline for one frame: prepare -> geometry -> setup -> bin ->
//! raster + shade per tile (in parallel) -> resolve into images.

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use crate::bin::{TILE_SIZE, bin_triangles};
use crate::geometry::{ClipVertex, MAX_CLIPPED, clip_triangle, side_keeps, transform_scene};
use crate::raster::{VisBuffer, raster_tile, sample_offsets};
use crate::scene::Scene;
use crate::setup::{RasterTriangle, ShadeTriangle, Viewport, perspective_planes, setup_triangle};
use crate::shade::lights::LightSetup;
use crate::shade::packet::shade_tile_packets;
use crate::shade::{PassSet, ShadeContext, shade_tile};

/// Largest image side and pixel count accepted (about 8k x 8k): bounds memory.
pub const MAX_IMAGE_SIDE: u32 = 16384;
pub const MAX_IMAGE_PIXELS: u64 = 1 << 26;
/// Most shadow-map texels a frame may hold, all casting lights together.
pub const MAX_SHADOW_TEXELS: u64 = 1 << 28;
/// More worker threads than this is a mistake, not a speed-up.
pub const MAX_THREADS: usize = 1024;

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("invalid render settings: {0}")]
    InvalidSettings(String),
    #[error("object {object} ('{name}') refers to material {material}, but the scene has {count}")]
    MissingMaterial { object: usize, name: String, material: usize, count: usize },
    #[error("object {object} ('{name}'): {problem}")]
    InvalidMesh { object: usize, name: String, problem: String },
    #[error("cannot start {0} render threads: {1}")]
    Threads(usize, String),
    #[error(transparent)]
    Simd(#[from] crate::simd::SimdError),
}

#[derive(Clone, Copy, Debug, Default)]
pub struct RenderOptions {
    /// Worker threads; 0 = one per core.
    pub threads: usize,
    pub passes: PassSet,
    /// Instruction set of the packet shader (`Auto`: `CHIARO_SIMD`, else
    /// [`crate::simd::Isa::best`]). Every path gives the same bytes.
    pub simd: crate::simd::SimdPath,
    /// Shade with the scalar reference shader instead of the packet kernels
    /// (for tests and comparisons; slower, and its vector-free maths differs
    /// from the packet kernels' by rounding).
    pub reference_shading: bool,
}

/// Counts that describe a frame's work, for metadata and benchmarks.
#[derive(Clone, Copy, Debug, Default)]
pub struct RenderStats {
    pub input_triangles: usize,
    pub raster_triangles: usize,
    pub tiles: usize,
}

/// A rendered frame: linear colour and the requested passes, row 0 at the top.
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub color: Vec<Vec3>,
    pub depth: Option<Vec<f32>>,
    pub uv: Option<Vec<Vec2>>,
    pub normal: Option<Vec<Vec3>>,
    pub object_id: Option<Vec<u32>>,
    pub albedo: Option<Vec<Vec3>>,
    /// The `shadow` pass: `shadow_channels` values per pixel (one per
    /// shadow-casting light, scene order), 1 lit, 0 shadowed.
    pub shadow: Option<Vec<f32>>,
    pub shadow_channels: usize,
    /// The `light_depth` pass per shadow-casting light: (width, height, depth
    /// 0..1); empty entries where shadows are off.
    pub light_depth: Vec<Option<(u32, u32, Vec<f32>)>>,
    pub stats: RenderStats,
    /// Applied by [`Frame::to_srgb8`]; `color` stays linear.
    pub tone_mapping: crate::tonemap::ToneMapping,
    pub exposure: f32,
}

impl Frame {
    /// The colour image as 8-bit sRGB RGB, three.js's output encoding.
    pub fn to_srgb8(&self) -> Vec<u8> {
        use crate::color::linear_to_srgb8 as encode;
        let tone = self.tone_mapping != crate::tonemap::ToneMapping::None || self.exposure != 1.0;
        let mut out = vec![0u8; self.color.len() * 3];
        // Each pixel is encoded on its own, so chunks in parallel give the same bytes.
        out.par_chunks_mut(3 * 4096).zip(self.color.par_chunks(4096)).for_each(|(bytes, colors)| {
            for (b, &c) in bytes.chunks_exact_mut(3).zip(colors) {
                let c = if tone { self.tone_mapping.apply(c, self.exposure) } else { c };
                b.copy_from_slice(&[encode(c.x), encode(c.y), encode(c.z)]);
            }
        });
        out
    }
}

/// Checks the settings a frame depends on; a scene file loader reports these
/// with file positions first, this keeps the library safe on its own.
pub fn validate(scene: &Scene) -> Result<(), RenderError> {
    let r = &scene.renderer;
    if r.width == 0 || r.height == 0 || r.width > MAX_IMAGE_SIDE || r.height > MAX_IMAGE_SIDE {
        return Err(RenderError::InvalidSettings(format!(
            "image size {}x{}: each side must be 1..={MAX_IMAGE_SIDE}",
            r.width, r.height
        )));
    }
    if r.width as u64 * r.height as u64 > MAX_IMAGE_PIXELS {
        return Err(RenderError::InvalidSettings(format!(
            "image size {}x{} has more than {MAX_IMAGE_PIXELS} pixels",
            r.width, r.height
        )));
    }
    if ![1, 4, 8, 16].contains(&r.samples) {
        return Err(RenderError::InvalidSettings(format!("samples = {}: must be 1, 4, 8 or 16", r.samples)));
    }
    let c = &scene.camera;
    if !(c.near > 0.0 || c.is_orthographic()) || c.near >= c.far || !c.far.is_finite() {
        return Err(RenderError::InvalidSettings(format!(
            "camera near {} / far {}: need 0 < near < far (orthographic: near < far)",
            c.near, c.far
        )));
    }
    let mut vertices = 0u64;
    for (i, o) in scene.objects.iter().enumerate() {
        let invalid = |problem: String| RenderError::InvalidMesh { object: i, name: o.name.clone(), problem };
        let m = &o.mesh;
        if m.normals.len() != m.positions.len() || m.uvs.len() != m.positions.len() {
            return Err(invalid(format!(
                "mesh has {} positions but {} normals and {} uvs (one each per vertex)",
                m.positions.len(),
                m.normals.len(),
                m.uvs.len()
            )));
        }
        if !m.uvs1.is_empty() && m.uvs1.len() != m.positions.len() {
            return Err(invalid(format!(
                "mesh has {} positions but {} second-set uvs (none, or one per vertex)",
                m.positions.len(),
                m.uvs1.len()
            )));
        }
        if !m.tangents.is_empty() && m.tangents.len() != m.positions.len() {
            return Err(invalid(format!(
                "mesh has {} positions but {} tangents (none, or one per vertex)",
                m.positions.len(),
                m.tangents.len()
            )));
        }
        if m.indices.len() % 3 != 0 {
            return Err(invalid(format!("mesh has {} indices, not a multiple of 3", m.indices.len())));
        }
        if let Some(&bad) = m.indices.iter().find(|&&k| k as usize >= m.positions.len()) {
            return Err(invalid(format!("index {bad} is past the mesh's {} vertices", m.positions.len())));
        }
        vertices += m.positions.len() as u64;
        if o.material >= scene.materials.len() {
            return Err(RenderError::MissingMaterial {
                object: i,
                name: o.name.clone(),
                material: o.material,
                count: scene.materials.len(),
            });
        }
    }
    // Shadow maps live for the whole frame: bound their total size (1 GiB of
    // f32 depth), counting a point light's six faces.
    if scene.renderer.shadow_map.enabled {
        let mut texels = 0u64;
        for (i, l) in scene.lights.iter().enumerate() {
            if !l.cast_shadow || !crate::shadow::can_cast(&l.kind) {
                continue;
            }
            let size = l.shadow.map_size as u64;
            if size == 0 || size > 16384 {
                return Err(RenderError::InvalidSettings(format!(
                    "lights[{i}].shadow.map_size = {size}: must be 1..=16384"
                )));
            }
            let faces = if matches!(l.kind, crate::scene::LightKind::Point { .. }) { 6 } else { 1 };
            texels += faces * size * size;
            if texels > MAX_SHADOW_TEXELS {
                return Err(RenderError::InvalidSettings(format!(
                    "lights[{i}]: shadow maps would total {texels} texels; the limit is {MAX_SHADOW_TEXELS} \
                     (lower shadow.map_size)"
                )));
            }
        }
    }
    if vertices > u32::MAX as u64 {
        return Err(RenderError::InvalidSettings(format!("the scene has {vertices} vertices; the limit is 2^32")));
    }
    Ok(())
}

/// Renders one frame of `scene`.
pub fn render(scene: &Scene, options: &RenderOptions) -> Result<Frame, RenderError> {
    validate(scene)?;
    if options.threads > MAX_THREADS {
        return Err(RenderError::Threads(options.threads, format!("at most {MAX_THREADS} threads")));
    }
    let isa = options.simd.resolve()?;
    let pool = thread_pool(options.threads)?;
    Ok(pool.install(|| render_in_pool(scene, options, isa)))
}

/// One rayon pool per thread count, kept for the process: a new pool per frame
/// costs thread start-up and leaves the scheduler re-placing fresh threads.
fn thread_pool(threads: usize) -> Result<std::sync::Arc<rayon::ThreadPool>, RenderError> {
    use std::sync::{Arc, Mutex, OnceLock};
    type Pools = Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>>;
    static POOLS: OnceLock<Pools> = OnceLock::new();
    let mut pools = POOLS.get_or_init(|| Mutex::new(Vec::new())).lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, pool)) = pools.iter().find(|(n, _)| *n == threads) {
        return Ok(Arc::clone(pool));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("chiaro-{i}"))
        .build()
        .map_err(|e| RenderError::Threads(threads, e.to_string()))?;
    let pool = Arc::new(pool);
    pools.push((threads, Arc::clone(&pool)));
    Ok(pool)
}

fn render_in_pool(scene: &Scene, options: &RenderOptions, isa: crate::simd::Isa) -> Frame {
    let settings = &scene.renderer;
    let (width, height) = (settings.width, settings.height);
    let viewport = Viewport { width, height };
    let camera = &scene.camera;
    let view_proj = camera.projection_matrix(width as f32 / height as f32) * camera.view_matrix();

    // geometry
    let (vertices, draw) = transform_scene(&scene.objects, &scene.materials, view_proj);

    // geometry (clip) + setup, in parallel over chunks, concatenated in order.
    const CHUNK: usize = 4096;
    let perspective = settings.perspective_correct;
    let set_up: Vec<(Vec<RasterTriangle>, Vec<ShadeTriangle>)> = draw
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut raster = Vec::with_capacity(chunk.len());
            let mut shade = Vec::with_capacity(chunk.len());
            let mut poly = [ClipVertex { clip: glam::Vec4::ZERO, bary: Vec3::ZERO }; MAX_CLIPPED + 3];
            for t in chunk {
                let clip = t.vertices.map(|v| vertices.clip[v as usize]);
                let n = clip_triangle(clip, &mut poly);
                if n < 3 {
                    continue;
                }
                let side = scene.materials[scene.objects[t.object as usize].material].side;
                let planes = if perspective {
                    match perspective_planes(clip, viewport) {
                        Some(p) => Some(p),
                        None => continue,
                    }
                } else {
                    None
                };
                for k in 1..n - 1 {
                    let sub = [poly[0], poly[k], poly[k + 1]];
                    if let Some((r, s)) =
                        setup_triangle(sub, planes.as_ref(), t.object, t.vertices, viewport, |front| {
                            side_keeps(side, front)
                        })
                    {
                        raster.push(r);
                        shade.push(s);
                    }
                }
            }
            (raster, shade)
        })
        .collect();
    let mut raster_tris = Vec::new();
    let mut shade_tris = Vec::new();
    for (r, s) in set_up {
        raster_tris.extend(r);
        shade_tris.extend(s);
    }

    // bin
    let mut bins = bin_triangles(&raster_tris, width, height);
    let layered = crate::alpha::take_layered(
        &mut bins.lists,
        &shade_tris,
        &vertices,
        &scene.objects,
        &scene.materials,
        camera.position,
    );

    // shadow pass: each casting light's depth maps
    let shadows = crate::shadow::ShadowSet::prepare(scene);

    // raster + shade per tile
    let lights = LightSetup::new(&scene.lights);
    let ctx = ShadeContext {
        vertices: &vertices,
        triangles: &shade_tris,
        objects: &scene.objects,
        materials: &scene.materials,
        lights: &lights,
        camera_position: camera.position,
        camera_forward: camera.forward(),
        orthographic: camera.is_orthographic(),
        background: settings.background,
        environment: scene.environment.as_deref(),
        background_rays: scene.environment.as_ref().filter(|e| e.show_background).map(|_| {
            crate::environment::BackgroundRays {
                inv_view_proj: view_proj.inverse(),
                width: width as f32,
                height: height as f32,
            }
        }),
        shadows: &shadows,
    };
    let offsets = sample_offsets(settings.samples);
    let tiles: Vec<_> = (0..bins.tile_count())
        .into_par_iter()
        .map(|tile| {
            let tx = tile as u32 % bins.tiles_x;
            let ty = tile as u32 / bins.tiles_x;
            let (x0, y0) = (tx * TILE_SIZE, ty * TILE_SIZE);
            let tw = TILE_SIZE.min(width - x0);
            let th = TILE_SIZE.min(height - y0);
            let mut vis = VisBuffer::new(tw, th, offsets.len() as u32);
            raster_tile(&mut vis, x0, y0, &raster_tris, &bins.lists[tile], offsets);
            let mut out = if options.reference_shading {
                shade_tile(&ctx, &vis, x0, y0, options.passes)
            } else {
                shade_tile_packets(&ctx, &vis, x0, y0, options.passes, &bins.lists[tile], isa)
            };
            if let Some(layers) = &layered {
                let list = &layers[tile];
                crate::alpha::composite_tile(
                    &ctx,
                    &mut vis,
                    &mut out,
                    x0,
                    y0,
                    &raster_tris,
                    list,
                    offsets,
                    options.passes,
                );
            }
            out
        })
        .collect();

    // resolve: gather tiles into full images.
    let n = (width * height) as usize;
    let passes = options.passes;
    let mut frame = Frame {
        width,
        height,
        color: vec![Vec3::ZERO; n],
        depth: passes.depth.then(|| vec![0.0; n]),
        uv: passes.uv.then(|| vec![Vec2::ZERO; n]),
        normal: passes.normal.then(|| vec![Vec3::ZERO; n]),
        object_id: passes.object_id.then(|| vec![0; n]),
        albedo: passes.albedo.then(|| vec![Vec3::ZERO; n]),
        shadow: passes.shadow.then(|| vec![1.0; n * shadows.channels.len()]),
        shadow_channels: shadows.channels.len(),
        light_depth: if passes.light_depth {
            (0..shadows.channels.len()).map(|c| shadows.depth_image(c)).collect()
        } else {
            Vec::new()
        },
        stats: RenderStats {
            input_triangles: draw.len(),
            raster_triangles: raster_tris.len(),
            tiles: bins.tile_count(),
        },
        tone_mapping: settings.tone_mapping,
        exposure: settings.exposure,
    };
    for (tile, out) in tiles.into_iter().enumerate() {
        let tx = tile as u32 % bins.tiles_x;
        let ty = tile as u32 / bins.tiles_x;
        let (x0, y0) = (tx * TILE_SIZE, ty * TILE_SIZE);
        let tw = TILE_SIZE.min(width - x0) as usize;
        let th = TILE_SIZE.min(height - y0) as usize;
        for row in 0..th {
            let dst = (y0 as usize + row) * width as usize + x0 as usize;
            let src = row * tw;
            frame.color[dst..dst + tw].copy_from_slice(&out.color[src..src + tw]);
            copy_row(&mut frame.depth, &out.depth, dst, src, tw);
            copy_row(&mut frame.uv, &out.uv, dst, src, tw);
            copy_row(&mut frame.normal, &out.normal, dst, src, tw);
            copy_row(&mut frame.object_id, &out.object_id, dst, src, tw);
            copy_row(&mut frame.albedo, &out.albedo, dst, src, tw);
            let c = frame.shadow_channels;
            copy_row(&mut frame.shadow, &out.shadow, dst * c, src * c, tw * c);
        }
    }
    frame
}

fn copy_row<T: Copy>(dst: &mut Option<Vec<T>>, src: &[T], d: usize, s: usize, len: usize) {
    if let Some(dst) = dst {
        dst[d..d + len].copy_from_slice(&src[s..s + len]);
    }
}
