//! Chiaro: a fast, deterministic CPU rasterizer with a three.js-like scene model.
//!
//! Build a [`Scene`] (objects with a [`Mesh`] and a [`Material`], [`Light`]s,
//! a [`Camera`] and the image settings in [`RendererSettings`]), keep a
//! [`Renderer`], and render [`Frame`]s: linear colour, 8-bit sRGB, and the
//! passes a [`PassSet`] asks for (depth, normals, uv, object ids, shadow
//! masks, the lights' depth maps). The same scene gives the same bytes for
//! any thread count and instruction set.
//!
//! ```
//! use std::sync::Arc;
//! use chiaro::primitives::BoxGeometry;
//! use chiaro::{Camera, Light, LightKind, Material, Object, PassSet, Renderer, Scene};
//! use glam::Vec3;
//!
//! let mut scene = Scene::default();
//! scene.renderer.width = 64;
//! scene.renderer.height = 48;
//! scene.materials.push(Material { color: Vec3::new(0.8, 0.2, 0.1), ..Material::default() });
//! scene.objects.push(Object::new("box", Arc::new(BoxGeometry::default().mesh()), 0));
//! scene.lights.push(Light::new(LightKind::Directional { target: Vec3::ZERO }, Vec3::ONE, 2.0, Vec3::new(1.0, 2.0, 3.0)));
//! scene.camera = Camera { position: Vec3::new(2.0, 1.5, 3.0), look_at: Vec3::ZERO, ..Camera::default() };
//!
//! let renderer = Renderer::builder().threads(1).build()?;
//! let frame = renderer.render(&scene, &scene.camera, PassSet { depth: true, ..PassSet::default() })?;
//! let centre = (24 * 64 + 32) as usize;
//! assert!(frame.depth.as_ref().unwrap()[centre].is_finite()); // the box covers the centre
//! assert_eq!(frame.srgb8().len(), 64 * 48 * 3);
//! # Ok::<(), chiaro::RenderError>(())
//! ```
//!
//! Loading scene files, glTF and OBJ assets and writing images is the
//! `chiaro-io` crate's job; the `chiaro` command line sits on both.
//!
//! Two examples in `crates/chiaro/examples/` show the whole path:
//! `build_scene.rs` builds a scene with [`primitives`], a procedural
//! checker [`Texture`] and a shadow-casting directional light, and writes a
//! PNG; `gltf_views.rs` loads a glTF with `chiaro-io` and renders several
//! views around it with one [`Renderer`]. Run them with
//! `cargo run -p chiaro --example build_scene --release -- OUT_DIR`.
//!
//! The pipeline stages follow one frame (see `docs/architecture.md`):
//! scene -> `geometry` (transform, clip) -> `setup` (fixed point, planes) ->
//! `bin` (tiles) -> `raster` (visibility buffer) -> `shadow` (depth maps,
//! lookups) -> `shade` (packet kernels) -> `alpha` (mask and blend layers) ->
//! `render` (the frame). They are private: the `internals` feature exposes
//! them, without any stability promise, to Chiaro's own property tests and
//! benchmark exporter.
#![warn(missing_docs)]

// The scene model: plain data that imports no pipeline stage.
pub mod camera;
pub mod color;
pub mod environment;
pub mod mesh;
pub mod primitives;
pub mod scene;
pub mod tangent;
pub mod texture;
pub mod tonemap;

// Tools on meshes and maps (normal-map baking, height to normal).
pub mod bake;

/// Declares pipeline stages: private, or public and undocumented with the
/// `internals` feature.
macro_rules! stages {
    ($($(#[$doc:meta])* $name:ident;)*) => {$(
        $(#[$doc])*
        #[cfg(feature = "internals")]
        #[doc(hidden)]
        #[allow(missing_docs)]
        pub mod $name;
        $(#[$doc])*
        #[cfg(not(feature = "internals"))]
        mod $name;
    )*};
}

stages! {
    /// World and clip space: transform, cull, clip.
    geometry;
    /// Fixed-point snapping, edge and attribute planes.
    setup;
    /// Triangles into tiles.
    bin;
    /// Coverage into a visibility buffer.
    raster;
    /// Perspective-correct barycentrics and their derivatives.
    interpolate;
    /// Shadow maps: the light's depth pass and the lookups.
    shadow;
    /// Shading: materials, lights, maps; scalar reference and packet kernels.
    shade;
    /// Alpha mask and blend layers.
    alpha;
    /// The transmission target (the opaque scene behind transmissive
    /// surfaces) and three.js's refraction formulas.
    transmission;
    /// One frame through every stage, and its images.
    render;
    /// Lane types and run-time instruction-set dispatch.
    simd;
}

mod renderer;

#[cfg(test)]
pub(crate) mod test_rng;

pub use camera::{Camera, Intrinsics, PoseConvention, Projection};
pub use environment::Environment;
pub use mesh::Mesh;
pub use render::{Frame, MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE, MAX_SHADOW_TEXELS, MAX_THREADS, RenderError, RenderStats};
pub use renderer::{Renderer, RendererBuilder};
pub use scene::{
    AlphaMode, Light, LightKind, LightShadow, Material, MaterialKind, NamedCamera, NormalMapType, Object,
    RendererSettings, Scene, ShadowFrustum, ShadowMapSettings, ShadowType, Side, StandardParams, Transform,
};
pub use shade::PassSet;
pub use simd::{Isa, SimdError, SimdPath};
pub use tangent::TangentSource;
pub use texture::{ColorSpace, Texture, TextureMap};
pub use tonemap::ToneMapping;
