//! The whole pipeline for one frame: prepare -> geometry -> setup -> bin ->
//! raster + shade per tile (in parallel) -> resolve into images.

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use crate::bin::{TILE_SIZE, bin_triangles};
use crate::camera::Camera;
use crate::geometry::{ClipVertex, MAX_CLIPPED, clip_triangle, side_keeps, transform_scene};
use crate::raster::{VisBuffer, raster_tile, sample_offsets};
use crate::scene::Scene;
use crate::setup::{RasterTriangle, ShadeTriangle, Snapped, Viewport, perspective_planes};
use crate::shade::lights::LightSetup;
use crate::shade::packet::shade_tile_packets;
use crate::shade::{ImagePointers, PassSet, ShadeContext, TileOutput, shade_tile};

/// Largest image side accepted, in pixels.
pub const MAX_IMAGE_SIDE: u32 = 16384;
/// Largest image accepted, in pixels (2^26, about 8k x 8k): bounds memory.
pub const MAX_IMAGE_PIXELS: u64 = 1 << 26;
/// Most shadow-map texels a frame may hold, all casting lights together
/// (a VSM texel counts as [`VSM_TEXEL_WEIGHT`]).
pub const MAX_SHADOW_TEXELS: u64 = 1 << 28;

/// What one VSM texel costs in depth texels: its depth plus two f32 moments
/// in each of the three buffers of the blur.
pub const VSM_TEXEL_WEIGHT: u64 = 7;

/// Most texel reads the VSM blur may make in a frame, all lights together
/// (about 2 s of one core): 8192² maps with 64 samples each took 40 s.
pub const MAX_VSM_BLUR_TAPS: u64 = 1 << 32;
/// More worker threads than this is a mistake, not a speed-up.
pub const MAX_THREADS: usize = 1024;

/// Why a frame cannot be rendered: each variant names what is wrong and where.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// The image is empty or too large.
    #[error(
        "invalid render settings: image size {width}x{height}: each side must be 1..={MAX_IMAGE_SIDE} and the image at most {MAX_IMAGE_PIXELS} pixels"
    )]
    ImageSize {
        /// Requested width, pixels.
        width: u32,
        /// Requested height, pixels.
        height: u32,
    },
    /// A sample count other than 1, 4, 8 or 16.
    #[error("invalid render settings: samples = {0}: must be 1, 4, 8 or 16")]
    Samples(u32),
    /// `renderer.transmission_resolution_scale` outside (0, 1].
    #[error("invalid render settings: transmission_resolution_scale = {0}: must be in (0, 1]")]
    TransmissionScale(f32),
    /// The camera's clip range is empty or not finite.
    #[error("camera near {near} / far {far}: need 0 < near < far (orthographic: near < far)")]
    CameraRange {
        /// Near plane distance.
        near: f32,
        /// Far plane distance.
        far: f32,
    },
    /// The camera's projection cannot form an image (field of view outside
    /// (0, π), an empty orthographic box, or intrinsics that are not positive
    /// and finite).
    #[error("camera: {1}; got {0:?}")]
    CameraProjection(crate::camera::Projection, &'static str),
    /// The camera's position, look-at point or up vector is not finite, or
    /// it looks at its own position.
    #[error("camera: {0}")]
    CameraPose(&'static str),
    /// [`crate::Renderer::render_cancellable`]'s flag was set before the frame was finished.
    #[error("the render was cancelled")]
    Cancelled,
    /// An object names a material the scene does not have.
    #[error("object {object} ('{name}') refers to material {material}, but the scene has {count}")]
    MissingMaterial {
        /// Index into `Scene::objects`.
        object: usize,
        /// The object's name.
        name: String,
        /// The material index it names.
        material: usize,
        /// How many materials the scene has.
        count: usize,
    },
    /// A mesh's attribute arrays disagree with its positions.
    #[error("object {object} ('{name}'): mesh has {positions} positions but {count} {attribute} ({rule})")]
    AttributeCount {
        /// Index into `Scene::objects`.
        object: usize,
        /// The object's name.
        name: String,
        /// Which attribute: "normals", "uvs", "second-set uvs" or "tangents".
        attribute: &'static str,
        /// Its length.
        count: usize,
        /// The number of positions.
        positions: usize,
        /// What is allowed.
        rule: &'static str,
    },
    /// A vertex attribute holds an infinity or NaN.
    #[error("object {object} ('{name}'): vertex {vertex} has a non-finite {attribute}")]
    NonFinite {
        /// Index into `Scene::objects`.
        object: usize,
        /// The object's name.
        name: String,
        /// Which attribute: "position", "normal", "uv", ...
        attribute: &'static str,
        /// The first such vertex.
        vertex: usize,
    },
    /// An object's position, rotation or scale holds an infinity or NaN.
    #[error("object {object} ('{name}'): its transform is not finite")]
    NonFiniteTransform {
        /// Index into `Scene::objects`.
        object: usize,
        /// The object's name.
        name: String,
    },
    /// A mesh's index count is not a multiple of 3.
    #[error("object {object} ('{name}'): mesh has {count} indices, not a multiple of 3")]
    IndexCount {
        /// Index into `Scene::objects`.
        object: usize,
        /// The object's name.
        name: String,
        /// The number of indices.
        count: usize,
    },
    /// A mesh index points past its vertices.
    #[error("object {object} ('{name}'): index {index} is past the mesh's {vertices} vertices")]
    IndexOutOfRange {
        /// Index into `Scene::objects`.
        object: usize,
        /// The object's name.
        name: String,
        /// The offending index.
        index: u32,
        /// The number of vertices.
        vertices: usize,
    },
    /// A shadow map side outside 1..=16384.
    #[error("invalid render settings: lights[{light}].shadow.map_size = {size}: must be 1..=16384")]
    ShadowMapSize {
        /// Index into `Scene::lights`.
        light: usize,
        /// The requested side.
        size: u32,
    },
    /// The casting lights' maps together exceed [`MAX_SHADOW_TEXELS`].
    #[error(
        "invalid render settings: lights[{light}]: shadow maps would total {texels} texels; the limit is {MAX_SHADOW_TEXELS} (lower shadow.map_size)"
    )]
    ShadowTexels {
        /// The light whose maps pass the limit.
        light: usize,
        /// The total so far.
        texels: u64,
    },
    /// The VSM blur would read more than [`MAX_VSM_BLUR_TAPS`] texels.
    #[error(
        "invalid render settings: lights[{light}]: the VSM blur would read {taps} texels; the limit is {MAX_VSM_BLUR_TAPS} (lower shadow.map_size or shadow.blur_samples)"
    )]
    VsmBlur {
        /// The light whose blur passes the limit.
        light: usize,
        /// The total so far.
        taps: u64,
    },
    /// More vertices than 32-bit indices can address.
    #[error("invalid render settings: the scene has {0} vertices; the limit is 2^32")]
    TooManyVertices(u64),
    /// A thread count above [`MAX_THREADS`].
    #[error("cannot start {requested} render threads: at most {limit} threads")]
    TooManyThreads {
        /// Requested threads.
        requested: usize,
        /// The limit.
        limit: usize,
    },
    /// The OS refused to start the worker threads.
    #[error("cannot start {requested} render threads: {source}")]
    Threads {
        /// Requested threads (0: one per core).
        requested: usize,
        /// The thread pool's error.
        source: rayon::ThreadPoolBuildError,
    },
    /// The requested SIMD path is unknown or this CPU lacks it.
    #[error(transparent)]
    Simd(#[from] crate::simd::SimdError),
}

/// Counts that describe a frame's work, for metadata and benchmarks.
#[derive(Clone, Copy, Debug, Default)]
pub struct RenderStats {
    /// Triangles of the visible objects, before culling and clipping.
    pub input_triangles: usize,
    /// Triangles set up for rasterization: after culling, with clipped
    /// triangles counted once per piece.
    pub raster_triangles: usize,
    /// Screen tiles of 64x64 pixels the image is binned into.
    pub tiles: usize,
}

/// A rendered frame: linear colour and the requested passes, row 0 at the top.
pub struct Frame {
    /// Image width in pixels (the scene's `renderer.width`).
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Linear RGB radiance per pixel, row-major, before tone mapping and exposure.
    pub color: Vec<Vec3>,
    /// The `depth` pass: distance along the camera's viewing axis in world
    /// units; `f32::INFINITY` where no surface was hit.
    pub depth: Option<Vec<f32>>,
    /// The `uv` pass: the first uv set before any texture transform; NaN
    /// where no surface was hit.
    pub uv: Option<Vec<Vec2>>,
    /// The `normal` pass: world-space unit shading normal (after normal and
    /// bump maps), facing the viewer; NaN where no surface was hit.
    pub normal: Option<Vec<Vec3>>,
    /// The `object_id` pass: index into `Scene::objects` of the surface
    /// seen; `u32::MAX` for background.
    pub object_id: Option<Vec<u32>>,
    /// The `albedo` pass: linear diffuse colour (material colour × map ×
    /// vertex colour), coverage-weighted under MSAA; 0 for background.
    pub albedo: Option<Vec<Vec3>>,
    /// The `shadow` pass: `shadow_channels` values per pixel (one per
    /// shadow-casting light, scene order), 1 lit, 0 shadowed.
    pub shadow: Option<Vec<f32>>,
    /// Number of shadow-casting lights: values per pixel in `shadow`.
    pub shadow_channels: usize,
    /// The `light_depth` pass per shadow-casting light: (width, height, depth
    /// 0..1); empty entries where shadows are off.
    pub light_depth: Vec<Option<(u32, u32, Vec<f32>)>>,
    /// Work counts for this frame.
    pub stats: RenderStats,
    /// Applied by [`Frame::to_srgb8`]; `color` stays linear.
    pub tone_mapping: crate::tonemap::ToneMapping,
    /// Multiplies `color` before tone mapping (three.js
    /// `toneMappingExposure`), from the scene's `renderer.exposure`.
    pub exposure: f32,
    /// `color` as 8-bit sRGB, encoded by the tile tasks with the tone mapping
    /// and exposure in `srgb8_encoding` (see [`Frame::srgb8`]).
    srgb8: Vec<u8>,
    srgb8_encoding: (crate::tonemap::ToneMapping, f32),
    /// A flat background's colour and its weight per pixel, which the 8-bit
    /// encode leaves untouched by tone mapping (as three.js's clear colour);
    /// `None` with an environment background (tone-mapped, as in three.js).
    flat_background: Option<(Vec3, Vec<f32>)>,
}

impl Frame {
    /// The colour image as 8-bit sRGB RGB, three.js's output encoding, as
    /// rendered: encoded by each tile's task from its pixels, with the frame's
    /// tone mapping and exposure (no extra pass over the image). It does not
    /// follow later changes to `color`; [`Frame::to_srgb8`] does.
    pub fn srgb8(&self) -> std::borrow::Cow<'_, [u8]> {
        if self.srgb8_current() { std::borrow::Cow::Borrowed(&self.srgb8) } else { self.to_srgb8().into() }
    }

    /// The colour image as 8-bit sRGB RGB, moved out of the frame without a
    /// copy when the bytes encoded at render time are current (else encoded
    /// afresh, as [`Frame::to_srgb8`]). Later calls to [`Frame::srgb8`]
    /// encode again.
    pub fn take_srgb8(&mut self) -> Vec<u8> {
        if self.srgb8_current() { std::mem::take(&mut self.srgb8) } else { self.to_srgb8() }
    }

    /// Whether the bytes encoded at render time are those of the current
    /// tone mapping and exposure.
    fn srgb8_current(&self) -> bool {
        let (tone, exposure) = self.srgb8_encoding;
        self.srgb8.len() == self.color.len() * 3
            && tone == self.tone_mapping
            && exposure.to_bits() == self.exposure.to_bits()
    }

    /// The colour image as 8-bit sRGB RGB, three.js's output encoding (tone
    /// mapping and exposure first). The same bytes as [`Frame::srgb8`] for an
    /// unchanged frame.
    pub fn to_srgb8(&self) -> Vec<u8> {
        let mut out = vec![0u8; self.color.len() * 3];
        // Each pixel is encoded on its own, so chunks in parallel give the same bytes.
        out.par_chunks_mut(3 * 4096).enumerate().zip(self.color.par_chunks(4096)).for_each(|((k, bytes), colors)| {
            let background = self.flat_background.as_ref().map(|(color, weights)| crate::tonemap::FlatBackground {
                color: *color,
                weights: &weights[k * 4096..k * 4096 + colors.len()],
            });
            crate::tonemap::encode_srgb8(colors, bytes, self.tone_mapping, self.exposure, background);
        });
        out
    }
}

impl Scene {
    /// Checks what a frame depends on (image settings, meshes, materials,
    /// shadow budgets, the camera) without rendering; [`crate::Renderer::render`]
    /// runs the same checks.
    pub fn validate(&self) -> Result<(), RenderError> {
        validate_settings(self)?;
        validate_camera(&self.camera)
    }
}

/// Checks everything but the camera (a frame may be rendered from another camera).
pub(crate) fn validate_settings(scene: &Scene) -> Result<(), RenderError> {
    let r = &scene.renderer;
    let (w, h) = (r.width, r.height);
    if w == 0 || h == 0 || w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE || w as u64 * h as u64 > MAX_IMAGE_PIXELS {
        return Err(RenderError::ImageSize { width: w, height: h });
    }
    if ![1, 4, 8, 16].contains(&r.samples) {
        return Err(RenderError::Samples(r.samples));
    }
    let scale = r.transmission_resolution_scale;
    if !(scale > 0.0 && scale <= 1.0) {
        return Err(RenderError::TransmissionScale(scale));
    }
    let mut vertices = 0u64;
    for (i, o) in scene.objects.iter().enumerate() {
        let m = &o.mesh;
        let positions = m.positions.len();
        let count = |attribute, count, rule| RenderError::AttributeCount {
            object: i,
            name: o.name.clone(),
            attribute,
            count,
            positions,
            rule,
        };
        let per_vertex = "one per vertex";
        let optional = "none, or one per vertex";
        if m.normals.len() != positions {
            return Err(count("normals", m.normals.len(), per_vertex));
        }
        if m.uvs.len() != positions {
            return Err(count("uvs", m.uvs.len(), per_vertex));
        }
        if !m.uvs1.is_empty() && m.uvs1.len() != positions {
            return Err(count("second-set uvs", m.uvs1.len(), optional));
        }
        if !m.tangents.is_empty() && m.tangents.len() != positions {
            return Err(count("tangents", m.tangents.len(), optional));
        }
        if m.indices.len() % 3 != 0 {
            return Err(RenderError::IndexCount { object: i, name: o.name.clone(), count: m.indices.len() });
        }
        if let Some(&bad) = m.indices.iter().find(|&&k| k as usize >= positions) {
            return Err(RenderError::IndexOutOfRange {
                object: i,
                name: o.name.clone(),
                index: bad,
                vertices: positions,
            });
        }
        // Non-finite vertices hang MikkTSpace and poison bounds and binning.
        if let Some((attribute, vertex)) = crate::tangent::first_non_finite(m) {
            return Err(RenderError::NonFinite { object: i, name: o.name.clone(), attribute, vertex });
        }
        let t = &o.transform;
        if !(t.position.is_finite() && t.rotation.is_finite() && t.scale.is_finite()) {
            return Err(RenderError::NonFiniteTransform { object: i, name: o.name.clone() });
        }
        vertices += positions as u64;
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
    // f32 depth), counting a point light's six faces; a VSM texel also holds
    // two f32 moments in three buffers while they blur (7 depth texels' worth).
    if scene.renderer.shadow_map.enabled {
        let vsm = scene.renderer.shadow_map.kind == crate::ShadowType::Vsm;
        let weight = if vsm { VSM_TEXEL_WEIGHT } else { 1 };
        let mut texels = 0u64;
        let mut blur_taps = 0u64;
        for (i, l) in scene.lights.iter().enumerate() {
            if !l.cast_shadow || !crate::shadow::can_cast(&l.kind) {
                continue;
            }
            let size = l.shadow.map_size;
            if size == 0 || size > 16384 {
                return Err(RenderError::ShadowMapSize { light: i, size });
            }
            let faces = if matches!(l.kind, crate::scene::LightKind::Point { .. }) { 6 } else { 1 };
            texels += weight * faces * size as u64 * size as u64;
            if texels > MAX_SHADOW_TEXELS {
                return Err(RenderError::ShadowTexels { light: i, texels });
            }
            if vsm {
                // The separable blur reads every texel `blur_samples` times, twice.
                blur_taps += 2 * u64::from(l.shadow.blur_samples.max(1)) * faces * size as u64 * size as u64;
                if blur_taps > MAX_VSM_BLUR_TAPS {
                    return Err(RenderError::VsmBlur { light: i, taps: blur_taps });
                }
            }
        }
    }
    if vertices > u32::MAX as u64 {
        return Err(RenderError::TooManyVertices(vertices));
    }
    Ok(())
}

impl Camera {
    /// Checks that the camera can form an image: a finite pose with a view
    /// direction, `0 < near < far` (orthographic: `near < far`), a field of
    /// view in (0, π), a non-empty orthographic box, positive finite intrinsics.
    pub fn validate(&self) -> Result<(), RenderError> {
        validate_camera(self)
    }
}

/// Checks a camera's clip range and projection.
pub(crate) fn validate_camera(c: &Camera) -> Result<(), RenderError> {
    use crate::camera::Projection;
    if !(c.near > 0.0 || c.is_orthographic()) || c.near >= c.far || !c.far.is_finite() || !c.near.is_finite() {
        return Err(RenderError::CameraRange { near: c.near, far: c.far });
    }
    let problem = match c.projection {
        Projection::Perspective { fov_y } if !(fov_y > 0.0 && fov_y < std::f32::consts::PI) => {
            Some("the vertical field of view must be in (0, 180) degrees")
        }
        // Reversed extents mirror the image (glTF allows a negative xmag); equal ones draw nothing.
        Projection::Orthographic { left, right, top, bottom }
            if !(left != right && top != bottom && (right - left).is_finite() && (top - bottom).is_finite()) =>
        {
            Some("orthographic extents must be finite, with left != right and top != bottom")
        }
        Projection::Intrinsics(k) if !k.is_valid() => Some("need fx, fy > 0 and finite fx, fy, cx, cy"),
        _ => None,
    };
    if let Some(problem) = problem {
        return Err(RenderError::CameraProjection(c.projection, problem));
    }
    if !(c.position.is_finite() && c.look_at.is_finite() && c.up.is_finite()) {
        return Err(RenderError::CameraPose("position, look_at and up must be finite"));
    }
    if (c.look_at - c.position).length_squared() == 0.0 {
        return Err(RenderError::CameraPose("look_at is the camera's position: no view direction"));
    }
    Ok(())
}

/// How the tile loop shades: the packet kernels on `isa`, or the scalar reference.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ShadeMode {
    pub isa: crate::simd::Isa,
    pub reference: bool,
}

/// Renders one frame of `scene` seen by `camera`, on the current rayon pool
/// (the caller's [`crate::Renderer`] installs its own), reusing `buffers`.
pub(crate) fn render_in_pool(
    scene: &Scene,
    camera: &Camera,
    passes: PassSet,
    mode: ShadeMode,
    buffers: &SetupBufferSlot,
    cancel: Option<&std::sync::atomic::AtomicBool>,
    recycled: Recycled,
) -> Frame {
    let settings = &scene.renderer;
    let (width, height) = (settings.width, settings.height);
    let view_proj = camera.projection_matrix(width, height) * camera.view_matrix();

    // geometry
    let (vertices, draw) = transform_scene(&scene.objects, &scene.materials, view_proj);
    // shadow pass: each casting light's depth maps
    let mut shadow_scratch = buffers.take_shadow();
    let shadows = crate::shadow::ShadowSet::prepare_reusing(scene, camera, &mut shadow_scratch);
    let lights = LightSetup::new(&scene.lights);
    let view = View { scene, camera, view_proj, vertices: &vertices, draw: &draw, shadows: &shadows, lights: &lights };
    let run = Run { mode, buffers, cancel };

    // transmission pass: only when a visible object is transmissive.
    let transmissive = scene
        .objects
        .iter()
        .any(|o| o.visible && scene.materials.get(o.material).is_some_and(|m| m.is_transmissive()));
    let target = transmissive.then(|| transmission_pass(&view, &run));
    let (w, h, samples) = (width, height, settings.samples);
    let image = Image { width: w, height: h, samples, passes, encode: true };
    let frame = draw_view(&view, &run, image, &|o| Some(side_of(scene, o)), target.as_ref(), recycled);
    shadows.give_back(&mut shadow_scratch);
    buffers.give_back_shadow(shadow_scratch);
    frame
}

/// The images of an earlier frame, drawn into again by
/// [`crate::Renderer::render_into`]: an image of this frame's size is reused
/// (fresh memory costs a page fault per 4 KiB on first touch, several ms for a
/// 1080p frame), any other is allocated afresh.
#[derive(Default)]
pub(crate) struct Recycled {
    color: Vec<Vec3>,
    depth: Option<Vec<f32>>,
    uv: Option<Vec<Vec2>>,
    normal: Option<Vec<Vec3>>,
    object_id: Option<Vec<u32>>,
    albedo: Option<Vec<Vec3>>,
    shadow: Option<Vec<f32>>,
    srgb8: Vec<u8>,
    background: Option<Vec<f32>>,
}

impl Recycled {
    /// Moves `frame`'s images out (the frame keeps empty ones).
    pub(crate) fn take(frame: &mut Frame) -> Recycled {
        use std::mem::take;
        Recycled {
            color: take(&mut frame.color),
            depth: frame.depth.take(),
            uv: frame.uv.take(),
            normal: frame.normal.take(),
            object_id: frame.object_id.take(),
            albedo: frame.albedo.take(),
            shadow: frame.shadow.take(),
            srgb8: take(&mut frame.srgb8),
            background: frame.flat_background.take().map(|(_, w)| w),
        }
    }
}

/// An image of `n` values: `old` when it has that size (its values are
/// stale, and `reused` is set), else fresh zeroed memory.
fn reuse_or_zeroed<T: Zeroable>(old: Option<Vec<T>>, n: usize, reused: &mut bool) -> Vec<T> {
    match old {
        Some(v) if v.len() == n && n > 0 => {
            *reused = true;
            v
        }
        _ => zeroed(n),
    }
}

/// What every pass of a frame shares: the scene, the camera, the transformed
/// vertices and triangles, the shadow maps and the lights.
struct View<'a> {
    scene: &'a Scene,
    camera: &'a Camera,
    view_proj: glam::Mat4,
    vertices: &'a crate::geometry::VertexBuffer,
    draw: &'a [crate::geometry::DrawTriangle],
    shadows: &'a crate::shadow::ShadowSet,
    lights: &'a LightSetup,
}

/// How the passes run: the shading mode, the kept setup lists, the cancel flag.
struct Run<'a> {
    mode: ShadeMode,
    buffers: &'a SetupBufferSlot,
    cancel: Option<&'a std::sync::atomic::AtomicBool>,
}

/// The image a pass draws.
#[derive(Clone, Copy)]
struct Image {
    width: u32,
    height: u32,
    samples: u32,
    passes: PassSet,
    /// Encode 8-bit sRGB (the frame); the transmission target is linear only.
    encode: bool,
}

/// An object's material side.
fn side_of(scene: &Scene, object: u32) -> crate::scene::Side {
    scene.materials[scene.objects[object as usize].material].side
}

/// three.js r187 `renderTransmissionPass`: the opaque objects (not
/// transmissive, not blended) drawn without tone mapping into a linear target
/// of the image's size × `transmission_resolution_scale` with at least 4
/// samples, mipmapped; then, if any transmissive material is double-sided,
/// its back faces drawn into it too (shaded against the first target) and the
/// mips rebuilt.
fn transmission_pass(view: &View, run: &Run) -> crate::transmission::TransmissionTarget {
    use crate::scene::{AlphaMode, Side};
    let scene = view.scene;
    let settings = &scene.renderer;
    let scale = settings.transmission_resolution_scale;
    let side = |n: u32| ((n as f32 * scale).floor() as u32).max(1);
    let image = Image {
        width: side(settings.width),
        height: side(settings.height),
        samples: settings.samples.max(4),
        passes: PassSet::default(),
        encode: false,
    };
    let material = |o: u32| &scene.materials[scene.objects[o as usize].material];
    let opaque = |o: u32| {
        let m = material(o);
        (!m.is_transmissive() && m.alpha_mode != AlphaMode::Blend).then_some(m.side)
    };
    let frame = draw_view(view, run, image, &opaque, None, Recycled::default());
    let target = crate::transmission::TransmissionTarget::new(frame.width, frame.height, frame.color);
    let backs = scene
        .objects
        .iter()
        .any(|o| o.visible && scene.materials[o.material].is_transmissive() && scene.materials[o.material].side == Side::Double);
    if !backs {
        return target;
    }
    let with_backs = |o: u32| {
        let m = material(o);
        match (m.is_transmissive(), m.side) {
            (true, Side::Double) => Some(Side::Back),
            (true, _) => None,
            _ => opaque(o),
        }
    };
    let frame = draw_view(view, run, image, &with_backs, Some(&target), Recycled::default());
    crate::transmission::TransmissionTarget::new(frame.width, frame.height, frame.color)
}

/// Sets up, bins, rasterizes and shades the triangles of the objects
/// `keep` returns a side for (drawn as that side) into an image.
fn draw_view(
    view: &View,
    run: &Run,
    image: Image,
    keep: &(dyn Fn(u32) -> Option<crate::scene::Side> + Sync),
    transmission: Option<&crate::transmission::TransmissionTarget>,
    recycled: Recycled,
) -> Frame {
    let View { scene, camera, view_proj, vertices, draw, shadows, lights } = *view;
    let Image { width, height, samples, passes, encode } = image;
    let (mode, cancel) = (run.mode, run.cancel);
    // A cancelled frame skips its remaining tiles; the caller discards it.
    let cancelled = || cancel.is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed));
    let settings = &scene.renderer;
    let viewport = Viewport { width, height };

    // geometry (clip) + setup, in parallel over chunks, then concatenated in
    // order, in parallel, into one list. The lists are kept from frame to frame
    // (`SetupBuffers`), so a frame like the last one writes no fresh pages.
    const CHUNK: usize = 4096;
    let perspective = settings.perspective_correct;
    let slot = run.buffers;
    let mut buffers = slot.take();
    let chunks = draw.len().div_ceil(CHUNK);
    buffers.chunks.truncate(chunks);
    buffers.chunks.resize_with(chunks, Default::default);
    draw.par_chunks(CHUNK).zip(buffers.chunks.par_iter_mut()).for_each(|(chunk, (raster, shade))| {
        raster.clear();
        shade.clear();
        raster.reserve(chunk.len());
        shade.reserve(chunk.len());
        let mut poly = [ClipVertex { clip: glam::Vec4::ZERO, bary: Vec3::ZERO }; MAX_CLIPPED + 3];
        for t in chunk {
            let Some(side) = keep(t.object) else { continue };
            let clip = t.vertices.map(|v| vertices.clip[v as usize]);
            let n = clip_triangle(clip, &mut poly);
            if n < 3 {
                continue;
            }
            // The original triangle's planes, computed once it has a sub-triangle
            // that survives culling (about half the triangles do not); a
            // triangle without planes is dropped whole, as before.
            let mut planes: Option<Option<[[f64; 3]; 3]>> = None;
            for k in 1..n - 1 {
                let sub = [poly[0], poly[k], poly[k + 1]];
                let Some(snapped) = Snapped::new(sub, viewport, |front| side_keeps(side, front)) else { continue };
                let p = if perspective {
                    match planes.get_or_insert_with(|| perspective_planes(clip, viewport)) {
                        Some(p) => Some(&*p),
                        None => break,
                    }
                } else {
                    None
                };
                let (r, s) = snapped.finish(p, t.object, t.vertices);
                raster.push(r);
                shade.push(s);
            }
        }
    });
    let (raster_tris, shade_tris) = buffers.concatenate();
    // bin
    let mut bins = bin_triangles(&raster_tris, width, height);
    let layered = crate::alpha::take_layered(
        &mut bins.lists,
        &shade_tris,
        vertices,
        &scene.objects,
        &scene.materials,
        camera.position,
    );

    // raster + shade per tile
    let ctx = ShadeContext {
        vertices,
        triangles: &shade_tris,
        objects: &scene.objects,
        materials: &scene.materials,
        lights,
        camera_position: camera.position,
        camera_forward: camera.forward(),
        orthographic: camera.is_orthographic(),
        view_rotation: glam::Mat3::from_mat4(camera.view_matrix()),
        background: settings.background,
        environment: scene.environment.as_deref(),
        background_rays: scene.environment.as_ref().filter(|e| e.show_background).map(|_| {
            crate::environment::BackgroundRays {
                inv_view_proj: view_proj.inverse(),
                width: width as f32,
                height: height as f32,
            }
        }),
        shadows,
        view_proj,
        transmission,
    };
    // The frame's images: reused from an earlier frame of the same size, or
    // zeroed by the allocator (fresh pages for large images, so their first
    // touch happens in the tile tasks, in parallel).
    let n = (width * height) as usize;
    let channels = shadows.channels.len();
    let mut reused = false;
    let r = &mut reused;
    let Recycled { color, depth, uv, normal, object_id, albedo, shadow, srgb8, background } = recycled;
    let color = reuse_or_zeroed(Some(color), n, r);
    let depth = passes.depth.then(|| reuse_or_zeroed(depth, n, r));
    let uv = passes.uv.then(|| reuse_or_zeroed(uv, n, r));
    let normal = passes.normal.then(|| reuse_or_zeroed(normal, n, r));
    let object_id = passes.object_id.then(|| reuse_or_zeroed(object_id, n, r));
    let albedo = passes.albedo.then(|| reuse_or_zeroed(albedo, n, r));
    let shadow = passes.shadow.then(|| reuse_or_zeroed(shadow, n * channels, r));
    let srgb8 = if encode { reuse_or_zeroed(Some(srgb8), n * 3, r) } else { Vec::new() };
    let background = ctx.background_rays.is_none().then(|| (settings.background, reuse_or_zeroed(background, n, r)));
    let mut frame = Frame {
        width,
        height,
        color,
        depth,
        uv,
        normal,
        object_id,
        albedo,
        shadow,
        shadow_channels: channels,
        light_depth: if passes.light_depth {
            (0..channels).map(|c| shadows.depth_image(c)).collect()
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
        srgb8,
        srgb8_encoding: (settings.tone_mapping, settings.exposure),
        flat_background: background,
    };
    fn base<T>(image: &mut Option<Vec<T>>) -> *mut T {
        image.as_mut().map_or(std::ptr::null_mut(), |v| v.as_mut_ptr())
    }
    let images = ImagePointers {
        width: width as usize,
        height: height as usize,
        color: frame.color.as_mut_ptr(),
        depth: base(&mut frame.depth),
        uv: base(&mut frame.uv),
        normal: base(&mut frame.normal),
        object_id: base(&mut frame.object_id),
        albedo: base(&mut frame.albedo),
        shadow: base(&mut frame.shadow),
        shadow_channels: channels,
        srgb8: if encode { frame.srgb8.as_mut_ptr() } else { std::ptr::null_mut() },
        background_weight: frame.flat_background.as_mut().map_or(std::ptr::null_mut(), |(_, w)| w.as_mut_ptr()),
        background: settings.background,
    };

    // raster + shade + resolve + encode per tile, each written in place into
    // its rectangle of the frame's images.
    let offsets = sample_offsets(samples);
    (0..bins.tile_count()).into_par_iter().for_each(|tile| {
        if cancelled() {
            return;
        }
        let tx = tile as u32 % bins.tiles_x;
        let ty = tile as u32 / bins.tiles_x;
        let (x0, y0) = (tx * TILE_SIZE, ty * TILE_SIZE);
        let tw = TILE_SIZE.min(width - x0);
        let th = TILE_SIZE.min(height - y0);
        // SAFETY: `images` points at the frame's images, each of `n` pixels
        // (`n * channels` shadow values, `3 n` bytes), which are neither moved
        // nor otherwise accessed until this loop ends; each tile index runs
        // once and tiles are disjoint rectangles inside the frame, so no two
        // views overlap.
        let mut out = unsafe { TileOutput::from_raw(images, x0 as usize, y0 as usize, tw as usize, th as usize) };
        if reused {
            out.clear_reused();
        }
        let mut vis = VisBuffer::new(tw, th, offsets.len() as u32);
        raster_tile(&mut vis, x0, y0, &raster_tris, &bins.lists[tile], offsets);
        if mode.reference {
            shade_tile(&ctx, &vis, x0, y0, passes, &mut out);
        } else {
            shade_tile_packets(&ctx, &vis, x0, y0, passes, &bins.lists[tile], mode.isa, &mut out);
        }
        if let Some(layers) = &layered {
            let list = &layers[tile];
            crate::alpha::composite_tile(&ctx, &mut vis, &mut out, x0, y0, &raster_tris, list, offsets, passes);
        }
        out.encode_srgb8(settings.tone_mapping, settings.exposure);
    });
    drop(layered);
    drop(bins);
    buffers.give_back(raster_tris, shade_tris, slot);
    frame
}

/// The setup stage's lists, kept between frames: fresh memory costs a page
/// fault per 4 KiB on first touch (about 60 ms a frame for a million
/// triangles), reused memory does not. A [`crate::Renderer`] keeps one set
/// (about 190 bytes per set-up triangle, twice: the chunk lists and the joined
/// list) in its [`SetupBufferSlot`]; a render that finds the slot empty (renders
/// at once on several threads) starts with empty lists.
#[derive(Default)]
pub(crate) struct SetupBuffers {
    /// Per chunk of `DrawTriangle`s, its set-up triangles in order.
    chunks: Vec<(Vec<RasterTriangle>, Vec<ShadeTriangle>)>,
    raster: Vec<RasterTriangle>,
    shade: Vec<ShadeTriangle>,
}

/// Where a renderer keeps its [`SetupBuffers`] and the last frame's shadow-map
/// storage between frames.
#[derive(Default)]
pub(crate) struct SetupBufferSlot {
    setup: std::sync::Mutex<Option<SetupBuffers>>,
    shadow: std::sync::Mutex<Vec<crate::shadow::depth_pass::DepthScratch>>,
}

impl SetupBufferSlot {
    fn take(&self) -> SetupBuffers {
        self.setup.lock().unwrap_or_else(|e| e.into_inner()).take().unwrap_or_default()
    }

    fn take_shadow(&self) -> Vec<crate::shadow::depth_pass::DepthScratch> {
        std::mem::take(&mut *self.shadow.lock().unwrap_or_else(|e| e.into_inner()))
    }

    /// Keeps this frame's shadow-pass storage (only it: what a frame did not
    /// use is freed, so the kept memory follows the last frame).
    fn give_back_shadow(&self, storage: Vec<crate::shadow::depth_pass::DepthScratch>) {
        *self.shadow.lock().unwrap_or_else(|e| e.into_inner()) = storage;
    }

    /// Frees the kept lists and maps.
    pub(crate) fn clear(&self) {
        drop(self.take());
        drop(self.take_shadow());
    }
}

impl SetupBuffers {
    /// Keeps the lists for the next frame; lists far larger than this frame
    /// needed (a big scene before a small one) are freed instead.
    fn give_back(mut self, raster: Vec<RasterTriangle>, shade: Vec<ShadeTriangle>, slot: &SetupBufferSlot) {
        const SLACK: usize = 1 << 16;
        if raster.capacity() <= 4 * raster.len() + SLACK {
            (self.raster, self.shade) = (raster, shade);
        }
        *slot.setup.lock().unwrap_or_else(|e| e.into_inner()) = Some(self);
    }

    /// The chunks' lists concatenated in chunk order, each chunk copied by its
    /// own task into its place in the one list.
    fn concatenate(&mut self) -> (Vec<RasterTriangle>, Vec<ShadeTriangle>) {
        let total = self.chunks.iter().map(|(r, _)| r.len()).sum();
        let (mut raster, mut shade) = (std::mem::take(&mut self.raster), std::mem::take(&mut self.shade));
        raster.clear();
        shade.clear();
        raster.reserve(total);
        shade.reserve(total);
        {
            let mut raster_rest = &mut raster.spare_capacity_mut()[..total];
            let mut shade_rest = &mut shade.spare_capacity_mut()[..total];
            let mut places = Vec::with_capacity(self.chunks.len());
            for (r, s) in &self.chunks {
                let (rd, rtail) = std::mem::take(&mut raster_rest).split_at_mut(r.len());
                let (sd, stail) = std::mem::take(&mut shade_rest).split_at_mut(s.len());
                (raster_rest, shade_rest) = (rtail, stail);
                places.push((rd, sd));
            }
            places.into_par_iter().zip(self.chunks.par_iter()).for_each(|((rd, sd), (r, s))| {
                for (d, t) in rd.iter_mut().zip(r) {
                    d.write(*t);
                }
                for (d, t) in sd.iter_mut().zip(s) {
                    d.write(*t);
                }
            });
        }
        // SAFETY: the chunks' lengths sum to `total`, and every one of the first
        // `total` elements was written above (each chunk's slice in full).
        unsafe {
            raster.set_len(total);
            shade.set_len(total);
        }
        (raster, shade)
    }
}

/// Types for which all-zero bytes are a valid value.
///
/// # Safety
/// Implement only for such types.
unsafe trait Zeroable {}
// SAFETY: plain floats and integers, and glam vectors of f32 (repr(C) or SIMD, no padding).
unsafe impl Zeroable for u8 {}
unsafe impl Zeroable for u32 {}
unsafe impl Zeroable for f32 {}
unsafe impl Zeroable for Vec2 {}
unsafe impl Zeroable for Vec3 {}

/// `n` zero values from the allocator's zeroed memory: for large images fresh
/// pages that the OS zeroes on first touch, so nothing is written here.
fn zeroed<T: Zeroable>(n: usize) -> Vec<T> {
    if n == 0 || size_of::<T>() == 0 {
        return Vec::new();
    }
    let layout = std::alloc::Layout::array::<T>(n).expect("image size is bounded");
    // SAFETY: the layout has a non-zero size; the memory is zeroed, which is a
    // valid `T` (`Zeroable`), and allocated by the global allocator with `T`'s
    // layout for `n` elements, as `Vec::from_raw_parts` requires.
    unsafe {
        let ptr = std::alloc::alloc_zeroed(layout).cast::<T>();
        if ptr.is_null() {
            std::alloc::handle_alloc_error(layout);
        }
        Vec::from_raw_parts(ptr, n, n)
    }
}
