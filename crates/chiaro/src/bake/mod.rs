//! Tools that make maps: `height_to_normal` (a height image to a tangent-space
//! normal map) and `baker` (a high-poly mesh's normals baked onto a low-poly
//! mesh's uv layout, through the ray queries of `bvh`).

pub mod baker;
pub mod bvh;
pub mod height_to_normal;

/// A normal's 8-bit RGB texel and back, as normal maps store them (the
/// lecture's `c / 127.5 - 1` decode; see `shade::normal_map`).
pub use crate::shade::normal_map::{decode as decode_normal, encode8 as encode_normal8};
pub use baker::{BakeError, BakeOptions, BakeSpace, BakedMap, bake_normals};
pub use height_to_normal::{GreenAxis, HeightToNormal, height_to_normal};
