//! Bare glTF assets through the CLI: every sample renders, each model shows
//! what its README says a correct renderer shows, and malformed inputs are
//! clear errors with a non-zero exit and no output file.
//! Models: crates/chiaro-io/tests/data/gltf (Khronos samples, with their licences).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use chiaro_io::image::{Rgba8Image, read_image};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../chiaro-io/tests/data/gltf").join(rel)
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chiaro-assets-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn chiaro(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_chiaro")).args(args).output().expect("run chiaro")
}

/// Renders a model at 480x360 with extra flags and returns the image.
fn render(model: &str, out: &str, extra: &[&str]) -> Rgba8Image {
    let out = tmp(out);
    let model = data(model);
    let mut args =
        vec!["render", model.to_str().unwrap(), "-o", out.to_str().unwrap(), "--width", "480", "--height", "360"];
    args.extend_from_slice(extra);
    let o = chiaro(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    read_image(&out).unwrap()
}

fn px(img: &Rgba8Image, x: u32, y: u32) -> [i32; 3] {
    let p = img.pixel(x, y);
    [p[0] as i32, p[1] as i32, p[2] as i32]
}

#[test]
fn every_sample_model_renders_from_the_bare_cli() {
    for m in [
        "BoxTextured/BoxTextured.glb",
        "Cameras/Cameras.gltf",
        "OrientationTest/OrientationTest.glb",
        "SimpleTexture/SimpleTexture.gltf",
        "TextureCoordinateTest/TextureCoordinateTest.glb",
        "TextureEncodingTest/TextureEncodingTest.glb",
        "TextureTransformTest/TextureTransformTest.gltf",
        "VertexColorTest/VertexColorTest.glb",
        "MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.glb",
    ] {
        let name = m.replace('/', "_") + ".png";
        let img = render(m, &name, &["--view", "front", "--azimuth", "20", "--elevation", "15", "--ground"]);
        // Something other than the background was drawn in the middle.
        let bg = [48, 48, 48];
        let drawn = (140..220).step_by(8).any(|y| (200..280).step_by(8).any(|x| px(&img, x, y) != bg));
        assert!(drawn, "{m}: nothing drawn");
    }
}

#[test]
fn texture_coordinate_test_has_top_left_at_the_top_left() {
    let img = render("TextureCoordinateTest/TextureCoordinateTest.glb", "tct.png", &["--view", "front"]);
    let [r, g, b] = px(&img, 170, 110);
    assert!(r > 200 && g > 200 && b < 90, "top left should be yellow: {r} {g} {b}");
    let [r, g, b] = px(&img, 300, 110);
    assert!(r > 200 && (60..150).contains(&g) && b < 80, "top right should be orange: {r} {g} {b}");
    let [r, _, b] = px(&img, 170, 250);
    assert!(b > 200 && r < 90, "bottom left should be blue");
    let [r, g, b] = px(&img, 300, 250);
    assert!(g > 200 && r < 90 && b < 90, "bottom right should be green");
}

#[test]
fn texture_transform_test_applies_offsets() {
    let img = render("TextureTransformTest/TextureTransformTest.gltf", "ttt.png", &["--view", "front"]);
    // "A yellow image indicates that offset was not applied."
    for (x, y) in [(130, 110), (220, 110), (310, 110)] {
        let [r, g, b] = px(&img, x, y);
        assert!(!(r > 180 && g > 180 && b < 100), "offset quad at {x},{y} is yellow: {r} {g} {b}");
    }
    let [r, g, b] = px(&img, 130, 110);
    assert!(g > 150 && r < 100 && b < 100, "first offset quad shows the green quadrant: {r} {g} {b}");
    let [r, g, b] = px(&img, 220, 110);
    assert!(b > 150 && r < 100 && g < 100, "second offset quad shows the blue quadrant: {r} {g} {b}");
}

#[test]
fn vertex_color_test_has_no_crosses_in_the_test_row() {
    let img = render("VertexColorTest/VertexColorTest.glb", "vct.png", &["--view", "front"]);
    // The test row's red, green and blue check cells: with COLOR_0 applied the
    // other two channels are zeroed, so no cyan/magenta/yellow cross shows.
    for (x0, keep) in [(152, 0usize), (215, 1), (282, 2)] {
        let mut seen = 0;
        for y in (118..165).step_by(2) {
            for x in (x0..x0 + 48).step_by(2) {
                let c = px(&img, x, y);
                let others: i32 = (0..3).filter(|&i| i != keep).map(|i| c[i]).max().unwrap();
                assert!(
                    others < 110 || c[keep] < 110 || c.iter().all(|&v| v > 150),
                    "cell {keep}: stray colour {c:?} at {x},{y}"
                );
                if c[keep] > 150 && others < 80 {
                    seen += 1;
                }
            }
        }
        assert!(seen > 20, "cell {keep}: the check mark is missing");
    }
}

#[test]
fn texture_encoding_test_columns_match() {
    let img = render("TextureEncodingTest/TextureEncodingTest.glb", "tet.png", &["--view", "front"]);
    for y in [150u32, 199, 253] {
        let first = px(&img, 195, y);
        for x in [243u32, 292, 341] {
            let c = px(&img, x, y);
            let d = (0..3).map(|i| (c[i] - first[i]).abs()).max().unwrap();
            assert!(d <= 8, "row {y}: column at {x} is {c:?}, the factor column {first:?}");
        }
    }
    // Base colour and emissive rows are green, not black or white.
    let [r, g, b] = px(&img, 195, 199);
    assert!(g > 100 && r < 60 && b < 60, "{r} {g} {b}");
}

#[test]
fn cameras_model_uses_its_own_perspective_camera() {
    let img = render("Cameras/Cameras.gltf", "cam.png", &[]);
    let width_at = |y: u32| (0..480).filter(|&x| px(&img, x, y)[0] > 150).count();
    let (top, bottom) = (width_at(160), width_at(255));
    assert!(top > 50 && bottom > top + 8, "tilted square in perspective: widths {top} {bottom}");
    assert_eq!(px(&img, 5, 5), [48, 48, 48]);
}

#[test]
fn transparent_output_has_zero_alpha_outside_the_model() {
    let out = tmp("transparent.png");
    let model = data("BoxTextured/BoxTextured.glb");
    let o = chiaro(&[
        "render",
        model.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--transparent",
        "--width",
        "64",
        "--height",
        "48",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = read_image(&out).unwrap();
    assert_eq!(img.pixel(0, 0)[3], 0);
    assert_eq!(img.pixel(32, 24)[3], 255);
}

fn expect_failure(args: &[&str], out: &Path, needle: &str) {
    let _ = std::fs::remove_file(out);
    let o = chiaro(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "expected failure for {args:?}");
    assert!(err.contains(needle), "message should mention '{needle}': {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "no output file on failure");
}

fn crc32(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// A GLB with one triangle and a textured material whose PNG claims 60000x60000.
fn huge_png_glb() -> Vec<u8> {
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend_from_slice(&60000u32.to_be_bytes());
    ihdr.extend_from_slice(&60000u32.to_be_bytes());
    ihdr.extend_from_slice(&[8, 6, 0, 0, 0]);
    png.extend_from_slice(&13u32.to_be_bytes());
    png.extend_from_slice(&ihdr);
    png.extend_from_slice(&crc32(&ihdr).to_be_bytes());
    let mut bin: Vec<u8> = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.].iter().flat_map(|v| v.to_le_bytes()).collect();
    let png_at = bin.len();
    bin.extend_from_slice(&png);
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{}}}],
        "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},{{"buffer":0,"byteOffset":{png_at},"byteLength":{}}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}}],
        "images":[{{"bufferView":1,"mimeType":"image/png"}}],"textures":[{{"source":0}}],
        "materials":[{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}}}}}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"material":0}}]}}],
        "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0}}"#,
        bin.len(),
        png.len()
    );
    let mut j = json.into_bytes();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let total = 12 + 8 + j.len() + 8 + bin.len();
    let mut glb = b"glTF".to_vec();
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&(total as u32).to_le_bytes());
    glb.extend_from_slice(&(j.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&j);
    glb.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&bin);
    glb
}

#[test]
fn malformed_inputs_are_clear_errors_without_output() {
    let out = tmp("never.png");
    let o = out.to_str().unwrap();

    let box_glb = std::fs::read(data("BoxTextured/BoxTextured.glb")).unwrap();
    let truncated = tmp("truncated.glb");
    std::fs::write(&truncated, &box_glb[..box_glb.len() / 2]).unwrap();
    expect_failure(&["render", truncated.to_str().unwrap(), "-o", o], &out, "truncated.glb");

    let bad_json = tmp("bad.gltf");
    std::fs::write(&bad_json, "{ this is not json").unwrap();
    expect_failure(&["render", bad_json.to_str().unwrap(), "-o", o], &out, "not a valid glTF");

    // An accessor past its buffer.
    let dir = tmp("past");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(data("Cameras/simpleSquare.bin"), dir.join("simpleSquare.bin")).unwrap();
    let text = std::fs::read_to_string(data("Cameras/Cameras.gltf")).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json["accessors"][1]["count"] = serde_json::json!(100000);
    let past = dir.join("past.gltf");
    std::fs::write(&past, json.to_string()).unwrap();
    expect_failure(&["render", past.to_str().unwrap(), "-o", o], &out, "past.gltf");

    // A URI escaping the asset's folder.
    let sub = dir.join("sub");
    std::fs::create_dir_all(&sub).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json["buffers"][0]["uri"] = serde_json::json!("../simpleSquare.bin");
    let escape = sub.join("escape.gltf");
    std::fs::write(&escape, json.to_string()).unwrap();
    expect_failure(&["render", escape.to_str().unwrap(), "-o", o], &out, "leaves the asset's folder");
    // ... which --allow-outside-paths permits.
    let ok = chiaro(&[
        "render",
        escape.to_str().unwrap(),
        "-o",
        o,
        "--allow-outside-paths",
        "--width",
        "32",
        "--height",
        "32",
    ]);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    std::fs::remove_file(&out).unwrap();

    let huge = tmp("huge.glb");
    std::fs::write(&huge, huge_png_glb()).unwrap();
    expect_failure(&["render", huge.to_str().unwrap(), "-o", o], &out, "60000x60000");

    let hdr = dir.join("bad.hdr");
    std::fs::write(&hdr, "P6\n1 1\n255\n").unwrap();
    let scene = dir.join("env.toml");
    std::fs::write(&scene, "[environment]\nsource = \"bad.hdr\"\n").unwrap();
    expect_failure(&["render", scene.to_str().unwrap(), "-o", o], &out, "not a Radiance");
}

#[test]
fn scene_files_place_gltf_meshes_among_other_objects() {
    let dir = tmp("scene");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(data("BoxTextured/BoxTextured.glb"), dir.join("box.glb")).unwrap();
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        r##"
[renderer]
width = 96
height = 64
tone_mapping = "aces"
[camera]
position = [0, 1, 5]
look_at = [0, 0, 0]
[environment]
source = "neutral"
[materials.metal]
type = "standard"
color = "#ffcc88"
metalness = 1
roughness = 0.3
[[objects]]
geometry = { type = "mesh", path = "box.glb" }
position = [-1, 0, 0]
[[objects]]
geometry = { type = "sphere" }
material = "metal"
position = [1.2, 0, 0]
scale = [0.6, 0.6, 0.6]
[[lights]]
type = "directional"
position = [1, 2, 3]
"##,
    )
    .unwrap();
    let out = dir.join("s.png");
    let o = chiaro(&["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = read_image(&out).unwrap();
    // The box (left) and the metal sphere (right) are both drawn.
    assert_ne!(img.pixel(28, 32), img.pixel(2, 2));
    let s = img.pixel(67, 32);
    assert!(s[0] > s[2], "gold sphere reflects its base colour: {s:?}");
}

#[test]
fn default_rig_casts_a_shadow_onto_the_ground_catcher() {
    // Seen from above, the key light's shadow of the box lands on the --ground
    // plane: the shadow pass (the key light is the one casting light) has
    // shadowed pixels, and --no-shadows takes them away.
    let count_shadowed = |extra: &[&str], name: &str| {
        let mask = tmp(name);
        let aov = format!("shadow={}", mask.display());
        let mut args = vec!["--ground", "--view", "top", "--aov", aov.as_str()];
        args.extend_from_slice(extra);
        render("BoxTextured/BoxTextured.glb", &format!("{name}.png"), &args);
        let m = read_image(&mask).unwrap();
        m.pixels.chunks(4).filter(|p| p[0] < 64).count()
    };
    let shadowed = count_shadowed(&[], "rig-shadow.png");
    assert!(shadowed > 2000, "only {shadowed} shadowed pixels under the default rig");
    assert_eq!(count_shadowed(&["--no-shadows"], "rig-no-shadow.png"), 0);
}
