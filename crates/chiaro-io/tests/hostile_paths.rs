//! Files an asset names stay inside its folder: symbolic links in, out, in
//! chains and through paths longer than PATH_MAX, for glTF URIs and for
//! OBJ/MTL `mtllib` and maps; devices and FIFOs are refused, never read; and
//! no message quotes the bytes of a file it refused.

use std::os::unix::fs::symlink;
use std::path::{Path, PathBuf};

use chiaro_io::gltf::{LoadOptions, load_gltf};
use chiaro_io::mtl::load_obj_asset;

/// What the file outside the folder holds: must never reach a message.
const SECRET: &[u8] = b"SECRET-KEY-0123456789";

fn tmp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chiaro-hostile-paths-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A one-triangle glTF whose buffer is the file at `uri`.
fn gltf_with_buffer(uri: &str) -> String {
    serde_json::json!({
        "asset": {"version": "2.0"},
        "buffers": [{"uri": uri, "byteLength": 36}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}]
    })
    .to_string()
}

fn triangle_bytes() -> Vec<u8> {
    [0f32, 0., 0., 1., 0., 0., 0., 1., 0.].iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// `root/asset/` (the asset's folder) and `root/outside/secret.bin`.
fn layout(name: &str) -> (PathBuf, PathBuf) {
    let root = tmp_dir(name);
    let asset = root.join("asset");
    std::fs::create_dir_all(&asset).unwrap();
    std::fs::create_dir_all(root.join("outside")).unwrap();
    let mut secret = SECRET.to_vec();
    secret.resize(64, b'!');
    std::fs::write(root.join("outside/secret.bin"), secret).unwrap();
    (root, asset)
}

fn load_err(path: &Path) -> String {
    let e = load_gltf(path, &LoadOptions::default()).unwrap_err().to_string();
    assert!(!e.contains("SECRET") && !e.contains("53 45 43"), "a message quotes the file: {e}");
    e
}

#[test]
fn a_link_out_of_the_folder_is_refused() {
    let (_root, asset) = layout("out");
    symlink("../outside/secret.bin", asset.join("data.bin")).unwrap();
    std::fs::write(asset.join("a.gltf"), gltf_with_buffer("data.bin")).unwrap();
    let e = load_err(&asset.join("a.gltf"));
    assert!(e.contains("buffers[0]: URI 'data.bin' resolves outside the asset's folder (through a link)"), "{e}");
    // Allowed explicitly, the same file is read.
    assert!(load_gltf(&asset.join("a.gltf"), &LoadOptions { allow_outside_paths: true, ..Default::default() }).is_ok());
}

#[test]
fn links_that_stay_inside_are_followed() {
    let (_root, asset) = layout("in");
    std::fs::create_dir_all(asset.join("sub/deeper")).unwrap();
    std::fs::write(asset.join("sub/deeper/real.bin"), triangle_bytes()).unwrap();
    // A chain: data.bin -> sub/hop.bin -> deeper/real.bin, and a link to a folder.
    symlink("deeper/real.bin", asset.join("sub/hop.bin")).unwrap();
    symlink("sub/hop.bin", asset.join("data.bin")).unwrap();
    symlink("sub", asset.join("dirlink")).unwrap();
    std::fs::write(asset.join("a.gltf"), gltf_with_buffer("data.bin")).unwrap();
    std::fs::write(asset.join("b.gltf"), gltf_with_buffer("dirlink/deeper/../hop.bin")).unwrap();
    for f in ["a.gltf", "b.gltf"] {
        let a = load_gltf(&asset.join(f), &LoadOptions::default()).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(a.parts[0].mesh.positions.len(), 3, "{f}");
    }
}

#[test]
fn a_chain_that_ends_outside_is_refused() {
    let (_root, asset) = layout("chain");
    std::fs::create_dir_all(asset.join("sub")).unwrap();
    symlink("../../outside/secret.bin", asset.join("sub/last")).unwrap();
    symlink("sub/last", asset.join("first")).unwrap();
    std::fs::write(asset.join("a.gltf"), gltf_with_buffer("first")).unwrap();
    let e = load_err(&asset.join("a.gltf"));
    assert!(e.contains("resolves outside the asset's folder (through a link)"), "{e}");
}

/// Makes `depth` nested folders named `name` under `dir` through directory
/// handles (the full path soon passes PATH_MAX, where `mkdir -p` stops).
fn deep_tree(dir: &Path, name: &str, depth: usize) -> cap_std::fs::Dir {
    let mut d = cap_std::fs::Dir::open_ambient_dir(dir, cap_std::ambient_authority()).unwrap();
    for _ in 0..depth {
        d.create_dir(name).unwrap();
        d = d.open_dir(name).unwrap();
    }
    d
}

#[test]
fn a_link_through_a_path_longer_than_path_max_is_refused() {
    let (_root, asset) = layout("long");
    // asset/a -> 14 folders of 150 bytes; in there b -> 14 more; in there c
    // climbs back out of the asset's folder: 4,200 bytes of real path.
    let seg = "d".repeat(150);
    let chain = |n: usize| vec![seg.as_str(); n].join("/");
    std::fs::create_dir_all(asset.join("t1")).unwrap();
    let inner1 = deep_tree(&asset.join("t1"), &seg, 14);
    symlink(format!("t1/{}", chain(14)), asset.join("a")).unwrap();
    inner1.create_dir("t2").unwrap();
    let inner2 = deep_tree(&asset.join("a").join("t2"), &seg, 14);
    inner1.symlink(format!("t2/{}", chain(14)), "b").unwrap();
    // From a/b: up through 14 + 1 + 14 + 1 folders to the asset, then one more.
    let up = "../".repeat(14 + 1 + 14 + 1 + 1);
    inner2.symlink(format!("{up}outside/secret.bin"), "c").unwrap();
    std::fs::write(asset.join("a.gltf"), gltf_with_buffer("a/b/c")).unwrap();
    let e = load_err(&asset.join("a.gltf"));
    assert!(e.contains("URI 'a/b/c'") && e.contains("outside the asset's folder"), "{e}");
}

#[test]
fn devices_and_fifos_are_refused_without_reading() {
    let (_root, asset) = layout("dev");
    let fifo = asset.join("pipe.bin");
    let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    std::fs::write(asset.join("fifo.gltf"), gltf_with_buffer("pipe.bin")).unwrap();
    let e = load_err(&asset.join("fifo.gltf"));
    assert!(e.contains("pipe.bin: it is not a regular file"), "{e}");
    std::fs::write(asset.join("zero.gltf"), gltf_with_buffer("/dev/zero")).unwrap();
    let e = load_gltf(&asset.join("zero.gltf"), &LoadOptions { allow_outside_paths: true, ..Default::default() })
        .unwrap_err()
        .to_string();
    assert!(e.contains("/dev/zero: it is not a regular file"), "{e}");
    let e = load_gltf(Path::new("/dev/zero"), &LoadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("not a regular file"), "{e}");
}

const OBJ: &str = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl a\nf 1/1 2/2 3/3\n";

#[test]
fn mtl_files_and_maps_follow_the_same_rule() {
    let (_root, asset) = layout("mtl");
    std::fs::write(asset.join("m.obj"), OBJ).unwrap();
    // A map through a link out of the folder.
    symlink("../outside/secret.bin", asset.join("tex.png")).unwrap();
    std::fs::write(asset.join("m.mtl"), "newmtl a\nmap_Kd tex.png\n").unwrap();
    let e = load_obj_asset(&asset.join("m.obj"), &LoadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("line 2: map_Kd") && e.contains("resolves outside the asset's folder (through a link)"), "{e}");
    assert!(!e.contains("SECRET"), "{e}");
    // Allowed, it is read, and the message does not quote its bytes.
    let e = load_obj_asset(&asset.join("m.obj"), &LoadOptions { allow_outside_paths: true, ..Default::default() })
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a PNG or JPEG file") && !e.contains("SECRET") && !e.contains("53 45"), "{e}");
    // The MTL itself through a link out.
    std::fs::remove_file(asset.join("m.mtl")).unwrap();
    symlink("../outside/secret.bin", asset.join("m.mtl")).unwrap();
    let e = load_obj_asset(&asset.join("m.obj"), &LoadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("line 1: mtllib") && e.contains("through a link"), "{e}");
}

#[test]
fn mtllib_naming_a_device_is_refused_not_missing() {
    let (_root, asset) = layout("mtldev");
    std::fs::write(asset.join("m.obj"), OBJ.replace("m.mtl", "/dev/zero")).unwrap();
    let e = load_obj_asset(&asset.join("m.obj"), &LoadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("mtllib: path '/dev/zero' is an absolute path"), "{e}");
    let e = load_obj_asset(&asset.join("m.obj"), &LoadOptions { allow_outside_paths: true, ..Default::default() })
        .unwrap_err()
        .to_string();
    assert!(e.contains("/dev/zero: it is not a regular file"), "{e}");
    // A missing one stays a warning.
    std::fs::write(asset.join("m.obj"), OBJ.replace("m.mtl", "none.mtl")).unwrap();
    let a = load_obj_asset(&asset.join("m.obj"), &LoadOptions::default()).unwrap();
    assert!(a.warnings.iter().any(|w| w.contains("none.mtl") && w.contains("not found")), "{:?}", a.warnings);
}

#[test]
fn obj_lines_with_non_finite_numbers_or_bad_indices_are_named() {
    let dir = tmp_dir("objlines");
    let cases = [
        ("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "line 2: v has the non-finite value nan"),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt inf 0\nvt 0 1\nf 1/1 2/2 3/3\n",
            "line 5: vt has the non-finite value inf",
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//2\n",
            "line 5: face refers to normal 2, but the file has 1 normals",
        ),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let path = dir.join(format!("{i}.obj"));
        std::fs::write(&path, text).unwrap();
        let e = load_obj_asset(&path, &LoadOptions::default()).unwrap_err().to_string();
        assert!(e.contains(want), "{e}");
        let e = chiaro_io::obj::load_obj(&path).unwrap_err().to_string();
        assert!(e.contains(want), "{e}");
    }
}

fn obj_err(path: &Path) -> String {
    let e = load_obj_asset(path, &LoadOptions::default()).unwrap_err().to_string();
    assert!(!e.contains("SECRET") && !e.contains("53 45 43"), "a message quotes the file: {e}");
    e
}

#[test]
fn mtl_maps_and_libraries_through_chains_and_long_paths() {
    let (_root, asset) = layout("mtlchain");
    std::fs::create_dir_all(asset.join("sub/deeper")).unwrap();
    std::fs::write(asset.join("m.obj"), OBJ).unwrap();
    // Inside: tex.png -> sub/hop.png -> deeper/real.png, a real 2x2 PNG, and
    // the MTL itself through a link to a folder: both are followed.
    chiaro_io::image::write_png_rgba8(&asset.join("sub/deeper/real.png"), 2, 2, &[255; 16]).unwrap();
    symlink("deeper/real.png", asset.join("sub/hop.png")).unwrap();
    symlink("sub/hop.png", asset.join("tex.png")).unwrap();
    std::fs::write(asset.join("sub/real.mtl"), "newmtl a\nmap_Kd tex.png\n").unwrap();
    symlink("sub", asset.join("lib")).unwrap();
    std::fs::write(asset.join("in.obj"), OBJ.replace("m.mtl", "lib/real.mtl")).unwrap();
    // The MTL in sub/ names tex.png relative to itself: sub/tex.png -> hop.png.
    symlink("hop.png", asset.join("sub/tex.png")).unwrap();
    let a = load_obj_asset(&asset.join("in.obj"), &LoadOptions::default()).unwrap();
    let map = a.materials[0].map.as_ref().expect("the map through the chain is loaded");
    assert_eq!((map.texture.width(), map.texture.height()), (2, 2));

    // A chain that ends outside, for a map: first -> sub/last -> ../../outside.
    symlink("../../outside/secret.bin", asset.join("sub/last")).unwrap();
    symlink("sub/last", asset.join("first")).unwrap();
    std::fs::write(asset.join("m.mtl"), "newmtl a\nmap_Kd first\n").unwrap();
    let e = obj_err(&asset.join("m.obj"));
    assert!(e.contains("line 2: map_Kd") && e.contains("resolves outside the asset's folder (through a link)"), "{e}");

    // The same chain for the library itself.
    std::fs::write(asset.join("lib.obj"), OBJ.replace("m.mtl", "first")).unwrap();
    let e = obj_err(&asset.join("lib.obj"));
    assert!(e.contains("line 1: mtllib") && e.contains("through a link"), "{e}");

    // A map through more than 4,096 bytes of real path that climbs out.
    let seg = "e".repeat(150);
    let chain = |n: usize| vec![seg.as_str(); n].join("/");
    std::fs::create_dir_all(asset.join("t1")).unwrap();
    let inner1 = deep_tree(&asset.join("t1"), &seg, 14);
    symlink(format!("t1/{}", chain(14)), asset.join("a")).unwrap();
    inner1.create_dir("t2").unwrap();
    let inner2 = deep_tree(&asset.join("a").join("t2"), &seg, 14);
    inner1.symlink(format!("t2/{}", chain(14)), "b").unwrap();
    let up = "../".repeat(14 + 1 + 14 + 1 + 1);
    inner2.symlink(format!("{up}outside/secret.bin"), "c").unwrap();
    std::fs::write(asset.join("m.mtl"), "newmtl a\nbump a/b/c\n").unwrap();
    let e = obj_err(&asset.join("m.obj"));
    assert!(e.contains("line 2: bump") && e.contains("'a/b/c'") && e.contains("outside the asset's folder"), "{e}");
}
