//! `chiaro demo`: the lecture's demos, written as scene files, textures and images.
//!
//! The scene files are the ones in `examples/` (embedded), and their textures are
//! made here by code, so the demo runs anywhere and `examples/textures/` can be
//! regenerated and checked (`tests/examples.rs`).

use std::path::Path;

use anyhow::{Context, Result};
use chiaro::PassSet;
use chiaro_io::image::{PassKind, write_pass, write_png_rgb8, write_png_rgba8};

use crate::render_cmd::frame_pass;

/// Embedded example scenes: (file name, text).
pub const SCENES: [(&str, &str); 4] = [
    ("checker-floor.toml", include_str!("../../../examples/checker-floor.toml")),
    ("primitives.toml", include_str!("../../../examples/primitives.toml")),
    ("shadows.toml", include_str!("../../../examples/shadows.toml")),
    ("stone-wall.toml", include_str!("../../../examples/stone-wall.toml")),
];

/// A procedural texture: (file name, width, height, RGBA8 pixels, row 0 at the top).
pub struct Procedural {
    pub name: &'static str,
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

/// An 8x8 checkerboard of white and dark slate, 32 px cells.
pub fn checker() -> Procedural {
    let (w, h, cell) = (256u32, 256u32, 32u32);
    let mut rgba = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            let light = ((x / cell) + (y / cell)) % 2 == 0;
            rgba.extend_from_slice(if light { &[235, 235, 225, 255] } else { &[40, 48, 64, 255] });
        }
    }
    Procedural { name: "checker.png", width: w, height: h, rgba }
}

/// A uv test grid: red grows with u, green with v (v = 0 at the bottom row, as
/// three.js samples it), white lines every 1/8 and a marker in the (0,0) corner.
pub fn uv_grid() -> Procedural {
    let (w, h) = (512u32, 512u32);
    let mut rgba = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            let u = (x as f32 + 0.5) / w as f32;
            let v = 1.0 - (y as f32 + 0.5) / h as f32;
            let line = x % 64 < 3 || y % 64 < 3;
            let corner = u < 0.125 && v < 0.125;
            let px = if corner {
                [250, 250, 60, 255]
            } else if line {
                [245, 245, 245, 255]
            } else {
                [(40.0 + 200.0 * u) as u8, (40.0 + 200.0 * v) as u8, 150, 255]
            };
            rgba.extend_from_slice(&px);
        }
    }
    Procedural { name: "uvgrid.png", width: w, height: h, rgba }
}

pub fn textures() -> Vec<Procedural> {
    let mut all = vec![checker(), uv_grid()];
    all.extend(crate::stone_wall::textures());
    all
}

/// Writes the procedural textures into `dir`.
pub fn write_textures(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for t in textures() {
        write_png_rgba8(&dir.join(t.name), t.width, t.height, &t.rgba)?;
    }
    Ok(())
}

pub fn run(out: &Path, threads: usize) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write_textures(&out.join("textures"))?;
    for (name, text) in SCENES {
        let path = out.join(name);
        chiaro_io::image::write_atomic(&path, |w| w.write_all(text.as_bytes()))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let renderer = chiaro::Renderer::builder().threads(threads).build()?;
    let render = |scene: &chiaro::Scene, passes| renderer.render(scene, &scene.camera, passes);
    let with_uv = PassSet { uv: true, ..PassSet::default() };

    // Perspective-correct vs affine, side by side, with their uv passes.
    let scene_path = out.join("checker-floor.toml");
    let mut scene = chiaro_io::load_scene(&scene_path)?;
    let correct = render(&scene, with_uv)?;
    scene.renderer.perspective_correct = false;
    let affine = render(&scene, with_uv)?;
    write_png_rgb8(&out.join("texture-perspective.png"), correct.width, correct.height, &correct.srgb8())?;
    write_png_rgb8(&out.join("texture-affine.png"), affine.width, affine.height, &affine.srgb8())?;
    write_pass(&out.join("uv-perspective.png"), &frame_pass(&correct, PassKind::Uv))?;
    write_pass(&out.join("uv-affine.png"), &frame_pass(&affine, PassKind::Uv))?;
    let (w, h) = (correct.width as usize, correct.height as usize);
    let (a, b) = (correct.srgb8(), affine.srgb8());
    let gap = 8;
    let cw = 2 * w + gap;
    let mut side = vec![255u8; cw * h * 3];
    for y in 0..h {
        side[y * cw * 3..][..w * 3].copy_from_slice(&a[y * w * 3..][..w * 3]);
        side[(y * cw + w + gap) * 3..][..w * 3].copy_from_slice(&b[y * w * 3..][..w * 3]);
    }
    write_png_rgb8(&out.join("texture-perspective-vs-affine.png"), cw as u32, h as u32, &side)?;

    let scene = chiaro_io::load_scene(&out.join("primitives.toml"))?;
    let frame = render(&scene, PassSet::default())?;
    write_png_rgb8(&out.join("primitives.png"), frame.width, frame.height, &frame.srgb8())?;

    // Shadows: the image, each light's depth map and the shadow mask, and the five filters.
    let mut scene = chiaro_io::load_scene(&out.join("shadows.toml"))?;
    let views = PassSet { shadow: true, light_depth: true, ..PassSet::default() };
    let frame = render(&scene, views)?;
    write_png_rgb8(&out.join("shadows.png"), frame.width, frame.height, &frame.srgb8())?;
    write_pass(&out.join("shadows-mask.png"), &frame_pass(&frame, PassKind::Shadow))?;
    for k in 0..frame.light_depth.len() {
        write_pass(
            &out.join(format!("shadows-light-depth-{k}.png")),
            &crate::render_cmd::light_depth_pass(&frame, k)?,
        )?;
    }
    for kind in chiaro::ShadowType::ALL {
        scene.renderer.shadow_map.kind = kind;
        let frame = render(&scene, PassSet::default())?;
        let path = out.join(format!("shadows-{}.png", kind.name()));
        write_png_rgb8(&path, frame.width, frame.height, &frame.srgb8())?;
    }

    // The stone wall under a point light circling the cubes.
    let mut scene = chiaro_io::load_scene(&out.join("stone-wall.toml"))?;
    let moving = scene.lights.len() - 1;
    for frame in 0..4 {
        let angle = frame as f32 * std::f32::consts::FRAC_PI_2 - 0.6;
        scene.lights[moving].position = glam::Vec3::new(3.0 * angle.sin(), 1.5, 3.0 * angle.cos());
        let image = render(&scene, PassSet::default())?;
        let path = out.join(format!("stone-wall-{frame}.png"));
        write_png_rgb8(&path, image.width, image.height, &image.srgb8())?;
    }

    eprintln!("demo images written to {}", out.display());
    Ok(())
}
