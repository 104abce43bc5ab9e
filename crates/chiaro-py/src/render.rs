//! `chiaro.Renderer`: renders a scene from one or many camera poses into
//! numpy arrays (moved out of Rust, not copied) and a metadata dict.

use std::sync::{Arc, Mutex};

use chiaro::{Frame, PassSet, RenderError};
use glam::DMat4;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::arrays;
use crate::camera::{self, Camera, FLIP_YZ, Pose};
use crate::scene::Scene;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Renderer>()?;
    m.add_class::<ShadowMap>()?;
    Ok(())
}

/// The pass names `render` accepts.
pub const PASSES: [&str; 11] =
    ["color", "color_linear", "rgba", "depth", "range", "normal", "object_id", "uv", "albedo", "shadow", "light_depth"];

/// The one call into the library's renderer.
fn render_view(
    renderer: &chiaro::Renderer,
    scene: &chiaro::Scene,
    camera: &chiaro::Camera,
    passes: PassSet,
) -> Result<Frame, RenderError> {
    renderer.render(scene, camera, passes)
}

/// three.js `renderer.shadowMap`: `enabled` and `type` ("basic", "pcf",
/// "pcf-soft", "vsm", "pcss"); None leaves the scene's setting.
#[pyclass(module = "chiaro")]
pub struct ShadowMap {
    #[pyo3(get, set)]
    enabled: Option<bool>,
    kind: Option<chiaro::ShadowType>,
}

#[pymethods]
impl ShadowMap {
    #[getter(r#type)]
    fn get_type(&self) -> Option<&'static str> {
        self.kind.map(|k| k.name())
    }
    #[setter(r#type)]
    fn set_type(&mut self, t: Option<&str>) -> PyResult<()> {
        self.kind = match t {
            None => None,
            Some(t) => Some(chiaro::ShadowType::from_name(t).ok_or_else(|| {
                PyValueError::new_err(format!("shadow_map.type '{t}': use 'basic', 'pcf', 'pcf-soft', 'vsm' or 'pcss'"))
            })?),
        };
        Ok(())
    }
    fn __repr__(&self) -> String {
        format!("ShadowMap(enabled={:?}, type={:?})", self.enabled, self.kind.map(|k| k.name()))
    }
}

/// Renders scenes into numpy arrays. Settings left None come from the scene
/// (a scene file's `[renderer]` section); `threads=0` uses every core, and
/// the image is the same for any thread count.
#[pyclass(module = "chiaro")]
pub struct Renderer {
    #[pyo3(get, set)]
    width: Option<u32>,
    #[pyo3(get, set)]
    height: Option<u32>,
    /// Samples per pixel: 1, 4, 8 or 16 (MSAA).
    #[pyo3(get, set)]
    samples: Option<u32>,
    #[pyo3(get, set)]
    threads: usize,
    /// Tone mapping before the 8-bit encode: "none", "aces", "agx", "neutral", "reinhard".
    #[pyo3(get, set)]
    tone_mapping: Option<String>,
    #[pyo3(get, set)]
    exposure: Option<f32>,
    /// The transmission target's size relative to the image, (0, 1]
    /// (three.js `transmissionResolutionScale`; scene key
    /// `renderer.transmission_resolution_scale`).
    #[pyo3(get, set)]
    transmission_resolution_scale: Option<f32>,
    #[pyo3(get)]
    shadow_map: Py<ShadowMap>,
    /// The library's renderer (its thread pool and kept buffers) for `threads`,
    /// started at the first render and shared by every Python thread.
    engine: Mutex<Option<(usize, Arc<chiaro::Renderer>)>>,
}

impl Renderer {
    /// The library renderer for the current thread count.
    fn engine(&self) -> Result<Arc<chiaro::Renderer>, RenderError> {
        let mut engine = self.engine.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((threads, r)) = engine.as_ref()
            && *threads == self.threads
        {
            return Ok(r.clone());
        }
        let r = Arc::new(chiaro::Renderer::builder().threads(self.threads).build()?);
        *engine = Some((self.threads, r.clone()));
        Ok(r)
    }
}

/// One view to render: the library camera and what the metadata reports.
struct View {
    camera: chiaro::Camera,
    world_from_camera_gl: DMat4,
}

/// Flat per-view outputs stacked along a leading view axis.
#[derive(Default)]
struct Stack {
    color: Vec<u8>,
    color_linear: Vec<f32>,
    rgba: Vec<u8>,
    depth: Vec<f32>,
    range: Vec<f32>,
    normal: Vec<f32>,
    object_id: Vec<u32>,
    uv: Vec<f32>,
    albedo: Vec<f32>,
    shadow: Vec<f32>,
    shadow_channels: usize,
    light_depth: Vec<Option<(u32, u32, Vec<f32>)>>,
}

fn append<T: Copy>(dst: &mut Vec<T>, src: Vec<T>) {
    if dst.is_empty() { *dst = src } else { dst.extend_from_slice(&src) }
}

/// z-depth to distance from the camera centre, per pixel, through K.
fn range_from_depth(depth: &[f32], width: u32, k: Option<[f64; 4]>) -> Vec<f32> {
    let Some([fx, fy, cx, cy]) = k else { return depth.to_vec() };
    depth
        .iter()
        .enumerate()
        .map(|(i, &z)| {
            let (u, v) = ((i % width as usize) as f64, (i / width as usize) as f64);
            let (x, y) = ((u - cx) / fx, (v - cy) / fy);
            (z as f64 * (x * x + y * y + 1.0).sqrt()) as f32
        })
        .collect()
}

impl Stack {
    fn push(&mut self, mut frame: Frame, wanted: &[&str], k: Option<[f64; 4]>) {
        let want = |p: &str| wanted.contains(&p);
        if want("rgba") {
            let ids = frame.object_id.as_deref().unwrap_or_default();
            let rgba = frame
                .srgb8()
                .chunks_exact(3)
                .zip(ids)
                .flat_map(|(c, &id)| [c[0], c[1], c[2], if id == u32::MAX { 0 } else { 255 }])
                .collect();
            append(&mut self.rgba, rgba);
        }
        // After `rgba`, which reads the same bytes: moved out of the frame, no copy.
        if want("color") {
            append(&mut self.color, frame.take_srgb8());
        }
        if want("range") {
            let r = range_from_depth(frame.depth.as_deref().unwrap_or_default(), frame.width, k);
            append(&mut self.range, r);
        }
        if want("color_linear") {
            append(&mut self.color_linear, arrays::flatten3(frame.color));
        }
        if want("depth") {
            append(&mut self.depth, frame.depth.unwrap_or_default());
        }
        if want("normal") {
            append(&mut self.normal, arrays::flatten3(frame.normal.unwrap_or_default()));
        }
        if want("object_id") {
            append(&mut self.object_id, frame.object_id.unwrap_or_default());
        }
        if want("uv") {
            append(&mut self.uv, arrays::flatten2(frame.uv.unwrap_or_default()));
        }
        if want("albedo") {
            append(&mut self.albedo, arrays::flatten3(frame.albedo.unwrap_or_default()));
        }
        if want("shadow") {
            self.shadow_channels = frame.shadow_channels;
            append(&mut self.shadow, frame.shadow.unwrap_or_default());
        }
        if want("light_depth") {
            if self.light_depth.is_empty() {
                self.light_depth = frame.light_depth;
            } else {
                for (dst, src) in self.light_depth.iter_mut().zip(frame.light_depth) {
                    if let (Some(d), Some(s)) = (dst, src) {
                        d.2.extend_from_slice(&s.2);
                    }
                }
            }
        }
    }
}

fn pass_set(wanted: &[&str]) -> PassSet {
    let want = |p: &str| wanted.contains(&p);
    PassSet {
        depth: want("depth") || want("range"),
        uv: want("uv"),
        normal: want("normal"),
        object_id: want("object_id") || want("rgba"),
        albedo: want("albedo"),
        shadow: want("shadow"),
        light_depth: want("light_depth"),
    }
}

/// The requested pass names, checked.
fn parse_passes(passes: &Bound<'_, PyAny>) -> PyResult<Vec<&'static str>> {
    let names: Vec<String> = match passes.extract::<String>() {
        Ok(one) => vec![one],
        Err(_) => passes.extract().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err("passes: expected a sequence of pass names, e.g. ('color', 'depth')")
        })?,
    };
    let mut out = Vec::new();
    for n in &names {
        let Some(p) = PASSES.iter().find(|p| **p == n.as_str()) else {
            return Err(PyValueError::new_err(format!("unknown pass '{n}'; known passes: {}", PASSES.join(", "))));
        };
        if !out.contains(p) {
            out.push(*p);
        }
    }
    Ok(out)
}

#[pymethods]
impl Renderer {
    #[new]
    #[pyo3(signature = (width=None, height=None, samples=None, threads=0))]
    fn new(
        py: Python<'_>,
        width: Option<u32>,
        height: Option<u32>,
        samples: Option<u32>,
        threads: usize,
    ) -> PyResult<Self> {
        if let Some(s) = samples
            && ![1, 4, 8, 16].contains(&s)
        {
            return Err(PyValueError::new_err(format!("samples = {s}: must be 1, 4, 8 or 16")));
        }
        Ok(Renderer {
            width,
            height,
            samples,
            threads,
            tone_mapping: None,
            exposure: None,
            transmission_resolution_scale: None,
            shadow_map: Py::new(py, ShadowMap { enabled: None, kind: None })?,
            engine: Mutex::new(None),
        })
    }

    /// Renders `scene` from `camera` (default: the scene's), or from each of
    /// `poses` (N, 4, 4) camera-to-world in the camera's convention, giving
    /// every array a leading N axis. Returns a dict: one numpy array per pass
    /// in `passes` (see the package docs) and "metadata".
    #[pyo3(signature = (scene, camera=None, poses=None, passes=None))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        scene: &Scene,
        camera: Option<&Camera>,
        poses: Option<&Bound<'py, PyAny>>,
        passes: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let wanted = match passes {
            Some(p) => parse_passes(p)?,
            None => vec!["color"],
        };
        let scene_data = scene.inner.clone();
        let camera = camera.cloned().unwrap_or_else(|| Camera::from_chiaro(&scene_data.camera));

        // Settings: the renderer's where set, else the scene's.
        let mut settings = scene_data.renderer.clone();
        if let Some((w, h)) = camera.size() {
            for (what, mine, cam) in [("width", self.width, w), ("height", self.height, h)] {
                if mine.is_some_and(|m| m != cam) {
                    return Err(PyValueError::new_err(format!(
                        "Renderer.{what} = {} but the intrinsics camera's image is {cam}",
                        mine.unwrap_or_default()
                    )));
                }
            }
            (settings.width, settings.height) = (w, h);
        }
        settings.width = self.width.unwrap_or(settings.width);
        settings.height = self.height.unwrap_or(settings.height);
        settings.samples = self.samples.unwrap_or(settings.samples);
        if let Some(t) = &self.tone_mapping {
            settings.tone_mapping = chiaro::ToneMapping::parse(t).ok_or_else(|| {
                PyValueError::new_err(format!("tone_mapping '{t}': use none, aces, agx, neutral or reinhard"))
            })?;
        }
        if let Some(x) = self.exposure {
            settings.exposure = x;
        }
        if let Some(x) = self.transmission_resolution_scale {
            settings.transmission_resolution_scale = x;
        }
        {
            let sm = self.shadow_map.borrow(py);
            settings.shadow_map.enabled = sm.enabled.unwrap_or(settings.shadow_map.enabled);
            settings.shadow_map.kind = sm.kind.unwrap_or(settings.shadow_map.kind);
        }
        let (width, height) = (settings.width, settings.height);

        // Views: the camera itself, or one per pose.
        let batched = poses.is_some();
        let cameras: Vec<Camera> = match poses {
            None => vec![camera.clone()],
            Some(p) => {
                let (shape, v) = arrays::floats(p, "poses", &[None, Some(4), Some(4)], "(N, 4, 4)")?;
                (0..shape[0])
                    .map(|i| {
                        let m = camera::pose_gl(&v[i * 16..i * 16 + 16], camera.convention, &format!("poses[{i}]"))?;
                        Ok(Camera { pose: Pose::Matrix(m), ..camera.clone() })
                    })
                    .collect::<PyResult<_>>()?
            }
        };
        let views: Vec<View> = cameras
            .iter()
            .map(|c| View { camera: c.to_chiaro(), world_from_camera_gl: c.world_from_camera_gl() })
            .collect();
        let k = camera.k(width, height);
        let projection = camera.projection_matrix(width, height);
        // The scene with this renderer's settings: a shallow copy (meshes and textures are shared).
        let mut scene_data = (*scene_data).clone();
        scene_data.renderer = settings.clone();

        let pass_set = pass_set(&wanted);
        let stack = py
            .detach(|| -> Result<Stack, RenderError> {
                let engine = self.engine()?;
                let mut stack = Stack::default();
                for v in &views {
                    let frame = render_view(&engine, &scene_data, &v.camera, pass_set)?;
                    stack.push(frame, &wanted, k);
                }
                Ok(stack)
            })
            .map_err(crate::chiaro_error)?;

        let out = PyDict::new(py);
        let n = views.len();
        let (w, h) = (width as usize, height as usize);
        let shape = |rest: &[usize]| -> Vec<usize> {
            let mut s = if batched { vec![n, h, w] } else { vec![h, w] };
            s.extend_from_slice(rest);
            s
        };
        let Stack {
            mut color,
            mut color_linear,
            mut rgba,
            mut depth,
            mut range,
            mut normal,
            mut object_id,
            mut uv,
            mut albedo,
            mut shadow,
            shadow_channels,
            mut light_depth,
        } = stack;
        for name in &wanted {
            let array = match *name {
                "color" => arrays::owned(py, std::mem::take(&mut color), &shape(&[3]))?,
                "color_linear" => arrays::owned(py, std::mem::take(&mut color_linear), &shape(&[3]))?,
                "rgba" => arrays::owned(py, std::mem::take(&mut rgba), &shape(&[4]))?,
                "depth" => arrays::owned(py, std::mem::take(&mut depth), &shape(&[]))?,
                "range" => arrays::owned(py, std::mem::take(&mut range), &shape(&[]))?,
                "normal" => arrays::owned(py, std::mem::take(&mut normal), &shape(&[3]))?,
                "object_id" => arrays::owned(py, std::mem::take(&mut object_id), &shape(&[]))?,
                "uv" => arrays::owned(py, std::mem::take(&mut uv), &shape(&[2]))?,
                "albedo" => arrays::owned(py, std::mem::take(&mut albedo), &shape(&[3]))?,
                "shadow" => arrays::owned(py, std::mem::take(&mut shadow), &shape(&[shadow_channels]))?,
                "light_depth" => {
                    let list = PyList::empty(py);
                    for l in std::mem::take(&mut light_depth) {
                        match l {
                            Some((lw, lh, d)) => {
                                let (lw, lh) = (lw as usize, lh as usize);
                                let s = if batched { vec![n, lh, lw] } else { vec![lh, lw] };
                                list.append(arrays::owned(py, d, &s)?)?
                            }
                            None => list.append(py.None())?,
                        }
                    }
                    list.into_any()
                }
                _ => unreachable!("checked by parse_passes"),
            };
            out.set_item(*name, array)?;
        }

        let meta = PyDict::new(py);
        meta.set_item("width", width)?;
        meta.set_item("height", height)?;
        meta.set_item("samples", settings.samples)?;
        meta.set_item("near", camera.near)?;
        meta.set_item("far", camera.far)?;
        meta.set_item("K", k.map(|k| camera::k_array(py, k)))?;
        meta.set_item("projection_matrix", camera::mat4_array(py, projection.as_dmat4()))?;
        let poses_of = |flip: bool| -> PyResult<Bound<'py, PyAny>> {
            let mats: Vec<DMat4> = views
                .iter()
                .map(|v| if flip { v.world_from_camera_gl * FLIP_YZ } else { v.world_from_camera_gl })
                .collect();
            if batched {
                let flat: Vec<f64> = mats.iter().flat_map(|m| m.transpose().to_cols_array()).collect();
                arrays::owned(py, flat, &[n, 4, 4])
            } else {
                Ok(camera::mat4_array(py, mats[0]).into_any())
            }
        };
        meta.set_item("world_from_camera_opencv", poses_of(true)?)?;
        meta.set_item("world_from_camera_opengl", poses_of(false)?)?;
        meta.set_item("convention", camera.convention.name())?;
        meta.set_item("object_names", scene_data.objects.iter().map(|o| o.name.as_str()).collect::<Vec<_>>())?;
        meta.set_item("shadow_casting_lights", shadow_channels)?;
        out.set_item("metadata", meta)?;
        Ok(out)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "Renderer(width={:?}, height={:?}, samples={:?}, threads={}, shadow_map={})",
            self.width,
            self.height,
            self.samples,
            self.threads,
            self.shadow_map.borrow(py).__repr__()
        )
    }
}
