//! Builds a scene in code, renders it and writes a PNG.
//!
//! A box, a sphere and a floor plane with three.js primitives, a Phong
//! material whose colour map is a checkerboard made here, a directional light
//! that casts shadows, and one render with [`chiaro::Renderer`].
//!
//! ```text
//! cargo run -p chiaro --example build_scene --release -- [OUT_DIR]
//! ```
//!
//! Writes `OUT_DIR/build_scene.png` (default `OUT_DIR`: `target/examples-out`).

use std::path::PathBuf;
use std::sync::Arc;

use chiaro::primitives::{BoxGeometry, PlaneGeometry, SphereGeometry};
use chiaro::texture::Wrap;
use chiaro::{
    Camera, ColorSpace, Light, LightKind, Material, Object, PassSet, Renderer, Scene, ShadowType, Texture, TextureMap,
};
use glam::{Vec2, Vec3};

/// A `size` x `size` RGBA8 checkerboard of `cells` x `cells` squares, row 0 at the top.
fn checker(size: u32, cells: u32) -> Vec<u8> {
    let cell = size / cells;
    let mut rgba = Vec::with_capacity((size * size * 4) as usize);
    for y in 0..size {
        for x in 0..size {
            let light = (x / cell + y / cell).is_multiple_of(2);
            rgba.extend_from_slice(if light { &[235, 235, 225, 255] } else { &[40, 48, 64, 255] });
        }
    }
    rgba
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out_dir = std::env::args_os().nth(1).map(PathBuf::from).unwrap_or_else(default_out_dir);
    std::fs::create_dir_all(&out_dir)?;

    let mut scene = Scene::default();
    scene.renderer.width = 800;
    scene.renderer.height = 450;
    scene.renderer.samples = 4;
    scene.renderer.background = Vec3::new(0.05, 0.06, 0.08);
    // three.js: renderer.shadowMap.enabled = true (PCF filtering is the default).
    scene.renderer.shadow_map.enabled = true;
    scene.renderer.shadow_map.kind = ShadowType::Pcf;

    // A checker colour map, decoded from sRGB like three.js's SRGBColorSpace,
    // repeated twice across the floor.
    let texture = Arc::new(Texture::from_rgba8(256, 256, &checker(256, 8), ColorSpace::Srgb)?);
    let mut floor_map = TextureMap::new(texture.clone());
    floor_map.sampler = floor_map.sampler.with_wrap(Wrap::Repeat);
    floor_map.sampler.anisotropy = 8;
    floor_map.transform.repeat = Vec2::splat(2.0);

    // Materials: a checkered Phong floor, a checkered box and a shiny red sphere.
    scene.materials.push(Material { name: "floor".into(), map: Some(floor_map), ..Material::default() });
    scene.materials.push(Material { name: "box".into(), map: Some(TextureMap::new(texture)), ..Material::default() });
    scene.materials.push(Material {
        name: "sphere".into(),
        color: Vec3::new(0.8, 0.1, 0.05),
        specular: Vec3::splat(0.3),
        shininess: 80.0,
        ..Material::default()
    });

    // Objects: three.js primitives, placed with their transforms.
    let plane = PlaneGeometry { width: 10.0, height: 10.0, ..PlaneGeometry::default() };
    let mut floor = Object::new("floor", Arc::new(plane.mesh()), 0);
    floor.transform.rotation.x = -std::f32::consts::FRAC_PI_2; // the plane faces +z; lay it flat, facing +y
    floor.receive_shadow = true;
    scene.objects.push(floor);

    let mut cube = Object::new("box", Arc::new(BoxGeometry::default().mesh()), 1);
    cube.transform.position = Vec3::new(-0.9, 0.5, 0.0);
    cube.transform.rotation.y = 0.5;
    cube.cast_shadow = true;
    cube.receive_shadow = true;
    scene.objects.push(cube);

    let sphere = SphereGeometry { radius: 0.6, width_segments: 48, height_segments: 24, ..SphereGeometry::default() };
    let mut ball = Object::new("sphere", Arc::new(sphere.mesh()), 2);
    ball.transform.position = Vec3::new(0.9, 0.6, 0.3);
    ball.cast_shadow = true;
    ball.receive_shadow = true;
    scene.objects.push(ball);

    // Lights: a soft ambient fill and a directional sun that casts shadows.
    scene.lights.push(Light::new(LightKind::Ambient, Vec3::ONE, 0.25, Vec3::ZERO));
    let mut sun = Light::new(LightKind::Directional { target: Vec3::ZERO }, Vec3::ONE, 2.5, Vec3::new(-4.0, 6.0, 1.0));
    sun.cast_shadow = true;
    sun.shadow.map_size = 1024;
    sun.shadow.auto_fit = true; // fit the orthographic shadow camera to what the view needs
    scene.lights.push(sun);

    scene.camera =
        Camera { position: Vec3::new(3.0, 2.5, 4.5), look_at: Vec3::new(0.0, 0.4, 0.0), ..Camera::default() };

    // One renderer (it owns its thread pool) renders as many frames as you like.
    let renderer = Renderer::new()?;
    let frame = renderer.render(&scene, &scene.camera, PassSet::default())?;

    let path = out_dir.join("build_scene.png");
    chiaro_io::image::write_png_rgb8(&path, frame.width, frame.height, &frame.srgb8())?;
    println!(
        "wrote {} ({}x{}, {} triangles, {} threads, {} path)",
        path.display(),
        frame.width,
        frame.height,
        frame.stats.input_triangles,
        renderer.threads(),
        renderer.isa()
    );
    Ok(())
}

/// `target/examples-out` in the workspace (never the repository root itself).
fn default_out_dir() -> PathBuf {
    let workspace = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).ancestors().nth(2).expect("crates/chiaro");
    workspace.join("target").join("examples-out")
}
