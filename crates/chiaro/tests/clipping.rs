//! Near-plane clipping: triangles that cross the near plane or reach behind the
//! camera render the same as the same geometry clipped by hand in world space,
//! and both agree with an analytic ray-triangle intersection.

mod common;

use chiaro::{Camera, Frame, MaterialKind, Mesh, PassSet, Scene, Side, Transform};
use common::*;
use glam::{DVec3, Vec2, Vec3};

const W: u32 = 128;
const H: u32 = 96;
const NEAR: f32 = 0.5;

fn camera() -> Camera {
    let mut c = perspective_camera(60.0, Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0));
    c.near = NEAR;
    c.far = 50.0;
    c
}

/// A polygon with per-vertex uv as a triangle-fan mesh.
fn fan_mesh(poly: &[(DVec3, Vec2)]) -> Mesh {
    let mut mesh = Mesh::default();
    for &(p, uv) in poly {
        mesh.positions.push(p.as_vec3());
        mesh.normals.push(Vec3::Z);
        mesh.uvs.push(uv);
    }
    for k in 1..poly.len() as u32 - 1 {
        mesh.indices.extend_from_slice(&[0, k, k + 1]);
    }
    mesh
}

fn scene_with(mesh: Mesh) -> Scene {
    let mut scene = empty_scene(W, H, camera());
    let mat = add_material(&mut scene, material(MaterialKind::Basic, Vec3::ONE, Side::Double));
    add_object(&mut scene, mesh, mat, Transform::default());
    scene
}

fn render_passes(scene: &Scene) -> Frame {
    let passes = PassSet { uv: true, depth: true, object_id: true, ..Default::default() };
    chiaro::Renderer::builder().threads(2).build().and_then(|r| r.render(scene, &scene.camera, passes)).unwrap()
}

/// Sutherland-Hodgman against the near plane in WORLD space (the camera sits at
/// the origin looking down -z, so the near plane is z = -near), with uv
/// interpolated linearly along each cut edge (uv is affine over the triangle).
fn clip_near(poly: &[(DVec3, Vec2)]) -> Vec<(DVec3, Vec2)> {
    let plane_z = -(NEAR as f64);
    let inside = |p: DVec3| p.z <= plane_z;
    let mut out = Vec::new();
    for i in 0..poly.len() {
        let (a, ua) = poly[i];
        let (b, ub) = poly[(i + 1) % poly.len()];
        if inside(a) {
            out.push((a, ua));
        }
        if inside(a) != inside(b) {
            let t = (plane_z - a.z) / (b.z - a.z);
            let mut p = a + (b - a) * t;
            p.z = plane_z;
            out.push((p, ua + (ub - ua) * t as f32));
        }
    }
    out
}

/// The analytic answer at a pixel: uv and view depth where the pixel's ray hits
/// the triangle, if it does (in front of the near plane).
fn analytic(tri: &[(DVec3, Vec2); 3], x: u32, y: u32) -> Option<(Vec2, f64)> {
    let cam = camera();
    let (o, d) = camera_ray(&cam, W, H, x as f64 + 0.5, y as f64 + 0.5);
    let [a, b, c] = tri.map(|v| v.0);
    let n = (b - a).cross(c - a);
    let t = ray_plane(o, d, a, n)?;
    let p = o + d * t;
    let nn = n.dot(n);
    let l = [(c - b).cross(p - b).dot(n) / nn, (a - c).cross(p - c).dot(n) / nn, (b - a).cross(p - a).dot(n) / nn];
    let depth = -p.z;
    if l.iter().any(|&v| v < 0.0) || depth < NEAR as f64 {
        return None;
    }
    let uv = tri[0].1.as_dvec2() * l[0] + tri[1].1.as_dvec2() * l[1] + tri[2].1.as_dvec2() * l[2];
    Some((uv.as_vec2(), depth))
}

fn check_case(name: &str, tri: [(DVec3, Vec2); 3], expected_raster_triangles: usize) {
    let clipped = clip_near(&tri);
    assert!(clipped.len() >= 3, "{name}: hand clipping left nothing");
    let full = render_passes(&scene_with(fan_mesh(&tri)));
    let pre = render_passes(&scene_with(fan_mesh(&clipped)));
    assert_eq!(full.stats.raster_triangles, expected_raster_triangles, "{name}: the renderer should clip");

    let (fid, pid) = (full.object_id.as_ref().unwrap(), pre.object_id.as_ref().unwrap());
    let (fuv, puv) = (full.uv.as_ref().unwrap(), pre.uv.as_ref().unwrap());
    let (fd, pd) = (full.depth.as_ref().unwrap(), pre.depth.as_ref().unwrap());
    let covered = fid.iter().filter(|&&i| i == 0).count();
    assert!(covered > 500, "{name}: only {covered} pixels covered");
    let mut coverage_mismatch = 0;
    let mut max_uv = 0f32;
    let mut max_depth = 0f32;
    for i in 0..(W * H) as usize {
        if (fid[i] == 0) != (pid[i] == 0) {
            coverage_mismatch += 1;
            continue;
        }
        if fid[i] != 0 {
            assert!(fuv[i].x.is_nan() && fd[i] == f32::INFINITY, "{name}: empty pixel must have NaN uv / inf depth");
            continue;
        }
        max_uv = max_uv.max((fuv[i] - puv[i]).abs().max_element());
        max_depth = max_depth.max((fd[i] - pd[i]).abs());
    }
    assert!(coverage_mismatch <= 6, "{name}: coverage differs at {coverage_mismatch} pixels");
    assert!(max_uv < 1e-4, "{name}: uv differs by {max_uv}");
    assert!(max_depth < 1e-4, "{name}: depth differs by {max_depth}");

    // Against the ray-triangle intersection, away from the silhouette.
    let inner = interior(W, H, |i| fid[i] == 0);
    assert!(inner.len() * 10 > covered * 8);
    for (x, y) in inner {
        let i = (y * W + x) as usize;
        let (uv, depth) = analytic(&tri, x, y).unwrap_or_else(|| panic!("{name}: ({x},{y}) should miss"));
        assert!((fuv[i] - uv).abs().max_element() < 1e-3, "{name}: ({x},{y}) uv {} vs {uv}", fuv[i]);
        assert!(((fd[i] as f64 - depth) / depth).abs() < 1e-4, "{name}: ({x},{y}) depth {} vs {depth}", fd[i]);
    }
}

#[test]
fn vertex_between_eye_and_near_plane() {
    let tri = [
        (DVec3::new(-1.5, -1.0, -3.0), Vec2::new(0.0, 0.0)),
        (DVec3::new(1.5, -1.0, -3.0), Vec2::new(1.0, 0.0)),
        (DVec3::new(0.05, 0.05, -0.3), Vec2::new(0.5, 1.0)),
    ];
    // One vertex cut off: a quad, two raster triangles. The vertex and the part
    // of the triangle nearer than the near plane project inside the image, so
    // without clipping they would be drawn.
    check_case("near crossing", tri, 2);
}

#[test]
fn vertex_behind_the_camera() {
    let tri = [
        (DVec3::new(-2.0, -1.0, -4.0), Vec2::new(0.0, 0.0)),
        (DVec3::new(2.0, -1.2, -3.5), Vec2::new(1.0, 0.0)),
        (DVec3::new(0.3, 0.5, 1.0), Vec2::new(0.5, 1.0)),
    ];
    check_case("behind camera", tri, 2);
}

#[test]
fn two_vertices_behind_the_camera() {
    let tri = [
        (DVec3::new(-0.5, -0.4, -4.0), Vec2::new(0.0, 0.0)),
        (DVec3::new(1.2, 0.3, 1.5), Vec2::new(1.0, 0.0)),
        (DVec3::new(-1.4, 0.9, 2.0), Vec2::new(0.0, 1.0)),
    ];
    // Two vertices cut off: still a triangle.
    check_case("two behind", tri, 1);
}
