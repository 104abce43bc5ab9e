//! Cameras: view and projection matrices with OpenGL clip conventions (-w <= z <= w).

use glam::{Mat4, Vec3, Vec4};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Vertical field of view in radians; the aspect ratio comes from the image.
    Perspective { fov_y: f32 },
    /// View-space extents of the view volume (three.js `OrthographicCamera`).
    Orthographic { left: f32, right: f32, top: f32, bottom: f32 },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub projection: Projection,
    pub near: f32,
    pub far: f32,
    pub position: Vec3,
    pub look_at: Vec3,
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

    /// View -> clip with OpenGL's depth range (three.js `makePerspective` / `makeOrthographic`).
    pub fn projection_matrix(&self, aspect: f32) -> Mat4 {
        match self.projection {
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

    pub fn is_orthographic(&self) -> bool {
        matches!(self.projection, Projection::Orthographic { .. })
    }

    /// Unit vector the camera looks along.
    pub fn forward(&self) -> Vec3 {
        let f = (self.look_at - self.position).normalize_or_zero();
        if f == Vec3::ZERO { -Vec3::Z } else { f }
    }
}
