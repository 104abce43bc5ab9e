//! A bounds-checked accessor reader: every component type, normalized
//! integers (glTF 2.0 §3.11 decoding), byte strides and sparse substitution.
//! Every range is checked against its buffer view before a byte is read, so a
//! malformed file is an error, never a panic.

use gltf::accessor::{DataType, Dimensions};

use super::buffers::view_bytes;
use crate::memory_budget::MemoryBudget;

/// Most elements one accessor may have (bounds memory: 2^26 × 16 floats).
pub const MAX_COUNT: usize = 1 << 26;

fn component_size(t: DataType) -> usize {
    match t {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

fn components(d: Dimensions) -> usize {
    match d {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 | Dimensions::Mat2 => 4,
        Dimensions::Mat3 => 9,
        Dimensions::Mat4 => 16,
    }
}

/// One component at `bytes[at..]` (little endian), decoded to f32.
fn read_component(bytes: &[u8], at: usize, t: DataType, normalized: bool) -> f32 {
    let b = |n: usize| &bytes[at..at + n];
    match t {
        DataType::I8 => {
            let v = b(1)[0] as i8 as f32;
            if normalized { (v / 127.0).max(-1.0) } else { v }
        }
        DataType::U8 => {
            let v = b(1)[0] as f32;
            if normalized { v / 255.0 } else { v }
        }
        DataType::I16 => {
            let v = i16::from_le_bytes([b(2)[0], b(2)[1]]) as f32;
            if normalized { (v / 32767.0).max(-1.0) } else { v }
        }
        DataType::U16 => {
            let v = u16::from_le_bytes([b(2)[0], b(2)[1]]) as f32;
            if normalized { v / 65535.0 } else { v }
        }
        DataType::U32 => {
            let s = b(4);
            let v = u32::from_le_bytes([s[0], s[1], s[2], s[3]]);
            if normalized { v as f32 / u32::MAX as f32 } else { v as f32 }
        }
        DataType::F32 => {
            let s = b(4);
            f32::from_le_bytes([s[0], s[1], s[2], s[3]])
        }
    }
}

fn read_index(bytes: &[u8], at: usize, t: DataType) -> u32 {
    match t {
        DataType::U8 => bytes[at] as u32,
        DataType::U16 => u16::from_le_bytes([bytes[at], bytes[at + 1]]) as u32,
        _ => u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]),
    }
}

/// Checks that `count` elements of `elem` bytes at `offset` with `stride`
/// fit in `len` bytes.
fn check_range(what: &str, offset: usize, stride: usize, elem: usize, count: usize, len: usize) -> Result<(), String> {
    if count == 0 {
        return Ok(());
    }
    let end = stride
        .checked_mul(count - 1)
        .and_then(|v| v.checked_add(offset))
        .and_then(|v| v.checked_add(elem))
        .ok_or_else(|| format!("{what}: range overflows"))?;
    if end > len {
        return Err(format!(
            "{what}: {count} elements of {elem} bytes (stride {stride}) from byte {offset} need {end} bytes, but its buffer view has {len}"
        ));
    }
    Ok(())
}

/// Reads an accessor as `count × N` floats. `N` must be its component count.
/// The array's bytes (and a copy's) are charged to `budget` before it is allocated (a sparse
/// accessor of 2^26 elements needs no data in the file).
pub fn read_f32<const N: usize>(
    accessor: &gltf::Accessor,
    buffers: &[Vec<u8>],
    budget: &MemoryBudget,
) -> Result<Vec<[f32; N]>, String> {
    let name = format!("accessors[{}]", accessor.index());
    let n = components(accessor.dimensions());
    if n != N {
        return Err(format!("{name}: has {n} components where {N} are expected"));
    }
    let count = accessor.count();
    if count > MAX_COUNT {
        return Err(format!("{name}: count {count} exceeds the limit of {MAX_COUNT}"));
    }
    let t = accessor.data_type();
    let normalized = accessor.normalized();
    let cs = component_size(t);
    let elem = cs * N;
    // Twice: this array and the loader's converted copy of it.
    budget.charge(&format!("{name} ({count} elements of {N} floats)"), 2 * (count * N * 4) as u64)?;
    let mut out = vec![[0.0f32; N]; count];
    if let Some(view) = accessor.view() {
        let bytes = view_bytes(&view, buffers).map_err(|e| format!("{name}: {e}"))?;
        let stride = view.stride().unwrap_or(elem);
        if stride < elem {
            return Err(format!("{name}: byteStride {stride} is less than the element size {elem}"));
        }
        check_range(&name, accessor.offset(), stride, elem, count, bytes.len())?;
        for (i, v) in out.iter_mut().enumerate() {
            let base = accessor.offset() + i * stride;
            for (j, c) in v.iter_mut().enumerate() {
                *c = read_component(bytes, base + j * cs, t, normalized);
            }
        }
    }
    if let Some(sparse) = accessor.sparse() {
        let k = sparse.count();
        if k > count {
            return Err(format!("{name}: sparse count {k} exceeds the accessor count {count}"));
        }
        let indices = sparse.indices();
        let it = match indices.index_type() {
            gltf::accessor::sparse::IndexType::U8 => DataType::U8,
            gltf::accessor::sparse::IndexType::U16 => DataType::U16,
            gltf::accessor::sparse::IndexType::U32 => DataType::U32,
        };
        let ibytes = view_bytes(&indices.view(), buffers).map_err(|e| format!("{name}.sparse.indices: {e}"))?;
        let isize = component_size(it);
        check_range(&format!("{name}.sparse.indices"), indices.offset(), isize, isize, k, ibytes.len())?;
        let values = sparse.values();
        let vbytes = view_bytes(&values.view(), buffers).map_err(|e| format!("{name}.sparse.values: {e}"))?;
        check_range(&format!("{name}.sparse.values"), values.offset(), elem, elem, k, vbytes.len())?;
        for s in 0..k {
            let index = read_index(ibytes, indices.offset() + s * isize, it) as usize;
            let slot =
                out.get_mut(index).ok_or_else(|| format!("{name}: sparse index {index} is past count {count}"))?;
            for (j, c) in slot.iter_mut().enumerate() {
                *c = read_component(vbytes, values.offset() + s * elem + j * cs, t, normalized);
            }
        }
    }
    Ok(out)
}

/// [`read_f32`] for a vertex attribute: every value must be finite (NaN or
/// infinite positions hang MikkTSpace, infinite uvs panic it). `semantic`
/// (e.g. "POSITION") names the attribute in the message.
pub fn read_finite<const N: usize>(
    accessor: &gltf::Accessor,
    buffers: &[Vec<u8>],
    semantic: &str,
    budget: &MemoryBudget,
) -> Result<Vec<[f32; N]>, String> {
    let values = read_f32::<N>(accessor, buffers, budget)?;
    if let Some(k) = values.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
        return Err(format!(
            "{semantic} (accessors[{}]) element {k} is {:?}; vertex attributes must be finite",
            accessor.index(),
            values[k]
        ));
    }
    Ok(values)
}

/// Reads an index accessor (unsigned scalar) as u32.
pub fn read_indices(accessor: &gltf::Accessor, buffers: &[Vec<u8>], budget: &MemoryBudget) -> Result<Vec<u32>, String> {
    let name = format!("accessors[{}]", accessor.index());
    if accessor.dimensions() != Dimensions::Scalar
        || !matches!(accessor.data_type(), DataType::U8 | DataType::U16 | DataType::U32)
        || accessor.normalized()
    {
        return Err(format!("{name}: indices must be unsigned integer scalars"));
    }
    // Unsigned integers below 2^24 are exact in f32; read through the same checks.
    let values = read_f32::<1>(accessor, buffers, budget)?;
    budget.charge(&format!("{name} ({} indices)", values.len()), values.len() as u64 * 4)?;
    if accessor.data_type() == DataType::U32 {
        // Re-read exactly: f32 loses precision past 2^24.
        if let Some(view) = accessor.view()
            && accessor.sparse().is_none()
        {
            let bytes = view_bytes(&view, buffers).map_err(|e| format!("{name}: {e}"))?;
            let stride = view.stride().unwrap_or(4);
            return Ok((0..accessor.count())
                .map(|i| read_index(bytes, accessor.offset() + i * stride, DataType::U32))
                .collect());
        }
    }
    Ok(values.into_iter().map(|v| v[0] as u32).collect())
}
