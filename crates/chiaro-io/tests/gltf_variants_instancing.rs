//! KHR_materials_variants and EXT_mesh_gpu_instancing on small files made
//! here (a unit quad, written with its .bin to a temporary folder): a
//! variant switches the material (pixel check against the base colours),
//! and an instanced node draws one shared mesh at each accessor transform
//! (coverage at the projected instance centres, empty gaps between them,
//! and every object's world vertices equal to world · instance · vertex).

use std::path::PathBuf;
use std::sync::Arc;

use chiaro::{PassSet, Renderer};
use chiaro_io::gltf::{LoadOptions, PoseRequest, open_gltf};
use chiaro_io::stage::{StageOptions, stage};
use glam::{Mat4, Quat, Vec3};
use serde_json::json;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chiaro-variants-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A quad from (-1, -1, 0) to (1, 1, 0) facing +z: positions at byte 0,
/// normals at 48, u16 indices at 96; then `extra` (instance data) at 108.
fn write_quad(name: &str, mut doc: serde_json::Value, extra: &[u8]) -> PathBuf {
    let mut bin = f32s(&[-1.0, -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 1.0, 0.0, -1.0, 1.0, 0.0]);
    bin.extend(f32s(&[0.0, 0.0, 1.0].repeat(4)));
    bin.extend([0u16, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    bin.extend(extra);
    std::fs::write(tmp(&format!("{name}.bin")), &bin).unwrap();
    let mut views = vec![
        json!({"buffer": 0, "byteOffset": 0, "byteLength": 48}),
        json!({"buffer": 0, "byteOffset": 48, "byteLength": 48}),
        json!({"buffer": 0, "byteOffset": 96, "byteLength": 12}),
    ];
    if !extra.is_empty() {
        views.push(json!({"buffer": 0, "byteOffset": 108, "byteLength": extra.len()}));
    }
    doc["asset"] = json!({"version": "2.0"});
    doc["buffers"] = json!([{"uri": format!("{name}.bin"), "byteLength": bin.len()}]);
    doc["bufferViews"] = json!(views);
    let mut accessors = vec![
        json!({"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}),
        json!({"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}),
        json!({"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}),
    ];
    if let Some(more) = doc.get("extraAccessors").and_then(|a| a.as_array()) {
        accessors.extend(more.iter().cloned());
    }
    doc.as_object_mut().unwrap().remove("extraAccessors");
    doc["accessors"] = json!(accessors);
    let path = tmp(&format!("{name}.gltf"));
    std::fs::write(&path, doc.to_string()).unwrap();
    path
}

fn unlit(rgb: [f32; 3]) -> serde_json::Value {
    json!({"pbrMetallicRoughness": {"baseColorFactor": [rgb[0], rgb[1], rgb[2], 1.0]},
           "extensions": {"KHR_materials_unlit": {}}})
}

fn variants_file() -> PathBuf {
    let doc = json!({
        "extensionsUsed": ["KHR_materials_variants", "KHR_materials_unlit"],
        "extensions": {"KHR_materials_variants": {"variants": [{"name": "Ruby"}, {"name": "Sapphire"}]}},
        "materials": [unlit([0.5, 0.5, 0.5]), unlit([1.0, 0.0, 0.0]), unlit([0.0, 0.0, 1.0])],
        "meshes": [{"primitives": [{
            "attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0,
            "extensions": {"KHR_materials_variants": {"mappings": [
                {"material": 1, "variants": [0]}, {"material": 2, "variants": [1]}]}}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
    });
    write_quad("variants", doc, &[])
}

/// The staged quad's centre pixel (front view), sRGB.
fn centre_pixel(asset: &chiaro_io::gltf::Asset) -> [u8; 3] {
    let options = StageOptions { view: Some((0.0, 0.0)), aspect: 1.0, ..Default::default() };
    let mut scene = stage(asset, &options).scene;
    (scene.renderer.width, scene.renderer.height) = (32, 32);
    let frame =
        Renderer::builder().threads(2).build().unwrap().render(&scene, &scene.camera, PassSet::default()).unwrap();
    let px = frame.srgb8();
    let i = (16 * 32 + 16) * 3;
    [px[i], px[i + 1], px[i + 2]]
}

#[test]
fn a_variant_switches_the_mapped_material() {
    let model = open_gltf(&variants_file(), &LoadOptions::default()).unwrap();
    assert_eq!(model.variants(), ["Ruby", "Sapphire"]);
    let with = |v: Option<&str>| {
        let asset = model.pose(&PoseRequest { variant: v.map(str::to_string), ..Default::default() }).unwrap();
        centre_pixel(&asset)
    };
    // Unlit (basic) materials show the base colour: linear 0.5 is sRGB 188.
    assert_eq!(with(None), [188, 188, 188]);
    assert_eq!(with(Some("Ruby")), [255, 0, 0]);
    assert_eq!(with(Some("Sapphire")), [0, 0, 255]);
    let e = model.pose(&PoseRequest { variant: Some("Emerald".into()), ..Default::default() }).unwrap_err().to_string();
    assert!(e.contains("no material variant is named 'Emerald'; the file has 2: Ruby, Sapphire"), "{e}");
}

#[test]
fn a_mapping_to_a_missing_material_is_refused() {
    let text = std::fs::read_to_string(variants_file()).unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    doc["meshes"][0]["primitives"][0]["extensions"]["KHR_materials_variants"]["mappings"][1]["material"] = json!(7);
    let path = tmp("variants_bad.gltf");
    std::fs::write(&path, doc.to_string()).unwrap();
    let model = open_gltf(&path, &LoadOptions::default()).unwrap();
    let e =
        model.pose(&PoseRequest { variant: Some("Sapphire".into()), ..Default::default() }).unwrap_err().to_string();
    assert!(e.contains("mappings[1]: material 7 does not exist"), "{e}");
}

/// Three instances at x = -3, 0, 3; the right one scaled 0.5 and turned 45°
/// about z. The node itself sits at y = 1 (its world matrix comes after the
/// instances'). `node_scale` adds a node scale, which with the turned
/// instance makes a shear (that instance is then a placed copy).
fn instanced_file(name: &str, node_scale: [f32; 3]) -> (PathBuf, Vec<Mat4>) {
    let t = [-3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0];
    let q = Quat::from_rotation_z(std::f32::consts::FRAC_PI_4);
    let r = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, q.x, q.y, q.z, q.w];
    let s = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5];
    let mut extra = f32s(&t);
    extra.extend(f32s(&r));
    extra.extend(f32s(&s));
    let doc = json!({
        "extensionsUsed": ["EXT_mesh_gpu_instancing"],
        "extensionsRequired": ["EXT_mesh_gpu_instancing"],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
        "nodes": [{"mesh": 0, "translation": [0, 1, 0], "scale": node_scale,
                   "extensions": {"EXT_mesh_gpu_instancing": {"attributes": {"TRANSLATION": 3, "ROTATION": 4, "SCALE": 5}}}}],
        "scenes": [{"nodes": [0]}],
        "extraAccessors": [
            {"bufferView": 3, "byteOffset": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 3, "byteOffset": 36, "componentType": 5126, "count": 3, "type": "VEC4"},
            {"bufferView": 3, "byteOffset": 84, "componentType": 5126, "count": 3, "type": "VEC3"},
        ],
    });
    let node = Mat4::from_scale_rotation_translation(Vec3::from_array(node_scale), Quat::IDENTITY, Vec3::Y);
    let instances = (0..3)
        .map(|i| {
            let inst = Mat4::from_scale_rotation_translation(
                Vec3::from_slice(&s[i * 3..]),
                Quat::from_slice(&r[i * 4..]),
                Vec3::from_slice(&t[i * 3..]),
            );
            node * inst
        })
        .collect();
    (write_quad(name, doc, &extra), instances)
}

#[test]
fn instances_share_one_mesh_and_sit_at_their_accessor_transforms() {
    let (path, expected) = instanced_file("instanced", [1.0, 1.0, 1.0]);
    let asset = chiaro_io::gltf::load_gltf(&path, &LoadOptions::default()).unwrap();
    assert_eq!(asset.parts.len(), 3);
    assert!(asset.parts.iter().all(|p| Arc::ptr_eq(&p.mesh, &asset.parts[0].mesh)), "one mesh, shared");
    let mut scene = chiaro::Scene::default();
    asset.add_to_scene(&mut scene, "q", chiaro::Transform::default(), None);
    assert!(scene.objects.iter().all(|o| Arc::ptr_eq(&o.mesh, &asset.parts[0].mesh)), "the scene shares it too");
    assert_eq!(chiaro_io::memory_budget::mesh_bytes(&scene), (4 * 12 + 4 * 12 + 4 * 8 + 6 * 4) as u64);
    // Each object's world vertices are world · instance · vertex.
    for (o, m) in scene.objects.iter().zip(&expected) {
        for p in &o.mesh.positions {
            let (got, want) = (o.transform.matrix().transform_point3(*p), m.transform_point3(*p));
            assert!((got - want).length() < 1e-5, "{got} vs {want}");
        }
    }
    // Rendered from the front: each instance's centre covered by its own object, the gaps empty.
    let options = StageOptions { view: Some((0.0, 0.0)), aspect: 2.0, ..Default::default() };
    let mut scene = stage(&asset, &options).scene;
    (scene.renderer.width, scene.renderer.height) = (128, 64);
    let frame = Renderer::builder().threads(2).build().unwrap();
    let frame = frame.render(&scene, &scene.camera, PassSet { object_id: true, ..Default::default() }).unwrap();
    let ids = frame.object_id.unwrap();
    let id_at = |p: Vec3| {
        let clip = scene.camera.projection_matrix(128, 64) * scene.camera.view_matrix() * p.extend(1.0);
        let ndc = clip.truncate() / clip.w;
        ids[((1.0 - ndc.y) * 32.0) as usize * 128 + ((ndc.x + 1.0) * 64.0) as usize]
    };
    for (i, m) in expected.iter().enumerate() {
        assert_eq!(id_at(m.transform_point3(Vec3::ZERO)), i as u32, "instance {i}");
    }
    for x in [-1.6, 1.6] {
        assert_eq!(id_at(Vec3::new(x, 1.0, 0.0)), u32::MAX, "gap at x = {x}");
    }
}

#[test]
fn a_sheared_instance_is_placed_as_a_copy() {
    // Node scale (2, 1, 1) after a 45°-turned instance: a shear no TRS holds.
    let (path, expected) = instanced_file("sheared", [2.0, 1.0, 1.0]);
    let asset = chiaro_io::gltf::load_gltf(&path, &LoadOptions::default()).unwrap();
    let mut scene = chiaro::Scene::default();
    asset.add_to_scene(&mut scene, "q", chiaro::Transform::default(), None);
    for (o, m) in scene.objects.iter().zip(&expected) {
        let base = &asset.parts[0].mesh.positions;
        for (p, b) in o.mesh.positions.iter().zip(base) {
            let (got, want) = (o.transform.matrix().transform_point3(*p), m.transform_point3(*b));
            assert!((got - want).length() < 1e-5, "{got} vs {want}");
        }
    }
    // Instances 0 and 1 have no rotation: still shared.
    assert!(Arc::ptr_eq(&scene.objects[0].mesh, &scene.objects[1].mesh));
    assert!(!Arc::ptr_eq(&scene.objects[2].mesh, &scene.objects[0].mesh));
}

#[test]
fn instance_attributes_of_different_counts_are_refused() {
    let (path, _) = instanced_file("uneven", [1.0, 1.0, 1.0]);
    let mut doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    doc["accessors"][5]["count"] = json!(2);
    std::fs::write(&path, doc.to_string()).unwrap();
    let e = chiaro_io::gltf::load_gltf(&path, &LoadOptions::default()).unwrap_err().to_string();
    assert!(
        e.contains("EXT_mesh_gpu_instancing: the attributes differ in count (TRANSLATION 3, ROTATION 3, SCALE 2)"),
        "{e}"
    );
}
