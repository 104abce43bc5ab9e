//! Multisample anti-aliasing: edge pixels blend surface and background by the
//! fraction of samples covered; one sample gives only the two colours.

mod common;

use chiaro::{Camera, Frame, MaterialKind, Projection, Scene, Side, Transform};
use common::*;
use glam::Vec3;

const N: u32 = 64;

/// An orthographic camera whose view maps world (x, y) to pixel (x, N - y).
fn pixel_camera() -> Camera {
    Camera {
        projection: Projection::Orthographic { left: 0.0, right: N as f32, top: N as f32, bottom: 0.0 },
        near: 0.1,
        far: 20.0,
        position: Vec3::new(0.0, 0.0, 5.0),
        look_at: Vec3::new(0.0, 0.0, 0.0),
        up: Vec3::Y,
    }
}

/// A white unlit 30x40 rectangle on black, left edge at x = 20.5 and right edge
/// at x = 50.5 (both through pixel-centre columns), rotated by `angle` about its centre.
fn rect(samples: u32, angle: f32) -> Frame {
    let mut scene: Scene = empty_scene(N, N, pixel_camera());
    scene.renderer.samples = samples;
    let mat = add_material(&mut scene, material(MaterialKind::Basic, Vec3::ONE, Side::Front));
    let t =
        Transform { position: Vec3::new(35.5, 32.0, 0.0), rotation: Vec3::new(0.0, 0.0, angle), ..Default::default() };
    add_object(&mut scene, plane_mesh(30.0, 40.0), mat, t);
    chiaro::Renderer::builder()
        .threads(2)
        .build()
        .and_then(|r| r.render(&scene, &scene.camera, chiaro::PassSet::default()))
        .unwrap()
}

#[test]
fn half_covered_edge_pixels_blend() {
    let one = rect(1, 0.0);
    let four = rect(4, 0.0);
    for y in 0..N {
        for x in 0..N {
            let i = (y * N + x) as usize;
            let c1 = one.color[i].x;
            assert!(c1 == 0.0 || c1 == 1.0, "1 sample: ({x},{y}) = {c1}");
            // Rows 12..52 are inside the rectangle's vertical extent.
            let inside_rows = (12..52).contains(&y);
            let c4 = four.color[i].x;
            if inside_rows && (x == 20 || x == 50) {
                // The edge runs through the pixel centre: 2 of the 4 samples are covered.
                assert!((c4 - 0.5).abs() < 1e-6, "4 samples: edge pixel ({x},{y}) = {c4}");
                // One sample: the top-left rule gives the left edge's pixels to the
                // rectangle and not the right edge's.
                assert_eq!(c1, if x == 20 { 1.0 } else { 0.0 }, "1 sample: edge pixel ({x},{y})");
            } else if inside_rows && (21..50).contains(&x) {
                assert_eq!((c1, c4), (1.0, 1.0), "interior ({x},{y})");
            } else if !(11..=52).contains(&y) || !(20..=50).contains(&x) {
                assert_eq!((c1, c4), (0.0, 0.0), "outside ({x},{y})");
            }
        }
    }
}

#[test]
fn slanted_edges_take_sample_fractions() {
    let one = rect(1, 0.3);
    let four = rect(4, 0.3);
    let sixteen = rect(16, 0.3);
    let mut partial4 = 0;
    let mut partial16 = 0;
    for i in 0..(N * N) as usize {
        let c1 = one.color[i].x;
        assert!(c1 == 0.0 || c1 == 1.0, "1 sample gives only the two colours: {c1}");
        let c4 = four.color[i].x;
        let k = c4 * 4.0;
        assert!((k - k.round()).abs() < 1e-5, "4 samples: {c4} is not a multiple of 1/4");
        if c4 > 0.0 && c4 < 1.0 {
            partial4 += 1;
        }
        let c16 = sixteen.color[i].x;
        let k = c16 * 16.0;
        assert!((k - k.round()).abs() < 1e-4, "16 samples: {c16} is not a multiple of 1/16");
        if c16 > 0.0 && c16 < 1.0 {
            partial16 += 1;
        }
    }
    // The perimeter is ~140 px; most edge pixels are partially covered.
    assert!(partial4 > 80 && partial16 > 80, "partial pixels: {partial4} (4x), {partial16} (16x)");
    // The covered area is the rectangle's area (30 x 40) to within the edge sampling error.
    let area = |f: &Frame| f.color.iter().map(|c| c.x as f64).sum::<f64>();
    for (f, tol) in [(&one, 40.0), (&four, 15.0), (&sixteen, 6.0)] {
        assert!((area(f) - 1200.0).abs() < tol, "area {} vs 1200", area(f));
    }
}

#[test]
fn partly_covered_pixels_never_extrapolate_attributes() {
    // Centroid sampling: at 16x, a rotated plane's edge pixels are shaded at the
    // mean of their covered samples, so the uv pass stays inside the plane's [0,1]
    // uvs and depth stays finite (shading at the pixel centre extrapolates).
    for samples in [4, 8, 16] {
        let mut scene: Scene = empty_scene(N, N, pixel_camera());
        scene.renderer.samples = samples;
        let mat = add_material(&mut scene, material(MaterialKind::Basic, Vec3::ONE, Side::Front));
        let t = Transform {
            position: Vec3::new(32.0, 32.0, 0.0),
            rotation: Vec3::new(0.0, 0.0, 0.3),
            ..Default::default()
        };
        add_object(&mut scene, plane_mesh(30.0, 40.0), mat, t);
        let passes = chiaro::PassSet { uv: true, depth: true, ..Default::default() };
        let frame = chiaro::Renderer::builder()
            .threads(1)
            .build()
            .and_then(|r| r.render(&scene, &scene.camera, passes))
            .unwrap();
        let mut edge_pixels = 0;
        for (uv, depth) in frame.uv.unwrap().iter().zip(frame.depth.unwrap()) {
            if uv.is_nan() {
                assert!(depth.is_infinite());
                continue;
            }
            assert!(depth.is_finite());
            let inside = (0.0..=1.0).contains(&uv.x) && (0.0..=1.0).contains(&uv.y);
            assert!(inside, "{samples}x: uv {uv} outside the plane's uvs");
            if uv.x < 0.02 || uv.x > 0.98 || uv.y < 0.02 || uv.y > 0.98 {
                edge_pixels += 1;
            }
        }
        assert!(edge_pixels > 50, "{samples}x: only {edge_pixels} edge pixels checked");
    }
}

#[test]
fn coplanar_surfaces_show_the_later_one() {
    // three.js's default depth test is LessEqual, so a later coplanar object wins.
    let mut scene: Scene = empty_scene(N, N, pixel_camera());
    let red = add_material(&mut scene, material(MaterialKind::Basic, Vec3::X, Side::Front));
    let green = add_material(&mut scene, material(MaterialKind::Basic, Vec3::Y, Side::Front));
    let t = Transform { position: Vec3::new(32.0, 32.0, 0.0), ..Default::default() };
    add_object(&mut scene, plane_mesh(20.0, 20.0), red, t);
    add_object(&mut scene, plane_mesh(20.0, 20.0), green, t);
    let frame = chiaro::Renderer::builder()
        .threads(1)
        .build()
        .and_then(|r| r.render(&scene, &scene.camera, chiaro::PassSet::default()))
        .unwrap();
    assert_eq!(frame.color[(32 * N + 32) as usize], Vec3::Y);
}
