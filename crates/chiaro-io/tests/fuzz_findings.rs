//! What the fuzzers found (fuzz/regressions/), each refused with a message
//! naming the cause, through the real loaders (the replay test only checks
//! that nothing panics).

use std::path::{Path, PathBuf};

use chiaro_io::gltf::LoadOptions;

fn regression(target: &str, name: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions").join(target).join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Writes the fuzz input's OBJ (before the first NUL) and MTL (after) as
/// `in.obj` and `in.mtl` in a fresh folder, as the fuzz entry does.
fn obj_and_mtl(name: &str, input: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chiaro-fuzz-findings-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (obj, mtl) = match input.iter().position(|&b| b == 0) {
        Some(i) => (&input[..i], &input[i + 1..]),
        None => (input, &[][..]),
    };
    std::fs::write(dir.join("in.obj"), obj).unwrap();
    std::fs::write(dir.join("in.mtl"), mtl).unwrap();
    dir.join("in.obj")
}

#[test]
fn an_mtl_colour_with_two_numbers_is_refused_by_line() {
    // tobj 4.0's parse_float3 unwrapped a two-element array ("Ks 0.1 0.1").
    let path = obj_and_mtl("ka", &regression("obj_mtl", "mtl-short-ka"));
    let e = chiaro_io::mtl::load_obj_asset(&path, &LoadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("in.mtl: not a usable MTL file: line 11: Ks needs three numbers (r g b), found 2"), "{e}");
    // The render target's copy is the same file behind the format byte.
    let render = regression("render", "obj-mtl-short-ka");
    assert_eq!(render[0], 1, "1 = OBJ in the render entry");
    let path = obj_and_mtl("ka-render", &render[1..]);
    let e = chiaro_io::mtl::load_obj_asset(&path, &LoadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("needs three numbers (r g b)"), "{e}");
}

#[test]
fn a_face_with_one_corner_is_refused_by_line() {
    // "f 1/1": tobj passed a one-corner face on as a partial triangle, and
    // MikkTSpace indexed far past the mesh.
    let path = obj_and_mtl("face", &regression("obj_mtl", "one-corner-face"));
    let e = chiaro_io::mtl::load_obj_asset(&path, &LoadOptions::default()).unwrap_err().to_string();
    assert!(e.ends_with("in.obj: line 16: a face needs at least three corners; this one has 1"), "{e}");
    // The library refuses such a mesh before MikkTSpace too.
    let mesh = chiaro::Mesh {
        positions: vec![glam::Vec3::ZERO, glam::Vec3::X, glam::Vec3::Y],
        normals: vec![glam::Vec3::Z; 3],
        uvs: vec![glam::Vec2::ZERO, glam::Vec2::X, glam::Vec2::Y],
        indices: vec![0, 1, 2, 0],
        ..Default::default()
    };
    let e = chiaro::tangent::with_mikktspace(&mesh).unwrap_err().to_string();
    assert_eq!(e, "the mesh's 4 indices are not whole triangles of its 3 vertices");
}

#[test]
fn a_key_spelled_like_the_panic_message_is_an_unknown_key() {
    // The fuzzer learned the panic guard's message and put it in a key: the
    // first fuzz entry matched messages and took it for a panic. It is an
    // ordinary unknown key; the entries now count caught panics instead.
    let text = String::from_utf8(regression("scene_json", "key-names-the-guard-message")).unwrap();
    let e =
        chiaro_io::parse_scene(&text, chiaro_io::SceneFormat::Json, Path::new("."), "s.json").unwrap_err().to_string();
    assert!(e.starts_with("s.json:5:") && e.contains("unknown field"), "{e}");
    assert!(chiaro_io::fuzz_entry::scene(text.as_bytes(), chiaro_io::SceneFormat::Json).is_err());
}

#[test]
fn a_mesh_of_only_degenerate_triangles_gets_no_mikktspace_tangents() {
    // "f 6/1/1 6/3/2 2/2/2": two corners at one position, different uvs and
    // normals. mikktspace 0.3 segfaulted on a mesh with no other triangle.
    let input = regression("render", "obj-partial-face-tangents");
    let path = obj_and_mtl("degenerate", &input[1..]);
    // The OBJ loads (that part without tangents, so the derivative frame) instead of crashing.
    let asset = chiaro_io::mtl::load_obj_asset(&path, &LoadOptions::default()).unwrap();
    assert!(asset.parts.iter().any(|p| p.mesh.tangents.is_empty()));
    let (v6, v2, v3) =
        (glam::Vec3::new(1.0, -1.0, 1.0), glam::Vec3::new(1.0, -1.0, -1.0), glam::Vec3::new(1.0, 1.0, -1.0));
    let uv = [glam::Vec2::ZERO, glam::Vec2::ONE, glam::Vec2::X];
    let mesh = |positions: Vec<glam::Vec3>| chiaro::Mesh {
        normals: vec![glam::Vec3::Z; positions.len()],
        uvs: (0..positions.len()).map(|i| uv[i % 3]).collect(),
        indices: (0..positions.len() as u32).collect(),
        positions,
        ..Default::default()
    };
    let e = chiaro::tangent::with_mikktspace(&mesh(vec![v6, v6, v2])).unwrap_err();
    assert_eq!(e, chiaro::tangent::TangentError::Failed);
    assert_eq!(e.to_string(), "MikkTSpace could not build tangents (degenerate mesh)");
    // One good triangle beside it is enough for MikkTSpace.
    assert!(chiaro::tangent::with_mikktspace(&mesh(vec![v6, v6, v2, v3, v6, v2])).is_ok());
}
