//! The scene file's schema: serde structs that mirror the file one to one.
//! Names are three.js's in snake_case; every key has three.js's default unless
//! `docs/scene-format.md` says otherwise. Unknown keys are refused.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::values::{self, Color, Scale, V2, V3};

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    #[serde(default)]
    pub renderer: RendererDesc,
    #[serde(default)]
    pub camera: Option<CameraDesc>,
    /// `[[cameras]]`: named views; the first is the default when there is no `[camera]`.
    #[serde(default, deserialize_with = "indexed")]
    pub cameras: Vec<CameraDesc>,
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialDesc>,
    #[serde(default)]
    pub objects: Vec<ObjectDesc>,
    #[serde(default, deserialize_with = "indexed")]
    pub lights: Vec<LightDesc>,
    #[serde(default)]
    pub environment: Option<EnvironmentDesc>,
}

/// `[environment]`: image-based light for the standard material.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentDesc {
    /// An equirectangular Radiance `.hdr` path, or `"neutral"` (a studio made by code).
    pub source: String,
    #[serde(default = "one", deserialize_with = "values::non_negative")]
    pub intensity: f32,
    /// Show the environment where nothing is drawn.
    #[serde(default, deserialize_with = "values::boolean")]
    pub background: bool,
}

fn yes() -> bool {
    true
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct RendererDesc {
    #[serde(default = "default_width", deserialize_with = "values::image_side")]
    pub width: u32,
    #[serde(default = "default_height", deserialize_with = "values::image_side")]
    pub height: u32,
    #[serde(default)]
    pub background: Option<Color>,
    /// three.js `antialias`: true = 4x MSAA unless `samples` says otherwise.
    #[serde(default, deserialize_with = "values::boolean")]
    pub antialias: bool,
    #[serde(default, deserialize_with = "values::samples")]
    pub samples: Option<u32>,
    #[serde(default = "yes", deserialize_with = "values::boolean")]
    pub perspective_correct: bool,
    #[serde(default)]
    pub tone_mapping: chiaro::ToneMapping,
    #[serde(default = "one", deserialize_with = "values::non_negative")]
    pub exposure: f32,
    #[serde(default)]
    pub shadow_map: ShadowMapDesc,
    /// three.js `renderer.transmissionResolutionScale`.
    #[serde(default = "one", deserialize_with = "values::resolution_scale")]
    pub transmission_resolution_scale: f32,
}

/// `renderer.shadow_map = { enabled, type }` (three.js `renderer.shadowMap`).
#[derive(Deserialize, Debug, Default, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct ShadowMapDesc {
    #[serde(default, deserialize_with = "values::boolean")]
    pub enabled: bool,
    #[serde(default, rename = "type")]
    pub kind: chiaro::ShadowType,
}

/// A light's `shadow = { ... }` (three.js `LightShadow`); defaults in `chiaro::LightShadow`.
#[derive(Deserialize, Debug, Default, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct ShadowDesc {
    #[serde(default, deserialize_with = "opt_map_size")]
    pub map_size: Option<u32>,
    #[serde(default, deserialize_with = "keyed::bias")]
    pub bias: Option<f32>,
    #[serde(default, deserialize_with = "keyed::normal_bias")]
    pub normal_bias: Option<f32>,
    #[serde(default, deserialize_with = "keyed::slope_bias")]
    pub slope_bias: Option<f32>,
    #[serde(default, deserialize_with = "keyed::shadow_radius")]
    pub radius: Option<f32>,
    #[serde(default, deserialize_with = "opt_blur_samples")]
    pub blur_samples: Option<u32>,
    #[serde(default, deserialize_with = "keyed::camera")]
    pub camera: ShadowCameraDesc,
    #[serde(default, deserialize_with = "keyed::auto_fit")]
    pub auto_fit: bool,
    #[serde(default, deserialize_with = "keyed::size")]
    pub size: Option<f32>,
}

#[derive(Deserialize, Debug, Default, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct ShadowCameraDesc {
    #[serde(default, deserialize_with = "keyed::left")]
    pub left: Option<f32>,
    #[serde(default, deserialize_with = "keyed::right")]
    pub right: Option<f32>,
    #[serde(default, deserialize_with = "keyed::top")]
    pub top: Option<f32>,
    #[serde(default, deserialize_with = "keyed::bottom")]
    pub bottom: Option<f32>,
    #[serde(default, deserialize_with = "keyed::near")]
    pub near: Option<f32>,
    #[serde(default, deserialize_with = "keyed::far")]
    pub far: Option<f32>,
}

fn opt_map_size<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    keyed::map_size(d).map(Some)
}

fn opt_blur_samples<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    keyed::blur_samples(d).map(Some)
}

fn default_width() -> u32 {
    960
}
fn default_height() -> u32 {
    540
}

impl Default for RendererDesc {
    fn default() -> Self {
        RendererDesc {
            width: default_width(),
            height: default_height(),
            background: None,
            antialias: false,
            samples: None,
            perspective_correct: true,
            tone_mapping: chiaro::ToneMapping::None,
            exposure: 1.0,
            shadow_map: ShadowMapDesc::default(),
            transmission_resolution_scale: 1.0,
        }
    }
}

#[derive(Deserialize, Debug, Default, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum CameraType {
    #[default]
    Perspective,
    Orthographic,
    /// Vision-style pinhole intrinsics in pixels (fx, fy, cx, cy).
    Intrinsics,
}

/// The axes of a `pose` matrix.
#[derive(Deserialize, Debug, Default, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ConventionDesc {
    /// x right, y down, z forward (OpenCV, COLMAP).
    Opencv,
    /// x right, y up, looking down -z (OpenGL, three.js, Blender).
    #[default]
    Opengl,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    /// `[[cameras]]`: the name `--camera NAME` picks.
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default, rename = "type")]
    pub kind: CameraType,
    /// `type = "intrinsics"`: focal lengths and principal point, in pixels.
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub fx: Option<f32>,
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub fy: Option<f32>,
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub cx: Option<f32>,
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub cy: Option<f32>,
    /// A 4x4 camera-to-world matrix, rows as written (numpy's order); replaces
    /// position / look_at / up.
    #[serde(default)]
    pub pose: Option<[[f64; 4]; 4]>,
    /// The axes `pose` is written in: "opengl" (default) or "opencv".
    #[serde(default)]
    pub convention: ConventionDesc,
    #[serde(default = "default_fov", deserialize_with = "values::fov")]
    pub fov: f32,
    #[serde(default = "default_near", deserialize_with = "values::finite")]
    pub near: f32,
    #[serde(default = "default_far", deserialize_with = "values::finite")]
    pub far: f32,
    #[serde(default = "default_left", deserialize_with = "values::finite")]
    pub left: f32,
    #[serde(default = "default_right", deserialize_with = "values::finite")]
    pub right: f32,
    #[serde(default = "default_right", deserialize_with = "values::finite")]
    pub top: f32,
    #[serde(default = "default_left", deserialize_with = "values::finite")]
    pub bottom: f32,
    #[serde(default)]
    pub position: Option<V3>,
    #[serde(default)]
    pub look_at: Option<V3>,
    #[serde(default)]
    pub up: Option<V3>,
}

fn default_fov() -> f32 {
    50.0
}
fn default_near() -> f32 {
    0.1
}
fn default_far() -> f32 {
    2000.0
}
fn default_left() -> f32 {
    -1.0
}
fn default_right() -> f32 {
    1.0
}

impl Default for CameraDesc {
    fn default() -> Self {
        CameraDesc {
            name: None,
            kind: CameraType::Perspective,
            fx: None,
            fy: None,
            cx: None,
            cy: None,
            pose: None,
            convention: ConventionDesc::Opengl,
            fov: default_fov(),
            near: default_near(),
            far: default_far(),
            left: -1.0,
            right: 1.0,
            top: 1.0,
            bottom: -1.0,
            position: None,
            look_at: None,
            up: None,
        }
    }
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct MaterialDesc {
    #[serde(default, rename = "type")]
    pub kind: MaterialType,
    #[serde(default)]
    pub color: Option<Color>,
    #[serde(default)]
    pub map: Option<TextureDesc>,
    #[serde(default)]
    pub specular: Option<Color>,
    #[serde(default = "default_shininess", deserialize_with = "values::non_negative")]
    pub shininess: f32,
    #[serde(default)]
    pub emissive: Option<Color>,
    #[serde(default)]
    pub emissive_map: Option<TextureDesc>,
    #[serde(default)]
    pub side: chiaro::Side,
    /// Standard material (three.js defaults: metalness 0, roughness 1).
    #[serde(default, deserialize_with = "values::fraction")]
    pub metalness: f32,
    #[serde(default = "one", deserialize_with = "values::fraction")]
    pub roughness: f32,
    #[serde(default)]
    pub metalness_map: Option<TextureDesc>,
    #[serde(default)]
    pub roughness_map: Option<TextureDesc>,
    #[serde(default)]
    pub ao_map: Option<TextureDesc>,
    #[serde(default = "one", deserialize_with = "values::non_negative")]
    pub ao_map_intensity: f32,
    #[serde(default = "one", deserialize_with = "values::non_negative")]
    pub emissive_intensity: f32,
    #[serde(default = "one", deserialize_with = "values::non_negative")]
    pub env_map_intensity: f32,
    /// three.js `opacity` (used with `transparent` or `alpha_test`).
    #[serde(default = "one", deserialize_with = "values::fraction")]
    pub opacity: f32,
    /// three.js `transparent`: blend after the opaque pass, back to front.
    #[serde(default, deserialize_with = "values::boolean")]
    pub transparent: bool,
    /// three.js `alphaTest`: discard below this alpha (0 = off).
    #[serde(default, deserialize_with = "values::fraction")]
    pub alpha_test: f32,
    // Surface detail: see scene_file/detail.rs.
    #[serde(default)]
    pub normal_map: Option<TextureDesc>,
    #[serde(default)]
    pub normal_scale: Option<V2>,
    #[serde(default)]
    pub normal_map_type: Option<chiaro::NormalMapType>,
    #[serde(default)]
    pub tangents: Option<chiaro::TangentSource>,
    #[serde(default)]
    pub bump_map: Option<TextureDesc>,
    #[serde(default, deserialize_with = "opt_finite")]
    pub bump_scale: Option<f32>,
    #[serde(default)]
    pub bump_filter: Option<chiaro::texture::BumpFilter>,
    // The physical material (type = "physical"): see scene_file/physical.rs.
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub ior: Option<f32>,
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub specular_intensity: Option<f32>,
    #[serde(default)]
    pub specular_intensity_map: Option<TextureDesc>,
    #[serde(default)]
    pub specular_color: Option<Color>,
    #[serde(default)]
    pub specular_color_map: Option<TextureDesc>,
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub clearcoat: Option<f32>,
    #[serde(default)]
    pub clearcoat_map: Option<TextureDesc>,
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub clearcoat_roughness: Option<f32>,
    #[serde(default)]
    pub clearcoat_roughness_map: Option<TextureDesc>,
    #[serde(default)]
    pub clearcoat_normal_map: Option<TextureDesc>,
    #[serde(default)]
    pub clearcoat_normal_scale: Option<V2>,
    #[serde(default)]
    pub sheen_color: Option<Color>,
    #[serde(default)]
    pub sheen_color_map: Option<TextureDesc>,
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub sheen_roughness: Option<f32>,
    #[serde(default)]
    pub sheen_roughness_map: Option<TextureDesc>,
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub iridescence: Option<f32>,
    #[serde(default)]
    pub iridescence_map: Option<TextureDesc>,
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub iridescence_ior: Option<f32>,
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub iridescence_thickness_minimum: Option<f32>,
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub iridescence_thickness_maximum: Option<f32>,
    #[serde(default)]
    pub iridescence_thickness_map: Option<TextureDesc>,
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub anisotropy: Option<f32>,
    /// Degrees, as the scene format's other angles.
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub anisotropy_rotation: Option<f32>,
    #[serde(default)]
    pub anisotropy_map: Option<TextureDesc>,
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub transmission: Option<f32>,
    #[serde(default)]
    pub transmission_map: Option<TextureDesc>,
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub thickness: Option<f32>,
    #[serde(default)]
    pub thickness_map: Option<TextureDesc>,
    /// Absent = +inf (no absorption).
    #[serde(default, deserialize_with = "values::finite_opt")]
    pub attenuation_distance: Option<f32>,
    #[serde(default)]
    pub attenuation_color: Option<Color>,
}

/// A material's `type`: the shading models, and `physical` (the standard
/// model with three.js `MeshPhysicalMaterial`'s parameters).
#[derive(Deserialize, Debug, Clone, Copy, Default, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum MaterialType {
    Basic,
    Lambert,
    #[default]
    Phong,
    Standard,
    Physical,
}

impl MaterialType {
    pub fn kind(self) -> chiaro::MaterialKind {
        match self {
            MaterialType::Basic => chiaro::MaterialKind::Basic,
            MaterialType::Lambert => chiaro::MaterialKind::Lambert,
            MaterialType::Phong => chiaro::MaterialKind::Phong,
            MaterialType::Standard | MaterialType::Physical => chiaro::MaterialKind::Standard,
        }
    }
}

fn default_shininess() -> f32 {
    30.0
}

/// A texture: a path, or a table with the path and its sampler and transform.
#[derive(Debug, Clone)]
pub enum TextureDesc {
    Path(String),
    Table(TextureTable),
}

impl<'de> Deserialize<'de> for TextureDesc {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        string_or_table(d, "a texture path or a table { path = ..., ... }", TextureDesc::Path, TextureDesc::Table)
    }
}

/// A glTF animation: a name (or an index where no animation has that name) or an index.
#[derive(Debug, Clone)]
pub struct AnimationDesc(pub crate::gltf::AnimationRef);

impl<'de> Deserialize<'de> for AnimationDesc {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use crate::gltf::AnimationRef;
        use serde::de::{self, Visitor};
        struct V;
        impl Visitor<'_> for V {
            type Value = AnimationDesc;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an animation name or index")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<AnimationDesc, E> {
                Ok(AnimationDesc(AnimationRef::Name(s.to_string())))
            }
            fn visit_u64<E: de::Error>(self, i: u64) -> Result<AnimationDesc, E> {
                Ok(AnimationDesc(AnimationRef::Index(usize::try_from(i).unwrap_or(usize::MAX))))
            }
            fn visit_i64<E: de::Error>(self, i: i64) -> Result<AnimationDesc, E> {
                match u64::try_from(i) {
                    Ok(i) => self.visit_u64(i),
                    Err(_) => Err(E::custom(format!("animation index {i}: must be >= 0"))),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// A string or a table, without serde's untagged enums, so that a mistake inside
/// the table keeps its own message ("unknown field `wrapp`") and position.
fn string_or_table<'de, D, T, F>(
    d: D,
    expecting: &'static str,
    from_str: impl FnOnce(String) -> F,
    from_table: impl FnOnce(T) -> F,
) -> Result<F, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    use serde::de::{self, MapAccess, Visitor};
    struct V<S, M, T> {
        expecting: &'static str,
        from_str: S,
        from_table: M,
        marker: std::marker::PhantomData<T>,
    }
    impl<'de, S, M, T, F> Visitor<'de> for V<S, M, T>
    where
        S: FnOnce(String) -> F,
        M: FnOnce(T) -> F,
        T: Deserialize<'de>,
    {
        type Value = F;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str(self.expecting)
        }
        fn visit_str<E: de::Error>(self, s: &str) -> Result<F, E> {
            Ok((self.from_str)(s.to_string()))
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<F, A::Error> {
            T::deserialize(de::value::MapAccessDeserializer::new(map)).map(self.from_table)
        }
    }
    d.deserialize_any(V { expecting, from_str, from_table, marker: std::marker::PhantomData })
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct TextureTable {
    pub path: String,
    #[serde(default)]
    pub color_space: Option<chiaro::ColorSpace>,
    /// Both axes at once; `wrap_s` / `wrap_t` override it.
    #[serde(default)]
    pub wrap: Option<chiaro::texture::Wrap>,
    #[serde(default)]
    pub wrap_s: Option<chiaro::texture::Wrap>,
    #[serde(default)]
    pub wrap_t: Option<chiaro::texture::Wrap>,
    #[serde(default)]
    pub mag_filter: Option<chiaro::texture::MagFilter>,
    #[serde(default)]
    pub min_filter: Option<chiaro::texture::MinFilter>,
    #[serde(default, deserialize_with = "opt_anisotropy")]
    pub anisotropy: Option<u32>,
    #[serde(default)]
    pub repeat: Option<V2>,
    #[serde(default)]
    pub offset: Option<V2>,
    /// Degrees.
    #[serde(default, deserialize_with = "opt_finite")]
    pub rotation: Option<f32>,
    #[serde(default)]
    pub center: Option<V2>,
    /// The uv set read: 0 (the mesh's uvs) or 1 (its second set, glTF TEXCOORD_1).
    #[serde(default)]
    pub channel: Option<u32>,
}

fn opt_anisotropy<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    values::anisotropy(d).map(Some)
}
fn opt_finite<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    values::finite(d).map(Some)
}

/// An object's material: the name of one in `[materials]`, or an inline table.
#[derive(Debug)]
pub enum MaterialRef {
    Name(String),
    Inline(Box<MaterialDesc>),
}

impl<'de> Deserialize<'de> for MaterialRef {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        string_or_table(d, "a material name or an inline material table", MaterialRef::Name, |m: MaterialDesc| {
            MaterialRef::Inline(Box::new(m))
        })
    }
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    #[serde(default)]
    pub name: Option<String>,
    pub geometry: GeometryDesc,
    #[serde(default)]
    pub material: Option<MaterialRef>,
    #[serde(default)]
    pub position: Option<V3>,
    /// Euler XYZ, degrees.
    #[serde(default)]
    pub rotation: Option<V3>,
    /// One number (uniform) or [x, y, z].
    #[serde(default)]
    pub scale: Option<Scale>,
    #[serde(default, deserialize_with = "values::boolean")]
    pub cast_shadow: bool,
    #[serde(default, deserialize_with = "values::boolean")]
    pub receive_shadow: bool,
    #[serde(default = "yes", deserialize_with = "values::boolean")]
    pub visible: bool,
}

/// three.js geometries with their parameters (angles in degrees).
#[derive(Deserialize, Debug)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum GeometryDesc {
    /// A model file (.obj, .gltf, .glb), relative to the scene file; a glTF
    /// may be posed (`animation`, `time`) and take a material `variant`.
    Mesh {
        path: String,
        #[serde(default)]
        animation: Option<AnimationDesc>,
        #[serde(default)]
        time: Option<f32>,
        #[serde(default)]
        variant: Option<String>,
    },
    Plane {
        #[serde(default = "one", deserialize_with = "keyed::width")]
        width: f32,
        #[serde(default = "one", deserialize_with = "keyed::height")]
        height: f32,
        #[serde(default = "one_u", deserialize_with = "keyed::width_segments")]
        width_segments: u32,
        #[serde(default = "one_u", deserialize_with = "keyed::height_segments")]
        height_segments: u32,
    },
    Box {
        #[serde(default = "one", deserialize_with = "keyed::width")]
        width: f32,
        #[serde(default = "one", deserialize_with = "keyed::height")]
        height: f32,
        #[serde(default = "one", deserialize_with = "keyed::depth")]
        depth: f32,
        #[serde(default = "one_u", deserialize_with = "keyed::width_segments")]
        width_segments: u32,
        #[serde(default = "one_u", deserialize_with = "keyed::height_segments")]
        height_segments: u32,
        #[serde(default = "one_u", deserialize_with = "keyed::depth_segments")]
        depth_segments: u32,
    },
    Sphere {
        #[serde(default = "one", deserialize_with = "keyed::radius")]
        radius: f32,
        #[serde(default = "thirty_two", deserialize_with = "keyed::width_segments")]
        width_segments: u32,
        #[serde(default = "sixteen", deserialize_with = "keyed::height_segments")]
        height_segments: u32,
        #[serde(default, deserialize_with = "keyed::phi_start")]
        phi_start: f32,
        #[serde(default = "full_turn", deserialize_with = "keyed::phi_length")]
        phi_length: f32,
        #[serde(default, deserialize_with = "keyed::theta_start")]
        theta_start: f32,
        #[serde(default = "half_turn", deserialize_with = "keyed::theta_length")]
        theta_length: f32,
    },
    Cylinder {
        #[serde(default = "one", deserialize_with = "keyed::radius_top")]
        radius_top: f32,
        #[serde(default = "one", deserialize_with = "keyed::radius_bottom")]
        radius_bottom: f32,
        #[serde(default = "one", deserialize_with = "keyed::height")]
        height: f32,
        #[serde(default = "thirty_two", deserialize_with = "keyed::radial_segments")]
        radial_segments: u32,
        #[serde(default = "one_u", deserialize_with = "keyed::height_segments")]
        height_segments: u32,
        #[serde(default, deserialize_with = "keyed::open_ended")]
        open_ended: bool,
        #[serde(default, deserialize_with = "keyed::theta_start")]
        theta_start: f32,
        #[serde(default = "full_turn", deserialize_with = "keyed::theta_length")]
        theta_length: f32,
    },
    Torus {
        #[serde(default = "one", deserialize_with = "keyed::radius")]
        radius: f32,
        #[serde(default = "tube", deserialize_with = "keyed::tube")]
        tube: f32,
        #[serde(default = "twelve", deserialize_with = "keyed::radial_segments")]
        radial_segments: u32,
        #[serde(default = "forty_eight", deserialize_with = "keyed::tubular_segments")]
        tubular_segments: u32,
        #[serde(default = "full_turn", deserialize_with = "keyed::arc")]
        arc: f32,
    },
    TorusKnot {
        #[serde(default = "one", deserialize_with = "keyed::radius")]
        radius: f32,
        #[serde(default = "tube", deserialize_with = "keyed::tube")]
        tube: f32,
        #[serde(default = "sixty_four", deserialize_with = "keyed::tubular_segments")]
        tubular_segments: u32,
        #[serde(default = "eight", deserialize_with = "keyed::radial_segments")]
        radial_segments: u32,
        #[serde(default = "two", deserialize_with = "keyed::p")]
        p: u32,
        #[serde(default = "three", deserialize_with = "keyed::q")]
        q: u32,
    },
}

fn one() -> f32 {
    1.0
}
fn tube() -> f32 {
    0.4
}
fn full_turn() -> f32 {
    360.0
}
fn half_turn() -> f32 {
    180.0
}
fn one_u() -> u32 {
    1
}
fn two() -> u32 {
    2
}
fn three() -> u32 {
    3
}
fn eight() -> u32 {
    8
}
fn twelve() -> u32 {
    12
}
fn sixteen() -> u32 {
    16
}
fn thirty_two() -> u32 {
    32
}
fn forty_eight() -> u32 {
    48
}
fn sixty_four() -> u32 {
    64
}

/// three.js lights; positions default to three.js's (`DEFAULT_UP` = (0,1,0)
/// for directional, hemisphere and spot lights, the origin for point lights).
#[derive(Deserialize, Debug)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum LightDesc {
    Ambient {
        /// Refused when true: ambient light casts no shadow.
        #[serde(default, deserialize_with = "no_shadow", rename = "cast_shadow")]
        _cast_shadow: bool,
        #[serde(default, deserialize_with = "keyed::color")]
        color: Option<Color>,
        #[serde(default = "one", deserialize_with = "keyed::intensity")]
        intensity: f32,
    },
    Hemisphere {
        /// Refused when true: hemisphere light casts no shadow.
        #[serde(default, deserialize_with = "no_shadow", rename = "cast_shadow")]
        _cast_shadow: bool,
        /// The sky colour.
        #[serde(default, deserialize_with = "keyed::color")]
        color: Option<Color>,
        #[serde(default, deserialize_with = "keyed::ground_color")]
        ground_color: Option<Color>,
        #[serde(default = "one", deserialize_with = "keyed::intensity")]
        intensity: f32,
        #[serde(default, deserialize_with = "keyed::position")]
        position: Option<V3>,
    },
    Directional {
        #[serde(default, deserialize_with = "keyed::cast_shadow")]
        cast_shadow: bool,
        #[serde(default, deserialize_with = "keyed::shadow")]
        shadow: ShadowDesc,
        #[serde(default, deserialize_with = "keyed::color")]
        color: Option<Color>,
        #[serde(default = "one", deserialize_with = "keyed::intensity")]
        intensity: f32,
        #[serde(default, deserialize_with = "keyed::position")]
        position: Option<V3>,
        #[serde(default, deserialize_with = "keyed::target")]
        target: Option<V3>,
    },
    Point {
        #[serde(default, deserialize_with = "keyed::cast_shadow")]
        cast_shadow: bool,
        #[serde(default, deserialize_with = "keyed::shadow")]
        shadow: ShadowDesc,
        #[serde(default, deserialize_with = "keyed::color")]
        color: Option<Color>,
        #[serde(default = "one", deserialize_with = "keyed::intensity")]
        intensity: f32,
        #[serde(default, deserialize_with = "keyed::position")]
        position: Option<V3>,
        #[serde(default, deserialize_with = "keyed::distance")]
        distance: f32,
        #[serde(default = "two_f", deserialize_with = "keyed::decay")]
        decay: f32,
    },
    Spot {
        #[serde(default, deserialize_with = "keyed::cast_shadow")]
        cast_shadow: bool,
        #[serde(default, deserialize_with = "keyed::shadow")]
        shadow: ShadowDesc,
        #[serde(default, deserialize_with = "keyed::color")]
        color: Option<Color>,
        #[serde(default = "one", deserialize_with = "keyed::intensity")]
        intensity: f32,
        #[serde(default, deserialize_with = "keyed::position")]
        position: Option<V3>,
        #[serde(default, deserialize_with = "keyed::target")]
        target: Option<V3>,
        #[serde(default, deserialize_with = "keyed::distance")]
        distance: f32,
        #[serde(default = "two_f", deserialize_with = "keyed::decay")]
        decay: f32,
        /// Cone half-angle in degrees (three.js default π/3).
        #[serde(default = "sixty", deserialize_with = "keyed::angle")]
        angle: f32,
        #[serde(default, deserialize_with = "keyed::penumbra")]
        penumbra: f32,
    },
}

/// A list whose element errors start with the element's index ("[2]: ..."):
/// toml places an error inside a tagged `[[lights]]` table at the first
/// element, so the message must say which (`locate::named_steps`).
fn indexed<'de, D, T>(d: D) -> Result<Vec<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    use serde::de::{self, SeqAccess, Visitor};
    struct V<T>(std::marker::PhantomData<T>);
    impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
        type Value = Vec<T>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("an array of tables ([[lights]] or [{...}, ...])")
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
            let mut out = Vec::new();
            loop {
                match seq.next_element::<T>() {
                    Ok(Some(v)) => out.push(v),
                    Ok(None) => return Ok(out),
                    Err(e) => return Err(de::Error::custom(format!("[{}]: {e}", out.len()))),
                }
            }
        }
    }
    d.deserialize_seq(V(std::marker::PhantomData))
}

/// `cast_shadow` on a light that cannot cast: only `false` is accepted.
fn no_shadow<'de, D: serde::Deserializer<'de>>(d: D) -> Result<bool, D::Error> {
    if keyed::cast_shadow(d)? {
        return Err(serde::de::Error::custom(
            "`cast_shadow`: ambient and hemisphere lights cast no shadows (three.js): cast_shadow must be false; \
             use a directional, point or spot light",
        ));
    }
    Ok(false)
}

fn two_f() -> f32 {
    2.0
}
fn sixty() -> f32 {
    60.0
}

/// Field deserializers for the tagged tables (geometry, lights) that name their
/// key in errors: serde reads a tagged table from a buffer, so the parser can
/// only point at the whole table, and the message must say which field it is.
mod keyed {
    use serde::Deserialize;
    use serde::de::{Deserializer, Error};

    use super::values::{self, Color, V3};

    /// `f` wrapped to give `Some`.
    fn opt<'de, D: Deserializer<'de>, T>(
        f: impl FnOnce(D) -> Result<T, D::Error>,
    ) -> impl FnOnce(D) -> Result<Option<T>, D::Error> {
        move |d| f(d).map(Some)
    }

    macro_rules! keyed {
        ($($name:ident: $key:literal => $inner:expr => $t:ty;)*) => {$(
            pub fn $name<'de, D: Deserializer<'de>>(d: D) -> Result<$t, D::Error> {
                $inner(d).map_err(|e| D::Error::custom(format!(concat!("`", $key, "`: {}"), e)))
            }
        )*};
    }

    keyed! {
    angle: "angle" => values::spot_angle => f32;
    arc: "arc" => values::finite => f32;
    color: "color" => <Option<Color> as Deserialize>::deserialize => Option<Color>;
    decay: "decay" => values::non_negative => f32;
    depth: "depth" => values::non_negative => f32;
    depth_segments: "depth_segments" => values::segments => u32;
    distance: "distance" => values::non_negative => f32;
    ground_color: "ground_color" => <Option<Color> as Deserialize>::deserialize => Option<Color>;
    height: "height" => values::non_negative => f32;
    height_segments: "height_segments" => values::segments => u32;
    intensity: "intensity" => values::non_negative => f32;
    open_ended: "open_ended" => values::boolean => bool;
    cast_shadow: "cast_shadow" => values::boolean => bool;
    shadow: "shadow" => <super::ShadowDesc as Deserialize>::deserialize => super::ShadowDesc;
    auto_fit: "auto_fit" => values::boolean => bool;
    map_size: "map_size" => values::map_size => u32;
    blur_samples: "blur_samples" => values::blur_samples => u32;
    bias: "bias" => opt(values::finite) => Option<f32>;
    normal_bias: "normal_bias" => opt(values::finite) => Option<f32>;
    slope_bias: "slope_bias" => opt(values::non_negative) => Option<f32>;
    shadow_radius: "radius" => opt(values::non_negative) => Option<f32>;
    size: "size" => opt(values::non_negative) => Option<f32>;
    camera: "camera" => <super::ShadowCameraDesc as Deserialize>::deserialize => super::ShadowCameraDesc;
    left: "left" => opt(values::finite) => Option<f32>;
    right: "right" => opt(values::finite) => Option<f32>;
    top: "top" => opt(values::finite) => Option<f32>;
    bottom: "bottom" => opt(values::finite) => Option<f32>;
    near: "near" => opt(values::finite) => Option<f32>;
    far: "far" => opt(values::finite) => Option<f32>;
    p: "p" => values::knot_winding => u32;
    penumbra: "penumbra" => values::unit_interval => f32;
    phi_length: "phi_length" => values::finite => f32;
    phi_start: "phi_start" => values::finite => f32;
    position: "position" => <Option<V3> as Deserialize>::deserialize => Option<V3>;
    q: "q" => values::knot_winding => u32;
    radial_segments: "radial_segments" => values::segments => u32;
    radius_bottom: "radius_bottom" => values::non_negative => f32;
    radius: "radius" => values::non_negative => f32;
    radius_top: "radius_top" => values::non_negative => f32;
    target: "target" => <Option<V3> as Deserialize>::deserialize => Option<V3>;
    theta_length: "theta_length" => values::finite => f32;
    theta_start: "theta_start" => values::finite => f32;
    tube: "tube" => values::non_negative => f32;
    tubular_segments: "tubular_segments" => values::segments => u32;
    width: "width" => values::non_negative => f32;
    width_segments: "width_segments" => values::segments => u32;
    }
}
