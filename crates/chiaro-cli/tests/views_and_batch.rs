//! Many views and many jobs: an orbit equals the single renders it stands
//! for, named and intrinsics cameras in scene files land points where K says,
//! and `chiaro batch` reports bad lines, goes on, and resumes after a kill
//! without redoing or corrupting anything.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use chiaro_io::image::read_image;

fn chiaro() -> Command {
    Command::new(env!("CARGO_BIN_EXE_chiaro"))
}

fn gltf(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../chiaro-io/tests/data/gltf").join(rel).canonicalize().unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chiaro-views-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn ok(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    err
}

fn render(dir: &Path, args: &[&str]) -> String {
    ok(&chiaro().current_dir(dir).arg("render").args(args).output().unwrap())
}

const BOX: &str = "BoxTextured/BoxTextured.glb";

#[test]
fn an_orbit_equals_the_single_renders_it_stands_for() {
    let dir = tmp("orbit");
    let model = gltf(BOX);
    let m = model.to_str().unwrap();
    let size = ["--width", "64", "--height", "48"];
    render(
        &dir,
        &[&[m, "-o", "orbit.png", "--orbit", "4", "--elevation", "20", "--aov", "depth=d.npy"], &size[..]].concat(),
    );
    for i in 0..4 {
        let az = (90 * i).to_string();
        let single = format!("single{i}.png");
        render(
            &dir,
            &[&[m, "-o", &single, "--azimuth", &az, "--elevation", "20", "--aov", "depth=sd.npy"], &size[..]].concat(),
        );
        let a = fs::read(dir.join(format!("orbit_{i:04}.png"))).unwrap();
        assert_eq!(a, fs::read(dir.join(&single)).unwrap(), "view {i} differs from --azimuth {az}");
        assert_eq!(fs::read(dir.join(format!("d_{i:04}.npy"))).unwrap(), fs::read(dir.join("sd.npy")).unwrap());
    }
    // The four views differ: the camera moved.
    assert_ne!(fs::read(dir.join("orbit_0000.png")).unwrap(), fs::read(dir.join("orbit_0001.png")).unwrap());
}

#[test]
fn a_scene_file_orbit_turns_its_camera_about_look_at() {
    let dir = tmp("scene-orbit");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/primitives.toml").canonicalize().unwrap();
    let s = scene.to_str().unwrap();
    let size = ["--width", "64", "--height", "48"];
    render(&dir, &[&[s, "-o", "v_%02d.png", "--orbit", "3", "--metadata", "m.json"], &size[..]].concat());
    render(&dir, &[&[s, "-o", "one.png", "--azimuth", "120"], &size[..]].concat());
    assert_eq!(fs::read(dir.join("v_01.png")).unwrap(), fs::read(dir.join("one.png")).unwrap());
    // Each view keeps the camera's distance to look_at, 120° apart.
    let meta: serde_json::Value = serde_json::from_slice(&fs::read(dir.join("m.json")).unwrap()).unwrap();
    let views = meta["views"].as_array().unwrap();
    assert_eq!(views.len(), 3);
    let pos = |v: &serde_json::Value| -> [f64; 3] {
        let p = v["position"].as_array().unwrap();
        [p[0].as_f64().unwrap(), p[1].as_f64().unwrap(), p[2].as_f64().unwrap()]
    };
    let look: Vec<f64> = views[0]["look_at"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let rel = |p: [f64; 3]| [p[0] - look[0], p[1] - look[1], p[2] - look[2]];
    let (a, b) = (rel(pos(&views[0])), rel(pos(&views[1])));
    let len = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    assert!((len(a) - len(b)).abs() < 1e-4);
    let angle = (a[0] * b[0] + a[2] * b[2]) / (a[0].hypot(a[2]) * b[0].hypot(b[2]));
    assert!((angle - (120f64).to_radians().cos()).abs() < 1e-4, "cos = {angle}");
    // The metadata says what a dataset needs.
    assert_eq!(meta["views"][2]["files"][0]["path"], "v_02.png");
    for key in ["K", "world_from_camera_opencv", "world_from_camera_opengl", "projection_matrix", "near", "far"] {
        assert!(!views[0][key].is_null(), "{key}");
    }
    assert_eq!(meta["seed"], 0);
}

/// A scene with a small sphere at each of `points`, seen by intrinsics cameras.
fn intrinsics_scene(points: &[[f32; 3]], cameras: &str) -> String {
    let mut s = String::from("[renderer]\nwidth = 96\nheight = 64\n\n[materials.m]\ntype = \"basic\"\n\n");
    for p in points {
        s += &format!(
            "[[objects]]\ngeometry = {{ type = \"sphere\", radius = 0.05, width_segments = 24, height_segments = 12 }}\n\
             material = \"m\"\nposition = [{}, {}, {}]\n\n",
            p[0], p[1], p[2]
        );
    }
    s + cameras
}

/// The centroid of each object's pixels in the object_id pass.
fn centroids(ids: &Path, objects: usize) -> Vec<(f64, f64)> {
    let bytes = fs::read(ids).unwrap();
    // .npy: a header then u32 values, (H, W).
    let header = u16::from_le_bytes([bytes[8], bytes[9]]) as usize + 10;
    let data: Vec<u32> = bytes[header..].chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect();
    let (w, h) = (96usize, 64usize);
    assert_eq!(data.len(), w * h);
    let mut acc = vec![(0.0, 0.0, 0.0); objects];
    for y in 0..h {
        for x in 0..w {
            let id = data[y * w + x];
            if (id as usize) < objects {
                let a = &mut acc[id as usize];
                *a = (a.0 + x as f64, a.1 + y as f64, a.2 + 1.0);
            }
        }
    }
    acc.iter().map(|a| (a.0 / a.2, a.1 / a.2)).collect()
}

#[test]
fn intrinsics_cameras_put_points_where_k_says_in_both_conventions() {
    let dir = tmp("intrinsics");
    let points = [[0.0, 0.0, 0.0], [0.4, 0.2, 0.1], [-0.5, -0.25, -0.2]];
    // Camera at (0, 0, 3) looking at the origin. OpenCV axes: x right, y down, z forward.
    let (fx, fy, cx, cy) = (80.0, 80.0, 47.5, 31.5);
    let cams = format!(
        "[[cameras]]\nname = \"cv\"\ntype = \"intrinsics\"\nfx = {fx}\nfy = {fy}\ncx = {cx}\ncy = {cy}\nconvention = \"opencv\"\n\
         pose = [[1, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 3], [0, 0, 0, 1]]\n\n\
         [[cameras]]\nname = \"gl\"\ntype = \"intrinsics\"\nfx = {fx}\nfy = {fy}\ncx = {cx}\ncy = {cy}\nconvention = \"opengl\"\n\
         pose = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 3], [0, 0, 0, 1]]\n\n\
         [[cameras]]\nname = \"shifted\"\ntype = \"intrinsics\"\nfx = {fx}\nfy = {fy}\ncx = {}\ncy = {cy}\nconvention = \"opencv\"\n\
         pose = [[1, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 3], [0, 0, 0, 1]]\n",
        cx + 8.0
    );
    fs::write(dir.join("k.toml"), intrinsics_scene(&points, &cams)).unwrap();
    render(
        &dir,
        &["k.toml", "-o", "k_%d.png", "--all-cameras", "--aov", "object_id=id_%d.npy", "--metadata", "m.jsonl"],
    );
    // The two conventions describe one view: the same bytes.
    assert_eq!(fs::read(dir.join("k_0.png")).unwrap(), fs::read(dir.join("k_1.png")).unwrap());
    let seen = centroids(&dir.join("id_0.npy"), points.len());
    for (p, c) in points.iter().zip(&seen) {
        // OpenCV camera coordinates of the point: x right, y down, z forward.
        let (xc, yc, zc) = (p[0] as f64, -p[1] as f64, 3.0 - p[2] as f64);
        let (u, v) = (fx * xc / zc + cx, fy * yc / zc + cy);
        // A sphere's image centroid is off its centre's projection by a
        // fraction of a pixel at this size (r = 0.05 at z ≈ 3).
        assert!((c.0 - u).abs() < 0.5 && (c.1 - v).abs() < 0.5, "point {p:?}: K says ({u:.2}, {v:.2}), seen {c:?}");
    }
    // A principal point 8 px to the right moves the image 8 px to the right.
    let shifted = centroids(&dir.join("id_2.npy"), points.len());
    for (a, b) in seen.iter().zip(&shifted) {
        assert!((b.0 - a.0 - 8.0).abs() < 0.05 && (b.1 - a.1).abs() < 0.05, "{a:?} -> {b:?}");
    }
    // The metadata lines carry K and both poses.
    let lines = fs::read_to_string(dir.join("m.jsonl")).unwrap();
    let first: serde_json::Value = serde_json::from_str(lines.lines().next().unwrap()).unwrap();
    assert_eq!(first["name"], "cv");
    assert_eq!(first["K"][0][2], cx);
    assert_eq!(first["world_from_camera_opencv"][2][3], 3.0);
    assert_eq!(lines.lines().count(), 3);
}

#[test]
fn camera_choices_are_checked() {
    let dir = tmp("camera-errors");
    fs::write(dir.join("k.toml"), intrinsics_scene(&[[0.0; 3]], "[[cameras]]\nname = \"a\"\nposition = [0, 0, 3]\n"))
        .unwrap();
    let run = |args: &[&str]| chiaro().current_dir(&dir).arg("render").args(args).output().unwrap();
    let o = run(&["k.toml", "--camera", "b"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("--camera b") && err.contains("has: a"), "{err}");
    let o = run(&["k.toml", "--orbit", "3", "--camera", "a"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--orbit and --camera"));
    fs::write(dir.join("bad.toml"), "[[cameras]]\nname = \"a\"\ntype = \"intrinsics\"\nfx = 10\n").unwrap();
    let o = run(&["bad.toml"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("needs fx, fy, cx and cy") && err.contains("bad.toml:2"), "{err}");
    assert!(!dir.join("bad.png").exists() && !dir.join("k.png").exists());
}

/// A jobs file: one good orbit, a bad line, a missing asset, two more good jobs on the same asset.
fn jobs(model: &str) -> String {
    [
        format!(r#"{{"scene": "{model}", "output": "box/o_%04d.png", "orbit": 3, "width": 48, "height": 32, "passes": {{"depth": "box/d_%04d.npy"}}}}"#),
        "{\"scene\": ".to_string(),
        r#"{"scene": "missing.glb", "output": "m.png"}"#.to_string(),
        String::new(),
        format!(r#"{{"scene": "{model}", "output": "box/front.png", "width": 48, "height": 32}}"#),
        format!(r#"{{"scene": "{model}", "output": "box/top.png", "view": "top", "width": 48, "height": 32, "metadata": "box/top.jsonl"}}"#),
    ]
    .join("\n")
}

#[test]
fn batch_renders_the_good_jobs_reports_the_bad_by_line_and_resumes() {
    let dir = tmp("batch");
    fs::copy(gltf(BOX), dir.join("box.glb")).unwrap();
    fs::write(dir.join("jobs.jsonl"), jobs("box.glb")).unwrap();
    let o = chiaro().current_dir(&dir).args(["batch", "jobs.jsonl", "-o", "out"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("jobs.jsonl:2: error: EOF while parsing"), "{err}");
    assert!(err.contains("jobs.jsonl:3: error: missing.glb"), "{err}");
    assert!(err.contains("3 done, 0 skipped, 2 failed; 5 images"), "{err}");
    // Three jobs on one asset: loaded once (and the missing one tried once).
    assert!(err.contains("2 scene(s) loaded"), "{err}");
    let out = dir.join("out/box");
    let mut names: Vec<_> =
        fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    names.sort();
    let want = [
        "d_0000.npy",
        "d_0001.npy",
        "d_0002.npy",
        "front.png",
        "o_0000.png",
        "o_0001.png",
        "o_0002.png",
        "top.jsonl",
        "top.png",
    ];
    assert_eq!(names, want);
    // The batch's view equals the single render.
    render(&dir, &["box.glb", "-o", "single.png", "--width", "48", "--height", "32", "--azimuth", "120"]);
    assert_eq!(fs::read(out.join("o_0001.png")).unwrap(), fs::read(dir.join("single.png")).unwrap());

    // A rerun skips what is done.
    let o = chiaro().current_dir(&dir).args(["batch", "jobs.jsonl", "-o", "out"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(err.contains("0 done, 3 skipped, 2 failed"), "{err}");
    // Skipped jobs whose views are known do not even load the asset.
    assert!(err.contains("1 scene(s) loaded"), "{err}");
}

#[test]
fn a_killed_batch_resumes_without_redoing_or_corrupting_anything() {
    let dir = tmp("kill");
    fs::copy(gltf(BOX), dir.join("box.glb")).unwrap();
    let lines: Vec<String> = (0..40)
        .map(|i| {
            format!(
                r#"{{"scene": "box.glb", "output": "v_{i:02}.png", "azimuth": {}, "width": 480, "height": 360}}"#,
                i * 9
            )
        })
        .collect();
    fs::write(dir.join("jobs.jsonl"), lines.join("\n")).unwrap();
    // Kill the batch once some, not all, outputs exist.
    let mut child = chiaro()
        .current_dir(&dir)
        .args(["batch", "jobs.jsonl", "-o", "out", "--threads", "1"])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let count = || {
        fs::read_dir(dir.join("out"))
            .map_or(0, |d| d.filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with("v_")).count())
    };
    let start = std::time::Instant::now();
    while count() < 3 && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = count();
    assert!((3..40).contains(&before), "the batch wrote {before} files before the kill");
    // Every file under a final name is a whole image.
    let mut kept = Vec::new();
    for e in fs::read_dir(dir.join("out")).unwrap() {
        let p = e.unwrap().path();
        if p.file_name().unwrap().to_string_lossy().starts_with("v_") {
            read_image(&p).unwrap_or_else(|e| panic!("{} is not a whole PNG: {e}", p.display()));
            kept.push((p.clone(), fs::metadata(&p).unwrap().modified().unwrap()));
        }
    }
    let o = chiaro().current_dir(&dir).args(["batch", "jobs.jsonl", "-o", "out"]).output().unwrap();
    let err = ok(&o);
    assert_eq!(count(), 40);
    // What was finished was skipped, untouched.
    assert!(err.contains(&format!("{} skipped", kept.len())), "{err}");
    for (p, t) in kept {
        assert_eq!(fs::metadata(&p).unwrap().modified().unwrap(), t, "{} was rewritten", p.display());
    }
    // And the result equals an uninterrupted batch's.
    let o = chiaro().current_dir(&dir).args(["batch", "jobs.jsonl", "-o", "clean"]).output().unwrap();
    ok(&o);
    for i in 0..40 {
        let name = format!("v_{i:02}.png");
        assert_eq!(
            fs::read(dir.join("out").join(&name)).unwrap(),
            fs::read(dir.join("clean").join(&name)).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn batch_outputs_stay_inside_the_output_folder() {
    let dir = tmp("escape");
    fs::copy(gltf(BOX), dir.join("box.glb")).unwrap();
    fs::write(dir.join("jobs.jsonl"), r#"{"scene": "box.glb", "output": "../escaped.png"}"#).unwrap();
    let o = chiaro().current_dir(&dir).args(["batch", "jobs.jsonl", "-o", "out"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("jobs.jsonl:1") && err.contains("inside the output folder"), "{err}");
    assert!(!dir.join("escaped.png").exists());
}

#[test]
fn shards_split_the_assets_and_together_write_the_whole_batch() {
    let dir = tmp("shards");
    fs::copy(gltf(BOX), dir.join("box.glb")).unwrap();
    fs::copy(gltf("VertexColorTest/VertexColorTest.glb"), dir.join("vc.glb")).unwrap();
    let job =
        |scene: &str, out: &str| format!(r#"{{"scene": "{scene}", "output": "{out}", "width": 32, "height": 24}}"#);
    let lines = [job("box.glb", "a.png"), job("vc.glb", "b.png"), job("box.glb", "c.png"), job("vc.glb", "d.png")];
    fs::write(dir.join("jobs.jsonl"), lines.join("\n")).unwrap();
    let batch = |out: &str, shard: Option<&str>| {
        let mut c = chiaro();
        c.current_dir(&dir).args(["batch", "jobs.jsonl", "-o", out]);
        if let Some(s) = shard {
            c.args(["--shard", s]);
        }
        ok(&c.output().unwrap())
    };
    batch("whole", None);
    let e0 = batch("s0", Some("0/2"));
    let e1 = batch("s1", Some("1/2"));
    assert!(e0.contains("1 scene(s) loaded") && e1.contains("1 scene(s) loaded"), "{e0}\n{e1}");
    let names = |d: &str| {
        let mut v: Vec<_> =
            fs::read_dir(dir.join(d)).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
        v.sort();
        v
    };
    // Each asset's jobs stay together: box in shard 0, vc in shard 1.
    assert_eq!(names("s0"), ["a.png", "c.png"]);
    assert_eq!(names("s1"), ["b.png", "d.png"]);
    for (shard, name) in [("s0", "a.png"), ("s1", "b.png"), ("s0", "c.png"), ("s1", "d.png")] {
        assert_eq!(fs::read(dir.join(shard).join(name)).unwrap(), fs::read(dir.join("whole").join(name)).unwrap());
    }
    let o = chiaro().current_dir(&dir).args(["batch", "jobs.jsonl", "-o", "x", "--shard", "2/2"]).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("--shard 2/2: expected K/N"));
}
