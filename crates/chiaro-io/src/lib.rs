//! Chiaro's file formats: scene files, images in and out.

pub mod image;
pub mod obj;
pub mod scene_file;

pub use scene_file::{SceneError, SceneFormat, load_scene, parse_scene};
