//! Scene-file keys for normal and bump maps, and OBJ mesh geometry.

use chiaro::NormalMapType;
use chiaro::tangent::TangentSource;
use chiaro::texture::BumpFilter;

#[test]
fn normal_bump_keys_and_obj_mesh() {
    let dir = std::env::temp_dir().join(format!("chiaro-detail-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let px: Vec<u8> = [128, 128, 255, 255].repeat(4);
    chiaro_io::image::write_png_rgba8(&dir.join("n.png"), 2, 2, &px).unwrap();
    std::fs::write(
        dir.join("tri.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\n",
    )
    .unwrap();
    let scene = r#"
[materials.a]
normal_map = "n.png"
normal_scale = [1, -1]
normal_map_type = "object"
tangents = "derivative"
bump_map = "n.png"
bump_scale = 0.25
bump_filter = "bicubic"

[[objects]]
geometry = { type = "mesh", path = "tri.obj" }
material = "a"
"#;
    let path = dir.join("s.toml");
    std::fs::write(&path, scene).unwrap();
    let s = chiaro_io::load_scene(&path).unwrap();
    let m = &s.materials[0];
    assert!(m.normal_map.is_some() && m.bump_map.is_some());
    assert_eq!(m.normal_scale, glam::Vec2::new(1.0, -1.0));
    assert_eq!(m.normal_map_type, NormalMapType::Object);
    assert_eq!(m.tangents, TangentSource::Derivative);
    assert_eq!((m.bump_scale, m.bump_filter), (0.25, BumpFilter::Bicubic));
    // Data maps are linear: 128 reads 128/255, not the sRGB decode.
    let t = m.normal_map.as_ref().unwrap().texture.level(0).texel(0, 0);
    assert!((t.x - 128.0 / 255.0).abs() < 1e-6);
    let mesh = &s.objects[0].mesh;
    assert_eq!(mesh.triangle_count(), 1);
    assert!(mesh.has_uvs() && mesh.has_tangents(), "OBJ meshes get MikkTSpace tangents at load");
    assert!((mesh.tangents[0] - glam::Vec4::new(1.0, 0.0, 0.0, 1.0)).length() < 1e-5);
    std::fs::write(&path, scene.replace("tri.obj", "missing.obj")).unwrap();
    let err = chiaro_io::load_scene(&path).unwrap_err().to_string();
    assert!(err.contains("missing.obj"), "{err}");
}
