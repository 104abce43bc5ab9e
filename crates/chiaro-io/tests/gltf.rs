//! The glTF loader on the Khronos samples in tests/data/gltf.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use chiaro::primitives::SphereGeometry;
use chiaro::scene::{Light, LightKind, MaterialKind, Object, Scene, Transform};
use chiaro::{Camera, PassSet, Projection};
use chiaro_io::gltf::{LoadOptions, load_gltf};
use glam::Vec3;

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gltf").join(rel)
}

#[test]
fn cameras_are_placed_by_their_nodes() {
    let a = load_gltf(&data("Cameras/Cameras.gltf"), &LoadOptions::default()).unwrap();
    assert_eq!(a.cameras.len(), 2);
    let c = a.cameras[0].camera;
    assert!((c.position - Vec3::new(0.5, 0.5, 3.0)).length() < 1e-6);
    assert!((c.look_at - c.position - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
    assert!(matches!(c.projection, Projection::Perspective { fov_y } if (fov_y - 0.7).abs() < 1e-6));
    assert!(
        matches!(a.cameras[1].camera.projection, Projection::Orthographic { right, top, .. } if right == 1.0 && top == 1.0)
    );
}

#[test]
fn texture_coordinates_are_flipped_to_bottom_left() {
    let a = load_gltf(&data("TextureCoordinateTest/TextureCoordinateTest.glb"), &LoadOptions::default()).unwrap();
    // Every uv is in [0, 1]; the top-left quad (highest y) has the highest v after the flip.
    let mut top = (f32::MIN, 0.0f32);
    for p in &a.parts {
        for (pos, uv) in p.mesh.positions.iter().zip(&p.mesh.uvs) {
            assert!((-1e-4..=1.0001).contains(&uv.y), "{uv}");
            if pos.y > top.0 {
                top = (pos.y, uv.y);
            }
        }
    }
    assert!(top.1 > 0.55, "highest vertex has v {}", top.1);
}

#[test]
fn vertex_colours_and_materials_are_read() {
    let a = load_gltf(&data("VertexColorTest/VertexColorTest.glb"), &LoadOptions::default()).unwrap();
    assert!(a.parts.iter().any(|p| !p.mesh.colors.is_empty()));
    assert!(a.materials.iter().all(|m| m.kind == MaterialKind::Standard));
}

#[test]
fn data_uris_load() {
    let a = load_gltf(&data("SimpleTexture/SimpleTexture.gltf"), &LoadOptions::default()).unwrap();
    assert_eq!(a.parts.len(), 1);
    assert!(a.materials[a.parts[0].material].map.is_some());
}

#[test]
fn orientation_test_node_rotations_bake_into_vertices() {
    let a = load_gltf(&data("OrientationTest/OrientationTest.glb"), &LoadOptions::default()).unwrap();
    let (lo, hi) = a.bounds().unwrap();
    // The arrows and targets surround the central cube symmetrically.
    assert!((lo + hi).length() < 0.5, "{lo} {hi}");
    assert!(a.parts.len() > 10);
}

/// One sphere per material under a head-on directional light; returns the
/// peak colour of each sphere.
fn peaks(materials: Vec<chiaro::Material>) -> Vec<Vec3> {
    let n = materials.len();
    let mut scene = Scene {
        camera: Camera {
            projection: Projection::Orthographic { left: 0.0, right: 2.0 * n as f32, top: 1.0, bottom: -1.0 },
            near: 0.1,
            far: 10.0,
            position: Vec3::new(0.0, 0.0, 5.0),
            look_at: Vec3::new(0.0, 0.0, 0.0),
            up: Vec3::Y,
        },
        materials,
        lights: vec![Light::new(
            LightKind::Directional { target: Vec3::ZERO },
            Vec3::ONE,
            3.0,
            Vec3::new(0.0, 0.0, 1.0),
        )],
        ..Scene::default()
    };
    scene.renderer.width = 64 * n as u32;
    scene.renderer.height = 64;
    scene.renderer.background = Vec3::ZERO;
    let mesh = Arc::new(SphereGeometry { width_segments: 64, height_segments: 32, ..SphereGeometry::default() }.mesh());
    for i in 0..n {
        scene.objects.push(Object {
            name: format!("s{i}"),
            mesh: mesh.clone(),
            material: i,
            transform: Transform { position: Vec3::new(2.0 * i as f32 + 1.0, 0.0, 0.0), ..Transform::default() },
            cast_shadow: false,
            receive_shadow: false,
            visible: true,
        });
    }
    let frame = chiaro::Renderer::builder()
        .threads(0)
        .build()
        .and_then(|r| r.render(&scene, &scene.camera, PassSet::default()))
        .unwrap();
    (0..n)
        .map(|i| {
            let mut best = Vec3::ZERO;
            for y in 0..64 {
                for x in 64 * i..64 * (i + 1) {
                    let c = frame.color[y * frame.width as usize + x];
                    if c.element_sum() > best.element_sum() {
                        best = c;
                    }
                }
            }
            best
        })
        .collect()
}

#[test]
fn metal_rough_spheres_highlights_fall_with_roughness_and_metals_tint_specular() {
    let a = load_gltf(&data("MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.glb"), &LoadOptions::default())
        .unwrap();
    // Dielectrics of rising roughness (the file has a grid of factors).
    let mut dielectric: Vec<_> =
        a.materials.iter().filter(|m| m.standard.metalness == 0.0 && m.standard.roughness >= 0.2).cloned().collect();
    dielectric.sort_by(|x, y| x.standard.roughness.total_cmp(&y.standard.roughness));
    dielectric.dedup_by(|x, y| (x.standard.roughness - y.standard.roughness).abs() < 0.05 || x.color != y.color);
    assert!(dielectric.len() >= 3, "{}", dielectric.len());
    let p = peaks(dielectric.clone());
    for w in p.windows(2) {
        assert!(w[1].x < w[0].x + 1e-4, "highlight must fall with roughness: {p:?}");
    }
    assert!(p[0].x > p[p.len() - 1].x * 1.2);
    // A smooth metal's highlight takes its base colour.
    let metal = a
        .materials
        .iter()
        .filter(|m| m.standard.metalness == 1.0 && m.color.x > m.color.z * 1.5)
        .min_by(|x, y| x.standard.roughness.total_cmp(&y.standard.roughness))
        .cloned()
        .expect("a coloured metal");
    let base = metal.color;
    let peak = peaks(vec![metal])[0];
    let ratio = |v: Vec3| v / v.max_element();
    assert!((ratio(peak) - ratio(base)).abs().max_element() < 0.15, "{peak} vs base {base}");
}

#[test]
fn white_rough_dielectric_head_on_is_lambert_less_fresnel_plus_compensated_specular() {
    let m = chiaro::Material {
        kind: MaterialKind::Standard,
        standard: chiaro::StandardParams { metalness: 0.0, roughness: 1.0, ..Default::default() },
        ..chiaro::Material::default()
    };
    let mut scene = Scene {
        camera: Camera {
            projection: Projection::Orthographic { left: -1.0, right: 1.0, top: 1.0, bottom: -1.0 },
            near: 0.1,
            far: 10.0,
            position: Vec3::new(0.0, 0.0, 5.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
        },
        materials: vec![m],
        lights: vec![Light::new(
            LightKind::Directional { target: Vec3::ZERO },
            Vec3::ONE,
            1.0,
            Vec3::new(0.0, 0.0, 1.0),
        )],
        ..Scene::default()
    };
    scene.renderer.width = 8;
    scene.renderer.height = 8;
    let plane = chiaro::primitives::PlaneGeometry { width: 4.0, height: 4.0, width_segments: 1, height_segments: 1 };
    scene.objects.push(Object {
        name: "p".into(),
        mesh: Arc::new(plane.mesh()),
        material: 0,
        transform: Transform::default(),
        cast_shadow: false,
        receive_shadow: false,
        visible: true,
    });
    let frame = chiaro::Renderer::builder()
        .build()
        .and_then(|r| r.render(&scene, &scene.camera, chiaro::PassSet::default()))
        .unwrap();
    let c = frame.color[4 * 8 + 4].x;
    // three.js r187 by hand: F = 0.04 (1 − φ) + φ, φ = exp2(−5.55473 − 6.98316);
    // diffuse (1 − F)/π; specular F · V · D = F · 0.25 · 1/π times the
    // multi-scattering compensation 1 + 0.04 (1/Ess − 1), Ess = 0.3451 + 0.00007
    // (the DFG table's corner texel at roughness 1, dot(N, V) = 1).
    let pi = std::f32::consts::PI;
    let phi = (-5.55473f32 - 6.98316).exp2();
    let f = 0.04 * (1.0 - phi) + phi;
    let ess = 0.345_215 + 0.000_070_5;
    let expected = (1.0 - f) / pi + f * 0.25 / pi * (1.0 + 0.04 * (1.0 / ess - 1.0));
    assert!((c - expected).abs() < 1e-4, "{c} vs {expected}");
}

#[test]
fn a_node_graph_that_is_not_a_tree_is_refused_at_once() {
    // 40 nodes, each listing the next one twice: walked as a tree that is 2^40
    // paths; glTF requires one parent per node, so it is an error, found quickly.
    let nodes: Vec<String> = (0..40)
        .map(|i| if i < 39 { format!("{{\"children\": [{0}, {0}]}}", i + 1) } else { "{\"mesh\": 0}".to_string() })
        .collect();
    let text = format!(
        concat!(
            "{{\"asset\": {{\"version\": \"2.0\"}}, \"buffers\": [{{\"byteLength\": 36, \"uri\": ",
            "\"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA\"}}], ",
            "\"bufferViews\": [{{\"buffer\": 0, \"byteLength\": 36}}], \"accessors\": [{{\"bufferView\": 0, ",
            "\"componentType\": 5126, \"count\": 3, \"type\": \"VEC3\", \"min\": [0, 0, 0], \"max\": [1, 1, 0]}}], ",
            "\"meshes\": [{{\"primitives\": [{{\"attributes\": {{\"POSITION\": 0}}}}]}}], \"nodes\": [{}], ",
            "\"scenes\": [{{\"nodes\": [0]}}]}}"
        ),
        nodes.join(", ")
    );
    let dir = std::env::temp_dir().join(format!("chiaro-dag-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("dag.gltf");
    std::fs::write(&path, text).unwrap();
    let start = std::time::Instant::now();
    let Err(err) = load_gltf(&path, &LoadOptions::default()) else {
        panic!("accepted a node graph that is not a tree")
    };
    assert!(err.to_string().contains("reached twice"), "{err}");
    assert!(start.elapsed().as_secs() < 5);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn unlit_materials_show_their_base_colour_flat() {
    // KHR_materials_unlit's sample: an orange (#FF7F00) and a blue (#007FFF) object whose
    // visible surfaces must be one uniform colour each, whatever the lights.
    let asset = load_gltf(&data("UnlitTest/glTF-Binary/UnlitTest.glb"), &LoadOptions::default()).unwrap();
    let options = chiaro_io::stage::StageOptions { aspect: 160.0 / 90.0, ..Default::default() };
    let mut scene = chiaro_io::stage::stage(&asset, &options).scene;
    (scene.renderer.width, scene.renderer.height) = (160, 90);
    assert!(!scene.lights.is_empty(), "the default rig lights the scene, and must change nothing");
    let renderer = chiaro::Renderer::builder().threads(2).build().unwrap();
    let passes = PassSet { object_id: true, ..PassSet::default() };
    let frame = renderer.render(&scene, &scene.camera, passes).unwrap();
    let rgb = frame.srgb8();
    let ids = frame.object_id.as_deref().unwrap();
    let mut colours: Vec<std::collections::BTreeSet<[u8; 3]>> = vec![Default::default(); scene.objects.len()];
    for (px, &id) in rgb.chunks(3).zip(ids) {
        if id != u32::MAX {
            colours[id as usize].insert([px[0], px[1], px[2]]);
        }
    }
    let seen: Vec<[u8; 3]> = colours
        .iter()
        .filter(|c| !c.is_empty())
        .map(|c| {
            assert_eq!(c.len(), 1, "an unlit surface has one colour, not {c:?}");
            *c.iter().next().unwrap()
        })
        .collect();
    // The sRGB colours the sample names, within one step of rounding.
    for want in [[255u8, 127, 0], [0, 127, 255]] {
        assert!(seen.iter().any(|s| s.iter().zip(&want).all(|(a, b)| a.abs_diff(*b) <= 1)), "{want:?} in {seen:?}");
    }
}
