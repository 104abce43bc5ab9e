//! Triangle meshes in object space: the geometry every pipeline stage consumes.

use glam::{Vec2, Vec3, Vec4};

/// An indexed triangle mesh. Triangles are counter-clockwise when seen from
/// their front side (three.js / OpenGL convention).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Object-space vertex positions; every other per-vertex list matches its length.
    pub positions: Vec<Vec3>,
    /// Unit vertex normals, one per position.
    pub normals: Vec<Vec3>,
    /// First uv set, one per position; (0,0) is the image's bottom-left.
    pub uvs: Vec<Vec2>,
    /// Optional second uv set (glTF `TEXCOORD_1`), one per position, read by
    /// maps whose channel is 1 (the AO map); empty = none (the first set is used).
    pub uvs1: Vec<Vec2>,
    /// Three indices per triangle.
    pub indices: Vec<u32>,
    /// Optional linear RGBA vertex colours (glTF `COLOR_0`), one per position,
    /// multiplied with the material's base colour; empty = none.
    pub colors: Vec<Vec4>,
    /// Unit tangents (the direction of increasing u), one per position, with
    /// the bitangent's handedness in w: B = w * cross(N, T) (glTF / MikkTSpace).
    /// Empty = the mesh has none (see [`crate::tangent`]).
    pub tangents: Vec<Vec4>,
}

impl Mesh {
    /// Number of triangles: `indices.len() / 3`.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Number of vertices: `positions.len()`.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Whether every vertex has a tangent.
    pub fn has_tangents(&self) -> bool {
        !self.tangents.is_empty() && self.tangents.len() == self.positions.len()
    }

    /// Whether every vertex has a uv.
    pub fn has_uvs(&self) -> bool {
        !self.uvs.is_empty() && self.uvs.len() == self.positions.len()
    }
}
