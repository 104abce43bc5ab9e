//! Loads a glTF model with `chiaro-io` and renders views around it with one
//! [`chiaro::Renderer`], writing a PNG per view.
//!
//! ```text
//! cargo run -p chiaro --example gltf_views --release -- [OUT_DIR] [MODEL.gltf|MODEL.glb]
//! ```
//!
//! An argument ending in `.gltf` or `.glb` is the model (default: the
//! `BoxTextured.glb` sample in `crates/chiaro-io/tests/data/gltf`), the other
//! the output folder (default `target/examples-out`). Writes
//! `OUT_DIR/<model>_view_<k>.png` for six views on a circle around the model,
//! and `OUT_DIR/<model>_camera_<k>.png` for each camera the file defines.

use std::f32::consts::TAU;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use chiaro::camera::Projection;
use chiaro::{Camera, Environment, Light, LightKind, PassSet, Renderer, Scene, Transform};
use chiaro_io::gltf::{LoadOptions, load_gltf};
use glam::Vec3;

const VIEWS: usize = 6;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).ancestors().nth(2).expect("crates/chiaro");
    let mut model = workspace.join("crates/chiaro-io/tests/data/gltf/BoxTextured/BoxTextured.glb");
    let mut out_dir = workspace.join("target").join("examples-out");
    for arg in std::env::args_os().skip(1).map(PathBuf::from) {
        match arg.extension().and_then(|e| e.to_str()) {
            Some("gltf" | "glb") => model = arg,
            _ => out_dir = arg,
        }
    }
    std::fs::create_dir_all(&out_dir)?;

    // The asset: meshes in its own world space, glTF (standard) materials,
    // cameras and KHR_lights_punctual lights.
    let asset = load_gltf(&model, &LoadOptions::default())?;
    for warning in &asset.warnings {
        eprintln!("warning: {warning}");
    }
    let (lo, hi) = asset.bounds().ok_or("the model has no vertices")?;
    let center = (lo + hi) * 0.5;
    let radius = ((hi - lo).length() * 0.5).max(1e-3);

    let mut scene = Scene::default();
    scene.renderer.width = 640;
    scene.renderer.height = 480;
    scene.renderer.samples = 4;
    scene.renderer.background = Vec3::splat(0.02);
    scene.renderer.tone_mapping = chiaro::ToneMapping::Neutral;
    scene.renderer.shadow_map.enabled = true;
    // Parts become objects that cast and receive shadows, with the asset's materials.
    asset.add_to_scene(&mut scene, "model", Transform::default(), None);
    // Image-based light for the standard materials, the file's own lights, and a key light.
    scene.environment = Some(Arc::new(Environment::neutral()));
    scene.lights.extend(asset.lights.iter().copied());
    let mut key = Light::new(
        LightKind::Directional { target: center },
        Vec3::ONE,
        2.0,
        center + Vec3::new(1.0, 2.0, 1.5) * radius * 2.0,
    );
    key.cast_shadow = true;
    key.shadow.map_size = 1024;
    key.shadow.auto_fit = true;
    scene.lights.push(key);

    // Cameras on a circle around the model, 25° above it, far enough for the
    // bounding sphere to fit the vertical field of view.
    let fov_y = 45f32.to_radians();
    let distance = radius / (fov_y * 0.5).sin() * 1.1;
    let elevation = 25f32.to_radians();
    let mut cameras: Vec<(String, Camera)> = (0..VIEWS)
        .map(|k| {
            let azimuth = k as f32 / VIEWS as f32 * TAU;
            let dir = Vec3::new(azimuth.sin() * elevation.cos(), elevation.sin(), azimuth.cos() * elevation.cos());
            let camera = Camera {
                projection: Projection::Perspective { fov_y },
                near: (distance - radius).max(distance * 1e-3) * 0.5,
                far: (distance + radius) * 2.0,
                position: center + dir * distance,
                look_at: center,
                up: Vec3::Y,
            };
            (format!("view_{k}"), camera)
        })
        .collect();
    cameras.extend(asset.cameras.iter().map(|c| (c.name.clone(), c.camera)));

    // One renderer for every view: its thread pool and working buffers are reused.
    let renderer = Renderer::new()?;
    let stem = model.file_stem().and_then(|s| s.to_str()).unwrap_or("model");
    for (name, camera) in &cameras {
        let frame = renderer.render(&scene, camera, PassSet::default())?;
        let path = out_dir.join(format!("{stem}_{name}.png"));
        chiaro_io::image::write_png_rgb8(&path, frame.width, frame.height, &frame.srgb8())?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
