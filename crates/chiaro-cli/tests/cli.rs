//! The `chiaro` binary end to end: refusals write nothing, renders write what
//! was asked, overrides take effect, output is deterministic, and the committed
//! examples match what `chiaro demo` writes.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

use chiaro_io::image::{Rgba8Image, read_image};

fn chiaro() -> Command {
    Command::new(env!("CARGO_BIN_EXE_chiaro"))
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// A fresh, empty directory for one test, with `tex.png` and an empty `out/`.
fn test_dir(name: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("chiaro-cli-{name}-{}-{n}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(dir.join("out")).unwrap();
    let rgba: Vec<u8> = (0..8 * 8).flat_map(|i| [(i * 4) as u8, 200, 30, 255]).collect();
    chiaro_io::image::write_png_rgba8(&dir.join("tex.png"), 8, 8, &rgba).unwrap();
    dir
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("run chiaro")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_ok(o: &Output) {
    assert!(o.status.success(), "chiaro failed: {}", stderr(o));
}

/// 1-based line of the first line containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap_or_else(|| panic!("{needle:?} not in the text")) + 1
}

/// A small scene around `body`, so that a good file renders quickly.
const GOOD: &str = r##"[renderer]
width = 64
height = 48
background = "#203040"

[camera]
fov = 50
near = 0.1
far = 100
position = [0, 1, 4]
look_at = [0, 0, 0]

[materials.tex]
type = "lambert"
map = "tex.png"

[[objects]]
name = "box"
geometry = { type = "box" }
material = "tex"

[[lights]]
type = "directional"
position = [1, 2, 3]
"##;

/// Renders `text` (written as `scene.EXT`) and expects a refusal naming the
/// line holding `marker` and each of `words`; then checks that nothing was written.
fn expect_refusal(name: &str, ext: &str, text: &str, marker: &str, words: &[&str]) {
    let dir = test_dir(name);
    let scene = dir.join(format!("scene.{ext}"));
    fs::write(&scene, text).unwrap();
    let out = dir.join("out");
    let o = run(chiaro()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(out.join("image.png"))
        .args(["--aov", &format!("depth={}", out.join("depth.npy").display())])
        .args(["--metadata", &out.join("meta.json").display().to_string()])
        .args(["--threads", "1"]));
    let err = stderr(&o);
    assert!(!o.status.success(), "accepted:\n{text}\nstderr: {err}");
    let line = line_of(text, marker);
    let at = format!("{}:{line}:", scene.display());
    assert!(err.contains(&at), "stderr does not name {at:?}: {err}");
    for w in words {
        assert!(err.contains(w), "stderr does not name {w:?}: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
    assert!(entries(&out).is_empty(), "left behind: {:?}", entries(&out));
    assert_eq!(entries(&dir), ["out".to_string(), format!("scene.{ext}"), "tex.png".into()]);
    fs::remove_dir_all(dir).unwrap();
}

fn with(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from:?}");
    text.replacen(from, to, 1)
}

#[test]
fn the_good_scene_renders() {
    let dir = test_dir("good");
    fs::write(dir.join("scene.toml"), GOOD).unwrap();
    let o = run(chiaro().arg("render").arg(dir.join("scene.toml")).arg("-o").arg(dir.join("out/a.png")));
    assert_ok(&o);
    let img = read_image(&dir.join("out/a.png")).unwrap();
    assert_eq!((img.width, img.height), (64, 48));
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn scene_refusals_write_nothing() {
    let cases: &[(&str, String, &str, &[&str])] = &[
        ("top-key", format!("colour = 1\n{GOOD}"), "colour", &["colour"]),
        ("renderer-key", with(GOOD, "height = 48\n", "height = 48\nwidht = 3\n"), "widht", &["widht"]),
        (
            "object-key",
            with(GOOD, "material = \"tex\"\n", "material = \"tex\"\npositon = [0, 0, 0]\n"),
            "positon",
            &["positon"],
        ),
        ("geometry-key", with(GOOD, "{ type = \"box\" }", "{ type = \"box\", widht = 2 }"), "widht", &["widht"]),
        (
            "texture-key",
            with(GOOD, "map = \"tex.png\"", "map = { path = \"tex.png\", wrapp = \"repeat\" }"),
            "wrapp",
            &["wrapp"],
        ),
        ("wrong-type", with(GOOD, "width = 64", "width = \"big\""), "big", &["width"]),
        (
            "missing-texture",
            with(GOOD, "map = \"tex.png\"", "map = \"textures/absent.png\""),
            "absent.png",
            &["textures/absent.png"],
        ),
        ("unknown-material", with(GOOD, "material = \"tex\"", "material = \"marble\""), "marble", &["marble"]),
        ("width-0", with(GOOD, "width = 64", "width = 0"), "width", &["width"]),
        ("height-huge", with(GOOD, "height = 48", "height = 100000"), "height", &["height"]),
        (
            "too-many-pixels",
            with(&with(GOOD, "width = 64", "width = 10000"), "height = 48", "height = 10000"),
            "width",
            &["width", "pixels"],
        ),
        ("fov-0", with(GOOD, "fov = 50", "fov = 0"), "fov", &["fov"]),
        ("fov-180", with(GOOD, "fov = 50", "fov = 180"), "fov", &["fov"]),
        ("near-far", with(GOOD, "near = 0.1", "near = 200"), "near", &["near", "far"]),
        ("near-0", with(GOOD, "near = 0.1", "near = 0"), "near", &["near"]),
        ("radius", with(GOOD, "{ type = \"box\" }", "{ type = \"sphere\", radius = -1 }"), "radius", &["radius"]),
        ("samples-3", with(GOOD, "height = 48\n", "height = 48\nsamples = 3\n"), "samples", &["samples"]),
        ("bad-colour", with(GOOD, "\"#203040\"", "\"#12345\""), "#12345", &["background", "#12345"]),
        ("vector-length", with(GOOD, "position = [0, 1, 4]", "position = [1, 2]"), "[1, 2]", &["position"]),
        (
            "anisotropy",
            with(GOOD, "map = \"tex.png\"", "map = { path = \"tex.png\", anisotropy = 17 }"),
            "anisotropy",
            &["anisotropy"],
        ),
    ];
    for (name, text, marker, words) in cases {
        expect_refusal(name, "toml", text, marker, words);
    }
}

#[test]
fn json_scene_refusals_write_nothing() {
    let good = "{\n  \"renderer\": {\n    \"width\": 32,\n    \"height\": 24\n  },\n  \"objects\": [\n    {\n      \"geometry\": { \"type\": \"box\" },\n      \"material\": { \"map\": \"tex.png\" }\n    }\n  ]\n}\n";
    let dir = test_dir("json-good");
    fs::write(dir.join("scene.json"), good).unwrap();
    assert_ok(&run(chiaro().arg("render").arg(dir.join("scene.json")).arg("-o").arg(dir.join("out/a.png"))));
    assert_eq!(entries(&dir.join("out")), ["a.png"]);
    fs::remove_dir_all(dir).unwrap();

    expect_refusal("json-key", "json", &with(good, "\"height\"", "\"hieght\""), "hieght", &["hieght"]);
    expect_refusal("json-type", "json", &with(good, "32", "\"big\""), "big", &["width"]);
    expect_refusal("json-texture", "json", &with(good, "\"tex.png\"", "\"gone.png\""), "gone.png", &["gone.png"]);
    expect_refusal(
        "json-geometry",
        "json",
        &with(good, "\"type\": \"box\"", "\"type\": \"box\", \"depht\": 1"),
        "depht",
        &["depht"],
    );
}

/// Runs `render` on the good scene with extra arguments and expects a refusal
/// whose message holds each of `words`, with nothing written.
fn expect_arg_refusal(name: &str, args: &[&str], words: &[&str]) {
    let dir = test_dir(name);
    fs::write(dir.join("scene.toml"), GOOD).unwrap();
    let out = dir.join("out");
    let mut cmd = chiaro();
    cmd.current_dir(&out).arg("render").arg(dir.join("scene.toml"));
    if !args.contains(&"-o") {
        cmd.arg("-o").arg(out.join("image.png"));
    }
    if !args.contains(&"--metadata") {
        cmd.args(["--metadata", &out.join("meta.json").display().to_string()]);
    }
    let o = run(cmd.args(args));
    let err = stderr(&o);
    assert!(!o.status.success(), "accepted {args:?}: {err}");
    for w in words {
        assert!(err.contains(w), "stderr does not name {w:?}: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
    assert!(entries(&out).is_empty(), "{args:?} left behind: {:?}", entries(&out));
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn bad_arguments_write_nothing() {
    expect_arg_refusal("aov-name", &["--aov", "colour=c.npy"], &["colour"]);
    expect_arg_refusal("aov-ext", &["--aov", "depth=depth.tiff"], &["depth.tiff"]);
    expect_arg_refusal("aov-form", &["--aov", "depth"], &["NAME=PATH"]);
    expect_arg_refusal("aov-one-bad", &["--aov", "depth=d.npy", "--aov", "uv=uv.jpg"], &["uv.jpg"]);
    expect_arg_refusal("samples", &["--samples", "3"], &["--samples", "3"]);
    expect_arg_refusal("width-0", &["--width", "0"], &["0"]);
    expect_arg_refusal("too-big", &["--width", "16384", "--height", "16384"], &["16384"]);
    expect_arg_refusal("out-ext", &["-o", "image.jpg"], &["image.jpg"]);
    expect_arg_refusal("meta-ext", &["--metadata", "meta.txt"], &["meta.txt"]);

    // A pass that cannot be written (its folder is missing) fails the run
    // before rendering (tests/hostile.rs: existing files are kept too).
    expect_arg_refusal("aov-unwritable", &["--aov", "depth=d.npy", "--aov", "uv=no/such/dir/uv.npy"], &["uv.npy"]);
    expect_arg_refusal("meta-unwritable", &["--aov", "depth=d.npy", "--metadata", "no/such/meta.json"], &["meta.json"]);

    let dir = test_dir("no-scene");
    let out = dir.join("out");
    let missing = dir.join("nothing-here.toml");
    let o = run(chiaro().current_dir(&out).arg("render").arg(&missing).arg("-o").arg(out.join("x.png")));
    assert!(!o.status.success());
    assert!(stderr(&o).contains(&missing.display().to_string()), "{}", stderr(&o));
    assert!(entries(&out).is_empty());
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn environment_path_is_relative_to_the_current_folder_and_keeps_the_background() {
    let dir = test_dir("env-cwd");
    fs::create_dir_all(dir.join("scenes")).unwrap();
    let scene = "[renderer]\nwidth = 16\nheight = 12\n[environment]\nsource = \"neutral\"\nbackground = true\n";
    fs::write(dir.join("scenes/s.toml"), scene).unwrap();
    // A uniform sky of linear (1, 0, 0) in the current folder: flat RGBE
    // scanlines, m * 2^(e - 136) = 128 * 2^-7.
    let mut hdr = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 4\n".to_vec();
    for _ in 0..8 {
        hdr.extend_from_slice(&[128, 0, 0, 129]);
    }
    fs::write(dir.join("sky.hdr"), hdr).unwrap();
    let o = run(chiaro().current_dir(&dir).args([
        "render",
        "scenes/s.toml",
        "--environment",
        "sky.hdr",
        "-o",
        "out/a.png",
    ]));
    assert_ok(&o);
    // Nothing is drawn: every pixel is the replaced environment, shown as the
    // scene's `background = true` asks.
    let img = read_image(&dir.join("out/a.png")).unwrap();
    assert!(img.pixels.chunks(4).all(|p| p[..3] == [255, 0, 0]), "{:?}", &img.pixels[..4]);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_scene_without_lights_is_warned_about() {
    let dir = test_dir("no-lights");
    let unlit = &GOOD[..GOOD.find("[[lights]]").unwrap()];
    for (name, text, warned) in [("unlit.toml", unlit, true), ("lit.toml", GOOD, false)] {
        fs::write(dir.join(name), text).unwrap();
        let o = run(chiaro().arg("render").arg(dir.join(name)).arg("-o").arg(dir.join("out/a.png")));
        assert_ok(&o);
        let err = stderr(&o);
        assert_eq!(err.contains("warning"), warned, "{name}: {err}");
        if warned {
            assert!(err.contains("no lights") && err.contains("[[lights]]"), "{err}");
        }
    }
    fs::remove_dir_all(dir).unwrap();
}

/// The shape in an `.npy` header.
fn npy_shape(path: &Path) -> (String, Vec<usize>) {
    let bytes = fs::read(path).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY", "{}", path.display());
    let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap();
    let descr = header.split("'descr': '").nth(1).unwrap().split('\'').next().unwrap().to_string();
    let shape = header.split("'shape': (").nth(1).unwrap().split(')').next().unwrap();
    let shape: Vec<usize> =
        shape.split(',').map(str::trim).filter(|s| !s.is_empty()).map(|s| s.parse().unwrap()).collect();
    // Both kinds written (<f4, <u4) are 4 bytes a value.
    assert_eq!(bytes.len(), 10 + len + shape.iter().product::<usize>() * 4, "{}", path.display());
    (descr, shape)
}

#[test]
fn render_writes_image_passes_and_metadata() {
    let dir = test_dir("passes");
    let out = dir.join("out");
    let scene = repo().join("examples/primitives.toml");
    let p = |n: &str| out.join(n).display().to_string();
    let mut cmd = chiaro();
    cmd.arg("render").arg(&scene).args(["-o", &p("image.png"), "--width", "160", "--height", "90"]);
    for (name, file) in [
        ("color", "color.npy"),
        ("depth", "depth.npy"),
        ("uv", "uv.npy"),
        ("normal", "normal.npy"),
        ("object_id", "id.npy"),
        ("albedo", "albedo.npy"),
        ("depth", "depth.exr"),
        ("color", "color.exr"),
        ("uv", "uv.png"),
        ("object_id", "id.png"),
        ("normal", "normal.png"),
    ] {
        cmd.args(["--aov", &format!("{name}={}", p(file))]);
    }
    cmd.args(["--metadata", &p("meta.json")]);
    assert_ok(&run(&mut cmd));

    let mut expected = vec![
        "albedo.npy",
        "color.exr",
        "color.npy",
        "depth.exr",
        "depth.npy",
        "id.npy",
        "id.png",
        "image.png",
        "meta.json",
        "normal.npy",
        "normal.png",
        "uv.npy",
        "uv.png",
    ];
    expected.sort();
    assert_eq!(entries(&out), expected);

    let img = read_image(&out.join("image.png")).unwrap();
    assert_eq!((img.width, img.height), (160, 90));
    for (file, descr, shape) in [
        ("color.npy", "<f4", vec![90, 160, 3]),
        ("depth.npy", "<f4", vec![90, 160]),
        ("uv.npy", "<f4", vec![90, 160, 2]),
        ("normal.npy", "<f4", vec![90, 160, 3]),
        ("id.npy", "<u4", vec![90, 160]),
        ("albedo.npy", "<f4", vec![90, 160, 3]),
    ] {
        assert_eq!(npy_shape(&out.join(file)), (descr.to_string(), shape), "{file}");
    }
    for file in ["depth.exr", "color.exr"] {
        let bytes = fs::read(out.join(file)).unwrap();
        assert_eq!(&bytes[..4], &[0x76, 0x2f, 0x31, 0x01], "{file} is not OpenEXR");
    }
    for file in ["uv.png", "id.png", "normal.png"] {
        let v = read_image(&out.join(file)).unwrap();
        assert_eq!((v.width, v.height), (160, 90), "{file}");
    }

    let meta: serde_json::Value = serde_json::from_str(&fs::read_to_string(out.join("meta.json")).unwrap()).unwrap();
    assert_eq!(meta["width"], 160);
    assert_eq!(meta["height"], 90);
    assert_eq!(meta["samples"], 4);
    assert_eq!(meta["perspective_correct"], true);
    let names: Vec<&str> = meta["objects"].as_array().unwrap().iter().map(|o| o["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["floor", "box", "sphere", "cylinder", "torus", "knot"]);
    for (i, o) in meta["objects"].as_array().unwrap().iter().enumerate() {
        assert_eq!(o["id"], i);
    }
    assert_eq!(meta["passes"].as_array().unwrap().len(), 11);
    assert!(meta["triangles"].as_u64().unwrap() > 0);
    fs::remove_dir_all(dir).unwrap();
}

fn render_checker(dir: &Path, name: &str, extra: &[&str]) -> Rgba8Image {
    let path = dir.join(name);
    let mut cmd = chiaro();
    cmd.arg("render").arg(repo().join("examples/checker-floor.toml")).arg("-o").arg(&path);
    cmd.args(["--threads", "2"]).args(extra);
    assert_ok(&run(&mut cmd));
    read_image(&path).unwrap()
}

#[test]
fn overrides_take_effect() {
    let dir = test_dir("overrides");
    let small = &["--width", "160", "--height", "90"];
    let base = render_checker(&dir, "base.png", small);
    assert_eq!((base.width, base.height), (160, 90));
    let other = render_checker(&dir, "other.png", &["--width", "96", "--height", "120"]);
    assert_eq!((other.width, other.height), (96, 120));

    // Affine interpolation bends the checker: many pixels change.
    let affine = render_checker(&dir, "affine.png", &[small as &[&str], &["--affine"]].concat());
    assert_eq!((affine.width, affine.height), (160, 90));
    let changed = base.pixels.chunks(4).zip(affine.pixels.chunks(4)).filter(|(a, b)| a != b).count();
    assert!(changed > 160 * 90 / 50, "only {changed} pixels differ with --affine");

    // --samples 1 turns the scene's 4x MSAA off: edges change, and metadata says so.
    let meta = dir.join("meta.json");
    let meta_s = meta.display().to_string();
    let one = render_checker(&dir, "one.png", &[small as &[&str], &["--samples", "1", "--metadata", &meta_s]].concat());
    let m: serde_json::Value = serde_json::from_str(&fs::read_to_string(&meta).unwrap()).unwrap();
    assert_eq!(m["samples"], 1);
    assert_eq!(m["perspective_correct"], true);
    assert_ne!(one.pixels, base.pixels);
    render_checker(
        &dir,
        "affine16.png",
        &[small as &[&str], &["--samples", "16", "--affine", "--metadata", &meta_s]].concat(),
    );
    let m: serde_json::Value = serde_json::from_str(&fs::read_to_string(&meta).unwrap()).unwrap();
    assert_eq!((m["samples"].as_u64(), m["perspective_correct"].as_bool()), (Some(16), Some(false)));
    assert_eq!((m["width"].as_u64(), m["height"].as_u64()), (Some(160), Some(90)));
    fs::remove_dir_all(dir).unwrap();
}

/// Mean absolute difference of two equally sized regions' RGB values.
fn mean_difference(a: &Rgba8Image, ax: u32, b: &Rgba8Image, bx: u32, y: std::ops::Range<u32>, w: u32) -> f64 {
    let mut sum = 0u64;
    let mut n = 0u64;
    for yy in y {
        for x in 0..w {
            let (p, q) = (a.pixel(ax + x, yy), b.pixel(bx + x, yy));
            sum += (0..3).map(|c| (p[c] as i64 - q[c] as i64).unsigned_abs()).sum::<u64>();
            n += 3;
        }
    }
    sum as f64 / n as f64
}

fn lecture_figures_show_what_they_teach(dir: &Path) {
    // Perspective vs affine: two labelled halves (the label's dark box at the
    // top left of each), and the affine half differs wholesale (its checker
    // lines bend at the diagonal).
    let pa = read_image(&dir.join("texture-perspective-vs-affine.png")).unwrap();
    let half = (pa.width - 8) / 2;
    assert_eq!(&pa.pixel(9, 9)[..3], &[20, 20, 24]);
    assert_eq!(&pa.pixel(half + 8 + 9, 9)[..3], &[20, 20, 24]);
    let d = mean_difference(&pa, 0, &pa, half + 8, 40..pa.height, half);
    assert!(d > 10.0, "affine and perspective halves differ by only {d}");
    // Stone wall: the light's sweep changes the mapped cubes' shading.
    let (first, last) =
        (read_image(&dir.join("stone-wall-0.png")).unwrap(), read_image(&dir.join("stone-wall-3.png")).unwrap());
    for (name, x) in [("bump", 400), ("normal map", 620)] {
        let d = mean_difference(&first, x, &last, x, 120..300, 160);
        assert!(d > 5.0, "{name} cube: frames 0 and 3 differ by only {d}");
    }
    // The filter contact sheet: five labelled 400x300 tiles, three and two.
    let sheet = read_image(&dir.join("shadows-filters.png")).unwrap();
    assert_eq!((sheet.width, sheet.height), (3 * 400 + 16, 2 * 300 + 8));
    for i in 0..5 {
        let (x, y) = ((i % 3) * 408, (i / 3) * 308);
        assert_eq!(&sheet.pixel(x + 7, y + 7)[..3], &[20, 20, 24], "tile {i} has no label");
    }
}

/// Every file under `dir` (relative path, bytes), sorted.
fn tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        for e in fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.push((p.strip_prefix(root).unwrap().display().to_string(), fs::read(&p).unwrap()));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

fn demo(dir: &Path, threads: &str) -> Vec<(String, Vec<u8>)> {
    assert_ok(&run(chiaro().arg("demo").arg("-o").arg(dir).args(["--threads", threads])));
    tree(dir)
}

fn names(t: &[(String, Vec<u8>)]) -> Vec<&str> {
    t.iter().map(|(n, _)| n.as_str()).collect()
}

#[test]
fn demo_is_deterministic_and_matches_the_examples() {
    let dir = test_dir("demo");
    let one = demo(&dir.join("t1"), "1");
    let two = demo(&dir.join("t2"), "2");
    let again = demo(&dir.join("t1-again"), "1");
    assert!(one.len() >= 10, "{:?}", names(&one));
    assert_eq!(names(&one), names(&two));
    for ((name, a), (_, b)) in one.iter().zip(&two) {
        assert!(a == b, "{name} differs between --threads 1 and 2");
    }
    for ((name, a), (_, b)) in one.iter().zip(&again) {
        assert!(a == b, "{name} differs between two runs with --threads 1");
    }
    // No temporary files left behind.
    assert!(names(&one).iter().all(|n| !n.contains(".tmp")), "{:?}", names(&one));
    lecture_figures_show_what_they_teach(&dir.join("t1"));

    // The committed textures and scene files are exactly what the demo writes.
    let examples = repo().join("examples");
    let committed: Vec<_> = tree(&examples.join("textures"));
    let written: Vec<_> = tree(&dir.join("t1/textures"));
    assert_eq!(names(&committed), names(&written));
    for ((name, a), (_, b)) in committed.iter().zip(&written) {
        assert!(a == b, "examples/textures/{name} differs from what `chiaro demo` writes");
    }
    let mut scenes: Vec<String> = entries(&examples).into_iter().filter(|n| n.ends_with(".toml")).collect();
    scenes.sort();
    assert!(!scenes.is_empty());
    for s in &scenes {
        let demo_copy = dir.join("t1").join(s);
        assert!(demo_copy.exists(), "the demo does not write examples/{s}");
        assert_eq!(fs::read(examples.join(s)).unwrap(), fs::read(demo_copy).unwrap(), "{s}");
    }
    fs::remove_dir_all(dir).unwrap();
}
