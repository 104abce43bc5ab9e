//! The peer benchmark (`chiaro bench --peer llvmpipe`): the same prepared scene
//! drawn by Chiaro and by Mesa's llvmpipe (OpenGL, through the Python script in
//! `bench/llvmpipe/`), timed per thread count, with the PSNR between the images.
//!
//! [`export_scene`] writes what the peer draws, so both draw identical
//! geometry: the geometry stage's world-space vertices (positions, normals,
//! uvs, the tangents Chiaro shades with), indices per object, materials and
//! their sampler state, every mip level of each texture as RGBA8, the camera
//! matrices, the lights and the fitted shadow camera. `docs/benchmarks.md`
//! ("Peer: Mesa llvmpipe") describes the files.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use chiaro::shade::lights::{DirectLight, LightSetup};
use chiaro::shadow::ShadowSet;
use chiaro::shadow::camera::ViewLens;
use chiaro::texture::{MagFilter, MinFilter, Texture, TextureMap, Wrap};
use chiaro::{MaterialKind, Scene, Side};
use glam::{Mat4, Vec3};
use serde_json::{Value, json};

/// The export format's version, checked by the peer script.
pub const EXPORT_VERSION: u32 = 1;

/// Peak signal-to-noise ratio (dB) of two 8-bit images of equal length:
/// 10·log10(255² / MSE) over every channel; infinite for identical images.
pub fn psnr(a: &[u8], b: &[u8]) -> f64 {
    assert_eq!(a.len(), b.len(), "images differ in size");
    if a.is_empty() {
        return f64::INFINITY;
    }
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| {
            let d = x as f64 - y as f64;
            d * d
        })
        .sum();
    let mse = sum / a.len() as f64;
    if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0f64 * 255.0 / mse).log10() }
}

/// Exact sRGB encode of a linear value to a byte (the inverse of the decode
/// that made the texture, so level 0 round-trips bit for bit).
fn srgb_byte(c: f32) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let e = if c <= 0.003_130_8 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (e * 255.0 + 0.5) as u8
}

fn linear_byte(c: f32) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

fn mat(m: Mat4) -> Value {
    json!(m.to_cols_array())
}

fn vec3(v: Vec3) -> Value {
    json!([v.x, v.y, v.z])
}

fn write_f32(path: &Path, values: impl Iterator<Item = f32>) -> Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).with_context(|| path.display().to_string())?);
    for v in values {
        w.write_all(&v.to_le_bytes())?;
    }
    w.flush()?;
    Ok(())
}

fn wrap_name(w: Wrap) -> &'static str {
    match w {
        Wrap::Repeat => "repeat",
        Wrap::Clamp => "clamp",
        Wrap::Mirror => "mirror",
    }
}

fn min_name(f: MinFilter) -> &'static str {
    match f {
        MinFilter::Nearest => "nearest",
        MinFilter::Linear => "linear",
        MinFilter::NearestMipmapNearest => "nearest_mipmap_nearest",
        MinFilter::LinearMipmapNearest => "linear_mipmap_nearest",
        MinFilter::NearestMipmapLinear => "nearest_mipmap_linear",
        MinFilter::LinearMipmapLinear => "linear_mipmap_linear",
    }
}

/// Textures written so far, keyed by (image, sRGB), so a shared image is written once.
struct Textures<'a> {
    dir: &'a Path,
    index: HashMap<(usize, bool), usize>,
    list: Vec<Value>,
}

impl Textures<'_> {
    /// The material slot's JSON: its texture (every mip level written as RGBA8,
    /// rows bottom first as GL uploads them), sampler state and uv matrix.
    fn slot(&mut self, map: &TextureMap, srgb: bool) -> Result<Value> {
        let key = (Arc::as_ptr(&map.texture) as usize, srgb);
        let id = match self.index.get(&key) {
            Some(&id) => id,
            None => {
                let id = self.list.len();
                let t: &Texture = &map.texture;
                let mut levels = Vec::new();
                for l in 0..t.level_count() {
                    let level = t.level(l);
                    let (w, h) = (level.width as usize, level.height as usize);
                    let mut bytes = Vec::with_capacity(w * h * 4);
                    for row in level.texels().chunks_exact(w).rev() {
                        for p in row {
                            let enc = if srgb { srgb_byte } else { linear_byte };
                            bytes.extend_from_slice(&[enc(p.x), enc(p.y), enc(p.z), linear_byte(p.w)]);
                        }
                    }
                    let file = format!("texture{id}_level{l}.rgba8");
                    std::fs::write(self.dir.join(&file), &bytes)?;
                    levels.push(json!({ "width": w, "height": h, "file": file }));
                }
                self.list.push(json!({ "width": t.width(), "height": t.height(), "srgb": srgb, "levels": levels }));
                self.index.insert(key, id);
                id
            }
        };
        let s = &map.sampler;
        let m = map.transform.matrix();
        Ok(json!({
            "texture": id,
            "wrap_s": wrap_name(s.wrap_s),
            "wrap_t": wrap_name(s.wrap_t),
            "mag_filter": if s.mag_filter == MagFilter::Nearest { "nearest" } else { "linear" },
            "min_filter": min_name(s.min_filter),
            "anisotropy": s.anisotropy,
            // Column-major 3x3: uv' = M (u, v, 1).
            "uv_matrix": [m.matrix2.x_axis.x, m.matrix2.x_axis.y, 0.0,
                          m.matrix2.y_axis.x, m.matrix2.y_axis.y, 0.0,
                          m.translation.x, m.translation.y, 1.0],
        }))
    }
}

/// What [`export_scene`] wrote.
#[derive(Debug)]
pub struct Exported {
    pub vertices: usize,
    pub triangles: usize,
}

/// Writes the prepared scene for the peer renderer into `dir` (`scene.json`
/// and raw little-endian arrays). Refuses what the peer does not draw: point
/// and spot lights, standard materials, bump maps, environment light, MSAA,
/// transparency, normal maps without mesh tangents.
pub fn export_scene(scene: &Scene, dir: &Path) -> Result<Exported> {
    std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
    let r = &scene.renderer;
    if r.samples != 1 {
        bail!("the peer benchmark draws 1 sample per pixel; the scene asks for {}", r.samples);
    }
    if scene.environment.is_some() {
        bail!("the peer benchmark does not draw [environment] light");
    }
    if r.tone_mapping != chiaro::tonemap::ToneMapping::None || r.exposure != 1.0 {
        bail!("the peer benchmark draws without tone mapping");
    }
    let cam = &scene.camera;
    let view = cam.view_matrix();
    let projection = cam.projection_matrix(r.width, r.height);
    let (vb, triangles) = chiaro::geometry::transform_scene(&scene.objects, &scene.materials, projection * view);

    // Objects: contiguous index ranges in scene order.
    let mut objects: Vec<Value> = Vec::new();
    let mut indices: Vec<u32> = Vec::with_capacity(triangles.len() * 3);
    let mut start = 0;
    while start < triangles.len() {
        let o = triangles[start].object;
        let end = start + triangles[start..].iter().take_while(|t| t.object == o).count();
        let object = &scene.objects[o as usize];
        let material = &scene.materials[object.material];
        if material.normal_map.is_some() {
            for t in &triangles[start..end] {
                if t.vertices.iter().any(|&v| vb.tangent[v as usize].w == 0.0) {
                    bail!(
                        "object {:?} is normal-mapped but has no mesh tangents (the peer has no derivative frame)",
                        object.name
                    );
                }
            }
        }
        objects.push(json!({
            "name": object.name,
            "material": object.material,
            "first_index": indices.len(),
            "index_count": (end - start) * 3,
            "cast_shadow": object.cast_shadow,
            "receive_shadow": object.receive_shadow,
        }));
        for t in &triangles[start..end] {
            indices.extend_from_slice(&t.vertices);
        }
        start = end;
    }

    let mut textures = Textures { dir, index: HashMap::new(), list: Vec::new() };
    let mut materials = Vec::new();
    for m in &scene.materials {
        let kind = match m.kind {
            MaterialKind::Basic => "basic",
            MaterialKind::Lambert => "lambert",
            MaterialKind::Phong => "phong",
            MaterialKind::Standard => bail!("material {:?}: the peer benchmark draws no standard materials", m.name),
        };
        if m.bump_map.is_some() || m.emissive_map.is_some() {
            bail!("material {:?}: the peer benchmark draws no bump or emissive maps", m.name);
        }
        if m.alpha_mode != chiaro::AlphaMode::Opaque || m.normal_map_type != Default::default() {
            bail!(
                "material {:?}: the peer benchmark draws opaque materials with tangent-space normal maps only",
                m.name
            );
        }
        if m.side != Side::Front {
            bail!("material {:?}: the peer benchmark draws front faces only", m.name);
        }
        let map = m.map.as_ref().map(|t| textures.slot(t, true)).transpose()?;
        let normal_map = m.normal_map.as_ref().map(|t| textures.slot(t, false)).transpose()?;
        materials.push(json!({
            "name": m.name,
            "kind": kind,
            "color": vec3(m.color),
            "specular": vec3(m.specular),
            "shininess": m.shininess.max(1e-4),
            "emissive": vec3(m.emissive),
            "map": map,
            "normal_map": normal_map,
            "normal_scale": [m.normal_scale.x, m.normal_scale.y],
        }));
    }

    // Lights as the shade stage reads them, and each direct light's shadow camera.
    let lights = LightSetup::new(&scene.lights);
    let shadows = ShadowSet::prepare(scene, &scene.camera);
    let mut directional = Vec::new();
    for (k, (_, light)) in lights.direct.iter().enumerate() {
        let DirectLight::Directional { to_light, color } = *light else {
            bail!("the peer benchmark draws directional, ambient and hemisphere lights only");
        };
        let shadow = match &shadows.direct[k] {
            None => Value::Null,
            Some(maps) => {
                let v = &maps.views[0];
                let ViewLens::Orthographic { left, right, top, bottom } = v.lens else {
                    bail!("a directional light's shadow view is orthographic");
                };
                let p = &maps.params;
                if shadows.kind != chiaro::ShadowType::Pcf {
                    bail!("the peer benchmark draws `pcf` shadows only, not `{}`", shadows.kind.name());
                }
                json!({
                    "type": shadows.kind.name(),
                    "view": mat(v.view), "projection": mat(v.projection),
                    "near": v.near, "far": v.far, "size": v.size,
                    "left": left, "right": right, "top": top, "bottom": bottom,
                    "bias": p.bias, "normal_bias": p.normal_bias, "slope_bias": p.slope_bias, "radius": p.radius,
                })
            }
        };
        directional.push(json!({ "to_light": vec3(to_light), "color": vec3(color), "shadow": shadow }));
    }
    let hemispheres: Vec<Value> = lights
        .hemispheres
        .iter()
        .map(|h| json!({ "sky": vec3(h.sky), "ground": vec3(h.ground), "up": vec3(h.up) }))
        .collect();

    let n = vb.world.len();
    write_f32(&dir.join("position.f32"), vb.world.iter().flat_map(|p| p.to_array()))?;
    write_f32(&dir.join("normal.f32"), vb.normal.iter().flat_map(|p| p.to_array()))?;
    write_f32(&dir.join("uv.f32"), vb.uv.iter().flat_map(|p| p.to_array()))?;
    write_f32(&dir.join("tangent.f32"), vb.tangent.iter().flat_map(|p| p.to_array()))?;
    let index_bytes: Vec<u8> = indices.iter().flat_map(|i| i.to_le_bytes()).collect();
    std::fs::write(dir.join("index.u32"), index_bytes)?;

    let bg = r.background;
    let enc = chiaro::color::linear_to_srgb8;
    let doc = json!({
        "version": EXPORT_VERSION,
        "width": r.width,
        "height": r.height,
        // The clear colour as the 8-bit sRGB bytes Chiaro writes.
        "background_srgb8": [enc(bg.x), enc(bg.y), enc(bg.z)],
        "camera": {
            "view": mat(view), "projection": mat(projection),
            "position": vec3(cam.position), "forward": vec3(cam.forward()),
            "orthographic": cam.is_orthographic(),
        },
        "vertex_count": n,
        "triangle_count": indices.len() / 3,
        "buffers": {
            "position": "position.f32", "normal": "normal.f32", "uv": "uv.f32",
            "tangent": "tangent.f32", "index": "index.u32",
        },
        "objects": objects,
        "materials": materials,
        "textures": textures.list,
        "lights": { "ambient": vec3(lights.ambient), "hemispheres": hemispheres, "directional": directional },
    });
    std::fs::write(dir.join("scene.json"), serde_json::to_string_pretty(&doc)?)?;
    Ok(Exported { vertices: n, triangles: indices.len() / 3 })
}

/// Where the peer lives: `bench/llvmpipe` next to the scene, else under the
/// working directory.
fn peer_dir(scene_path: &Path) -> PathBuf {
    let beside = scene_path.parent().unwrap_or(Path::new(".")).join("llvmpipe");
    if beside.join("race.py").is_file() { beside } else { PathBuf::from("bench/llvmpipe") }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs `python race.py ARGS` with `LP_NUM_THREADS`, returns its stdout.
fn run_peer(python: &Path, script: &Path, threads: usize, args: &[&str]) -> Result<String> {
    let out = Command::new(python)
        .arg(script)
        .args(args)
        .env("LP_NUM_THREADS", threads.to_string())
        .output()
        .with_context(|| format!("running {}", python.display()))?;
    if !out.status.success() {
        bail!("{} {} failed:\n{}", script.display(), args.join(" "), String::from_utf8_lossy(&out.stderr));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// `chiaro bench --peer llvmpipe [SCENE]`.
pub fn run(scene_path: &Path, threads: &[usize], frames: usize, oneshots: usize) -> Result<()> {
    let dir = peer_dir(scene_path);
    let python = dir.join(".venv/bin/python");
    let script = dir.join("race.py");
    if !script.is_file() {
        bail!("no {} here: run from the repository root, or put the scene beside llvmpipe/", script.display());
    }
    if !python.is_file() {
        bail!("the llvmpipe peer is not set up ({} missing); run: bash {}/setup.sh", python.display(), dir.display());
    }
    let scene = chiaro_io::load_scene(scene_path)?;
    let work = std::env::temp_dir().join(format!("chiaro-peer-{}", std::process::id()));
    let data = work.join("scene");
    let exported = export_scene(&scene, &data)?;
    let data_s = data.to_string_lossy().into_owned();
    let (w, h) = (scene.renderer.width, scene.renderer.height);

    let cpu = crate::bench::cpu_name();
    println!(
        "{}: {w}x{h}, {} triangles, median of {frames} frames after warm-up, {cpu}, {} cores\n",
        scene_path.display(),
        exported.triangles,
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    println!("| threads | Chiaro ms/frame | llvmpipe ms/frame (shadow + main) | Chiaro / llvmpipe |");
    println!("|---:|---:|---:|---:|");
    let mut chiaro_png = None;
    let peer_png = work.join("llvmpipe.png");
    for &t in threads {
        let renderer = chiaro::Renderer::builder().threads(t).build()?;
        let passes = chiaro::PassSet::default();
        let mut frame = renderer.render(&scene, &scene.camera, passes)?;
        chiaro_png.get_or_insert_with(|| frame.to_srgb8());
        // Into one kept frame, as llvmpipe draws into its kept framebuffer.
        let ms = median(
            (0..frames.max(1))
                .map(|_| {
                    let start = Instant::now();
                    renderer
                        .render_into(&scene, &scene.camera, passes, &mut frame)
                        .map(|_| start.elapsed().as_secs_f64() * 1e3)
                })
                .collect::<Result<_, _>>()?,
        );
        let frames_s = frames.max(1).to_string();
        let out = run_peer(
            &python,
            &script,
            t,
            &["time", &data_s, "--frames", &frames_s, "-o", &peer_png.to_string_lossy()],
        )?;
        let line = out.lines().rev().find(|l| l.starts_with('{')).context("the peer printed no result")?;
        let v: Value = serde_json::from_str(line)?;
        let get = |k: &str| v[k].as_f64().with_context(|| format!("the peer's result has no {k}"));
        let (shadow, main, frame) = (get("shadow_ms")?, get("main_ms")?, get("frame_ms")?);
        println!("| {t} | {ms:.1} | {frame:.1} ({shadow:.1} + {main:.1}) | {:.2} |", ms / frame);
    }

    // One-shot: a whole process each, scene file (or exported data) to PNG.
    println!("\nOne-shot process (load, draw once, write the PNG), median of {oneshots} runs:\n");
    println!("| threads | `chiaro render` ms | llvmpipe one-shot ms | Chiaro / llvmpipe |");
    println!("|---:|---:|---:|---:|");
    let exe = std::env::current_exe()?;
    let chiaro_out = work.join("chiaro-oneshot.png");
    let peer_out = work.join("llvmpipe-oneshot.png");
    for &t in threads {
        let mut a = Vec::new();
        let mut b = Vec::new();
        for _ in 0..oneshots.max(1) {
            let start = Instant::now();
            let status = Command::new(&exe)
                .arg("render")
                .arg(scene_path)
                .arg("-o")
                .arg(&chiaro_out)
                .args(["--threads", &t.to_string()])
                .stdin(Stdio::null())
                .output()?;
            if !status.status.success() {
                bail!("chiaro render failed:\n{}", String::from_utf8_lossy(&status.stderr));
            }
            a.push(start.elapsed().as_secs_f64() * 1e3);
            let start = Instant::now();
            run_peer(&python, &script, t, &["oneshot", &data_s, "-o", &peer_out.to_string_lossy()])?;
            b.push(start.elapsed().as_secs_f64() * 1e3);
        }
        let (a, b) = (median(a), median(b));
        println!("| {t} | {a:.0} | {b:.0} | {:.2} |", a / b);
    }

    let ours = chiaro_png.context("no thread counts given")?;
    let theirs = chiaro_io::image::read_image(&peer_png)?;
    if (theirs.width, theirs.height) != (w, h) {
        bail!("the peer image is {}x{}, not {w}x{h}", theirs.width, theirs.height);
    }
    let rgb: Vec<u8> = theirs.pixels.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    let kept = work.join("chiaro.png");
    chiaro_io::image::write_png_rgb8(&kept, w, h, &ours)?;
    println!("\nPSNR Chiaro vs llvmpipe: {:.2} dB ({} vs {})", psnr(&ours, &rgb), kept.display(), peer_png.display());
    // Keep the two images; drop the exported data and the one-shot outputs.
    let _ = std::fs::remove_dir_all(&data);
    let _ = std::fs::remove_file(&chiaro_out);
    let _ = std::fs::remove_file(&peer_out);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn psnr_of_known_images() {
        let a = vec![10u8; 300];
        assert_eq!(psnr(&a, &a), f64::INFINITY);
        // Every value off by 1: MSE 1, PSNR = 20 log10(255) = 48.13 dB.
        let b = vec![11u8; 300];
        assert!((psnr(&a, &b) - 48.1308).abs() < 1e-3);
        // One value in four off by 2: MSE 1 again.
        let c: Vec<u8> = (0..300).map(|i| if i % 4 == 0 { 12 } else { 10 }).collect();
        assert!((psnr(&a, &c) - 48.1308).abs() < 1e-3);
        // Black vs white: MSE 255², 0 dB.
        assert!(psnr(&[0, 0], &[255, 255]).abs() < 1e-12);
    }

    #[test]
    fn srgb_bytes_round_trip_the_texture_decode() {
        for code in 0..=255u8 {
            assert_eq!(srgb_byte(chiaro::color::srgb_to_linear(code as f32 / 255.0)), code);
        }
    }

    #[test]
    fn a_missing_peer_environment_names_the_setup_command() {
        let dir = std::env::temp_dir().join(format!("chiaro-peer-missing-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("llvmpipe")).unwrap();
        std::fs::write(dir.join("llvmpipe/race.py"), "").unwrap();
        let err = run(&dir.join("race.toml"), &[1], 1, 1).unwrap_err().to_string();
        assert!(err.contains("setup.sh") && err.contains(".venv"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn race_scene_exports_every_triangle() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench/race.toml");
        let scene = chiaro_io::load_scene(&path).expect("bench/race.toml loads");
        let dir = std::env::temp_dir().join(format!("chiaro-peer-test-{}", std::process::id()));
        let exported = export_scene(&scene, &dir).expect("exports");
        let tris: usize = scene.objects.iter().map(|o| o.mesh.triangle_count()).sum();
        assert_eq!(exported.triangles, tris);
        assert_eq!(tris, 17_792);
        assert_eq!(scene.objects.len(), 17);
        let doc: Value = serde_json::from_slice(&std::fs::read(dir.join("scene.json")).unwrap()).unwrap();
        assert_eq!(doc["triangle_count"], tris);
        assert_eq!(std::fs::metadata(dir.join("index.u32")).unwrap().len(), tris as u64 * 12);
        let n = exported.vertices as u64;
        assert_eq!(std::fs::metadata(dir.join("position.f32")).unwrap().len(), n * 12);
        assert_eq!(std::fs::metadata(dir.join("tangent.f32")).unwrap().len(), n * 16);
        let shadow = &doc["lights"]["directional"][0]["shadow"];
        assert_eq!(shadow["size"], 2048);
        assert_eq!(shadow["type"], "pcf");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
