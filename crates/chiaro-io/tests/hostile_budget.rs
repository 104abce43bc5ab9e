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
    // Saturating: VmHWM is read from per-thread counters that may lag, so it can read a few pages lower.
    let grew = peak_rss().saturating_sub(before);
    assert!(grew < 64 << 20, "peak grew by {} MiB", grew >> 20);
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

/// A Radiance file that is only a header declaring `w` x `h`.
fn hdr_header(w: u32, h: u32) -> Vec<u8> {
    format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n").into_bytes()
}

#[test]
fn hdr_environments_are_charged_before_decoding() {
    let dir = std::env::temp_dir().join(format!("chiaro-budget-hdr-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // 16384 x 4096 is within the size limits (2^26 texels) but decodes to
    // 768 MiB of f32 RGB: with 512 MiB it is refused from the header alone.
    let path = dir.join("huge.hdr");
    std::fs::write(&path, hdr_header(16384, 4096)).unwrap();
    let budget = chiaro_io::memory_budget::MemoryBudget::new(512 << 20);
    let before = peak_rss();
    let e = chiaro_io::hdr::read_hdr_within(&path, &budget).unwrap_err().to_string();
    // Saturating: VmHWM is read from per-thread counters that may lag, so it can read a few pages lower.
    let grew = peak_rss().saturating_sub(before);
    assert!(grew < 64 << 20, "peak grew by {} MiB", grew >> 20);
    // 2^26 texels x 12 bytes, a scanline of RGBE and 4 MiB of filtered levels.
    let needed = (1u64 << 26) * 12 + 16384 * 4 + (4 << 20);
    assert_eq!(needed, 809_566_208);
    assert_eq!(
        e,
        format!(
            "{}: the 16384x4096 environment map needs 772.1 MiB, which passes the memory budget of 512.0 MiB by 260.1 MiB (--max-memory raises it)",
            path.display()
        )
    );
    // The same from a scene file, located at its environment.source.
    let text = "[environment]\nsource = \"huge.hdr\"\n";
    let options = LoadOptions { max_memory: 512 << 20, ..Default::default() };
    let Err(e) = chiaro_io::parse_scene_with(text, chiaro_io::SceneFormat::Toml, &dir, "s.toml", &options) else {
        panic!("accepted an environment past the budget");
    };
    let e = e.to_string();
    assert!(e.starts_with("s.toml:2:") && e.contains("environment.source: "), "{e}");
    assert!(e.contains("huge.hdr: the 16384x4096 environment map needs 772.1 MiB"), "{e}");
    // Within a budget that holds it, the header alone is refused as truncated.
    let e = chiaro_io::hdr::read_hdr(&path).unwrap_err().to_string();
    assert!(e.contains("truncated"), "{e}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn the_assets_of_a_scene_share_one_budget() {
    let dir = std::env::temp_dir().join(format!("chiaro-budget-share-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // 20,000 triangles of their own vertices: the load is charged 6.6 MiB
    // (the OBJ's bound), and the mesh kept is 2.1 MiB (60,000 positions and
    // normals, 12 bytes each, uvs of 8, zero where the file has none, and
    // 60,000 indices of 4).
    let mut text = String::new();
    for i in 0..20_000 {
        let x = i as f32;
        text.push_str(&format!("v {x} 0 0\nv {x} 1 0\nv {x} 0 1\n"));
    }
    for i in 0..20_000 {
        text.push_str(&format!("f {} {} {}\n", 3 * i + 1, 3 * i + 2, 3 * i + 3));
    }
    std::fs::write(dir.join("a.obj"), &text).unwrap();
    std::fs::write(dir.join("b.obj"), &text).unwrap();
    let options = LoadOptions { max_memory: 8 << 20, ..Default::default() };
    let kept =
        chiaro_io::memory_budget::asset_bytes(&chiaro_io::mtl::load_obj_asset(&dir.join("a.obj"), &options).unwrap());
    assert_eq!(kept, 60_000 * (12 + 12 + 8 + 4));
    let scene = |files: &[&str]| {
        files
            .iter()
            .map(|f| format!("[[objects]]\ngeometry = {{ type = \"mesh\", path = \"{f}\" }}\n"))
            .collect::<String>()
    };
    // Each alone fits in 8 MiB; together the second finds 8 - 2.1 = 5.9 MiB left.
    for one in ["a.obj", "b.obj"] {
        assert!(
            chiaro_io::parse_scene_with(&scene(&[one]), chiaro_io::SceneFormat::Toml, &dir, "s.toml", &options).is_ok()
        );
    }
    let Err(e) = chiaro_io::parse_scene_with(
        &scene(&["a.obj", "b.obj"]),
        chiaro_io::SceneFormat::Toml,
        &dir,
        "s.toml",
        &options,
    ) else {
        panic!("two assets past the budget together were accepted");
    };
    let e = e.to_string();
    assert!(e.starts_with("s.toml:4:") && e.contains("objects[1] ('object1').geometry: "), "{e}");
    assert!(e.contains("the OBJ's 20000 triangles needs 6.6 MiB, which passes the memory budget of 5.9 MiB"), "{e}");
    assert!(e.contains("(the scene's other files already hold 2.1 MiB of --max-memory 8.0 MiB)"), "{e}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_render_charges_the_loaded_scene_and_its_frame_together() {
    let dir = std::env::temp_dir().join(format!("chiaro-budget-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    chiaro_io::image::write_png_rgba8(&dir.join("t.png"), 512, 512, &vec![200; 512 * 512 * 4]).unwrap();
    let text = "[renderer]\nwidth = 64\nheight = 64\n[materials.tex]\ntype = \"lambert\"\nmap = \"t.png\"\nnormal_map = \"t.png\"\n\n[[objects]]\ngeometry = { type = \"box\" }\nmaterial = \"tex\"\n";
    let scene = chiaro_io::parse_scene(text, chiaro_io::SceneFormat::Toml, &dir, "s.toml").unwrap();
    // Colour (sRGB) and normal (linear) maps of one file are two textures:
    // 512² texels of f32 RGBA with mips (21 bytes a texel) each.
    assert_eq!(chiaro_io::memory_budget::texture_bytes(&scene), 2 * 512 * 512 * 21);
    let passes = chiaro::PassSet::default();
    let e = chiaro_io::memory_budget::charge_render(&scene, &passes, 8 << 20).unwrap_err();
    assert!(e.starts_with("the loaded scene ("), "{e}");
    assert!(e.contains(" of meshes, 10.5 MiB of textures, 0 B of environment) needs 10.5 MiB"), "{e}");
    assert!(e.contains("passes the memory budget of 8.0 MiB by 2.5 MiB"), "{e}");
    // With room for the scene, the frame is charged on top of it.
    let scene_bytes = chiaro_io::memory_budget::scene_bytes(&scene);
    let frame = chiaro_io::memory_budget::frame_bytes(&scene, &passes);
    let e = chiaro_io::memory_budget::charge_render(&scene, &passes, scene_bytes + frame - 1).unwrap_err();
    assert!(e.starts_with("a 64x64 frame with its passes and shadow maps needs"), "{e}");
    assert!(chiaro_io::memory_budget::charge_render(&scene, &passes, scene_bytes + frame).is_ok());
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn vsm_blur_samples_past_the_cap_are_refused_by_line() {
    // The VSM blur's cost grows with blur_samples: scene files cap it at 64
    // (three.js's blurSamples is a loop count too) and say where.
    let text = "[renderer.shadow_map]\nenabled = true\ntype = \"vsm\"\n\n[[lights]]\ntype = \"spot\"\ncast_shadow = true\nshadow = { blur_samples = 65 }\n";
    let Err(e) = chiaro_io::parse_scene(text, chiaro_io::SceneFormat::Toml, Path::new("."), "s.toml") else {
        panic!("accepted 65 blur samples");
    };
    let e = e.to_string();
    assert!(e.starts_with("s.toml:8:") && e.contains("blur_samples") && e.contains("1..=64"), "{e}");
    assert!(
        chiaro_io::parse_scene(&text.replace("65", "64"), chiaro_io::SceneFormat::Toml, Path::new("."), "s.toml")
            .is_ok()
    );
}
