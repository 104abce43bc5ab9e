//! The binary against hostile requests and files: a failed run touches no
//! existing file and leaves no temporary, two outputs may not share a file,
//! and bad models are refused with exit 1, a message naming the cause and
//! no panic banner.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn chiaro() -> Command {
    Command::new(env!("CARGO_BIN_EXE_chiaro"))
}

fn test_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chiaro-cli-hostile-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A refusal: exit status 1, no panic, and a message holding each of `words`.
fn refused(o: &Output, words: &[&str]) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for w in words {
        assert!(err.contains(w), "stderr does not name {w:?}: {err}");
    }
    err
}

const SCENE: &str = r##"[renderer]
width = 32
height = 24

[camera]
fov = 50
position = [0, 1, 4]
look_at = [0, 0, 0]

[[objects]]
geometry = { type = "box" }

[[lights]]
type = "directional"
position = [1, 2, 3]
"##;

#[test]
fn a_failed_run_touches_no_existing_file() {
    let dir = test_dir("keep");
    fs::write(dir.join("scene.toml"), SCENE).unwrap();
    fs::write(dir.join("out.png"), b"old image").unwrap();
    fs::write(dir.join("d.npy"), b"old depth").unwrap();
    // The metadata's folder is missing: refused before rendering.
    let o = chiaro()
        .current_dir(&dir)
        .args(["render", "scene.toml", "-o", "out.png", "--aov", "depth=d.npy", "--metadata", "no/dir/m.json"])
        .output()
        .unwrap();
    refused(&o, &["--metadata 'no/dir/m.json': the folder 'no/dir' does not exist"]);
    // A request that fails only after the render (no such light): same.
    let o = chiaro()
        .current_dir(&dir)
        .args(["render", "scene.toml", "-o", "out.png", "--aov", "depth=d.npy", "--aov", "light_depth.3=l.npy"])
        .output()
        .unwrap();
    refused(&o, &["light_depth.3"]);
    assert_eq!(fs::read(dir.join("out.png")).unwrap(), b"old image");
    assert_eq!(fs::read(dir.join("d.npy")).unwrap(), b"old depth");
    assert_eq!(entries(&dir), ["d.npy", "out.png", "scene.toml"], "temporaries left behind");
    // And a good run replaces them all.
    let o = chiaro()
        .current_dir(&dir)
        .args(["render", "scene.toml", "-o", "out.png", "--aov", "depth=d.npy", "--metadata", "m.json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(fs::read(dir.join("out.png")).unwrap(), b"old image");
    assert_eq!(entries(&dir), ["d.npy", "m.json", "out.png", "scene.toml"]);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn two_outputs_on_one_file_are_refused() {
    let dir = test_dir("same");
    fs::write(dir.join("scene.toml"), SCENE).unwrap();
    fs::create_dir_all(dir.join("sub")).unwrap();
    for (args, words) in [
        (
            &["-o", "out.png", "--aov", "depth=out.png"][..],
            &["--aov depth=out.png 'out.png' is the same file as the output image 'out.png'"][..],
        ),
        (&["-o", "out.png", "--aov", "depth=./sub/../out.png"], &["is the same file as the output image"]),
        (
            &["-o", "a.npy", "--aov", "depth=d.npy", "--aov", "uv=d.npy"],
            &["--aov uv=d.npy", "same file as --aov depth=d.npy"],
        ),
        (&["-o", "sub", "--aov", "depth=d.npy"], &["unsupported extension"]),
    ] {
        let o = chiaro().current_dir(&dir).args(["render", "scene.toml"]).args(args).output().unwrap();
        refused(&o, words);
        assert_eq!(entries(&dir), ["scene.toml", "sub"], "{args:?}");
    }
    fs::remove_dir_all(dir).unwrap();
}

const TRIANGLE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\n";

#[test]
fn non_finite_models_are_refused_by_render_and_bake_normals() {
    let dir = test_dir("nan");
    fs::write(dir.join("good.obj"), TRIANGLE_OBJ).unwrap();
    fs::write(dir.join("nan.obj"), TRIANGLE_OBJ.replace("v 1 0 0", "v nan 0 0")).unwrap();
    fs::write(dir.join("inf.obj"), TRIANGLE_OBJ.replace("vt 1 0", "vt inf 0")).unwrap();
    for bad in ["nan.obj", "inf.obj"] {
        let o = chiaro()
            .current_dir(&dir)
            .args(["render", bad, "-o", "x.png", "--width", "32", "--height", "24"])
            .output()
            .unwrap();
        refused(&o, &[bad, "non-finite value"]);
        let o = chiaro()
            .current_dir(&dir)
            .args(["bake-normals", "--high", "good.obj", "--low", bad, "-o", "n.png", "--size", "16"])
            .output()
            .unwrap();
        refused(&o, &[bad, "non-finite value"]);
    }
    assert_eq!(entries(&dir), ["good.obj", "inf.obj", "nan.obj"]);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn budgets_refuse_what_is_too_big_and_say_by_how_much() {
    let dir = test_dir("budget");
    fs::write(dir.join("good.obj"), TRIANGLE_OBJ).unwrap();
    fs::write(dir.join("scene.toml"), SCENE).unwrap();
    let bake = |extra: &[&str]| {
        chiaro()
            .current_dir(&dir)
            .args(["bake-normals", "--high", "good.obj", "--low", "good.obj", "-o", "n.png"])
            .args(extra)
            .output()
            .unwrap()
    };
    refused(&bake(&["--size", "16384"]), &["a 16384x16384 baked map (--size) needs 8.0 GiB", "by 4.0 GiB"]);
    refused(&bake(&["--threads", "100000"]), &["--threads 100000: at most 1024 threads"]);
    refused(&bake(&["--size", "1024", "--max-memory", "1M"]), &["needs 32.0 MiB", "budget of 1.0 MiB by 31.0 MiB"]);
    let o = chiaro()
        .current_dir(&dir)
        .args(["render", "scene.toml", "-o", "x.png", "--width", "4096", "--height", "4096", "--max-memory", "64M"])
        .output()
        .unwrap();
    refused(&o, &["a 4096x4096 frame with its passes and shadow maps needs", "passes the memory budget of 64.0 MiB"]);
    let o = chiaro().current_dir(&dir).args(["render", "scene.toml", "--max-memory", "lots"]).output().unwrap();
    assert!(!o.status.success() && stderr(&o).contains("'lots' is not a size"), "{}", stderr(&o));
    assert_eq!(entries(&dir), ["good.obj", "scene.toml"]);
    fs::remove_dir_all(dir).unwrap();
}
