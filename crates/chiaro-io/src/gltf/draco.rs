//! KHR_draco_mesh_compression: a primitive's attributes and indices decoded
//! from its Draco buffer view (the `draco-core` crate, pure Rust), under the
//! file's memory budget. The extension's `attributes` map glTF semantics to
//! Draco attribute ids; the glTF accessors keep their type, count and
//! `normalized` flag, which say how the decoded values are read
//! (KHR_draco_mesh_compression spec, "Conformance").

use draco_core::{DataType, DecodeLimits, DecoderBuffer, Mesh, MeshDecoder};

use crate::memory_budget::MemoryBudget;

/// A decoded Draco primitive.
pub struct Decoded {
    mesh: Mesh,
    /// glTF semantic name ("POSITION", "TEXCOORD_0", ...) to Draco unique id.
    attributes: AttributeIds,
}

/// glTF semantic names and the Draco unique ids they map to.
pub type AttributeIds = Vec<(String, u32)>;

/// The extension's JSON, if the primitive has it: (bufferView, attributes).
pub fn extension(prim: &gltf::Primitive) -> Result<Option<(usize, AttributeIds)>, String> {
    let Some(ext) = prim.extension_value("KHR_draco_mesh_compression") else { return Ok(None) };
    let what = "extensions.KHR_draco_mesh_compression";
    let view = ext.get("bufferView").and_then(|v| v.as_u64()).ok_or(format!("{what}: has no bufferView"))?;
    let map = ext.get("attributes").and_then(|a| a.as_object()).ok_or(format!("{what}: has no attributes"))?;
    let mut attributes = Vec::new();
    for (name, id) in map {
        let id = id.as_u64().filter(|&i| i <= u32::MAX as u64).ok_or(format!("{what}.attributes.{name}: not an id"))?;
        attributes.push((name.clone(), id as u32));
    }
    Ok(Some((view as usize, attributes)))
}

/// Decodes the primitive's Draco stream; what it decodes is charged to `budget` first.
pub fn decode(
    v: &gltf::buffer::View,
    attributes: AttributeIds,
    buffers: &[Vec<u8>],
    budget: &MemoryBudget,
) -> Result<Decoded, String> {
    let what = "extensions.KHR_draco_mesh_compression";
    let view = v.index();
    let bytes = super::buffers::view_bytes(v, buffers)?;
    // The decoder stops at what the budget has left, so a small stream cannot expand without bound.
    let left = budget.limit().saturating_sub(budget.used());
    let limits = DecodeLimits::default().with_max_decoded_bytes(left).with_max_points(1 << 26).with_max_faces(1 << 26);
    let mut mesh = Mesh::new();
    MeshDecoder::new()
        .decode(&mut DecoderBuffer::new(bytes).with_limits(limits), &mut mesh)
        .map_err(|e| format!("{what}: the Draco stream in bufferViews[{view}] does not decode: {e}"))?;
    let corners = mesh.num_faces() as u64 * 3;
    budget.charge("the decoded Draco mesh", mesh.num_points() as u64 * 64 + corners * 4)?;
    Ok(Decoded { mesh, attributes })
}

/// The largest value of an integer type, for normalized attributes (glTF 2.0 §3.11).
fn integer_max(t: DataType) -> Option<f32> {
    Some(match t {
        DataType::Int8 => 127.0,
        DataType::Uint8 => 255.0,
        DataType::Int16 => 32767.0,
        DataType::Uint16 => 65535.0,
        DataType::Int32 => 2147483647.0,
        DataType::Uint32 => 4294967295.0,
        _ => return None,
    })
}

impl Decoded {
    /// Vertices (Draco points).
    pub fn len(&self) -> usize {
        self.mesh.num_points()
    }

    /// The attribute glTF calls `semantic`, as N floats per vertex, or None
    /// if the stream does not carry it. `normalized` comes from the accessor.
    pub fn read<const N: usize>(&self, semantic: &str, normalized: bool) -> Result<Option<Vec<[f32; N]>>, String> {
        let Some(&(_, id)) = self.attributes.iter().find(|(s, _)| s == semantic) else { return Ok(None) };
        let attr = self.mesh.attribute_by_unique_id(id).ok_or(format!(
            "KHR_draco_mesh_compression: {semantic} names Draco attribute {id}, which the stream lacks"
        ))?;
        if (attr.num_components() as usize) < N {
            return Err(format!(
                "KHR_draco_mesh_compression: {semantic} has {} components in the Draco stream, {N} needed",
                attr.num_components()
            ));
        }
        let n = self.len();
        let raw = attr.read_f32s(n, N);
        let scale = if normalized { integer_max(attr.data_type()).map(|m| 1.0 / m) } else { None };
        let mut out = Vec::with_capacity(n);
        for (k, c) in raw.chunks_exact(N).enumerate() {
            let mut v = [0.0f32; N];
            for (slot, &x) in v.iter_mut().zip(c) {
                // Signed normalized values clamp at -1 (glTF 2.0 §3.11).
                *slot = scale.map_or(x, |s| (x * s).max(-1.0));
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err(format!("{semantic} (Draco) element {k} is {v:?}; vertex attributes must be finite"));
            }
            out.push(v);
        }
        Ok(Some(out))
    }

    /// The triangles' point indices.
    pub fn indices(&self) -> Vec<u32> {
        self.mesh.faces().iter().flat_map(|f| f.map(|p| p.0)).collect()
    }
}
