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

/// Options that only apply to bare assets (and `--environment`, `--tone-mapping`
/// for every render).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct AssetArgs {
    /// View direction for a bare asset: front (+Z), back, left, right, top, bottom.
    #[arg(long)]
    pub view: Option<String>,
    /// Degrees around the vertical axis, added to the view.
    #[arg(long)]
    pub azimuth: Option<f32>,
    /// Degrees above the horizon, added to the view.
    #[arg(long)]
    pub elevation: Option<f32>,
    /// Vertical field of view in degrees for the framing camera.
    #[arg(long, default_value_t = 40.0)]
    pub fov: f32,
    /// Add a ground plane under the asset.
    #[arg(long)]
    pub ground: bool,
    /// Write RGBA PNG with alpha 0 where nothing was drawn.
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
    /// (bare assets default to neutral).
    #[arg(long)]
    pub environment: Option<String>,
    /// Tone mapping: none, aces, agx, neutral, reinhard.
    #[arg(long)]
    pub tone_mapping: Option<String>,
    #[arg(long)]
    pub exposure: Option<f32>,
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

/// Unit vector from the target towards the camera.
fn view_direction(a: &AssetArgs) -> Result<Vec3> {
    let (base_az, base_el) = match a.view.as_deref().unwrap_or("front") {
        "front" => (0.0, 0.0),
        "back" => (180.0, 0.0),
        "right" => (90.0, 0.0),
        "left" => (-90.0, 0.0),
        "top" => (0.0, 89.9),
        "bottom" => (0.0, -89.9),
        v => bail!("--view {v}: use front, back, left, right, top or bottom"),
    };
    for (flag, v) in [("--azimuth", a.azimuth), ("--elevation", a.elevation)] {
        if let Some(v) = v
            && !v.is_finite()
        {
            bail!("{flag} {v}: must be a finite number of degrees");
        }
    }
    let az = (base_az + a.azimuth.unwrap_or(0.0)).to_radians();
    let el = (base_el + a.elevation.unwrap_or(0.0)).clamp(-89.9, 89.9).to_radians();
    Ok(Vec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos()))
}

/// Applies `--environment`, `--tone-mapping` and `--exposure` to any scene.
pub fn apply_lighting_overrides(scene: &mut Scene, a: &AssetArgs, base: &Path) -> Result<()> {
    if let Some(e) = &a.environment {
        scene.environment = match e.as_str() {
            "none" => None,
            "neutral" => Some(Arc::new(Environment::neutral())),
            path => {
                let p = if Path::new(path).is_absolute() { path.into() } else { base.join(path) };
                Some(Arc::new(Environment::from_equirect(chiaro_io::hdr::read_hdr(&p)?)))
            }
        };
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

/// Builds the scene for a bare model file.
pub fn asset_scene(args: &RenderArgs) -> Result<Scene> {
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

    let explicit_view = a.view.is_some() || a.azimuth.is_some() || a.elevation.is_some();
    let aspect =
        args.width.unwrap_or(scene.renderer.width) as f32 / args.height.unwrap_or(scene.renderer.height) as f32;
    if let (Some(cam), false) = (asset.cameras.first(), explicit_view) {
        scene.camera = *cam;
    } else {
        if !(a.fov > 0.0 && a.fov < 180.0) {
            bail!("--fov {}: the vertical field of view must be in (0, 180) degrees", a.fov);
        }
        let fov = a.fov.clamp(1.0, 170.0).to_radians();
        // Fit the bounding sphere in the narrower of the two fields of view.
        let half = (fov * 0.5).tan().min((fov * 0.5).tan() * aspect).atan();
        let distance = radius / half.sin() * 1.05;
        let dir = view_direction(a)?;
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
        let light = |kind, intensity, position| Light::new(kind, Vec3::ONE, intensity, position);
        let k = center + Vec3::new(1.0, 2.0, 2.5).normalize() * radius * 4.0;
        let f = center + Vec3::new(-2.0, 0.5, 1.0).normalize() * radius * 4.0;
        // The key light casts, with its frustum fitted to the asset (and ground).
        let mut key = light(LightKind::Directional { target: center }, 2.0, k);
        key.cast_shadow = true;
        key.shadow.auto_fit = true;
        key.shadow.map_size = 2048;
        scene.lights.push(key);
        scene.renderer.shadow_map.enabled = true;
        scene.lights.push(light(LightKind::Directional { target: center }, 0.6, f));
        scene.lights.push(light(LightKind::Hemisphere { ground_color: Vec3::splat(0.25) }, 0.6, Vec3::Y));
    } else {
        scene.lights = asset.lights.clone();
    }
    scene.environment = Some(Arc::new(Environment::neutral()));
    if a.ground {
        let size = radius * 8.0;
        scene.materials.push(Material {
            name: "ground".into(),
            kind: MaterialKind::Standard,
            color: Vec3::splat(0.5),
            ..Material::default()
        });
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
    let base = args.scene.parent().unwrap_or(Path::new("."));
    apply_lighting_overrides(&mut scene, a, base)?;
    Ok(scene)
}
