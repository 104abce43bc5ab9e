//! `chiaro render model.glb --time / --animation / --time-range / --variant`
//! and the scene file's mesh keys: a frame range writes N numbered files
//! that equal single `--time` renders byte for byte, a posed render differs
//! from the rest pose, and bad choices are clear errors with no output.
//! Models: crates/chiaro-io/tests/data/gltf (Khronos samples, with their licences).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../chiaro-io/tests/data/gltf").join(rel)
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chiaro-animation-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn chiaro(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_chiaro")).args(args).output().expect("run chiaro")
}

fn render(model: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args =
        vec!["render", model.to_str().unwrap(), "-o", out.to_str().unwrap(), "--width", "96", "--height", "72"];
    args.extend_from_slice(extra);
    chiaro(&args)
}

fn ok(o: Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn failed(o: Output) -> String {
    assert!(!o.status.success(), "expected a failure");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_time_range_writes_numbered_frames_equal_to_single_time_renders() {
    let model = data("CesiumMan/glTF-Binary/CesiumMan.glb");
    let pattern = tmp("walk_%04d.png");
    ok(render(
        &model,
        &pattern,
        &["--time-range", "0:1.5", "--frames", "4", "--metadata", tmp("walk.json").to_str().unwrap()],
    ));
    // Frames at 0, 0.5, 1.0, 1.5 (END included).
    let mut frames = Vec::new();
    for (i, t) in ["0", "0.5", "1", "1.5"].iter().enumerate() {
        let frame = std::fs::read(tmp(&format!("walk_{i:04}.png"))).unwrap();
        let single = tmp(&format!("single_{i}.png"));
        ok(render(&model, &single, &["--time", t]));
        assert!(frame == std::fs::read(&single).unwrap(), "frame {i} differs from --time {t}");
        frames.push(frame);
    }
    assert!(!tmp("walk_0004.png").exists());
    // The man walks: frames differ, and t = 0.5 is not the rest pose.
    assert!(frames[0] != frames[1] && frames[1] != frames[2]);
    let rest = tmp("rest.png");
    ok(render(&model, &rest, &[]));
    assert!(std::fs::read(&rest).unwrap() != frames[1]);
    let meta: serde_json::Value = serde_json::from_slice(&std::fs::read(tmp("walk.json")).unwrap()).unwrap();
    let times: Vec<f64> = meta["views"].as_array().unwrap().iter().map(|v| v["time"].as_f64().unwrap()).collect();
    assert_eq!(times, [0.0, 0.5, 1.0, 1.5]);
    // --animation by index and by the same name pick the same animation.
    let by_index = tmp("by_index.png");
    ok(render(&model, &by_index, &["--animation", "0", "--time", "0.5"]));
    assert!(std::fs::read(&by_index).unwrap() == frames[1]);
}

#[test]
fn bad_animation_choices_are_clear_errors_with_no_output() {
    let model = data("InterpolationTest/glTF-Binary/InterpolationTest.glb");
    let out = tmp("bad.png");
    let e = failed(render(&model, &out, &["--animation", "Bounce"]));
    assert!(
        e.contains("no animation is named 'Bounce'") && e.contains("9 animations") && e.contains("1 'Linear Scale'"),
        "{e}"
    );
    let e = failed(render(&model, &out, &["--animation", "12"]));
    assert!(e.contains("animation index 12 is out of range"), "{e}");
    for t in ["-1", "nan", "inf"] {
        let e = failed(render(&model, &out, &["--time", t]));
        assert!(e.contains("--time ") && e.contains("must be a finite number of seconds"), "{e}");
    }
    let e = failed(render(&model, &out, &["--time-range", "0:1"]));
    assert!(e.contains("needs --frames"), "{e}");
    let e = failed(render(&model, &out, &["--time-range", "2:1", "--frames", "3"]));
    assert!(e.contains("0 <= START <= END"), "{e}");
    let e = failed(render(&model, &out, &["--time-range", "0:1", "--frames", "3", "--orbit", "4"]));
    assert!(e.contains("--time-range 0:1 and --orbit"), "{e}");
    let e = failed(render(&model, &out, &["--frames", "3"]));
    assert!(e.contains("--frames needs --time-range"), "{e}");
    let e = failed(render(&data("Box/glTF/Box.gltf"), &out, &["--time", "1"]));
    assert!(e.contains("the file has no animations"), "{e}");
    let e = failed(render(&model, &out, &["--variant", "midnight"]));
    assert!(e.contains("variant 'midnight': the file has no material variants"), "{e}");
    assert!(!out.exists());
}

#[test]
fn a_scene_file_poses_its_mesh_geometry() {
    let dir = tmp("scene");
    std::fs::create_dir_all(&dir).unwrap();
    let model = data("CesiumMan/glTF-Binary/CesiumMan.glb");
    let scene = |extra: &str| {
        format!(
            "[renderer]\nwidth = 96\nheight = 72\n[camera]\nposition = [0, 1, 3]\nlook_at = [0, 0.8, 0]\n\
             [[lights]]\ntype = \"ambient\"\nintensity = 2\n\
             [[objects]]\ngeometry = {{ type = \"mesh\", path = \"{}\"{extra} }}\n",
            model.display().to_string().replace('\\', "/")
        )
    };
    let run = |name: &str, extra: &str| {
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, scene(extra)).unwrap();
        let out = dir.join(format!("{name}.png"));
        let o = chiaro(&["render", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--allow-outside-paths"]);
        (o, out)
    };
    let (o, rest) = run("rest", "");
    ok(o);
    let (o, walk) = run("walk", ", animation = 0, time = 0.5");
    ok(o);
    let (o, named) = run("named", ", animation = \"0\", time = 0.5");
    ok(o);
    let (rest, walk, named) =
        (std::fs::read(rest).unwrap(), std::fs::read(walk).unwrap(), std::fs::read(named).unwrap());
    assert!(rest != walk, "time = 0.5 poses the man");
    assert!(walk == named);
    let (o, _) = run("bad", ", animation = 3");
    let e = failed(o);
    assert!(e.contains("animation index 3 is out of range") && e.contains("objects[0]"), "{e}");
    let (o, _) = run("negative", ", time = -2.0");
    let e = failed(o);
    assert!(e.contains("time -2: must be a finite number of seconds"), "{e}");
    // The bare-model flags are refused with a scene file, pointing at the keys.
    let file = dir.join("rest.toml");
    let o = chiaro(&["render", file.to_str().unwrap(), "-o", dir.join("x.png").to_str().unwrap(), "--time", "1"]);
    let e = failed(o);
    assert!(e.contains("a scene file sets them on its mesh geometry"), "{e}");
}

/// Standard base64 (RFC 4648) for a data URI.
fn base64(bytes: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16 | (*c.get(1).unwrap_or(&0) as u32) << 8 | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            out.push(if k <= c.len() { A[(n >> (18 - 6 * k) & 63) as usize] as char } else { '=' });
        }
    }
    out
}

#[test]
fn variant_picks_the_mapped_material_from_the_cli() {
    // A unit quad facing +z with an unlit grey material and two variants, red and blue.
    let mut bin: Vec<u8> = [-1.0f32, -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 1.0, 0.0, -1.0, 1.0, 0.0]
        .iter()
        .chain(&[0.0f32, 0.0, 1.0].repeat(4))
        .flat_map(|x| x.to_le_bytes())
        .collect();
    bin.extend([0u16, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    let unlit = |c: f32, d: f32, e: f32| serde_json::json!({"pbrMetallicRoughness": {"baseColorFactor": [c, d, e, 1.0]}, "extensions": {"KHR_materials_unlit": {}}});
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_materials_variants", "KHR_materials_unlit"],
        "extensions": {"KHR_materials_variants": {"variants": [{"name": "Ruby"}, {"name": "Sapphire"}]}},
        "buffers": [{"uri": format!("data:application/octet-stream;base64,{}", base64(&bin)), "byteLength": bin.len()}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 48},
                        {"buffer": 0, "byteOffset": 96, "byteLength": 12}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]},
                      {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
                      {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}],
        "materials": [unlit(0.5, 0.5, 0.5), unlit(1.0, 0.0, 0.0), unlit(0.0, 0.0, 1.0)],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0,
            "extensions": {"KHR_materials_variants": {"mappings": [{"material": 1, "variants": [0]}, {"material": 2, "variants": [1]}]}}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
    });
    let model = tmp("variants.gltf");
    std::fs::write(&model, doc.to_string()).unwrap();
    let centre = |variant: Option<&str>| {
        let out = tmp(&format!("variant_{}.png", variant.unwrap_or("none")));
        let mut extra = vec!["--view", "front"];
        if let Some(v) = variant {
            extra.extend(["--variant", v]);
        }
        ok(render(&model, &out, &extra));
        let img = chiaro_io::image::read_image(&out).unwrap();
        let p = img.pixel(48, 36);
        [p[0], p[1], p[2]]
    };
    assert_eq!(centre(None), [188, 188, 188]);
    assert_eq!(centre(Some("Ruby")), [255, 0, 0]);
    assert_eq!(centre(Some("Sapphire")), [0, 0, 255]);
    let e = failed(render(&model, &tmp("x.png"), &["--variant", "Emerald"]));
    assert!(e.contains("no material variant is named 'Emerald'; the file has 2: Ruby, Sapphire"), "{e}");
    // The scene file's key: an orthographic camera straight at the quad.
    let scene = tmp("variant.toml");
    let text = "[renderer]\nwidth = 8\nheight = 8\n\
        [camera]\ntype = \"orthographic\"\nleft = -0.5\nright = 0.5\ntop = 0.5\nbottom = -0.5\nposition = [0, 0, 2]\nlook_at = [0, 0, 0]\n\
        [[objects]]\ngeometry = { type = \"mesh\", path = \"variants.gltf\", variant = \"Sapphire\" }\n";
    std::fs::write(&scene, text).unwrap();
    let out = tmp("variant_scene.png");
    ok(chiaro(&["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap()]));
    let img = chiaro_io::image::read_image(&out).unwrap();
    assert_eq!(&img.pixel(4, 4)[..3], &[0, 0, 255]);
}

#[test]
fn a_jobs_file_renders_frames_as_chiaro_render_does() {
    let dir = tmp("batch");
    std::fs::create_dir_all(dir.join("out")).unwrap();
    let model = data("CesiumMan/glTF-Binary/CesiumMan.glb");
    let line = serde_json::json!({"scene": model, "output": "b_%04d.png", "width": 96, "height": 72,
                                  "time-range": "0.25:0.75", "frames": 2, "animation": 0});
    let jobs = dir.join("jobs.jsonl");
    std::fs::write(&jobs, format!("{line}\n")).unwrap();
    let o = chiaro(&["batch", jobs.to_str().unwrap(), "-o", dir.join("out").to_str().unwrap()]);
    ok(o);
    for (i, t) in ["0.25", "0.75"].iter().enumerate() {
        let single = dir.join(format!("single_{i}.png"));
        ok(render(&model, &single, &["--time", t]));
        let frame = std::fs::read(dir.join(format!("out/b_{i:04}.png"))).unwrap();
        assert!(frame == std::fs::read(&single).unwrap(), "batch frame {i} differs from --time {t}");
    }
}

#[test]
fn frames_follow_an_animated_camera_of_the_model() {
    // Cameras.gltf with an animation moving its perspective camera's node 2 to the right over 1 s.
    let src = data("Cameras");
    let dir = tmp("camera");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(src.join("simpleSquare.bin"), dir.join("simpleSquare.bin")).unwrap();
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(src.join("Cameras.gltf")).unwrap()).unwrap();
    let keys: Vec<u8> = [0.0f32, 1.0, 0.5, 0.5, 3.0, 2.5, 0.5, 3.0].iter().flat_map(|x| x.to_le_bytes()).collect();
    doc["buffers"].as_array_mut().unwrap().push(serde_json::json!({
        "uri": format!("data:application/octet-stream;base64,{}", base64(&keys)), "byteLength": keys.len()}));
    let views = doc["bufferViews"].as_array_mut().unwrap();
    views.push(serde_json::json!({"buffer": 1, "byteOffset": 0, "byteLength": 8}));
    views.push(serde_json::json!({"buffer": 1, "byteOffset": 8, "byteLength": 24}));
    let accessors = doc["accessors"].as_array_mut().unwrap();
    let n = accessors.len();
    accessors.push(serde_json::json!({"bufferView": 2, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]}));
    accessors.push(serde_json::json!({"bufferView": 3, "componentType": 5126, "count": 2, "type": "VEC3"}));
    doc["animations"] = serde_json::json!([{"name": "Dolly", "samplers": [{"input": n, "output": n + 1}],
                                            "channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}}]}]);
    let model = dir.join("moving.gltf");
    std::fs::write(&model, doc.to_string()).unwrap();
    ok(render(&model, &dir.join("dolly_%04d.png"), &["--time-range", "0:1", "--frames", "2", "--camera", "camera_0"]));
    let frames: Vec<Vec<u8>> = (0..2).map(|i| std::fs::read(dir.join(format!("dolly_{i:04}.png"))).unwrap()).collect();
    assert!(frames[0] != frames[1], "the camera moved");
    for (i, t) in ["0", "1"].iter().enumerate() {
        let single = dir.join(format!("dolly_single_{i}.png"));
        ok(render(&model, &single, &["--time", t, "--camera", "camera_0", "--animation", "Dolly"]));
        assert!(frames[i] == std::fs::read(&single).unwrap(), "frame {i} differs from --time {t}");
    }
}
