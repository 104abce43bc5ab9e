//! Tangent frames for normal mapping: where the tangent at a vertex comes from.
//!
//! A tangent-space normal map stores normals in the frame (T, B, N) with T the
//! direction of increasing u, B of increasing v and N the surface normal. Chiaro
//! gets T from, in order of preference (`TangentSource::Auto`):
//! 1. the mesh's own `tangents` (primitives build them analytically, OBJ meshes
//!    get MikkTSpace ones at load);
//! 2. MikkTSpace, generated from positions, normals and uvs (what glTF specifies
//!    and what bakers such as `chiaro bake-normals` write maps for);
//! 3. the per-pixel derivative frame (three.js `getTangentFrame`, Schüler 2013),
//!    which needs no tangents at all; see `shade::normal_map`.

use std::collections::HashMap;

use glam::{Vec3, Vec4};

use crate::mesh::Mesh;

/// Which tangent frame a material's tangent-space normal map is read in
/// (material key `tangents`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "snake_case"))]
pub enum TangentSource {
    /// The mesh's tangents when it has them, else the derivative frame.
    #[default]
    Auto,
    /// The mesh's own tangents (falls back to the derivative frame without them).
    Mesh,
    /// MikkTSpace tangents generated from the mesh at render preparation,
    /// ignoring any the mesh has.
    #[cfg_attr(feature = "serde", serde(rename = "mikktspace", alias = "mikkt_space"))]
    MikkTSpace,
    /// The screen-derivative frame of position and uv, per pixel.
    Derivative,
}

/// Why MikkTSpace tangents could not be generated for a mesh.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TangentError {
    /// The mesh has no uv per vertex (tangents follow increasing u).
    #[error("the mesh has no uvs, so it has no tangent frame")]
    NoUvs,
    /// The mesh has no normal per vertex.
    #[error("the mesh has no normals")]
    NoNormals,
    /// MikkTSpace gave up, e.g. on degenerate triangles.
    #[error("MikkTSpace could not build tangents (degenerate mesh)")]
    Failed,
    /// The index list is not whole triangles of existing vertices (MikkTSpace
    /// reads past the mesh then).
    #[error("the mesh's {indices} indices are not whole triangles of its {vertices} vertices")]
    BadIndices {
        /// Length of the index list.
        indices: usize,
        /// Vertices the mesh has.
        vertices: usize,
    },
    /// MikkTSpace panics on infinite uvs and loops forever on NaN positions.
    #[error("vertex {vertex} has a non-finite {attribute}; tangents need finite positions, normals and uvs")]
    NotFinite {
        /// The attribute, as [`first_non_finite`] names it (`"position"`, `"uv"`, ...).
        attribute: &'static str,
        /// Index of the first such vertex.
        vertex: usize,
    },
}

/// The first vertex whose position, normal, uv, tangent or colour is not
/// finite: (which attribute, vertex index).
pub fn first_non_finite(mesh: &Mesh) -> Option<(&'static str, usize)> {
    fn find<T>(name: &'static str, values: &[T], finite: impl Fn(&T) -> bool) -> Option<(&'static str, usize)> {
        values.iter().position(|v| !finite(v)).map(|i| (name, i))
    }
    find("position", &mesh.positions, |p| p.is_finite())
        .or_else(|| find("normal", &mesh.normals, |n| n.is_finite()))
        .or_else(|| find("uv", &mesh.uvs, |t| t.is_finite()))
        .or_else(|| find("second-set uv", &mesh.uvs1, |t| t.is_finite()))
        .or_else(|| find("tangent", &mesh.tangents, |t| t.is_finite()))
        .or_else(|| find("colour", &mesh.colors, |c| c.is_finite()))
}

/// The mesh seen as MikkTSpace's face/corner callbacks; tangents land per corner.
struct Corners<'a> {
    mesh: &'a Mesh,
    tangents: Vec<[f32; 4]>,
}

impl Corners<'_> {
    #[inline]
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.mesh.indices[face * 3 + vert] as usize
    }
}

impl mikktspace::Geometry for Corners<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.vertex(face, vert)].to_array()
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.normals[self.vertex(face, vert)].to_array()
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.mesh.uvs[self.vertex(face, vert)].to_array()
    }
    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        self.tangents[face * 3 + vert] = tangent;
    }
}

/// Returns `mesh` with MikkTSpace tangents (Mikkelsen 2008, the reference
/// implementation via the `mikktspace` crate). MikkTSpace works per triangle
/// corner; where corners sharing a vertex get different tangents (uv seams,
/// mirrored uvs) the vertex is split, so the result may have more vertices;
/// the second uv set and vertex colours are carried along.
pub fn with_mikktspace(mesh: &Mesh) -> Result<Mesh, TangentError> {
    if !mesh.has_uvs() {
        return Err(TangentError::NoUvs);
    }
    if mesh.normals.len() != mesh.positions.len() {
        return Err(TangentError::NoNormals);
    }
    if let Some((attribute, vertex)) = first_non_finite(mesh) {
        return Err(TangentError::NotFinite { attribute, vertex });
    }
    let vertices = mesh.positions.len();
    if !mesh.indices.len().is_multiple_of(3) || mesh.indices.iter().any(|&i| i as usize >= vertices) {
        return Err(TangentError::BadIndices { indices: mesh.indices.len(), vertices });
    }
    // mikktspace 0.3 reads out of bounds (a segfault, found by fuzzing) when
    // every triangle is degenerate by its own test: two corners at one position.
    let p = |i: u32| mesh.positions[i as usize];
    if mesh.indices.chunks_exact(3).all(|t| p(t[0]) == p(t[1]) || p(t[0]) == p(t[2]) || p(t[1]) == p(t[2])) {
        return Err(TangentError::Failed);
    }
    let mut corners = Corners { mesh, tangents: vec![[0.0; 4]; mesh.indices.len()] };
    if !mikktspace::generate_tangents(&mut corners) {
        return Err(TangentError::Failed);
    }
    let mut out = Mesh { indices: Vec::with_capacity(mesh.indices.len()), ..Mesh::default() };
    let mut seen: HashMap<(u32, [u32; 4]), u32> = HashMap::new();
    for (corner, &v) in mesh.indices.iter().enumerate() {
        let t = corners.tangents[corner];
        let key = (v, t.map(f32::to_bits));
        let index = *seen.entry(key).or_insert_with(|| {
            let i = v as usize;
            out.positions.push(mesh.positions[i]);
            out.normals.push(mesh.normals[i]);
            out.uvs.push(mesh.uvs[i]);
            if let Some(&uv1) = mesh.uvs1.get(i) {
                out.uvs1.push(uv1);
            }
            if let Some(&c) = mesh.colors.get(i) {
                out.colors.push(c);
            }
            out.tangents.push(Vec4::from_array(t));
            out.positions.len() as u32 - 1
        });
        out.indices.push(index);
    }
    Ok(out)
}

/// [`with_mikktspace`] on uv set `set` (0 = `uvs`, 1 = `uvs1`): the frame a
/// normal map reading the second set (glTF `texCoord: 1`) is meant for.
pub fn with_mikktspace_on(mesh: &Mesh, set: u32) -> Result<Mesh, TangentError> {
    if set == 0 {
        return with_mikktspace(mesh);
    }
    if mesh.uvs1.len() != mesh.positions.len() {
        return Err(TangentError::NoUvs);
    }
    // The generator reads `uvs`: swap the sets in, and back out of the result.
    let mut swapped = mesh.clone();
    std::mem::swap(&mut swapped.uvs, &mut swapped.uvs1);
    let mut out = with_mikktspace(&swapped)?;
    std::mem::swap(&mut out.uvs, &mut out.uvs1);
    Ok(out)
}

/// The handedness w for an analytic frame: +1 when B = cross(N, T) points the
/// way v increases (`dp_dv`), -1 when the uv map is mirrored there.
#[inline]
pub fn handedness(normal: Vec3, tangent: Vec3, dp_dv: Vec3) -> f32 {
    if normal.cross(tangent).dot(dp_dv) < 0.0 { -1.0 } else { 1.0 }
}

/// A unit tangent from ∂p/∂u, made orthogonal to the normal (Gram-Schmidt),
/// with its handedness from ∂p/∂v: what MikkTSpace converges to on a smooth
/// parametrised surface.
pub fn analytic_tangent(normal: Vec3, dp_du: Vec3, dp_dv: Vec3) -> Vec4 {
    let t = (dp_du - normal * normal.dot(dp_du)).normalize_or_zero();
    t.extend(handedness(normal, t, dp_dv))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    /// Two quads side by side; the right one's uvs mirror the left's.
    fn mirrored_strip() -> Mesh {
        let xs = [-1.0f32, 0.0, 1.0];
        let us = [0.0f32, 1.0, 0.0];
        let mut mesh = Mesh::default();
        for y in [0.0f32, 1.0] {
            for (x, u) in xs.iter().zip(us) {
                mesh.positions.push(Vec3::new(*x, y, 0.0));
                mesh.normals.push(Vec3::Z);
                mesh.uvs.push(Vec2::new(u, y));
            }
        }
        mesh.indices = vec![0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4];
        mesh
    }

    #[test]
    fn mikktspace_splits_mirrored_seam_and_flips_handedness() {
        let m = with_mikktspace(&mirrored_strip()).unwrap();
        assert_eq!(m.positions.len(), 8, "the two seam vertices are split");
        for (p, t) in m.positions.iter().zip(&m.tangents) {
            // Left half: T = +x, right half: T = -x; B = +y on both, so w flips.
            let left = p.x < 0.0 || (p.x == 0.0 && t.x > 0.0);
            let expect = if left { Vec4::new(1.0, 0.0, 0.0, 1.0) } else { Vec4::new(-1.0, 0.0, 0.0, -1.0) };
            assert!((*t - expect).length() < 1e-5, "{p} {t}");
        }
    }

    #[test]
    fn mikktspace_on_the_second_set_follows_it() {
        // Set 1 is set 0 turned a quarter: u runs along +y, so T = +y there.
        let mut m = mirrored_strip();
        m.uvs = m.positions.iter().map(|p| Vec2::new(p.x, p.y)).collect();
        m.uvs1 = m.positions.iter().map(|p| Vec2::new(p.y, -p.x)).collect();
        let t0 = with_mikktspace_on(&m, 0).unwrap();
        let t1 = with_mikktspace_on(&m, 1).unwrap();
        assert!(t0.tangents.iter().all(|t| (*t - Vec4::new(1.0, 0.0, 0.0, 1.0)).length() < 1e-5));
        assert!(t1.tangents.iter().all(|t| (*t - Vec4::new(0.0, 1.0, 0.0, 1.0)).length() < 1e-5), "{:?}", t1.tangents);
        // The sets stay where they were.
        assert_eq!(t1.uvs[..], t0.uvs[..]);
        assert_eq!(t1.uvs1[..], t0.uvs1[..]);
        m.uvs1.clear();
        assert_eq!(with_mikktspace_on(&m, 1), Err(TangentError::NoUvs));
    }

    #[test]
    fn mikktspace_needs_uvs() {
        let mut m = mirrored_strip();
        m.uvs.clear();
        assert_eq!(with_mikktspace(&m), Err(TangentError::NoUvs));
    }

    #[test]
    fn analytic_tangent_handedness() {
        let t = analytic_tangent(Vec3::Z, Vec3::X * 2.0, Vec3::Y);
        assert_eq!(t, Vec4::new(1.0, 0.0, 0.0, 1.0));
        let t = analytic_tangent(Vec3::Z, -Vec3::X, Vec3::Y);
        assert_eq!(t, Vec4::new(-1.0, 0.0, 0.0, -1.0));
    }
}
