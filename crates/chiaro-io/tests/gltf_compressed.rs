//! Compressed glTF: each Draco (KHR_draco_mesh_compression), quantized
//! (KHR_mesh_quantization) and meshopt (EXT_/KHR_meshopt_compression) Khronos
//! sample renders the image its uncompressed original renders, and a required
//! extension Chiaro lacks is named first. Models: tests/data/gltf (Khronos
//! glTF-Sample-Assets, with their licences; the meshopt variants made by
//! tests/data/make_compressed.sh).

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
    let doc = r#"{"asset": {"version": "2.0"}, "extensionsUsed": ["EXT_lights_image_based"],
        "extensionsRequired": ["EXT_lights_image_based"],
        "accessors": [{"componentType": 5126, "count": 3, "type": "VEC3"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}]}"#;
    let e = load_gltf_slice(doc.as_bytes(), Path::new("."), Path::new("m.gltf"), &LoadOptions::default())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("requires extension EXT_lights_image_based, which Chiaro does not support"), "{e}");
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

/// Every triangle of the asset as its three world positions.
fn triangles(asset: &chiaro_io::asset::Asset) -> Vec<[glam::Vec3; 3]> {
    let mut out = Vec::new();
    for p in &asset.parts {
        for t in p.mesh.indices.chunks_exact(3) {
            out.push([0, 1, 2].map(|k| p.mesh.positions[t[k] as usize]));
        }
    }
    out
}

/// The largest distance from a triangle of `a` to its nearest triangle of
/// `b` (corners matched up to rotation, which keeps the winding).
fn triangle_distance(a: &[[glam::Vec3; 3]], b: &[[glam::Vec3; 3]]) -> f32 {
    a.iter()
        .map(|ta| {
            b.iter()
                .flat_map(|tb| {
                    (0..3).map(move |r| (0..3).map(|k| ta[k].distance(tb[(k + r) % 3])).fold(0.0f32, f32::max))
                })
                .fold(f32::INFINITY, f32::min)
        })
        .fold(0.0, f32::max)
}

#[test]
fn meshopt_boxes_render_and_load_as_the_uncompressed_box() {
    let original = load_gltf(&data("Box/glTF/Box.gltf"), &LoadOptions::default()).unwrap();
    let plain = image("Box/glTF/Box.gltf");
    let (lo, hi) = original.bounds().unwrap();
    for (rel, what) in [
        ("Box/glTF-Meshopt/Box.glb", "EXT_meshopt_compression, 14-bit positions"),
        ("Box/glTF-Meshopt-Exp/Box.glb", "EXT_meshopt_compression, EXPONENTIAL positions, OCTAHEDRAL normals"),
    ] {
        let asset = load_gltf(&data(rel), &LoadOptions::default()).unwrap_or_else(|e| panic!("{rel}: {e}"));
        assert!(asset.warnings.is_empty(), "{rel}: {:?}", asset.warnings);
        let (a, b) = (triangles(&original), triangles(&asset));
        assert_eq!(a.len(), b.len(), "{rel}");
        // gltfpack quantizes positions to 14 bits of the largest extent: half a step at most.
        let step = (hi - lo).max_element() / ((1 << 14) - 1) as f32;
        let d = triangle_distance(&a, &b).max(triangle_distance(&b, &a));
        assert!(d <= step, "{rel} ({what}): triangles moved by {d}, over the quantization step {step}");
        // The box's faces are axis-aligned: 8-bit octahedral normals are exact there.
        let (max, off) = compare(&plain, &image(rel));
        assert!(max <= 2 && off == 0, "{rel} ({what}): max difference {max}, {off} channels over 2");
    }
}

#[test]
fn meshopt_textured_and_coloured_models_render_as_their_originals() {
    // KHR_meshopt_compression (vertex codec v1): OCTAHEDRAL normals, 12-bit uvs dequantized by
    // KHR_texture_transform, and (VertexColorTest) COLOR_0 through the COLOR filter.
    for (plain, packed) in [
        ("BoxTextured/BoxTextured.glb", "BoxTextured/glTF-Meshopt/BoxTextured.glb"),
        ("VertexColorTest/VertexColorTest.glb", "VertexColorTest/glTF-Meshopt/VertexColorTest.glb"),
    ] {
        let (a, b) = (image(plain), image(packed));
        assert!(a.chunks(3).filter(|p| p != &[a[0], a[1], a[2]]).count() > 500, "{plain}: nothing drawn");
        // 12-bit uvs move a lookup by under 1/4096 of the texture: where that crosses a texel
        // edge (the textures here are magnified, sharp-edged) one pixel takes the neighbouring
        // texel. So: a few isolated pixels (under 0.5% of channels), and the same image on average.
        let (_, off) = compare(&a, &b);
        let mean = a.iter().zip(&b).map(|(x, y)| x.abs_diff(*y) as f64).sum::<f64>() / a.len() as f64;
        assert!(off * 200 <= a.len() && mean < 0.3, "{packed}: {off} channels over 2, mean difference {mean}");
    }
}

/// The meshopt Box GLB with its JSON changed by `edit` (the binary chunk kept).
fn edited_meshopt_box(edit: impl FnOnce(&mut serde_json::Value), bin_edit: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let glb = std::fs::read(data("Box/glTF-Meshopt/Box.glb")).unwrap();
    let u32_at = |at: usize| u32::from_le_bytes(glb[at..at + 4].try_into().unwrap()) as usize;
    let json_len = u32_at(12);
    let mut doc: serde_json::Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let bin_at = 20 + json_len;
    let mut bin = glb[bin_at + 8..bin_at + 8 + u32_at(bin_at)].to_vec();
    edit(&mut doc);
    bin_edit(&mut bin);
    let mut json = serde_json::to_vec(&doc).unwrap();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&((28 + json.len() + bin.len()) as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

fn load_bytes(bytes: &[u8], options: &LoadOptions) -> Result<chiaro_io::asset::Asset, String> {
    load_gltf_slice(bytes, Path::new("."), Path::new("box.glb"), options).map_err(|e| e.to_string())
}

#[test]
fn bad_meshopt_views_are_errors_naming_the_buffer_view() {
    // The rebuilt file itself loads.
    assert!(load_bytes(&edited_meshopt_box(|_| {}, |_| {}), &LoadOptions::default()).is_ok());
    let ext = |doc: &mut serde_json::Value, view: usize| -> serde_json::Value {
        doc["bufferViews"][view]["extensions"]["EXT_meshopt_compression"].clone()
    };
    let set = |view: usize, key: &'static str, value: serde_json::Value| {
        move |doc: &mut serde_json::Value| {
            doc["bufferViews"][view]["extensions"]["EXT_meshopt_compression"][key] = value;
        }
    };
    type Edit<'a> = Box<dyn FnOnce(&mut serde_json::Value) + 'a>;
    let cases: Vec<(Edit, &str)> = vec![
        (Box::new(set(0, "byteStride", 6.into())), "multiple of 4"),
        (Box::new(set(2, "count", 35.into())), "multiple of 3"),
        (Box::new(set(0, "count", (1u64 << 40).into())), "more than the view's byteLength"),
        (Box::new(set(0, "byteLength", 100000.into())), "past the end of buffers[0]"),
        (Box::new(set(0, "buffer", 9.into())), "buffer 9 does not exist"),
        (Box::new(set(0, "mode", "STRIPS".into())), "mode is \"STRIPS\""),
        (Box::new(set(0, "filter", "COLOR".into())), "filter is \"COLOR\""),
        (Box::new(set(0, "filter", "QUATERNION".into())), "byteStride 4 is not allowed with filter QUATERNION"),
        (
            Box::new(|doc: &mut serde_json::Value| {
                // Shorten the stream by a byte: the tail no longer lines up.
                let mut e = ext(doc, 1);
                e["byteLength"] = (e["byteLength"].as_u64().unwrap() - 1).into();
                doc["bufferViews"][1]["extensions"]["EXT_meshopt_compression"] = e;
            }),
            "does not decode as ATTRIBUTES",
        ),
    ];
    for (edit, want) in cases {
        let e = load_bytes(&edited_meshopt_box(edit, |_| {}), &LoadOptions::default())
            .map(|_| format!("{want}: loaded"))
            .unwrap_or_else(|e| e);
        assert!(e.contains("bufferViews[") && e.contains("EXT_meshopt_compression") && e.contains(want), "{want}: {e}");
    }
    // Noise in place of the index stream: an error, not a panic.
    let noise = edited_meshopt_box(
        |_| {},
        |bin| {
            for (i, b) in bin.iter_mut().enumerate().skip(1) {
                *b = (i as u8).wrapping_mul(151) ^ 0x5a;
            }
        },
    );
    let e = load_bytes(&noise, &LoadOptions::default()).unwrap_err();
    assert!(e.contains("does not decode"), "{e}");
    // The decoded views are charged to the memory budget.
    let e = load_bytes(&edited_meshopt_box(|_| {}, |_| {}), &LoadOptions { max_memory: 600, ..LoadOptions::default() })
        .unwrap_err();
    assert!(e.contains("memory budget"), "{e}");
}

/// The embedded image of a GLB's images[0].
fn glb_image(rel: &str) -> Vec<u8> {
    let glb = std::fs::read(data(rel)).unwrap();
    let u32_at = |at: usize| u32::from_le_bytes(glb[at..at + 4].try_into().unwrap()) as usize;
    let json_len = u32_at(12);
    let doc: serde_json::Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let view = &doc["bufferViews"][doc["images"][0]["bufferView"].as_u64().unwrap() as usize];
    let off = 20 + json_len + 8 + view["byteOffset"].as_u64().unwrap_or(0) as usize;
    glb[off..off + view["byteLength"].as_u64().unwrap() as usize].to_vec()
}

#[test]
fn ktx2_basis_textures_decode_and_render_as_the_png() {
    let png = chiaro_io::image::decode_image(&glb_image("BoxTextured/BoxTextured.glb"), "png").unwrap();
    let plain = image("BoxTextured/BoxTextured.glb");
    // (variant, mean texel difference allowed, mean image difference allowed; 8-bit levels):
    // ETC1S is lossy at basisu's default quality (1.24 measured), UASTC near-lossless (0.12).
    for (codec, mean_texel, max_mean_pixel) in [("ETC1S", 3.0, 1.0), ("UASTC", 0.5, 0.1)] {
        let rel = format!("BoxTextured/glTF-KTX2-{codec}/BoxTextured.glb");
        let ktx2 = glb_image(&rel);
        assert_eq!(&ktx2[1..4], b"KTX");
        let decoded = chiaro_io::image::decode_image(&ktx2, "ktx2").unwrap_or_else(|e| panic!("{codec}: {e}"));
        assert_eq!((decoded.width, decoded.height), (png.width, png.height));
        let mean = png.pixels.iter().zip(&decoded.pixels).map(|(a, b)| a.abs_diff(*b) as f64).sum::<f64>()
            / png.pixels.len() as f64;
        println!("{codec}: mean texel difference from the PNG {mean:.2}");
        assert!(mean < mean_texel, "{codec}: the transcoded texels differ from the PNG's by {mean} on average");
        let asset = load_gltf(&data(&rel), &LoadOptions::default()).unwrap();
        assert!(asset.warnings.is_empty(), "{codec}: {:?}", asset.warnings);
        let img = image(&rel);
        let m = plain.iter().zip(&img).map(|(a, b)| a.abs_diff(*b) as f64).sum::<f64>() / plain.len() as f64;
        println!("{codec}: mean image difference {m:.2}");
        assert!(m < max_mean_pixel, "{codec}: the render differs from the PNG one by {m} on average");
    }
}

#[test]
fn a_bad_ktx2_texture_names_the_texture_and_why() {
    let glb = std::fs::read(data("BoxTextured/glTF-KTX2-ETC1S/BoxTextured.glb")).unwrap();
    let ktx2 = glb_image("BoxTextured/glTF-KTX2-ETC1S/BoxTextured.glb");
    let at = glb.windows(ktx2.len()).position(|w| w == ktx2.as_slice()).unwrap();
    let mut bad = glb.clone();
    // Keep the identifier and header, scramble the rest.
    for (i, b) in bad[at + 80..at + ktx2.len()].iter_mut().enumerate() {
        *b = (i as u8).wrapping_mul(151) ^ 0x5a;
    }
    let e =
        load_gltf_slice(&bad, Path::new("."), Path::new("box.glb"), &LoadOptions::default()).err().unwrap().to_string();
    println!("{e}");
    assert!(
        e.contains("textures[0]") && e.contains("images[0]") && e.contains("image/ktx2") && e.contains("KTX2"),
        "{e}"
    );
    // A header claiming a huge image is refused by size before anything is transcoded.
    let mut huge = glb.clone();
    huge[at + 20..at + 28].copy_from_slice(&[0xff, 0xff, 0, 0, 0xff, 0xff, 0, 0]);
    let e = load_gltf_slice(&huge, Path::new("."), Path::new("box.glb"), &LoadOptions::default())
        .err()
        .unwrap()
        .to_string();
    println!("{e}");
    assert!(e.contains("textures[0]") && (e.contains("65535") || e.contains("KTX2")), "{e}");
}
