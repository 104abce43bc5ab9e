//! Running a job: load its scene once ([`load`]; a batch keeps the
//! [`Loaded`] for every job on the same asset), build its views, render each,
//! and write every output through [`Outputs`]: all of a job's files appear
//! under their final names together, or none does.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use chiaro::{Frame, PassSet, PoseConvention, Renderer, Scene};
use glam::{DMat4, Mat4};

use super::JobError;
use super::format::OutputFormat;
use super::outputs::Outputs;
use super::spec::{JobSpec, view_path};
use super::views::{View, views};
use crate::image::{Pass, PassData, PassKind, write_pass};
use crate::memory_budget::charge_render;

/// What was loaded: a scene file's scene, or a bare model to stage per view.
pub enum Source {
    /// A scene file (.toml, .json), resolved.
    SceneFile(Scene),
    /// A model (.gltf, .glb, .obj), staged per view.
    Asset(Arc<crate::asset::Asset>),
}

/// A loaded scene file or model, shared by every job that names it.
pub struct Loaded {
    /// The file, as the job named it (joined to the jobs file's folder).
    pub path: PathBuf,
    /// Its contents.
    pub source: Source,
    /// What loading it warned about.
    pub warnings: Vec<String>,
    /// A glTF model's document, buffers and materials, posed again for a job
    /// that asks for an animation, a time or a material variant.
    pub model: Option<Arc<crate::gltf::Model>>,
}

/// Loads a scene file or model. `allow_outside_paths` and `max_memory` are
/// the load's only options, so jobs that agree on them share the result.
pub fn load(path: &Path, allow_outside_paths: bool, max_memory: u64) -> Result<Loaded, JobError> {
    let options = crate::gltf::LoadOptions { allow_outside_paths, max_memory };
    let mut model = None;
    let (source, warnings) = if crate::asset::is_asset_path(path) {
        let asset = if crate::asset::is_gltf_path(path) {
            let m = crate::gltf::open_gltf(path, &options).map_err(anyhow::Error::from)?;
            let asset = m.pose(&crate::gltf::PoseRequest::default()).map_err(anyhow::Error::from)?;
            model = Some(Arc::new(m));
            asset
        } else {
            crate::asset::load_asset(path, &options).map_err(anyhow::Error::from)?
        };
        let warnings = asset.warnings.iter().map(|w| format!("{}: {w}", path.display())).collect();
        (Source::Asset(Arc::new(asset)), warnings)
    } else {
        let loaded = crate::load_scene_reporting(path, &options).map_err(anyhow::Error::from)?;
        (Source::SceneFile(loaded.scene), loaded.warnings)
    };
    Ok(Loaded { path: path.to_path_buf(), source, warnings, model })
}

/// Where a job's relative paths start: `inputs` for the scene and the
/// environment, `outputs` for the files it writes.
#[derive(Clone, Copy, Debug)]
pub struct JobDirs<'a> {
    /// The jobs file's folder (the current folder for `chiaro render`).
    pub inputs: &'a Path,
    /// The output folder (`-o OUT/`; the current folder for `chiaro render`).
    pub outputs: &'a Path,
}

/// What a finished job did.
#[derive(Debug)]
pub struct JobOutcome {
    /// Views rendered.
    pub views: usize,
    /// Every file written, under its final name.
    pub files: Vec<PathBuf>,
    /// Rendering time of all views, ms (no loading, no encoding).
    pub render_ms: f64,
    /// Warnings to show the user (no lights, ...).
    pub warnings: Vec<String>,
    /// The first view's image size.
    pub size: (u32, u32),
    /// The first view's input triangles.
    pub triangles: usize,
}

/// A requested pass: `NAME=PATH`.
pub(super) struct PassRequest {
    /// As given (`depth`, `light_depth.1`).
    name: String,
    kind: PassKind,
    /// `light_depth.K`: K.
    light: usize,
    pattern: PathBuf,
}

pub(super) fn parse_pass(name: &str, pattern: &Path) -> Result<PassRequest> {
    let mut light = 0;
    let kind = match name {
        "shadow" => PassKind::Shadow,
        _ if name.starts_with("light_depth.") => {
            light = name["light_depth.".len()..].parse().map_err(|_| {
                anyhow::anyhow!("pass '{name}': light_depth.K needs K, the index of a shadow-casting light")
            })?;
            PassKind::LightDepth
        }
        "color" => PassKind::Color,
        "depth" => PassKind::Depth,
        "uv" => PassKind::Uv,
        "normal" => PassKind::Normal,
        "object_id" => PassKind::ObjectId,
        "albedo" => PassKind::Albedo,
        _ => bail!("unknown pass '{name}'; known: color, depth, uv, normal, object_id, albedo, shadow, light_depth.K"),
    };
    OutputFormat::of(pattern, &format!("pass {name}"))?;
    Ok(PassRequest { name: name.to_string(), kind, light, pattern: pattern.to_path_buf() })
}

fn pass_set(requests: &[PassRequest]) -> PassSet {
    let mut passes = PassSet::default();
    for a in requests {
        match a.kind {
            PassKind::Depth => passes.depth = true,
            PassKind::Uv => passes.uv = true,
            PassKind::Normal => passes.normal = true,
            PassKind::ObjectId => passes.object_id = true,
            PassKind::Albedo => passes.albedo = true,
            PassKind::Shadow => passes.shadow = true,
            PassKind::LightDepth => passes.light_depth = true,
            PassKind::Color => {}
        }
    }
    passes
}

fn flatten3(v: &[glam::Vec3]) -> Vec<f32> {
    v.iter().flat_map(|c| c.to_array()).collect()
}

/// The frame's data for one pass kind (not `LightDepth`: see [`request_pass`]).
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
        PassKind::Shadow | PassKind::LightDepth => {
            PassData::F32 { channels: frame.shadow_channels, data: frame.shadow.clone().unwrap_or_default() }
        }
    };
    Pass { kind, width: frame.width, height: frame.height, data }
}

/// The `light_depth.K` pass, or why there is none.
pub fn light_depth_pass(frame: &Frame, k: usize) -> Result<Pass, JobError> {
    match frame.light_depth.get(k) {
        Some(Some((w, h, data))) => Ok(Pass {
            kind: PassKind::LightDepth,
            width: *w,
            height: *h,
            data: PassData::F32 { channels: 1, data: data.clone() },
        }),
        Some(None) => Err(anyhow::anyhow!(
            "light_depth.{k}: shadows are off (renderer.shadow_map.enabled = false or --no-shadows)"
        )
        .into()),
        None => {
            Err(anyhow::anyhow!("light_depth.{k}: the scene has {} shadow-casting light(s)", frame.light_depth.len())
                .into())
        }
    }
}

/// Any pass a request names, or why the frame has none.
fn request_pass(frame: &Frame, a: &PassRequest) -> Result<Pass> {
    match a.kind {
        PassKind::LightDepth => light_depth_pass(frame, a.light).map_err(JobError::into_anyhow),
        PassKind::Shadow if frame.shadow_channels == 0 => {
            bail!("pass shadow: the scene has no light with cast_shadow = true")
        }
        kind => Ok(frame_pass(frame, kind)),
    }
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

/// Writes the colour image: PNG as 8-bit sRGB (RGBA with `transparent`),
/// EXR/NPY as linear float.
fn write_color(path: &Path, frame: &Frame, transparent: bool, catcher: Option<u32>) -> Result<()> {
    match OutputFormat::of(path, "output")? {
        OutputFormat::Png if transparent => {
            crate::image::write_png_rgba8(path, frame.width, frame.height, &transparent_rgba(frame, catcher))?
        }
        OutputFormat::Png => crate::image::write_png_rgb8(path, frame.width, frame.height, &frame.srgb8())?,
        OutputFormat::Exr | OutputFormat::Npy => write_pass(path, &frame_pass(frame, PassKind::Color))?,
    }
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

/// The files of one view: (what, path) for the colour image then each pass.
fn view_files(spec: &JobSpec, requests: &[PassRequest], i: usize, n: usize) -> Vec<(String, PathBuf)> {
    let mut files = vec![("the output image".to_string(), view_path(&spec.output_pattern(), i, n))];
    for r in requests {
        files.push((format!("--aov {}={}", r.name, r.pattern.display()), view_path(&r.pattern, i, n)));
    }
    files
}

fn requests(spec: &JobSpec) -> Result<Vec<PassRequest>> {
    spec.passes.iter().map(|(name, pattern)| parse_pass(name, pattern)).collect()
}

/// The files a job writes, relative to its output folder (for `chiaro
/// batch`'s skip-if-done check). Building the views reads the environment
/// map, if the job names one.
pub fn job_files(loaded: &Loaded, spec: &JobSpec, dirs: JobDirs) -> Result<Vec<PathBuf>, JobError> {
    let n = match spec.view_count() {
        Some(n) => n,
        None => views(loaded, spec, dirs.inputs)?.len(),
    };
    files_of(spec, n)
}

/// The files a job of `n` views writes, relative to its output folder.
pub fn files_of(spec: &JobSpec, n: usize) -> Result<Vec<PathBuf>, JobError> {
    spec.validate()?;
    let requests = requests(spec)?;
    let mut files: Vec<PathBuf> = (0..n).flat_map(|i| view_files(spec, &requests, i, n)).map(|f| f.1).collect();
    files.extend(spec.metadata.clone());
    Ok(files)
}

/// A 4x4 matrix as rows (numpy's order), in f64.
fn rows(m: DMat4) -> Vec<[f64; 4]> {
    let t = m.transpose();
    vec![t.x_axis.to_array(), t.y_axis.to_array(), t.z_axis.to_array(), t.w_axis.to_array()]
}

fn dmat(m: Mat4) -> DMat4 {
    m.as_dmat4()
}

/// One view's record: what a dataset writer needs to use its images.
fn view_record(view: &View, index: usize, files: &[(String, PathBuf)], ms: f64) -> serde_json::Value {
    let s = &view.scene;
    let (w, h) = (s.renderer.width, s.renderer.height);
    let c = &s.camera;
    let k = c.intrinsics(w, h).map(|k| {
        let m = k.matrix();
        m.iter().map(|r| r.map(f64::from)).collect::<Vec<_>>()
    });
    serde_json::json!({
        "view": index,
        "name": view.label,
        "width": w,
        "height": h,
        "K": k,
        "world_from_camera_opencv": rows(dmat(c.world_from_camera(PoseConvention::OpenCv))),
        "world_from_camera_opengl": rows(dmat(c.world_from_camera(PoseConvention::OpenGl))),
        "projection_matrix": rows(dmat(c.projection_matrix(w, h))),
        "near": c.near,
        "far": c.far,
        "position": c.position.to_array(),
        "look_at": c.look_at.to_array(),
        "up": c.up.to_array(),
        "render_ms": ms,
        "time": view.time,
        "files": files.iter().map(|(what, p)| serde_json::json!({"what": what, "path": p.display().to_string()})).collect::<Vec<_>>(),
    })
}

/// What each pass's values mean, and what a pixel with nothing on it holds.
fn pass_record(r: &PassRequest, format: OutputFormat) -> serde_json::Value {
    let (meaning, background) = match r.kind {
        PassKind::Color => ("linear RGB before tone mapping", "the background colour"),
        PassKind::Depth => {
            ("z-depth: distance along the camera's viewing axis in scene units (not the range to the camera)", "inf")
        }
        PassKind::Uv => ("the first uv set", "NaN"),
        PassKind::Normal => ("world-space unit normal (shading normal)", "0"),
        PassKind::ObjectId => ("index into objects", "4294967295"),
        PassKind::Albedo => ("linear base colour", "0"),
        PassKind::Shadow => ("one channel per shadow-casting light: 1 lit, 0 shadowed", "1"),
        PassKind::LightDepth => ("the light's shadow-map depth, 0 near to 1 far", "1"),
    };
    let encoding = match format {
        OutputFormat::Npy => "npy: raw values (float32, object_id uint32), shape (H, W[, C]), row 0 at the top",
        OutputFormat::Exr => "exr: float channels (object_id a UINT channel)",
        OutputFormat::Png => "png: an 8-bit view for people, not the data",
    };
    serde_json::json!({"name": r.name, "path": r.pattern.display().to_string(), "meaning": meaning,
                       "background": background, "encoding": encoding})
}

/// Renders every view of `spec` with `renderer` and writes its files under
/// `dirs.outputs`. Every output path is checked before the first render; on
/// any failure nothing is written and existing files are untouched.
/// `progress(done, total)` is called after each view.
pub fn run_job(
    renderer: &Renderer,
    loaded: &Loaded,
    spec: &JobSpec,
    dirs: JobDirs,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<JobOutcome, JobError> {
    Ok(run(renderer, loaded, spec, dirs, progress)?)
}

fn run(
    renderer: &Renderer,
    loaded: &Loaded,
    spec: &JobSpec,
    dirs: JobDirs,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<JobOutcome> {
    spec.validate()?;
    let requests = requests(spec)?;
    let views = views(loaded, spec, dirs.inputs)?;
    let n = views.len();
    let mut outputs = Outputs::default();
    let mut planned = Vec::with_capacity(n);
    for i in 0..n {
        let files = view_files(spec, &requests, i, n);
        let ids = files
            .iter()
            .map(|(what, path)| outputs.plan(what, &dirs.outputs.join(path)))
            .collect::<Result<Vec<_>>>()?;
        planned.push((files, ids));
    }
    let metadata = spec.metadata.as_ref().map(|m| outputs.plan("--metadata", &dirs.outputs.join(m))).transpose()?;
    // Before anything is rendered: an unwritable folder fails first.
    outputs.prepare()?;

    let mut warnings = Vec::new();
    let mut records = Vec::with_capacity(n);
    let mut total_ms = 0.0;
    let mut first: Option<Scene> = None;
    for (i, (files, ids)) in planned.iter().enumerate() {
        let view = views.view(i)?;
        let scene = &view.scene;
        if i == 0 {
            if let Some(w) = lighting_warning(scene) {
                warnings.push(format!("{}: {w}", loaded.path.display()));
            }
            first = Some(scene.clone());
        }
        let mut passes = pass_set(&requests);
        if spec.transparent {
            passes.object_id = true;
            passes.shadow |= view.catcher.is_some();
        }
        // The loaded scene (meshes, textures, environment) and the frame's
        // buffers, charged together before the render.
        charge_render(scene, &passes, spec.memory_limit()).map_err(anyhow::Error::msg)?;
        let start = Instant::now();
        let frame = renderer
            .render(scene, &scene.camera, passes)
            .with_context(|| format!("rendering {} (view {i}, {})", loaded.path.display(), view.label))?;
        let ms = start.elapsed().as_secs_f64() * 1e3;
        total_ms += ms;
        // Every pass is built before this view's files are written.
        let pass_data = requests.iter().map(|r| request_pass(&frame, r)).collect::<Result<Vec<_>>>()?;
        write_color(outputs.staged(ids[0]), &frame, spec.transparent, view.catcher)
            .with_context(|| format!("writing {}", files[0].1.display()))?;
        for ((pass, &id), (_, path)) in pass_data.iter().zip(&ids[1..]).zip(&files[1..]) {
            write_pass(outputs.staged(id), pass).with_context(|| format!("writing {}", path.display()))?;
        }
        records.push(Record {
            json: view_record(&view, i, files, ms),
            triangles: frame.stats.input_triangles,
            raster_triangles: frame.stats.raster_triangles,
            casting_lights: frame.shadow_channels,
        });
        progress(i + 1, n);
    }

    if let (Some(m), Some(id)) = (&spec.metadata, metadata) {
        let text = if m.extension().and_then(|e| e.to_str()) == Some("jsonl") {
            let mut text = String::new();
            for r in &records {
                text.push_str(&serde_json::to_string(&r.json)?);
                text.push('\n');
            }
            text
        } else {
            let json = document(spec, &requests, first.as_ref(), &records, total_ms);
            serde_json::to_string_pretty(&json)?
        };
        std::fs::write(outputs.staged(id), text).with_context(|| format!("writing {}", m.display()))?;
    }
    let files = outputs.targets();
    outputs.commit()?;
    let size = first.as_ref().map_or((0, 0), |s| (s.renderer.width, s.renderer.height));
    let triangles = records.first().map_or(0, |r| r.triangles);
    Ok(JobOutcome { views: n, files, render_ms: total_ms, warnings, size, triangles })
}

/// One rendered view's metadata and counts.
struct Record {
    json: serde_json::Value,
    triangles: usize,
    raster_triangles: usize,
    casting_lights: usize,
}

/// The `.json` metadata: the render's settings, its objects and passes, and every view.
fn document(
    spec: &JobSpec,
    requests: &[PassRequest],
    scene: Option<&Scene>,
    records: &[Record],
    total_ms: f64,
) -> serde_json::Value {
    let Some(scene) = scene else { return serde_json::json!({}) };
    let output = view_path(&spec.output_pattern(), 0, records.len());
    serde_json::json!({
        "scene": spec.scene.display().to_string(),
        "width": scene.renderer.width,
        "height": scene.renderer.height,
        "samples": scene.renderer.samples,
        "perspective_correct": scene.renderer.perspective_correct,
        "render_ms": total_ms,
        "triangles": records.first().map_or(0, |r| r.triangles),
        "raster_triangles": records.first().map_or(0, |r| r.raster_triangles),
        "output": output.display().to_string(),
        // Chiaro has no random sampling: its noise patterns are fixed functions
        // of the pixel, so there is no seed to vary and the same job gives the same bytes.
        "seed": 0,
        "deterministic": true,
        "objects": scene.objects.iter().enumerate().map(|(i, o)| serde_json::json!({"id": i, "name": o.name})).collect::<Vec<_>>(),
        "passes": requests.iter().map(|r| pass_record(r, OutputFormat::of(&r.pattern, "pass").unwrap_or(OutputFormat::Npy))).collect::<Vec<_>>(),
        "shadows": {
            "enabled": scene.renderer.shadow_map.enabled,
            "type": scene.renderer.shadow_map.kind.name(),
            "casting_lights": records.first().map_or(0, |r| r.casting_lights),
        },
        "camera": {
            "position": scene.camera.position.to_array(),
            "look_at": scene.camera.look_at.to_array(),
            "near": scene.camera.near,
            "far": scene.camera.far,
        },
        "views": records.iter().map(|r| r.json.clone()).collect::<Vec<_>>(),
    })
}
