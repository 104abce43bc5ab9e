//! The scene model: three.js's objects, materials, lights and camera, as plain values.
//!
//! Colours here are linear RGB; files and the CLI convert from sRGB hex on the way in.

use std::sync::Arc;

use glam::{EulerRot, Mat4, Quat, Vec3};

use crate::camera::Camera;
use crate::mesh::Mesh;
use crate::texture::TextureMap;

pub mod shadow;

pub use shadow::{LightShadow, ShadowFrustum, ShadowMapSettings, ShadowType};

/// Renderer-wide settings (three.js `WebGLRenderer` and its `shadowMap`).
#[derive(Clone, Debug)]
pub struct RendererSettings {
    pub width: u32,
    pub height: u32,
    /// Linear RGB background.
    pub background: Vec3,
    /// Samples per pixel: 1 (no anti-aliasing), 4, 8 or 16 (MSAA).
    pub samples: u32,
    /// Interpolate attributes perspective-correctly (`false` = the affine artifact).
    pub perspective_correct: bool,
    /// Applied before the sRGB encode of 8-bit output (the colour pass stays linear).
    pub tone_mapping: crate::tonemap::ToneMapping,
    /// three.js `toneMappingExposure`.
    pub exposure: f32,
    /// three.js `renderer.shadowMap`: `enabled` (default off) and `type` (default PCF).
    pub shadow_map: ShadowMapSettings,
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
        }
    }
}

/// Which faces of a mesh are drawn (three.js `material.side`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Side {
    #[default]
    Front,
    Back,
    Double,
}

/// The shading model (three.js `MeshBasicMaterial`, `MeshLambertMaterial`, `MeshPhongMaterial`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MaterialKind {
    /// Unlit: colour times map.
    Basic,
    /// Lambert diffuse only.
    Lambert,
    /// Lambert diffuse plus normalised Blinn-Phong specular with Schlick Fresnel.
    #[default]
    Phong,
    /// three.js `MeshStandardMaterial`: metalness / roughness with GGX specular
    /// (see [`crate::shade::standard`]); its parameters are `Material::standard`.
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
    Mask { cutoff: f32 },
    /// Blended over what is behind, drawn after the opaque pass, back to front.
    Blend,
}

#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    pub kind: MaterialKind,
    /// Linear base colour, multiplied with `map`.
    pub color: Vec3,
    pub map: Option<TextureMap>,
    /// Linear specular colour (Phong's f0).
    pub specular: Vec3,
    pub shininess: f32,
    /// Linear emissive colour, multiplied with `emissive_map`.
    pub emissive: Vec3,
    pub emissive_map: Option<TextureMap>,
    pub side: Side,
    /// Metalness / roughness, AO and emissive intensity, read by `MaterialKind::Standard`.
    pub standard: StandardParams,
    pub alpha_mode: AlphaMode,
    /// three.js `opacity`, multiplied into alpha.
    pub opacity: f32,
    // Surface detail (normal and bump maps; see `shade::normal_map`, `shade::bump`).
    /// A normal map (linear data); wins over `bump_map` when both are set.
    pub normal_map: Option<TextureMap>,
    /// Scales the tangent-space x and y (y = -1 reads DirectX maps).
    pub normal_scale: glam::Vec2,
    pub normal_map_type: NormalMapType,
    /// Where tangent-space maps get their tangent frame.
    pub tangents: crate::tangent::TangentSource,
    /// A height map (red channel, linear data).
    pub bump_map: Option<TextureMap>,
    /// World units of displacement per unit of map value.
    pub bump_scale: f32,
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

/// The standard material's own parameters (three.js defaults: metalness 0,
/// roughness 1, ao intensity 1, emissive intensity 1).
#[derive(Clone, Debug)]
pub struct StandardParams {
    pub metalness: f32,
    pub roughness: f32,
    /// Metalness is read from the blue channel (glTF `metallicRoughnessTexture`).
    pub metalness_map: Option<TextureMap>,
    /// Roughness is read from the green channel.
    pub roughness_map: Option<TextureMap>,
    /// Ambient occlusion from the red channel; darkens indirect light only.
    pub ao_map: Option<TextureMap>,
    pub ao_map_intensity: f32,
    /// The uv set the AO map reads: 0 = `Mesh::uvs`, 1 = `Mesh::uvs1` (three.js
    /// `Texture.channel`; glTF occlusion textures often use `TEXCOORD_1`).
    pub ao_map_channel: u32,
    /// Multiplies `emissive` (three.js `emissiveIntensity`).
    pub emissive_intensity: f32,
    /// Multiplies environment light (three.js `envMapIntensity`).
    pub env_map_intensity: f32,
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
            ao_map_channel: 0,
            emissive_intensity: 1.0,
            env_map_intensity: 1.0,
        }
    }
}

/// How a normal map's colours are read (material key `normal_map_type`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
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
    pub position: Vec3,
    pub rotation: Vec3,
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Transform { position: Vec3::ZERO, rotation: Vec3::ZERO, scale: Vec3::ONE }
    }
}

impl Transform {
    pub fn matrix(&self) -> Mat4 {
        // three.js Euler order 'XYZ' means the matrix is Rx * Ry * Rz.
        let q = Quat::from_euler(EulerRot::XYZ, self.rotation.x, self.rotation.y, self.rotation.z);
        Mat4::from_scale_rotation_translation(self.scale, q, self.position)
    }
}

#[derive(Clone, Debug)]
pub struct Object {
    pub name: String,
    pub mesh: Arc<Mesh>,
    /// Index into `Scene::materials`.
    pub material: usize,
    pub transform: Transform,
    pub cast_shadow: bool,
    pub receive_shadow: bool,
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
    Ambient,
    /// Sky colour is the light's `color`; the sky direction is the normalised position.
    Hemisphere {
        ground_color: Vec3,
    },
    Directional {
        target: Vec3,
    },
    /// `distance` 0 means no cut-off.
    Point {
        distance: f32,
        decay: f32,
    },
    /// `angle` in radians (cone half-angle), `penumbra` in [0, 1].
    Spot {
        target: Vec3,
        angle: f32,
        penumbra: f32,
        distance: f32,
        decay: f32,
    },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    /// Linear colour.
    pub color: Vec3,
    pub intensity: f32,
    pub position: Vec3,
    /// three.js `light.castShadow` (directional, point and spot lights only).
    pub cast_shadow: bool,
    pub shadow: LightShadow,
}

impl Light {
    /// A light that casts no shadow, with three.js's shadow defaults.
    pub fn new(kind: LightKind, color: Vec3, intensity: f32, position: Vec3) -> Light {
        Light { kind, color, intensity, position, cast_shadow: false, shadow: Default::default() }
    }
}

#[derive(Clone, Debug, Default)]
pub struct Scene {
    pub renderer: RendererSettings,
    pub camera: Camera,
    pub materials: Vec<Material>,
    pub objects: Vec<Object>,
    pub lights: Vec<Light>,
    /// Image-based light (three.js `scene.environment`), read by the standard material.
    pub environment: Option<Arc<crate::environment::Environment>>,
}
