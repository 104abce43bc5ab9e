//! The entry points the fuzz targets (`fuzz/fuzz_targets/`) call, kept here so
//! the stable replay test (`tests/fuzz_replay.rs`) feeds the corpus and the
//! regression inputs through exactly the same code on every `cargo test`.
//!
//! Each takes raw bytes and returns what the loader said; it panics only when
//! the loader's last-line panic guard caught a panic (a bug), so both the
//! fuzzer and the replay test see it. Budgets are small (256 MiB) and images
//! tiny, so one input costs milliseconds and the fuzzer's RSS stays bounded.

use std::path::{Path, PathBuf};

use chiaro::{Camera, Light, LightKind, PassSet, Projection, Scene, ShadowType};
use glam::Vec3;

use crate::gltf::LoadOptions;
use crate::memory_budget::MemoryBudget;

/// The memory one fuzz input may take, loader and render each.
pub const FUZZ_MAX_MEMORY: u64 = 256 << 20;
/// The largest image side a fuzzed render draws (a scene's own size is clamped).
pub const FUZZ_IMAGE_SIDE: u32 = 16;
/// The largest shadow map a fuzzed render draws.
pub const FUZZ_SHADOW_MAP: u32 = 64;

/// What a fuzz entry saw: loaded (and rendered, for the render entries) or refused.
pub type Outcome = Result<(), String>;

/// A folder no input can name files in: relative paths in fuzzed scenes and
/// glTF files resolve against it and are missing.
fn no_folder() -> PathBuf {
    std::env::temp_dir().join("chiaro-fuzz-no-such-folder")
}

fn options() -> LoadOptions {
    LoadOptions { allow_outside_paths: false, max_memory: FUZZ_MAX_MEMORY }
}

/// A refusal is fine, if it says something.
fn refused(message: String) -> Outcome {
    assert!(!message.trim().is_empty(), "a refusal with no message");
    Err(message)
}

/// Runs one entry; a panic the loaders' net caught on the way (counted by
/// `panic_guard`, which no input can forge) is the bug being hunted.
fn checked(run: impl FnOnce() -> Outcome) -> Outcome {
    let before = crate::panic_guard::caught();
    let outcome = run();
    assert_eq!(crate::panic_guard::caught(), before, "a loader panicked: {outcome:?}");
    outcome
}

/// A scene file's text as TOML or JSON (not UTF-8: refused like the CLI does).
pub fn scene(bytes: &[u8], format: crate::SceneFormat) -> Outcome {
    checked(|| load_scene(bytes, format).map(|_| ()))
}

fn load_scene(bytes: &[u8], format: crate::SceneFormat) -> Result<Scene, String> {
    let text = std::str::from_utf8(bytes).map_err(|e| format!("not UTF-8: {e}"))?;
    let ext = if format == crate::SceneFormat::Json { "json" } else { "toml" };
    let file = format!("fuzz.{ext}");
    match crate::parse_scene_with(text, format, &no_folder(), &file, &options()) {
        Ok(scene) => Ok(scene),
        Err(e) => refused(e.to_string()).map(|_| unreachable!()),
    }
}

/// A `.gltf` (JSON) or `.glb` (binary) file; external URIs are missing.
pub fn gltf(bytes: &[u8]) -> Outcome {
    checked(|| load_gltf(bytes).map(|_| ()))
}

fn load_gltf(bytes: &[u8]) -> Result<crate::asset::Asset, String> {
    let file = if bytes.starts_with(b"glTF") { "fuzz.glb" } else { "fuzz.gltf" };
    match crate::gltf::load_gltf_slice(bytes, &no_folder(), Path::new(file), &options()) {
        Ok(asset) => Ok(asset),
        Err(e) => refused(e.to_string()).map(|_| unreachable!()),
    }
}

/// An OBJ file and its MTL file, split at the first NUL byte (OBJ before, MTL
/// after); written as `in.obj` and `in.mtl` into a folder of this process's
/// own, so `mtllib in.mtl` and the real path checks run; `tex.png` there is
/// a 2x2 texture the MTL may name.
pub fn obj_mtl(bytes: &[u8]) -> Outcome {
    checked(|| load_obj(bytes).map(|_| ()))
}

fn load_obj(bytes: &[u8]) -> Result<crate::asset::Asset, String> {
    let (obj, mtl) = match bytes.iter().position(|&b| b == 0) {
        Some(i) => (&bytes[..i], &bytes[i + 1..]),
        None => (bytes, &[][..]),
    };
    // One folder per process and thread: tests replay seeds on several threads
    // at once, and a shared folder let one thread's files replace another's
    // mid-load (a seed that loaded on its second try).
    let thread = format!("{:?}", std::thread::current().id()).replace(|c: char| !c.is_ascii_alphanumeric(), "");
    let dir = std::env::temp_dir().join(format!("chiaro-fuzz-obj-{}-{thread}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("fuzz folder: {e}"))?;
    // A texture the MTL statements can name (`map_Kd tex.png`).
    let texture = dir.join("tex.png");
    if !texture.exists() {
        crate::image::write_png_rgba8(&texture, 2, 2, &[255; 16]).map_err(|e| format!("fuzz folder: {e}"))?;
    }
    let path = dir.join("in.obj");
    std::fs::write(&path, obj).map_err(|e| format!("fuzz folder: {e}"))?;
    std::fs::write(dir.join("in.mtl"), mtl).map_err(|e| format!("fuzz folder: {e}"))?;
    match crate::mtl::load_obj_asset(&path, &options()) {
        Ok(asset) => Ok(asset),
        Err(e) => refused(e.to_string()).map(|_| unreachable!()),
    }
}

/// A PNG or JPEG texture, decoded within the fuzz budget into a texture with mips.
pub fn image(bytes: &[u8]) -> Outcome {
    checked(|| image_unchecked(bytes))
}

fn image_unchecked(bytes: &[u8]) -> Outcome {
    let budget = MemoryBudget::new(FUZZ_MAX_MEMORY);
    match crate::image::decode_image_within(bytes, "fuzz.img", &budget) {
        Ok(img) => {
            assert_eq!(img.pixels.len() as u64, 4 * u64::from(img.width) * u64::from(img.height));
            Ok(())
        }
        Err(e) => refused(e.to_string()),
    }
}

/// A Radiance `.hdr` environment, decoded within the fuzz budget.
pub fn hdr(bytes: &[u8]) -> Outcome {
    let budget = MemoryBudget::new(FUZZ_MAX_MEMORY);
    match crate::hdr::decode_hdr_within(bytes, "fuzz.hdr", &budget) {
        Ok(e) => {
            assert_eq!(e.texels.len() as u64, u64::from(e.width) * u64::from(e.height));
            Ok(())
        }
        Err(e) => refused(e.to_string()),
    }
}

/// What the render entry loads: the first byte picks the format of the rest.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RenderInput {
    Gltf = 0,
    Obj = 1,
    Toml = 2,
    Json = 3,
}

impl RenderInput {
    pub fn from_byte(b: u8) -> RenderInput {
        [RenderInput::Gltf, RenderInput::Obj, RenderInput::Toml, RenderInput::Json][(b % 4) as usize]
    }
}

/// Loads the rest of `bytes` as the first byte says (see [`RenderInput`]),
/// then renders it tiny with shadows, charging the CLI's budget first.
pub fn render(bytes: &[u8]) -> Outcome {
    checked(|| render_unchecked(bytes))
}

fn render_unchecked(bytes: &[u8]) -> Outcome {
    let Some((&kind, rest)) = bytes.split_first() else { return Err("empty".into()) };
    let mut scene = match RenderInput::from_byte(kind) {
        RenderInput::Gltf => asset_scene(load_gltf(rest)?),
        RenderInput::Obj => asset_scene(load_obj(rest)?),
        RenderInput::Toml => load_scene(rest, crate::SceneFormat::Toml)?,
        RenderInput::Json => load_scene(rest, crate::SceneFormat::Json)?,
    };
    let r = &mut scene.renderer;
    r.width = r.width.clamp(1, FUZZ_IMAGE_SIDE);
    r.height = r.height.clamp(1, FUZZ_IMAGE_SIDE);
    for l in &mut scene.lights {
        l.shadow.map_size = l.shadow.map_size.clamp(1, FUZZ_SHADOW_MAP);
    }
    render_scene(&scene)
}

/// Renders `scene` as the CLI does: budget, then one frame with every pass.
pub fn render_scene(scene: &Scene) -> Outcome {
    let passes =
        PassSet { depth: true, uv: true, normal: true, object_id: true, albedo: true, shadow: true, light_depth: true };
    let budget = MemoryBudget::new(FUZZ_MAX_MEMORY);
    budget.charge("the scene's meshes", crate::memory_budget::mesh_bytes(scene))?;
    budget.charge("the frame", crate::memory_budget::frame_bytes(scene, &passes))?;
    thread_local! {
        // One single-threaded renderer per fuzzing thread: no pool per input.
        static RENDERER: chiaro::Renderer =
            chiaro::Renderer::builder().threads(1).build().expect("a one-thread renderer");
    }
    let frame = RENDERER.with(|r| r.render(scene, &scene.camera, passes)).map_err(|e| e.to_string())?;
    let pixels = u64::from(scene.renderer.width) * u64::from(scene.renderer.height);
    assert_eq!(frame.width as u64 * frame.height as u64, pixels);
    Ok(())
}

/// A loaded asset framed the way a bare-model render does: its first camera
/// if it has one, else one looking at its bounds; a shadow-casting key light.
fn asset_scene(asset: crate::asset::Asset) -> Scene {
    let mut scene = Scene::default();
    asset.add_to_scene(&mut scene, "fuzz", Default::default(), None);
    scene.lights.extend(asset.lights.iter().copied());
    let (lo, hi) = asset.bounds().unwrap_or((Vec3::splat(-1.0), Vec3::ONE));
    let (center, radius) = ((lo + hi) * 0.5, ((hi - lo).length() * 0.5).max(1e-3));
    scene.camera = asset.cameras.first().map(|c| c.camera).unwrap_or(Camera {
        projection: Projection::Perspective { fov_y: 50f32.to_radians() },
        near: radius * 0.01,
        far: radius * 10.0,
        position: center + Vec3::new(0.3, 0.4, 1.0).normalize() * radius * 3.0,
        look_at: center,
        up: Vec3::Y,
    });
    let mut key =
        Light::new(LightKind::Directional { target: center }, Vec3::ONE, 2.0, center + Vec3::splat(radius * 2.0));
    key.cast_shadow = true;
    key.shadow.map_size = FUZZ_SHADOW_MAP;
    key.shadow.auto_fit = true;
    scene.lights.push(key);
    scene.lights.push(Light::new(LightKind::Ambient, Vec3::ONE, 0.3, Vec3::ZERO));
    scene.renderer.width = FUZZ_IMAGE_SIDE;
    scene.renderer.height = FUZZ_IMAGE_SIDE * 3 / 4;
    scene.renderer.shadow_map.enabled = true;
    scene.renderer.shadow_map.kind = ShadowType::Pcf;
    scene
}
