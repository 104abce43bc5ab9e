//! glTF's physical-material extensions into three.js `MeshPhysicalMaterial`'s
//! parameters, as r187's GLTFLoader maps them: KHR_materials_ior,
//! KHR_materials_specular, KHR_materials_clearcoat (with its normal map),
//! KHR_materials_sheen, KHR_materials_iridescence, KHR_materials_anisotropy,
//! KHR_materials_transmission and KHR_materials_volume. They are read from the
//! material's raw extension JSON.

use chiaro::scene::PhysicalParams;
use chiaro::texture::{ColorSpace, TextureMap};
use glam::{Vec2, Vec3};
use serde_json::Value;

use super::material::Transform;
use super::{AssetError, Loader};

/// The extensions this module reads.
pub const EXTENSIONS: [&str; 8] = [
    "KHR_materials_ior",
    "KHR_materials_specular",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_iridescence",
    "KHR_materials_anisotropy",
    "KHR_materials_transmission",
    "KHR_materials_volume",
];

impl Loader<'_> {
    /// The physical parameters of material `m`, `None` when it uses none of
    /// [`EXTENSIONS`] (a standard material).
    pub(super) fn physical(&mut self, m: &gltf::Material) -> Result<Option<Box<PhysicalParams>>, AssetError> {
        let ext = |name: &str| m.extension_value(name);
        if EXTENSIONS.iter().all(|e| ext(e).is_none()) {
            return Ok(None);
        }
        let at = |name: &str| format!("materials[{}].extensions.{name}", m.index().map_or(-1, |i| i as i64));
        let mut p = PhysicalParams::default();
        if let Some(e) = ext("KHR_materials_ior") {
            let (lo, hi) = PhysicalParams::IOR_RANGE;
            // three.js clamps ior to [1, 2.333] (glTF's ior = 0 ends at 1 there too).
            p.ior = self.number(e, "ior", 1.5, &at("KHR_materials_ior"))?.clamp(lo, hi);
        }
        if let Some(e) = ext("KHR_materials_specular") {
            let where_ = at("KHR_materials_specular");
            p.specular_intensity = self.number(e, "specularFactor", 1.0, &where_)?.clamp(0.0, 1.0);
            p.specular_color = self.color(e, "specularColorFactor", Vec3::ONE, &where_)?;
            p.specular_intensity_map = self.raw_map(e, "specularTexture", ColorSpace::Linear, &where_)?;
            p.specular_color_map = self.raw_map(e, "specularColorTexture", ColorSpace::Srgb, &where_)?;
        }
        if let Some(e) = ext("KHR_materials_clearcoat") {
            let where_ = at("KHR_materials_clearcoat");
            p.clearcoat = self.number(e, "clearcoatFactor", 0.0, &where_)?.clamp(0.0, 1.0);
            p.clearcoat_roughness = self.number(e, "clearcoatRoughnessFactor", 0.0, &where_)?.clamp(0.0, 1.0);
            p.clearcoat_map = self.raw_map(e, "clearcoatTexture", ColorSpace::Linear, &where_)?;
            p.clearcoat_roughness_map = self.raw_map(e, "clearcoatRoughnessTexture", ColorSpace::Linear, &where_)?;
            p.clearcoat_normal_map = self.raw_map(e, "clearcoatNormalTexture", ColorSpace::Linear, &where_)?;
            if let Some(info) = e.get("clearcoatNormalTexture") {
                let s = self.number(info, "scale", 1.0, &format!("{where_}.clearcoatNormalTexture"))?;
                p.clearcoat_normal_scale = Vec2::splat(s);
            }
        }
        if let Some(e) = ext("KHR_materials_sheen") {
            let where_ = at("KHR_materials_sheen");
            // GLTFLoader: sheenColor black and sheenRoughness 0 unless given.
            p.sheen_color = self.color(e, "sheenColorFactor", Vec3::ZERO, &where_)?;
            p.sheen_roughness = self.number(e, "sheenRoughnessFactor", 0.0, &where_)?.clamp(0.0, 1.0);
            p.sheen_color_map = self.raw_map(e, "sheenColorTexture", ColorSpace::Srgb, &where_)?;
            p.sheen_roughness_map = self.raw_map(e, "sheenRoughnessTexture", ColorSpace::Linear, &where_)?;
        }
        if let Some(e) = ext("KHR_materials_iridescence") {
            let where_ = at("KHR_materials_iridescence");
            p.iridescence = self.number(e, "iridescenceFactor", 0.0, &where_)?.clamp(0.0, 1.0);
            p.iridescence_ior = self.number(e, "iridescenceIor", 1.3, &where_)?;
            p.iridescence_thickness_minimum = self.number(e, "iridescenceThicknessMinimum", 100.0, &where_)?;
            p.iridescence_thickness_maximum = self.number(e, "iridescenceThicknessMaximum", 400.0, &where_)?;
            p.iridescence_map = self.raw_map(e, "iridescenceTexture", ColorSpace::Linear, &where_)?;
            p.iridescence_thickness_map =
                self.raw_map(e, "iridescenceThicknessTexture", ColorSpace::Linear, &where_)?;
        }
        if let Some(e) = ext("KHR_materials_anisotropy") {
            let where_ = at("KHR_materials_anisotropy");
            p.anisotropy = self.number(e, "anisotropyStrength", 0.0, &where_)?.clamp(0.0, 1.0);
            p.anisotropy_rotation = self.number(e, "anisotropyRotation", 0.0, &where_)?;
            p.anisotropy_map = self.raw_map(e, "anisotropyTexture", ColorSpace::Linear, &where_)?;
        }
        if let Some(e) = ext("KHR_materials_transmission") {
            let where_ = at("KHR_materials_transmission");
            p.transmission = self.number(e, "transmissionFactor", 0.0, &where_)?.clamp(0.0, 1.0);
            p.transmission_map = self.raw_map(e, "transmissionTexture", ColorSpace::Linear, &where_)?;
        }
        if let Some(e) = ext("KHR_materials_volume") {
            let where_ = at("KHR_materials_volume");
            p.thickness = self.number(e, "thicknessFactor", 0.0, &where_)?.max(0.0);
            p.thickness_map = self.raw_map(e, "thicknessTexture", ColorSpace::Linear, &where_)?;
            // GLTFLoader: `attenuationDistance || Infinity` (absent or 0 is none);
            // the spec requires > 0, so a negative one is none too.
            let d = self.number(e, "attenuationDistance", f32::INFINITY, &where_)?;
            p.attenuation_distance = if d > 0.0 { d } else { f32::INFINITY };
            // Linear, and in [0, 1] by the spec; ln(0) would be -inf.
            p.attenuation_color = self.color(e, "attenuationColor", Vec3::ONE, &where_)?.clamp(Vec3::ZERO, Vec3::ONE);
        }
        Ok(Some(Box::new(p)))
    }

    /// A finite number `key` of extension object `e`, or `default` when absent.
    fn number(&self, e: &Value, key: &str, default: f32, at: &str) -> Result<f32, AssetError> {
        match e.get(key) {
            None => Ok(default),
            Some(v) => match v.as_f64().map(|v| v as f32) {
                Some(v) if v.is_finite() => Ok(v),
                _ => Err(self.error(format!("{at}.{key}: expected a finite number, got {v}"))),
            },
        }
    }

    /// A linear RGB colour `key` (three numbers), or `default` when absent.
    fn color(&self, e: &Value, key: &str, default: Vec3, at: &str) -> Result<Vec3, AssetError> {
        let Some(v) = e.get(key) else { return Ok(default) };
        let rgb: Option<Vec<f32>> =
            v.as_array().map(|a| a.iter().filter_map(|c| c.as_f64().map(|c| c as f32)).collect());
        match rgb {
            Some(c)
                if c.len() == 3 && v.as_array().is_some_and(|a| a.len() == 3) && c.iter().all(|x| x.is_finite()) =>
            {
                Ok(Vec3::new(c[0], c[1], c[2]))
            }
            _ => Err(self.error(format!("{at}.{key}: expected three numbers, got {v}"))),
        }
    }

    /// A texture-info object `key` of extension `e` (index, texCoord and
    /// KHR_texture_transform), or `None` when absent.
    fn raw_map(&mut self, e: &Value, key: &str, space: ColorSpace, at: &str) -> Result<Option<TextureMap>, AssetError> {
        let Some(info) = e.get(key) else { return Ok(None) };
        let at = format!("{at}.{key}");
        let index = info.get("index").and_then(Value::as_u64);
        let Some(texture) = index.and_then(|i| self.document.textures().nth(i as usize)) else {
            let got = info.get("index").map_or("nothing".to_string(), |v| v.to_string());
            return Err(self.error(format!(
                "{at}.index: expected a texture index below {}, got {got}",
                self.document.textures().len()
            )));
        };
        let tex_coord = info.get("texCoord").and_then(Value::as_u64).unwrap_or(0).min(u32::MAX as u64) as u32;
        // KHR_texture_transform, whose own texCoord wins over the slot's.
        let transform = Transform::from_json(info.get("extensions").and_then(|x| x.get("KHR_texture_transform")));
        self.map_on_set(texture, tex_coord, transform, space)
    }
}
