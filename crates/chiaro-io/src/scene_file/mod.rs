//! Scene files (TOML, or JSON with the same structure) into a [`chiaro::Scene`].
//!
//! Parsing and range checks happen in one serde pass, so every refusal names
//! the file, the line and the key; references between parts (material names,
//! texture files) are resolved after, and located by searching the source.

mod detail;
mod locate;
mod physical;
mod schema;
mod values;

use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use chiaro::StandardParams;
use chiaro::camera::{Camera, Projection};
use chiaro::primitives::{
    BoxGeometry, CylinderGeometry, PlaneGeometry, Primitive, SphereGeometry, TorusGeometry, TorusKnotGeometry,
};
use chiaro::scene::{AlphaMode, Light, LightKind, Material, Object, RendererSettings, Scene, Transform};
use chiaro::texture::{ColorSpace, MagFilter, MinFilter, Sampler, Texture, TextureMap, UvTransform, Wrap};
use glam::{Vec2, Vec3};

use schema::*;

/// Largest scene file read, so a wrong path (a huge binary) fails fast.
const MAX_SCENE_BYTES: u64 = 64 << 20;

/// A scene file that cannot be used: where, and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    pub file: String,
    /// 1-based line, when the problem has one: the key's line.
    pub line: Option<usize>,
    /// 1-based column (in characters) of the key, when known.
    pub column: Option<usize>,
    /// Starts with the key path (`lights[2].cast_shadow: ...`) where there is one.
    pub message: String,
}

impl SceneError {
    /// An error with no position in the file.
    fn whole_file(file: &str, message: String) -> SceneError {
        SceneError { file: file.to_string(), line: None, column: None, message }
    }

    /// An error at a byte offset of the source.
    fn at_offset(file: &str, text: &str, offset: usize, message: String) -> SceneError {
        let (line, column) = locate::line_column(text, offset);
        SceneError { file: file.to_string(), line: Some(line), column: Some(column), message }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match (self.line, self.column) {
            (Some(line), Some(column)) => write!(f, "{}:{}:{}: {}", self.file, line, column, self.message),
            (Some(line), None) => write!(f, "{}:{}: {}", self.file, line, self.message),
            _ => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

impl std::error::Error for SceneError {}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneFormat {
    Toml,
    Json,
}

impl SceneFormat {
    /// `.json` is JSON; anything else is read as TOML.
    pub fn from_path(path: &Path) -> SceneFormat {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("json") => SceneFormat::Json,
            _ => SceneFormat::Toml,
        }
    }
}

/// Reads and resolves a scene file; relative paths in it are relative to its folder.
pub fn load_scene(path: &Path) -> Result<Scene, SceneError> {
    load_scene_with(path, &crate::gltf::LoadOptions::default())
}

/// [`load_scene`] with options for the assets the scene places. Warnings (e.g.
/// an OBJ's missing `.mtl`) are dropped; [`load_scene_reporting`] returns them.
pub fn load_scene_with(path: &Path, options: &crate::gltf::LoadOptions) -> Result<Scene, SceneError> {
    load_scene_reporting(path, options).map(|loaded| loaded.scene)
}

/// A loaded scene and what its loading warned about, each warning located as
/// `file:line: message`.
pub struct LoadedScene {
    pub scene: Scene,
    pub warnings: Vec<String>,
}

/// [`load_scene_with`], also returning the warnings of the assets it placed.
pub fn load_scene_reporting(path: &Path, options: &crate::gltf::LoadOptions) -> Result<LoadedScene, SceneError> {
    let file = path.display().to_string();
    let error = |message: String| SceneError::whole_file(&file, message);
    let bytes = crate::input_file::read_regular(path, MAX_SCENE_BYTES)
        .map_err(|e| error(format!("cannot read scene file: {e}")))?;
    let text = String::from_utf8(bytes).map_err(|e| error(format!("scene file is not UTF-8 text: {e}")))?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse_scene_reporting(&text, SceneFormat::from_path(path), &base, &file, options)
}

/// Parses scene text. `base_dir` resolves texture paths; `file` names the source in errors.
pub fn parse_scene(text: &str, format: SceneFormat, base_dir: &Path, file: &str) -> Result<Scene, SceneError> {
    parse_scene_with(text, format, base_dir, file, &crate::gltf::LoadOptions::default())
}

/// [`parse_scene`] with options for the assets a scene file places.
pub fn parse_scene_with(
    text: &str,
    format: SceneFormat,
    base_dir: &Path,
    file: &str,
    options: &crate::gltf::LoadOptions,
) -> Result<Scene, SceneError> {
    parse_scene_reporting(text, format, base_dir, file, options).map(|loaded| loaded.scene)
}

fn parse_scene_reporting(
    text: &str,
    format: SceneFormat,
    base_dir: &Path,
    file: &str,
    options: &crate::gltf::LoadOptions,
) -> Result<LoadedScene, SceneError> {
    crate::panic_guard::guard(
        || parse_and_resolve(text, format, base_dir, file, options),
        |message| SceneError::whole_file(file, message),
    )
}

/// The decoded textures and loaded models of earlier parses, kept so a scene
/// parsed again after an edit (`chiaro serve`) reads no file twice. Files are
/// keyed by their path: a file changed on disk after its first use is not re-read.
#[derive(Default)]
pub struct SceneFileCache {
    textures: HashMap<(PathBuf, bool), Arc<Texture>>,
    assets: HashMap<(PathBuf, String), Arc<crate::asset::Asset>>,
}

/// [`parse_scene_with`], with warnings, reusing (and filling) `cache`.
pub fn parse_scene_cached(
    text: &str,
    format: SceneFormat,
    base_dir: &Path,
    file: &str,
    options: &crate::gltf::LoadOptions,
    cache: &mut SceneFileCache,
) -> Result<LoadedScene, SceneError> {
    crate::panic_guard::guard(
        || parse_and_resolve_cached(text, format, base_dir, file, options, cache),
        |message| SceneError::whole_file(file, message),
    )
}

fn parse_and_resolve(
    text: &str,
    format: SceneFormat,
    base_dir: &Path,
    file: &str,
    options: &crate::gltf::LoadOptions,
) -> Result<LoadedScene, SceneError> {
    parse_and_resolve_cached(text, format, base_dir, file, options, &mut SceneFileCache::default())
}

fn parse_and_resolve_cached(
    text: &str,
    format: SceneFormat,
    base_dir: &Path,
    file: &str,
    options: &crate::gltf::LoadOptions,
    cache: &mut SceneFileCache,
) -> Result<LoadedScene, SceneError> {
    let desc: SceneFile = match format {
        SceneFormat::Toml => toml::from_str(text).map_err(|e| {
            let message = e.message().trim().to_string();
            let Some(span) = e.span() else {
                return SceneError::whole_file(file, locate::in_words(&message));
            };
            let located = locate::locate_toml(text, span.start, &message);
            SceneError::at_offset(file, text, located.offset, with_path(&located.path, &located.message))
        })?,
        SceneFormat::Json => serde_json::from_str(text).map_err(|e| {
            let mut message = e.to_string();
            if let Some(i) = message.rfind(" at line ") {
                message.truncate(i);
            }
            if e.line() == 0 {
                return SceneError::whole_file(file, locate::in_words(&message));
            }
            let end = offset_of_line_column(text, e.line(), e.column());
            // The scan of the text finds the element the error is in: the
            // index `schema::indexed` names is not needed.
            let message = locate::without_indices(&message).to_string();
            // The key the value belongs to, and the containers open at it.
            let (offset, message) = locate_value_error(text, end, message, SceneFormat::Json);
            let mut path = locate::json_path_at(text, offset);
            // Point at the key's opening quote.
            let offset = if offset > 0 && text.as_bytes()[offset - 1] == b'"' { offset - 1 } else { offset };
            let (steps, rest) = locate::named_steps(&message);
            for step in steps {
                if path.last() != Some(&step) {
                    path.push(step);
                }
            }
            SceneError::at_offset(file, text, offset, with_path(&path, &locate::in_words(rest)))
        })?,
    };
    let mut resolver = Resolver {
        text,
        file,
        base_dir,
        textures: std::mem::take(&mut cache.textures),
        assets: std::mem::take(&mut cache.assets),
        options: *options,
        warnings: Vec::new(),
        budget: crate::memory_budget::MemoryBudget::new(options.max_memory),
    };
    let scene = resolver.scene(desc);
    // Kept on failure too: what loaded before the error is still good.
    cache.textures = std::mem::take(&mut resolver.textures);
    cache.assets = std::mem::take(&mut resolver.assets);
    Ok(LoadedScene { scene: scene?, warnings: resolver.warnings })
}

/// `path: message`, or the message alone at the top level.
fn with_path(path: &[locate::Step], message: &str) -> String {
    if path.is_empty() { message.to_string() } else { format!("{}: {message}", locate::path_string(path)) }
}

/// Most triangles a scene file may instantiate (all objects together): bounds
/// the pipeline's memory to a few GiB.
pub const MAX_SCENE_TRIANGLES: u64 = chiaro::primitives::MAX_TRIANGLES;

/// Triangles a primitive will have at most, known without building it.
fn primitive_triangles(p: &Primitive) -> u64 {
    p.triangle_bound().min(u64::MAX as u128) as u64
}

/// Byte offset of a 1-based line and column (serde_json's position of an error:
/// the column is just after what it last read).
fn offset_of_line_column(text: &str, line: usize, column: usize) -> usize {
    let start: usize = text.split_inclusive('\n').take(line.saturating_sub(1)).map(str::len).sum();
    let rest = &text[start.min(text.len())..];
    let line_len = rest.find('\n').unwrap_or(rest.len());
    let mut offset = start + column.min(line_len);
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

/// Makes a parse error name its key and point at it. The parsers place a bad
/// value's error at the value (TOML: its start; JSON: just after it) without
/// naming the key, so the key is read from the source before the value. An
/// unknown field inside a tagged table (geometry, light) is reported at the
/// table (TOML: its start; JSON: its end), so it is moved to the field itself.
fn locate_value_error(text: &str, offset: usize, message: String, format: SceneFormat) -> (usize, String) {
    // `schema::keyed` names the field of a tagged table: "`radius`: ...".
    let keyed = message.strip_prefix('`').and_then(|m| m.split_once("`: ")).map(|(k, _)| k);
    let unknown = message.strip_prefix("unknown field `").and_then(|m| m.split('`').next());
    if let Some(field) = unknown.or(keyed) {
        let found = match format {
            SceneFormat::Toml => key_offsets(text, field).into_iter().find(|&o| o >= offset),
            SceneFormat::Json => key_offsets(text, field).into_iter().rev().find(|&o| o < offset),
        };
        return (found.unwrap_or(offset), message);
    }
    if message.starts_with("missing field") {
        return (offset, message);
    }
    let (offset, key) = match format {
        SceneFormat::Toml => (offset, toml_key_before(&text[..offset.min(text.len())])),
        // serde_json reports just after the value, maybe past the next line break:
        // the key's line is the one to show.
        SceneFormat::Json => match json_key_before(&text[..offset.min(text.len())]) {
            Some((at, key)) => (at, Some(key)),
            None => (offset, None),
        },
    };
    match key {
        Some(key) if !message.contains(&format!("`{key}`")) => (offset, format!("`{key}`: {message}")),
        _ => (offset, message),
    }
}

fn is_key_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '-'
}

/// The key of `key = ` ending `before` (the text up to a TOML value).
fn toml_key_before(before: &str) -> Option<&str> {
    let before = before.trim_end().strip_suffix('=')?.trim_end();
    if let Some(quoted) = before.strip_suffix('"').or_else(|| before.strip_suffix('\'')) {
        let start = quoted.rfind(['"', '\''])?;
        return Some(&quoted[start + 1..]);
    }
    let start = before.rfind(|c: char| !is_key_char(c)).map_or(0, |i| i + 1);
    Some(&before[start..]).filter(|k| !k.is_empty())
}

/// The offset and key of the last `"key": ` in `before` (the text up to just after a JSON value).
fn json_key_before(before: &str) -> Option<(usize, &str)> {
    before.rmatch_indices(':').find_map(|(i, _)| {
        let key = before[..i].trim_end().strip_suffix('"')?;
        let start = key.rfind('"')?;
        let key = &key[start + 1..];
        (!key.is_empty() && key.chars().all(is_key_char)).then_some((start, key))
    })
}

/// Offsets where `key` appears as a key: `key =`, `"key":`, `[key]`, `[key.x]`, `a.key =`.
fn key_offsets(text: &str, key: &str) -> Vec<usize> {
    text.match_indices(key)
        .filter(|&(i, _)| {
            let before = text[..i].chars().next_back();
            let before_ok = before.is_none_or(|c| !is_key_char(c));
            let after = text[i + key.len()..].trim_start_matches(['"', '\'']).trim_start();
            let after_ok = after.starts_with(['=', ':', ']', '.']);
            before_ok && after_ok
        })
        .map(|(i, _)| i)
        .collect()
}

/// Byte offset of the key at the end of `path`, each key searched after the one before.
fn offset_of_key_path(text: &str, path: &[&str]) -> Option<usize> {
    let mut from = 0;
    for key in path {
        from = key_offsets(text, key).into_iter().find(|&o| o >= from)?;
    }
    Some(from)
}

/// Turns the parsed description into the scene model: names to indices,
/// degrees to radians, texture files to textures (each file decoded once).
struct Resolver<'a> {
    text: &'a str,
    file: &'a str,
    base_dir: &'a Path,
    textures: HashMap<(PathBuf, bool), Arc<Texture>>,
    options: crate::gltf::LoadOptions,
    assets: HashMap<(PathBuf, String), Arc<crate::asset::Asset>>,
    warnings: Vec<String>,
    /// What the scene file's own textures may take (`--max-memory`).
    budget: crate::memory_budget::MemoryBudget,
}

impl Resolver<'_> {
    /// An error located at the first line where `needle` appears as a string literal.
    fn error_at(&self, needle: &str, message: String) -> SceneError {
        let quoted = [format!("\"{needle}\""), format!("'{needle}'")];
        match quoted.iter().filter_map(|q| self.text.find(q.as_str())).min() {
            Some(offset) => SceneError::at_offset(self.file, self.text, offset, message),
            None => SceneError::whole_file(self.file, message),
        }
    }

    /// An error located at the first of `paths` (key paths such as `["camera", "near"]`)
    /// found in the source.
    fn error_at_key(&self, paths: &[&[&str]], message: String) -> SceneError {
        match paths.iter().find_map(|p| offset_of_key_path(self.text, p)) {
            Some(offset) => SceneError::at_offset(self.file, self.text, offset, message),
            None => SceneError::whole_file(self.file, message),
        }
    }

    fn scene(&mut self, desc: SceneFile) -> Result<Scene, SceneError> {
        let renderer = self.renderer(&desc.renderer)?;
        let (camera, cameras) = self.cameras(&desc)?;
        let mut materials = Vec::new();
        let mut by_name = HashMap::new();
        for (name, m) in &desc.materials {
            by_name.insert(name.clone(), materials.len());
            materials.push(self.material(name, m, &format!("materials.{name}"))?);
        }
        let mut default_material = None;
        let mut objects = Vec::new();
        let mut meshes: Vec<(Primitive, Arc<chiaro::Mesh>)> = Vec::new();
        let mut triangles = 0u64;
        for (i, o) in desc.objects.iter().enumerate() {
            let name = o.name.clone().unwrap_or_else(|| format!("object{i}"));
            let material = match &o.material {
                Some(MaterialRef::Name(m)) => *by_name.get(m).ok_or_else(|| {
                    let known: Vec<_> = by_name.keys().map(String::as_str).collect();
                    self.error_at(
                        m,
                        format!(
                            "objects[{i}].material: no material named '{m}' (defined: {})",
                            if known.is_empty() { "none".to_string() } else { known.join(", ") }
                        ),
                    )
                })?,
                Some(MaterialRef::Inline(m)) => {
                    materials.push(self.material(&name, m, &format!("objects[{i}].material"))?);
                    materials.len() - 1
                }
                None => *default_material.get_or_insert_with(|| {
                    materials.push(Material { name: "default".into(), ..Material::default() });
                    materials.len() - 1
                }),
            };
            if let GeometryDesc::Mesh { path, animation, time, variant } = &o.geometry {
                let pose = crate::gltf::PoseRequest {
                    animation: animation.as_ref().map(|a| a.0.clone()),
                    time: *time,
                    variant: variant.clone(),
                };
                let transform = Transform {
                    position: o.position.map_or(Vec3::ZERO, |v| v.0),
                    rotation: o.rotation.map_or(Vec3::ZERO, |v| v.0 * (std::f32::consts::PI / 180.0)),
                    scale: o.scale.map_or(Vec3::ONE, |v| v.0),
                };
                let asset = self.asset(path, &pose, &format!("objects[{i}] ('{name}').geometry"))?;
                let explicit = o.material.is_some().then_some(material);
                let mut scene = Scene { materials: std::mem::take(&mut materials), ..Scene::default() };
                asset.add_to_scene(&mut scene, &name, transform, explicit);
                materials = scene.materials;
                triangles += scene.objects.iter().map(|o| o.mesh.triangle_count() as u64).sum::<u64>();
                if triangles > MAX_SCENE_TRIANGLES {
                    return Err(self.error_at(path, format!("objects[{i}] ('{name}'): the scene would have {triangles} triangles; the limit is {MAX_SCENE_TRIANGLES}")));
                }
                for mut obj in scene.objects {
                    obj.cast_shadow = o.cast_shadow;
                    obj.receive_shadow = o.receive_shadow;
                    obj.visible = o.visible;
                    objects.push(obj);
                }
                continue;
            }
            // Each object has one `geometry` key, so the i-th one is this object's.
            let at_geometry = |message: String| match key_offsets(self.text, "geometry").get(i) {
                Some(&o) => SceneError::at_offset(self.file, self.text, o, message),
                None => SceneError::whole_file(self.file, message),
            };
            let over_budget = |total: u64| {
                if total > MAX_SCENE_TRIANGLES {
                    return Err(at_geometry(format!(
                        "objects[{i}] ('{name}'): the scene would have {total} triangles; the limit is {MAX_SCENE_TRIANGLES}"
                    )));
                }
                Ok(())
            };
            let mesh = match &o.geometry {
                GeometryDesc::Mesh { .. } => unreachable!("mesh geometry is placed as an asset above"),
                geometry => {
                    let primitive = primitive(geometry);
                    primitive.validate().map_err(|e| at_geometry(format!("objects[{i}] ('{name}').geometry: {e}")))?;
                    // The budget is checked from the parameters, before building.
                    over_budget(triangles + primitive_triangles(&primitive))?;
                    // Objects with the same geometry share one mesh.
                    match meshes.iter().find(|(p, _)| *p == primitive) {
                        Some((_, mesh)) => Arc::clone(mesh),
                        None => {
                            let mesh = Arc::new(primitive.mesh());
                            meshes.push((primitive, Arc::clone(&mesh)));
                            mesh
                        }
                    }
                }
            };
            triangles += mesh.triangle_count() as u64;
            over_budget(triangles)?;
            objects.push(Object {
                name,
                mesh,
                material,
                transform: Transform {
                    position: o.position.map_or(Vec3::ZERO, |v| v.0),
                    rotation: o.rotation.map_or(Vec3::ZERO, |v| v.0 * (std::f32::consts::PI / 180.0)),
                    scale: o.scale.map_or(Vec3::ONE, |v| v.0),
                },
                cast_shadow: o.cast_shadow,
                receive_shadow: o.receive_shadow,
                visible: o.visible,
            });
        }
        let lights = desc.lights.iter().enumerate().map(|(i, l)| self.light_checked(i, l)).collect::<Result<_, _>>()?;
        let environment = match &desc.environment {
            Some(e) => Some(Arc::new(self.environment(e)?)),
            None => None,
        };
        Ok(Scene { renderer, camera, cameras, materials, objects, lights, environment })
    }

    fn environment(&self, e: &EnvironmentDesc) -> Result<chiaro::environment::Environment, SceneError> {
        let mut env = if e.source == "neutral" {
            chiaro::environment::Environment::neutral()
        } else {
            let path = self.base_dir.join(&e.source);
            let image = crate::hdr::read_hdr_within(&path, &self.budget)
                .map_err(|err| self.error_at(&e.source, format!("environment.source: {err}")))?;
            chiaro::environment::Environment::from_equirect(image)
        };
        env.intensity = e.intensity;
        env.show_background = e.background;
        Ok(env)
    }

    fn renderer(&self, r: &RendererDesc) -> Result<RendererSettings, SceneError> {
        let pixels = r.width as u64 * r.height as u64;
        if pixels > chiaro::MAX_IMAGE_PIXELS {
            return Err(self.error_at_key(
                &[&["renderer", "width"], &["renderer", "height"], &["renderer"]],
                format!(
                    "renderer: width x height = {}x{} is {pixels} pixels; the limit is {}",
                    r.width,
                    r.height,
                    chiaro::MAX_IMAGE_PIXELS
                ),
            ));
        }
        Ok(RendererSettings {
            width: r.width,
            height: r.height,
            background: r.background.map_or(Vec3::ZERO, |c| c.0),
            samples: r.samples.unwrap_or(if r.antialias { 4 } else { 1 }),
            perspective_correct: r.perspective_correct,
            tone_mapping: r.tone_mapping,
            exposure: r.exposure,
            shadow_map: chiaro::ShadowMapSettings { enabled: r.shadow_map.enabled, kind: r.shadow_map.kind },
            transmission_resolution_scale: r.transmission_resolution_scale,
        })
    }

    /// An error about `key`'s `field` (`key` is "camera" or "cameras[i]").
    fn camera_error(&self, key: &str, c: &CameraDesc, fields: &[&str], message: String) -> SceneError {
        if key == "camera" {
            let paths: Vec<[&str; 2]> = fields.iter().chain(&["type"]).map(|f| ["camera", *f]).collect();
            let mut refs: Vec<&[&str]> = paths.iter().map(|p| &p[..]).collect();
            refs.push(&["camera"]);
            return self.error_at_key(&refs, message);
        }
        match &c.name {
            Some(name) => self.error_at(name, message),
            None => self.error_at_key(&[&["cameras"]], message),
        }
    }

    /// The default camera and the named ones: `[camera]` is the default, else the first `[[cameras]]`.
    fn cameras(&self, desc: &SceneFile) -> Result<(Camera, Vec<chiaro::NamedCamera>), SceneError> {
        let mut named = Vec::new();
        for (i, c) in desc.cameras.iter().enumerate() {
            let key = format!("cameras[{i}]");
            let Some(name) = c.name.clone() else {
                return Err(self.camera_error(
                    &key,
                    c,
                    &[],
                    format!("{key}: needs a name (name = \"...\"), which --camera picks"),
                ));
            };
            if named.iter().any(|n: &chiaro::NamedCamera| n.name == name) {
                return Err(self.camera_error(&key, c, &[], format!("{key}: a second camera named \"{name}\"")));
            }
            named.push(chiaro::NamedCamera { camera: self.camera(&key, c)?, name });
        }
        let default = match (&desc.camera, named.first()) {
            (Some(c), _) => self.camera("camera", c)?,
            (None, Some(first)) => first.camera,
            (None, None) => self.camera("camera", &CameraDesc::default())?,
        };
        Ok((default, named))
    }

    fn camera(&self, key: &str, c: &CameraDesc) -> Result<Camera, SceneError> {
        let err = |fields: &[&str], message: String| self.camera_error(key, c, fields, message);
        if c.kind != CameraType::Intrinsics
            && let Some(f) = [("fx", c.fx), ("fy", c.fy), ("cx", c.cx), ("cy", c.cy)].iter().find(|f| f.1.is_some())
        {
            return Err(err(
                &[f.0],
                format!("{key}.{}: only a camera of type = \"intrinsics\" has fx, fy, cx, cy", f.0),
            ));
        }
        let projection = match c.kind {
            CameraType::Perspective | CameraType::Intrinsics => {
                if c.near <= 0.0 {
                    return Err(err(&["near"], format!("{key}.near = {}: must be greater than 0", c.near)));
                }
                if c.kind == CameraType::Intrinsics {
                    let (Some(fx), Some(fy), Some(cx), Some(cy)) = (c.fx, c.fy, c.cx, c.cy) else {
                        return Err(err(
                            &["fx", "fy", "cx", "cy"],
                            format!("{key}: type = \"intrinsics\" needs fx, fy, cx and cy (pixels)"),
                        ));
                    };
                    if fx <= 0.0 || fy <= 0.0 {
                        return Err(err(
                            &["fx", "fy"],
                            format!("{key}: fx ({fx}) and fy ({fy}) must be greater than 0 (focal lengths in pixels)"),
                        ));
                    }
                    Projection::Intrinsics(chiaro::Intrinsics { fx, fy, cx, cy })
                } else {
                    Projection::Perspective { fov_y: c.fov.to_radians() }
                }
            }
            CameraType::Orthographic => {
                if c.left >= c.right || c.bottom >= c.top {
                    return Err(err(
                        &["left", "right", "bottom", "top"],
                        format!(
                            "{key}: need left < right and bottom < top (got left {}, right {}, bottom {}, top {})",
                            c.left, c.right, c.bottom, c.top
                        ),
                    ));
                }
                Projection::Orthographic { left: c.left, right: c.right, top: c.top, bottom: c.bottom }
            }
        };
        if c.near >= c.far {
            return Err(err(&["near", "far"], format!("{key}: near ({}) must be less than far ({})", c.near, c.far)));
        }
        if let Some(rows) = c.pose {
            if c.position.is_some() || c.look_at.is_some() || c.up.is_some() {
                return Err(err(&["pose"], format!("{key}: give either pose or position / look_at / up, not both")));
            }
            let m = glam::DMat4::from_cols_array_2d(&rows).transpose();
            let (x, y, z) = (m.x_axis.truncate(), m.y_axis.truncate(), m.z_axis.truncate());
            let orthogonal = (x.dot(y).abs() + y.dot(z).abs() + z.dot(x).abs())
                < 1e-3 * (x.length() * y.length() * z.length()).max(1e-30);
            let homogeneous = m.row(3) == glam::DVec4::new(0.0, 0.0, 0.0, 1.0);
            if !m.is_finite() || y.length() < 1e-9 || z.length() < 1e-9 || !orthogonal || !homogeneous {
                return Err(err(
                    &["pose"],
                    format!(
                        "{key}.pose: must be a finite 4x4 camera-to-world matrix, rows as written, with orthogonal \
                         axes and a last row of [0, 0, 0, 1]"
                    ),
                ));
            }
            let convention = match c.convention {
                ConventionDesc::Opencv => chiaro::PoseConvention::OpenCv,
                ConventionDesc::Opengl => chiaro::PoseConvention::OpenGl,
            };
            let camera = Camera { projection, near: c.near, far: c.far, ..Camera::default() };
            return Ok(camera.with_pose(m.as_mat4(), convention));
        }
        let position = c.position.map_or(Vec3::ZERO, |v| v.0);
        // three.js cameras look down -Z until told otherwise.
        let look_at = c.look_at.map_or(position - Vec3::Z, |v| v.0);
        if look_at == position {
            return Err(err(
                &["look_at", "position"],
                format!("{key}: look_at equals position, so there is no view direction"),
            ));
        }
        let up = c.up.map_or(Vec3::Y, |v| v.0);
        if up.length_squared() == 0.0 {
            return Err(err(&["up"], format!("{key}.up must not be the zero vector")));
        }
        Ok(Camera { projection, near: c.near, far: c.far, position, look_at, up })
    }

    fn material(&mut self, name: &str, m: &MaterialDesc, key: &str) -> Result<Material, SceneError> {
        let defaults = Material::default();
        let kind = m.kind.kind();
        let data = |this: &mut Self, t: &Option<TextureDesc>, slot: &str| {
            t.as_ref().map(|t| this.texture(t, ColorSpace::Linear, &format!("{key}.{slot}"))).transpose()
        };
        let standard = StandardParams {
            metalness: m.metalness,
            roughness: m.roughness,
            metalness_map: data(self, &m.metalness_map, "metalness_map")?,
            roughness_map: data(self, &m.roughness_map, "roughness_map")?,
            ao_map: data(self, &m.ao_map, "ao_map")?,
            ao_map_intensity: m.ao_map_intensity,
            emissive_intensity: m.emissive_intensity,
            env_map_intensity: m.env_map_intensity,
            physical: self.physical(m, key)?,
        };
        let alpha_mode = if m.alpha_test > 0.0 {
            AlphaMode::Mask { cutoff: m.alpha_test }
        } else if m.transparent {
            AlphaMode::Blend
        } else {
            AlphaMode::Opaque
        };
        let mut material = Material {
            name: name.to_string(),
            kind,
            color: m.color.map_or(defaults.color, |c| c.0),
            map: m.map.as_ref().map(|t| self.texture(t, ColorSpace::Srgb, &format!("{key}.map"))).transpose()?,
            specular: m.specular.map_or(defaults.specular, |c| c.0),
            shininess: m.shininess,
            emissive: m.emissive.map_or(Vec3::ZERO, |c| c.0),
            emissive_map: m
                .emissive_map
                .as_ref()
                .map(|t| self.texture(t, ColorSpace::Srgb, &format!("{key}.emissive_map")))
                .transpose()?,
            side: m.side,
            standard,
            alpha_mode,
            opacity: m.opacity,
            ..defaults
        };
        self.surface_detail(m, key, &mut material)?;
        Ok(material)
    }

    /// Loads a texture map; `default_space` is sRGB for colour maps, linear for data maps.
    fn texture(&mut self, t: &TextureDesc, default_space: ColorSpace, key: &str) -> Result<TextureMap, SceneError> {
        let table = match t {
            TextureDesc::Path(path) => TextureTable {
                path: path.clone(),
                color_space: None,
                wrap: None,
                wrap_s: None,
                wrap_t: None,
                mag_filter: None,
                min_filter: None,
                anisotropy: None,
                repeat: None,
                offset: None,
                rotation: None,
                center: None,
                channel: None,
            },
            TextureDesc::Table(table) => table.clone(),
        };
        let space = table.color_space.unwrap_or(default_space);
        let full = self.base_dir.join(&table.path);
        let cache_key = (full.clone(), space == ColorSpace::Srgb);
        let texture = match self.textures.get(&cache_key) {
            Some(t) => t.clone(),
            None => {
                let image = crate::input_file::read_regular(&full, crate::input_file::MAX_INPUT_BYTES)
                    .map_err(|cause| crate::image::ImageError::Io { path: full.clone(), action: "read", cause })
                    .and_then(|bytes| {
                        crate::image::decode_image_within(&bytes, &full.display().to_string(), &self.budget)
                    })
                    .map_err(|e| self.error_at(&table.path, format!("{key}: cannot use texture: {e}")))?;
                let texture = Texture::from_rgba8(image.width, image.height, &image.pixels, space)
                    .map_err(|e| self.error_at(&table.path, format!("{key}: {e}")))?;
                let texture = Arc::new(texture);
                self.textures.insert(cache_key, texture.clone());
                texture
            }
        };
        // Scene files default to clamp (three.js ClampToEdgeWrapping).
        let wrap = |w: Option<Wrap>| w.or(table.wrap).unwrap_or(Wrap::Clamp);
        let sampler = Sampler {
            wrap_s: wrap(table.wrap_s),
            wrap_t: wrap(table.wrap_t),
            mag_filter: table.mag_filter.unwrap_or(MagFilter::Linear),
            min_filter: table.min_filter.unwrap_or(MinFilter::LinearMipmapLinear),
            anisotropy: table.anisotropy.unwrap_or(1),
        };
        let transform = UvTransform {
            offset: table.offset.map_or(Vec2::ZERO, |v| v.0),
            repeat: table.repeat.map_or(Vec2::ONE, |v| v.0),
            rotation: table.rotation.unwrap_or(0.0).to_radians(),
            center: table.center.map_or(Vec2::ZERO, |v| v.0),
            affine: None,
        };
        let channel = table.channel.unwrap_or(0);
        if channel > 1 {
            return Err(self.error_at(
                &table.path,
                format!("{key}.channel is {channel}; it must be 0 (the mesh's uvs) or 1 (its second uv set)"),
            ));
        }
        Ok(TextureMap { texture, sampler, transform, channel })
    }
}

impl Resolver<'_> {
    /// A light, with its shadow camera checked.
    fn light_checked(&self, i: usize, l: &LightDesc) -> Result<Light, SceneError> {
        let light = light(l);
        // Light i's shadow table is the i-th light's `shadow` key at the earliest;
        // point at the first `shadow` key on or after the i-th `[[lights]]`.
        let at_shadow = |message: String| {
            let start = key_offsets(self.text, "lights").get(i).copied().unwrap_or(0);
            let at = key_offsets(self.text, "shadow").into_iter().find(|&o| o >= start).unwrap_or(start);
            SceneError::at_offset(self.file, self.text, at, message)
        };
        let c = light.shadow.camera;
        if light.cast_shadow {
            if c.left >= c.right || c.bottom >= c.top || c.near >= c.far {
                return Err(at_shadow(format!(
                    "lights[{i}].shadow.camera: need left < right, bottom < top and near < far \
                     (got left {}, right {}, bottom {}, top {}, near {}, far {})",
                    c.left, c.right, c.bottom, c.top, c.near, c.far
                )));
            }
            if !matches!(light.kind, LightKind::Directional { .. }) && c.near <= 0.0 {
                return Err(at_shadow(format!("lights[{i}].shadow.camera.near = {}: must be > 0", c.near)));
            }
        }
        Ok(light)
    }
}

/// A light's `shadow` table over three.js's defaults.
fn light_shadow(s: &ShadowDesc) -> chiaro::LightShadow {
    let d = chiaro::LightShadow::default();
    let c = &s.camera;
    chiaro::LightShadow {
        map_size: s.map_size.unwrap_or(d.map_size),
        bias: s.bias.unwrap_or(d.bias),
        normal_bias: s.normal_bias.unwrap_or(d.normal_bias),
        slope_bias: s.slope_bias.unwrap_or(d.slope_bias),
        radius: s.radius.unwrap_or(d.radius),
        blur_samples: s.blur_samples.unwrap_or(d.blur_samples),
        camera: chiaro::ShadowFrustum {
            left: c.left.unwrap_or(d.camera.left),
            right: c.right.unwrap_or(d.camera.right),
            top: c.top.unwrap_or(d.camera.top),
            bottom: c.bottom.unwrap_or(d.camera.bottom),
            near: c.near.unwrap_or(d.camera.near),
            far: c.far.unwrap_or(d.camera.far),
        },
        auto_fit: s.auto_fit,
        size: s.size.unwrap_or(d.size),
    }
}

fn deg(d: f32) -> f32 {
    d.to_radians()
}

fn primitive(g: &GeometryDesc) -> Primitive {
    match *g {
        GeometryDesc::Mesh { .. } => unreachable!("mesh geometry is loaded, not built"),
        GeometryDesc::Plane { width, height, width_segments, height_segments } => {
            Primitive::Plane(PlaneGeometry { width, height, width_segments, height_segments })
        }
        GeometryDesc::Box { width, height, depth, width_segments, height_segments, depth_segments } => {
            Primitive::Box(BoxGeometry { width, height, depth, width_segments, height_segments, depth_segments })
        }
        GeometryDesc::Sphere {
            radius,
            width_segments,
            height_segments,
            phi_start,
            phi_length,
            theta_start,
            theta_length,
        } => Primitive::Sphere(SphereGeometry {
            radius,
            width_segments,
            height_segments,
            phi_start: deg(phi_start),
            phi_length: deg(phi_length),
            theta_start: deg(theta_start),
            theta_length: deg(theta_length),
        }),
        GeometryDesc::Cylinder {
            radius_top,
            radius_bottom,
            height,
            radial_segments,
            height_segments,
            open_ended,
            theta_start,
            theta_length,
        } => Primitive::Cylinder(CylinderGeometry {
            radius_top,
            radius_bottom,
            height,
            radial_segments,
            height_segments,
            open_ended,
            theta_start: deg(theta_start),
            theta_length: deg(theta_length),
        }),
        GeometryDesc::Torus { radius, tube, radial_segments, tubular_segments, arc } => {
            Primitive::Torus(TorusGeometry { radius, tube, radial_segments, tubular_segments, arc: deg(arc) })
        }
        GeometryDesc::TorusKnot { radius, tube, tubular_segments, radial_segments, p, q } => {
            Primitive::TorusKnot(TorusKnotGeometry { radius, tube, tubular_segments, radial_segments, p, q })
        }
    }
}

fn light(l: &LightDesc) -> Light {
    let white = |c: &Option<values::Color>| c.map_or(Vec3::ONE, |c| c.0);
    let up = |p: &Option<values::V3>| p.map_or(Vec3::Y, |v| v.0);
    let origin = |p: &Option<values::V3>| p.map_or(Vec3::ZERO, |v| v.0);
    match l {
        LightDesc::Ambient { color, intensity, .. } => {
            Light::new(LightKind::Ambient, white(color), *intensity, Vec3::ZERO)
        }
        LightDesc::Hemisphere { color, ground_color, intensity, position, .. } => Light::new(
            LightKind::Hemisphere { ground_color: ground_color.map_or(Vec3::ONE, |c| c.0) },
            white(color),
            *intensity,
            up(position),
        ),
        LightDesc::Directional { color, intensity, position, target, cast_shadow, shadow } => Light {
            cast_shadow: *cast_shadow,
            shadow: light_shadow(shadow),
            kind: LightKind::Directional { target: origin(target) },
            color: white(color),
            intensity: *intensity,
            position: up(position),
        },
        LightDesc::Point { color, intensity, position, distance, decay, cast_shadow, shadow } => Light {
            cast_shadow: *cast_shadow,
            shadow: light_shadow(shadow),
            kind: LightKind::Point { distance: *distance, decay: *decay },
            color: white(color),
            intensity: *intensity,
            position: origin(position),
        },
        LightDesc::Spot {
            color,
            intensity,
            position,
            target,
            distance,
            decay,
            angle,
            penumbra,
            cast_shadow,
            shadow,
        } => Light {
            cast_shadow: *cast_shadow,
            shadow: light_shadow(shadow),
            kind: LightKind::Spot {
                target: origin(target),
                angle: angle.to_radians(),
                penumbra: *penumbra,
                distance: *distance,
                decay: *decay,
            },
            color: white(color),
            intensity: *intensity,
            position: up(position),
        },
    }
}
