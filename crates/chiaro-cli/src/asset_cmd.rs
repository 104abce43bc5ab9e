//! `chiaro render model.glb`: a scene made around a bare asset: framed by its
//! bounds (or its own first camera), its own lights or a default rig, a
//! neutral studio environment, an optional ground plane.

use std::path::Path;
use std::sync::Arc;

use anyhow::{Result, bail};
use chiaro::camera::{Camera, Projection};
use chiaro::environment::Environment;
use chiaro::primitives::PlaneGeometry;
use chiaro::scene::{Light, LightKind, Material, MaterialKind, Object, Scene, Transform};
use chiaro::tonemap::ToneMapping;
use chiaro_io::asset::{LoadOptions, load_asset};
use glam::Vec3;

use crate::render_cmd::RenderArgs;

/// Options for bare models (`--view` … `--transparent`: refused with a scene
/// file, whose `[camera]` and objects say the same), and `--background`,
/// `--environment`, `--tone-mapping`, `--exposure` for every render.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct AssetArgs {
    /// Bare model only: view direction, front (+Z), back, left, right, top or
    /// bottom [default: front, raised 15°; a flat model is never seen edge-on].
    #[arg(long)]
    pub view: Option<String>,
    /// Bare model only: degrees around the vertical axis, added to the view.
    #[arg(long, allow_negative_numbers = true)]
    pub azimuth: Option<f32>,
    /// Bare model only: degrees above the horizon, in [-90, 90], added to the
    /// view's (top is 90) [default: 15 without --view].
    #[arg(long, allow_negative_numbers = true)]
    pub elevation: Option<f32>,
    /// Bare model only: vertical field of view in degrees, in (0, 180) [default: 40].
    #[arg(long)]
    pub fov: Option<f32>,
    /// Bare model only: add a ground plane under the model that catches its
    /// shadow (with --transparent, only the shadow is drawn).
    #[arg(long)]
    pub ground: bool,
    /// Write RGBA PNG with alpha 0 where nothing was drawn (with --ground: alpha
    /// from the ground's shadow, so the PNG composites onto any background).
    #[arg(long)]
    pub transparent: bool,
    /// Background colour, "#rrggbb" (sRGB).
    #[arg(long)]
    pub background: Option<String>,
    /// Let asset URIs point outside the asset's folder.
    #[arg(long)]
    pub allow_outside_paths: bool,
    /// The memory a run may take for what its inputs make big (each file's
    /// arrays and textures as it loads; the loaded scene and the frame's
    /// buffers before rendering): 4G, 512M, or bytes. Over it is an error
    /// that says what was too big and by how much.
    #[arg(long, value_name = "SIZE", default_value = "4G", value_parser = parse_memory)]
    pub max_memory: u64,
    /// Environment light: "neutral", "none" or an equirectangular .hdr path
    /// relative to the current folder (bare models default to neutral; a
    /// scene's `[environment]` intensity and background are kept).
    #[arg(long)]
    pub environment: Option<String>,
    /// Tone mapping: none, aces, agx, neutral, reinhard.
    #[arg(long)]
    pub tone_mapping: Option<String>,
    /// Exposure multiplier applied before tone mapping (three.js
    /// toneMappingExposure), ≥ 0 [default: the scene's, else 1].
    #[arg(long)]
    pub exposure: Option<f32>,
}

/// Default field of view of the framing camera, in degrees.
const DEFAULT_FOV: f32 = 40.0;
/// Default elevation of the framing camera, in degrees (model-viewer's
/// default orbit is 75° from the pole).
const DEFAULT_ELEVATION: f32 = 15.0;

impl AssetArgs {
    /// The bare-model flags given, by name.
    fn bare_model_flags(&self) -> Vec<&'static str> {
        let given = [
            ("--view", self.view.is_some()),
            ("--azimuth", self.azimuth.is_some()),
            ("--elevation", self.elevation.is_some()),
            ("--fov", self.fov.is_some()),
            ("--ground", self.ground),
        ];
        given.into_iter().filter(|(_, on)| *on).map(|(name, _)| name).collect()
    }

    /// Checks every bare-model flag's value, whatever is rendered.
    pub fn validate(&self) -> Result<()> {
        if let Some(v) = &self.view {
            base_angles(v)?;
        }
        if let Some(a) = self.azimuth
            && !a.is_finite()
        {
            bail!("--azimuth {a}: must be a finite number of degrees");
        }
        if let Some(e) = self.elevation
            && !(-90.0..=90.0).contains(&e)
        {
            bail!("--elevation {e}: must be in [-90, 90] degrees (90 looks straight down)");
        }
        if let Some(f) = self.fov
            && !(f > 0.0 && f < 180.0)
        {
            bail!("--fov {f}: the vertical field of view must be in (0, 180) degrees");
        }
        Ok(())
    }

    /// Refuses the bare-model flags with a scene file: its `[camera]` and
    /// objects are the scene's own, and silently ignoring a flag misleads.
    pub fn refuse_with_scene_file(&self) -> Result<()> {
        let flags = self.bare_model_flags();
        if !flags.is_empty() {
            bail!(
                "{} only apply to a bare model (.gltf, .glb, .obj); a scene file sets its view in [camera] \
                 (position, look_at, fov) and its ground as an object",
                flags.join(", ")
            );
        }
        Ok(())
    }
}

/// Parses "#rrggbb" (sRGB) into linear RGB.
pub fn parse_color(s: &str) -> Result<Vec3> {
    let hex = s.trim_start_matches('#');
    let Ok(v) = u32::from_str_radix(hex, 16) else { bail!("colour '{s}': expected #rrggbb") };
    if hex.len() != 6 {
        bail!("colour '{s}': expected #rrggbb");
    }
    let c = |shift: u32| chiaro::color::srgb_to_linear(((v >> shift) & 0xff) as f32 / 255.0);
    Ok(Vec3::new(c(16), c(8), c(0)))
}

/// A named view's (azimuth, elevation) in degrees.
fn base_angles(view: &str) -> Result<(f32, f32)> {
    Ok(match view {
        "front" => (0.0, 0.0),
        "back" => (180.0, 0.0),
        "right" => (90.0, 0.0),
        "left" => (-90.0, 0.0),
        "top" => (0.0, 90.0),
        "bottom" => (0.0, -90.0),
        v => bail!("--view {v}: use front, back, left, right, top or bottom"),
    })
}

/// Unit vector from the target towards the camera at (azimuth, elevation) degrees;
/// the poles are held just off ±90° so the camera keeps a horizontal heading.
fn direction(azimuth: f32, elevation: f32) -> Vec3 {
    let az = azimuth.to_radians();
    let el = elevation.clamp(-89.9, 89.9).to_radians();
    Vec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos())
}

/// How much of a box of `extent` a viewer along `dir` sees: its projected
/// area (Σ |dᵢ|·(area of the face across axis i)) over its largest face's.
fn visible_fraction(extent: Vec3, dir: Vec3) -> f32 {
    let faces = Vec3::new(extent.y * extent.z, extent.x * extent.z, extent.x * extent.y);
    let largest = faces.max_element();
    if largest <= 0.0 { 1.0 } else { dir.abs().dot(faces) / largest }
}

/// Unit vector from the target towards the camera. With no view flags: front,
/// raised [`DEFAULT_ELEVATION`]; a flat model that this sees less than half of
/// (a ground plane, a card seen from its edge) is turned towards its face.
fn view_direction(a: &AssetArgs, extent: Vec3) -> Result<Vec3> {
    let (base_az, base_el) = base_angles(a.view.as_deref().unwrap_or("front"))?;
    let explicit = a.view.is_some() || a.elevation.is_some() || a.azimuth.is_some();
    if explicit {
        let default_el = if a.view.is_some() { 0.0 } else { DEFAULT_ELEVATION };
        return Ok(direction(base_az + a.azimuth.unwrap_or(0.0), base_el + a.elevation.unwrap_or(default_el)));
    }
    let candidates = [0.0f32, 30.0, 60.0, 90.0]
        .into_iter()
        .flat_map(|az| [DEFAULT_ELEVATION, 30.0, 45.0].map(|el| direction(az, el)));
    Ok(candidates
        .clone()
        .find(|&d| visible_fraction(extent, d) >= 0.5)
        .unwrap_or_else(|| direction(0.0, DEFAULT_ELEVATION)))
}

/// The default rig, placed relative to the camera as product photography
/// places it: the key above the viewer's right shoulder (so the shadow falls
/// back and to the left, in view, from any side), a fill lower on the left,
/// and a hemisphere light. Directions are from `center`; `forward` is the
/// camera's viewing direction and `up` its up vector.
fn default_rig(center: Vec3, radius: f32, forward: Vec3, up: Vec3) -> Vec<Light> {
    // The camera's heading on the ground; from straight above, its up vector.
    let heading = Vec3::new(forward.x, 0.0, forward.z);
    let heading = if heading.length() > 1e-3 { heading.normalize() } else { Vec3::new(up.x, 0.0, up.z).normalize() };
    let right = heading.cross(Vec3::Y).normalize();
    let key_dir = (right * 0.6 - heading * 0.7 + Vec3::Y * 1.3).normalize();
    let fill_dir = (-right * 0.9 - heading * 0.6 + Vec3::Y * 0.35).normalize();
    let light = |kind, intensity, position| Light::new(kind, Vec3::ONE, intensity, position);
    // The key casts, with its frustum fitted to the asset (and ground).
    let mut key = light(LightKind::Directional { target: center }, 2.0, center + key_dir * radius * 4.0);
    key.cast_shadow = true;
    key.shadow.auto_fit = true;
    key.shadow.map_size = 2048;
    vec![
        key,
        light(LightKind::Directional { target: center }, 0.6, center + fill_dir * radius * 4.0),
        light(LightKind::Hemisphere { ground_color: Vec3::splat(0.25) }, 0.6, Vec3::Y),
    ]
}

/// Applies `--environment`, `--tone-mapping`, `--exposure` and `--background`
/// to any scene. An `.hdr` path is relative to the current folder, as every
/// path on the command line is; a scene's environment intensity and
/// `background = true` carry over to the replacement.
pub fn apply_lighting_overrides(scene: &mut Scene, a: &AssetArgs) -> Result<()> {
    if let Some(e) = &a.environment {
        let mut environment = match e.as_str() {
            "none" => None,
            "neutral" => Some(Environment::neutral()),
            path => Some(Environment::from_equirect(chiaro_io::hdr::read_hdr(Path::new(path))?)),
        };
        if let (Some(new), Some(old)) = (environment.as_mut(), scene.environment.as_deref()) {
            new.intensity = old.intensity;
            new.show_background = old.show_background;
        }
        scene.environment = environment.map(Arc::new);
    }
    if let Some(t) = &a.tone_mapping {
        scene.renderer.tone_mapping = ToneMapping::parse(t)
            .ok_or_else(|| anyhow::anyhow!("--tone-mapping {t}: use none, aces, agx, neutral or reinhard"))?;
    }
    if let Some(x) = a.exposure {
        if !(x.is_finite() && x >= 0.0) {
            bail!("--exposure {x}: must be a non-negative number");
        }
        scene.renderer.exposure = x;
    }
    if let Some(b) = &a.background {
        scene.renderer.background = parse_color(b)?;
    }
    Ok(())
}

/// `--max-memory`'s value.
pub fn parse_memory(text: &str) -> Result<u64, String> {
    chiaro_io::memory_budget::parse_size(text)
}

/// A bare model's scene, and the object id of its `--ground` plane.
pub struct AssetScene {
    pub scene: Scene,
    pub ground: Option<u32>,
}

/// Builds the scene for a bare model file.
pub fn asset_scene(args: &RenderArgs) -> Result<AssetScene> {
    let a = &args.asset;
    let options = LoadOptions { allow_outside_paths: a.allow_outside_paths, max_memory: a.max_memory };
    let asset = load_asset(&args.scene, &options)?;
    for w in &asset.warnings {
        eprintln!("warning: {}: {w}", args.scene.display());
    }
    let mut scene = Scene::default();
    scene.renderer.background = parse_color("#303030")?;
    asset.add_to_scene(&mut scene, "asset", Transform::default(), None);
    let (lo, hi) = asset.bounds().unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
    let center = (lo + hi) * 0.5;
    let radius = ((hi - lo).length() * 0.5).max(1e-4);

    // The file's own camera is used unless a flag asks for a framing.
    let explicit_view = a.view.is_some() || a.azimuth.is_some() || a.elevation.is_some() || a.fov.is_some();
    let aspect =
        args.width.unwrap_or(scene.renderer.width) as f32 / args.height.unwrap_or(scene.renderer.height) as f32;
    if let (Some(cam), false) = (asset.cameras.first(), explicit_view) {
        scene.camera = *cam;
    } else {
        let fov = a.fov.unwrap_or(DEFAULT_FOV).clamp(1.0, 170.0).to_radians();
        // Fit the bounding sphere in the narrower of the two fields of view.
        let half = (fov * 0.5).tan().min((fov * 0.5).tan() * aspect).atan();
        let distance = radius / half.sin() * 1.05;
        let dir = view_direction(a, hi - lo)?;
        scene.camera = Camera {
            projection: Projection::Perspective { fov_y: fov },
            near: (distance - radius * 1.5).max(distance * 1e-3),
            far: distance + radius * 3.0,
            position: center + dir * distance,
            look_at: center,
            up: if dir.y.abs() > 0.99 { -Vec3::Z * dir.y.signum() } else { Vec3::Y },
        };
    }
    if asset.lights.is_empty() {
        let cam = &scene.camera;
        let forward = (cam.look_at - cam.position).normalize_or(-Vec3::Z);
        scene.lights = default_rig(center, radius, forward, cam.up);
        scene.renderer.shadow_map.enabled = true;
    } else {
        scene.lights = asset.lights.clone();
    }
    scene.environment = Some(Arc::new(Environment::neutral()));
    let mut ground = None;
    if a.ground {
        let size = radius * 8.0;
        scene.materials.push(Material {
            name: "ground".into(),
            kind: MaterialKind::Standard,
            color: Vec3::splat(0.5),
            ..Material::default()
        });
        ground = Some(scene.objects.len() as u32);
        scene.objects.push(Object {
            name: "ground".into(),
            mesh: Arc::new(PlaneGeometry { width: size, height: size, width_segments: 1, height_segments: 1 }.mesh()),
            material: scene.materials.len() - 1,
            transform: Transform {
                position: Vec3::new(center.x, lo.y - radius * 1e-3, center.z),
                rotation: Vec3::new(-std::f32::consts::FRAC_PI_2, 0.0, 0.0),
                scale: Vec3::ONE,
            },
            cast_shadow: false,
            receive_shadow: true,
            visible: true,
        });
    }
    apply_lighting_overrides(&mut scene, a)?;
    Ok(AssetScene { scene, ground })
}
