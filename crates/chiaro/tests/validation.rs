//! The library refuses inconsistent input with an error instead of a panic or
//! silently misaligned attributes.

mod common;

use chiaro::{MaterialKind, Mesh, RenderError, Side, Transform};
use common::*;
use glam::{Vec2, Vec3};

fn scene_with(mesh: Mesh) -> chiaro::Scene {
    let mut scene = empty_scene(32, 32, perspective_camera(45.0, Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO));
    let m = add_material(&mut scene, material(MaterialKind::Basic, Vec3::ONE, Side::Double));
    add_object(&mut scene, plane_mesh(1.0, 1.0), m, Transform::default());
    add_object(&mut scene, mesh, m, Transform::default());
    scene
}

fn render(scene: &chiaro::Scene) -> Result<chiaro::Frame, RenderError> {
    chiaro::Renderer::builder().threads(1).build()?.render(scene, &scene.camera, chiaro::PassSet::default())
}

fn refused(mesh: Mesh, words: &str) {
    match render(&scene_with(mesh)) {
        Err(
            e @ (RenderError::AttributeCount { object: 1, .. }
            | RenderError::IndexCount { object: 1, .. }
            | RenderError::IndexOutOfRange { object: 1, .. }
            | RenderError::NonFinite { object: 1, .. }),
        ) => assert!(e.to_string().contains(words), "{e}"),
        Err(e) => panic!("wrong error: {e}"),
        Ok(_) => panic!("accepted a bad mesh"),
    }
}

#[test]
fn inconsistent_meshes_are_errors() {
    let good = plane_mesh(1.0, 1.0);
    refused(Mesh { uvs: vec![], ..good.clone() }, "uvs");
    refused(Mesh { normals: vec![Vec3::Z], ..good.clone() }, "normals");
    refused(Mesh { indices: vec![0, 1], ..good.clone() }, "multiple of 3");
    refused(Mesh { indices: vec![0, 1, 4], ..good.clone() }, "index 4");
    let mut fine = good.clone();
    fine.uvs[0] = Vec2::ZERO;
    assert!(render(&scene_with(fine)).is_ok());
}

#[test]
fn shadow_maps_have_a_frame_budget() {
    // An 8192² point-light cube alone would hold 1.6 GB of depth: refused up front.
    let mut scene = scene_with(plane_mesh(1.0, 1.0));
    scene.renderer.shadow_map.enabled = true;
    for x in [0.0, 1.0] {
        let mut l = light(chiaro::LightKind::Point { distance: 0.0, decay: 2.0 }, 1.0, Vec3::new(x, 3.0, 0.0));
        l.cast_shadow = true;
        l.shadow.map_size = 8192;
        scene.lights.push(l);
    }
    match render(&scene) {
        Err(e @ RenderError::ShadowTexels { light: 0, .. }) => assert!(e.to_string().contains("lights[0]"), "{e}"),
        Err(e) => panic!("wrong error: {e}"),
        Ok(_) => panic!("accepted 3 GB of shadow maps"),
    }
    // A 1024² cube is well within it.
    scene.lights.truncate(1);
    scene.lights[0].shadow.map_size = 1024;
    assert!(render(&scene).is_ok());
}

/// The camera passed to `Renderer::render` (not only `scene.camera`) is
/// checked, with a typed error: the checks of `cameras_that_render_nothing_are_errors`
/// below, plus what only an intrinsics camera or a far plane can get wrong.
#[test]
fn the_camera_passed_to_render_is_checked() {
    use chiaro::{Intrinsics, Projection};
    let scene = scene_with(plane_mesh(1.0, 1.0));
    let r = chiaro::Renderer::builder().threads(1).build().unwrap();
    let refused = |camera: chiaro::Camera, words: &str| match r.render(&scene, &camera, chiaro::PassSet::default()) {
        Err(e @ (RenderError::CameraProjection(..) | RenderError::CameraRange { .. } | RenderError::CameraPose(_))) => {
            assert!(e.to_string().contains(words), "{e}")
        }
        Err(e) => panic!("wrong error: {e}"),
        Ok(_) => panic!("rendered from a camera that cannot form an image"),
    };
    let c = scene.camera;
    refused(chiaro::Camera { projection: Projection::Perspective { fov_y: 0.0 }, ..c }, "field of view");
    let k = Intrinsics { fx: 0.0, fy: 10.0, cx: 16.0, cy: 16.0 };
    refused(chiaro::Camera { projection: Projection::Intrinsics(k), ..c }, "fx, fy > 0");
    refused(chiaro::Camera { far: f32::INFINITY, ..c }, "near");
}

#[test]
fn too_many_threads_is_an_error_not_a_hang() {
    match chiaro::Renderer::builder().threads(100_000).build() {
        Err(e @ RenderError::TooManyThreads { .. }) => assert!(e.to_string().contains("at most 1024"), "{e}"),
        other => panic!("expected TooManyThreads, got {other:?}"),
    }
}

#[test]
fn non_finite_meshes_and_transforms_are_errors() {
    let good = plane_mesh(1.0, 1.0);
    let mut m = good.clone();
    m.positions[2].x = f32::NAN;
    refused(m, "vertex 2 has a non-finite position");
    let mut m = good.clone();
    m.uvs[1].y = f32::INFINITY;
    refused(m, "vertex 1 has a non-finite uv");
    let mut m = good.clone();
    m.normals[0] = Vec3::splat(f32::NAN);
    refused(m, "vertex 0 has a non-finite normal");
    let mut scene = scene_with(good);
    scene.objects[1].transform.scale.x = f32::INFINITY;
    let e = render(&scene).err().expect("refused").to_string();
    assert!(e.contains("its transform is not finite"), "{e}");
}

#[test]
fn mikktspace_is_not_run_on_non_finite_vertices() {
    // MikkTSpace loops forever on NaN positions and panics on infinite uvs:
    // both are refused before it runs.
    let mut m = plane_mesh(1.0, 1.0);
    m.positions[0] = Vec3::splat(f32::NAN);
    let e = chiaro::tangent::with_mikktspace(&m).unwrap_err();
    assert!(e.to_string().contains("vertex 0 has a non-finite position"), "{e}");
    let mut m = plane_mesh(1.0, 1.0);
    m.uvs[3] = Vec2::new(f32::INFINITY, 0.0);
    let e = chiaro::tangent::with_mikktspace(&m).unwrap_err();
    assert!(e.to_string().contains("vertex 3 has a non-finite uv"), "{e}");
}

#[test]
fn cameras_that_render_nothing_are_errors() {
    let check = |edit: &dyn Fn(&mut chiaro::Camera), words: &str| {
        let mut scene = scene_with(plane_mesh(1.0, 1.0));
        edit(&mut scene.camera);
        let e = render(&scene).err().expect("refused").to_string();
        assert!(e.contains(words), "{e}");
    };
    check(&|c| c.projection = chiaro::Projection::Perspective { fov_y: 0.0 }, "field of view must be in (0, 180)");
    check(&|c| c.projection = chiaro::Projection::Perspective { fov_y: std::f32::consts::PI }, "must be in (0, 180)");
    check(&|c| c.position.x = f32::INFINITY, "must be finite");
    check(&|c| c.look_at = c.position, "no view direction");
    check(
        &|c| c.projection = chiaro::Projection::Orthographic { left: 1.0, right: 1.0, top: 1.0, bottom: -1.0 },
        "left != right",
    );
}

#[test]
fn vsm_moments_and_blur_are_in_the_shadow_budget() {
    let with_lights = |n: usize, size: u32, samples: u32| {
        let mut scene = scene_with(plane_mesh(1.0, 1.0));
        scene.renderer.shadow_map.enabled = true;
        scene.renderer.shadow_map.kind = chiaro::ShadowType::Vsm;
        for i in 0..n {
            let mut l = light(
                chiaro::LightKind::Spot { target: Vec3::ZERO, angle: 0.5, penumbra: 0.0, distance: 0.0, decay: 2.0 },
                1.0,
                Vec3::new(i as f32, 3.0, 0.0),
            );
            l.cast_shadow = true;
            l.shadow.map_size = size;
            l.shadow.blur_samples = samples;
            scene.lights.push(l);
        }
        render(&scene).err().map(|e| e.to_string())
    };
    // 4 x 8192² VSM maps hold 4.3 GB with their moments: refused.
    let e = with_lights(4, 8192, 8).expect("refused");
    assert!(e.contains("lights[0]: shadow maps would total"), "{e}");
    // The case: three 8192² VSM lights with 64 blur samples took 40 s;
    // one such map with its moments is 470 M texels of the 268 M allowed.
    let e = with_lights(3, 8192, 64).expect("refused");
    assert!(e.contains("lights[0]: shadow maps would total 469762048 texels; the limit is 268435456"), "{e}");
    // Two 4096² maps fit, but 128 blur samples each would read 8.6 G texels.
    let e = with_lights(2, 4096, 128).expect("refused");
    assert!(e.contains("lights[1]: the VSM blur would read 8589934592 texels"), "{e}");
}
