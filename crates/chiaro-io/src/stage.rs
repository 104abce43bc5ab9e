//! A scene around a bare model (.gltf, .glb, .obj): framed by its bounds (or
//! its own first camera), its own lights or a default rig, a neutral studio
//! environment, an optional shadow-catching ground plane. `chiaro render
//! model.glb` and Python's `Scene.load("model.glb")` both stage with this.

use std::sync::Arc;

use chiaro::primitives::PlaneGeometry;
use chiaro::{Camera, Environment, Light, LightKind, Material, MaterialKind, Object, Projection, Scene, Transform};
use glam::Vec3;

use crate::asset::Asset;

/// Default field of view of the framing camera, in degrees.
pub const DEFAULT_FOV: f32 = 40.0;
/// Default elevation of the framing camera, in degrees (model-viewer's
/// default orbit is 75° from the pole).
pub const DEFAULT_ELEVATION: f32 = 15.0;

/// How to frame and light a bare model. All `None`: the model's own camera if
/// it has one, else the default framing.
#[derive(Clone, Copy, Debug, Default)]
pub struct StageOptions {
    /// A named view's (azimuth, elevation) in degrees, e.g. front = (0, 0), top = (0, 90).
    pub view: Option<(f32, f32)>,
    /// Degrees around the vertical axis, added to the view.
    pub azimuth: Option<f32>,
    /// Degrees above the horizon, added to the view's.
    pub elevation: Option<f32>,
    /// Vertical field of view of the framing camera, degrees.
    pub fov: Option<f32>,
    /// Add a ground plane under the model that catches its shadow.
    pub ground: bool,
    /// The image's width / height, which the framing fits.
    pub aspect: f32,
    /// Distance of the framing camera from the model's centre [default: what fits it].
    pub radius: Option<f32>,
    /// View from this camera (one of the model's own, by name) instead of a framing.
    pub camera: Option<Camera>,
}

/// A staged model's scene, and the object id of its ground plane.
pub struct Staged {
    /// The scene: the model's objects, camera, lights, environment (and ground).
    pub scene: Scene,
    /// The ground's object id, when `StageOptions::ground` asked for one.
    pub ground: Option<u32>,
}

/// Unit vector from the target towards the camera at (azimuth, elevation) degrees;
/// the poles are held just off ±90° so the camera keeps a horizontal heading.
pub(crate) fn direction(azimuth: f32, elevation: f32) -> Vec3 {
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

/// Unit vector from the target towards the camera. With no view options: front,
/// raised [`DEFAULT_ELEVATION`]; a flat model that this sees less than half of
/// (a ground plane, a card seen from its edge) is turned towards its face.
fn view_direction(o: &StageOptions, extent: Vec3) -> Vec3 {
    let (base_az, base_el) = o.view.unwrap_or((0.0, 0.0));
    let explicit = o.view.is_some() || o.elevation.is_some() || o.azimuth.is_some();
    if explicit {
        let default_el = if o.view.is_some() { 0.0 } else { DEFAULT_ELEVATION };
        return direction(base_az + o.azimuth.unwrap_or(0.0), base_el + o.elevation.unwrap_or(default_el));
    }
    let candidates = [0.0f32, 30.0, 60.0, 90.0]
        .into_iter()
        .flat_map(|az| [DEFAULT_ELEVATION, 30.0, 45.0].map(|el| direction(az, el)));
    candidates
        .clone()
        .find(|&d| visible_fraction(extent, d) >= 0.5)
        .unwrap_or_else(|| direction(0.0, DEFAULT_ELEVATION))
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

/// Builds the scene around a loaded model.
pub fn stage(asset: &Asset, o: &StageOptions) -> Staged {
    let mut scene = Scene::default();
    scene.renderer.background = chiaro::color::hex_to_linear(0x303030);
    asset.add_to_scene(&mut scene, "asset", Transform::default(), None);
    let (lo, hi) = asset.framing_bounds().unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
    let center = (lo + hi) * 0.5;
    let radius = ((hi - lo).length() * 0.5).max(1e-4);

    // The file's own camera is used unless an option asks for a framing.
    let explicit_view =
        o.view.is_some() || o.azimuth.is_some() || o.elevation.is_some() || o.fov.is_some() || o.radius.is_some();
    scene.cameras = asset.cameras.clone();
    if let Some(cam) = o.camera {
        scene.camera = cam;
    } else if let (Some(cam), false) = (asset.cameras.first(), explicit_view) {
        scene.camera = cam.camera;
    } else {
        let fov = o.fov.unwrap_or(DEFAULT_FOV).clamp(1.0, 170.0).to_radians();
        // Fit the bounding sphere in the narrower of the two fields of view.
        let half = (fov * 0.5).tan().min((fov * 0.5).tan() * o.aspect).atan();
        let distance = o.radius.unwrap_or(radius / half.sin() * 1.05);
        let dir = view_direction(o, hi - lo);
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
    if o.ground {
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
    Staged { scene, ground }
}
