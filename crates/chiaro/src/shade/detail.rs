//! Surface detail at a pixel: the material's normal map or bump map applied to
//! the interpolated normal. A normal map wins over a bump map, as in three.js.
//!
//! Works on the front side's normal; the caller flips the result for back
//! faces (so a thin sheet's bumps face inwards on its back, for every mode).

use glam::{Mat3, Vec2, Vec3, Vec4};

use crate::interpolate::{Bary, lerp3};
use super::{bump, normal_map};
use crate::geometry::VertexBuffer;
use crate::scene::{Material, Object};
use crate::shade::normal_map::NormalMapType;
use crate::tangent::TangentSource;

/// What the perturbation needs of the pixel, besides the material.
pub struct SurfacePoint<'a> {
    pub bary: &'a Bary,
    pub vertices: [usize; 3],
    pub buffer: &'a VertexBuffer,
    /// Interpolated, normalised, front-side normal.
    pub normal: Vec3,
    pub uv: Vec2,
    pub duv_dx: Vec2,
    pub duv_dy: Vec2,
}

impl SurfacePoint<'_> {
    fn position_derivatives(&self) -> (Vec3, Vec3) {
        let w = &self.buffer.world;
        let [i0, i1, i2] = self.vertices;
        let (_, dx, dy) = self.bary.interpolate([w[i0], w[i1], w[i2]]);
        (dx, dy)
    }

    fn tangent(&self) -> Vec4 {
        let t = &self.buffer.tangent;
        let [i0, i1, i2] = self.vertices;
        let v = [t[i0], t[i1], t[i2]];
        // A triangle with a vertex lacking a tangent has none.
        if v.iter().any(|t| t.w == 0.0) {
            return Vec4::ZERO;
        }
        lerp3(&self.bary.w, v)
    }
}

/// The shading normal after the material's normal or bump map.
pub fn shading_normal(material: &Material, object: &Object, p: &SurfacePoint) -> Vec3 {
    if let Some(map) = &material.normal_map {
        let rgb = map.sample(p.uv, p.duv_dx, p.duv_dy).truncate();
        let decoded = normal_map::decode(rgb);
        return match material.normal_map_type {
            NormalMapType::Object => {
                let normal_matrix = Mat3::from_mat4(object.transform.matrix()).inverse().transpose();
                normal_map::apply_object(normal_matrix, decoded, p.normal)
            }
            NormalMapType::Tangent => match tangent_frame(material, p) {
                Some(frame) => normal_map::apply_tangent(frame, decoded, material.normal_scale),
                None => p.normal,
            },
        };
    }
    if let Some(map) = &material.bump_map {
        let (_, dh_dx, dh_dy) = map.red_with_screen_derivatives(material.bump_filter, p.uv, p.duv_dx, p.duv_dy);
        let (dp_dx, dp_dy) = p.position_derivatives();
        let s = material.bump_scale;
        return bump::perturb(p.normal, dp_dx, dp_dy, s * dh_dx, s * dh_dy);
    }
    p.normal
}

/// The material's tangent frame at the point: the mesh's tangents unless the
/// material asks for the derivative frame, which is also the fallback.
fn tangent_frame(material: &Material, p: &SurfacePoint) -> Option<Mat3> {
    let mesh = match material.tangents {
        TangentSource::Derivative => None,
        _ => normal_map::mesh_frame(p.normal, p.tangent()),
    };
    mesh.or_else(|| {
        let (dp_dx, dp_dy) = p.position_derivatives();
        normal_map::derivative_frame(p.normal, dp_dx, dp_dy, p.duv_dx, p.duv_dy)
    })
}

/// The tangent frame's T and B at the point (the physical material's
/// anisotropy direction lives in it), `None` without a frame.
pub fn tangent_axes(material: &Material, p: &SurfacePoint) -> Option<(Vec3, Vec3)> {
    tangent_frame(material, p).map(|f| (f.x_axis, f.y_axis))
}

/// A second tangent-space normal map on the same frame (the physical
/// material's clear coat normal, three.js `clearcoat_normal_fragment_maps`).
pub fn tangent_map_normal(material: &Material, p: &SurfacePoint, map: &crate::texture::TextureMap, scale: Vec2) -> Vec3 {
    let decoded = normal_map::decode(map.sample(p.uv, p.duv_dx, p.duv_dy).truncate());
    match tangent_frame(material, p) {
        Some(frame) => normal_map::apply_tangent(frame, decoded, scale),
        None => p.normal,
    }
}
