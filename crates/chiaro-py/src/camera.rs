//! Cameras: three.js's `PerspectiveCamera`, and pinhole cameras from OpenCV
//! intrinsics with camera-to-world poses in the OpenCV or OpenGL convention.
//!
//! OpenCV: x right, y down, z forward (into the scene); pixel (0, 0) is centred
//! on u = v = 0, as `cv2.projectPoints`. OpenGL / three.js: x right, y up,
//! z backward (the camera looks down -z).

use chiaro::{Intrinsics, PoseConvention};
use glam::{DMat4, DVec4, Mat4, Vec3};
use numpy::PyArray2;
use numpy::ndarray::Array2;
use pyo3::PyClassInitializer;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::arrays;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Camera>()?;
    m.add_class::<PerspectiveCamera>()?;
    Ok(())
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Convention {
    OpenCv,
    OpenGl,
}

impl Convention {
    pub fn parse(s: &str) -> PyResult<Convention> {
        match s {
            "opencv" => Ok(Convention::OpenCv),
            "opengl" => Ok(Convention::OpenGl),
            _ => Err(PyValueError::new_err(format!("convention '{s}': use 'opencv' or 'opengl'"))),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Convention::OpenCv => "opencv",
            Convention::OpenGl => "opengl",
        }
    }
}

/// Flips y and z: converts a camera-to-world pose between the conventions
/// (it is its own inverse).
pub const FLIP_YZ: DMat4 = DMat4::from_cols(
    DVec4::new(1.0, 0.0, 0.0, 0.0),
    DVec4::new(0.0, -1.0, 0.0, 0.0),
    DVec4::new(0.0, 0.0, -1.0, 0.0),
    DVec4::new(0.0, 0.0, 0.0, 1.0),
);

/// How the camera maps view space to the image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Lens {
    /// The library's own projections (perspective with a vertical fov, orthographic).
    Projection(chiaro::Projection),
    /// Pinhole intrinsics in pixels (OpenCV convention) for an image of `width` x `height`.
    Intrinsics { fx: f64, fy: f64, cx: f64, cy: f64, width: u32, height: u32 },
}

/// Where the camera is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pose {
    /// three.js's position, `lookAt` target and up vector.
    LookAt { position: Vec3, target: Vec3, up: Vec3 },
    /// Camera-to-world in the OpenGL convention.
    Matrix(DMat4),
}

/// A camera (see `Camera.from_intrinsics` and `PerspectiveCamera`).
/// `convention` is the one its poses are given and returned in.
#[pyclass(module = "chiaro", subclass)]
#[derive(Clone, Debug)]
pub struct Camera {
    pub lens: Lens,
    pub pose: Pose,
    pub near: f32,
    pub far: f32,
    pub convention: Convention,
}

impl Camera {
    pub fn from_chiaro(c: &chiaro::Camera) -> Camera {
        Camera {
            lens: Lens::Projection(c.projection),
            pose: Pose::LookAt { position: c.position, target: c.look_at, up: c.up },
            near: c.near,
            far: c.far,
            convention: Convention::OpenGl,
        }
    }

    /// Camera-to-world, OpenGL convention.
    pub fn world_from_camera_gl(&self) -> DMat4 {
        match self.pose {
            Pose::Matrix(m) => m,
            Pose::LookAt { .. } => self.to_chiaro().world_from_camera(PoseConvention::OpenGl).as_dmat4(),
        }
    }

    /// Intrinsics (fx, fy, cx, cy) for an image of `width` x `height`; None for orthographic cameras.
    pub fn k(&self, width: u32, height: u32) -> Option<[f64; 4]> {
        let k = self.to_chiaro().intrinsics(width, height)?;
        Some([k.fx, k.fy, k.cx, k.cy].map(f64::from))
    }

    /// The image size this camera fixes (intrinsics do), if any.
    pub fn size(&self) -> Option<(u32, u32)> {
        match self.lens {
            Lens::Intrinsics { width, height, .. } => Some((width, height)),
            Lens::Projection(_) => None,
        }
    }

    /// The library's camera for rendering.
    pub fn to_chiaro(&self) -> chiaro::Camera {
        let projection = match self.lens {
            Lens::Projection(p) => p,
            Lens::Intrinsics { fx, fy, cx, cy, .. } => chiaro::Projection::Intrinsics(Intrinsics {
                fx: fx as f32,
                fy: fy as f32,
                cx: cx as f32,
                cy: cy as f32,
            }),
        };
        let camera = chiaro::Camera { projection, near: self.near, far: self.far, ..chiaro::Camera::default() };
        match self.pose {
            Pose::LookAt { position, target, up } => chiaro::Camera { position, look_at: target, up, ..camera },
            Pose::Matrix(m) => camera.with_pose(m.as_mat4(), PoseConvention::OpenGl),
        }
    }

    /// The projection matrix (view to OpenGL clip space) for an image of `width` x `height`.
    pub fn projection_matrix(&self, width: u32, height: u32) -> Mat4 {
        self.to_chiaro().projection_matrix(width, height)
    }
}

/// A validated camera-to-world pose (4, 4), converted to the OpenGL convention.
pub fn pose_gl(values: &[f64], convention: Convention, what: &str) -> PyResult<DMat4> {
    // numpy is row-major: values[r * 4 + c].
    let m = DMat4::from_cols_array(&std::array::from_fn(|i| values[(i % 4) * 4 + i / 4]));
    let bottom = m.row(3);
    if (bottom - DVec4::W).abs().max_element() > 1e-6 {
        return Err(PyValueError::new_err(format!(
            "{what}: the last row is {:?}, not [0, 0, 0, 1] (a rigid camera-to-world transform)",
            bottom.to_array()
        )));
    }
    let r = glam::DMat3::from_mat4(m);
    let err = (r.transpose() * r - glam::DMat3::IDENTITY).to_cols_array().iter().fold(0f64, |a, &b| a.max(b.abs()));
    if err > 1e-4 || r.determinant() < 0.0 {
        return Err(PyValueError::new_err(format!(
            "{what}: the rotation part is not a rotation (orthonormal with determinant +1); \
             no scale or mirroring in a camera pose"
        )));
    }
    Ok(match convention {
        Convention::OpenGl => m,
        Convention::OpenCv => m * FLIP_YZ,
    })
}

pub fn mat4_array<'py>(py: Python<'py>, m: DMat4) -> Bound<'py, PyArray2<f64>> {
    let rows = m.transpose().to_cols_array();
    PyArray2::from_owned_array(py, Array2::from_shape_vec((4, 4), rows.to_vec()).expect("4x4"))
}

pub fn k_array<'py>(py: Python<'py>, [fx, fy, cx, cy]: [f64; 4]) -> Bound<'py, PyArray2<f64>> {
    let k = vec![fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0];
    PyArray2::from_owned_array(py, Array2::from_shape_vec((3, 3), k).expect("3x3"))
}

fn check_near_far(near: f32, far: f32) -> PyResult<()> {
    if !(near > 0.0 && near < far && far.is_finite()) {
        return Err(PyValueError::new_err(format!("near {near} / far {far}: need 0 < near < far < inf")));
    }
    Ok(())
}

#[pymethods]
impl Camera {
    /// A pinhole camera from a 3x3 intrinsics matrix K (OpenCV: pixel (0, 0)
    /// centred on u = v = 0, no skew) for an image of `width` x `height`,
    /// with a camera-to-world `pose` (4x4) in `convention`.
    #[staticmethod]
    #[pyo3(signature = (k, width, height, pose=None, convention="opencv", near=0.01, far=1000.0))]
    fn from_intrinsics(
        k: &Bound<'_, PyAny>,
        width: u32,
        height: u32,
        pose: Option<&Bound<'_, PyAny>>,
        convention: &str,
        near: f32,
        far: f32,
    ) -> PyResult<Camera> {
        let convention = Convention::parse(convention)?;
        let (_, kv) = arrays::floats(k, "K", &[Some(3), Some(3)], "(3, 3)")?;
        let (fx, skew, cx, k10, fy, cy, k20, k21, k22) =
            (kv[0], kv[1], kv[2], kv[3], kv[4], kv[5], kv[6], kv[7], kv[8]);
        if k10 != 0.0 || k20 != 0.0 || k21 != 0.0 || k22 != 1.0 {
            return Err(PyValueError::new_err(format!(
                "K: not an intrinsics matrix; its last row must be [0, 0, 1] and K[1, 0] = 0 (got rows [{k10}, {fy}, {cy}], [{k20}, {k21}, {k22}])"
            )));
        }
        if skew != 0.0 {
            return Err(PyValueError::new_err(format!("K: skew K[0, 1] = {skew} is not supported (must be 0)")));
        }
        if !(fx > 0.0 && fy > 0.0) {
            return Err(PyValueError::new_err(format!("K: focal lengths fx = {fx}, fy = {fy} must be positive")));
        }
        if width == 0 || height == 0 {
            return Err(PyValueError::new_err(format!("image size {width}x{height}: each side must be at least 1")));
        }
        check_near_far(near, far)?;
        let pose = match pose {
            Some(p) => {
                let (_, v) = arrays::floats(p, "pose", &[Some(4), Some(4)], "(4, 4)")?;
                pose_gl(&v, convention, "pose")?
            }
            // Identity in the chosen convention.
            None => pose_gl(&DMat4::IDENTITY.to_cols_array(), convention, "pose")?,
        };
        Ok(Camera {
            lens: Lens::Intrinsics { fx, fy, cx, cy, width, height },
            pose: Pose::Matrix(pose),
            near,
            far,
            convention,
        })
    }

    /// The camera-to-world pose (4, 4) in `convention` (default: the camera's).
    #[pyo3(signature = (convention=None))]
    fn pose<'py>(&self, py: Python<'py>, convention: Option<&str>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let c = convention.map(Convention::parse).transpose()?.unwrap_or(self.convention);
        let gl = self.world_from_camera_gl();
        Ok(mat4_array(py, if c == Convention::OpenCv { gl * FLIP_YZ } else { gl }))
    }

    /// Places the camera with a camera-to-world pose (4, 4) in `convention` (default: the camera's).
    #[pyo3(signature = (pose, convention=None))]
    fn set_pose(&mut self, pose: &Bound<'_, PyAny>, convention: Option<&str>) -> PyResult<()> {
        let c = convention.map(Convention::parse).transpose()?.unwrap_or(self.convention);
        let (_, v) = arrays::floats(pose, "pose", &[Some(4), Some(4)], "(4, 4)")?;
        self.pose = Pose::Matrix(pose_gl(&v, c, "pose")?);
        Ok(())
    }

    /// The 3x3 intrinsics matrix for an image of `width` x `height` (OpenCV
    /// convention); None for orthographic cameras.
    #[pyo3(signature = (width=None, height=None))]
    fn intrinsics<'py>(
        &self,
        py: Python<'py>,
        width: Option<u32>,
        height: Option<u32>,
    ) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        let (w, h) = match (self.size(), width, height) {
            (Some(s), _, _) => s,
            (None, Some(w), Some(h)) => (w, h),
            _ => {
                return Err(PyValueError::new_err("intrinsics: give width and height (this camera has no image size)"));
            }
        };
        Ok(self.k(w, h).map(|k| k_array(py, k)))
    }

    #[getter]
    fn convention(&self) -> &'static str {
        self.convention.name()
    }
    #[setter]
    fn set_convention(&mut self, c: &str) -> PyResult<()> {
        self.convention = Convention::parse(c)?;
        Ok(())
    }
    #[getter]
    fn near(&self) -> f32 {
        self.near
    }
    #[setter]
    fn set_near(&mut self, v: f32) {
        self.near = v;
    }
    #[getter]
    fn far(&self) -> f32 {
        self.far
    }
    #[setter]
    fn set_far(&mut self, v: f32) {
        self.far = v;
    }
    /// World position of the camera centre.
    #[getter]
    fn position(&self) -> (f32, f32, f32) {
        let m = self.world_from_camera_gl();
        (m.w_axis.x as f32, m.w_axis.y as f32, m.w_axis.z as f32)
    }
    #[setter]
    fn set_position(&mut self, p: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = arrays::vec3(p, "position")?;
        self.pose = match self.pose {
            Pose::LookAt { position, target, up } => {
                // three.js keeps the orientation when the position moves; so does this.
                Pose::LookAt { position: p, target: target - position + p, up }
            }
            Pose::Matrix(mut m) => {
                m.w_axis = p.as_dvec3().extend(1.0);
                Pose::Matrix(m)
            }
        };
        Ok(())
    }
    /// three.js `camera.up` (used by `look_at`).
    #[getter]
    fn up(&self) -> (f32, f32, f32) {
        match self.pose {
            Pose::LookAt { up, .. } => up.into(),
            Pose::Matrix(m) => m.y_axis.truncate().as_vec3().into(),
        }
    }
    #[setter]
    fn set_up(&mut self, u: &Bound<'_, PyAny>) -> PyResult<()> {
        let u = arrays::vec3(u, "up")?;
        let (position, target) = self.position_target();
        self.pose = Pose::LookAt { position, target, up: u };
        Ok(())
    }

    /// Turns the camera towards a world point (three.js `lookAt`).
    fn look_at(&mut self, target: &Bound<'_, PyAny>) -> PyResult<()> {
        let target = arrays::vec3(target, "target")?;
        let (position, _) = self.position_target();
        let up = Vec3::from(self.up());
        self.pose = Pose::LookAt { position, target, up };
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!(
            "Camera({:?}, near={}, far={}, convention='{}')",
            self.lens,
            self.near,
            self.far,
            self.convention.name()
        )
    }
}

impl Camera {
    fn position_target(&self) -> (Vec3, Vec3) {
        match self.pose {
            Pose::LookAt { position, target, .. } => (position, target),
            Pose::Matrix(m) => {
                let m = m.as_mat4();
                (m.w_axis.truncate(), m.w_axis.truncate() - m.z_axis.truncate())
            }
        }
    }
}

/// three.js `PerspectiveCamera(fov, aspect, near, far)`: `fov` is the vertical
/// field of view in degrees. The image's width / height sets the aspect
/// when rendering; `aspect` is kept for three.js compatibility.
#[pyclass(module = "chiaro", extends = Camera)]
pub struct PerspectiveCamera {
    #[pyo3(get, set)]
    aspect: f32,
}

#[pymethods]
impl PerspectiveCamera {
    #[new]
    #[pyo3(signature = (fov=50.0, aspect=1.0, near=0.1, far=2000.0))]
    fn new(fov: f32, aspect: f32, near: f32, far: f32) -> PyResult<PyClassInitializer<Self>> {
        if !(fov > 0.0 && fov < 180.0) {
            return Err(PyValueError::new_err(format!(
                "fov {fov}: the vertical field of view must be in (0, 180) degrees"
            )));
        }
        check_near_far(near, far)?;
        let camera = Camera {
            lens: Lens::Projection(chiaro::Projection::Perspective { fov_y: fov.to_radians() }),
            pose: Pose::LookAt { position: Vec3::ZERO, target: -Vec3::Z, up: Vec3::Y },
            near,
            far,
            convention: Convention::OpenGl,
        };
        Ok(PyClassInitializer::from(camera).add_subclass(PerspectiveCamera { aspect }))
    }

    /// Vertical field of view in degrees.
    #[getter]
    fn fov(self_: PyRef<'_, Self>) -> f32 {
        match self_.as_super().lens {
            Lens::Projection(chiaro::Projection::Perspective { fov_y }) => fov_y.to_degrees(),
            _ => f32::NAN,
        }
    }
}
