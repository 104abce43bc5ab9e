//! `chiaro render model.glb`: the flags for a bare asset, staged by
//! [`chiaro_io::stage`] (framed by its bounds or its own first camera, its own
//! lights or a default rig, a neutral environment, an optional ground plane).

use std::path::Path;
use std::sync::Arc;

use anyhow::{Result, bail};
use chiaro::environment::Environment;
use chiaro::scene::Scene;
use chiaro::tonemap::ToneMapping;
use chiaro_io::asset::{LoadOptions, load_asset};
use chiaro_io::stage::{StageOptions, Staged, stage};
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

/// Applies `--environment`, `--tone-mapping`, `--exposure` and `--background`
/// to any scene. An `.hdr` path is relative to the current folder, as every
/// path on the command line is; a scene's environment intensity and
/// `background = true` carry over to the replacement.
pub fn apply_lighting_overrides(scene: &mut Scene, a: &AssetArgs) -> Result<()> {
    if let Some(e) = &a.environment {
        let mut environment = match e.as_str() {
            "none" => None,
            "neutral" => Some(Environment::neutral()),
            path => {
                let budget = chiaro_io::memory_budget::MemoryBudget::new(a.max_memory);
                Some(Environment::from_equirect(chiaro_io::hdr::read_hdr_within(Path::new(path), &budget)?))
            }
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

/// Builds the scene for a bare model file (staged by [`chiaro_io::stage`]).
pub fn asset_scene(args: &RenderArgs) -> Result<Staged> {
    let a = &args.asset;
    let options = LoadOptions { allow_outside_paths: a.allow_outside_paths, max_memory: a.max_memory };
    let asset = load_asset(&args.scene, &options)?;
    for w in &asset.warnings {
        eprintln!("warning: {}: {w}", args.scene.display());
    }
    let defaults = chiaro::RendererSettings::default();
    let stage_options = StageOptions {
        view: a.view.as_deref().map(base_angles).transpose()?,
        azimuth: a.azimuth,
        elevation: a.elevation,
        fov: a.fov,
        ground: a.ground,
        aspect: args.width.unwrap_or(defaults.width) as f32 / args.height.unwrap_or(defaults.height) as f32,
    };
    let mut staged = stage(&asset, &stage_options);
    apply_lighting_overrides(&mut staged.scene, a)?;
    Ok(staged)
}
