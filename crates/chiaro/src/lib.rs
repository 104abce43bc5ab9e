//! Chiaro: a deterministic CPU rasterizer with a three.js-like scene model.
//!
//! The modules follow the pipeline (see `docs/architecture.md`):
//! scene -> `geometry` (transform, clip) -> `setup` (fixed point, planes) ->
//! `bin` (tiles) -> `raster` (visibility buffer) -> `shade` -> `render` (resolve).

pub mod alpha;
pub mod bake;
pub mod bin;
pub mod camera;
pub mod color;
pub mod environment;
pub mod geometry;
pub mod mesh;
pub mod primitives;
pub mod raster;
pub mod render;
mod renderer;
pub mod scene;
pub mod setup;
pub mod shade;
pub mod shadow;
pub mod simd;
pub mod tangent;
pub mod texture;
pub mod tonemap;

#[cfg(test)]
pub(crate) mod test_rng;

pub use camera::{Camera, Intrinsics, PoseConvention, Projection};
pub use mesh::Mesh;
pub use render::{Frame, RenderError};
pub use renderer::{Renderer, RendererBuilder};
pub use scene::{
    AlphaMode, Light, LightKind, Material, MaterialKind, Object, RendererSettings, Scene, Side, Transform,
};
pub use shade::PassSet;
pub use shadow::{LightShadow, ShadowFrustum, ShadowMapSettings, ShadowType};
