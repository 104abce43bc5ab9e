//! Compressed glTF: each Draco (KHR_draco_mesh_compression) and quantized
//! (KHR_mesh_quantization) Khronos sample renders the image its uncompressed
//! original renders, and a required extension Chiaro lacks is named first.
//! Models: tests/data/gltf (Khronos glTF-Sample-Assets, with their licences).

use std::path::{Path, PathBuf};

use chiaro::{PassSet, Renderer};
use chiaro_io::gltf::{LoadOptions, load_gltf, load_gltf_slice};
use chiaro_io::stage::{StageOptions, stage};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gltf").join(rel)
}

/// The model staged (default framing and rig, from the front raised 15°) at 96x72, as sRGB bytes.
fn image(rel: &str) -> Vec<u8> {
    let asset = load_gltf(&data(rel), &LoadOptions::default()).unwrap_or_else(|e| panic!("{rel}: {e}"));
    // An explicit view, so each variant is framed by its own bounds alone.
    let options =
        StageOptions { azimuth: Some(30.0), elevation: Some(20.0), aspect: 96.0 / 72.0, ..Default::default() };
    let mut scene = stage(&asset, &options).scene;
    (scene.renderer.width, scene.renderer.height) = (96, 72);
    let renderer = Renderer::builder().threads(2).build().unwrap();
    renderer.render(&scene, &scene.camera, PassSet::default()).unwrap().srgb8().into_owned()
}

/// (largest channel difference, channels differing by more than 2).
fn compare(a: &[u8], b: &[u8]) -> (u8, usize) {
    assert_eq!(a.len(), b.len());
    let max = a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).max().unwrap();
    (max, a.iter().zip(b).filter(|(x, y)| x.abs_diff(**y) > 2).count())
}

#[test]
fn draco_box_renders_as_the_uncompressed_box() {
    let plain = image("Box/glTF/Box.gltf");
    let draco = image("Box/glTF-Draco/Box.gltf");
    // The box's corners survive Draco's quantization exactly (they are its bounds).
    assert_eq!(compare(&plain, &draco), (0, 0));
    // Something was drawn.
    assert!(plain.chunks(3).filter(|p| p != &[plain[0], plain[1], plain[2]]).count() > 500);
}

#[test]
fn draco_rigged_simple_matches_within_quantization() {
    let plain = image("RiggedSimple/glTF/RiggedSimple.gltf");
    let draco = image("RiggedSimple/glTF-Draco/RiggedSimple.gltf");
    let (max, off) = compare(&plain, &draco);
    // Positions (and, skinned at rest, weights) quantized to 14 bits over the bounds move
    // shading by at most a few 8-bit steps and an edge pixel here and there (one edge
    // pixel changes all its three channels, by up to the full contrast).
    assert!((max <= 40 || off <= 6) && off <= 20, "max difference {max}, {off} channels over 2");
    let a = load_gltf(&data("RiggedSimple/glTF/RiggedSimple.gltf"), &LoadOptions::default()).unwrap();
    let b = load_gltf(&data("RiggedSimple/glTF-Draco/RiggedSimple.gltf"), &LoadOptions::default()).unwrap();
    let tris = |x: &chiaro_io::asset::Asset| x.parts.iter().map(|p| p.mesh.triangle_count()).sum::<usize>();
    assert_eq!(tris(&a), tris(&b));
    let bounds = |x: &chiaro_io::asset::Asset| x.bounds().unwrap();
    let ((lo_a, hi_a), (lo_b, hi_b)) = (bounds(&a), bounds(&b));
    // Draco quantizes positions to at least 11 bits of the bounding box (the encoder's default is 11 or more).
    let tolerance = (hi_a - lo_a).max_element() / 2048.0;
    let off = (lo_a - lo_b).abs().max_element().max((hi_a - hi_b).abs().max_element());
    assert!(off <= tolerance, "bounds moved by {off}, over {tolerance}: {lo_a} {hi_a} vs {lo_b} {hi_b}");
}

#[test]
fn quantized_morph_cube_renders_as_the_float_one() {
    let plain = image("AnimatedMorphCube/glTF-Binary/AnimatedMorphCube.glb");
    let quantized = image("AnimatedMorphCube/glTF-Quantized/AnimatedMorphCube.gltf");
    let (max, off) = compare(&plain, &quantized);
    // Normalized 16-bit positions and 8-bit normals: within a step or two.
    assert!(max <= 3 && off == 0, "max difference {max}, {off} channels over 2");
}

#[test]
fn an_unsupported_required_extension_is_named_first() {
    let doc = r#"{"asset": {"version": "2.0"}, "extensionsUsed": ["EXT_meshopt_compression"],
        "extensionsRequired": ["EXT_meshopt_compression"],
        "accessors": [{"componentType": 5126, "count": 3, "type": "VEC3"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}]}"#;
    let e = load_gltf_slice(doc.as_bytes(), Path::new("."), Path::new("m.gltf"), &LoadOptions::default())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("requires extension EXT_meshopt_compression, which Chiaro does not support"), "{e}");
    assert!(e.contains("KHR_draco_mesh_compression") && !e.contains("Missing"), "{e}");
}

#[test]
fn an_extension_used_but_not_required_is_ignored_with_one_warning() {
    let bytes = std::fs::read(data("Box/glTF/Box.gltf")).unwrap();
    let text = String::from_utf8(bytes).unwrap().replacen('{', r#"{"extensionsUsed": ["EXT_made_up"], "#, 1);
    let a =
        load_gltf_slice(text.as_bytes(), &data("Box/glTF"), Path::new("Box.gltf"), &LoadOptions::default()).unwrap();
    let w: Vec<_> = a.warnings.iter().filter(|w| w.contains("EXT_made_up")).collect();
    assert_eq!(w.len(), 1, "{:?}", a.warnings);
}

#[test]
fn a_corrupt_draco_stream_is_an_error_naming_it() {
    let dir = std::env::temp_dir().join(format!("chiaro-draco-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(data("Box/glTF-Draco/Box.gltf"), dir.join("Box.gltf")).unwrap();
    let mut bin = std::fs::read(data("Box/glTF-Draco/Box.bin")).unwrap();
    // Overwrite the Draco stream past its header with noise.
    for (i, b) in bin.iter_mut().enumerate().skip(12) {
        *b = (i as u8).wrapping_mul(151) ^ 0x5a;
    }
    std::fs::write(dir.join("Box.bin"), &bin).unwrap();
    let e = load_gltf(&dir.join("Box.gltf"), &LoadOptions::default()).err().unwrap().to_string();
    assert!(e.contains("KHR_draco_mesh_compression") && e.contains("does not decode"), "{e}");
    // A budget too small for the decoded mesh refuses it before decoding it whole.
    let small = LoadOptions { max_memory: 2048, ..LoadOptions::default() };
    let e = load_gltf(&data("RiggedSimple/glTF-Draco/RiggedSimple.gltf"), &small).err().unwrap().to_string();
    assert!(e.contains("Draco") || e.contains("memory"), "{e}");
}

/// BoxTextured with its PNG texture re-encoded as lossless WebP, referenced
/// only through EXT_texture_webp (no core `source`), as a .gltf beside a .bin.
fn webp_box(dir: &Path, corrupt: bool) -> PathBuf {
    let glb = std::fs::read(data("BoxTextured/BoxTextured.glb")).unwrap();
    let u32_at = |at: usize| u32::from_le_bytes(glb[at..at + 4].try_into().unwrap()) as usize;
    let json_len = u32_at(12);
    let mut doc: serde_json::Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let bin_at = 20 + json_len;
    let bin = &glb[bin_at + 8..bin_at + 8 + u32_at(bin_at)];
    let view = &doc["bufferViews"][doc["images"][0]["bufferView"].as_u64().unwrap() as usize];
    let (off, len) = (view["byteOffset"].as_u64().unwrap_or(0) as usize, view["byteLength"].as_u64().unwrap() as usize);
    let png = chiaro_io::image::decode_image(&bin[off..off + len], "BoxTextured.png").unwrap();
    let mut webp = Vec::new();
    image_webp::WebPEncoder::new(&mut webp)
        .encode(&png.pixels, png.width, png.height, image_webp::ColorType::Rgba8)
        .unwrap();
    if corrupt {
        let n = webp.len();
        webp.truncate(n / 2);
    }
    std::fs::write(dir.join("tex.webp"), &webp).unwrap();
    std::fs::write(dir.join("box.bin"), bin).unwrap();
    doc["buffers"] = serde_json::json!([{"uri": "box.bin", "byteLength": bin.len()}]);
    doc["images"] = serde_json::json!([{"uri": "tex.webp"}]);
    doc["textures"] = serde_json::json!([{"sampler": 0, "extensions": {"EXT_texture_webp": {"source": 0}}}]);
    doc["extensionsUsed"] = serde_json::json!(["EXT_texture_webp"]);
    doc["extensionsRequired"] = serde_json::json!(["EXT_texture_webp"]);
    let path = dir.join("box.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    path
}

#[test]
fn a_webp_texture_renders_as_the_png_it_was_made_from() {
    let dir = std::env::temp_dir().join(format!("chiaro-webp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = webp_box(&dir, false);
    let png = image("BoxTextured/BoxTextured.glb");
    let webp = image(path.to_str().unwrap());
    // Lossless WebP: the same texels, so the same image.
    assert_eq!(compare(&png, &webp), (0, 0));
    let bad = dir.join("bad");
    std::fs::create_dir_all(&bad).unwrap();
    let e = load_gltf(&webp_box(&bad, true), &LoadOptions::default()).err().unwrap().to_string();
    assert!(e.contains("images[0]") && e.contains("WebP"), "{e}");
}
