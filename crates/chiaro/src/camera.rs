//! Cameras: view and projection matrices with OpenGL clip conventions (-w <= z <= w).

use glam::{Mat4, Vec3, Vec4};

/// How a camera maps view space to the image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Vertical field of view in radians; the aspect ratio comes from the image.
    Perspective {
        /// Vertical field of view, radians.
        fov_y: f32,
    },
    /// View-space extents of the view volume (three.js `OrthographicCamera`).
    Orthographic {
        /// View-space x of the left edge.
        left: f32,
        /// View-space x of the right edge.
        right: f32,
        /// View-space y of the top edge.
        top: f32,
        /// View-space y of the bottom edge.
        bottom: f32,
    },
    /// A pinhole camera given by its intrinsic matrix K (in pixels), as vision
    /// datasets give it: pixel `(u, v)` = `(fx·X/Z + cx, fy·Y/Z + cy)` for a
    /// point in OpenCV camera coordinates (x right, y down, z forward), with
    /// pixel centres at integer coordinates (pixel (0, 0) is centred on
    /// u = v = 0), as `cv2.projectPoints` has them.
    Intrinsics(Intrinsics),
}

/// The entries of a pinhole camera's intrinsic matrix
/// `K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`, in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intrinsics {
    /// Focal length along x, pixels.
    pub fx: f32,
    /// Focal length along y, pixels.
    pub fy: f32,
    /// Principal point x, pixels (pixel centres at integers).
    pub cx: f32,
    /// Principal point y, pixels, measured downwards from the top row.
    pub cy: f32,
}

impl Intrinsics {
    /// Reads K from a row-major 3x3 matrix; `None` unless it is a pinhole K
    /// (zero skew, bottom row 0 0 1, positive finite focal lengths, finite
    /// principal point).
    pub fn from_matrix(k: [[f32; 3]; 3]) -> Option<Intrinsics> {
        let pinhole = k[0][1] == 0.0 && k[1][0] == 0.0 && k[2] == [0.0, 0.0, 1.0];
        let i = Intrinsics { fx: k[0][0], fy: k[1][1], cx: k[0][2], cy: k[1][2] };
        (pinhole && i.is_valid()).then_some(i)
    }

    /// K as a row-major 3x3 matrix.
    pub fn matrix(&self) -> [[f32; 3]; 3] {
        [[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]]
    }

    /// Positive finite focal lengths and a finite principal point.
    pub fn is_valid(&self) -> bool {
        self.fx > 0.0
            && self.fy > 0.0
            && self.fx.is_finite()
            && self.fy.is_finite()
            && self.cx.is_finite()
            && self.cy.is_finite()
    }
}

/// The axes a camera-to-world pose is written in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PoseConvention {
    /// OpenCV / COLMAP: x right, y down, z forward (the camera looks along +z).
    OpenCv,
    /// OpenGL / three.js / Blender: x right, y up, the camera looks along -z.
    #[default]
    OpenGl,
}

/// A camera: where it is, where it looks, and its projection (three.js
/// `PerspectiveCamera` / `OrthographicCamera`, or vision-style intrinsics).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// How view space maps to the image.
    pub projection: Projection,
    /// Distance to the near clip plane (> 0 for perspective cameras).
    pub near: f32,
    /// Distance to the far clip plane.
    pub far: f32,
    /// The eye, world space.
    pub position: Vec3,
    /// A world-space point the camera looks at.
    pub look_at: Vec3,
    /// The world-space direction that appears up in the image.
    pub up: Vec3,
}

impl Default for Camera {
    /// three.js `PerspectiveCamera()`: fov 50, near 0.1, far 2000, at the origin looking down −Z.
    fn default() -> Self {
        Camera {
            projection: Projection::Perspective { fov_y: 50f32.to_radians() },
            near: 0.1,
            far: 2000.0,
            position: Vec3::ZERO,
            look_at: -Vec3::Z,
            up: Vec3::Y,
        }
    }
}

impl Camera {
    /// A camera at `world_from_camera` (a camera-to-world pose whose axes
    /// follow `convention`), projecting through `intrinsics`.
    pub fn from_intrinsics(
        intrinsics: Intrinsics,
        world_from_camera: Mat4,
        convention: PoseConvention,
        near: f32,
        far: f32,
    ) -> Camera {
        Camera { projection: Projection::Intrinsics(intrinsics), near, far, ..Camera::default() }
            .with_pose(world_from_camera, convention)
    }

    /// This camera moved to the camera-to-world pose `world_from_camera`
    /// (scale and shear are ignored: only the position and the directions of
    /// the forward and up axes are used).
    pub fn with_pose(self, world_from_camera: Mat4, convention: PoseConvention) -> Camera {
        let position = world_from_camera.w_axis.truncate();
        let (y, z) = (world_from_camera.y_axis.truncate(), world_from_camera.z_axis.truncate());
        let (forward, up) = match convention {
            PoseConvention::OpenGl => (-z, y),
            PoseConvention::OpenCv => (z, -y),
        };
        Camera { position, look_at: position + forward.normalize_or(-Vec3::Z), up: up.normalize_or(Vec3::Y), ..self }
    }

    /// The camera-to-world pose in `convention`'s axes (the inverse of the
    /// view matrix, with y and z negated for OpenCV).
    pub fn world_from_camera(&self, convention: PoseConvention) -> Mat4 {
        let gl = self.view_matrix().inverse();
        match convention {
            PoseConvention::OpenGl => gl,
            PoseConvention::OpenCv => gl * Mat4::from_scale(Vec3::new(1.0, -1.0, -1.0)),
        }
    }

    /// The intrinsic matrix an image of `width` x `height` pixels sees, with
    /// pixel centres at integer coordinates; `None` for orthographic cameras.
    pub fn intrinsics(&self, width: u32, height: u32) -> Option<Intrinsics> {
        let (w, h) = (width as f32, height as f32);
        match self.projection {
            Projection::Intrinsics(k) => Some(k),
            Projection::Perspective { fov_y } => {
                let fy = h * 0.5 / (fov_y * 0.5).tan();
                Some(Intrinsics { fx: fy, fy, cx: w * 0.5 - 0.5, cy: h * 0.5 - 0.5 })
            }
            Projection::Orthographic { .. } => None,
        }
    }

    /// World -> view (camera looks down -Z, as in three.js).
    pub fn view_matrix(&self) -> Mat4 {
        let forward = self.forward();
        // A look direction parallel to `up` has no defined roll; pick another up.
        let up = if forward.cross(self.up).length_squared() < 1e-12 {
            if forward.z.abs() < 0.9 { Vec3::Z } else { Vec3::X }
        } else {
            self.up
        };
        // Rows are the camera's right, up and back axes (three.js `Matrix4.lookAt`).
        let f = forward;
        let r = f.cross(up).normalize();
        let u = r.cross(f);
        Mat4::from_cols(
            Vec4::new(r.x, u.x, -f.x, 0.0),
            Vec4::new(r.y, u.y, -f.y, 0.0),
            Vec4::new(r.z, u.z, -f.z, 0.0),
            Vec4::new(-r.dot(self.position), -u.dot(self.position), f.dot(self.position), 1.0),
        )
    }

    /// View -> clip with OpenGL's depth range (three.js `makePerspective` /
    /// `makeOrthographic`) for an image of `width` x `height` pixels.
    pub fn projection_matrix(&self, width: u32, height: u32) -> Mat4 {
        let aspect = width as f32 / height.max(1) as f32;
        match self.projection {
            Projection::Intrinsics(k) => {
                // Pixel centre x + 0.5 in the raster is u = x in K's pixels, so
                // x_ndc = 2 (u + 0.5) / W - 1, and y (down in K) flips:
                // y_ndc = 1 - 2 (v + 0.5) / H; view space looks down -z.
                let (w, h) = (width as f32, height as f32);
                let (n, f) = (self.near, self.far);
                Mat4::from_cols(
                    Vec4::new(2.0 * k.fx / w, 0.0, 0.0, 0.0),
                    Vec4::new(0.0, 2.0 * k.fy / h, 0.0, 0.0),
                    Vec4::new(1.0 - 2.0 * (k.cx + 0.5) / w, 2.0 * (k.cy + 0.5) / h - 1.0, -(f + n) / (f - n), -1.0),
                    Vec4::new(0.0, 0.0, -2.0 * f * n / (f - n), 0.0),
                )
            }
            Projection::Perspective { fov_y } => {
                // three.js `makePerspective` with a symmetric frustum.
                let (n, f) = (self.near, self.far);
                let y = 1.0 / (fov_y * 0.5).tan();
                Mat4::from_cols(
                    Vec4::new(y / aspect, 0.0, 0.0, 0.0),
                    Vec4::new(0.0, y, 0.0, 0.0),
                    Vec4::new(0.0, 0.0, -(f + n) / (f - n), -1.0),
                    Vec4::new(0.0, 0.0, -2.0 * f * n / (f - n), 0.0),
                )
            }
            Projection::Orthographic { left, right, top, bottom } => {
                // three.js `makeOrthographic`.
                let (n, f) = (self.near, self.far);
                let (w, h, p) = (1.0 / (right - left), 1.0 / (top - bottom), 1.0 / (f - n));
                Mat4::from_cols(
                    Vec4::new(2.0 * w, 0.0, 0.0, 0.0),
                    Vec4::new(0.0, 2.0 * h, 0.0, 0.0),
                    Vec4::new(0.0, 0.0, -2.0 * p, 0.0),
                    Vec4::new(-(right + left) * w, -(top + bottom) * h, -(f + n) * p, 1.0),
                )
            }
        }
    }

    /// Whether the projection is orthographic (parallel rays).
    pub fn is_orthographic(&self) -> bool {
        matches!(self.projection, Projection::Orthographic { .. })
    }

    /// Unit vector the camera looks along.
    pub fn forward(&self) -> Vec3 {
        let f = (self.look_at - self.position).normalize_or_zero();
        if f == Vec3::ZERO { -Vec3::Z } else { f }
    }
}
