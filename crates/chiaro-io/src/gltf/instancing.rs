//! EXT_mesh_gpu_instancing: a node drawn once per element of its
//! TRANSLATION / ROTATION / SCALE accessors. Each instance's matrix
//! T · R · S comes before the node's world matrix (world · instance), and
//! every instance shares the node's mesh data (EXT_mesh_gpu_instancing spec).

use glam::{Mat4, Quat, Vec3};

use super::accessor;
use crate::memory_budget::MemoryBudget;

/// The node's instance matrices, or None when it is not instanced.
pub fn matrices(
    node: &gltf::Node,
    doc: &gltf::Document,
    buffers: &[Vec<u8>],
    budget: &MemoryBudget,
) -> Result<Option<Vec<Mat4>>, String> {
    let what = "extensions.EXT_mesh_gpu_instancing";
    let Some(ext) = node.extension_value("EXT_mesh_gpu_instancing") else { return Ok(None) };
    let attributes = ext.get("attributes").and_then(|a| a.as_object()).ok_or(format!("{what}: has no attributes"))?;
    let accessor = |name: &str| -> Result<Option<gltf::Accessor>, String> {
        let Some(v) = attributes.get(name) else { return Ok(None) };
        let i = v.as_u64().ok_or(format!("{what}.attributes.{name}: not an accessor index"))? as usize;
        doc.accessors().nth(i).map(Some).ok_or(format!(
            "{what}.attributes.{name}: accessor {i} does not exist (the file has {})",
            doc.accessors().len()
        ))
    };
    let read3 = |name: &str| -> Result<Option<Vec<[f32; 3]>>, String> {
        accessor(name)?.map(|a| accessor::read_finite::<3>(&a, buffers, name, budget)).transpose()
    };
    let translation = read3("TRANSLATION")?;
    let scale = read3("SCALE")?;
    let rotation =
        accessor("ROTATION")?.map(|a| accessor::read_finite::<4>(&a, buffers, "ROTATION", budget)).transpose()?;
    let counts = [translation.as_ref().map(Vec::len), rotation.as_ref().map(Vec::len), scale.as_ref().map(Vec::len)];
    let count =
        counts.iter().flatten().copied().max().ok_or(format!("{what}: names no TRANSLATION, ROTATION or SCALE"))?;
    if counts.iter().flatten().any(|&c| c != count) {
        let [t, r, s] = counts.map(|c| c.map_or("none".to_string(), |c| c.to_string()));
        return Err(format!("{what}: the attributes differ in count (TRANSLATION {t}, ROTATION {r}, SCALE {s})"));
    }
    Ok(Some(
        (0..count)
            .map(|i| {
                let t = translation.as_ref().map_or(Vec3::ZERO, |v| Vec3::from_array(v[i]));
                let r = rotation.as_ref().map_or(Quat::IDENTITY, |v| Quat::from_array(v[i]));
                let r = if r.length_squared() > 0.0 { r.normalize() } else { Quat::IDENTITY };
                let s = scale.as_ref().map_or(Vec3::ONE, |v| Vec3::from_array(v[i]));
                Mat4::from_scale_rotation_translation(s, r, t)
            })
            .collect(),
    ))
}

/// An instance as a scene object: the shared mesh with `matrix` as its
/// transform (position, XYZ Euler rotation, scale), or, where that cannot
/// express `matrix` (a shear), a copy of the mesh placed by it.
pub fn object_transform(
    mesh: &std::sync::Arc<chiaro::Mesh>,
    matrix: Mat4,
) -> (std::sync::Arc<chiaro::Mesh>, chiaro::Transform) {
    let (scale, rotation, position) = matrix.to_scale_rotation_translation();
    let (x, y, z) = rotation.to_euler(glam::EulerRot::XYZ);
    let t = chiaro::Transform { position, rotation: Vec3::new(x, y, z), scale };
    // The translation is the matrix's own column; the linear part must come back to within float rounding.
    let (back, want) = (glam::Mat3::from_mat4(t.matrix()), glam::Mat3::from_mat4(matrix));
    let size = want.to_cols_array().iter().fold(0.0f32, |a, v| a.max(v.abs())).max(1e-30);
    let exact = back.to_cols_array().iter().zip(want.to_cols_array()).all(|(a, b)| (a - b).abs() <= 1e-5 * size)
        && matrix.row(3) == glam::Vec4::W;
    if exact && t.position.is_finite() && t.rotation.is_finite() && t.scale.is_finite() {
        return (mesh.clone(), t);
    }
    (std::sync::Arc::new(placed(mesh, matrix)), chiaro::Transform::default())
}

/// A copy of `mesh` moved by `m`: normals by its inverse transpose, winding
/// reversed where it mirrors.
fn placed(mesh: &chiaro::Mesh, m: Mat4) -> chiaro::Mesh {
    let linear = glam::Mat3::from_mat4(m);
    let normal = linear.inverse().transpose();
    let mirror = linear.determinant() < 0.0;
    let mut out = mesh.clone();
    out.positions.iter_mut().for_each(|p| *p = m.transform_point3(*p));
    out.normals.iter_mut().for_each(|n| *n = (normal * *n).normalize_or(Vec3::Y));
    out.tangents.iter_mut().for_each(|t| {
        let w = if mirror { -t.w } else { t.w };
        *t = (linear * t.truncate()).normalize_or_zero().extend(w);
    });
    if mirror {
        out.indices.chunks_exact_mut(3).for_each(|t| t.swap(1, 2));
    }
    out
}
