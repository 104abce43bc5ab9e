//! Tools that make maps: `height_to_normal` (a height image to a tangent-space
//! normal map) and `baker` (a high-poly mesh's normals baked onto a low-poly
//! mesh's uv layout, through the ray queries of `bvh`).

pub mod baker;
pub mod bvh;
pub mod height_to_normal;

pub use baker::{BakeError, BakeOptions, BakeSpace, BakedMap, bake_normals};
pub use height_to_normal::{GreenAxis, HeightToNormal, height_to_normal};
