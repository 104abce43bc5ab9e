//! The views of a job: for each, the scene (with the job's overrides) and its
//! camera. A bare model is staged per view, so its default light rig follows
//! the camera as in a single render: view `i` of `--orbit N` is exactly the
//! single render with `--azimuth a + 360·i/N`. A scene file's lights stay
//! where the file puts them and its camera orbits its `look_at`.

use std::path::Path;
use std::sync::Arc;

use anyhow::{Result, bail};
use chiaro::environment::Environment;
use chiaro::tonemap::ToneMapping;
use chiaro::{Camera, Scene, ShadowType};
use glam::Vec3;

use super::run::{Loaded, Source};
use super::spec::JobSpec;
use crate::stage::{StageOptions, stage};

/// One view: its label (camera name, `orbit_0003`, or `default`), the scene
/// to render (its `camera` is the view's) and the shadow catcher's object id.
#[derive(Clone)]
pub struct View {
    /// The camera's name, `orbit_NNNN`, or `default`.
    pub label: String,
    /// The scene with the job's overrides; `scene.camera` is the view.
    pub scene: Scene,
    /// The ground plane's object id (bare models with `--ground`).
    pub catcher: Option<u32>,
    /// The glTF animation time the view shows, if it was posed at one.
    pub time: Option<f32>,
}

/// A job's views: ready ones, and the frames of a `--time-range`, each posed
/// and staged only when [`ViewPlan::view`] asks for it (one frame's meshes in
/// memory at a time).
pub struct ViewPlan<'a> {
    items: Vec<Item>,
    frames: Option<Frames<'a>>,
}

enum Item {
    Ready(Box<View>),
    /// Frame `index` at `time` seconds.
    Frame {
        index: usize,
        time: f32,
    },
}

/// What a frame needs: the model to pose and how to stage it.
struct Frames<'a> {
    model: &'a crate::gltf::Model,
    loaded: &'a Loaded,
    spec: &'a JobSpec,
    lighting: Lighting,
    options: StageOptions,
}

impl ViewPlan<'_> {
    /// How many views.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// View `i`, posed and staged now if it is a frame.
    pub fn view(&self, i: usize) -> Result<std::borrow::Cow<'_, View>> {
        match (&self.items[i], &self.frames) {
            (Item::Ready(v), _) => Ok(std::borrow::Cow::Borrowed(&**v)),
            (Item::Frame { index, time }, Some(f)) => {
                let asset = f.model.pose(&f.spec.pose_request(Some(*time))).map_err(anyhow::Error::from)?;
                let mut options = f.options;
                if let Some(name) = &f.spec.camera {
                    let Some(c) = asset.cameras.iter().find(|c| &c.name == name) else {
                        bail!("--camera {name}: {}", camera_names(&asset.cameras, &f.loaded.path));
                    };
                    options.camera = Some(c.camera);
                }
                let staged = stage(&asset, &options);
                let mut scene = staged.scene;
                f.lighting.apply(&mut scene);
                apply_render_options(&mut scene, f.spec)?;
                let label = format!("frame_{index:04}");
                Ok(std::borrow::Cow::Owned(View { label, scene, catcher: staged.ground, time: Some(*time) }))
            }
            (Item::Frame { .. }, None) => unreachable!("frames are planned with their model"),
        }
    }
}

/// The model a glTF pose option needs, or why there is none.
fn model_for<'a>(loaded: &'a Loaded, spec: &JobSpec) -> Result<&'a crate::gltf::Model> {
    let given = [
        ("--animation", spec.animation.is_some()),
        ("--time", spec.time.is_some()),
        ("--time-range", spec.time_range.is_some()),
        ("--variant", spec.variant.is_some()),
    ];
    let given: Vec<_> = given.iter().filter(|g| g.1).map(|g| g.0).collect();
    match (&loaded.source, &loaded.model) {
        (Source::Asset(_), Some(m)) => Ok(m),
        (Source::Asset(_), None) => {
            bail!("{} apply to glTF models (.gltf, .glb), not {}", given.join(", "), loaded.path.display())
        }
        (Source::SceneFile(_), _) => bail!(
            "{} apply to a bare glTF model; a scene file sets them on its mesh geometry \
             (geometry = {{ type = \"mesh\", path = ..., animation = ..., time = ..., variant = ... }})",
            given.join(", ")
        ),
    }
}

/// A named view's (azimuth, elevation) in degrees.
pub fn base_angles(view: &str) -> Result<(f32, f32)> {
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

/// `--environment`, `--tone-mapping`, `--exposure`, `--background`, read once
/// per job and applied to each view's scene.
struct Lighting {
    environment: Option<Option<Arc<Environment>>>,
    tone_mapping: Option<ToneMapping>,
    exposure: Option<f32>,
    background: Option<Vec3>,
}

impl Lighting {
    fn new(spec: &JobSpec, inputs: &Path) -> Result<Lighting> {
        let environment = match spec.environment.as_deref() {
            None => None,
            Some("none") => Some(None),
            Some("neutral") => Some(Some(Arc::new(Environment::neutral()))),
            Some(path) => {
                // Charged from its header before any pixel memory is reserved.
                let budget = crate::memory_budget::MemoryBudget::new(spec.memory_limit());
                let map = crate::hdr::read_hdr_within(&inputs.join(path), &budget)?;
                Some(Some(Arc::new(Environment::from_equirect(map))))
            }
        };
        let tone_mapping = spec
            .tone_mapping
            .as_deref()
            .map(|t| {
                ToneMapping::parse(t)
                    .ok_or_else(|| anyhow::anyhow!("--tone-mapping {t}: use none, aces, agx, neutral or reinhard"))
            })
            .transpose()?;
        if let Some(x) = spec.exposure
            && !(x.is_finite() && x >= 0.0)
        {
            bail!("--exposure {x}: must be a non-negative number");
        }
        let background = spec.background.as_deref().map(parse_color).transpose()?;
        Ok(Lighting { environment, tone_mapping, exposure: spec.exposure, background })
    }

    /// A scene's environment intensity and `background = true` carry over to a replacement.
    fn apply(&self, scene: &mut Scene) {
        if let Some(environment) = &self.environment {
            scene.environment = environment.as_ref().map(|new| {
                let mut e = Environment::clone(new);
                if let Some(old) = scene.environment.as_deref() {
                    e.intensity = old.intensity;
                    e.show_background = old.show_background;
                }
                Arc::new(e)
            });
        }
        if let Some(t) = self.tone_mapping {
            scene.renderer.tone_mapping = t;
        }
        if let Some(x) = self.exposure {
            scene.renderer.exposure = x;
        }
        if let Some(b) = self.background {
            scene.renderer.background = b;
        }
    }
}

/// Image size, samples, interpolation and shadow overrides.
fn apply_render_options(scene: &mut Scene, spec: &JobSpec) -> Result<()> {
    if let Some(w) = spec.width {
        scene.renderer.width = w;
    }
    if let Some(h) = spec.height {
        scene.renderer.height = h;
    }
    if let Some(s) = spec.samples {
        scene.renderer.samples = s;
    }
    if spec.affine {
        scene.renderer.perspective_correct = false;
    }
    if let Some(t) = &spec.shadow_type {
        let Some(kind) = ShadowType::from_name(t) else {
            bail!("--shadow-type {t}: must be basic, pcf, pcf-soft, vsm or pcss");
        };
        scene.renderer.shadow_map.kind = kind;
    }
    if spec.no_shadows {
        scene.renderer.shadow_map.enabled = false;
    }
    Ok(())
}

/// The azimuth added to view `i` of an orbit of `n`: 360°/n apart.
fn orbit_azimuth(spec: &JobSpec, i: usize, n: usize) -> f32 {
    spec.azimuth.unwrap_or(0.0) + 360.0 * i as f32 / n as f32
}

/// A scene file's camera turned about its `look_at`: `azimuth` degrees added
/// around the vertical axis, at `elevation` (default: its own) and `radius`
/// (default: its own distance).
pub fn orbit_camera(c: &Camera, azimuth: f32, elevation: Option<f32>, radius: Option<f32>) -> Camera {
    let offset = c.position - c.look_at;
    let distance = offset.length();
    let az0 = offset.x.atan2(offset.z).to_degrees();
    let el0 = (offset.y / distance).clamp(-1.0, 1.0).asin().to_degrees();
    let dir = crate::stage::direction(az0 + azimuth, elevation.unwrap_or(el0));
    let position = c.look_at + dir * radius.unwrap_or(distance);
    // Straight above or below, the vertical up has no heading: keep the view's roll from its forward.
    let up = if dir.cross(c.up).length_squared() < 1e-8 { -Vec3::Z * dir.y.signum() } else { c.up };
    Camera { position, up, ..*c }
}

/// Every view of the job, in order.
pub fn views<'a>(loaded: &'a Loaded, spec: &'a JobSpec, inputs: &Path) -> Result<ViewPlan<'a>> {
    let lighting = Lighting::new(spec, inputs)?;
    let mut out = Vec::new();
    // A pose other than the rest: the model posed once (a time) or per frame (a range).
    let posed = if spec.poses() {
        let model = model_for(loaded, spec)?;
        match spec.frame_times()? {
            Some(_) => None,
            None => Some(Arc::new(model.pose(&spec.pose_request(None)).map_err(anyhow::Error::from)?)),
        }
    } else {
        None
    };
    match &loaded.source {
        Source::SceneFile(base) => {
            let given = [("--view", spec.view.is_some()), ("--fov", spec.fov.is_some()), ("--ground", spec.ground)];
            let given: Vec<_> = given.iter().filter(|g| g.1).map(|g| g.0).collect();
            if !given.is_empty() {
                bail!(
                    "{} only apply to a bare model (.gltf, .glb, .obj); a scene file sets its view in [camera] \
                     (position, look_at, fov) and its ground as an object (--orbit, --azimuth, --elevation and \
                     --radius turn its camera about its look_at)",
                    given.join(", ")
                );
            }
            let mut scene = base.clone();
            lighting.apply(&mut scene);
            apply_render_options(&mut scene, spec)?;
            let mut push = |label: String, camera: Camera| {
                let mut s = scene.clone();
                s.camera = camera;
                out.push(View { label, scene: s, catcher: None, time: None });
            };
            if let Some(name) = &spec.camera {
                push(name.clone(), *named(base, name, &loaded.path)?);
            } else if spec.all_cameras {
                if base.cameras.is_empty() {
                    bail!(
                        "--all-cameras: {} has no named cameras ([[cameras]] with name = ...)",
                        loaded.path.display()
                    );
                }
                for c in &base.cameras {
                    push(c.name.clone(), c.camera);
                }
            } else if let Some(n) = spec.orbit {
                let n = n as usize;
                for i in 0..n {
                    let camera = orbit_camera(&base.camera, orbit_azimuth(spec, i, n), spec.elevation, spec.radius);
                    push(format!("orbit_{i:04}"), camera);
                }
            } else if spec.azimuth.is_some() || spec.elevation.is_some() || spec.radius.is_some() {
                let camera = orbit_camera(&base.camera, spec.azimuth.unwrap_or(0.0), spec.elevation, spec.radius);
                push("default".into(), camera);
            } else {
                push("default".into(), base.camera);
            }
        }
        Source::Asset(rest) => {
            let asset = posed.as_ref().unwrap_or(rest);
            let defaults = chiaro::RendererSettings::default();
            let aspect = spec.width.unwrap_or(defaults.width) as f32 / spec.height.unwrap_or(defaults.height) as f32;
            let options = StageOptions {
                view: spec.view.as_deref().map(base_angles).transpose()?,
                azimuth: spec.azimuth,
                elevation: spec.elevation,
                fov: spec.fov,
                ground: spec.ground,
                aspect,
                radius: spec.radius,
                camera: None,
            };
            if let Some(times) = spec.frame_times()? {
                let model = model_for(loaded, spec)?;
                let items = times.into_iter().enumerate().map(|(index, time)| Item::Frame { index, time }).collect();
                return Ok(ViewPlan { items, frames: Some(Frames { model, loaded, spec, lighting, options }) });
            }
            let mut push = |label: String, options: StageOptions| -> Result<()> {
                let staged = stage(asset, &options);
                let mut scene = staged.scene;
                lighting.apply(&mut scene);
                apply_render_options(&mut scene, spec)?;
                out.push(View { label, scene, catcher: staged.ground, time: spec.time });
                Ok(())
            };
            if let Some(name) = &spec.camera {
                let Some(c) = asset.cameras.iter().find(|c| &c.name == name) else {
                    bail!("--camera {name}: {}", camera_names(&asset.cameras, &loaded.path));
                };
                push(name.clone(), StageOptions { camera: Some(c.camera), ..options })?;
            } else if spec.all_cameras {
                if asset.cameras.is_empty() {
                    bail!("--all-cameras: {} has no cameras", loaded.path.display());
                }
                for c in &asset.cameras {
                    push(c.name.clone(), StageOptions { camera: Some(c.camera), ..options })?;
                }
            } else if let Some(n) = spec.orbit {
                let n = n as usize;
                for i in 0..n {
                    push(
                        format!("orbit_{i:04}"),
                        StageOptions { azimuth: Some(orbit_azimuth(spec, i, n)), ..options },
                    )?;
                }
            } else {
                push("default".into(), options)?;
            }
        }
    }
    Ok(ViewPlan { items: out.into_iter().map(|v| Item::Ready(Box::new(v))).collect(), frames: None })
}

fn named<'a>(scene: &'a Scene, name: &str, path: &Path) -> Result<&'a Camera> {
    scene.camera_named(name).ok_or_else(|| anyhow::anyhow!("--camera {name}: {}", camera_names(&scene.cameras, path)))
}

/// "no camera of that name; X has: a, b" (or "has no named cameras").
fn camera_names(cameras: &[chiaro::NamedCamera], path: &Path) -> String {
    if cameras.is_empty() {
        return format!("{} has no named cameras", path.display());
    }
    let names: Vec<_> = cameras.iter().map(|c| c.name.as_str()).collect();
    format!("no camera of that name; {} has: {}", path.display(), names.join(", "))
}
