//! `chiaro demo`: the lecture's demos, written as scene files, textures and images.
//!
//! The scene files are the ones in `examples/` (embedded), and their textures are
//! made here by code, so the demo runs anywhere and `examples/textures/` can be
//! regenerated and checked (`tests/examples.rs`).

use std::path::Path;

use anyhow::{Context, Result};
use chiaro::PassSet;
use chiaro_io::image::{PassKind, write_pass, write_png_rgb8, write_png_rgba8};

use crate::label::{Rgb8, draw_label, draw_label_centred, text_height};
use chiaro_io::job::frame_pass;

/// Azimuths (degrees, 0 = in front of the cubes) of the stone wall's moving light, one per frame.
pub const STONE_WALL_LIGHT: [f32; 4] = [-75.0, -30.0, 30.0, 75.0];

fn write_rgb8(path: &Path, img: &Rgb8) -> Result<()> {
    write_png_rgb8(path, img.width as u32, img.height as u32, &img.pixels)?;
    Ok(())
}

/// Images side by side with a gap, each labelled at its top left.
fn labelled_row(images: &[(Rgb8, &str)], scale: usize) -> Rgb8 {
    let gap = 8;
    let h = images.iter().map(|(i, _)| i.height).max().unwrap_or(0);
    let w = images.iter().map(|(i, _)| i.width).sum::<usize>() + gap * images.len().saturating_sub(1);
    let mut out = Rgb8::new(w, h, [255, 255, 255]);
    let mut x = 0;
    for (img, label) in images {
        out.blit(img, x, 0);
        draw_label(&mut out, x + 8, 8, label, scale);
        x += img.width + gap;
    }
    out
}

/// The pixel column and row of world point `p` in the scene's camera.
fn project(scene: &chiaro::Scene, p: glam::Vec3) -> (usize, usize) {
    let cam = &scene.camera;
    let (w, h) = (scene.renderer.width as f32, scene.renderer.height as f32);
    let fov = match cam.projection {
        chiaro::Projection::Perspective { fov_y } => fov_y,
        _ => 1.0,
    };
    // The pinhole projection in the camera's basis (forward, right, up).
    let forward = (cam.look_at - cam.position).normalize();
    let right = forward.cross(cam.up).normalize();
    let up = right.cross(forward);
    let d = p - cam.position;
    let t = (fov * 0.5).tan() * d.dot(forward);
    let (nx, ny) = (d.dot(right) / (t * w / h), d.dot(up) / t);
    (((nx * 0.5 + 0.5) * w).clamp(0.0, w - 1.0) as usize, ((0.5 - ny * 0.5) * h).clamp(0.0, h - 1.0) as usize)
}

/// The filter settings of the contact sheet: VSM with a wider blur, so its
/// softness shows (three.js users set `shadow.radius` and `blurSamples`).
pub fn sheet_settings(scene: &mut chiaro::Scene, kind: chiaro::ShadowType) {
    scene.renderer.shadow_map.kind = kind;
    for l in scene.lights.iter_mut().filter(|l| l.cast_shadow) {
        (l.shadow.radius, l.shadow.blur_samples) = if kind == chiaro::ShadowType::Vsm { (4.0, 16) } else { (1.0, 8) };
    }
}

/// A point on the ground's penumbra (object 0): the first pixel, scanning
/// rows from the middle down, where the shadow pass crosses 0.5 between two
/// ground pixels.
fn penumbra_point(frame: &chiaro::Frame) -> (usize, usize) {
    let (w, h) = (frame.width as usize, frame.height as usize);
    let shadow = frame.shadow.as_deref().unwrap_or_default();
    let ids = frame.object_id.as_deref().unwrap_or_default();
    let c = frame.shadow_channels.max(1);
    for y in (h / 2..h * 5 / 6).step_by(2) {
        for x in w / 3..w - 1 {
            let (i, j) = (y * w + x, y * w + x + 1);
            let on_ground = ids.get(i) == Some(&0) && ids.get(j) == Some(&0);
            if let (true, Some(&a), Some(&b)) = (on_ground, shadow.get(i * c), shadow.get(j * c))
                && (a - 0.5) * (b - 0.5) <= 0.0
                && a != b
            {
                return (x, y);
            }
        }
    }
    (w / 2, h * 2 / 3)
}

/// A labelled contact sheet of the five filters (basic, PCF, PCF-soft, VSM,
/// PCSS): each render with a magnified inset of the same penumbra region.
pub fn filter_sheet(scene: &chiaro::Scene, renderer: &chiaro::Renderer) -> Result<Rgb8> {
    let mut scene = scene.clone();
    let mut tiles = Vec::new();
    let mut focus = None;
    for kind in chiaro::ShadowType::ALL {
        sheet_settings(&mut scene, kind);
        let passes = PassSet { shadow: true, object_id: true, ..PassSet::default() };
        let frame = renderer.render(&scene, &scene.camera, passes)?;
        let (fx, fy) = *focus.get_or_insert_with(|| penumbra_point(&frame));
        let mut img = Rgb8::from_pixels(frame.width, frame.height, &frame.srgb8());
        // A 32x24 region around the penumbra, 4x, in the bottom right corner.
        let (rw, rh, k) = (32, 24, 4);
        let (rx, ry) = (fx.saturating_sub(rw / 2).min(img.width - rw), fy.saturating_sub(rh / 2).min(img.height - rh));
        let inset = img.magnified(rx, ry, rw, rh, k);
        img.outline(rx.saturating_sub(1), ry.saturating_sub(1), rw + 2, rh + 2, 1, [255, 220, 40]);
        let (ix, iy) = (img.width - inset.width - 6, img.height - inset.height - 6);
        img.blit(&inset, ix, iy);
        img.outline(ix - 2, iy - 2, inset.width + 4, inset.height + 4, 2, [255, 220, 40]);
        let label = match kind {
            chiaro::ShadowType::Basic => "BASIC",
            chiaro::ShadowType::Pcf => "PCF",
            chiaro::ShadowType::PcfSoft => "PCF-SOFT",
            chiaro::ShadowType::Vsm => "VSM (RADIUS 4)",
            chiaro::ShadowType::Pcss => "PCSS",
        };
        tiles.push((img, label));
    }
    // Three on top, two below, on white.
    let (tw, th, gap) = (tiles[0].0.width, tiles[0].0.height, 8);
    let mut sheet = Rgb8::new(3 * tw + 2 * gap, 2 * th + gap, [255, 255, 255]);
    for (i, (img, label)) in tiles.iter().enumerate() {
        let (x, y) = ((i % 3) * (tw + gap), (i / 3) * (th + gap));
        sheet.blit(img, x, y);
        draw_label(&mut sheet, x + 6, y + 6, label, 2);
    }
    let note = "INSETS: THE OUTLINED REGION, 4X";
    draw_label(&mut sheet, 2 * (tw + gap) + 6, th + gap + th / 2 - text_height(2), note, 2);
    Ok(sheet)
}

/// The lecture's "depth mismatch", per camera pixel, for the scene's first
/// shadow-casting light (a directional or spot light): the depth of the point
/// the camera sees, projected into the light's view, the depth the light's map
/// stores at that texel, and the renderer's own decision (basic filter).
pub struct DepthMismatch {
    pub width: usize,
    pub height: usize,
    /// Depth along the light's view axis (world units); NaN where the camera sees nothing.
    pub projected: Vec<f32>,
    /// The map's nearest caster at that texel (+inf where none; NaN where nothing is seen).
    pub stored: Vec<f32>,
    /// The renderer's `shadow` pass says shadowed (< 0.5).
    pub shadowed: Vec<bool>,
    /// The object each pixel sees (the `object_id` pass) and n·l of its
    /// shading normal: the tests check the projected depth on the ground, and
    /// leave out the terminator, where the renderer looks up the smooth surface.
    #[cfg_attr(not(test), allow(dead_code))]
    pub object_id: Vec<u32>,
    #[cfg_attr(not(test), allow(dead_code))]
    pub n_dot_l: Vec<f32>,
    /// The depth range both depth panels are drawn with (near dark, far light).
    pub range: (f32, f32),
}

/// Computes [`DepthMismatch`]: the world point of each pixel comes from the
/// depth pass and the camera's inverse view-projection, and is projected with
/// the light view the renderer built (`ShadowSet::prepare`, the same maps).
pub fn depth_mismatch(scene: &chiaro::Scene, renderer: &chiaro::Renderer) -> Result<DepthMismatch> {
    let mut scene = scene.clone();
    scene.renderer.shadow_map.kind = chiaro::ShadowType::Basic;
    // One sample per pixel (a pixel is one point), at two thirds of the size for three panels.
    scene.renderer.samples = 1;
    scene.renderer.width = scene.renderer.width * 2 / 3;
    scene.renderer.height = scene.renderer.height * 2 / 3;
    // Only the first casting light keeps its shadow, so the mask is its alone.
    let mut first = true;
    for l in scene.lights.iter_mut().filter(|l| l.cast_shadow) {
        l.cast_shadow = std::mem::take(&mut first);
    }
    // Every receiver is drawn into the map too, so the stored depth is the
    // whole scene's, as in the lecture's figure, and differs only in shadow.
    for o in &mut scene.objects {
        o.cast_shadow |= o.receive_shadow;
    }
    let frame = renderer.render(
        &scene,
        &scene.camera,
        PassSet { depth: true, shadow: true, object_id: true, normal: true, ..PassSet::default() },
    )?;
    let set = chiaro::shadow::ShadowSet::prepare(&scene, &scene.camera);
    let maps = set
        .channels
        .first()
        .and_then(|&k| set.direct[k].as_ref())
        .filter(|m| !m.is_cube())
        .context("depth mismatch: the scene needs a shadow-casting directional or spot light")?;
    let (view, map) = (&maps.views[0], &maps.maps[0]);
    let (w, h) = (frame.width as usize, frame.height as usize);
    let cam = &scene.camera;
    let clip_from_world = (cam.projection_matrix(frame.width, frame.height) * cam.view_matrix()).as_dmat4();
    let world_from_clip = clip_from_world.inverse();
    let (near, far) = (cam.near as f64, cam.far as f64);
    let depth = frame.depth.as_deref().unwrap_or_default();
    let shadow = frame.shadow.as_deref().unwrap_or_default();
    let mut projected = vec![f32::NAN; w * h];
    let mut stored = vec![f32::NAN; w * h];
    let mut range = (f32::INFINITY, f32::NEG_INFINITY);
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let d = depth[i] as f64;
            if !d.is_finite() {
                continue;
            }
            // Along the pixel's ray, view depth runs linearly from near to far.
            let (nx, ny) = (2.0 * (x as f64 + 0.5) / w as f64 - 1.0, 1.0 - 2.0 * (y as f64 + 0.5) / h as f64);
            let a = world_from_clip.project_point3(glam::DVec3::new(nx, ny, -1.0));
            let b = world_from_clip.project_point3(glam::DVec3::new(nx, ny, 1.0));
            let p = (a + (b - a) * ((d - near) / (far - near))).as_vec3();
            let (tx, ty, pd) = view.to_texel(view.view.transform_point3(p));
            let inside = tx >= 0.0 && ty >= 0.0 && tx < view.size as f32 && ty < view.size as f32;
            projected[i] = pd;
            stored[i] = if inside { map.texel(tx as i32, ty as i32) } else { f32::INFINITY };
            range = (range.0.min(pd), range.1.max(pd));
        }
    }
    let shadowed = (0..w * h).map(|i| shadow.get(i).is_some_and(|&v| v < 0.5)).collect();
    let object_id = frame.object_id.unwrap_or_default();
    let to_light = maps.to_light.unwrap_or(glam::Vec3::ZERO);
    let n_dot_l = frame.normal.unwrap_or_default().iter().map(|n| n.dot(to_light)).collect();
    Ok(DepthMismatch { width: w, height: h, projected, stored, shadowed, object_id, n_dot_l, range })
}

/// The figure: projected depth, stored depth and the decision, labelled.
pub fn depth_mismatch_figure(m: &DepthMismatch) -> Rgb8 {
    let background = [28, 32, 36];
    let grey = |d: f32| {
        let t = ((d - m.range.0) / (m.range.1 - m.range.0).max(1e-6)).clamp(0.0, 1.0);
        let v = (40.0 + 200.0 * t).round() as u8;
        [v, v, v]
    };
    let panel = |f: &dyn Fn(usize) -> [u8; 3]| {
        let mut img = Rgb8::new(m.width, m.height, background);
        for y in 0..m.height {
            for x in 0..m.width {
                let i = y * m.width + x;
                if !m.projected[i].is_nan() {
                    img.fill_rect(x, y, 1, 1, f(i));
                }
            }
        }
        img
    };
    let projected = panel(&|i| grey(m.projected[i]));
    // Texels with no caster read as far as the far end of the scale (and blue, to tell them apart).
    let stored = panel(&|i| if m.stored[i].is_finite() { grey(m.stored[i]) } else { [150, 170, 220] });
    // The lecture's convention: white where the camera's point is not visible to the light.
    let mask = panel(&|i| if m.shadowed[i] { [255, 255, 255] } else { [0, 0, 0] });
    labelled_row(
        &[
            (projected, "CAMERA PIXEL DEPTH, SEEN FROM LIGHT"),
            (stored, "LIGHT MAP: STORED DEPTH"),
            (mask, "WHITE: DEEPER THAN STORED = SHADOW"),
        ],
        2,
    )
}

/// Embedded example scenes: (file name, text).
pub const SCENES: [(&str, &str); 6] = [
    ("checker-floor.toml", include_str!("../../../examples/checker-floor.toml")),
    ("glass.toml", include_str!("../../../examples/glass.toml")),
    ("primitives.toml", include_str!("../../../examples/primitives.toml")),
    ("shadows.toml", include_str!("../../../examples/shadows.toml")),
    ("shadow-filters.toml", include_str!("../../../examples/shadow-filters.toml")),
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
    let halves = [
        (Rgb8::from_pixels(correct.width, correct.height, &correct.srgb8()), "PERSPECTIVE-CORRECT (U/Z, 1/Z)"),
        (Rgb8::from_pixels(affine.width, affine.height, &affine.srgb8()), "AFFINE (U, V IN SCREEN SPACE)"),
    ];
    write_rgb8(&out.join("texture-perspective-vs-affine.png"), &labelled_row(&halves, 2))?;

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
            &chiaro_io::job::light_depth_pass(&frame, k).map_err(|e| e.into_anyhow())?,
        )?;
    }
    for kind in chiaro::ShadowType::ALL {
        // VSM with the contact sheet's wider blur, so the five images differ.
        sheet_settings(&mut scene, kind);
        let frame = render(&scene, PassSet::default())?;
        let path = out.join(format!("shadows-{}.png", kind.name()));
        write_png_rgb8(&path, frame.width, frame.height, &frame.srgb8())?;
    }

    // The lecture's depth mismatch: each pixel's depth seen from the sun beside the sun's map.
    let scene = chiaro_io::load_scene(&out.join("shadows.toml"))?;
    write_rgb8(&out.join("shadows-depth-mismatch.png"), &depth_mismatch_figure(&depth_mismatch(&scene, &renderer)?))?;

    // The five filters on one caster, labelled, each with its penumbra magnified.
    let scene = chiaro_io::load_scene(&out.join("shadow-filters.toml"))?;
    write_rgb8(&out.join("shadows-filters.png"), &filter_sheet(&scene, &renderer)?)?;

    // The stone wall under a point light sweeping low across the cubes, so
    // the relief of the bump- and normal-mapped cubes visibly turns with it.
    let mut scene = chiaro_io::load_scene(&out.join("stone-wall.toml"))?;
    let moving = scene.lights.len() - 1;
    for (frame, degrees) in STONE_WALL_LIGHT.iter().enumerate() {
        let angle = degrees.to_radians();
        scene.lights[moving].position = glam::Vec3::new(3.2 * angle.sin(), 0.6, 3.2 * angle.cos());
        let image = render(&scene, PassSet::default())?;
        let mut img = Rgb8::from_pixels(image.width, image.height, &image.srgb8());
        for (object, label) in scene.objects.iter().zip(["TEXTURE", "+ BUMP MAP", "+ NORMAL MAP"]) {
            let (x, _) = project(&scene, object.transform.position);
            let y = img.height - 34;
            draw_label_centred(&mut img, x, y, label, 2);
        }
        draw_label(&mut img, 8, 8, &format!("LIGHT AT {degrees:+.0} DEG", degrees = degrees), 2);
        write_rgb8(&out.join(format!("stone-wall-{frame}.png")), &img)?;
    }

    eprintln!("demo images written to {}", out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ground pixels of the shadow pass inside a penumbra (neither lit nor
    /// shadowed); the box's own faces, turned from the light, are left out.
    fn penumbra_pixels(kind: chiaro::ShadowType) -> usize {
        let text = SCENES.iter().find(|(n, _)| *n == "shadow-filters.toml").unwrap().1;
        let mut scene =
            chiaro_io::parse_scene(text, chiaro_io::SceneFormat::Toml, Path::new("."), "shadow-filters.toml").unwrap();
        sheet_settings(&mut scene, kind);
        let renderer = chiaro::Renderer::builder().threads(2).build().unwrap();
        let passes = PassSet { shadow: true, object_id: true, ..PassSet::default() };
        let frame = renderer.render(&scene, &scene.camera, passes).unwrap();
        let ids = frame.object_id.unwrap();
        frame.shadow.unwrap().iter().zip(&ids).filter(|&(&s, &id)| id == 0 && s > 0.05 && s < 0.95).count()
    }

    #[test]
    fn the_five_filters_differ_as_three_js_filters_do() {
        let [basic, pcf, soft, vsm, pcss] = chiaro::ShadowType::ALL.map(penumbra_pixels);
        // basic is a hard edge: one compare per pixel, no penumbra at all.
        assert_eq!(basic, 0);
        // PCF-soft's wider disk and PCSS's light size widen PCF's penumbra.
        assert!(pcf > 0 && soft > pcf, "pcf {pcf}, pcf-soft {soft}");
        assert!(pcss > pcf, "pcss {pcss}, pcf {pcf}");
        // VSM's blur at radius 4 (±4 texels) is wider than PCF's radius-1 disk.
        eprintln!("ground penumbra pixels: pcf {pcf}, pcf-soft {soft}, vsm {vsm}, pcss {pcss}");
        assert!(vsm > 2 * pcf, "vsm {vsm}, pcf {pcf}");
    }

    #[test]
    fn depth_mismatch_shows_the_lecture_s_depth_test() {
        let text = SCENES.iter().find(|(n, _)| *n == "shadows.toml").unwrap().1;
        let scene = chiaro_io::parse_scene(text, chiaro_io::SceneFormat::Toml, Path::new("."), "shadows.toml").unwrap();
        let renderer = chiaro::Renderer::builder().threads(2).build().unwrap();
        let m = depth_mismatch(&scene, &renderer).unwrap();
        // The projected depth, checked on the ground (y = 0) against an
        // independent pinhole ray and the sun's axis (its target is the origin).
        let sun = scene.lights.iter().find(|l| l.cast_shadow).unwrap();
        let axis = (-sun.position).normalize().as_dvec3();
        let cam = &scene.camera;
        let forward = (cam.look_at - cam.position).normalize().as_dvec3();
        let right = forward.cross(cam.up.as_dvec3()).normalize();
        let up = right.cross(forward);
        let chiaro::Projection::Perspective { fov_y } = cam.projection else { unreachable!() };
        let t = (fov_y as f64 * 0.5).tan();
        let (w, h) = (m.width, m.height);
        let (mut ground, mut worst) = (0, 0.0f64);
        for y in 0..h {
            for x in 0..w {
                let (nx, ny) = (2.0 * (x as f64 + 0.5) / w as f64 - 1.0, 1.0 - 2.0 * (y as f64 + 0.5) / h as f64);
                let dir = forward + right * (nx * t * w as f64 / h as f64) + up * (ny * t);
                let o = cam.position.as_dvec3();
                let s = -o.y / dir.y;
                let p = o + dir * s;
                let i = y * w + x;
                // Pixels where the camera sees the ground (object 0).
                let seen = m.projected[i];
                let expected = (p - sun.position.as_dvec3()).dot(axis);
                if m.object_id[i] == 0 {
                    assert!(s > 0.0 && p.x.abs() < 10.01 && p.z.abs() < 10.01, "({x}, {y}) is off the ground");
                    ground += 1;
                    worst = worst.max((seen as f64 - expected).abs());
                }
            }
        }
        assert!(ground > w * h / 3, "{ground} ground pixels");
        assert!(worst < 2e-3, "projected depth off by {worst}");
        // The decision: shadowed where the camera's point lies behind the
        // stored caster, lit where it is at or before it.
        // (Facing the light by n·l > 0.25: near the terminator the lookup is made
        // on the smooth surface, shadow::terminator, not at the facet's point.)
        let seen: Vec<usize> = (0..w * h).filter(|&i| !m.projected[i].is_nan() && m.n_dot_l[i] > 0.25).collect();
        let behind: Vec<usize> = seen.iter().copied().filter(|&i| m.projected[i] > m.stored[i] + 0.05).collect();
        let before: Vec<usize> = seen.iter().copied().filter(|&i| m.projected[i] <= m.stored[i] + 1e-3).collect();
        let shadowed: Vec<usize> = seen.iter().copied().filter(|&i| m.shadowed[i]).collect();
        let behind_shadowed = behind.iter().filter(|&&i| m.shadowed[i]).count();
        let before_lit = before.iter().filter(|&&i| !m.shadowed[i]).count();
        let shadowed_behind = shadowed.iter().filter(|&&i| m.projected[i] > m.stored[i] + 1e-3).count();
        eprintln!(
            "depth mismatch: {} behind ({behind_shadowed} shadowed), {} at or before ({before_lit} lit), \
             {} shadowed ({shadowed_behind} behind)",
            behind.len(),
            before.len(),
            shadowed.len()
        );
        assert!(behind.len() > seen.len() / 50 && before.len() > seen.len() / 4);
        assert!(behind_shadowed as f64 >= 0.99 * behind.len() as f64);
        assert!(before_lit as f64 >= 0.99 * before.len() as f64);
        assert!(shadowed_behind as f64 >= 0.99 * shadowed.len() as f64);
        // The figure: three labelled panels, the third white exactly where shadowed.
        let fig = depth_mismatch_figure(&m);
        assert_eq!((fig.width, fig.height), (3 * w + 16, h));
        for y in h / 4..h {
            for x in 0..w {
                let i = y * w + x;
                if !m.projected[i].is_nan() {
                    let white = fig.get(2 * (w + 8) + x, y) == [255, 255, 255];
                    assert_eq!(white, m.shadowed[i], "mask panel at ({x}, {y})");
                }
            }
        }
    }

    #[test]
    fn projection_puts_the_look_at_point_in_the_middle_and_right_to_the_right() {
        let mut scene = chiaro::Scene::default();
        scene.camera.position = glam::Vec3::new(0.0, 1.2, 4.2);
        scene.camera.look_at = glam::Vec3::ZERO;
        (scene.renderer.width, scene.renderer.height) = (960, 400);
        assert_eq!(project(&scene, glam::Vec3::ZERO), (480, 200));
        let (x, _) = project(&scene, glam::Vec3::new(1.5, 0.0, 0.0));
        assert!(x > 600 && x < 959, "{x}");
    }
}
