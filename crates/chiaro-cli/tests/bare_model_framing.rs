//! A bare model's default view and light rig, and the bare-model flags: the
//! view is never edge-on by default, `--ground` shows a contact shadow from
//! any side (a shadow catcher with `--transparent`), and every flag is
//! validated, and refused with a scene file, with a message naming it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use chiaro_io::image::read_image;

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../chiaro-io/tests/data/gltf").join(rel)
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chiaro-framing-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn chiaro(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_chiaro")).args(args).output().expect("run chiaro")
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The values of a little-endian `.npy` of f32 or u32 (header skipped).
fn npy_words(path: &Path) -> Vec<u32> {
    let bytes = std::fs::read(path).unwrap();
    let header = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    bytes[10 + header..].chunks_exact(4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect()
}

/// An OBJ of one square quad of side 2 with the given corners, facing its winding's normal.
fn quad_obj(name: &str, corners: [[f32; 3]; 4]) -> PathBuf {
    let path = tmp(name);
    let mut text = String::new();
    for c in corners {
        text += &format!("v {} {} {}\n", c[0], c[1], c[2]);
    }
    text += "f 1 2 3 4\n";
    std::fs::write(&path, text).unwrap();
    path
}

/// Share of pixels that are not the background (#303030).
fn drawn_share(path: &Path) -> f32 {
    let img = read_image(path).unwrap();
    let drawn = img.pixels.chunks(4).filter(|p| p[..3] != [48, 48, 48]).count();
    drawn as f32 / (img.width * img.height) as f32
}

#[test]
fn a_flat_model_is_never_framed_edge_on_by_default() {
    // A ground-like quad (normal +Y) and a card facing +X: the old default
    // (front, level) saw both edge-on, an empty frame.
    let ground = quad_obj("flat-y.obj", [[-1.0, 0.0, -1.0], [-1.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 0.0, -1.0]]);
    let card = quad_obj("flat-x.obj", [[0.0, -1.0, -1.0], [0.0, 1.0, -1.0], [0.0, 1.0, 1.0], [0.0, -1.0, 1.0]]);
    for model in [&ground, &card] {
        let out = model.with_extension("png");
        ok(&chiaro(&[
            "render",
            model.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            "96",
            "--height",
            "72",
        ]));
        // The framing camera fits the bounding sphere; a face seen at least half
        // on covers well over a tenth of the frame.
        let share = drawn_share(&out);
        assert!(share > 0.1, "{}: only {share} of the frame drawn", model.display());
    }
    // Asked for explicitly, the level front view is still what it says.
    let out = tmp("flat-y-front.png");
    ok(&chiaro(&[
        "render",
        ground.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "96",
        "--height",
        "72",
        "--view",
        "front",
    ]));
    assert!(drawn_share(&out) < 0.02, "--view front is level");
}

/// Renders the box on `--ground` and returns (ground pixels, shadowed ground pixels).
fn ground_shadow(extra: &[&str], name: &str) -> (usize, usize) {
    let (out, ids, mask) =
        (tmp(&format!("{name}.png")), tmp(&format!("{name}-id.npy")), tmp(&format!("{name}-sh.npy")));
    let model = data("BoxTextured/BoxTextured.glb");
    let mut args = vec![
        "render",
        model.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "160",
        "--height",
        "120",
        "--ground",
    ];
    let (id_arg, mask_arg) = (format!("object_id={}", ids.display()), format!("shadow={}", mask.display()));
    args.extend_from_slice(&["--aov", &id_arg, "--aov", &mask_arg]);
    args.extend_from_slice(extra);
    ok(&chiaro(&args));
    let ids = npy_words(&ids);
    let lit: Vec<f32> = npy_words(&mask).into_iter().map(f32::from_bits).collect();
    let ground_id = *ids.iter().filter(|&&i| i != u32::MAX).max().unwrap();
    let ground: Vec<usize> = (0..ids.len()).filter(|&i| ids[i] == ground_id).collect();
    (ground.len(), ground.iter().filter(|&&i| lit[i] < 0.5).count())
}

#[test]
fn ground_shows_a_contact_shadow_from_every_side() {
    // The key light follows the camera (above the viewer's shoulder), so the
    // box's shadow falls on visible ground whatever the azimuth; a fixed rig
    // hid it behind the box from most views.
    for azimuth in ["0", "90", "180", "270", "35"] {
        let (ground, shadowed) = ground_shadow(&["--azimuth", azimuth, "--elevation", "25"], &format!("az{azimuth}"));
        assert!(ground > 2000, "azimuth {azimuth}: ground covers only {ground} pixels");
        assert!(shadowed > 150, "azimuth {azimuth}: only {shadowed} shadowed ground pixels of {ground}");
    }
    let (_, shadowed) = ground_shadow(&["--view", "top"], "top");
    assert!(shadowed > 150, "top: only {shadowed} shadowed ground pixels");
}

#[test]
fn transparent_ground_is_a_shadow_catcher() {
    let out = tmp("catcher.png");
    let ids = tmp("catcher-id.npy");
    let model = data("BoxTextured/BoxTextured.glb");
    let id_arg = format!("object_id={}", ids.display());
    ok(&chiaro(&[
        "render",
        model.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "160",
        "--height",
        "120",
        "--ground",
        "--transparent",
        "--aov",
        &id_arg,
    ]));
    let img = read_image(&out).unwrap();
    let ids = npy_words(&ids);
    let ground_id = *ids.iter().filter(|&&i| i != u32::MAX).max().unwrap();
    let (mut clear, mut shadow) = (0, 0);
    for (i, p) in img.pixels.chunks(4).enumerate() {
        match ids[i] {
            u32::MAX => assert_eq!(p[3], 0, "empty pixel {i} is not transparent"),
            id if id == ground_id => {
                // Only the shadow is drawn: black, with alpha from the shadow.
                assert_eq!(&p[..3], &[0, 0, 0], "ground pixel {i} is not dark");
                if p[3] == 0 {
                    clear += 1
                } else if p[3] > 100 {
                    shadow += 1
                }
            }
            _ => assert_eq!(p[3], 255, "the model is opaque"),
        }
    }
    assert!(clear > 1000, "the lit ground should be clear: {clear}");
    assert!(shadow > 100, "the contact shadow should be opaque enough: {shadow}");
}

fn refused(args: &[&str], words: &[&str]) {
    let out = tmp("refused.png");
    let _ = std::fs::remove_file(&out);
    let mut all = args.to_vec();
    all.extend_from_slice(&["-o", out.to_str().unwrap()]);
    let o = chiaro(&all);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "accepted {args:?}");
    for w in words {
        assert!(err.contains(w), "{args:?}: message should name {w:?}: {err}");
    }
    assert!(!out.exists(), "{args:?} wrote an image");
}

#[test]
fn bare_model_flags_are_validated_and_refused_with_a_scene_file() {
    let model = data("BoxTextured/BoxTextured.glb");
    let m = model.to_str().unwrap();
    refused(&["render", m, "--elevation", "95"], &["--elevation 95", "[-90, 90]"]);
    refused(&["render", m, "--elevation", "-90.5"], &["--elevation -90.5", "[-90, 90]"]);
    refused(&["render", m, "--fov", "200"], &["--fov 200", "(0, 180)"]);
    refused(&["render", m, "--view", "side"], &["--view side", "front"]);
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/checker-floor.toml");
    let s = scene.to_str().unwrap();
    // Invalid values are refused with a scene file too, before anything else.
    refused(&["render", s, "--fov", "200"], &["--fov 200"]);
    // Valid ones are refused with a scene file, naming each flag and where the view is set.
    refused(&["render", s, "--azimuth", "30", "--ground"], &["--azimuth", "--ground", "[camera]"]);
    refused(&["render", s, "--view", "top"], &["--view", "bare model"]);
}
