//! Scene files: defaults, values, TOML/JSON agreement, and refusals that name
//! the file, line and key.

use std::f32::consts::PI;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use chiaro::camera::Projection;
use chiaro::scene::{LightKind, MaterialKind, Scene, Side};
use chiaro::texture::{ColorSpace, MagFilter, MinFilter, Wrap};
use chiaro_io::{SceneError, SceneFormat, load_scene, parse_scene};
use glam::{Vec2, Vec3};

/// A fresh, empty directory for one test, holding a small texture `tex.png`.
fn test_dir(name: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("chiaro-io-scene-{name}-{}-{n}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    let rgba: Vec<u8> = (0..4 * 4).flat_map(|i| [128, i as u8 * 16, 7, 255]).collect();
    chiaro_io::image::write_png_rgba8(&dir.join("tex.png"), 4, 4, &rgba).unwrap();
    dir
}

fn toml_in(dir: &Path, text: &str) -> Result<Scene, SceneError> {
    parse_scene(text, SceneFormat::Toml, dir, "scene.toml")
}

fn json_in(dir: &Path, text: &str) -> Result<Scene, SceneError> {
    parse_scene(text, SceneFormat::Json, dir, "scene.json")
}

/// 1-based line of the first line containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap_or_else(|| panic!("{needle:?} not in the text")) + 1
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-5 * (1.0 + b.abs())
}

fn close3(a: Vec3, b: Vec3) -> bool {
    close(a.x, b.x) && close(a.y, b.y) && close(a.z, b.z)
}

/// Asserts that `result` is a refusal on the line holding `line_marker`, whose
/// message names every one of `words`; returns the error.
fn assert_refused(
    result: Result<Scene, SceneError>,
    file: &str,
    text: &str,
    line_marker: &str,
    words: &[&str],
) -> SceneError {
    let err = match result {
        Ok(_) => panic!("accepted, but should be refused:\n{text}"),
        Err(e) => e,
    };
    let line = line_of(text, line_marker);
    assert_eq!(err.file, file, "{err}");
    assert_eq!(err.line, Some(line), "wrong line for {err}\n{text}");
    let shown = err.to_string();
    let column = err.column.expect("a refusal at a line has a column");
    assert!(shown.starts_with(&format!("{file}:{line}:{column}: ")), "{shown}");
    for w in words {
        assert!(err.message.contains(w), "message does not name {w:?}: {shown}");
    }
    err
}

fn refuse_toml(text: &str, line_marker: &str, words: &[&str]) -> SceneError {
    let dir = test_dir("refuse");
    let r = toml_in(&dir, text);
    let e = assert_refused(r, "scene.toml", text, line_marker, words);
    fs::remove_dir_all(dir).unwrap();
    e
}

fn refuse_json(text: &str, line_marker: &str, words: &[&str]) -> SceneError {
    let dir = test_dir("refuse-json");
    let r = json_in(&dir, text);
    let e = assert_refused(r, "scene.json", text, line_marker, words);
    fs::remove_dir_all(dir).unwrap();
    e
}

#[test]
fn minimal_scene_has_three_js_defaults() {
    let dir = test_dir("minimal");
    let scene = toml_in(
        &dir,
        r#"
[[objects]]
geometry = { type = "box" }

[[lights]]
type = "directional"

[[lights]]
type = "spot"

[[lights]]
type = "point"
"#,
    )
    .unwrap();
    assert_eq!((scene.renderer.width, scene.renderer.height), (960, 540));
    assert_eq!(scene.renderer.samples, 1);
    assert!(scene.renderer.perspective_correct);
    match scene.camera.projection {
        Projection::Perspective { fov_y } => assert!(close(fov_y, 50f32.to_radians()), "{fov_y}"),
        p => panic!("{p:?}"),
    }
    assert!(close(scene.camera.near, 0.1) && close(scene.camera.far, 2000.0));
    assert_eq!(scene.camera.up, Vec3::Y);

    // The object gets a default Phong material: white, specular 0x111111, shininess 30.
    assert_eq!(scene.objects.len(), 1);
    let o = &scene.objects[0];
    assert_eq!(o.name, "object0");
    assert_eq!(o.transform.position, Vec3::ZERO);
    assert_eq!(o.transform.rotation, Vec3::ZERO);
    assert_eq!(o.transform.scale, Vec3::ONE);
    assert!(o.visible && !o.cast_shadow && !o.receive_shadow);
    let m = &scene.materials[o.material];
    assert_eq!(m.kind, MaterialKind::Phong);
    assert_eq!(m.color, Vec3::ONE);
    assert!(m.specular.x == m.specular.y && m.specular.y == m.specular.z, "{:?}", m.specular);
    assert!((m.specular.x - 0.00561).abs() < 1e-5, "{:?}", m.specular);
    assert_eq!(m.shininess, 30.0);
    assert_eq!(m.side, Side::Front);
    assert!(m.map.is_none());

    assert_eq!(scene.lights.len(), 3);
    let d = &scene.lights[0];
    assert_eq!(d.kind, LightKind::Directional { target: Vec3::ZERO });
    assert_eq!(d.position, Vec3::Y);
    assert_eq!(d.color, Vec3::ONE);
    assert_eq!(d.intensity, 1.0);
    match scene.lights[1].kind {
        LightKind::Spot { target, angle, penumbra, distance, decay } => {
            assert_eq!(target, Vec3::ZERO);
            assert!(close(angle, PI / 3.0), "{angle}");
            assert_eq!((penumbra, distance, decay), (0.0, 0.0, 2.0));
        }
        k => panic!("{k:?}"),
    }
    assert_eq!(scene.lights[1].position, Vec3::Y);
    assert_eq!(scene.lights[2].kind, LightKind::Point { distance: 0.0, decay: 2.0 });
    assert_eq!(scene.lights[2].position, Vec3::ZERO);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn antialias_and_samples() {
    let dir = test_dir("samples");
    let s = toml_in(&dir, "[renderer]\nantialias = true\n").unwrap();
    assert_eq!(s.renderer.samples, 4);
    let s = toml_in(&dir, "[renderer]\nantialias = true\nsamples = 8\n").unwrap();
    assert_eq!(s.renderer.samples, 8);
    let s = toml_in(&dir, "[renderer]\nsamples = 16\n").unwrap();
    assert_eq!(s.renderer.samples, 16);
    let s = toml_in(&dir, "[renderer]\nantialias = false\n").unwrap();
    assert_eq!(s.renderer.samples, 1);
    fs::remove_dir_all(dir).unwrap();
}

const FULL_TOML: &str = r##"
[renderer]
width = 320
height = 200
background = "#ff8000"
antialias = true
perspective_correct = false

[camera]
fov = 70
near = 0.5
far = 50
position = [1, 2, 3]
look_at = [0, 1, 0]
up = [0, 0, 1]

[materials.stone]
type = "lambert"
color = [0.5, 0.25, 1.0]
map = "tex.png"
side = "double"

[materials.shiny]
type = "phong"
color = "#808080"
specular = "#ffffff"
shininess = 100
emissive = 0x102030

[[objects]]
name = "floor"
geometry = { type = "plane", width = 10, height = 4 }
material = "stone"
position = [0, -1, 0]
rotation = [-90, 45, 180]
scale = [2, 1, 0.5]
cast_shadow = true
receive_shadow = true

[[objects]]
name = "ball"
geometry = { type = "sphere", radius = 0.5, width_segments = 8, height_segments = 6 }
material = { type = "basic", color = "#00ff00", map = { path = "tex.png", wrap = "repeat" } }
visible = false

[[objects]]
geometry = { type = "torus_knot" }
material = "shiny"

[[lights]]
type = "ambient"
color = "#ffffff"
intensity = 0.25

[[lights]]
type = "hemisphere"
color = [0.5, 0.6, 0.7]
ground_color = "#000000"
intensity = 0.5

[[lights]]
type = "directional"
intensity = 2
position = [4, 8, 5]
target = [0, 1, 0]

[[lights]]
type = "point"
position = [1, 1, 1]
distance = 12
decay = 1

[[lights]]
type = "spot"
position = [0, 5, 0]
angle = 30
penumbra = 0.5
"##;

const FULL_JSON: &str = r##"{
  "renderer": { "width": 320, "height": 200, "background": "#ff8000", "antialias": true,
                "perspective_correct": false },
  "camera": { "fov": 70, "near": 0.5, "far": 50, "position": [1, 2, 3], "look_at": [0, 1, 0], "up": [0, 0, 1] },
  "materials": {
    "stone": { "type": "lambert", "color": [0.5, 0.25, 1.0], "map": "tex.png", "side": "double" },
    "shiny": { "type": "phong", "color": "#808080", "specular": "#ffffff", "shininess": 100, "emissive": 1056816 }
  },
  "objects": [
    { "name": "floor", "geometry": { "type": "plane", "width": 10, "height": 4 }, "material": "stone",
      "position": [0, -1, 0], "rotation": [-90, 45, 180], "scale": [2, 1, 0.5],
      "cast_shadow": true, "receive_shadow": true },
    { "name": "ball", "geometry": { "type": "sphere", "radius": 0.5, "width_segments": 8, "height_segments": 6 },
      "material": { "type": "basic", "color": "#00ff00", "map": { "path": "tex.png", "wrap": "repeat" } },
      "visible": false },
    { "geometry": { "type": "torus_knot" }, "material": "shiny" }
  ],
  "lights": [
    { "type": "ambient", "color": "#ffffff", "intensity": 0.25 },
    { "type": "hemisphere", "color": [0.5, 0.6, 0.7], "ground_color": "#000000", "intensity": 0.5 },
    { "type": "directional", "intensity": 2, "position": [4, 8, 5], "target": [0, 1, 0] },
    { "type": "point", "position": [1, 1, 1], "distance": 12, "decay": 1 },
    { "type": "spot", "position": [0, 5, 0], "angle": 30, "penumbra": 0.5 }
  ]
}
"##;

/// The colour space a texture made from `tex.png` (red 128 everywhere) was decoded in.
fn space_of(t: &chiaro::texture::Texture) -> ColorSpace {
    let r = t.level(0).texel(1, 1).x;
    if close(r, srgb(128)) {
        ColorSpace::Srgb
    } else {
        assert!(close(r, 128.0 / 255.0), "{r}");
        ColorSpace::Linear
    }
}

fn srgb(c: u8) -> f32 {
    chiaro::color::srgb_hex_to_linear(c)
}

fn check_full(scene: &Scene) {
    let r = &scene.renderer;
    assert_eq!((r.width, r.height, r.samples), (320, 200, 4));
    assert!(!r.perspective_correct);
    assert!(close3(r.background, Vec3::new(1.0, srgb(0x80), 0.0)), "{:?}", r.background);
    assert!(close(srgb(0x80), 0.21586), "{}", srgb(0x80));

    let c = &scene.camera;
    match c.projection {
        Projection::Perspective { fov_y } => assert!(close(fov_y, 70f32.to_radians())),
        p => panic!("{p:?}"),
    }
    assert_eq!((c.near, c.far), (0.5, 50.0));
    assert_eq!((c.position, c.look_at, c.up), (Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.0, 1.0, 0.0), Vec3::Z));

    assert_eq!(scene.objects.len(), 3);
    let floor = &scene.objects[0];
    assert_eq!(floor.name, "floor");
    let stone = &scene.materials[floor.material];
    assert_eq!(stone.name, "stone");
    assert_eq!(stone.kind, MaterialKind::Lambert);
    // [r, g, b] is linear, taken as is.
    assert_eq!(stone.color, Vec3::new(0.5, 0.25, 1.0));
    assert_eq!(stone.side, Side::Double);
    let map = stone.map.as_ref().expect("stone has a map");
    assert_eq!(space_of(&map.texture), ColorSpace::Srgb);
    assert_eq!((map.texture.width(), map.texture.height()), (4, 4));
    assert_eq!(floor.transform.position, Vec3::new(0.0, -1.0, 0.0));
    assert!(close3(floor.transform.rotation, Vec3::new(-PI / 2.0, PI / 4.0, PI)), "{:?}", floor.transform.rotation);
    assert_eq!(floor.transform.scale, Vec3::new(2.0, 1.0, 0.5));
    assert!(floor.cast_shadow && floor.receive_shadow && floor.visible);
    // A 10 x 4 plane: its mesh spans that in x and y.
    let (lo, hi) = bounds(&floor.mesh.positions);
    assert!(close3(lo, Vec3::new(-5.0, -2.0, 0.0)) && close3(hi, Vec3::new(5.0, 2.0, 0.0)), "{lo} {hi}");

    let ball = &scene.objects[1];
    assert_eq!(ball.name, "ball");
    assert!(!ball.visible);
    let inline = &scene.materials[ball.material];
    assert_eq!(inline.kind, MaterialKind::Basic);
    assert!(close3(inline.color, Vec3::new(0.0, 1.0, 0.0)));
    let ball_map = inline.map.as_ref().expect("inline material has a map");
    assert_eq!((ball_map.sampler.wrap_s, ball_map.sampler.wrap_t), (Wrap::Repeat, Wrap::Repeat));
    // The same file in the same colour space is decoded once.
    assert!(Arc::ptr_eq(&map.texture, &ball_map.texture));
    let (lo, hi) = bounds(&ball.mesh.positions);
    assert!(close3(hi - lo, Vec3::splat(1.0)), "{lo} {hi}");

    let knot = &scene.objects[2];
    assert_eq!(knot.name, "object2");
    let shiny = &scene.materials[knot.material];
    assert_eq!(shiny.name, "shiny");
    assert_eq!(shiny.kind, MaterialKind::Phong);
    assert!(close3(shiny.color, Vec3::splat(srgb(0x80))));
    assert!(close3(shiny.specular, Vec3::ONE));
    assert_eq!(shiny.shininess, 100.0);
    assert!(close3(shiny.emissive, Vec3::new(srgb(0x10), srgb(0x20), srgb(0x30))));

    let l = &scene.lights;
    assert_eq!(l.len(), 5);
    assert_eq!(l[0].kind, LightKind::Ambient);
    assert_eq!((l[0].color, l[0].intensity), (Vec3::ONE, 0.25));
    assert_eq!(l[1].kind, LightKind::Hemisphere { ground_color: Vec3::ZERO });
    assert_eq!(l[1].color, Vec3::new(0.5, 0.6, 0.7));
    assert_eq!(l[1].position, Vec3::Y);
    assert_eq!(l[2].kind, LightKind::Directional { target: Vec3::new(0.0, 1.0, 0.0) });
    assert_eq!((l[2].position, l[2].intensity), (Vec3::new(4.0, 8.0, 5.0), 2.0));
    assert_eq!(l[3].kind, LightKind::Point { distance: 12.0, decay: 1.0 });
    assert_eq!(l[3].position, Vec3::ONE);
    match l[4].kind {
        LightKind::Spot { target, angle, penumbra, distance, decay } => {
            assert_eq!(target, Vec3::ZERO);
            assert!(close(angle, PI / 6.0), "{angle}");
            assert_eq!((penumbra, distance, decay), (0.5, 0.0, 2.0));
        }
        k => panic!("{k:?}"),
    }
}

fn bounds(p: &[Vec3]) -> (Vec3, Vec3) {
    p.iter().fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), &v| (lo.min(v), hi.max(v)))
}

#[test]
fn full_scene_toml() {
    let dir = test_dir("full-toml");
    check_full(&toml_in(&dir, FULL_TOML).unwrap());
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn full_scene_json_matches_toml() {
    let dir = test_dir("full-json");
    let json = json_in(&dir, FULL_JSON).unwrap();
    check_full(&json);
    let toml = toml_in(&dir, FULL_TOML).unwrap();
    assert_eq!(json.camera, toml.camera);
    assert_eq!(json.lights, toml.lights);
    assert_eq!(json.renderer.background, toml.renderer.background);
    assert_eq!(json.materials.len(), toml.materials.len());
    for (a, b) in json.materials.iter().zip(&toml.materials) {
        assert_eq!(
            (&a.name, a.kind, a.color, a.specular, a.shininess, a.side),
            (&b.name, b.kind, b.color, b.specular, b.shininess, b.side)
        );
        assert_eq!(a.map.as_ref().map(|m| m.sampler), b.map.as_ref().map(|m| m.sampler));
    }
    for (a, b) in json.objects.iter().zip(&toml.objects) {
        assert_eq!((&a.name, a.material, a.transform), (&b.name, b.material, b.transform));
        assert_eq!(a.mesh.positions, b.mesh.positions);
    }
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn load_scene_reads_files_relative_to_their_folder() {
    let dir = test_dir("load");
    fs::write(dir.join("a.toml"), FULL_TOML).unwrap();
    fs::write(dir.join("a.json"), FULL_JSON).unwrap();
    check_full(&load_scene(&dir.join("a.toml")).unwrap());
    check_full(&load_scene(&dir.join("a.json")).unwrap());
    // Errors name the file as given.
    fs::write(dir.join("bad.toml"), "[renderer]\nwidth = 0\n").unwrap();
    let path = dir.join("bad.toml");
    let e = load_scene(&path).unwrap_err();
    assert_eq!(e.file, path.display().to_string());
    assert_eq!(e.line, Some(2));
    let e = load_scene(&dir.join("missing.toml")).unwrap_err();
    assert!(e.to_string().contains("missing.toml"), "{e}");
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn refuses_unknown_keys() {
    let t = "colour = 1\n[renderer]\nwidth = 10\n";
    refuse_toml(t, "colour", &["colour"]);
    let t = "[renderer]\nwidth = 10\nwidht = 10\n";
    refuse_toml(t, "widht", &["widht"]);
    let t = "[camera]\nfov = 10\nzoom = 2\n";
    refuse_toml(t, "zoom", &["zoom"]);
    let t = "[[objects]]\ngeometry = { type = \"box\" }\npositon = [0, 0, 0]\n";
    refuse_toml(t, "positon", &["positon"]);
    let t = "[[objects]]\nname = \"a\"\ngeometry = { type = \"box\", widht = 1 }\n";
    refuse_toml(t, "widht", &["widht"]);
    let t = "[materials.a]\ncolor = \"#ffffff\"\nmap = { path = \"tex.png\", wrapp = \"repeat\" }\n";
    refuse_toml(t, "wrapp", &["wrapp"]);
    let t = "[materials.a]\nmetalnesss = 1\n";
    refuse_toml(t, "metalnesss", &["metalnesss"]);
    let t = "[[lights]]\ntype = \"point\"\nangle = 30\n";
    refuse_toml(t, "angle", &["angle"]);
    // A multi-line inline table (TOML 1.1): the line of the field itself.
    let t = "[[objects]]\ngeometry = {\n  type = \"box\",\n  widht = 1,\n}\n";
    refuse_toml(t, "widht", &["widht"]);
}

#[test]
fn refuses_wrong_types_and_bad_values() {
    refuse_toml("[renderer]\nheight = 10\nwidth = \"big\"\n", "width", &["width"]);
    refuse_toml("[renderer]\nheight = 10\nwidth = 0\n", "width", &["width"]);
    refuse_toml("[renderer]\nwidth = 10\nheight = 100000\n", "height", &["height"]);
    let e = refuse_toml("[renderer]\nwidth = 10000\nheight = 10000\n", "width", &["width", "pixels"]);
    assert!(e.message.contains(&chiaro::MAX_IMAGE_PIXELS.to_string()), "{e}");
    refuse_toml("[camera]\nnear = 1\nfov = 0\n", "fov", &["fov"]);
    refuse_toml("[camera]\nnear = 1\nfov = 180\n", "fov", &["fov"]);
    refuse_toml("[camera]\nfov = 40\nnear = 10\nfar = 5\n", "near", &["near", "far"]);
    refuse_toml("[camera]\nfov = 40\nnear = 5\nfar = 5\n", "near", &["near", "far"]);
    refuse_toml("[camera]\nfov = 40\nnear = 0\nfar = 5\n", "near", &["near"]);
    refuse_toml("[camera]\nfov = 40\nnear = -1\n", "near", &["near"]);
    refuse_toml("[[objects]]\nname = \"b\"\ngeometry = { type = \"sphere\", radius = -1 }\n", "radius", &["radius"]);
    refuse_toml("[renderer]\nwidth = 10\nsamples = 3\n", "samples", &["samples"]);
    refuse_toml("[renderer]\nwidth = 10\nbackground = \"#12345\"\n", "background", &["background", "#12345"]);
    refuse_toml("[camera]\nfov = 40\nposition = [1, 2]\n", "position", &["position"]);
    refuse_toml("[[lights]]\ntype = \"spot\"\npenumbra = 2\n", "penumbra", &["penumbra"]);
    refuse_toml("[[lights]]\ntype = \"spot\"\ncolor = \"red\"\n", "red", &["color", "red"]);
    refuse_toml("[[lights]]\ntype = \"point\"\nintensity = 1\ndecay = -1\n", "decay", &["decay"]);
    refuse_toml("[[objects]]\ngeometry = {\n  type = \"sphere\",\n  radius = -1,\n}\n", "radius", &["radius"]);
    refuse_toml("[materials.a]\nmap = { path = \"tex.png\", anisotropy = 17 }\n", "anisotropy", &["anisotropy"]);
    refuse_toml("[materials.a]\nmap = { path = \"tex.png\", anisotropy = 0 }\n", "anisotropy", &["anisotropy"]);
}

#[test]
fn orthographic_camera_may_have_near_zero() {
    let dir = test_dir("ortho");
    let s = toml_in(&dir, "[camera]\ntype = \"orthographic\"\nleft = -2\nright = 2\nnear = 0\nfar = 10\n").unwrap();
    assert_eq!(s.camera.projection, Projection::Orthographic { left: -2.0, right: 2.0, top: 1.0, bottom: -1.0 });
    assert_eq!(s.camera.near, 0.0);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn refuses_missing_texture_and_unknown_material() {
    let t = "[materials.a]\ntype = \"basic\"\nmap = \"textures/missing.png\"\n\n[[objects]]\ngeometry = { type = \"box\" }\nmaterial = \"a\"\n";
    refuse_toml(t, "missing.png", &["missing.png", "map"]);
    let t = "[materials.a]\ntype = \"basic\"\n\n[[objects]]\ngeometry = { type = \"box\" }\nmaterial = { map = { path = \"nope/none.png\", wrap = \"repeat\" } }\n";
    refuse_toml(t, "none.png", &["nope/none.png"]);
    let t =
        "[materials.stone]\ntype = \"basic\"\n\n[[objects]]\ngeometry = { type = \"box\" }\nmaterial = \"marble\"\n";
    refuse_toml(t, "marble", &["marble", "material", "stone"]);
}

#[test]
fn json_refusals_have_lines_too() {
    let t = "{\n  \"renderer\": {\n    \"height\": 10,\n    \"widht\": 3\n  }\n}\n";
    refuse_json(t, "widht", &["widht"]);
    let t = "{\n  \"renderer\": {\n    \"height\": 10,\n    \"width\": \"big\"\n  }\n}\n";
    refuse_json(t, "width", &["width"]);
    let t = "{\n  \"renderer\": {\n    \"width\": 10,\n    \"background\": \"#12345\"\n  }\n}\n";
    refuse_json(t, "background", &["background"]);
    let t = "{\n  \"camera\": {\n    \"fov\": 180\n  }\n}\n";
    refuse_json(t, "fov", &["fov"]);
    let t = "{\n  \"materials\": {\n    \"a\": {\n      \"map\": \"gone.png\"\n    }\n  }\n}\n";
    refuse_json(t, "gone.png", &["gone.png"]);
    let t = "{\n  \"objects\": [\n    {\n      \"geometry\": { \"type\": \"box\" },\n      \"material\": \"nothing\"\n    }\n  ]\n}\n";
    refuse_json(t, "nothing", &["nothing"]);
    let t = "{\n  \"renderer\": {\n    \"width\": 10000,\n    \"height\": 10000\n  }\n}\n";
    refuse_json(t, "width", &["width", "pixels"]);
    // Fields of tagged tables (geometry, lights) are found inside the table.
    let t = "{\n  \"objects\": [\n    { \"geometry\": {\n        \"type\": \"sphere\",\n        \"radius\": -2\n    } }\n  ]\n}\n";
    refuse_json(t, "radius", &["radius"]);
    let t = "{\n  \"lights\": [\n    {\n      \"type\": \"spot\",\n      \"widht\": 1,\n      \"angle\": 30\n    }\n  ]\n}\n";
    refuse_json(t, "widht", &["widht"]);
    let t = "{\n  \"lights\": [\n    {\n      \"type\": \"point\",\n      \"position\": [1, 2],\n      \"decay\": 1\n    }\n  ]\n}\n";
    refuse_json(t, "position", &["position"]);
    let t = "{\n  \"camera\": {\n    \"near\": 9,\n    \"far\": 3\n  }\n}\n";
    refuse_json(t, "near", &["near", "far"]);
}

#[test]
fn texture_tables_map_to_samplers_and_transforms() {
    let dir = test_dir("textures");
    let t = r#"
[materials.a]
map = { path = "tex.png", wrap = "mirror", wrap_t = "clamp", mag_filter = "nearest", min_filter = "nearest_mipmap_linear", anisotropy = 16, repeat = [2, 3], offset = [0.25, 0.5], rotation = 90, center = [0.5, 0.5] }

[materials.b]
map = { path = "tex.png", wrap_s = "repeat", min_filter = "linear", color_space = "linear", repeat = 4 }
emissive_map = { path = "tex.png", min_filter = "trilinear" }

[materials.c]
map = "tex.png"

[materials.d]
map = { path = "tex.png", min_filter = "nearest", mag_filter = "linear" }
emissive_map = { path = "tex.png", min_filter = "linear_mipmap_nearest" }

[materials.e]
map = { path = "tex.png", min_filter = "nearest_mipmap_nearest" }
emissive_map = { path = "tex.png", min_filter = "linear_mipmap_linear" }

[materials.f]
type = "standard"
ao_map = { path = "tex.png", channel = 1 }
normal_map = { path = "tex.png", channel = 0 }
"#;
    let s = toml_in(&dir, t).unwrap();
    let by_name = |n: &str| s.materials.iter().find(|m| m.name == n).unwrap();

    let a = by_name("a").map.as_ref().unwrap();
    assert_eq!((a.sampler.wrap_s, a.sampler.wrap_t), (Wrap::Mirror, Wrap::Clamp));
    assert_eq!((a.sampler.mag_filter, a.sampler.min_filter), (MagFilter::Nearest, MinFilter::NearestMipmapLinear));
    assert_eq!(a.sampler.anisotropy, 16);
    assert_eq!((a.transform.repeat, a.transform.offset), (Vec2::new(2.0, 3.0), Vec2::new(0.25, 0.5)));
    assert!(close(a.transform.rotation, PI / 2.0), "{}", a.transform.rotation);
    assert_eq!(a.transform.center, Vec2::splat(0.5));
    assert_eq!(space_of(&a.texture), ColorSpace::Srgb);

    let b = by_name("b");
    let bm = b.map.as_ref().unwrap();
    assert_eq!((bm.sampler.wrap_s, bm.sampler.wrap_t), (Wrap::Repeat, Wrap::Clamp));
    assert_eq!((bm.sampler.mag_filter, bm.sampler.min_filter), (MagFilter::Linear, MinFilter::Linear));
    assert_eq!(bm.sampler.anisotropy, 1);
    assert_eq!(bm.transform.repeat, Vec2::splat(4.0));
    assert_eq!((bm.transform.offset, bm.transform.rotation, bm.transform.center), (Vec2::ZERO, 0.0, Vec2::ZERO));
    assert_eq!(space_of(&bm.texture), ColorSpace::Linear);
    let be = b.emissive_map.as_ref().unwrap();
    assert_eq!(be.sampler.min_filter, MinFilter::LinearMipmapLinear);
    assert_eq!(space_of(&be.texture), ColorSpace::Srgb);

    // A plain path: three.js defaults.
    let c = by_name("c").map.as_ref().unwrap();
    assert_eq!(c.sampler, chiaro::texture::Sampler::default());
    assert!(c.transform.is_identity());

    let d = by_name("d");
    assert_eq!(d.map.as_ref().unwrap().sampler.min_filter, MinFilter::Nearest);
    assert_eq!(d.map.as_ref().unwrap().sampler.mag_filter, MagFilter::Linear);
    assert_eq!(d.emissive_map.as_ref().unwrap().sampler.min_filter, MinFilter::LinearMipmapNearest);
    // The uv set: `channel`, 0 unless given.
    let f = by_name("f");
    assert_eq!(f.standard.ao_map.as_ref().unwrap().channel, 1);
    assert_eq!(f.normal_map.as_ref().unwrap().channel, 0);
    assert_eq!(a.channel, 0);
    refuse_toml("[materials.a]\nmap = { path = \"tex.png\", channel = 2 }\n", "channel", &["channel", "0", "1"]);
    let e = by_name("e");
    assert_eq!(e.map.as_ref().unwrap().sampler.min_filter, MinFilter::NearestMipmapNearest);
    assert_eq!(e.emissive_map.as_ref().unwrap().sampler.min_filter, MinFilter::LinearMipmapLinear);

    // One decode per file and colour space: every sRGB use shares a texture,
    // the linear one has its own.
    let srgb_uses = [a, be, c, d.map.as_ref().unwrap(), d.emissive_map.as_ref().unwrap(), e.map.as_ref().unwrap()];
    for m in srgb_uses {
        assert!(Arc::ptr_eq(&a.texture, &m.texture));
    }
    assert!(!Arc::ptr_eq(&a.texture, &bm.texture));
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn refuses_bad_texture_table_values() {
    refuse_toml("[materials.a]\nmap = { path = \"tex.png\", wrap = \"loop\" }\n", "loop", &["loop"]);
    refuse_toml("[materials.a]\nmap = { path = \"tex.png\", min_filter = \"cubic\" }\n", "cubic", &["cubic"]);
    refuse_toml("[materials.a]\nmap = { path = \"tex.png\", repeat = [1, 2, 3] }\n", "repeat", &["repeat"]);
    refuse_toml("[materials.a]\nmap = { wrap = \"repeat\" }\n", "map", &["path"]);
}

#[test]
fn scene_wide_triangle_budget_is_enforced_before_building() {
    // Each plane is 8 million triangles (under the per-object limit); the third
    // takes the scene past 16 million and is refused at its own line, at once.
    let plane = "[[objects]]\ngeometry = { type = \"plane\", width_segments = 2000, height_segments = 2000 }\n";
    let mut text = String::new();
    for i in 0..3 {
        text.push_str(&plane.replace("[[objects]]", &format!("[[objects]]\nname = \"p{i}\"")));
    }
    let third = text.match_indices("geometry").nth(2).unwrap().0;
    let marker_line = text[..third].lines().count() + 1;
    let dir = test_dir("budget");
    let start = std::time::Instant::now();
    let err = toml_in(&dir, &text).unwrap_err();
    assert_eq!(err.line, Some(marker_line), "{err}");
    assert!(err.message.contains("objects[2]") && err.message.contains("limit"), "{err}");
    // The first two planes are the same geometry, built once; the third is refused
    // from its parameters, before it is built.
    assert!(start.elapsed().as_secs() < 30);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn identical_geometry_is_built_once() {
    let text = "[[objects]]\ngeometry = { type = \"sphere\" }\n[[objects]]\ngeometry = { type = \"sphere\" }\n\
                [[objects]]\ngeometry = { type = \"sphere\", radius = 2 }\n";
    let dir = test_dir("shared-mesh");
    let scene = toml_in(&dir, text).unwrap();
    assert!(std::sync::Arc::ptr_eq(&scene.objects[0].mesh, &scene.objects[1].mesh));
    assert!(!std::sync::Arc::ptr_eq(&scene.objects[0].mesh, &scene.objects[2].mesh));
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn numbers_beyond_f32_are_refused() {
    refuse_toml("[[lights]]\ntype = \"point\"\nintensity = 1e39\n", "intensity", &["intensity"]);
    refuse_toml("[camera]\nposition = [1e39, 0, 0]\n", "position", &["position"]);
}

#[test]
fn scale_is_one_number_or_three() {
    let dir = test_dir("scale");
    let text = "[[objects]]\ngeometry = { type = \"box\" }\nscale = 0.05\n\n[[objects]]\ngeometry = { type = \"box\" }\nscale = [1, 2, 3]\n\n[[objects]]\ngeometry = { type = \"box\" }\nscale = 2\n";
    let scene = toml_in(&dir, text).unwrap();
    let scales: Vec<Vec3> = scene.objects.iter().map(|o| o.transform.scale).collect();
    assert_eq!(scales, [Vec3::splat(0.05), Vec3::new(1.0, 2.0, 3.0), Vec3::splat(2.0)]);
    let json = json_in(&dir, r#"{"objects": [{"geometry": {"type": "box"}, "scale": 0.5}]}"#).unwrap();
    assert_eq!(json.objects[0].transform.scale, Vec3::splat(0.5));
    refuse_toml("[[objects]]\ngeometry = { type = \"box\" }\nscale = [1, 2]\n", "scale", &["scale", "3 numbers"]);
    refuse_toml("[[objects]]\ngeometry = { type = \"box\" }\nscale = \"big\"\n", "scale", &["scale", "one number"]);
    fs::remove_dir_all(dir).unwrap();
}

/// Refuses `text` and checks the message names `path` and each of `words`,
/// none of `banned`, at the line and column where `key_marker` starts.
fn refused_at_key(format: SceneFormat, text: &str, key_marker: &str, path: &str, words: &[&str]) {
    let dir = test_dir("key-path");
    let err = parse_scene(text, format, &dir, "scene").unwrap_err();
    let offset = text.find(key_marker).unwrap();
    let line = text[..offset].matches('\n').count() + 1;
    let column = offset - text[..offset].rfind('\n').map_or(0, |i| i + 1) + 1;
    assert_eq!((err.line, err.column), (Some(line), Some(column)), "{err}\n{text}");
    assert!(err.message.starts_with(&format!("{path}: ")), "{err}");
    for w in words {
        assert!(err.message.contains(w), "{err} does not say {w:?}");
    }
    // Rust's type names are not words a scene file's author knows.
    for rust in ["u32", "i64", "f64", "a boolean"] {
        assert!(!err.message.contains(rust), "{err}");
    }
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn errors_name_the_key_path_line_column_and_what_is_allowed() {
    let lights = "[[lights]]\ntype = \"ambient\"\n\n[[lights]]\ntype = \"point\"\n\n[[lights]]\ntype = \"directional\"\n    cast_shadow = \"yes\"\n";
    refused_at_key(SceneFormat::Toml, lights, "cast_shadow", "lights[2].cast_shadow", &["true or false", "\"yes\""]);
    let size = "[[lights]]\ntype = \"spot\"\ncast_shadow = true\nshadow = { map_size = -1 }\n";
    refused_at_key(
        SceneFormat::Toml,
        size,
        "map_size",
        "lights[0].shadow.map_size",
        &["whole number", "1..=8192", "-1"],
    );
    let width = "[renderer]\n  width = \"800\"\n";
    refused_at_key(SceneFormat::Toml, width, "width", "renderer.width", &["whole number", "1..=16384", "\"800\""]);
    // An ambient light's cast_shadow is reported at the key, not at [[lights]].
    let ambient =
        "[[lights]]\ntype = \"directional\"\n\n[[lights]]\ntype = \"ambient\"\nintensity = 0.5\ncast_shadow = true\n";
    refused_at_key(SceneFormat::Toml, ambient, "cast_shadow", "lights[1].cast_shadow", &["cast no shadows"]);
    let camera = "[camera]\nfov = 50\nnear = \"close\"\n";
    refused_at_key(SceneFormat::Toml, camera, "near", "camera.near", &["number", "\"close\""]);
    let geometry = "[[objects]]\ngeometry = { type = \"sphere\", width_segments = 2.5 }\n";
    refused_at_key(
        SceneFormat::Toml,
        geometry,
        "width_segments",
        "objects[0].geometry.width_segments",
        &["whole number"],
    );
    let json = "{\"lights\": [{\"type\": \"ambient\"},\n {\"type\": \"point\", \"cast_shadow\": \"yes\"}]}";
    refused_at_key(SceneFormat::Json, json, "\"cast_shadow\"", "lights[1].cast_shadow", &["true or false"]);
}

/// The scene file reads the library's own enums (no mirror copies): every
/// name, and each alias, maps to its variant; an unknown name lists the names.
#[test]
fn enum_keys_use_the_librarys_names() {
    use chiaro::{NormalMapType, ShadowType, TangentSource, ToneMapping};
    let dir = test_dir("enum_names");
    for (name, kind) in [
        ("basic", ShadowType::Basic),
        ("pcf-soft", ShadowType::PcfSoft),
        ("pcf_soft", ShadowType::PcfSoft),
        ("vsm", ShadowType::Vsm),
        ("pcss", ShadowType::Pcss),
    ] {
        let s = toml_in(&dir, &format!("[renderer]\nshadow_map = {{ enabled = true, type = \"{name}\" }}\n")).unwrap();
        assert_eq!(s.renderer.shadow_map.kind, kind, "{name}");
    }
    for (name, tone) in [
        ("aces", ToneMapping::Aces),
        ("agx", ToneMapping::Agx),
        ("neutral", ToneMapping::Neutral),
        ("reinhard", ToneMapping::Reinhard),
    ] {
        let s = toml_in(&dir, &format!("[renderer]\ntone_mapping = \"{name}\"\n")).unwrap();
        assert_eq!(s.renderer.tone_mapping, tone, "{name}");
    }
    let material = |keys: &str| {
        let text = format!(
            "[materials.m]\ntype = \"lambert\"\nside = \"double\"\n{keys}\n[[objects]]\ngeometry = {{ type = \"plane\" }}\nmaterial = \"m\"\n"
        );
        toml_in(&dir, &text)
    };
    let s = material("normal_map_type = \"object\"\ntangents = \"mikktspace\"\nbump_filter = \"bicubic\"").unwrap();
    let m = &s.materials[s.objects[0].material];
    assert_eq!((m.kind, m.side), (MaterialKind::Lambert, Side::Double));
    assert_eq!((m.normal_map_type, m.tangents), (NormalMapType::Object, TangentSource::MikkTSpace));
    assert_eq!(m.bump_filter, chiaro::texture::BumpFilter::Bicubic);
    let s = material("tangents = \"mikkt_space\"").unwrap();
    assert_eq!(s.materials[s.objects[0].material].tangents, TangentSource::MikkTSpace);
    let e = material("tangents = \"bitangent\"").unwrap_err().to_string();
    assert!(e.contains("tangents") && e.contains("mikktspace") && e.contains("derivative"), "{e}");
}
