//! Shading sanity values from three.js's physically based light units, and
//! light shapes checked against analytic answers per pixel.

mod common;

use chiaro::color::linear_to_srgb8;
use chiaro::{Camera, Frame, LightKind, MaterialKind, PassSet, Projection, Scene, Side, Transform};
use common::*;
use glam::{DVec3, Vec3};

fn render_ids(scene: &Scene) -> Frame {
    let passes = PassSet { object_id: true, ..Default::default() };
    chiaro::Renderer::builder().threads(2).build().and_then(|r| r.render(scene, &scene.camera, passes)).unwrap()
}

/// A white Lambert 10x10 plane on z = 0 facing +z, seen head-on from `camera_z`.
fn lambert_plane_scene(width: u32, height: u32, camera_z: f32, kind: MaterialKind) -> Scene {
    let camera = perspective_camera(45.0, Vec3::new(0.0, 0.0, camera_z), Vec3::ZERO);
    let mut scene = empty_scene(width, height, camera);
    let mut m = material(kind, Vec3::ONE, Side::Front);
    m.specular = Vec3::ZERO;
    let mat = add_material(&mut scene, m);
    add_object(&mut scene, plane_mesh(10.0, 10.0), mat, Transform::default());
    scene
}

fn assert_plane_is(frame: &Frame, value: u8, what: &str) {
    let ids = frame.object_id.as_ref().unwrap();
    let srgb = frame.to_srgb8();
    let mut n = 0;
    for (i, &id) in ids.iter().enumerate() {
        if id == 0 {
            assert_eq!(&srgb[3 * i..3 * i + 3], &[value; 3], "{what}: pixel {i}");
            n += 1;
        }
    }
    assert!(n == ids.len(), "{what}: the plane should fill the image ({n} of {})", ids.len());
}

/// The DESIGN sanity value: white directional light, intensity 1, head-on on a
/// white Lambert surface: E = 1, outgoing = 1/pi linear = sRGB 153.
#[test]
fn directional_head_on_is_153() {
    assert_eq!(linear_to_srgb8(lambert(1.0) as f32), 153);
    for kind in [MaterialKind::Lambert, MaterialKind::Phong] {
        let mut scene = lambert_plane_scene(64, 48, 3.0, kind);
        scene.lights.push(light(LightKind::Directional { target: Vec3::ZERO }, 1.0, Vec3::new(0.0, 0.0, 10.0)));
        assert_plane_is(&render_ids(&scene), 153, &format!("directional on {kind:?} (no specular)"));
    }
    // Intensity 2 doubles the linear radiance, not the sRGB value.
    let mut scene = lambert_plane_scene(64, 48, 3.0, MaterialKind::Lambert);
    scene.lights.push(light(LightKind::Directional { target: Vec3::ZERO }, 2.0, Vec3::new(0.0, 0.0, 10.0)));
    let frame = render_ids(&scene);
    for c in &frame.color {
        assert!((c.x as f64 - lambert(2.0)).abs() < 1e-6, "{c}");
    }
    // At 60 degrees incidence the irradiance halves: linear 0.5/pi.
    let mut scene = lambert_plane_scene(64, 48, 3.0, MaterialKind::Lambert);
    let dir = Vec3::new(60f32.to_radians().sin(), 0.0, 60f32.to_radians().cos());
    scene.lights.push(light(LightKind::Directional { target: Vec3::ZERO }, 1.0, dir * 5.0));
    for c in &render_ids(&scene).color {
        assert!((c.x as f64 - lambert(0.5)).abs() < 1e-6, "{c}");
    }
}

#[test]
fn ambient_intensity_one_is_153() {
    let mut scene = lambert_plane_scene(64, 48, 3.0, MaterialKind::Lambert);
    scene.lights.push(light(LightKind::Ambient, 1.0, Vec3::ZERO));
    assert_plane_is(&render_ids(&scene), 153, "ambient");
    // A hemisphere light whose sky is straight along the normal gives the same.
    let mut scene = lambert_plane_scene(64, 48, 3.0, MaterialKind::Lambert);
    scene.lights.push(light(LightKind::Hemisphere { ground_color: Vec3::ZERO }, 1.0, Vec3::new(0.0, 0.0, 1.0)));
    assert_plane_is(&render_ids(&scene), 153, "hemisphere, sky along the normal");
}

/// Point light with decay 2: E = I cos(theta) / d^2. Centre pixel ratio for
/// heights 1 and 2 is 4, and the whole image follows I h / d^3.
#[test]
fn point_light_inverse_square() {
    // Odd size: pixel (32, 32)'s centre looks exactly at the origin.
    let (w, h) = (65u32, 65u32);
    let centre = |height: f32| {
        let mut scene = lambert_plane_scene(w, h, 5.0, MaterialKind::Lambert);
        scene.lights.push(light(LightKind::Point { distance: 0.0, decay: 2.0 }, 1.0, Vec3::new(0.0, 0.0, height)));
        let frame = render_ids(&scene);
        // Every pixel: the analytic irradiance at the ray's hit point.
        for y in 0..h {
            for x in 0..w {
                let (o, d) = camera_ray(&scene.camera, w, h, x as f64 + 0.5, y as f64 + 0.5);
                let t = ray_plane(o, d, DVec3::ZERO, DVec3::Z).unwrap();
                let p = o + d * t;
                let dist = (DVec3::new(0.0, 0.0, height as f64) - p).length();
                let want = lambert(height as f64 / (dist * dist * dist));
                let got = frame.color[(y * w + x) as usize].x as f64;
                assert!(((got - want) / want).abs() < 1e-4, "height {height}, ({x},{y}): {got} vs {want}");
            }
        }
        frame.color[(32 * w + 32) as usize].x as f64
    };
    let (near, far) = (centre(1.0), centre(2.0));
    assert!((near / far - 4.0).abs() < 1e-3, "ratio {}", near / far);
    assert!((near - lambert(1.0)).abs() < 1e-5);
}

/// A spot light straight above a plane, seen through an orthographic camera so
/// that each pixel's world point is known exactly: full inside
/// angle*(1 - penumbra), zero outside angle, monotonic across the penumbra.
#[test]
fn spot_cone_radial_profile() {
    let (w, h) = (101u32, 101u32);
    let camera = Camera {
        projection: Projection::Orthographic { left: -2.0, right: 2.0, top: 2.0, bottom: -2.0 },
        near: 0.1,
        far: 20.0,
        position: Vec3::new(0.0, 0.0, 5.0),
        look_at: Vec3::ZERO,
        up: Vec3::Y,
    };
    let mut scene = empty_scene(w, h, camera);
    let mat = add_material(&mut scene, material(MaterialKind::Lambert, Vec3::ONE, Side::Front));
    add_object(&mut scene, plane_mesh(6.0, 6.0), mat, Transform::default());
    let (angle, penumbra) = (30f64.to_radians(), 0.5);
    scene.lights.push(light(
        LightKind::Spot {
            target: Vec3::ZERO,
            angle: angle as f32,
            penumbra: penumbra as f32,
            distance: 0.0,
            decay: 0.0,
        },
        std::f32::consts::PI,
        Vec3::new(0.0, 0.0, 1.0),
    ));
    let frame = render_ids(&scene);
    let mut profile = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let wx = -2.0 + 4.0 * (x as f64 + 0.5) / w as f64;
            let wy = 2.0 - 4.0 * (y as f64 + 0.5) / h as f64;
            let r = (wx * wx + wy * wy).sqrt();
            let theta = r.atan(); // angle off the spot axis, light at height 1
            let cos_incidence = theta.cos();
            // With intensity pi on white Lambert, colour = spot factor * cos(incidence).
            let c = frame.color[(y * w + x) as usize].x as f64;
            let spot = c / cos_incidence;
            let margin = 0.3f64.to_radians();
            if theta < angle * (1.0 - penumbra) - margin {
                assert!((spot - 1.0).abs() < 1e-4, "inside the full cone at {theta}: {spot}");
            } else if theta > angle + margin {
                assert_eq!(c, 0.0, "outside the cone at {theta}");
            }
            profile.push((theta, spot));
        }
    }
    profile.sort_by(|a, b| a.0.total_cmp(&b.0));
    for pair in profile.windows(2) {
        assert!(pair[1].1 <= pair[0].1 + 1e-4, "not monotonic: {:?} then {:?}", pair[0], pair[1]);
    }
    let edge = profile.iter().filter(|(_, s)| *s > 0.05 && *s < 0.95).count();
    assert!(edge > 100, "the penumbra should be a visible soft edge ({edge} pixels)");
    // The penumbra is where three.js puts it: between the two cone angles.
    for &(theta, s) in &profile {
        if s > 0.01 && s < 0.99 {
            assert!(theta > angle * (1.0 - penumbra) - 0.01 && theta < angle + 0.01, "{theta}: {s}");
        }
    }
}

/// The Phong highlight sits where the view direction mirrors the light about
/// the normal; without specular the image is flat.
#[test]
fn phong_highlight_at_mirror_direction() {
    let (w, h) = (65u32, 65u32);
    let camera_pos = DVec3::new(1.5, 0.0, 1.5);
    for (light_dir, mirror) in [
        // Light from (-1, 0, 1): the mirror point seen from (1.5, 0, 1.5) is the origin.
        (DVec3::new(-1.0, 0.0, 1.0), DVec3::ZERO),
        // Light from (-1, 0, 2): the direction to the camera must be (1, 0, 2)/sqrt 5,
        // so the mirror point is camera - 0.75 (1, 0, 2) = (0.75, 0, 0).
        (DVec3::new(-1.0, 0.0, 2.0), DVec3::new(0.75, 0.0, 0.0)),
    ] {
        let camera = perspective_camera(45.0, camera_pos.as_vec3(), Vec3::ZERO);
        let mut scene = empty_scene(w, h, camera);
        let mut m = material(MaterialKind::Phong, Vec3::ONE, Side::Front);
        m.specular = Vec3::splat(0.5);
        m.shininess = 30.0;
        let mat = add_material(&mut scene, m);
        add_object(&mut scene, plane_mesh(10.0, 10.0), mat, Transform::default());
        scene.lights.push(light(LightKind::Directional { target: Vec3::ZERO }, 1.0, light_dir.as_vec3() * 5.0));
        let frame = render_ids(&scene);
        let ids = frame.object_id.as_ref().unwrap();
        assert!(ids.iter().all(|&i| i == 0), "the plane fills the view");
        let (best, peak) = frame
            .color
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.x.total_cmp(&b.1.x))
            .map(|(i, c)| (i as u32, c.x as f64))
            .unwrap();
        let (bx, by) = (best % w, best / w);
        let (mx, my, _) = project(&scene.camera, w, h, mirror);
        let dist = ((bx as f64 + 0.5 - mx).powi(2) + (by as f64 + 0.5 - my).powi(2)).sqrt();
        assert!(dist <= 1.5, "highlight at ({bx},{by}), mirror point projects to ({mx:.2},{my:.2})");
        // The diffuse part is constant (directional light): the peak is specular.
        let cos_nl = light_dir.normalize().z;
        let diffuse = lambert(cos_nl);
        assert!(peak > 2.0 * diffuse, "peak {peak} vs diffuse {diffuse}");
        // Lambert on the same scene: flat.
        scene.materials[0].kind = MaterialKind::Lambert;
        let flat = render_ids(&scene);
        for c in &flat.color {
            assert!((c.x as f64 - diffuse).abs() < 1e-5, "{c} vs {diffuse}");
        }
    }
}

#[test]
fn emissive_intensity_scales_emissive_on_lambert_and_phong_too() {
    // No lights: a lit material shows only its emissive, times emissive_intensity (three.js's
    // emissivemap_fragment applies it on lambert, phong and standard alike).
    let camera = common::perspective_camera(40.0, Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO);
    for kind in [MaterialKind::Lambert, MaterialKind::Phong, MaterialKind::Standard] {
        for reference in [false, true] {
            let mut scene = common::empty_scene(16, 16, camera);
            let mut m = common::material(kind, Vec3::ONE, chiaro::Side::Front);
            m.emissive = Vec3::new(0.2, 0.1, 0.05);
            m.standard.emissive_intensity = 2.0;
            let id = common::add_material(&mut scene, m);
            let plane =
                chiaro::primitives::PlaneGeometry { width: 4.0, height: 4.0, width_segments: 1, height_segments: 1 };
            common::add_object(&mut scene, plane.mesh(), id, chiaro::Transform::default());
            let renderer = chiaro::Renderer::builder().threads(1).reference_shading(reference).build().unwrap();
            let frame = renderer.render(&scene, &scene.camera, chiaro::PassSet::default()).unwrap();
            let c = frame.color[8 * 16 + 8];
            assert!((c - Vec3::new(0.4, 0.2, 0.1)).abs().max_element() < 1e-6, "{kind:?} (reference {reference}): {c}");
        }
    }
}
