//! OBJ with MTL materials, through scene files and `load_asset`: colours,
//! colour maps, bump and normal maps reach the render passes; bad paths are
//! clear errors. Every file is written by the test into a temporary folder.

use std::path::{Path, PathBuf};

use chiaro::PassSet;
use chiaro::color::srgb_to_linear;
use chiaro_io::asset::{LoadOptions, load_asset};
use glam::Vec3;

const SIZE: u32 = 64;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("chiaro-obj-mtl-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A 2x2 quad in the z = 0 plane facing +z, uv (0,0) at the bottom-left,
/// with `usemtl mat` and `mtllib` line `mtllib`.
fn quad_obj(mtllib: &str) -> String {
    format!(
        "# quad\nmtllib {mtllib}\no quad\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n\
         vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nusemtl mat\nf 1/1/1 2/2/1 3/3/1 4/4/1\n"
    )
}

fn png(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) {
    let mut px = Vec::new();
    for y in 0..h {
        for x in 0..w {
            px.extend_from_slice(&f(x, y));
        }
    }
    chiaro_io::image::write_png_rgba8(path, w, h, &px).unwrap();
}

/// A scene file that looks straight at the quad (it fills the image), with
/// an optional material on the object.
fn scene_text(material: Option<&str>) -> String {
    let material = material.map_or(String::new(), |m| format!("material = {m}\n"));
    format!(
        "[renderer]\nwidth = {SIZE}\nheight = {SIZE}\n\n[camera]\ntype = \"orthographic\"\n\
         left = -1\nright = 1\ntop = 1\nbottom = -1\nnear = 0.1\nfar = 10\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n\n\
         [[objects]]\ngeometry = {{ type = \"mesh\", path = \"quad.obj\" }}\n{material}\n\
         [[lights]]\ntype = \"directional\"\nposition = [0, 0, 1]\n"
    )
}

/// Renders the scene in `d` with the normal and albedo passes.
fn render(d: &Path, material: Option<&str>) -> chiaro::Frame {
    let path = d.join("scene.toml");
    std::fs::write(&path, scene_text(material)).unwrap();
    let scene = chiaro_io::load_scene(&path).unwrap();
    let passes = PassSet { normal: true, albedo: true, ..PassSet::default() };
    chiaro::Renderer::builder().threads(1).build().and_then(|r| r.render(&scene, &scene.camera, passes)).unwrap()
}

fn at(v: &[Vec3], x: u32, y: u32) -> Vec3 {
    v[(y * SIZE + x) as usize]
}

/// The mean over the middle of the image (away from the quad's edges).
fn middle(v: &[Vec3]) -> Vec3 {
    let mut sum = Vec3::ZERO;
    let mut n = 0.0;
    for y in 20..44 {
        for x in 20..44 {
            sum += at(v, x, y);
            n += 1.0;
        }
    }
    sum / n
}

#[test]
fn kd_is_srgb_and_reaches_the_albedo_pass() {
    let d = dir("kd");
    std::fs::write(d.join("quad.obj"), quad_obj("quad.mtl")).unwrap();
    std::fs::write(d.join("quad.mtl"), "newmtl mat\nKd 0.5 0.25 1.0\nKs 0.2 0.2 0.2\nNs 64\nd 1\n").unwrap();
    let f = render(&d, None);
    let a = middle(f.albedo.as_ref().unwrap());
    let want = Vec3::new(srgb_to_linear(0.5), srgb_to_linear(0.25), 1.0);
    assert!((a - want).abs().max_element() < 1e-3, "albedo {a}, want {want}");
    let asset = load_asset(&d.join("quad.obj"), &LoadOptions::default()).unwrap();
    let m = &asset.materials[0];
    assert_eq!(m.name, "mat");
    assert_eq!(m.shininess, 64.0);
    assert!((m.specular.x - srgb_to_linear(0.2)).abs() < 1e-6);
    assert_eq!(m.alpha_mode, chiaro::scene::AlphaMode::Opaque);
    // A material on the object overrides the MTL's.
    let f = render(&d, Some("{ color = \"#ff0000\" }"));
    let a = middle(f.albedo.as_ref().unwrap());
    assert!((a - Vec3::X).abs().max_element() < 1e-3, "{a}");
}

#[test]
fn opacity_from_d_and_tr_and_emissive_from_ke() {
    let d = dir("opacity");
    std::fs::write(d.join("quad.obj"), quad_obj("quad.mtl")).unwrap();
    std::fs::write(d.join("quad.mtl"), "newmtl mat\nTr 0.25\nKe 0.5 0 0\n").unwrap();
    let asset = load_asset(&d.join("quad.obj"), &LoadOptions::default()).unwrap();
    let m = &asset.materials[0];
    assert!((m.opacity - 0.75).abs() < 1e-6);
    assert_eq!(m.alpha_mode, chiaro::scene::AlphaMode::Blend);
    assert!((m.emissive - Vec3::new(srgb_to_linear(0.5), 0.0, 0.0)).length() < 1e-6);
    std::fs::write(d.join("quad.mtl"), "newmtl mat\nd 0.5\n").unwrap();
    let asset = load_asset(&d.join("quad.obj"), &LoadOptions::default()).unwrap();
    assert!((asset.materials[0].opacity - 0.5).abs() < 1e-6);
}

#[test]
fn map_kd_reaches_the_albedo_pass_at_its_uv() {
    let d = dir("map-kd");
    std::fs::write(d.join("quad.obj"), quad_obj("quad.mtl")).unwrap();
    // Quadrants (PNG row 0 is the top): uv (0,0) is the bottom-left one.
    png(&d.join("albedo.png"), 8, 8, |x, y| match (x < 4, y < 4) {
        (true, false) => [200, 0, 0, 255],
        (false, false) => [0, 200, 0, 255],
        (true, true) => [0, 0, 200, 255],
        (false, true) => [128, 128, 128, 255],
    });
    std::fs::write(d.join("quad.mtl"), "newmtl mat\nKd 1 1 1\nmap_Kd albedo.png\n").unwrap();
    let f = render(&d, None);
    let albedo = f.albedo.as_ref().unwrap();
    let v = srgb_to_linear(200.0 / 255.0);
    // Image row 0 is the top: uv (0.25, 0.25) is at pixel (16, 48).
    let cases =
        [((16, 48), Vec3::new(v, 0.0, 0.0)), ((48, 48), Vec3::new(0.0, v, 0.0)), ((16, 16), Vec3::new(0.0, 0.0, v))];
    for ((x, y), want) in cases {
        let a = at(albedo, x, y);
        assert!((a - want).abs().max_element() < 2e-3, "albedo at {x},{y}: {a}, want {want}");
    }
    let g = srgb_to_linear(128.0 / 255.0);
    assert!((at(albedo, 48, 16) - Vec3::splat(g)).abs().max_element() < 2e-3);
}

/// A height map rising along u (red 0..252 across 64 texels).
fn ramp(path: &Path) {
    png(path, 64, 4, |x, _| {
        let h = (x * 4) as u8;
        [h, h, h, 255]
    });
}

#[test]
fn bump_map_tilts_the_normal_against_the_slope_and_bm_scales_it() {
    let d = dir("bump");
    std::fs::write(d.join("quad.obj"), quad_obj("quad.mtl")).unwrap();
    ramp(&d.join("height.png"));
    let tilt = |mtl: &str| {
        std::fs::write(d.join("quad.mtl"), mtl).unwrap();
        middle(render(&d, None).normal.as_ref().unwrap())
    };
    let flat = tilt("newmtl mat\nKd 1 1 1\n");
    assert!((flat - Vec3::Z).length() < 1e-3, "{flat}");
    let bumped = tilt("newmtl mat\nKd 1 1 1\nmap_Bump height.png\n");
    // The height rises towards +x, so the normal leans towards -x.
    assert!(bumped.x < -0.1 && bumped.y.abs() < 0.02 && bumped.z > 0.3, "{bumped}");
    let doubled = tilt("newmtl mat\nKd 1 1 1\nbump -bm 2 height.png\n");
    assert!(doubled.x < bumped.x - 0.05, "-bm 2 should tilt more: {doubled} vs {bumped}");
    // Steepness ratio: tan of the tilt doubles with the scale.
    let (t1, t2) = (-bumped.x / bumped.z, -doubled.x / doubled.z);
    assert!((t2 / t1 - 2.0).abs() < 0.1, "{t1} {t2}");
    let asset = load_asset(&d.join("quad.obj"), &LoadOptions::default()).unwrap();
    assert_eq!(asset.materials[0].bump_scale, 2.0);
}

#[test]
fn norm_normal_map_gives_its_constant_tilt() {
    let d = dir("norm");
    std::fs::write(d.join("quad.obj"), quad_obj("quad.mtl")).unwrap();
    // Tangent-space (0.6, 0, 0.8), encoded n * 0.5 + 0.5.
    png(&d.join("normal.png"), 4, 4, |_, _| [204, 128, 230, 255]);
    std::fs::write(d.join("quad.mtl"), "newmtl mat\nKd 1 1 1\nnorm normal.png\n").unwrap();
    let n = middle(render(&d, None).normal.as_ref().unwrap());
    assert!((n - Vec3::new(0.6, 0.0, 0.8)).length() < 0.02, "{n}");
    // Normal maps are linear data: 128 reads 128/255.
    let asset = load_asset(&d.join("quad.obj"), &LoadOptions::default()).unwrap();
    let t = asset.materials[0].normal_map.as_ref().unwrap().texture.level(0).texel(0, 0);
    assert!((t.y - 128.0 / 255.0).abs() < 1e-6);
}

#[test]
fn groups_and_materials_become_separate_parts() {
    let d = dir("groups");
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n\
               g left\nusemtl red\nf 1 2 3\ng right\nusemtl red\nf 2 4 3\nusemtl blue\nf 1 3 4\n";
    std::fs::write(d.join("m.obj"), obj).unwrap();
    std::fs::write(d.join("m.mtl"), "newmtl red\nKd 1 0 0\n\nnewmtl blue\nKd 0 0 1\n").unwrap();
    let asset = load_asset(&d.join("m.obj"), &LoadOptions::default()).unwrap();
    let names: Vec<_> = asset.parts.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["left", "right/red", "right/blue"]);
    let mats: Vec<_> = asset.parts.iter().map(|p| asset.materials[p.material].name.as_str()).collect();
    assert_eq!(mats, ["red", "red", "blue"]);
    // No uvs: zero uvs, and smooth normals made from the faces.
    assert!(asset.parts.iter().all(|p| p.mesh.uvs.len() == p.mesh.positions.len()));
    assert!((asset.parts[0].mesh.normals[0] - Vec3::Z).length() < 1e-5);
}

#[test]
fn missing_mtl_is_a_warning_and_the_default_material() {
    let d = dir("no-mtl");
    std::fs::write(d.join("quad.obj"), quad_obj("absent.mtl")).unwrap();
    let asset = load_asset(&d.join("quad.obj"), &LoadOptions::default()).unwrap();
    assert_eq!(asset.parts.len(), 1);
    assert_eq!(asset.materials[asset.parts[0].material].color, Vec3::ONE);
    let w = asset.warnings.join("\n");
    assert!(w.contains("absent.mtl") && w.contains("line 2"), "{w}");
}

#[test]
fn missing_texture_names_the_mtl_file_and_line() {
    let d = dir("no-texture");
    std::fs::write(d.join("quad.obj"), quad_obj("quad.mtl")).unwrap();
    std::fs::write(d.join("quad.mtl"), "# comment\nnewmtl mat\nKd 1 1 1\nmap_Kd textures/missing.png\n").unwrap();
    let err = load_asset(&d.join("quad.obj"), &LoadOptions::default()).unwrap_err().to_string();
    assert!(err.contains("quad.mtl") && err.contains("line 4") && err.contains("textures/missing.png"), "{err}");
    // Through a scene file the error also names the scene file.
    std::fs::write(d.join("scene.toml"), scene_text(None)).unwrap();
    let err = chiaro_io::load_scene(&d.join("scene.toml")).unwrap_err().to_string();
    assert!(err.contains("scene.toml") && err.contains("line 4") && err.contains("missing.png"), "{err}");
}

#[test]
fn paths_escaping_the_folder_are_refused_unless_allowed() {
    let d = dir("escape");
    let inner = d.join("model");
    std::fs::create_dir_all(&inner).unwrap();
    std::fs::write(d.join("outside.mtl"), "newmtl mat\nKd 1 0 0\n").unwrap();
    std::fs::write(inner.join("quad.obj"), quad_obj("../outside.mtl")).unwrap();
    let err = load_asset(&inner.join("quad.obj"), &LoadOptions::default()).unwrap_err().to_string();
    assert!(err.contains("line 2") && err.contains("../outside.mtl") && err.contains("leaves"), "{err}");
    let allowed =
        load_asset(&inner.join("quad.obj"), &LoadOptions { allow_outside_paths: true, ..Default::default() }).unwrap();
    assert_eq!(allowed.materials[0].color, Vec3::X);
    // A texture path leaving the folder is refused too, and an absolute one.
    png(&d.join("t.png"), 2, 2, |_, _| [255; 4]);
    std::fs::write(inner.join("quad.obj"), quad_obj("quad.mtl")).unwrap();
    for (tex, why) in [("../t.png", "leaves"), (d.join("t.png").to_str().unwrap(), "absolute")] {
        std::fs::write(inner.join("quad.mtl"), format!("newmtl mat\nmap_Kd {tex}\n")).unwrap();
        let err = load_asset(&inner.join("quad.obj"), &LoadOptions::default()).unwrap_err().to_string();
        assert!(err.contains(why) && err.contains("line 2"), "{err}");
    }
}

#[test]
fn scene_files_report_an_objs_missing_mtl_as_a_located_warning() {
    let dir = std::env::temp_dir().join(format!("chiaro-mtl-warn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("t.obj"), "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        "[camera]\nposition = [0, 0, 3]\n[[objects]]\ngeometry = { type = \"mesh\", path = \"t.obj\" }\n",
    )
    .unwrap();
    let loaded = chiaro_io::load_scene_reporting(&scene, &Default::default()).unwrap();
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    let w = &loaded.warnings[0];
    assert!(w.contains("s.toml:4:") && w.contains("missing.mtl"), "{w}");
    assert_eq!(loaded.scene.objects.len(), 1);
    std::fs::remove_dir_all(dir).unwrap();
}
