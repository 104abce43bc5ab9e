//! Light cameras: where each shadow map looks from, and the mapping between
//! world points and map texels (three.js `DirectionalLightShadow`,
//! `SpotLightShadow`, `PointLightShadow`).

use glam::{Mat4, Vec3, Vec4};

use crate::camera::{Camera, Projection};

/// Texels added around each cube face, rendered with a slightly wider field of
/// view, so bilinear taps at a face's edge read real depth (seamless cubes).
pub const CUBE_BORDER: u32 = 2;

/// The lens of one shadow view (square maps: aspect 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ViewLens {
    Orthographic {
        left: f32,
        right: f32,
        top: f32,
        bottom: f32,
    },
    /// tan of half the field of view, border included.
    Perspective {
        tan_half: f32,
    },
}

/// One rendered depth image of a light: a directional or spot map, or one cube face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowView {
    /// World -> light view space (looking down -Z).
    pub view: Mat4,
    /// View -> clip, OpenGL conventions.
    pub projection: Mat4,
    pub lens: ViewLens,
    pub near: f32,
    pub far: f32,
    /// Texels per side, border included.
    pub size: u32,
    /// Texels of border on each side (cube faces only).
    pub border: u32,
}

impl ShadowView {
    fn new(camera: Camera, lens: ViewLens, size: u32, border: u32) -> ShadowView {
        ShadowView {
            view: camera.view_matrix(),
            projection: camera.projection_matrix(1, 1),
            lens,
            near: camera.near,
            far: camera.far,
            size,
            border,
        }
    }

    /// Orthographic view from `position` towards `target`.
    pub fn orthographic(position: Vec3, target: Vec3, frustum: [f32; 6], size: u32) -> ShadowView {
        let [left, right, top, bottom, near, far] = frustum;
        let camera = Camera {
            projection: Projection::Orthographic { left, right, top, bottom },
            near,
            far,
            position,
            look_at: target,
            up: Vec3::Y,
        };
        ShadowView::new(camera, ViewLens::Orthographic { left, right, top, bottom }, size, 0)
    }

    /// Perspective view with a square field of view `fov` (radians).
    pub fn perspective(position: Vec3, target: Vec3, up: Vec3, fov: f32, near: f32, far: f32, size: u32) -> Self {
        let camera =
            Camera { projection: Projection::Perspective { fov_y: fov }, near, far, position, look_at: target, up };
        ShadowView::new(camera, ViewLens::Perspective { tan_half: (fov * 0.5).tan() }, size, 0)
    }

    /// The six 90° faces of a point light's cube, in GL order +X, −X, +Y, −Y,
    /// +Z, −Z with GL's up vectors, each `size` texels plus the border.
    pub fn cube(position: Vec3, near: f32, far: f32, size: u32) -> [ShadowView; 6] {
        const FACES: [(Vec3, Vec3); 6] = [
            (Vec3::X, Vec3::NEG_Y),
            (Vec3::NEG_X, Vec3::NEG_Y),
            (Vec3::Y, Vec3::Z),
            (Vec3::NEG_Y, Vec3::NEG_Z),
            (Vec3::Z, Vec3::NEG_Y),
            (Vec3::NEG_Z, Vec3::NEG_Y),
        ];
        let total = size + 2 * CUBE_BORDER;
        // The core [-1, 1] of tan covers `size` texels; the border widens it.
        let tan_half = total as f32 / size as f32;
        let fov = 2.0 * tan_half.atan();
        FACES.map(|(dir, up)| {
            let mut v = ShadowView::perspective(position, position + dir, up, fov, near, far, total);
            v.border = CUBE_BORDER;
            v
        })
    }

    pub fn view_proj(&self) -> Mat4 {
        self.projection * self.view
    }

    /// Index of the cube face that sees direction `v` (GL's major-axis rule).
    pub fn cube_face(v: Vec3) -> usize {
        let a = v.abs();
        if a.x >= a.y && a.x >= a.z {
            if v.x >= 0.0 { 0 } else { 1 }
        } else if a.y >= a.z {
            if v.y >= 0.0 { 2 } else { 3 }
        } else if v.z >= 0.0 {
            4
        } else {
            5
        }
    }

    /// A view-space point's continuous texel position (x right, y down, texel
    /// centres at .5) and its depth along the view axis.
    #[inline]
    pub fn to_texel(&self, v: Vec3) -> (f32, f32, f32) {
        let s = self.size as f32;
        let d = -v.z;
        let (nx, ny) = match self.lens {
            ViewLens::Orthographic { left, right, top, bottom } => {
                (2.0 * (v.x - left) / (right - left) - 1.0, 2.0 * (v.y - bottom) / (top - bottom) - 1.0)
            }
            ViewLens::Perspective { tan_half } => (v.x / (d * tan_half), v.y / (d * tan_half)),
        };
        ((nx * 0.5 + 0.5) * s, (0.5 - ny * 0.5) * s, d)
    }

    /// The light ray through texel position (tx, ty) in view space: origin and
    /// direction, scaled so that a point at depth t is origin + t · direction.
    #[inline]
    pub fn texel_ray(&self, tx: f32, ty: f32) -> (Vec3, Vec3) {
        let s = self.size as f32;
        let nx = tx / s * 2.0 - 1.0;
        let ny = 1.0 - ty / s * 2.0;
        match self.lens {
            ViewLens::Orthographic { left, right, top, bottom } => {
                let x = left + (nx * 0.5 + 0.5) * (right - left);
                let y = bottom + (ny * 0.5 + 0.5) * (top - bottom);
                (Vec3::new(x, y, 0.0), Vec3::NEG_Z)
            }
            ViewLens::Perspective { tan_half } => (Vec3::ZERO, Vec3::new(nx * tan_half, ny * tan_half, -1.0)),
        }
    }

    /// World size of one texel at view depth `d`.
    #[inline]
    pub fn texel_world(&self, d: f32) -> f32 {
        match self.lens {
            ViewLens::Orthographic { left, right, .. } => (right - left) / self.size as f32,
            ViewLens::Perspective { tan_half } => 2.0 * d.max(self.near) * tan_half / self.size as f32,
        }
    }

    pub fn is_orthographic(&self) -> bool {
        matches!(self.lens, ViewLens::Orthographic { .. })
    }

    /// World -> view for a point.
    #[inline]
    pub fn to_view(&self, p: Vec3) -> Vec3 {
        (self.view * Vec4::new(p.x, p.y, p.z, 1.0)).truncate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texel_mapping_round_trips_and_matches_the_projection() {
        let views = [
            ShadowView::orthographic(Vec3::new(3.0, 8.0, 2.0), Vec3::ZERO, [-5.0, 5.0, 5.0, -5.0, 0.5, 500.0], 512),
            ShadowView::perspective(Vec3::new(0.0, 6.0, 1.0), Vec3::ZERO, Vec3::Y, 1.0, 0.5, 50.0, 256),
        ];
        for view in views {
            let p = Vec3::new(0.7, 0.2, -0.4);
            let v = view.to_view(p);
            let (tx, ty, d) = view.to_texel(v);
            // Compare with the clip-space projection the depth pass rasterizes with.
            let c = view.view_proj() * p.extend(1.0);
            let (px, py) = ((c.x / c.w * 0.5 + 0.5) * view.size as f32, (0.5 - c.y / c.w * 0.5) * view.size as f32);
            assert!((tx - px).abs() < 1e-3 && (ty - py).abs() < 1e-3, "{tx},{ty} vs {px},{py}");
            let (o, dir) = view.texel_ray(tx, ty);
            assert!((o + dir * d - v).length() < 1e-4);
        }
    }

    #[test]
    fn cube_faces_cover_their_axes() {
        let faces = ShadowView::cube(Vec3::ZERO, 0.5, 100.0, 64);
        let dirs = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];
        for (i, d) in dirs.iter().enumerate() {
            assert_eq!(ShadowView::cube_face(*d), i);
            let (tx, ty, depth) = faces[i].to_texel(faces[i].to_view(*d * 3.0));
            assert!((tx - 34.0).abs() < 1e-3 && (ty - 34.0).abs() < 1e-3 && (depth - 3.0).abs() < 1e-5);
        }
    }
}
