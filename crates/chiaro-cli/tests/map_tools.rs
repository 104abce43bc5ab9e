//! The map tools from the command line: outputs, and clear failures that leave no file.

use std::path::{Path, PathBuf};
use std::process::Command;

fn chiaro() -> Command {
    Command::new(env!("CARGO_BIN_EXE_chiaro"))
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chiaro-map-tools-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn fails_cleanly(args: &[&str], out: &Path, expect: &str) {
    let o = chiaro().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{args:?} succeeded");
    assert!(err.contains(expect), "{args:?}: stderr {err}");
    assert!(!out.exists(), "{args:?} left {}", out.display());
}

#[test]
fn height_to_normal_ramp_flat_and_wrap() {
    let dir = temp("h2n");
    let (w, h) = (16u32, 8u32);
    let ramp: Vec<u8> = (0..w * h)
        .flat_map(|k| {
            let g = (k % w * 10) as u8;
            [g, g, g, 255]
        })
        .collect();
    chiaro_io::image::write_png_rgba8(&dir.join("ramp.png"), w, h, &ramp).unwrap();
    let flat: Vec<u8> = (0..w * h).flat_map(|_| [90, 90, 90, 255]).collect();
    chiaro_io::image::write_png_rgba8(&dir.join("flat.png"), w, h, &flat).unwrap();
    let run = |input: &str, output: &str, extra: &[&str]| {
        let mut args = vec!["height-to-normal", input, "-o", output];
        args.extend_from_slice(extra);
        let o = chiaro().current_dir(&dir).args(&args).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        chiaro_io::image::read_image(&dir.join(output)).unwrap()
    };
    let flat = run("flat.png", "flat_n.png", &[]);
    assert!(flat.pixels.chunks(4).all(|p| p[..3] == [128, 128, 255]));
    // 10/255 per texel at strength 2: n = normalize(-0.0784, 0, 1).
    let n = run("ramp.png", "ramp_n.png", &["--strength", "2"]);
    let s = 2.0 * 10.0 / 255.0f32;
    let expect = chiaro::bake::encode_normal8(glam::Vec3::new(-s, 0.0, 1.0).normalize());
    assert!(n.pixels.chunks(4).all(|p| p[..3] == expect), "{:?} vs {expect:?}", &n.pixels[..4]);
    let wrapped = run("ramp.png", "ramp_w.png", &["--strength", "2", "--wrap"]);
    assert_eq!(wrapped.pixel(5, 3)[..3], expect);
    assert!(wrapped.pixel(0, 3)[0] > 128 && wrapped.pixel(w - 1, 3)[0] > 128, "wrap-around drop at the borders");
    let down = run("ramp.png", "ramp_d.png", &["--green", "down"]);
    assert_eq!(down.pixel(5, 3)[1], 128);
    fails_cleanly(
        &["height-to-normal", "/nonexistent/h.png", "-o", dir.join("x.png").to_str().unwrap()],
        &dir.join("x.png"),
        "h.png",
    );
}

#[test]
fn bake_normals_bad_inputs_fail_cleanly() {
    let dir = temp("bake");
    let out = dir.join("n.png");
    let o = out.to_str().unwrap();
    // A tiny valid high mesh, a low mesh without uvs, and one with uvs outside [0, 1].
    std::fs::write(dir.join("high.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n").unwrap();
    std::fs::write(dir.join("nouv.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n").unwrap();
    std::fs::write(
        dir.join("outside.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 2 0\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("overlap.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 2/2/1 4/3/1\n",
    )
    .unwrap();
    let high = dir.join("high.obj");
    let h = high.to_str().unwrap();
    let missing = dir.join("missing.obj");
    fails_cleanly(&["bake-normals", "--high", h, "--low", missing.to_str().unwrap(), "-o", o], &out, "missing.obj");
    for (low, expect) in [("nouv.obj", "no uvs"), ("outside.obj", "outside [0, 1]"), ("overlap.obj", "overlap")] {
        let low = dir.join(low);
        fails_cleanly(
            &["bake-normals", "--high", h, "--low", low.to_str().unwrap(), "-o", o, "--size", "32"],
            &out,
            expect,
        );
    }
}

#[test]
fn bake_normals_sphere_onto_plane_from_obj_files() {
    let dir = temp("ico");
    let high =
        chiaro::primitives::SphereGeometry { width_segments: 96, height_segments: 48, ..Default::default() }.mesh();
    let mut high_obj = high.clone();
    high_obj.tangents.clear();
    std::fs::write(dir.join("high.obj"), chiaro_io::obj::obj_text(&high_obj)).unwrap();
    // A low plane under the sphere's top is enough to see the tool work end to end.
    let low = chiaro::primitives::PlaneGeometry { width: 2.4, height: 2.4, ..Default::default() }.mesh();
    std::fs::write(dir.join("low.obj"), chiaro_io::obj::obj_text(&low)).unwrap();
    let out = dir.join("n.png");
    let o = chiaro()
        .current_dir(&dir)
        .args([
            "bake-normals",
            "--high",
            "high.obj",
            "--low",
            "low.obj",
            "-o",
            "n.png",
            "--size",
            "64",
            "--max-distance",
            "1.5",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let map = chiaro_io::image::read_image(&out).unwrap();
    assert_eq!((map.width, map.height), (64, 64));
    // The centre sees the sphere's top (straight up); x = 0.5 of the radius leans right.
    assert_eq!(map.pixel(32, 32)[2], 255);
    assert!(map.pixel(45, 32)[0] > 160);
}

#[test]
fn map_tools_write_the_format_the_extension_names_or_refuse() {
    let dir = temp("formats");
    let (w, h) = (8u32, 4u32);
    let ramp: Vec<u8> = (0..w * h).flat_map(|k| [(k % w * 10) as u8, 0, 0, 255]).collect();
    chiaro_io::image::write_png_rgba8(&dir.join("ramp.png"), w, h, &ramp).unwrap();
    let input = dir.join("ramp.png");
    for bad in ["n.jpg", "n.jpeg", "n"] {
        let out = dir.join(bad);
        let args = ["height-to-normal", input.to_str().unwrap(), "-o", out.to_str().unwrap()];
        fails_cleanly(&args, &out, ".png, .exr or .npy");
        let args = ["bake-normals", "--high", "a.obj", "--low", "b.obj", "-o", out.to_str().unwrap()];
        fails_cleanly(&args, &out, ".png, .exr or .npy");
    }
    // .npy holds the float unit normals: the ramp's n = normalize(-s, 0, 1), s = 10/255.
    let out = dir.join("n.npy");
    let o = chiaro().args(["height-to-normal", input.to_str().unwrap(), "-o", out.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains(out.to_str().unwrap()), "a line names the output");
    let bytes = std::fs::read(&out).unwrap();
    let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = String::from_utf8_lossy(&bytes[10..10 + header_len]);
    assert!(header.contains("(4, 8, 3)") && header.contains("<f4"), "{header}");
    let v: Vec<f32> =
        bytes[10 + header_len..].chunks(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
    let s = 10.0 / 255.0f32;
    let expect = glam::Vec3::new(-s, 0.0, 1.0).normalize();
    let texel = 8 * 3 + 3; // row 1, column 3: inside, away from the clamped borders
    assert!((glam::Vec3::new(v[texel * 3], v[texel * 3 + 1], v[texel * 3 + 2]) - expect).length() < 1e-5);
}
