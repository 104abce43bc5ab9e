//! three.js's building blocks: textures, geometries, materials, meshes and lights.

use std::sync::{Arc, OnceLock};

use chiaro::primitives::{
    BoxGeometry as BoxG, CylinderGeometry as CylinderG, PlaneGeometry as PlaneG, Primitive, SphereGeometry as SphereG,
    TorusGeometry as TorusG, TorusKnotGeometry as TorusKnotG,
};
use chiaro::texture::{Sampler, UvTransform, Wrap};
use chiaro::{ColorSpace, Texture as RsTexture, TextureMap};
use chiaro::{LightKind, MaterialKind, Side};
use glam::{Vec2, Vec3};
use pyo3::PyClassInitializer;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::arrays;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Texture>()?;
    m.add_class::<BufferGeometry>()?;
    m.add_class::<BoxGeometry>()?;
    m.add_class::<SphereGeometry>()?;
    m.add_class::<PlaneGeometry>()?;
    m.add_class::<CylinderGeometry>()?;
    m.add_class::<TorusGeometry>()?;
    m.add_class::<TorusKnotGeometry>()?;
    m.add_class::<Material>()?;
    m.add_class::<MeshBasicMaterial>()?;
    m.add_class::<MeshLambertMaterial>()?;
    m.add_class::<MeshPhongMaterial>()?;
    m.add_class::<MeshStandardMaterial>()?;
    m.add_class::<Mesh>()?;
    m.add_class::<Light>()?;
    m.add_class::<AmbientLight>()?;
    m.add_class::<HemisphereLight>()?;
    m.add_class::<DirectionalLight>()?;
    m.add_class::<PointLight>()?;
    m.add_class::<SpotLight>()?;
    Ok(())
}

/// A colour argument: `0xRRGGBB` or `"#rrggbb"` (sRGB, as three.js), or three
/// floats taken as linear RGB (three.js `Color(r, g, b)`).
pub fn color(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec3> {
    if let Ok(hex) = obj.extract::<u32>() {
        if hex > 0xff_ffff {
            return Err(PyValueError::new_err(format!("{what}: {hex:#x} is not a 0xRRGGBB colour")));
        }
        return Ok(chiaro::color::hex_to_linear(hex));
    }
    if let Ok(s) = obj.extract::<String>() {
        let digits = s.trim_start_matches('#').trim_start_matches("0x");
        return match u32::from_str_radix(digits, 16) {
            Ok(hex) if digits.len() == 6 => Ok(chiaro::color::hex_to_linear(hex)),
            _ => Err(PyValueError::new_err(format!("{what}: '{s}' is not a colour; use \"#rrggbb\""))),
        };
    }
    arrays::vec3(obj, what)
}

fn wrap(name: &str) -> PyResult<Wrap> {
    Ok(match name {
        "repeat" => Wrap::Repeat,
        "clamp" => Wrap::Clamp,
        "mirror" => Wrap::Mirror,
        _ => return Err(PyValueError::new_err(format!("wrap '{name}': use 'repeat', 'clamp' or 'mirror'"))),
    })
}

/// An image for a material slot (three.js `Texture`). Colour slots (`map`,
/// `emissive_map`) read it as sRGB, data slots (normal, bump, roughness ...)
/// as linear. Sampler settings are read when a material is made from it.
#[pyclass(module = "chiaro")]
pub struct Texture {
    image: Arc<chiaro_io::image::Rgba8Image>,
    srgb: OnceLock<Arc<RsTexture>>,
    linear: OnceLock<Arc<RsTexture>>,
    /// Wrap along u: "repeat", "clamp" (default) or "mirror".
    #[pyo3(get, set)]
    wrap_s: String,
    /// Wrap along v.
    #[pyo3(get, set)]
    wrap_t: String,
    #[pyo3(get, set)]
    repeat: (f32, f32),
    #[pyo3(get, set)]
    offset: (f32, f32),
    /// Radians about `center`.
    #[pyo3(get, set)]
    rotation: f32,
    #[pyo3(get, set)]
    center: (f32, f32),
    /// Anisotropic filtering probes, 1..=16.
    #[pyo3(get, set)]
    anisotropy: u32,
}

impl Texture {
    fn new(image: chiaro_io::image::Rgba8Image) -> Self {
        Texture {
            image: Arc::new(image),
            srgb: OnceLock::new(),
            linear: OnceLock::new(),
            wrap_s: "clamp".into(),
            wrap_t: "clamp".into(),
            repeat: (1.0, 1.0),
            offset: (0.0, 0.0),
            rotation: 0.0,
            center: (0.0, 0.0),
            anisotropy: 1,
        }
    }

    /// The map for a slot whose data is in `space` (mips built once per space).
    pub fn map(&self, space: ColorSpace) -> PyResult<TextureMap> {
        let cell = if space == ColorSpace::Srgb { &self.srgb } else { &self.linear };
        let texture = match cell.get() {
            Some(t) => t.clone(),
            None => {
                let img = &self.image;
                let t =
                    RsTexture::from_rgba8(img.width, img.height, &img.pixels, space).map_err(crate::chiaro_error)?;
                cell.get_or_init(|| Arc::new(t)).clone()
            }
        };
        let sampler = Sampler {
            wrap_s: wrap(&self.wrap_s)?,
            wrap_t: wrap(&self.wrap_t)?,
            anisotropy: self.anisotropy.clamp(1, Sampler::MAX_ANISOTROPY),
            ..Sampler::default()
        };
        let transform = UvTransform {
            offset: self.offset.into(),
            repeat: self.repeat.into(),
            rotation: self.rotation,
            center: self.center.into(),
            ..UvTransform::default()
        };
        // Python meshes have one uv set.
        Ok(TextureMap { texture, sampler, transform, channel: 0 })
    }
}

#[pymethods]
impl Texture {
    /// Reads a PNG or JPEG file.
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<Texture> {
        Ok(Texture::new(chiaro_io::image::read_image(&path).map_err(crate::chiaro_error)?))
    }

    /// From a uint8 array of shape (H, W, 3) or (H, W, 4), row 0 at the top.
    #[staticmethod]
    fn from_array(pixels: &Bound<'_, PyAny>) -> PyResult<Texture> {
        let (shape, values) = arrays::floats(pixels, "pixels", &[None, None, None], "(H, W, 3|4)")?;
        let (h, w, c) = (shape[0], shape[1], shape[2]);
        if !(c == 3 || c == 4) || h == 0 || w == 0 {
            return Err(PyValueError::new_err(format!("pixels: shape {shape:?} is not (H, W, 3|4)")));
        }
        if values.iter().any(|&v| !(0.0..=255.0).contains(&v) || v.fract() != 0.0) {
            return Err(PyValueError::new_err("pixels: values must be integers in 0..=255 (uint8)"));
        }
        let mut rgba = Vec::with_capacity(w * h * 4);
        for px in values.chunks_exact(c) {
            rgba.extend(px.iter().map(|&v| v as u8));
            if c == 3 {
                rgba.push(255);
            }
        }
        Ok(Texture::new(chiaro_io::image::Rgba8Image { width: w as u32, height: h as u32, pixels: rgba }))
    }

    #[getter]
    fn width(&self) -> u32 {
        self.image.width
    }

    #[getter]
    fn height(&self) -> u32 {
        self.image.height
    }
}

/// A triangle mesh's geometry (three.js `BufferGeometry`), shared by the
/// meshes that use it.
#[pyclass(module = "chiaro", subclass)]
#[derive(Clone)]
pub struct BufferGeometry {
    pub mesh: Arc<chiaro::Mesh>,
}

impl BufferGeometry {
    fn primitive(p: Primitive) -> PyResult<Self> {
        p.validate().map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(BufferGeometry { mesh: Arc::new(p.mesh()) })
    }

    /// A mesh from numpy arrays, validated: vertices (N, 3) float, faces (M, 3)
    /// integer indices below N, normals (N, 3) (area-weighted when None), uvs (N, 2).
    pub fn from_arrays(
        vertices: &Bound<'_, PyAny>,
        faces: &Bound<'_, PyAny>,
        normals: Option<&Bound<'_, PyAny>>,
        uvs: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (shape, v) = arrays::floats(vertices, "vertices", &[None, Some(3)], "(N, 3)")?;
        let n = shape[0];
        if n == 0 {
            return Err(PyValueError::new_err("vertices: the mesh has no vertices"));
        }
        let positions: Vec<Vec3> =
            v.chunks_exact(3).map(|p| Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32)).collect();
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(PyValueError::new_err(format!("vertices[{i}] overflows float32 (not finite)")));
        }
        let indices = arrays::indices(faces, "faces", 3, n, "vertices")?;
        let mut mesh = chiaro::Mesh { positions, indices, ..Default::default() };
        match normals {
            Some(normals) => {
                let (_, v) =
                    arrays::floats(normals, "normals", &[Some(n), Some(3)], &format!("({n}, 3), one per vertex"))?;
                mesh.normals = v
                    .chunks_exact(3)
                    .map(|p| Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32).normalize_or(Vec3::Z))
                    .collect();
            }
            None => {
                mesh.normals = vec![Vec3::ZERO; n];
                chiaro_io::obj::smooth_normals(&mut mesh);
            }
        }
        mesh.uvs = match uvs {
            Some(uvs) => {
                let (_, v) = arrays::floats(uvs, "uvs", &[Some(n), Some(2)], &format!("({n}, 2), one per vertex"))?;
                v.chunks_exact(2).map(|p| Vec2::new(p[0] as f32, p[1] as f32)).collect()
            }
            None => vec![Vec2::ZERO; n],
        };
        Ok(BufferGeometry { mesh: Arc::new(mesh) })
    }
}

#[pymethods]
impl BufferGeometry {
    #[new]
    #[pyo3(signature = (vertices, faces, normals=None, uvs=None))]
    fn py_new(
        vertices: &Bound<'_, PyAny>,
        faces: &Bound<'_, PyAny>,
        normals: Option<&Bound<'_, PyAny>>,
        uvs: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        Self::from_arrays(vertices, faces, normals, uvs)
    }

    #[getter]
    fn vertex_count(&self) -> usize {
        self.mesh.vertex_count()
    }

    #[getter]
    fn triangle_count(&self) -> usize {
        self.mesh.triangle_count()
    }
}

/// three.js `BoxGeometry(width, height, depth, width_segments, height_segments, depth_segments)`.
#[pyclass(module = "chiaro", extends = BufferGeometry)]
pub struct BoxGeometry;

#[pymethods]
impl BoxGeometry {
    #[new]
    #[pyo3(signature = (width=1.0, height=1.0, depth=1.0, width_segments=1, height_segments=1, depth_segments=1))]
    fn new(
        width: f32,
        height: f32,
        depth: f32,
        width_segments: u32,
        height_segments: u32,
        depth_segments: u32,
    ) -> PyResult<PyClassInitializer<Self>> {
        let g = BoxG { width, height, depth, width_segments, height_segments, depth_segments };
        Ok(PyClassInitializer::from(BufferGeometry::primitive(Primitive::Box(g))?).add_subclass(BoxGeometry))
    }
}

/// three.js `SphereGeometry(radius, width_segments, height_segments)` (angles in radians).
#[pyclass(module = "chiaro", extends = BufferGeometry)]
pub struct SphereGeometry;

#[pymethods]
impl SphereGeometry {
    #[new]
    #[pyo3(signature = (radius=1.0, width_segments=32, height_segments=16, phi_start=0.0, phi_length=std::f32::consts::TAU, theta_start=0.0, theta_length=std::f32::consts::PI))]
    fn new(
        radius: f32,
        width_segments: u32,
        height_segments: u32,
        phi_start: f32,
        phi_length: f32,
        theta_start: f32,
        theta_length: f32,
    ) -> PyResult<PyClassInitializer<Self>> {
        let g = SphereG { radius, width_segments, height_segments, phi_start, phi_length, theta_start, theta_length };
        Ok(PyClassInitializer::from(BufferGeometry::primitive(Primitive::Sphere(g))?).add_subclass(SphereGeometry))
    }
}

/// three.js `PlaneGeometry(width, height, width_segments, height_segments)`: in the XY plane, facing +Z.
#[pyclass(module = "chiaro", extends = BufferGeometry)]
pub struct PlaneGeometry;

#[pymethods]
impl PlaneGeometry {
    #[new]
    #[pyo3(signature = (width=1.0, height=1.0, width_segments=1, height_segments=1))]
    fn new(width: f32, height: f32, width_segments: u32, height_segments: u32) -> PyResult<PyClassInitializer<Self>> {
        let g = PlaneG { width, height, width_segments, height_segments };
        Ok(PyClassInitializer::from(BufferGeometry::primitive(Primitive::Plane(g))?).add_subclass(PlaneGeometry))
    }
}

/// three.js `CylinderGeometry(radius_top, radius_bottom, height, radial_segments, height_segments, open_ended)`.
#[pyclass(module = "chiaro", extends = BufferGeometry)]
pub struct CylinderGeometry;

#[pymethods]
impl CylinderGeometry {
    #[new]
    #[pyo3(signature = (radius_top=1.0, radius_bottom=1.0, height=1.0, radial_segments=32, height_segments=1, open_ended=false))]
    fn new(
        radius_top: f32,
        radius_bottom: f32,
        height: f32,
        radial_segments: u32,
        height_segments: u32,
        open_ended: bool,
    ) -> PyResult<PyClassInitializer<Self>> {
        let g = CylinderG {
            radius_top,
            radius_bottom,
            height,
            radial_segments,
            height_segments,
            open_ended,
            ..Default::default()
        };
        Ok(PyClassInitializer::from(BufferGeometry::primitive(Primitive::Cylinder(g))?).add_subclass(CylinderGeometry))
    }
}

/// three.js `TorusGeometry(radius, tube, radial_segments, tubular_segments)`.
#[pyclass(module = "chiaro", extends = BufferGeometry)]
pub struct TorusGeometry;

#[pymethods]
impl TorusGeometry {
    #[new]
    #[pyo3(signature = (radius=1.0, tube=0.4, radial_segments=12, tubular_segments=48))]
    fn new(radius: f32, tube: f32, radial_segments: u32, tubular_segments: u32) -> PyResult<PyClassInitializer<Self>> {
        let g = TorusG { radius, tube, radial_segments, tubular_segments, ..Default::default() };
        Ok(PyClassInitializer::from(BufferGeometry::primitive(Primitive::Torus(g))?).add_subclass(TorusGeometry))
    }
}

/// three.js `TorusKnotGeometry(radius, tube, tubular_segments, radial_segments, p, q)`.
#[pyclass(module = "chiaro", extends = BufferGeometry)]
pub struct TorusKnotGeometry;

#[pymethods]
impl TorusKnotGeometry {
    #[new]
    #[pyo3(signature = (radius=1.0, tube=0.4, tubular_segments=64, radial_segments=8, p=2, q=3))]
    fn new(
        radius: f32,
        tube: f32,
        tubular_segments: u32,
        radial_segments: u32,
        p: u32,
        q: u32,
    ) -> PyResult<PyClassInitializer<Self>> {
        let g = TorusKnotG { radius, tube, tubular_segments, radial_segments, p, q };
        Ok(PyClassInitializer::from(BufferGeometry::primitive(Primitive::TorusKnot(g))?)
            .add_subclass(TorusKnotGeometry))
    }
}

/// A surface's shading (the base of three.js's `Mesh*Material` classes).
#[pyclass(module = "chiaro", subclass)]
#[derive(Clone)]
pub struct Material {
    pub inner: chiaro::Material,
}

type Kw<'a, 'py> = Option<&'a Bound<'py, pyo3::types::PyDict>>;

/// Builds a material of `kind` from three.js-named keyword arguments.
fn material(kind: MaterialKind, kwargs: Kw<'_, '_>) -> PyResult<Material> {
    use pyo3::types::PyDictMethods;
    let mut m = chiaro::Material { kind, ..Default::default() };
    if kind == MaterialKind::Standard {
        // three.js MeshStandardMaterial has no Phong specular; its defaults are metalness 0, roughness 1.
        m.specular = Vec3::ZERO;
    }
    let Some(kwargs) = kwargs else { return Ok(Material { inner: m }) };
    let texture = |v: &Bound<'_, PyAny>, key: &str, space: ColorSpace| -> PyResult<Option<TextureMap>> {
        if v.is_none() {
            return Ok(None);
        }
        let t = v.cast::<Texture>().map_err(|_| PyTypeError::new_err(format!("{key}: expected a chiaro.Texture")))?;
        t.borrow().map(space).map(Some)
    };
    for (key, v) in kwargs.iter() {
        let key: String = key.extract()?;
        let f = || v.extract::<f32>().map_err(|_| PyTypeError::new_err(format!("{key}: expected a number")));
        match key.as_str() {
            "name" => m.name = v.extract()?,
            "color" => m.color = color(&v, &key)?,
            "emissive" => m.emissive = color(&v, &key)?,
            "specular" if kind == MaterialKind::Phong => m.specular = color(&v, &key)?,
            "shininess" if kind == MaterialKind::Phong => m.shininess = f()?,
            "map" => m.map = texture(&v, &key, ColorSpace::Srgb)?,
            "emissive_map" => m.emissive_map = texture(&v, &key, ColorSpace::Srgb)?,
            "normal_map" if kind != MaterialKind::Basic => m.normal_map = texture(&v, &key, ColorSpace::Linear)?,
            "normal_scale" if kind != MaterialKind::Basic => {
                m.normal_scale = match v.extract::<f32>() {
                    Ok(s) => Vec2::splat(s),
                    Err(_) => Vec2::from_array(arrays::fixed::<2>(&v, &key)?),
                }
            }
            "bump_map" if kind != MaterialKind::Basic => m.bump_map = texture(&v, &key, ColorSpace::Linear)?,
            "bump_scale" if kind != MaterialKind::Basic => m.bump_scale = f()?,
            "opacity" => m.opacity = f()?,
            "transparent" => {
                if v.extract::<bool>()? {
                    m.alpha_mode = chiaro::AlphaMode::Blend;
                }
            }
            "alpha_test" => {
                let cutoff = f()?;
                if cutoff > 0.0 {
                    m.alpha_mode = chiaro::AlphaMode::Mask { cutoff };
                }
            }
            "side" => {
                m.side = match v.extract::<String>()?.as_str() {
                    "front" => Side::Front,
                    "back" => Side::Back,
                    "double" => Side::Double,
                    s => return Err(PyValueError::new_err(format!("side '{s}': use 'front', 'back' or 'double'"))),
                }
            }
            "metalness" if kind == MaterialKind::Standard => m.standard.metalness = f()?,
            "roughness" if kind == MaterialKind::Standard => m.standard.roughness = f()?,
            "metalness_map" if kind == MaterialKind::Standard => {
                m.standard.metalness_map = texture(&v, &key, ColorSpace::Linear)?
            }
            "roughness_map" if kind == MaterialKind::Standard => {
                m.standard.roughness_map = texture(&v, &key, ColorSpace::Linear)?
            }
            "ao_map" if kind == MaterialKind::Standard => m.standard.ao_map = texture(&v, &key, ColorSpace::Linear)?,
            "ao_map_intensity" if kind == MaterialKind::Standard => m.standard.ao_map_intensity = f()?,
            "emissive_intensity" if kind != MaterialKind::Basic => m.standard.emissive_intensity = f()?,
            "env_map_intensity" if kind == MaterialKind::Standard => m.standard.env_map_intensity = f()?,
            _ => {
                return Err(PyTypeError::new_err(format!(
                    "{}: unknown or unsupported argument '{key}'",
                    material_class(kind)
                )));
            }
        }
    }
    Ok(Material { inner: m })
}

fn material_class(kind: MaterialKind) -> &'static str {
    match kind {
        MaterialKind::Basic => "MeshBasicMaterial",
        MaterialKind::Lambert => "MeshLambertMaterial",
        MaterialKind::Phong => "MeshPhongMaterial",
        MaterialKind::Standard => "MeshStandardMaterial",
    }
}

#[pymethods]
impl Material {
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    fn __repr__(&self) -> String {
        format!("{}(name={:?})", material_class(self.inner.kind), self.inner.name)
    }
}

/// Unlit: colour times map (three.js `MeshBasicMaterial`).
#[pyclass(module = "chiaro", extends = Material)]
pub struct MeshBasicMaterial;

#[pymethods]
impl MeshBasicMaterial {
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(kwargs: Option<&Bound<'_, pyo3::types::PyDict>>) -> PyResult<PyClassInitializer<Self>> {
        Ok(PyClassInitializer::from(material(MaterialKind::Basic, kwargs)?).add_subclass(MeshBasicMaterial))
    }
}

/// Lambert diffuse (three.js `MeshLambertMaterial`).
#[pyclass(module = "chiaro", extends = Material)]
pub struct MeshLambertMaterial;

#[pymethods]
impl MeshLambertMaterial {
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(kwargs: Option<&Bound<'_, pyo3::types::PyDict>>) -> PyResult<PyClassInitializer<Self>> {
        Ok(PyClassInitializer::from(material(MaterialKind::Lambert, kwargs)?).add_subclass(MeshLambertMaterial))
    }
}

/// Lambert diffuse plus Blinn-Phong specular (three.js `MeshPhongMaterial`).
#[pyclass(module = "chiaro", extends = Material)]
pub struct MeshPhongMaterial;

#[pymethods]
impl MeshPhongMaterial {
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(kwargs: Option<&Bound<'_, pyo3::types::PyDict>>) -> PyResult<PyClassInitializer<Self>> {
        Ok(PyClassInitializer::from(material(MaterialKind::Phong, kwargs)?).add_subclass(MeshPhongMaterial))
    }
}

/// Metalness / roughness PBR (three.js `MeshStandardMaterial`).
#[pyclass(module = "chiaro", extends = Material)]
pub struct MeshStandardMaterial;

#[pymethods]
impl MeshStandardMaterial {
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(kwargs: Option<&Bound<'_, pyo3::types::PyDict>>) -> PyResult<PyClassInitializer<Self>> {
        Ok(PyClassInitializer::from(material(MaterialKind::Standard, kwargs)?).add_subclass(MeshStandardMaterial))
    }
}

/// A geometry with a material, placed in the world (three.js `Mesh`).
/// Rotation is Euler XYZ in radians, as three.js.
#[pyclass(module = "chiaro")]
pub struct Mesh {
    #[pyo3(get, set)]
    pub geometry: Py<BufferGeometry>,
    #[pyo3(get, set)]
    pub material: Py<Material>,
    #[pyo3(get, set)]
    pub name: String,
    #[pyo3(get, set)]
    pub position: (f32, f32, f32),
    #[pyo3(get, set)]
    pub rotation: (f32, f32, f32),
    #[pyo3(get, set)]
    pub scale: (f32, f32, f32),
    #[pyo3(get, set)]
    pub cast_shadow: bool,
    #[pyo3(get, set)]
    pub receive_shadow: bool,
    #[pyo3(get, set)]
    pub visible: bool,
}

#[pymethods]
impl Mesh {
    #[new]
    #[pyo3(signature = (geometry, material=None, name=String::new(), position=(0.0, 0.0, 0.0), rotation=(0.0, 0.0, 0.0), scale=(1.0, 1.0, 1.0), cast_shadow=false, receive_shadow=false, visible=true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        geometry: Py<BufferGeometry>,
        material: Option<Py<Material>>,
        name: String,
        position: (f32, f32, f32),
        rotation: (f32, f32, f32),
        scale: (f32, f32, f32),
        cast_shadow: bool,
        receive_shadow: bool,
        visible: bool,
    ) -> PyResult<Self> {
        // three.js `Mesh(geometry)` gets a white MeshBasicMaterial.
        let material = match material {
            Some(m) => m,
            None => {
                let init = PyClassInitializer::from(self::material(MaterialKind::Basic, None)?)
                    .add_subclass(MeshBasicMaterial);
                Bound::new(py, init)?.into_super().unbind()
            }
        };
        Ok(Mesh { geometry, material, name, position, rotation, scale, cast_shadow, receive_shadow, visible })
    }
}

impl Mesh {
    /// The scene object (with `material` as the scene's material index).
    pub fn object(&self, py: Python<'_>, material: usize) -> chiaro::Object {
        chiaro::Object {
            name: self.name.clone(),
            mesh: self.geometry.borrow(py).mesh.clone(),
            material,
            transform: chiaro::Transform {
                position: self.position.into(),
                rotation: self.rotation.into(),
                scale: self.scale.into(),
            },
            cast_shadow: self.cast_shadow,
            receive_shadow: self.receive_shadow,
            visible: self.visible,
        }
    }
}

/// A light (the base of three.js's light classes). Colours as in materials;
/// intensities in three.js's physical units.
#[pyclass(module = "chiaro", subclass)]
#[derive(Clone)]
pub struct Light {
    pub inner: chiaro::Light,
}

#[pymethods]
impl Light {
    #[getter]
    fn intensity(&self) -> f32 {
        self.inner.intensity
    }
    #[setter]
    fn set_intensity(&mut self, v: f32) {
        self.inner.intensity = v;
    }
    #[getter]
    fn position(&self) -> (f32, f32, f32) {
        self.inner.position.into()
    }
    #[setter]
    fn set_position(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        self.inner.position = arrays::vec3(v, "position")?;
        Ok(())
    }
    #[getter]
    fn cast_shadow(&self) -> bool {
        self.inner.cast_shadow
    }
    #[setter]
    fn set_cast_shadow(&mut self, v: bool) {
        self.inner.cast_shadow = v;
    }
    /// Shadow map texels per side (three.js `shadow.mapSize`).
    #[getter]
    fn shadow_map_size(&self) -> u32 {
        self.inner.shadow.map_size
    }
    #[setter]
    fn set_shadow_map_size(&mut self, v: u32) {
        self.inner.shadow.map_size = v;
    }
    #[getter]
    fn shadow_bias(&self) -> f32 {
        self.inner.shadow.bias
    }
    #[setter]
    fn set_shadow_bias(&mut self, v: f32) {
        self.inner.shadow.bias = v;
    }
    #[getter]
    fn shadow_radius(&self) -> f32 {
        self.inner.shadow.radius
    }
    #[setter]
    fn set_shadow_radius(&mut self, v: f32) {
        self.inner.shadow.radius = v;
    }
}

fn light(
    kind: LightKind,
    color_arg: &Bound<'_, PyAny>,
    intensity: f32,
    position: Vec3,
    cast_shadow: bool,
) -> PyResult<Light> {
    let mut inner = chiaro::Light::new(kind, color(color_arg, "color")?, intensity, position);
    inner.cast_shadow = cast_shadow;
    Ok(Light { inner })
}

fn opt_vec3(v: Option<&Bound<'_, PyAny>>, what: &str, default: Vec3) -> PyResult<Vec3> {
    v.map_or(Ok(default), |v| arrays::vec3(v, what))
}

/// three.js `AmbientLight(color, intensity)`.
#[pyclass(module = "chiaro", extends = Light)]
pub struct AmbientLight;

#[pymethods]
impl AmbientLight {
    #[new]
    #[pyo3(signature = (color=None, intensity=1.0))]
    fn new(py: Python<'_>, color: Option<&Bound<'_, PyAny>>, intensity: f32) -> PyResult<PyClassInitializer<Self>> {
        let white = 0xffffffu32.into_pyobject(py)?.into_any();
        Ok(PyClassInitializer::from(light(LightKind::Ambient, color.unwrap_or(&white), intensity, Vec3::ZERO, false)?)
            .add_subclass(AmbientLight))
    }
}

/// three.js `HemisphereLight(sky_color, ground_color, intensity)`; the sky is towards `position`.
#[pyclass(module = "chiaro", extends = Light)]
pub struct HemisphereLight;

#[pymethods]
impl HemisphereLight {
    #[new]
    #[pyo3(signature = (sky_color=None, ground_color=None, intensity=1.0, position=None))]
    fn new(
        py: Python<'_>,
        sky_color: Option<&Bound<'_, PyAny>>,
        ground_color: Option<&Bound<'_, PyAny>>,
        intensity: f32,
        position: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let white = 0xffffffu32.into_pyobject(py)?.into_any();
        let ground_color = match ground_color {
            Some(c) => color(c, "ground_color")?,
            None => Vec3::ONE,
        };
        let position = opt_vec3(position, "position", Vec3::Y)?;
        let kind = LightKind::Hemisphere { ground_color };
        Ok(PyClassInitializer::from(light(kind, sky_color.unwrap_or(&white), intensity, position, false)?)
            .add_subclass(HemisphereLight))
    }
}

/// three.js `DirectionalLight(color, intensity)`: shines from `position` towards `target`.
#[pyclass(module = "chiaro", extends = Light)]
pub struct DirectionalLight;

#[pymethods]
impl DirectionalLight {
    #[new]
    #[pyo3(signature = (color=None, intensity=1.0, position=None, target=None, cast_shadow=false))]
    fn new(
        py: Python<'_>,
        color: Option<&Bound<'_, PyAny>>,
        intensity: f32,
        position: Option<&Bound<'_, PyAny>>,
        target: Option<&Bound<'_, PyAny>>,
        cast_shadow: bool,
    ) -> PyResult<PyClassInitializer<Self>> {
        let white = 0xffffffu32.into_pyobject(py)?.into_any();
        let kind = LightKind::Directional { target: opt_vec3(target, "target", Vec3::ZERO)? };
        let position = opt_vec3(position, "position", Vec3::Y)?;
        Ok(PyClassInitializer::from(light(kind, color.unwrap_or(&white), intensity, position, cast_shadow)?)
            .add_subclass(DirectionalLight))
    }
}

/// three.js `PointLight(color, intensity, distance, decay)`.
#[pyclass(module = "chiaro", extends = Light)]
pub struct PointLight;

#[pymethods]
impl PointLight {
    #[new]
    #[pyo3(signature = (color=None, intensity=1.0, distance=0.0, decay=2.0, position=None, cast_shadow=false))]
    fn new(
        py: Python<'_>,
        color: Option<&Bound<'_, PyAny>>,
        intensity: f32,
        distance: f32,
        decay: f32,
        position: Option<&Bound<'_, PyAny>>,
        cast_shadow: bool,
    ) -> PyResult<PyClassInitializer<Self>> {
        let white = 0xffffffu32.into_pyobject(py)?.into_any();
        let position = opt_vec3(position, "position", Vec3::ZERO)?;
        let kind = LightKind::Point { distance, decay };
        Ok(PyClassInitializer::from(light(kind, color.unwrap_or(&white), intensity, position, cast_shadow)?)
            .add_subclass(PointLight))
    }
}

/// three.js `SpotLight(color, intensity, distance, angle, penumbra, decay)`; `angle` in radians.
#[pyclass(module = "chiaro", extends = Light)]
pub struct SpotLight;

#[pymethods]
impl SpotLight {
    #[new]
    #[pyo3(signature = (color=None, intensity=1.0, distance=0.0, angle=std::f32::consts::FRAC_PI_3, penumbra=0.0, decay=2.0, position=None, target=None, cast_shadow=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        color: Option<&Bound<'_, PyAny>>,
        intensity: f32,
        distance: f32,
        angle: f32,
        penumbra: f32,
        decay: f32,
        position: Option<&Bound<'_, PyAny>>,
        target: Option<&Bound<'_, PyAny>>,
        cast_shadow: bool,
    ) -> PyResult<PyClassInitializer<Self>> {
        let white = 0xffffffu32.into_pyobject(py)?.into_any();
        let kind =
            LightKind::Spot { target: opt_vec3(target, "target", Vec3::ZERO)?, angle, penumbra, distance, decay };
        let position = opt_vec3(position, "position", Vec3::Y)?;
        Ok(PyClassInitializer::from(light(kind, color.unwrap_or(&white), intensity, position, cast_shadow)?)
            .add_subclass(SpotLight))
    }
}
