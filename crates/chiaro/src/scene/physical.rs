//! three.js `MeshPhysicalMaterial`'s parameters beyond the standard material
//! (names and defaults as there), set by scene files' `type = "physical"` and
//! glTF's KHR_materials_ior / _specular / _clearcoat / _sheen / _iridescence /
//! _anisotropy / _transmission / _volume.

use glam::{Vec2, Vec3};

use crate::texture::TextureMap;

/// Physical-material layers and Fresnel controls; [`PhysicalParams::default`]
/// shades exactly as the standard material (ior 1.5 gives f0 = 0.04).
#[derive(Clone, Debug)]
pub struct PhysicalParams {
    /// Index of refraction, [1, 2.333] (three.js `ior`, default 1.5); the
    /// dielectric f0 is ((ior − 1)/(ior + 1))².
    pub ior: f32,
    /// Scales the dielectric f0 and f90 (three.js `specularIntensity`, default 1).
    pub specular_intensity: f32,
    /// Its alpha channel multiplies `specular_intensity` (glTF `specularTexture`).
    pub specular_intensity_map: Option<TextureMap>,
    /// Tints the dielectric f0, linear (three.js `specularColor`, default white).
    pub specular_color: Vec3,
    /// Its RGB multiplies `specular_color` (sRGB colour; glTF `specularColorTexture`).
    pub specular_color_map: Option<TextureMap>,
    /// Clear coat layer strength in [0, 1] (three.js `clearcoat`, default 0 = none).
    pub clearcoat: f32,
    /// Red channel multiplies `clearcoat`.
    pub clearcoat_map: Option<TextureMap>,
    /// The coat's perceptual roughness (three.js `clearcoatRoughness`, default 0).
    pub clearcoat_roughness: f32,
    /// Green channel multiplies `clearcoat_roughness`.
    pub clearcoat_roughness_map: Option<TextureMap>,
    /// The coat's own tangent-space normal map (linear data), read with the
    /// material's tangent frame; without one the coat follows the geometry's
    /// normal, not the base normal map.
    pub clearcoat_normal_map: Option<TextureMap>,
    /// Scales the coat normal map's x and y (three.js `clearcoatNormalScale`).
    pub clearcoat_normal_scale: Vec2,
    /// Sheen colour, linear (three.js `sheenColor`; black, the default, is no sheen).
    pub sheen_color: Vec3,
    /// RGB multiplies `sheen_color` (sRGB colour).
    pub sheen_color_map: Option<TextureMap>,
    /// Sheen roughness (three.js `sheenRoughness`, default 1), clamped to [1e-4, 1].
    pub sheen_roughness: f32,
    /// Alpha channel multiplies `sheen_roughness`.
    pub sheen_roughness_map: Option<TextureMap>,
    /// Thin-film iridescence strength in [0, 1] (three.js `iridescence`, default 0 = none).
    pub iridescence: f32,
    /// Red channel multiplies `iridescence`.
    pub iridescence_map: Option<TextureMap>,
    /// The film's index of refraction (three.js `iridescenceIOR`, default 1.3).
    pub iridescence_ior: f32,
    /// Film thickness in nm where the thickness map reads 0 (default 100).
    pub iridescence_thickness_minimum: f32,
    /// Film thickness in nm where the thickness map reads 1, and without a
    /// thickness map (default 400).
    pub iridescence_thickness_maximum: f32,
    /// Green channel picks the thickness between minimum and maximum.
    pub iridescence_thickness_map: Option<TextureMap>,
    /// Anisotropic roughness strength in [0, 1] (three.js `anisotropy`, default 0 = isotropic).
    pub anisotropy: f32,
    /// Radians from the tangent towards the bitangent (three.js `anisotropyRotation`).
    pub anisotropy_rotation: f32,
    /// Linear data: red/green a direction in tangent space (× 2 − 1), blue
    /// the strength (glTF `anisotropyTexture`).
    pub anisotropy_map: Option<TextureMap>,
    /// Fraction of light transmitted through the surface, [0, 1] (three.js
    /// `transmission`, default 0 = opaque). Above 0 the renderer draws the
    /// opaque objects first into a transmission target that this surface
    /// samples behind itself (docs/threejs-r187-transmission.md).
    pub transmission: f32,
    /// Red channel multiplies `transmission` (linear data).
    pub transmission_map: Option<TextureMap>,
    /// Thickness of the volume under the surface in the object's units (three.js
    /// `thickness`, default 0 = thin-walled); the refracted ray travels this far.
    pub thickness: f32,
    /// Green channel multiplies `thickness` (linear data).
    pub thickness_map: Option<TextureMap>,
    /// Distance at which light in the volume keeps `attenuation_color` of
    /// itself (three.js `attenuationDistance`, default +inf = no absorption).
    pub attenuation_distance: f32,
    /// Linear colour that white light becomes after `attenuation_distance`
    /// in the volume (three.js `attenuationColor`, default white).
    pub attenuation_color: Vec3,
}

impl Default for PhysicalParams {
    fn default() -> Self {
        PhysicalParams {
            ior: 1.5,
            specular_intensity: 1.0,
            specular_intensity_map: None,
            specular_color: Vec3::ONE,
            specular_color_map: None,
            clearcoat: 0.0,
            clearcoat_map: None,
            clearcoat_roughness: 0.0,
            clearcoat_roughness_map: None,
            clearcoat_normal_map: None,
            clearcoat_normal_scale: Vec2::ONE,
            sheen_color: Vec3::ZERO,
            sheen_color_map: None,
            sheen_roughness: 1.0,
            sheen_roughness_map: None,
            iridescence: 0.0,
            iridescence_map: None,
            iridescence_ior: 1.3,
            iridescence_thickness_minimum: 100.0,
            iridescence_thickness_maximum: 400.0,
            iridescence_thickness_map: None,
            anisotropy: 0.0,
            anisotropy_rotation: 0.0,
            anisotropy_map: None,
            transmission: 0.0,
            transmission_map: None,
            thickness: 0.0,
            thickness_map: None,
            attenuation_distance: f32::INFINITY,
            attenuation_color: Vec3::ONE,
        }
    }
}

impl PhysicalParams {
    /// three.js's range for `ior` (`MeshPhysicalMaterial.ior` clamps to it).
    pub const IOR_RANGE: (f32, f32) = (1.0, 2.333);
}
