//! Face culling per material side (three.js `side`), and the flipped normal
//! of back faces on double-sided materials.

mod common;

use chiaro::{Frame, LightKind, MaterialKind, PassSet, Side, Transform};
use common::*;
use glam::Vec3;

/// A white Lambert plane on z = 0 facing +z, camera on the `camera_z` side,
/// directional light from the `light_z` side.
fn view(side: Side, camera_z: f32, light_z: f32) -> Frame {
    let camera = perspective_camera(45.0, Vec3::new(0.0, 0.0, camera_z), Vec3::ZERO);
    let mut scene = empty_scene(48, 32, camera);
    let mat = add_material(&mut scene, material(MaterialKind::Lambert, Vec3::ONE, side));
    add_object(&mut scene, plane_mesh(2.0, 2.0), mat, Transform::default());
    scene.lights.push(light(LightKind::Directional { target: Vec3::ZERO }, 1.0, Vec3::new(0.0, 0.0, light_z)));
    let passes = PassSet { object_id: true, normal: true, ..Default::default() };
    chiaro::Renderer::builder().threads(1).build().and_then(|r| r.render(&scene, &scene.camera, passes)).unwrap()
}

fn covered(frame: &Frame) -> usize {
    frame.object_id.as_ref().unwrap().iter().filter(|&&i| i == 0).count()
}

/// Every covered pixel has this normal and this sRGB value.
fn assert_shading(frame: &Frame, normal: Vec3, srgb: u8, what: &str) {
    let ids = frame.object_id.as_ref().unwrap();
    let normals = frame.normal.as_ref().unwrap();
    let bytes = frame.to_srgb8();
    assert!(covered(frame) > 200, "{what}: plane not visible");
    for i in 0..ids.len() {
        if ids[i] == 0 {
            assert!((normals[i] - normal).length() < 1e-5, "{what}: normal {} want {normal}", normals[i]);
            assert_eq!(&bytes[3 * i..3 * i + 3], &[srgb; 3], "{what}: pixel {i}");
        }
    }
}

#[test]
fn plane_seen_from_behind() {
    // Front: culled, nothing drawn at all.
    let f = view(Side::Front, -3.0, -1.0);
    assert_eq!(covered(&f), 0);
    assert!(f.color.iter().all(|&c| c == Vec3::ZERO));
    // Back and Double: drawn, shaded with the normal facing the camera (-z),
    // so a light on the camera's side lights it: 1/pi -> 153.
    assert_shading(&view(Side::Back, -3.0, -1.0), -Vec3::Z, 153, "back side, light behind");
    assert_shading(&view(Side::Double, -3.0, -1.0), -Vec3::Z, 153, "double side, light behind");
    // With the light on the front side only, the back face gets no direct light:
    // it would be lit if the normal were not flipped.
    assert_shading(&view(Side::Double, -3.0, 1.0), -Vec3::Z, 0, "double side, light in front");
    assert_shading(&view(Side::Back, -3.0, 1.0), -Vec3::Z, 0, "back side, light in front");
}

#[test]
fn plane_seen_from_the_front() {
    assert_shading(&view(Side::Front, 3.0, 1.0), Vec3::Z, 153, "front side");
    assert_shading(&view(Side::Double, 3.0, 1.0), Vec3::Z, 153, "double side");
    assert_shading(&view(Side::Double, 3.0, -1.0), Vec3::Z, 0, "double side, light behind");
    assert_eq!(covered(&view(Side::Back, 3.0, 1.0)), 0, "back side seen from the front is culled");
    // Same coverage whichever side is drawn.
    assert_eq!(covered(&view(Side::Front, 3.0, 1.0)), covered(&view(Side::Back, -3.0, -1.0)));
}

#[test]
fn mirroring_scale_keeps_faces_outward() {
    // A box is symmetric, so mirroring it in x must render the same: a negative
    // determinant reverses screen winding and has to be compensated.
    let render_box = |scale: Vec3| {
        let camera = perspective_camera(45.0, Vec3::new(2.0, 1.5, 3.0), Vec3::ZERO);
        let mut scene = empty_scene(96, 72, camera);
        scene.lights.push(light(LightKind::Directional { target: Vec3::ZERO }, 1.0, Vec3::new(1.0, 2.0, 3.0)));
        let m = add_material(&mut scene, material(MaterialKind::Lambert, Vec3::ONE, Side::Front));
        let mesh = chiaro::primitives::BoxGeometry::default().mesh();
        add_object(&mut scene, mesh, m, Transform { scale, ..Default::default() });
        let passes = PassSet { normal: true, object_id: true, ..Default::default() };
        chiaro::Renderer::builder().threads(1).build().and_then(|r| r.render(&scene, &scene.camera, passes)).unwrap()
    };
    let plain = render_box(Vec3::ONE);
    for scale in [Vec3::new(-1.0, 1.0, 1.0), Vec3::new(1.0, -1.0, -1.0), Vec3::new(-1.0, -1.0, -1.0)] {
        let mirrored = render_box(scale);
        assert!(covered(&plain) > 300, "only {} pixels", covered(&plain));
        assert_eq!(covered(&mirrored), covered(&plain), "scale {scale}");
        let worst =
            plain.color.iter().zip(&mirrored.color).map(|(a, b)| (*a - *b).abs().max_element()).fold(0f32, f32::max);
        assert!(worst < 1e-3, "scale {scale}: colour differs by {worst}");
    }
}
