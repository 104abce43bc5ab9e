//! `chiaro render`: one scene file to an image, passes and metadata.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use chiaro::{Frame, PassSet, Scene};
use chiaro_io::image::{Pass, PassData, PassKind, write_pass};

use crate::outputs::Outputs;

#[derive(clap::Args)]
pub struct RenderArgs {
    /// Scene file (.toml, or .json with the same structure), or a model
    /// (.gltf, .glb, .obj) rendered on its own.
    pub scene: PathBuf,
    /// Output image: .png (8-bit sRGB, tone-mapped), or .exr / .npy (linear
    /// float colour) [default: the scene's file name with .png, in the current folder].
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Image width in pixels, 1..=16384 [default: the scene's, else 960].
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels, 1..=16384 [default: the scene's, else 540].
    #[arg(long)]
    pub height: Option<u32>,
    /// Worker threads (0 = one per core). The image is the same for any count.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Samples per pixel: 1, 4, 8 or 16 (MSAA).
    #[arg(long)]
    pub samples: Option<u32>,
    /// Instruction set of the packet shader: auto (the CHIARO_SIMD environment
    /// variable, else AVX2 where the CPU has it, else scalar), scalar, avx2 or
    /// avx512. Every path writes the same bytes.
    #[arg(long, value_name = "PATH", default_value = "auto")]
    pub simd: chiaro::SimdPath,
    /// Interpolate attributes affinely in screen space (the lecture's artifact).
    #[arg(long)]
    pub affine: bool,
    /// Render without shadows, whatever the scene says.
    #[arg(long)]
    pub no_shadows: bool,
    /// Shadow filter: basic, pcf, pcf-soft, vsm or pcss (overrides the scene).
    #[arg(long, value_name = "TYPE")]
    pub shadow_type: Option<String>,
    /// Write a render pass: NAME=PATH with NAME one of color, depth, uv, normal,
    /// object_id, albedo, shadow, light_depth.K (K-th shadow-casting light) and
    /// PATH ending in .npy, .exr or .png. Repeatable.
    #[arg(long = "aov", value_name = "NAME=PATH")]
    pub aovs: Vec<String>,
    /// Write a JSON file describing the render (size, timing, objects, passes).
    #[arg(long)]
    pub metadata: Option<PathBuf>,
    #[command(flatten)]
    pub asset: crate::asset_cmd::AssetArgs,
}

fn check_extension(path: &Path, what: &str) -> Result<()> {
    crate::output_format::OutputFormat::of(path, what).map(|_| ())
}

/// A requested pass parsed from `NAME=PATH`.
pub struct AovRequest {
    pub kind: PassKind,
    pub path: PathBuf,
    /// `light_depth.K`: K.
    pub light: usize,
}

pub fn parse_aov(spec: &str) -> Result<AovRequest> {
    let Some((name, path)) = spec.split_once('=') else {
        bail!("--aov '{spec}': expected NAME=PATH, e.g. depth=depth.npy");
    };
    let mut light = 0;
    let kind = match name {
        "shadow" => PassKind::Shadow,
        _ if name.starts_with("light_depth.") => {
            light = name["light_depth.".len()..].parse().map_err(|_| {
                anyhow::anyhow!("--aov '{spec}': light_depth.K needs K, the index of a shadow-casting light")
            })?;
            PassKind::LightDepth
        }
        "color" => PassKind::Color,
        "depth" => PassKind::Depth,
        "uv" => PassKind::Uv,
        "normal" => PassKind::Normal,
        "object_id" => PassKind::ObjectId,
        "albedo" => PassKind::Albedo,
        _ => bail!(
            "--aov '{spec}': unknown pass '{name}'; known: color, depth, uv, normal, object_id, albedo, shadow, light_depth.K"
        ),
    };
    let path = PathBuf::from(path);
    check_extension(&path, "--aov path")?;
    Ok(AovRequest { kind, path, light })
}

/// Applies the command line's overrides to a loaded scene.
pub fn apply_overrides(scene: &mut Scene, args: &RenderArgs) -> Result<()> {
    if let Some(w) = args.width {
        scene.renderer.width = w;
    }
    if let Some(h) = args.height {
        scene.renderer.height = h;
    }
    if let Some(s) = args.samples {
        if ![1, 4, 8, 16].contains(&s) {
            bail!("--samples {s}: must be 1, 4, 8 or 16");
        }
        scene.renderer.samples = s;
    }
    if args.affine {
        scene.renderer.perspective_correct = false;
    }
    if let Some(t) = &args.shadow_type {
        let Some(kind) = chiaro::ShadowType::from_name(t) else {
            bail!("--shadow-type {t}: must be basic, pcf, pcf-soft, vsm or pcss");
        };
        scene.renderer.shadow_map.kind = kind;
    }
    if args.no_shadows {
        scene.renderer.shadow_map.enabled = false;
    }
    Ok(())
}

pub fn pass_set(aovs: &[AovRequest]) -> PassSet {
    let mut passes = PassSet::default();
    for a in aovs {
        match a.kind {
            PassKind::Depth => passes.depth = true,
            PassKind::Uv => passes.uv = true,
            PassKind::Normal => passes.normal = true,
            PassKind::ObjectId => passes.object_id = true,
            PassKind::Albedo => passes.albedo = true,
            PassKind::Shadow => passes.shadow = true,
            PassKind::LightDepth => passes.light_depth = true,
            _ => {}
        }
    }
    passes
}

fn flatten3(v: &[glam::Vec3]) -> Vec<f32> {
    v.iter().flat_map(|c| c.to_array()).collect()
}

/// The frame's data for one pass kind.
pub fn frame_pass(frame: &Frame, kind: PassKind) -> Pass {
    let data = match kind {
        PassKind::Color => PassData::F32 { channels: 3, data: flatten3(&frame.color) },
        PassKind::Depth => PassData::F32 { channels: 1, data: frame.depth.clone().unwrap_or_default() },
        PassKind::Uv => PassData::F32 {
            channels: 2,
            data: frame.uv.as_deref().unwrap_or_default().iter().flat_map(|u| u.to_array()).collect(),
        },
        PassKind::Normal => PassData::F32 { channels: 3, data: flatten3(frame.normal.as_deref().unwrap_or_default()) },
        PassKind::Albedo => PassData::F32 { channels: 3, data: flatten3(frame.albedo.as_deref().unwrap_or_default()) },
        PassKind::ObjectId => PassData::U32 { data: frame.object_id.clone().unwrap_or_default() },
        PassKind::Shadow => {
            PassData::F32 { channels: frame.shadow_channels, data: frame.shadow.clone().unwrap_or_default() }
        }
        PassKind::LightDepth => unreachable!("light_depth_pass"),
    };
    Pass { kind, width: frame.width, height: frame.height, data }
}

/// The `light_depth.K` pass, or why there is none.
pub fn light_depth_pass(frame: &Frame, k: usize) -> Result<Pass> {
    match frame.light_depth.get(k) {
        Some(Some((w, h, data))) => Ok(Pass {
            kind: PassKind::LightDepth,
            width: *w,
            height: *h,
            data: PassData::F32 { channels: 1, data: data.clone() },
        }),
        Some(None) => bail!("light_depth.{k}: shadows are off (renderer.shadow_map.enabled = false or --no-shadows)"),
        None => bail!("light_depth.{k}: the scene has {} shadow-casting light(s)", frame.light_depth.len()),
    }
}

/// Any pass a request names.
pub fn request_pass(frame: &Frame, a: &AovRequest) -> Result<Pass> {
    match a.kind {
        PassKind::LightDepth => light_depth_pass(frame, a.light),
        PassKind::Shadow if frame.shadow_channels == 0 => {
            bail!("--aov shadow: the scene has no light with cast_shadow = true")
        }
        kind => Ok(frame_pass(frame, kind)),
    }
}

/// Writes the colour image: PNG as 8-bit sRGB, EXR/NPY as linear float.
pub fn write_color(path: &Path, frame: &Frame) -> Result<()> {
    let is_png = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if is_png {
        chiaro_io::image::write_png_rgb8(path, frame.width, frame.height, &frame.srgb8())?;
    } else {
        write_pass(path, &frame_pass(frame, PassKind::Color))?;
    }
    Ok(())
}

/// How dark a fully shadowed pixel of the shadow catcher is (its alpha).
const CATCHER_OPACITY: f32 = 0.75;

/// The RGBA bytes of `--transparent`: alpha 0 where no object covers the
/// pixel; on the shadow catcher (`catcher`, an object id) black with alpha
/// from its shadow (the mean over the casting lights of 1 - lit), so the
/// image composites onto any background with only the contact shadow.
pub fn transparent_rgba(frame: &Frame, catcher: Option<u32>) -> Vec<u8> {
    let ids = frame.object_id.as_deref().unwrap_or_default();
    let lights = frame.shadow_channels.max(1);
    let shadow = frame.shadow.as_deref().unwrap_or_default();
    frame
        .srgb8()
        .chunks_exact(3)
        .zip(ids)
        .enumerate()
        .flat_map(|(i, (c, &id))| {
            if id == u32::MAX {
                [c[0], c[1], c[2], 0]
            } else if Some(id) == catcher {
                let lit =
                    shadow.get(i * lights..(i + 1) * lights).map_or(1.0, |s| s.iter().sum::<f32>() / lights as f32);
                [0, 0, 0, ((1.0 - lit).clamp(0.0, 1.0) * CATCHER_OPACITY * 255.0).round() as u8]
            } else {
                [c[0], c[1], c[2], 255]
            }
        })
        .collect()
}

/// Writes RGBA PNG (see [`transparent_rgba`]).
fn write_transparent(path: &Path, frame: &Frame, catcher: Option<u32>) -> Result<()> {
    chiaro_io::image::write_png_rgba8(path, frame.width, frame.height, &transparent_rgba(frame, catcher))?;
    Ok(())
}

/// A hint for a scene that renders black: three.js users expect lights to be
/// needed, and a new scene file often has none.
fn lighting_warning(scene: &Scene) -> Option<String> {
    let lit = |o: &chiaro::scene::Object| {
        scene.materials.get(o.material).is_some_and(|m| m.kind != chiaro::scene::MaterialKind::Basic)
    };
    (scene.lights.is_empty() && scene.environment.is_none() && scene.objects.iter().any(lit)).then(|| {
        "the scene has no lights and no [environment]: lambert, phong and standard materials render black \
         (only their emissive shows); add a [[lights]] table, e.g. type = \"directional\", or use basic materials"
            .to_string()
    })
}

pub fn run(args: &RenderArgs) -> Result<()> {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(args.scene.file_stem().unwrap_or_default()).with_extension("png"));
    // Every output is checked before rendering, so a bad request writes nothing.
    check_extension(&output, "output")?;
    if args.asset.transparent && !output.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
        bail!("--transparent needs a .png output (RGBA), not '{}'", output.display());
    }
    args.asset.validate()?;
    let aovs = args.aovs.iter().map(|s| parse_aov(s)).collect::<Result<Vec<_>>>()?;
    if let Some(m) = &args.metadata
        && m.extension().and_then(|e| e.to_str()) != Some("json")
    {
        bail!("--metadata '{}': must end in .json", m.display());
    }
    let mut outputs = Outputs::default();
    let image = outputs.plan("the output image", &output)?;
    let aov_files = aovs
        .iter()
        .zip(&args.aovs)
        .map(|(a, spec)| outputs.plan(&format!("--aov {spec}"), &a.path))
        .collect::<Result<Vec<_>>>()?;
    let metadata_file = args.metadata.as_ref().map(|m| outputs.plan("--metadata", m)).transpose()?;
    // Before the scene is read: an unwritable folder fails first.
    outputs.prepare()?;
    let (mut scene, catcher) = if chiaro_io::asset::is_asset_path(&args.scene) {
        let built = crate::asset_cmd::asset_scene(args)?;
        (built.scene, built.ground)
    } else {
        args.asset.refuse_with_scene_file()?;
        let options = chiaro_io::gltf::LoadOptions {
            allow_outside_paths: args.asset.allow_outside_paths,
            max_memory: args.asset.max_memory,
        };
        let loaded = chiaro_io::load_scene_reporting(&args.scene, &options)?;
        for w in &loaded.warnings {
            eprintln!("warning: {w}");
        }
        let mut scene = loaded.scene;
        crate::asset_cmd::apply_lighting_overrides(&mut scene, &args.asset)?;
        (scene, None)
    };
    apply_overrides(&mut scene, args)?;
    if let Some(w) = lighting_warning(&scene) {
        eprintln!("warning: {}: {w}", args.scene.display());
    }
    let mut passes = pass_set(&aovs);
    if args.asset.transparent {
        passes.object_id = true;
        passes.shadow |= catcher.is_some();
    }
    // The loaded scene (meshes, textures, environment) and the frame's
    // buffers, charged together before the render.
    chiaro_io::memory_budget::charge_render(&scene, &passes, args.asset.max_memory).map_err(anyhow::Error::msg)?;
    let renderer = chiaro::Renderer::builder().threads(args.threads).simd(args.simd).build()?;
    let start = Instant::now();
    let frame = renderer
        .render(&scene, &scene.camera, passes)
        .with_context(|| format!("rendering {}", args.scene.display()))?;
    let elapsed = start.elapsed();

    // Every pass is built before anything is written, so a bad request writes nothing.
    let passes = aovs.iter().map(|a| request_pass(&frame, a)).collect::<Result<Vec<_>>>()?;
    // Every output is written to its temporary, and all are moved into place
    // only if all were written: a failed run leaves every existing file as it was.
    let written = if args.asset.transparent {
        write_transparent(outputs.staged(image), &frame, catcher)
    } else {
        write_color(outputs.staged(image), &frame)
    };
    written.with_context(|| format!("writing {}", output.display()))?;
    for ((a, pass), &i) in aovs.iter().zip(&passes).zip(&aov_files) {
        write_pass(outputs.staged(i), pass).with_context(|| format!("writing {}", a.path.display()))?;
    }
    if let (Some(m), Some(i)) = (&args.metadata, metadata_file) {
        let json = metadata(&scene, &frame, elapsed.as_secs_f64() * 1e3, &aovs, &output);
        let text = serde_json::to_string_pretty(&json)?;
        std::fs::write(outputs.staged(i), text).with_context(|| format!("writing {}", m.display()))?;
    }
    outputs.commit()?;
    eprintln!(
        "{}: {}x{} in {:.1} ms ({} triangles) -> {}",
        args.scene.display(),
        frame.width,
        frame.height,
        elapsed.as_secs_f64() * 1e3,
        frame.stats.input_triangles,
        output.display()
    );
    Ok(())
}

fn metadata(scene: &Scene, frame: &Frame, ms: f64, aovs: &[AovRequest], output: &Path) -> serde_json::Value {
    serde_json::json!({
        "width": frame.width,
        "height": frame.height,
        "samples": scene.renderer.samples,
        "perspective_correct": scene.renderer.perspective_correct,
        "render_ms": ms,
        "triangles": frame.stats.input_triangles,
        "raster_triangles": frame.stats.raster_triangles,
        "output": output.display().to_string(),
        "objects": scene.objects.iter().enumerate().map(|(i, o)| serde_json::json!({"id": i, "name": o.name})).collect::<Vec<_>>(),
        "passes": aovs.iter().map(|a| serde_json::json!({"name": a.kind.name(), "path": a.path.display().to_string()})).collect::<Vec<_>>(),
        "shadows": {
            "enabled": scene.renderer.shadow_map.enabled,
            "type": scene.renderer.shadow_map.kind.name(),
            "casting_lights": frame.shadow_channels,
        },
        "camera": {
            "position": scene.camera.position.to_array(),
            "look_at": scene.camera.look_at.to_array(),
            "near": scene.camera.near,
            "far": scene.camera.far,
        },
    })
}
