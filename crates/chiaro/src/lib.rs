//! Chiaro: a deterministic CPU rasterizer with a three.js-like scene model.
//!
//! The modules follow the pipeline (see `docs/architecture.md`):
//! `prepare` -> `geometry` -> `setup` -> `bin` -> `raster` -> `shade` -> `resolve`.

pub mod mesh;
pub mod primitives;
pub mod texture;
