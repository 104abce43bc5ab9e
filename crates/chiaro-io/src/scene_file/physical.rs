//! Scene-file keys of the physical material (`type = "physical"`, three.js
//! `MeshPhysicalMaterial`): ior, specular, clear coat, sheen, iridescence and
//! anisotropy, transmission and volume.

use chiaro::scene::PhysicalParams;
use chiaro::texture::ColorSpace;

use super::schema::{MaterialDesc, MaterialType, TextureDesc};
use super::{Resolver, SceneError};

impl Resolver<'_> {
    /// The physical parameters of a `type = "physical"` material (`None` for
    /// other types, which must not set them).
    pub(super) fn physical(&mut self, m: &MaterialDesc, key: &str) -> Result<Option<Box<PhysicalParams>>, SceneError> {
        let set: Vec<&str> = [
            ("ior", m.ior.is_some()),
            ("specular_intensity", m.specular_intensity.is_some()),
            ("specular_intensity_map", m.specular_intensity_map.is_some()),
            ("specular_color", m.specular_color.is_some()),
            ("specular_color_map", m.specular_color_map.is_some()),
            ("clearcoat", m.clearcoat.is_some()),
            ("clearcoat_map", m.clearcoat_map.is_some()),
            ("clearcoat_roughness", m.clearcoat_roughness.is_some()),
            ("clearcoat_roughness_map", m.clearcoat_roughness_map.is_some()),
            ("clearcoat_normal_map", m.clearcoat_normal_map.is_some()),
            ("clearcoat_normal_scale", m.clearcoat_normal_scale.is_some()),
            ("sheen_color", m.sheen_color.is_some()),
            ("sheen_color_map", m.sheen_color_map.is_some()),
            ("sheen_roughness", m.sheen_roughness.is_some()),
            ("sheen_roughness_map", m.sheen_roughness_map.is_some()),
            ("iridescence", m.iridescence.is_some()),
            ("iridescence_map", m.iridescence_map.is_some()),
            ("iridescence_ior", m.iridescence_ior.is_some()),
            ("iridescence_thickness_minimum", m.iridescence_thickness_minimum.is_some()),
            ("iridescence_thickness_maximum", m.iridescence_thickness_maximum.is_some()),
            ("iridescence_thickness_map", m.iridescence_thickness_map.is_some()),
            ("anisotropy", m.anisotropy.is_some()),
            ("anisotropy_rotation", m.anisotropy_rotation.is_some()),
            ("anisotropy_map", m.anisotropy_map.is_some()),
            ("transmission", m.transmission.is_some()),
            ("transmission_map", m.transmission_map.is_some()),
            ("thickness", m.thickness.is_some()),
            ("thickness_map", m.thickness_map.is_some()),
            ("attenuation_distance", m.attenuation_distance.is_some()),
            ("attenuation_color", m.attenuation_color.is_some()),
        ]
        .into_iter()
        .filter_map(|(k, on)| on.then_some(k))
        .collect();
        let path = key.split('.').collect::<Vec<_>>();
        if m.kind != MaterialType::Physical {
            return match set.first() {
                Some(k) => {
                    let mut at = path.clone();
                    at.push(k);
                    Err(self.error_at_key(&[&at], format!("{key}.{k}: only a material of type = \"physical\" has {k}")))
                }
                None => Ok(None),
            };
        }
        let range = |name: &str, v: Option<f32>, lo: f32, hi: f32, default: f32| -> Result<f32, SceneError> {
            match v {
                Some(v) if !(lo..=hi).contains(&v) => {
                    let mut at = path.clone();
                    at.push(name);
                    Err(self.error_at_key(&[&at], format!("{key}.{name} = {v}: must be in {lo}..={hi}")))
                }
                Some(v) => Ok(v),
                None => Ok(default),
            }
        };
        let d = PhysicalParams::default();
        let (lo, hi) = PhysicalParams::IOR_RANGE;
        let ior = range("ior", m.ior, lo, hi, d.ior)?;
        let specular_intensity = range("specular_intensity", m.specular_intensity, 0.0, 1.0, d.specular_intensity)?;
        let clearcoat = range("clearcoat", m.clearcoat, 0.0, 1.0, d.clearcoat)?;
        let clearcoat_roughness = range("clearcoat_roughness", m.clearcoat_roughness, 0.0, 1.0, d.clearcoat_roughness)?;
        let sheen_roughness = range("sheen_roughness", m.sheen_roughness, 0.0, 1.0, d.sheen_roughness)?;
        let iridescence = range("iridescence", m.iridescence, 0.0, 1.0, d.iridescence)?;
        let anisotropy = range("anisotropy", m.anisotropy, 0.0, 1.0, d.anisotropy)?;
        let rotation = range("anisotropy_rotation", m.anisotropy_rotation, -360.0, 360.0, 0.0)?;
        let iridescence_ior = range("iridescence_ior", m.iridescence_ior, 1.0, 3.0, d.iridescence_ior)?;
        let thickness = |name: &str, v: Option<f32>, default: f32| range(name, v, 0.0, 100_000.0, default);
        let iridescence_thickness_minimum = thickness(
            "iridescence_thickness_minimum",
            m.iridescence_thickness_minimum,
            d.iridescence_thickness_minimum,
        )?;
        let iridescence_thickness_maximum = thickness(
            "iridescence_thickness_maximum",
            m.iridescence_thickness_maximum,
            d.iridescence_thickness_maximum,
        )?;
        let transmission = range("transmission", m.transmission, 0.0, 1.0, d.transmission)?;
        let volume_thickness = range("thickness", m.thickness, 0.0, 1.0e9, d.thickness)?;
        // Any positive distance; absent is +inf (three.js's default: no absorption).
        let attenuation_distance = match m.attenuation_distance {
            Some(v) if v <= 0.0 => {
                let mut at = path.clone();
                at.push("attenuation_distance");
                return Err(self.error_at_key(
                    &[&at],
                    format!(
                        "{key}.attenuation_distance = {v}: must be greater than 0 (leave it out for no absorption)"
                    ),
                ));
            }
            Some(v) => v,
            None => d.attenuation_distance,
        };
        let mut map = |t: &Option<TextureDesc>, space: ColorSpace, slot: &str| {
            t.as_ref().map(|t| self.texture(t, space, &format!("{key}.{slot}"))).transpose()
        };
        Ok(Some(Box::new(PhysicalParams {
            ior,
            specular_intensity,
            specular_intensity_map: map(&m.specular_intensity_map, ColorSpace::Linear, "specular_intensity_map")?,
            specular_color: m.specular_color.map_or(d.specular_color, |c| c.0),
            specular_color_map: map(&m.specular_color_map, ColorSpace::Srgb, "specular_color_map")?,
            clearcoat,
            clearcoat_map: map(&m.clearcoat_map, ColorSpace::Linear, "clearcoat_map")?,
            clearcoat_roughness,
            clearcoat_roughness_map: map(&m.clearcoat_roughness_map, ColorSpace::Linear, "clearcoat_roughness_map")?,
            clearcoat_normal_map: map(&m.clearcoat_normal_map, ColorSpace::Linear, "clearcoat_normal_map")?,
            clearcoat_normal_scale: m.clearcoat_normal_scale.map_or(d.clearcoat_normal_scale, |s| s.0),
            sheen_color: m.sheen_color.map_or(d.sheen_color, |c| c.0),
            sheen_color_map: map(&m.sheen_color_map, ColorSpace::Srgb, "sheen_color_map")?,
            sheen_roughness,
            sheen_roughness_map: map(&m.sheen_roughness_map, ColorSpace::Linear, "sheen_roughness_map")?,
            iridescence,
            iridescence_map: map(&m.iridescence_map, ColorSpace::Linear, "iridescence_map")?,
            iridescence_ior,
            iridescence_thickness_minimum,
            iridescence_thickness_maximum,
            iridescence_thickness_map: map(
                &m.iridescence_thickness_map,
                ColorSpace::Linear,
                "iridescence_thickness_map",
            )?,
            anisotropy,
            anisotropy_rotation: rotation.to_radians(),
            anisotropy_map: map(&m.anisotropy_map, ColorSpace::Linear, "anisotropy_map")?,
            transmission,
            transmission_map: map(&m.transmission_map, ColorSpace::Linear, "transmission_map")?,
            thickness: volume_thickness,
            thickness_map: map(&m.thickness_map, ColorSpace::Linear, "thickness_map")?,
            attenuation_distance,
            attenuation_color: m.attenuation_color.map_or(d.attenuation_color, |c| c.0),
        })))
    }
}
