//! The scene model: three.js's objects, materials, lights and camera, as plain values.
//!
//! Colours here are linear RGB; files and the CLI convert from sRGB hex on the way in.

use std::sync::Arc;

use glam::{EulerRot, Mat4, Quat, Vec3};

use crate::camera::Camera;
use crate::mesh::Mesh;
use crate::texture::TextureMap;

pub mod physical;
pub mod shadow;

pub use physical::PhysicalParams;
pub use shadow::{LightShadow, ShadowFrustum, ShadowMapSettings, ShadowType};

/// Renderer-wide settings (three.js `WebGLRenderer` and its `shadowMap`).
#[derive(Clone, Debug)]
pub struct RendererSettings {
    /// Image width in pixels, 1..=16384 (default 960); width × height is at
    /// most [`MAX_IMAGE_PIXELS`](crate::MAX_IMAGE_PIXELS).
    pub width: u32,
    /// Image height in pixels, 1..=16384 (default 540).
    pub height: u32,
    /// Linear RGB background where no surface is hit (default black, as
    /// three.js clears); a scene environment with `show_background` replaces it.
    pub background: Vec3,
    /// Samples per pixel: 1 (no anti-aliasing, the default and three.js's
    /// `antialias: false`), 4, 8 or 16 (MSAA).
    pub samples: u32,
    /// Interpolate attributes perspective-correctly (default `true`; `false`
    /// = the affine artifact, for teaching).
    pub perspective_correct: bool,
    /// Applied before the sRGB encode of 8-bit output (the colour pass stays
    /// linear); three.js `toneMapping`, default none.
    pub tone_mapping: crate::tonemap::ToneMapping,
    /// Multiplies colour before tone mapping (three.js
    /// `toneMappingExposure`, default 1).
    pub exposure: f32,
    /// three.js `renderer.shadowMap`: `enabled` (default off) and `type` (default PCF).
    pub shadow_map: ShadowMapSettings,
    /// Size of the transmission target relative to the image, (0, 1]
    /// (three.js `renderer.transmissionResolutionScale`, default 1); only
    /// used when a visible material has `transmission` > 0.
    pub transmission_resolution_scale: f32,
}

impl Default for RendererSettings {
    fn default() -> Self {
        RendererSettings {
            width: 960,
            height: 540,
            // three.js clears to black.
            background: Vec3::ZERO,
            samples: 1,
            perspective_correct: true,
            tone_mapping: crate::tonemap::ToneMapping::None,
            exposure: 1.0,
            shadow_map: Default::default(),
            transmission_resolution_scale: 1.0,
        }
    }
}

/// Which faces of a mesh are drawn (three.js `material.side`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "snake_case"))]
pub enum Side {
    /// `FrontSide` (default): only faces wound counter-clockwise on screen.
    #[default]
    Front,
    /// `BackSide`: only back faces, shaded with the normal negated.
    Back,
    /// `DoubleSide`: both, the normal flipped on back faces.
    Double,
}

/// The shading model (three.js `MeshBasicMaterial`, `MeshLambertMaterial`, `MeshPhongMaterial`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "snake_case"))]
pub enum MaterialKind {
    /// Unlit: colour times map.
    Basic,
    /// Lambert diffuse only.
    Lambert,
    /// Lambert diffuse plus normalised Blinn-Phong specular with Schlick Fresnel.
    #[default]
    Phong,
    /// three.js `MeshStandardMaterial`: metalness / roughness with GGX specular
    /// and the split-sum environment lookup; its parameters are
    /// [`Material::standard`].
    Standard,
}

/// How a material's alpha (colour alpha × map alpha × vertex alpha × opacity)
/// is used (glTF `alphaMode`; three.js `transparent` / `alphaTest`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum AlphaMode {
    /// Alpha is ignored.
    #[default]
    Opaque,
    /// Fragments with alpha below the cutoff are discarded.
    Mask {
        /// Alpha threshold in [0, 1] (three.js `alphaTest`; glTF
        /// `alphaCutoff`, default 0.5 there).
        cutoff: f32,
    },
    /// Blended over what is behind, drawn after the opaque pass, back to front.
    Blend,
}

/// A surface's look: three.js's `MeshPhongMaterial` (the default) and its
/// basic, Lambert and standard siblings, with the same parameter names and
/// defaults. Objects refer to materials by index into `Scene::materials`.
#[derive(Clone, Debug)]
pub struct Material {
    /// Name for messages and scene files; not used in rendering.
    pub name: String,
    /// Shading model (default [`MaterialKind::Phong`]).
    pub kind: MaterialKind,
    /// Linear base colour, multiplied with `map` (three.js `color`, default white).
    pub color: Vec3,
    /// Colour map (three.js `map`): RGB multiplies `color`, A multiplies alpha.
    /// Make its texture with [`ColorSpace::Srgb`](crate::ColorSpace::Srgb).
    pub map: Option<TextureMap>,
    /// Linear specular colour, Phong's f0 (three.js `specular`, default
    /// 0x111111 = 0.0056 linear).
    pub specular: Vec3,
    /// Blinn-Phong exponent (three.js `shininess`, default 30); values below
    /// 1e-4 act as 1e-4.
    pub shininess: f32,
    /// Linear emissive colour, multiplied with `emissive_map` (default black).
    pub emissive: Vec3,
    /// Emissive map (three.js `emissiveMap`): RGB multiplies `emissive`.
    pub emissive_map: Option<TextureMap>,
    /// Which faces are drawn and lit (three.js `side`, default front).
    pub side: Side,
    /// Metalness / roughness, AO and emissive intensity, read by `MaterialKind::Standard`.
    pub standard: StandardParams,
    /// How alpha is used (default opaque).
    pub alpha_mode: AlphaMode,
    /// three.js `opacity` in [0, 1] (default 1), multiplied into alpha.
    pub opacity: f32,
    // Surface detail (normal and bump maps; see `shade::normal_map`, `shade::bump`).
    /// A normal map (linear data); wins over `bump_map` when both are set.
    pub normal_map: Option<TextureMap>,
    /// Scales the tangent-space x and y (three.js `normalScale`, default
    /// (1, 1); y = -1 reads DirectX maps).
    pub normal_scale: glam::Vec2,
    /// Tangent- or object-space normal map (three.js `normalMapType`,
    /// default tangent space).
    pub normal_map_type: NormalMapType,
    /// Where tangent-space maps get their tangent frame (default
    /// [`TangentSource::Auto`](crate::TangentSource::Auto)).
    pub tangents: crate::tangent::TangentSource,
    /// A height map (red channel, linear data).
    pub bump_map: Option<TextureMap>,
    /// World units of displacement per unit of map value (three.js
    /// `bumpScale`, default 1).
    pub bump_scale: f32,
    /// How the bump map's height is reconstructed between texels (default bilinear).
    pub bump_filter: crate::texture::BumpFilter,
}

impl Default for Material {
    fn default() -> Self {
        // three.js MeshPhongMaterial defaults: white, specular 0x111111, shininess 30.
        let s = crate::color::srgb_hex_to_linear(0x11);
        Material {
            name: String::new(),
            kind: MaterialKind::Phong,
            color: Vec3::ONE,
            map: None,
            specular: Vec3::splat(s),
            shininess: 30.0,
            emissive: Vec3::ZERO,
            emissive_map: None,
            side: Side::Front,
            standard: Default::default(),
            alpha_mode: AlphaMode::Opaque,
            opacity: 1.0,
            normal_map: None,
            normal_scale: glam::Vec2::ONE,
            normal_map_type: Default::default(),
            tangents: Default::default(),
            bump_map: None,
            bump_scale: 1.0,
            bump_filter: Default::default(),
        }
    }
}

impl Material {
    /// Whether three.js would put the material in its transmissive list: a
    /// standard/physical material with `transmission` > 0 (the factor; a
    /// map only scales it). Such objects sample the transmission target.
    pub fn is_transmissive(&self) -> bool {
        self.kind == MaterialKind::Standard && self.standard.physical.as_deref().is_some_and(|p| p.transmission > 0.0)
    }
}

/// The standard material's own parameters (three.js defaults: metalness 0,
/// roughness 1, ao intensity 1, emissive intensity 1).
#[derive(Clone, Debug)]
pub struct StandardParams {
    /// 0 dielectric .. 1 metal (three.js `metalness`, default 0).
    pub metalness: f32,
    /// Perceptual roughness, 0 mirror .. 1 fully rough (three.js `roughness`,
    /// default 1).
    pub roughness: f32,
    /// Metalness is read from the blue channel (glTF `metallicRoughnessTexture`).
    pub metalness_map: Option<TextureMap>,
    /// Roughness is read from the green channel.
    pub roughness_map: Option<TextureMap>,
    /// Ambient occlusion from the red channel; darkens indirect light only.
    pub ao_map: Option<TextureMap>,
    /// Strength of `ao_map`, 0 (none) .. 1 (full, the default; three.js
    /// `aoMapIntensity`).
    pub ao_map_intensity: f32,
    /// Multiplies `emissive` on every lit material, lambert and phong too
    /// (three.js `emissiveIntensity`).
    pub emissive_intensity: f32,
    /// Multiplies environment light (three.js `envMapIntensity`).
    pub env_map_intensity: f32,
    /// `MeshPhysicalMaterial`'s parameters (ior, specular, clear coat, sheen);
    /// `None` is the standard material.
    pub physical: Option<Box<crate::scene::PhysicalParams>>,
}

impl Default for StandardParams {
    fn default() -> Self {
        StandardParams {
            metalness: 0.0,
            roughness: 1.0,
            metalness_map: None,
            roughness_map: None,
            ao_map: None,
            ao_map_intensity: 1.0,
            emissive_intensity: 1.0,
            env_map_intensity: 1.0,
            physical: None,
        }
    }
}

/// How a normal map's colours are read (material key `normal_map_type`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "snake_case"))]
pub enum NormalMapType {
    /// Relative to the surface's tangent frame (OpenGL convention, green = +v).
    #[default]
    Tangent,
    /// Object-space normals, transformed by the object's normal matrix.
    Object,
}

/// Position, Euler XYZ rotation (radians) and scale, composed as three.js does: T * R * S.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Translation in world units (three.js `position`, default 0).
    pub position: Vec3,
    /// Euler angles in radians, order XYZ (three.js `rotation`, default 0).
    pub rotation: Vec3,
    /// Scale per axis (three.js `scale`, default 1); negative mirrors.
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Transform { position: Vec3::ZERO, rotation: Vec3::ZERO, scale: Vec3::ONE }
    }
}

impl Transform {
    /// The object-to-world matrix T * R * S (three.js `matrixWorld` of an
    /// object without a parent).
    pub fn matrix(&self) -> Mat4 {
        // three.js Euler order 'XYZ' means the matrix is Rx * Ry * Rz.
        let q = Quat::from_euler(EulerRot::XYZ, self.rotation.x, self.rotation.y, self.rotation.z);
        Mat4::from_scale_rotation_translation(self.scale, q, self.position)
    }
}

/// One drawable: a mesh with a material and a transform (three.js `Mesh`).
#[derive(Clone, Debug)]
pub struct Object {
    /// Name for messages and scene files; not used in rendering.
    pub name: String,
    /// The geometry, in object space; shareable between objects.
    pub mesh: Arc<Mesh>,
    /// Index into `Scene::materials`.
    pub material: usize,
    /// Placement in the world (default identity).
    pub transform: Transform,
    /// Drawn into shadow maps (three.js `castShadow`, default `false`).
    pub cast_shadow: bool,
    /// Darkened by shadow maps (three.js `receiveShadow`, default `false`).
    pub receive_shadow: bool,
    /// Drawn at all (three.js `visible`, default `true`).
    pub visible: bool,
}

impl Object {
    /// A visible object that neither casts nor receives shadows, at the
    /// origin (three.js `new Mesh(geometry, material)`).
    pub fn new(name: impl Into<String>, mesh: Arc<Mesh>, material: usize) -> Object {
        Object {
            name: name.into(),
            mesh,
            material,
            transform: Transform::default(),
            cast_shadow: false,
            receive_shadow: false,
            visible: true,
        }
    }
}

/// Light types and their own parameters (three.js lights, physical units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// `AmbientLight`: constant irradiance from all directions; position unused.
    Ambient,
    /// `HemisphereLight`: sky colour is the light's `color`; the sky direction
    /// is the normalised position.
    Hemisphere {
        /// Linear colour from below (three.js `groundColor`).
        ground_color: Vec3,
    },
    /// `DirectionalLight`: parallel rays from `position` towards `target`.
    Directional {
        /// World point the light shines at (three.js `target.position`,
        /// default the origin).
        target: Vec3,
    },
    /// `PointLight` at `position`.
    Point {
        /// Range in world units where the light falls to 0; 0 (three.js's
        /// default) means no cut-off.
        distance: f32,
        /// Distance falloff exponent (three.js default 2, physical).
        decay: f32,
    },
    /// `SpotLight` at `position`, pointing at `target`.
    Spot {
        /// World point the cone's axis goes through.
        target: Vec3,
        /// Cone half-angle in radians, in (0, π/2] (three.js default π/3).
        angle: f32,
        /// Fraction of the cone that fades out, in [0, 1] (default 0: a hard edge).
        penumbra: f32,
        /// Range in world units; 0 means no cut-off.
        distance: f32,
        /// Distance falloff exponent (three.js default 2).
        decay: f32,
    },
}

/// A light: its kind, colour, strength and placement (three.js lights).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Type and type-specific parameters.
    pub kind: LightKind,
    /// Linear colour (three.js `color`).
    pub color: Vec3,
    /// Multiplies `color` (three.js `intensity`; candela for point and spot
    /// lights). A white directional light at 1 on a white surface facing it
    /// gives linear 1/π.
    pub intensity: f32,
    /// World position. Directional lights shine from here towards `target`
    /// (their shadow camera sits here); for hemisphere lights only its
    /// direction matters (the sky's up); ambient lights ignore it.
    pub position: Vec3,
    /// three.js `light.castShadow` (directional, point and spot lights only).
    pub cast_shadow: bool,
    /// Shadow-map parameters (three.js `light.shadow`), used when
    /// `cast_shadow` and `RendererSettings::shadow_map.enabled` are on.
    pub shadow: LightShadow,
}

impl Light {
    /// A light that casts no shadow, with three.js's shadow defaults.
    pub fn new(kind: LightKind, color: Vec3, intensity: f32, position: Vec3) -> Light {
        Light { kind, color, intensity, position, cast_shadow: false, shadow: Default::default() }
    }
}

/// A camera with the name a scene file or asset gives it.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedCamera {
    /// Its name (`[[cameras]] name`, or the glTF camera's or node's name).
    pub name: String,
    /// The view.
    pub camera: Camera,
}

impl Scene {
    /// The named camera `name`, if the scene has one.
    pub fn camera_named(&self, name: &str) -> Option<&Camera> {
        self.cameras.iter().find(|c| c.name == name).map(|c| &c.camera)
    }
}

/// Everything one frame needs: image settings, the camera, materials,
/// objects and lights. Plain data: build it, change it and render it again.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Image size, anti-aliasing, tone mapping and shadow settings.
    pub renderer: RendererSettings,
    /// The default view; [`crate::Renderer::render`] takes any camera.
    pub camera: Camera,
    /// Further views by name (a scene file's `[[cameras]]`, a glTF's cameras),
    /// in file order; `camera` is the default one.
    pub cameras: Vec<NamedCamera>,
    /// Materials, referred to by `Object::material`.
    pub materials: Vec<Material>,
    /// Objects, drawn in order (later ones win depth ties).
    pub objects: Vec<Object>,
    /// Lights; shadow-casting ones give the frame's shadow channels, in order.
    pub lights: Vec<Light>,
    /// Image-based light (three.js `scene.environment`), read by the standard material.
    pub environment: Option<Arc<crate::environment::Environment>>,
}
