//! Geometry stage: vertex transform to clip space, triangle assembly, and clipping
//! in homogeneous space (near/far always, x/y only past a guard band).

use std::borrow::Cow;

use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use rayon::prelude::*;

use crate::scene::{Material, Object, Side};
use crate::tangent::TangentSource;

/// Every object's vertices after the vertex transform, concatenated in scene order.
/// Structure-of-arrays so the shade stage touches only what it reads.
#[derive(Default)]
pub struct VertexBuffer {
    pub clip: Vec<Vec4>,
    pub world: Vec<Vec3>,
    pub normal: Vec<Vec3>,
    pub uv: Vec<Vec2>,
    /// Second uv set, empty when no object has one (else the first set where one lacks it).
    pub uv1: Vec<Vec2>,
    /// Vertex colours, empty when no object has any (else 1 where one lacks them).
    pub color: Vec<Vec4>,
    /// World-space tangents with handedness in w (see [`transform_tangent`]);
    /// w = 0 marks a vertex without one.
    pub tangent: Vec<Vec4>,
}

/// A tangent to world space: the model matrix maps tangent vectors (unlike
/// normals); a mirroring transform (negative determinant) flips handedness.
#[inline]
pub fn transform_tangent(model: Mat3, tangent: Vec4) -> Vec4 {
    let t = (model * tangent.truncate()).normalize_or_zero();
    let w = if model.determinant() < 0.0 { -tangent.w } else { tangent.w };
    t.extend(w)
}

/// One input triangle: its object and three indices into the [`VertexBuffer`].
#[derive(Clone, Copy, Debug)]
pub struct DrawTriangle {
    pub object: u32,
    pub vertices: [u32; 3],
}

/// Transforms every visible object's vertices (world space and clip space) and
/// assembles its triangles, in scene order. Objects are transformed in parallel;
/// the concatenation order is fixed, so the result does not depend on threads.
/// Objects whose material asks for MikkTSpace tangents get them generated here
/// (the prepare step), which may split vertices at uv seams.
pub fn transform_scene(
    objects: &[Object],
    materials: &[Material],
    view_proj: Mat4,
) -> (VertexBuffer, Vec<DrawTriangle>) {
    struct Part {
        clip: Vec<Vec4>,
        world: Vec<Vec3>,
        normal: Vec<Vec3>,
        uv: Vec<Vec2>,
        uv1: Vec<Vec2>,
        color: Vec<Vec4>,
        tangent: Vec<Vec4>,
        indices: Vec<u32>,
    }
    let any_uv1 = objects.iter().any(|o| o.visible && !o.mesh.uvs1.is_empty());
    let any_colors = objects.iter().any(|o| o.visible && !o.mesh.colors.is_empty());
    let parts: Vec<Option<Part>> = objects
        .par_iter()
        .map(|object| {
            if !object.visible {
                return None;
            }
            let mut mesh: Cow<crate::mesh::Mesh> = Cow::Borrowed(&object.mesh);
            let material = materials.get(object.material);
            let wants_mikktspace = material.is_some_and(|m| m.tangents == TangentSource::MikkTSpace);
            // On the uv set the normal map reads.
            let set = material.and_then(|m| m.normal_map.as_ref()).map_or(0, |n| n.channel);
            if wants_mikktspace && let Ok(generated) = crate::tangent::with_mikktspace_on(&mesh, set) {
                mesh = Cow::Owned(generated);
            }
            let model = object.transform.matrix();
            // Normals transform by the inverse transpose of the model matrix.
            let normal_matrix = Mat3::from_mat4(model).inverse().transpose();
            let mvp = view_proj * model;
            let world = mesh.positions.iter().map(|&p| model.transform_point3(p)).collect();
            let clip = mesh.positions.iter().map(|&p| mvp * p.extend(1.0)).collect();
            let normal = mesh.normals.iter().map(|&n| (normal_matrix * n).normalize_or_zero()).collect();
            // Missing uvs read as (0,0) and missing tangents as w = 0 ("none").
            let mut uv = mesh.uvs.clone();
            uv.resize(mesh.positions.len(), Vec2::ZERO);
            let model3 = Mat3::from_mat4(model);
            let mut tangent: Vec<Vec4> = mesh.tangents.iter().map(|&t| transform_tangent(model3, t)).collect();
            tangent.resize(mesh.positions.len(), Vec4::ZERO);
            let uv1 = match (any_uv1, mesh.uvs1.len() == mesh.positions.len()) {
                (false, _) => Vec::new(),
                (true, true) => mesh.uvs1.clone(),
                (true, false) => uv.clone(),
            };
            // Colours from the prepared mesh: MikkTSpace may have split vertices.
            let mut color = Vec::new();
            if any_colors {
                extend_colors(&mut color, &mesh);
            }
            Some(Part { clip, world, normal, uv, uv1, color, tangent, indices: mesh.indices.clone() })
        })
        .collect();

    let mut vb = VertexBuffer::default();
    let mut triangles = Vec::new();
    for (index, part) in parts.into_iter().enumerate() {
        let Some(part) = part else { continue };
        let base = vb.clip.len() as u32;
        vb.clip.extend(part.clip);
        vb.world.extend(part.world);
        vb.normal.extend(part.normal);
        vb.uv.extend(part.uv);
        vb.uv1.extend(part.uv1);
        vb.color.extend(part.color);
        vb.tangent.extend(part.tangent);
        // A mirroring transform (negative determinant) reverses the winding on
        // screen; swapping two indices restores it, as three.js's frontFaceCW does.
        let mirrored = Mat3::from_mat4(objects[index].transform.matrix()).determinant() < 0.0;
        triangles.extend(part.indices.chunks_exact(3).map(|t| DrawTriangle {
            object: index as u32,
            vertices: if mirrored {
                [base + t[0], base + t[2], base + t[1]]
            } else {
                [base + t[0], base + t[1], base + t[2]]
            },
        }));
    }
    (vb, triangles)
}

/// A vertex of a clipped polygon: its clip position and its barycentric
/// coordinates with respect to the original triangle (clipping is linear in
/// clip space, so these locate every attribute exactly).
#[derive(Clone, Copy, Debug)]
pub struct ClipVertex {
    pub clip: Vec4,
    pub bary: Vec3,
}

/// NDC x/y beyond which a triangle is clipped against the sides too; inside it
/// the fixed-point rasterizer handles the overhang (a guard band).
pub const GUARD_BAND: f32 = 8.0;

/// Clip planes as `dot(plane, clip) >= 0`: near, far, then the guard band.
const PLANES: [Vec4; 6] = [
    Vec4::new(0.0, 0.0, 1.0, 1.0),  // z >= -w
    Vec4::new(0.0, 0.0, -1.0, 1.0), // z <= w
    Vec4::new(1.0, 0.0, 0.0, GUARD_BAND),
    Vec4::new(-1.0, 0.0, 0.0, GUARD_BAND),
    Vec4::new(0.0, 1.0, 0.0, GUARD_BAND),
    Vec4::new(0.0, -1.0, 0.0, GUARD_BAND),
];

/// The most vertices a triangle clipped by six planes can have.
pub const MAX_CLIPPED: usize = 9;

/// Clips one triangle against the near and far planes and the guard band
/// (Sutherland-Hodgman in homogeneous space, Blinn & Newell 1978).
/// Returns the polygon's vertex count (0 = fully outside) written to `out`.
pub fn clip_triangle(v: [Vec4; 3], out: &mut [ClipVertex; MAX_CLIPPED + 3]) -> usize {
    let corners = [Vec3::X, Vec3::Y, Vec3::Z];
    // Fast path for the common case, every vertex inside every plane. For finite
    // coordinates `plane · p` is exactly the sum of its two non-zero terms
    // (adding ±0 is exact and 8w is exact), so these are the same tests as
    // below; anything else (a vertex outside a plane, inf, NaN) takes the full path.
    if v.iter().all(|p| {
        let g = GUARD_BAND * p.w;
        p.is_finite()
            && p.z + p.w >= 0.0
            && p.w - p.z >= 0.0
            && p.x + g >= 0.0
            && g - p.x >= 0.0
            && p.y + g >= 0.0
            && g - p.y >= 0.0
    }) {
        for i in 0..3 {
            out[i] = ClipVertex { clip: v[i], bary: corners[i] };
        }
        return 3;
    }
    let mut outside_all = [true; 6];
    let mut inside_all = true;
    for p in &v {
        for (k, plane) in PLANES.iter().enumerate() {
            let d = plane.dot(*p);
            if d >= 0.0 {
                outside_all[k] = false;
            } else {
                inside_all = false;
            }
        }
    }
    if outside_all.iter().any(|&o| o) {
        return 0;
    }
    for i in 0..3 {
        out[i] = ClipVertex { clip: v[i], bary: corners[i] };
    }
    if inside_all {
        return 3;
    }
    let mut scratch = [ClipVertex { clip: Vec4::ZERO, bary: Vec3::ZERO }; MAX_CLIPPED + 3];
    let mut count = 3;
    for plane in &PLANES {
        if count == 0 {
            break;
        }
        let mut n = 0;
        for i in 0..count {
            let a = out[i];
            let b = out[(i + 1) % count];
            let da = plane.dot(a.clip);
            let db = plane.dot(b.clip);
            // A convex polygon gains at most one vertex per plane; the bound only
            // guards against float noise breaking that near the guard-band corners.
            if n + 2 > scratch.len() {
                return 0;
            }
            if da >= 0.0 {
                scratch[n] = a;
                n += 1;
            }
            if (da >= 0.0) != (db >= 0.0) {
                let t = da / (da - db);
                scratch[n] = ClipVertex { clip: a.clip + (b.clip - a.clip) * t, bary: a.bary + (b.bary - a.bary) * t };
                n += 1;
            }
        }
        out[..n].copy_from_slice(&scratch[..n]);
        count = n;
    }
    if count < 3 { 0 } else { count }
}

/// Whether a triangle with this NDC winding is drawn for a material side.
/// Counter-clockwise in NDC (y up) is front-facing, as in OpenGL.
pub fn side_keeps(side: Side, front_facing: bool) -> bool {
    match side {
        Side::Front => front_facing,
        Side::Back => !front_facing,
        Side::Double => true,
    }
}

/// Appends a mesh's vertex colours (or opaque white when it has none).
pub(crate) fn extend_colors(colors: &mut Vec<Vec4>, mesh: &crate::mesh::Mesh) {
    if mesh.colors.len() == mesh.positions.len() {
        colors.extend_from_slice(&mesh.colors);
    } else {
        colors.extend(std::iter::repeat_n(Vec4::ONE, mesh.positions.len()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_inside_is_untouched() {
        let mut out = [ClipVertex { clip: Vec4::ZERO, bary: Vec3::ZERO }; MAX_CLIPPED + 3];
        let tri = [Vec4::new(0.0, 0.0, 0.0, 1.0), Vec4::new(0.5, 0.0, 0.0, 1.0), Vec4::new(0.0, 0.5, 0.0, 1.0)];
        assert_eq!(clip_triangle(tri, &mut out), 3);
    }

    #[test]
    fn near_plane_cut_keeps_attributes_linear_in_clip_space() {
        // One vertex behind the near plane: the polygon becomes a quad whose new
        // vertices lie exactly on z = -w, with barycentrics that reproduce them.
        let tri = [Vec4::new(0.0, 0.0, -2.0, 1.0), Vec4::new(0.5, 0.0, 0.5, 1.0), Vec4::new(0.0, 0.5, 0.5, 1.0)];
        let mut out = [ClipVertex { clip: Vec4::ZERO, bary: Vec3::ZERO }; MAX_CLIPPED + 3];
        let n = clip_triangle(tri, &mut out);
        assert_eq!(n, 4);
        for v in &out[..n] {
            assert!(v.clip.z >= -v.clip.w - 1e-6);
            let rebuilt = tri[0] * v.bary.x + tri[1] * v.bary.y + tri[2] * v.bary.z;
            assert!((rebuilt - v.clip).length() < 1e-5);
            assert!((v.bary.x + v.bary.y + v.bary.z - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn triangle_behind_camera_is_dropped() {
        let tri = [Vec4::new(0.0, 0.0, -2.0, -1.0), Vec4::new(0.5, 0.0, -2.0, -1.0), Vec4::new(0.0, 0.5, -2.0, -1.0)];
        let mut out = [ClipVertex { clip: Vec4::ZERO, bary: Vec3::ZERO }; MAX_CLIPPED + 3];
        assert_eq!(clip_triangle(tri, &mut out), 0);
    }
}
