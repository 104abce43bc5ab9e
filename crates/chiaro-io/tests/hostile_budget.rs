//! What a small file can make big is charged to the memory budget before it
//! is allocated: accessors after sparse expansion, decoded textures (from
//! the size their header declares), OBJ meshes. The refusal says what was too
//! big and by how much; nothing near that size is allocated first.

use std::path::Path;

use base64::Engine;
use chiaro_io::gltf::{LoadOptions, load_gltf_slice};
use serde_json::{Value, json};

fn b64(bytes: &[u8]) -> String {
    format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(bytes))
}

fn load(doc: &Value, max_memory: u64) -> Result<chiaro_io::gltf::Asset, String> {
    let options = LoadOptions { max_memory, ..Default::default() };
    load_gltf_slice(doc.to_string().as_bytes(), Path::new("."), Path::new("t.gltf"), &options)
        .map_err(|e| e.to_string())
}

/// Peak resident memory of this process so far, bytes (Linux).
fn peak_rss() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let line = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap();
    line.split_whitespace().nth(1).unwrap().parse::<u64>().unwrap() * 1024
}

#[test]
fn sparse_accessors_are_charged_before_they_are_expanded() {
    // Six accessors of 2^26 VEC3 each, all from one sparse element: 1.6 KB
    // of file that would expand to 4.5 GiB.
    let index = 0u32.to_le_bytes();
    let value: Vec<u8> = [1f32, 2., 3.].iter().flat_map(|v| v.to_le_bytes()).collect();
    let sparse = |_: usize| {
        json!({"componentType": 5126, "count": 1 << 26, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1],
               "sparse": {"count": 1, "indices": {"bufferView": 0, "componentType": 5125},
                          "values": {"bufferView": 1}}})
    };
    let doc = json!({
        "asset": {"version": "2.0"},
        "buffers": [{"uri": b64(&index), "byteLength": 4}, {"uri": b64(&value), "byteLength": 12}],
        "bufferViews": [{"buffer": 0, "byteLength": 4}, {"buffer": 1, "byteLength": 12}],
        "accessors": (0..6).map(sparse).collect::<Vec<_>>(),
        "meshes": (0..6).map(|i| json!({"primitives": [{"attributes": {"POSITION": i}}]})).collect::<Vec<_>>(),
        "nodes": (0..6).map(|i| json!({"mesh": i})).collect::<Vec<_>>(),
        "scenes": [{"nodes": [0, 1, 2, 3, 4, 5]}]
    });
    assert!(doc.to_string().len() < 2000);
    let before = peak_rss();
    let e = load(&doc, 512 << 20).unwrap_err();
    assert!(
        e.contains("meshes[0].primitives[0]: accessors[0] (67108864 elements of 3 floats) needs 1.5 GiB, which passes the memory budget of 512.0 MiB by 1.0 GiB"),
        "{e}"
    );
    assert!(peak_rss() - before < 64 << 20, "peak grew by {} MiB", (peak_rss() - before) >> 20);
}

/// A PNG that is only a header (signature and IHDR) declaring `w` x `h`.
fn png_header(w: u32, h: u32) -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in bytes {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            }
        }
        !c
    }
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend(w.to_be_bytes());
    ihdr.extend(h.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]);
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    out.extend(13u32.to_be_bytes());
    out.extend(&ihdr);
    out.extend(crc32(&ihdr).to_be_bytes());
    out
}

#[test]
fn textures_are_charged_from_their_declared_size_before_decoding() {
    let triangle: Vec<u8> = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.].iter().flat_map(|v| v.to_le_bytes()).collect();
    let images: Vec<Value> = (0..5).map(|_| json!({"uri": b64(&png_header(8192, 8192))})).collect();
    let doc = json!({
        "asset": {"version": "2.0"},
        "buffers": [{"uri": b64(&triangle), "byteLength": 36}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}],
        "images": images,
        "textures": (0..5).map(|i| json!({"source": i})).collect::<Vec<_>>(),
        "materials": (0..5).map(|i| json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": i}}})).collect::<Vec<_>>(),
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}]
    });
    let e = load(&doc, 1 << 30).unwrap_err();
    assert!(
        e.contains("images[0]")
            && e.contains("a 8192x8192 texture needs 1.6 GiB, which passes the memory budget of 1.0 GiB by 576.0 MiB"),
        "{e}"
    );
}

#[test]
fn obj_meshes_are_charged_before_tobj_reads_them() {
    let dir = std::env::temp_dir().join(format!("chiaro-budget-obj-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut text = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    for _ in 0..20_000 {
        text.push_str("f 1 2 3\n");
    }
    let path = dir.join("many.obj");
    std::fs::write(&path, text).unwrap();
    let e = chiaro_io::obj::load_obj_within(&path, 1 << 20).unwrap_err().to_string();
    assert!(
        e.contains("the OBJ's 20000 triangles needs 6.0 MiB, which passes the memory budget of 1.0 MiB by 5.0 MiB"),
        "{e}"
    );
    let options = LoadOptions { max_memory: 1 << 20, ..Default::default() };
    let e = chiaro_io::mtl::load_obj_asset(&path, &options).unwrap_err().to_string();
    assert!(e.contains("the OBJ's 20000 triangles needs"), "{e}");
    assert!(chiaro_io::obj::load_obj(&path).is_ok());
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn scene_file_textures_are_charged_too() {
    let dir = std::env::temp_dir().join(format!("chiaro-budget-scene-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("big.png"), png_header(8192, 8192)).unwrap();
    let text = "[materials.tex]\ntype = \"lambert\"\nmap = \"big.png\"\n\n[[objects]]\ngeometry = { type = \"box\" }\nmaterial = \"tex\"\n";
    let options = LoadOptions { max_memory: 512 << 20, ..Default::default() };
    let Err(e) = chiaro_io::parse_scene_with(text, chiaro_io::SceneFormat::Toml, &dir, "s.toml", &options) else {
        panic!("accepted a texture past the budget");
    };
    let e = e.to_string();
    assert!(
        e.contains("s.toml:3")
            && e.contains("a 8192x8192 texture needs 1.6 GiB, which passes the memory budget of 512.0 MiB"),
        "{e}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}
