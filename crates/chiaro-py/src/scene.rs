//! `chiaro.Scene`: loaded from a file or built in code.

use std::path::PathBuf;
use std::sync::Arc;

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::camera::Camera;
use crate::objects::{self, BufferGeometry, Light, Material, Mesh};

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Scene>()
}

/// A scene: objects, materials, lights, a camera and image settings.
///
/// Renders share the scene's meshes and textures (copy-on-write: changing a
/// scene while another thread renders it changes a copy).
#[pyclass(module = "chiaro")]
pub struct Scene {
    pub inner: Arc<chiaro::Scene>,
}

impl Scene {
    fn scene(&mut self) -> &mut chiaro::Scene {
        Arc::make_mut(&mut self.inner)
    }

    fn push_material(&mut self, m: &Material) -> usize {
        let s = self.scene();
        s.materials.push(m.inner.clone());
        s.materials.len() - 1
    }

    fn push_mesh(&mut self, py: Python<'_>, mesh: &Mesh) {
        let material = self.push_material(&mesh.material.borrow(py));
        let mut object = mesh.object(py, material);
        if object.name.is_empty() {
            object.name = format!("mesh{}", self.inner.objects.len());
        }
        self.scene().objects.push(object);
    }
}

#[pymethods]
impl Scene {
    /// An empty scene: 960x540, black background, three.js's default camera.
    #[new]
    fn new() -> Self {
        Scene { inner: Arc::new(chiaro::Scene::default()) }
    }

    /// Loads a scene file (.toml, .json).
    #[staticmethod]
    #[pyo3(signature = (path, allow_outside_paths=false))]
    fn load(py: Python<'_>, path: PathBuf, allow_outside_paths: bool) -> PyResult<Scene> {
        let options = chiaro_io::gltf::LoadOptions { allow_outside_paths, ..Default::default() };
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
        let scene = py.detach(|| match ext.as_str() {
            "toml" | "json" => chiaro_io::load_scene_with(&path, &options).map_err(|e| e.to_string()),
            _ => Err(format!("{}: unsupported scene extension '.{ext}' (use .toml or .json)", path.display())),
        });
        Ok(Scene { inner: Arc::new(scene.map_err(crate::ChiaroError::new_err)?) })
    }

    /// Adds a `Mesh` or a light (three.js `scene.add`).
    fn add(&mut self, py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<()> {
        if let Ok(mesh) = obj.cast::<Mesh>() {
            self.push_mesh(py, &mesh.borrow());
        } else if let Ok(light) = obj.cast::<Light>() {
            self.scene().lights.push(light.borrow().inner);
        } else {
            return Err(PyTypeError::new_err(format!(
                "Scene.add: expected a chiaro.Mesh or a light, got {}",
                obj.get_type().name()?
            )));
        }
        Ok(())
    }

    /// Adds a mesh from numpy arrays: vertices (N, 3) float, faces (M, 3)
    /// integer (counter-clockwise = front), optional normals (N, 3) and uvs
    /// (N, 2). Returns the object's id (its index in `object_names`).
    #[pyo3(signature = (vertices, faces, normals=None, uvs=None, material=None, name=None))]
    #[allow(clippy::too_many_arguments)]
    fn add_mesh(
        &mut self,
        py: Python<'_>,
        vertices: &Bound<'_, PyAny>,
        faces: &Bound<'_, PyAny>,
        normals: Option<&Bound<'_, PyAny>>,
        uvs: Option<&Bound<'_, PyAny>>,
        material: Option<&Bound<'_, PyAny>>,
        name: Option<String>,
    ) -> PyResult<usize> {
        let geometry = BufferGeometry::from_arrays(vertices, faces, normals, uvs)?;
        self.add_geometry(py, geometry, material, name)
    }

    /// Adds a trimesh `Trimesh` or `Scene` (duck-typed: `vertices`, `faces`,
    /// `vertex_normals`, `visual.uv`; a scene's `dump()`), or makes a new scene
    /// from it when called on the class.
    #[staticmethod]
    #[pyo3(signature = (mesh_or_scene, material=None))]
    fn from_trimesh(
        py: Python<'_>,
        mesh_or_scene: &Bound<'_, PyAny>,
        material: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Scene> {
        let mut scene = Scene::new();
        let meshes: Vec<Bound<'_, PyAny>> = if mesh_or_scene.hasattr("vertices")? && mesh_or_scene.hasattr("faces")? {
            vec![mesh_or_scene.clone()]
        } else if mesh_or_scene.hasattr("dump")? {
            // trimesh.Scene.dump() gives each node's mesh in world space.
            mesh_or_scene.call_method0("dump")?.try_iter()?.collect::<PyResult<_>>()?
        } else {
            return Err(PyTypeError::new_err(
                "from_trimesh: expected a trimesh.Trimesh (vertices, faces) or trimesh.Scene (dump())",
            ));
        };
        for (i, m) in meshes.iter().enumerate() {
            if !(m.hasattr("vertices")? && m.hasattr("faces")?) {
                continue; // Paths and point clouds have no faces to draw.
            }
            let normals = m.getattr("vertex_normals").ok();
            let uvs = m.getattr("visual").and_then(|v| v.getattr("uv")).ok().filter(|u| !u.is_none());
            let geometry = BufferGeometry::from_arrays(
                &m.getattr("vertices")?,
                &m.getattr("faces")?,
                normals.as_ref(),
                uvs.as_ref(),
            )?;
            let name = m
                .getattr("metadata")
                .and_then(|d| d.get_item("name"))
                .and_then(|n| n.extract::<String>())
                .unwrap_or_else(|_| format!("mesh{i}"));
            scene.add_geometry(py, geometry, material, Some(name))?;
        }
        Ok(scene)
    }

    /// Object names by id: `object_id` pass values index this list.
    #[getter]
    fn object_names(&self) -> Vec<String> {
        self.inner.objects.iter().map(|o| o.name.clone()).collect()
    }

    /// The scene's camera (a copy; assign to change it).
    #[getter]
    fn camera(&self) -> Camera {
        Camera::from_chiaro(&self.inner.camera)
    }
    #[setter]
    fn set_camera(&mut self, camera: &Camera) -> PyResult<()> {
        if camera.size().is_some() {
            return Err(PyValueError::new_err(
                "scene.camera: an intrinsics camera fixes the image size; pass it to Renderer.render(camera=...)",
            ));
        }
        self.scene().camera = camera.to_chiaro();
        Ok(())
    }

    /// Background colour (sRGB hex or "#rrggbb", or linear floats); returns linear RGB.
    #[getter]
    fn background(&self) -> (f32, f32, f32) {
        self.inner.renderer.background.into()
    }
    #[setter]
    fn set_background(&mut self, c: &Bound<'_, PyAny>) -> PyResult<()> {
        self.scene().renderer.background = objects::color(c, "background")?;
        Ok(())
    }

    /// Image size and samples a `Renderer` uses where it sets none.
    #[getter]
    fn width(&self) -> u32 {
        self.inner.renderer.width
    }
    #[setter]
    fn set_width(&mut self, v: u32) {
        self.scene().renderer.width = v;
    }
    #[getter]
    fn height(&self) -> u32 {
        self.inner.renderer.height
    }
    #[setter]
    fn set_height(&mut self, v: u32) {
        self.scene().renderer.height = v;
    }

    fn __len__(&self) -> usize {
        self.inner.objects.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({} objects, {} lights, {}x{})",
            self.inner.objects.len(),
            self.inner.lights.len(),
            self.inner.renderer.width,
            self.inner.renderer.height
        )
    }
}

impl Scene {
    fn add_geometry(
        &mut self,
        py: Python<'_>,
        geometry: BufferGeometry,
        material: Option<&Bound<'_, PyAny>>,
        name: Option<String>,
    ) -> PyResult<usize> {
        let material = match material {
            Some(m) => m
                .cast::<Material>()
                .map_err(|_| PyTypeError::new_err("material: expected a chiaro material"))?
                .borrow()
                .clone(),
            // A white Phong surface, lit by the scene's lights.
            None => Material { inner: chiaro::Material::default() },
        };
        let index = self.push_material(&material);
        let id = self.inner.objects.len();
        let object = chiaro::Object {
            name: name.unwrap_or_else(|| format!("mesh{id}")),
            mesh: geometry.mesh,
            material: index,
            transform: Default::default(),
            cast_shadow: true,
            receive_shadow: true,
            visible: true,
        };
        let _ = py;
        self.scene().objects.push(object);
        Ok(id)
    }
}
