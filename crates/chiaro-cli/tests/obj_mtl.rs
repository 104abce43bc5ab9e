//! Bare OBJ/MTL assets through the CLI: the MTL colour shows, and a missing
//! texture or an MTL outside the folder is a clear error with a non-zero
//! exit and no output file. Files are written by the test.

use std::path::PathBuf;
use std::process::{Command, Output};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("chiaro-cli-obj-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn chiaro(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_chiaro")).args(args).output().expect("run chiaro")
}

fn quad(mtllib: &str) -> String {
    format!(
        "mtllib {mtllib}\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
         vn 0 0 1\nusemtl mat\nf 1/1/1 2/2/1 3/3/1 4/4/1\n"
    )
}

#[test]
fn bare_obj_renders_with_its_mtl_colour() {
    let d = dir("ok");
    std::fs::write(d.join("q.obj"), quad("q.mtl")).unwrap();
    std::fs::write(d.join("q.mtl"), "newmtl mat\nKd 1 0 0\nKs 0 0 0\n").unwrap();
    let out = d.join("q.png");
    let o = chiaro(&[
        "render",
        d.join("q.obj").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "64",
        "--height",
        "64",
        "--view",
        "front",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = chiaro_io::image::read_image(&out).unwrap();
    let p = img.pixel(32, 32);
    assert!(p[0] > 60 && p[1] < 10 && p[2] < 10, "the quad should be red: {p:?}");
}

#[test]
fn missing_texture_and_escaping_mtl_are_errors_without_output() {
    let d = dir("bad");
    std::fs::write(d.join("q.obj"), quad("q.mtl")).unwrap();
    std::fs::write(d.join("q.mtl"), "newmtl mat\nKd 1 1 1\nmap_Kd gone.png\n").unwrap();
    let out = d.join("out.png");
    let render = |obj: &str| {
        chiaro(&[
            "render",
            d.join(obj).to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            "32",
            "--height",
            "32",
        ])
    };
    let o = render("q.obj");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("q.mtl") && err.contains("line 3") && err.contains("gone.png"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "no output file after an error");
    std::fs::create_dir_all(d.join("sub")).unwrap();
    std::fs::write(d.join("sub/e.obj"), quad("../q.mtl")).unwrap();
    let o = render("sub/e.obj");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("e.obj")
            && err.contains("line 1")
            && err.contains("../q.mtl")
            && err.contains("--allow-outside-paths"),
        "{err}"
    );
    assert!(!out.exists());
}
