//! What is served: the scene document (the scene file's keys, or those of a
//! staged model), its folder, and the scene each set of edits makes.
//!
//! The document is the one truth: a request's edits are applied to its keys,
//! the result is parsed by the scene loader (textures and models cached), and
//! "Export" writes the same text, so the CLI renders what the page showed.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::{Context, Result, bail};
use chiaro::{LightKind, Projection, Scene};
use chiaro_io::{SceneFileCache, SceneFormat};
use serde_json::json;
use toml::Value;

use super::edits::{self, Edit, Shape};
use super::files;
use super::http_error::HttpError;

/// The page's default image size for a bare model (640×480 is the interactive target).
const MODEL_SIZE: (u32, u32) = (640, 480);

pub struct Session {
    /// The served folder, canonical: the only place files are read from.
    pub root: PathBuf,
    /// The scene file's name (or the model's), for messages and the export's name.
    pub name: String,
    base: toml::Table,
    cache: Mutex<SceneFileCache>,
    /// The scene of the unedited document.
    pub base_scene: Scene,
}

/// A scene built from an edited document, with the document's text.
pub struct Built {
    pub scene: Scene,
    pub text: String,
}

impl Session {
    /// A scene file (TOML or JSON) or a model (.gltf, .glb, .obj), served from its folder.
    pub fn open(path: &Path) -> Result<Session> {
        let full = path.canonicalize().with_context(|| format!("cannot open {}", path.display()))?;
        let root = full.parent().context("the scene has no folder")?.to_path_buf();
        let name = full.file_name().unwrap_or_default().to_string_lossy().into_owned();
        let base = if chiaro_io::asset::is_asset_path(&full) {
            model_document(&full, &name)?
        } else {
            let text = std::fs::read_to_string(&full).with_context(|| format!("cannot read {}", path.display()))?;
            match SceneFormat::from_path(&full) {
                SceneFormat::Toml => toml::from_str(&text).with_context(|| format!("{}: not TOML", path.display()))?,
                SceneFormat::Json => {
                    serde_json::from_str(&text).with_context(|| format!("{}: not a JSON scene", path.display()))?
                }
            }
        };
        let mut session =
            Session { root, name, base, cache: Mutex::new(SceneFileCache::default()), base_scene: Scene::default() };
        let built = session.build(&[]).map_err(|e| anyhow::anyhow!("{}", e.message))?;
        session.base_scene = built.scene;
        Ok(session)
    }

    /// What edits are checked against.
    pub fn shape(&self) -> Shape<'_> {
        let array = |key: &str| self.base.get(key).and_then(Value::as_array).cloned().unwrap_or_default();
        Shape {
            root: &self.root,
            light_types: array("lights")
                .iter()
                .map(|l| l.get("type").and_then(Value::as_str).unwrap_or("").to_string())
                .collect(),
            objects: array("objects").len(),
            materials: self
                .base
                .get("materials")
                .and_then(Value::as_table)
                .map(|t| t.keys().cloned().collect())
                .unwrap_or_default(),
        }
    }

    /// Checks a request's `edits` object.
    pub fn parse_edits(&self, json: &serde_json::Value) -> Result<Vec<Edit>, HttpError> {
        edits::parse_edits(json, &self.shape())
    }

    /// The edited document as scene-file text (TOML), what "Export" writes.
    pub fn document(&self, edits: &[Edit]) -> Result<String, HttpError> {
        let doc = edits::apply(&self.base, edits)?;
        let body = toml::to_string(&doc).map_err(|e| HttpError::new(500, format!("cannot write the scene: {e}")))?;
        Ok(format!(
            "# Exported by `chiaro serve` from {}: render it from that folder with\n#   chiaro render THIS_FILE.toml -o out.png\n{body}",
            self.name
        ))
    }

    /// The scene of the edited document, parsed as `chiaro render` parses a file.
    pub fn build(&self, edits: &[Edit]) -> Result<Built, HttpError> {
        let text = self.document(edits)?;
        let mut cache = self.cache.lock().unwrap_or_else(|p| p.into_inner());
        let loaded = chiaro_io::parse_scene_cached(
            &text,
            SceneFormat::Toml,
            &self.root,
            &self.name,
            &chiaro_io::gltf::LoadOptions::default(),
            &mut cache,
        )
        .map_err(|e| HttpError::bad_request(e.to_string()))?;
        Ok(Built { scene: loaded.scene, text })
    }

    /// The controls the page builds: the document's lights, objects and named
    /// materials with their current values, and the images a map can name.
    pub fn describe(&self) -> serde_json::Value {
        let scene = &self.base_scene;
        let doc = &self.base;
        let get = |t: Option<&Value>, k: &str| t.and_then(|t| t.get(k)).cloned();
        let to_json =
            |v: Option<Value>| v.and_then(|v| serde_json::to_value(v).ok()).unwrap_or(serde_json::Value::Null);
        let lights: Vec<_> = scene
            .lights
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let kind = match l.kind {
                    LightKind::Ambient => "ambient",
                    LightKind::Hemisphere { .. } => "hemisphere",
                    LightKind::Directional { .. } => "directional",
                    LightKind::Point { .. } => "point",
                    LightKind::Spot { .. } => "spot",
                };
                json!({
                    "index": i, "type": kind, "cast_shadow": l.cast_shadow, "position": l.position.to_array(),
                    "shadow": { "bias": l.shadow.bias, "normal_bias": l.shadow.normal_bias, "map_size": l.shadow.map_size },
                })
            })
            .collect();
        let doc_objects = doc.get("objects").and_then(Value::as_array).cloned().unwrap_or_default();
        let objects: Vec<_> = doc_objects
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let flag = |k: &str| o.get(k).and_then(Value::as_bool).unwrap_or(false);
                let name = o.get("name").and_then(Value::as_str).map_or(format!("object{i}"), str::to_string);
                json!({ "index": i, "name": name, "cast_shadow": flag("cast_shadow"), "receive_shadow": flag("receive_shadow") })
            })
            .collect();
        let materials: Vec<_> = doc
            .get("materials")
            .and_then(Value::as_table)
            .map(|t| {
                t.iter()
                    .map(|(name, m)| {
                        let m = Some(m);
                        json!({
                            "name": name,
                            "map": to_json(get(m, "map")),
                            "bump_map": to_json(get(m, "bump_map")),
                            "bump_scale": to_json(get(m, "bump_scale")),
                            "normal_map": to_json(get(m, "normal_map")),
                            "normal_scale": to_json(get(m, "normal_scale")),
                            "tangents": to_json(get(m, "tangents")),
                        })
                    })
                    .collect()
            })
            .unwrap_or_default();
        let r = &scene.renderer;
        json!({
            "name": self.name,
            "renderer": {
                "width": r.width, "height": r.height, "samples": r.samples,
                "perspective_correct": r.perspective_correct,
                "shadow_map": { "enabled": r.shadow_map.enabled, "type": r.shadow_map.kind.name() },
            },
            "camera": { "position": scene.camera.position.to_array(), "look_at": scene.camera.look_at.to_array() },
            "lights": lights,
            "objects": objects,
            "materials": materials,
            "images": files::list_images(&self.root, 200),
            "limits": { "max_side": edits::MAX_SIDE, "max_map_size": edits::MAX_MAP_SIZE, "max_body": super::MAX_BODY },
        })
    }
}

/// A bare model as a scene document: `chiaro_io::stage`'s framing camera,
/// light rig (or the model's lights), neutral environment and ground plane,
/// written as the scene-file keys that make them.
fn model_document(path: &Path, name: &str) -> Result<toml::Table> {
    let asset = chiaro_io::asset::load_asset(path, &Default::default())?;
    let options = chiaro_io::stage::StageOptions {
        ground: true,
        aspect: MODEL_SIZE.0 as f32 / MODEL_SIZE.1 as f32,
        ..Default::default()
    };
    let staged = chiaro_io::stage::stage(&asset, &options);
    let s = &staged.scene;
    let v3 = |v: glam::Vec3| Value::Array(v.to_array().iter().map(|&x| Value::Float(x as f64)).collect());
    let num = |x: f32| Value::Float(x as f64);
    let mut doc = toml::Table::new();
    let mut renderer = toml::Table::new();
    renderer.insert("width".into(), Value::Integer(MODEL_SIZE.0 as i64));
    renderer.insert("height".into(), Value::Integer(MODEL_SIZE.1 as i64));
    renderer.insert("background".into(), v3(s.renderer.background));
    let mut shadow_map = toml::Table::new();
    shadow_map.insert("enabled".into(), Value::Boolean(s.renderer.shadow_map.enabled));
    shadow_map.insert("type".into(), Value::String(s.renderer.shadow_map.kind.name().into()));
    renderer.insert("shadow_map".into(), Value::Table(shadow_map));
    doc.insert("renderer".into(), Value::Table(renderer));

    let c = &s.camera;
    let mut camera = toml::Table::new();
    match c.projection {
        Projection::Perspective { fov_y } => {
            camera.insert("fov".into(), num(fov_y.to_degrees()));
        }
        Projection::Orthographic { left, right, top, bottom } => {
            camera.insert("type".into(), Value::String("orthographic".into()));
            for (k, x) in [("left", left), ("right", right), ("top", top), ("bottom", bottom)] {
                camera.insert(k.into(), num(x));
            }
        }
        Projection::Intrinsics(_) => bail!("{name}: a camera given by intrinsics has no scene-file form"),
    }
    camera.insert("near".into(), num(c.near));
    camera.insert("far".into(), num(c.far));
    camera.insert("position".into(), v3(c.position));
    camera.insert("look_at".into(), v3(c.look_at));
    camera.insert("up".into(), v3(c.up));
    doc.insert("camera".into(), Value::Table(camera));

    let mut env = toml::Table::new();
    env.insert("source".into(), Value::String("neutral".into()));
    doc.insert("environment".into(), Value::Table(env));

    let mut objects = Vec::new();
    let mut model = toml::Table::new();
    model.insert("name".into(), Value::String("asset".into()));
    let mut geometry = toml::Table::new();
    geometry.insert("type".into(), Value::String("mesh".into()));
    geometry.insert("path".into(), Value::String(name.into()));
    model.insert("geometry".into(), Value::Table(geometry));
    model.insert("cast_shadow".into(), Value::Boolean(true));
    model.insert("receive_shadow".into(), Value::Boolean(true));
    objects.push(Value::Table(model));
    if let Some(g) = staged.ground.map(|g| &s.objects[g as usize]) {
        let size = g.mesh.positions.iter().map(|p| p.x).fold(0.0f32, f32::max) * 2.0;
        let mut ground = toml::Table::new();
        ground.insert("name".into(), Value::String("ground".into()));
        let mut geometry = toml::Table::new();
        geometry.insert("type".into(), Value::String("plane".into()));
        geometry.insert("width".into(), num(size));
        geometry.insert("height".into(), num(size));
        ground.insert("geometry".into(), Value::Table(geometry));
        let mut material = toml::Table::new();
        material.insert("type".into(), Value::String("standard".into()));
        material.insert("color".into(), v3(s.materials[g.material].color));
        ground.insert("material".into(), Value::Table(material));
        ground.insert("position".into(), v3(g.transform.position));
        ground.insert("rotation".into(), v3(g.transform.rotation * (180.0 / std::f32::consts::PI)));
        ground.insert("receive_shadow".into(), Value::Boolean(true));
        objects.push(Value::Table(ground));
    }
    doc.insert("objects".into(), Value::Array(objects));

    let lights = s.lights.iter().map(|l| Value::Table(light_table(l, &v3, &num))).collect();
    doc.insert("lights".into(), Value::Array(lights));
    Ok(doc)
}

fn light_table(l: &chiaro::Light, v3: &dyn Fn(glam::Vec3) -> Value, num: &dyn Fn(f32) -> Value) -> toml::Table {
    let mut t = toml::Table::new();
    let mut put = |k: &str, v: Value| {
        t.insert(k.into(), v);
    };
    let kind = match l.kind {
        LightKind::Ambient => "ambient",
        LightKind::Hemisphere { ground_color } => {
            put("ground_color", v3(ground_color));
            "hemisphere"
        }
        LightKind::Directional { target } => {
            put("target", v3(target));
            "directional"
        }
        LightKind::Point { distance, decay } => {
            put("distance", num(distance));
            put("decay", num(decay));
            "point"
        }
        LightKind::Spot { target, angle, penumbra, distance, decay } => {
            put("target", v3(target));
            put("angle", num(angle.to_degrees()));
            put("penumbra", num(penumbra));
            put("distance", num(distance));
            put("decay", num(decay));
            "spot"
        }
    };
    put("type", Value::String(kind.into()));
    put("color", v3(l.color));
    put("intensity", num(l.intensity));
    if !matches!(l.kind, LightKind::Ambient) {
        put("position", v3(l.position));
    }
    if l.cast_shadow {
        put("cast_shadow", Value::Boolean(true));
        let s = &l.shadow;
        let mut shadow = toml::Table::new();
        shadow.insert("map_size".into(), Value::Integer(s.map_size as i64));
        shadow.insert("auto_fit".into(), Value::Boolean(s.auto_fit));
        shadow.insert("bias".into(), num(s.bias));
        shadow.insert("normal_bias".into(), num(s.normal_bias));
        t.insert("shadow".into(), Value::Table(shadow));
    }
    t
}
