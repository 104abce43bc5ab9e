//! glTF materials (metallic-roughness) and textures into Chiaro's standard
//! material (the physical extensions: `physical.rs`).

use std::collections::HashMap;
use std::sync::Arc;

use chiaro::StandardParams;
use chiaro::scene::{AlphaMode, Material, MaterialKind, Side};
use chiaro::texture::{ColorSpace, MagFilter, MinFilter, Sampler, Texture, TextureMap, UvTransform, Wrap};
use glam::{Affine2, Mat2, Vec2, Vec3};

use super::buffers::{data_uri, read_uri, view_bytes};
use super::{AssetError, Loader};

/// Decoded images, one per (image, colour space).
pub type TextureCache = HashMap<(usize, bool), Arc<Texture>>;

impl Loader<'_> {
    fn image_bytes(&self, image: &gltf::Image) -> Result<Vec<u8>, String> {
        match image.source() {
            gltf::image::Source::View { view, .. } => view_bytes(&view, self.buffers).map(<[u8]>::to_vec),
            gltf::image::Source::Uri { uri, .. } => match data_uri(uri) {
                Some(r) => r,
                None => read_uri(self.base, uri, self.options),
            },
        }
    }

    fn texture(&mut self, texture: gltf::Texture, space: ColorSpace) -> Result<Arc<Texture>, AssetError> {
        // KHR_texture_basisu (KTX2) and EXT_texture_webp name an image in place of
        // (or beside) the core `source`; as three.js, the extension's is used.
        let extension_source = |name: &str| {
            texture
                .extension_value(name)
                .and_then(|w| w.get("source"))
                .and_then(|s| s.as_u64())
                .and_then(|i| self.document.images().nth(i as usize))
        };
        let image = extension_source("KHR_texture_basisu")
            .or_else(|| extension_source("EXT_texture_webp"))
            .or_else(|| texture.source())
            .ok_or_else(|| {
                self.error(format!(
                    "textures[{}].source: missing, and no KHR_texture_basisu or EXT_texture_webp source either",
                    texture.index()
                ))
            })?;
        let key = (image.index(), space == ColorSpace::Srgb);
        if let Some(t) = self.textures.get(&key) {
            return Ok(t.clone());
        }
        // Which texture and image, by name and where its bytes come from, for messages.
        let what = {
            let name = image.name().map_or(String::new(), |n| format!(" \"{n}\""));
            let source = match image.source() {
                gltf::image::Source::Uri { uri, .. } if uri.starts_with("data:") => " (a data: URI)".to_string(),
                gltf::image::Source::Uri { uri, .. } => format!(" ({uri})"),
                gltf::image::Source::View { mime_type, .. } => format!(" ({mime_type} in a buffer view)"),
            };
            format!("textures[{}]: images[{}]{name}{source}", texture.index(), image.index())
        };
        let bytes = self.image_bytes(&image).map_err(|e| self.error(format!("{what}: {e}")))?;
        let name = format!("{}#images[{}]", self.file.display(), image.index());
        let decoded = crate::image::decode_image_within(&bytes, &name, &self.budget)
            .map_err(|e| self.error(format!("{what}: {e}")))?;
        let t = Texture::from_rgba8(decoded.width, decoded.height, &decoded.pixels, space)
            .map_err(|e| self.error(format!("{what}: {e}")))?;
        let t = Arc::new(t);
        self.textures.insert(key, t.clone());
        Ok(t)
    }

    /// A texture slot: image, sampler, (KHR_texture_transform) uv transform
    /// and the uv set it reads (`texCoord`, which the transform's own
    /// `texCoord` overrides).
    fn map(
        &mut self,
        texture: gltf::Texture,
        tex_coord: u32,
        transform: Option<gltf::texture::TextureTransform>,
        space: ColorSpace,
    ) -> Result<Option<TextureMap>, AssetError> {
        let t = transform.map(|t| Transform {
            offset: t.offset(),
            rotation: t.rotation(),
            scale: t.scale(),
            tex_coord: t.tex_coord(),
        });
        self.map_on_set(texture, tex_coord, t, space)
    }

    /// [`Self::map`] with the transform already read. Chiaro meshes carry
    /// TEXCOORD_0 and TEXCOORD_1; a map on a later set reads TEXCOORD_0.
    pub(super) fn map_on_set(
        &mut self,
        texture: gltf::Texture,
        tex_coord: u32,
        transform: Option<Transform>,
        space: ColorSpace,
    ) -> Result<Option<TextureMap>, AssetError> {
        let mut set = transform.as_ref().and_then(|t| t.tex_coord).unwrap_or(tex_coord);
        if set > 1 {
            self.warnings
                .push(format!("textures[{}] uses TEXCOORD_{set}; TEXCOORD_0 is used instead", texture.index()));
            set = 0;
        }
        let image = self.texture(texture.clone(), space)?;
        let s = texture.sampler();
        let wrap = |w: gltf::texture::WrappingMode| match w {
            gltf::texture::WrappingMode::ClampToEdge => Wrap::Clamp,
            gltf::texture::WrappingMode::MirroredRepeat => Wrap::Mirror,
            gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
        };
        use gltf::texture::MagFilter as GMag;
        use gltf::texture::MinFilter as GMin;
        let sampler = Sampler {
            wrap_s: wrap(s.wrap_s()),
            wrap_t: wrap(s.wrap_t()),
            mag_filter: match s.mag_filter() {
                Some(GMag::Nearest) => MagFilter::Nearest,
                _ => MagFilter::Linear,
            },
            min_filter: match s.min_filter() {
                Some(GMin::Nearest) => MinFilter::Nearest,
                Some(GMin::Linear) => MinFilter::Linear,
                Some(GMin::NearestMipmapNearest) => MinFilter::NearestMipmapNearest,
                Some(GMin::LinearMipmapNearest) => MinFilter::LinearMipmapNearest,
                Some(GMin::NearestMipmapLinear) => MinFilter::NearestMipmapLinear,
                Some(GMin::LinearMipmapLinear) | None => MinFilter::LinearMipmapLinear,
            },
            anisotropy: 1,
        };
        let transform = transform.map_or(UvTransform::default(), |t| gltf_uv_transform(t.offset, t.rotation, t.scale));
        Ok(Some(TextureMap { texture: image, sampler, transform, channel: set }))
    }

    pub(super) fn material(&mut self, m: gltf::Material) -> Result<Material, AssetError> {
        let pbr = m.pbr_metallic_roughness();
        let base = pbr.base_color_factor();
        let map = match pbr.base_color_texture() {
            Some(info) => self.map(info.texture(), info.tex_coord(), info.texture_transform(), ColorSpace::Srgb)?,
            None => None,
        };
        let metal_rough = match pbr.metallic_roughness_texture() {
            Some(info) => self.map(info.texture(), info.tex_coord(), info.texture_transform(), ColorSpace::Linear)?,
            None => None,
        };
        let ao = match m.occlusion_texture() {
            Some(o) => {
                let t = Transform::from_json(o.extension_value("KHR_texture_transform"));
                self.map_on_set(o.texture(), o.tex_coord(), t, ColorSpace::Linear)?.map(|t| (t, o.strength()))
            }
            None => None,
        };
        let emissive_map = match m.emissive_texture() {
            Some(info) => self.map(info.texture(), info.tex_coord(), info.texture_transform(), ColorSpace::Srgb)?,
            None => None,
        };
        let normal = match m.normal_texture() {
            Some(n) => {
                let t = Transform::from_json(n.extension_value("KHR_texture_transform"));
                self.map_on_set(n.texture(), n.tex_coord(), t, ColorSpace::Linear)?.map(|t| (t, n.scale()))
            }
            None => None,
        };
        let alpha_mode = match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Mask => AlphaMode::Mask { cutoff: m.alpha_cutoff().unwrap_or(0.5) },
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        };
        Ok(Material {
            name: m.name().unwrap_or("").to_string(),
            // KHR_materials_unlit: base colour (and map) only, no lighting, as
            // three.js's GLTFLoader makes it a MeshBasicMaterial.
            kind: if m.unlit() { MaterialKind::Basic } else { MaterialKind::Standard },
            color: Vec3::new(base[0], base[1], base[2]),
            opacity: if alpha_mode == AlphaMode::Opaque { 1.0 } else { base[3] },
            map,
            emissive: Vec3::from_array(m.emissive_factor()),
            emissive_map,
            side: if m.double_sided() { Side::Double } else { Side::Front },
            alpha_mode,
            normal_scale: Vec2::splat(normal.as_ref().map_or(1.0, |n| n.1)),
            normal_map: normal.map(|n| n.0),
            // The file's TANGENT, else MikkTSpace tangents made at load (see
            // `Loader::primitive`): either way the mesh carries them.
            tangents: chiaro::tangent::TangentSource::Mesh,
            standard: StandardParams {
                metalness: pbr.metallic_factor(),
                roughness: pbr.roughness_factor(),
                metalness_map: metal_rough.clone(),
                roughness_map: metal_rough,
                ao_map_intensity: ao.as_ref().map_or(1.0, |a| a.1),
                ao_map: ao.map(|a| a.0),
                emissive_intensity: m.emissive_strength().unwrap_or(1.0),
                // KHR_materials_ior / _specular / _clearcoat / _sheen (gltf/physical.rs).
                physical: self.physical(&m)?,
                ..StandardParams::default()
            },
            ..Material::default()
        })
    }
}

/// The uv set a normal map reads (as [`Loader::map_on_set`] picks it).
pub(super) fn normal_map_set(n: &gltf::material::NormalTexture) -> u32 {
    let t = Transform::from_json(n.extension_value("KHR_texture_transform"));
    let set = t.and_then(|t| t.tex_coord).unwrap_or(n.tex_coord());
    if set > 1 { 0 } else { set }
}

/// KHR_texture_transform's values (the `gltf` crate reads them on texture
/// infos; normal and occlusion textures are read from their JSON here).
pub(super) struct Transform {
    offset: [f32; 2],
    rotation: f32,
    scale: [f32; 2],
    tex_coord: Option<u32>,
}

impl Transform {
    pub(super) fn from_json(ext: Option<&serde_json::Value>) -> Option<Transform> {
        let ext = ext?;
        let pair = |key: &str, default: [f32; 2]| {
            ext.get(key)
                .and_then(|v| v.as_array())
                .filter(|a| a.len() == 2)
                .map_or(default, |a| [0, 1].map(|i| a[i].as_f64().map_or(default[i], |x| x as f32)))
        };
        Some(Transform {
            offset: pair("offset", [0.0, 0.0]),
            rotation: ext.get("rotation").and_then(|r| r.as_f64()).map_or(0.0, |r| r as f32),
            scale: pair("scale", [1.0, 1.0]),
            tex_coord: ext.get("texCoord").and_then(|t| t.as_u64()).map(|t| t.min(u32::MAX as u64) as u32),
        })
    }
}

/// The glTF default material: white, metallic 1, roughness 1.
pub fn default_material() -> Material {
    Material {
        name: "glTF default".into(),
        kind: MaterialKind::Standard,
        standard: StandardParams { metalness: 1.0, roughness: 1.0, ..StandardParams::default() },
        ..Material::default()
    }
}

/// KHR_texture_transform (uv' = T R S uv in glTF's top-left uv space) in
/// Chiaro's bottom-left uv space: F ∘ M ∘ F with F(u, v) = (u, 1 − v).
pub fn gltf_uv_transform(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> UvTransform {
    let (s, c) = rotation.sin_cos();
    // glTF: rotation matrix [c s; -s c] (row-major), applied after scale.
    let rot = Mat2::from_cols(Vec2::new(c, -s), Vec2::new(s, c));
    let m =
        Affine2::from_mat2_translation(rot * Mat2::from_diagonal(Vec2::from_array(scale)), Vec2::from_array(offset));
    let flip = Affine2::from_mat2_translation(Mat2::from_diagonal(Vec2::new(1.0, -1.0)), Vec2::new(0.0, 1.0));
    UvTransform { affine: Some(flip * m * flip), ..UvTransform::default() }
}
