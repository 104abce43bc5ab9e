//! Chiaro's file formats: scene files, images in and out.

pub mod asset;
pub mod fuzz_entry;
pub mod gltf;
pub mod hdr;
pub mod image;
pub mod input_file;
pub mod job;
pub mod memory_budget;
pub mod mtl;
pub mod obj;
pub mod obj_check;
mod panic_guard;
pub mod paths;
pub mod scene_file;
pub mod stage;

pub use scene_file::{
    LoadedScene, SceneError, SceneFileCache, SceneFormat, load_scene, load_scene_reporting, load_scene_with,
    parse_scene, parse_scene_cached, parse_scene_with,
};
