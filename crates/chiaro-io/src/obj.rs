//! Wavefront OBJ meshes (via `tobj`): triangulated, one index per vertex,
//! with normals (smooth area-weighted ones made when the file has none),
//! uvs, and MikkTSpace tangents generated at load when there are uvs.

use std::path::Path;

use chiaro::Mesh;
use glam::{Vec2, Vec3};

/// An OBJ file that cannot be used: which file and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {message}")]
pub struct ObjError {
    pub file: String,
    pub message: String,
}

/// Reads every object in an OBJ file into one mesh, ignoring its materials
/// (see [`crate::mtl::load_obj_asset`] for those). `Mesh::uvs` is empty when
/// any part of the file lacks texture coordinates (and then so are tangents).
pub fn load_obj(path: &Path) -> Result<Mesh, ObjError> {
    load_obj_within(path, crate::memory_budget::DEFAULT_MAX_MEMORY)
}

/// [`load_obj`] with the memory the mesh may take (`--max-memory`).
pub fn load_obj_within(path: &Path, max_memory: u64) -> Result<Mesh, ObjError> {
    let file = path.display().to_string();
    crate::panic_guard::guard(|| load_obj_mesh(path, max_memory), |message| ObjError { file, message })
}

fn load_obj_mesh(path: &Path, max_memory: u64) -> Result<Mesh, ObjError> {
    let file = path.display().to_string();
    let error = |message: String| ObjError { file: file.clone(), message };
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    let bytes = crate::input_file::read_regular(path, crate::input_file::MAX_INPUT_BYTES)
        .map_err(|e| error(format!("cannot read OBJ file: {e}")))?;
    let counts = crate::obj_check::check_obj_text(&String::from_utf8_lossy(&bytes)).map_err(error)?;
    crate::memory_budget::MemoryBudget::new(max_memory)
        .charge(&format!("the OBJ's {} triangles", counts.triangles), counts.mesh_bytes())
        .map_err(error)?;
    // Material libraries are not read here (nor their paths followed).
    let (models, _materials) =
        tobj::load_obj_buf(&mut bytes.as_slice(), &options, |_| Err(tobj::LoadError::OpenFileFailed))
            .map_err(|e| error(format!("not a usable OBJ file: {e}")))?;
    let mut mesh = Mesh::default();
    let mut all_uvs = true;
    let mut all_normals = true;
    for model in &models {
        let m = &model.mesh;
        let base = mesh.positions.len() as u32;
        let count = m.positions.len() / 3;
        mesh.positions.extend(m.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
        all_normals &= m.normals.len() == count * 3;
        all_uvs &= m.texcoords.len() == count * 2;
        if m.normals.len() == count * 3 {
            mesh.normals.extend(m.normals.chunks_exact(3).map(|n| Vec3::new(n[0], n[1], n[2]).normalize_or_zero()));
        } else {
            mesh.normals.resize(mesh.positions.len(), Vec3::ZERO);
        }
        if m.texcoords.len() == count * 2 {
            mesh.uvs.extend(m.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], t[1])));
        } else {
            mesh.uvs.resize(mesh.positions.len(), Vec2::ZERO);
        }
        for &i in &m.indices {
            if i as usize >= count {
                return Err(error(format!("object '{}': face index {i} out of range", model.name)));
            }
            mesh.indices.push(base + i);
        }
    }
    if mesh.indices.is_empty() {
        return Err(error("the file has no triangles".to_string()));
    }
    if !all_normals {
        smooth_normals(&mut mesh);
    }
    if !all_uvs {
        mesh.uvs.clear();
        return Ok(mesh);
    }
    Ok(chiaro::tangent::with_mikktspace(&mesh).unwrap_or(mesh))
}

/// Area-weighted vertex normals for vertices whose normal is missing (zero).
pub fn smooth_normals(mesh: &mut Mesh) {
    let mut sum = vec![Vec3::ZERO; mesh.positions.len()];
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| mesh.positions[i as usize]);
        let face = (b - a).cross(c - a);
        for &i in t {
            sum[i as usize] += face;
        }
    }
    for (n, s) in mesh.normals.iter_mut().zip(sum) {
        if *n == Vec3::ZERO {
            *n = s.normalize_or(Vec3::Z);
        }
    }
}

/// Writes a mesh as OBJ text (positions, uvs, normals, faces): for tests and
/// tools that hand meshes to `load_obj` or to other programs.
pub fn obj_text(mesh: &Mesh) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    for p in &mesh.positions {
        let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
    }
    for t in &mesh.uvs {
        let _ = writeln!(s, "vt {} {}", t.x, t.y);
    }
    for n in &mesh.normals {
        let _ = writeln!(s, "vn {} {} {}", n.x, n.y, n.z);
    }
    let uv = mesh.has_uvs();
    for t in mesh.indices.chunks_exact(3) {
        let f = |i: u32| if uv { format!("{0}/{0}/{0}", i + 1) } else { format!("{0}//{0}", i + 1) };
        let _ = writeln!(s, "f {} {} {}", f(t[0]), f(t[1]), f(t[2]));
    }
    s
}
