//! Perspective-correct vs affine interpolation: the lecture's worked example
//! through the real setup/interpolation code, and a grazing textured plane
//! whose uv pass is checked against an analytic ray-plane intersection.

mod common;

use chiaro::geometry::ClipVertex;
use chiaro::interpolate::barycentrics;
use chiaro::setup::{Viewport, perspective_planes, setup_triangle};
use chiaro::{MaterialKind, PassSet, Side, Transform};
use common::*;
use glam::{DVec3, Vec2, Vec3, Vec4};

/// The lecture: α = β = 0.5, γ = 0, u = (1, 2, 3), z = (1, 2, 3) gives
/// u = 1.5 uncorrected and u* = 1.0 / 0.75 = 1.333... corrected.
#[test]
fn lecture_worked_example() {
    let viewport = Viewport { width: 64, height: 64 };
    // Screen positions (pixel space): the midpoint of v0-v1 is the centre of pixel (20, 10).
    let screen = [(10.5f32, 10.5f32), (30.5, 10.5), (20.5, 50.5)];
    let w = [1.0f32, 2.0, 3.0];
    let clip: [Vec4; 3] = std::array::from_fn(|i| {
        let (sx, sy) = screen[i];
        let nx = sx / 64.0 * 2.0 - 1.0;
        let ny = 1.0 - sy / 64.0 * 2.0;
        Vec4::new(nx * w[i], ny * w[i], 0.0, w[i])
    });
    let u = [1.0f32, 2.0, 3.0];
    let (x, y) = (20.5, 10.5);

    // Corrected: the perspective planes of the triangle.
    let planes = perspective_planes(clip, viewport).expect("triangle has area");
    let b = barycentrics(&planes, x, y);
    let corrected = b.w[0] * u[0] + b.w[1] * u[1] + b.w[2] * u[2];
    // By the lecture's formula, written out independently.
    let (alpha, beta, gamma) = (0.5f64, 0.5, 0.0);
    let z = [1.0f64, 2.0, 3.0];
    let num = alpha * 1.0 / z[0] + beta * 2.0 / z[1] + gamma * 3.0 / z[2];
    let den = alpha / z[0] + beta / z[1] + gamma / z[2];
    assert!((num / den - 4.0 / 3.0).abs() < 1e-12);
    assert!((corrected as f64 - 4.0 / 3.0).abs() < 1e-5, "corrected u = {corrected}, want 1.333...");
    // The corrected weights are (2/3, 1/3, 0), and Σ e_i = 1/w at the point, the
    // lecture's denominator Σ λ_i / z_i = 0.75 (1/w is linear in screen space).
    assert!((b.w[0] - 2.0 / 3.0).abs() < 1e-6 && (b.w[1] - 1.0 / 3.0).abs() < 1e-6 && b.w[2].abs() < 1e-6);
    let s: f64 = planes.iter().map(|p| p[0] * x + p[1] * y + p[2]).sum();
    assert!((s - den).abs() < 1e-9, "sum of planes = 1/w = {s}, want {den}");

    // Uncorrected: the affine planes from the setup stage.
    let corners = [Vec3::X, Vec3::Y, Vec3::Z];
    let sub: [ClipVertex; 3] = std::array::from_fn(|i| ClipVertex { clip: clip[i], bary: corners[i] });
    let (_, shade) = setup_triangle(sub, None, 0, [0, 1, 2], viewport, |_| true).expect("triangle is kept");
    let b = barycentrics(&shade.planes, x, y);
    let affine = b.w[0] * u[0] + b.w[1] * u[1] + b.w[2] * u[2];
    assert!((affine as f64 - 1.5).abs() < 1e-5, "affine u = {affine}, want 1.5");

    // The setup stage given the perspective planes passes them through unchanged.
    let (_, shade) = setup_triangle(sub, Some(&planes), 0, [0, 1, 2], viewport, |_| true).unwrap();
    let b = barycentrics(&shade.planes, x, y);
    assert!(((b.w[0] * u[0] + b.w[1] * u[1] + b.w[2] * u[2]) as f64 - 4.0 / 3.0).abs() < 1e-5);
}

/// The corrected interpolation equals the lecture's formula at arbitrary
/// screen barycentrics, not only at the worked example's point.
#[test]
fn perspective_planes_match_lecture_formula_everywhere() {
    let (width, height) = (97u32, 61u32);
    let viewport = Viewport { width, height };
    let screen = [(3.25f64, 7.5f64), (90.0, 12.75), (40.125, 58.0)];
    let w = [0.7f64, 4.0, 13.0];
    let u = [0.2f64, -1.0, 5.0];
    let clip: [Vec4; 3] = std::array::from_fn(|i| {
        let (nx, ny) = pixel_ndc(width, height, screen[i].0, screen[i].1);
        Vec4::new((nx * w[i]) as f32, (ny * w[i]) as f32, 0.0, w[i] as f32)
    });
    let planes = perspective_planes(clip, viewport).unwrap();
    let mut rng = Rng::new(7);
    for _ in 0..200 {
        let (mut a, mut b) = (rng.unit(), rng.unit());
        if a + b > 1.0 {
            (a, b) = (1.0 - a, 1.0 - b);
        }
        let l = [1.0 - a - b, a, b];
        let x = l[0] * screen[0].0 + l[1] * screen[1].0 + l[2] * screen[2].0;
        let y = l[0] * screen[0].1 + l[1] * screen[1].1 + l[2] * screen[2].1;
        let want = (0..3).map(|i| l[i] * u[i] / w[i]).sum::<f64>() / (0..3).map(|i| l[i] / w[i]).sum::<f64>();
        let bary = barycentrics(&planes, x, y);
        let got: f64 = (0..3).map(|i| bary.w[i] as f64 * u[i]).sum();
        assert!((got - want).abs() < 1e-4 * (1.0 + want.abs()), "at {l:?}: {got} vs {want}");
    }
}

const W: u32 = 160;
const H: u32 = 120;

/// A 20x20 single-quad plane on y = 0 (normal +y), seen from height 1 at
/// distances 3..23: the whole plane is on screen within the guard band, so no
/// clipping happens and the affine answer is plain screen-linear interpolation.
fn grazing_scene(perspective: bool) -> (chiaro::Scene, chiaro::Mesh, Transform) {
    let camera = perspective_camera(45.0, Vec3::new(0.0, 1.0, 13.0), Vec3::new(0.0, 0.0, 3.0));
    let mut scene = empty_scene(W, H, camera);
    scene.renderer.perspective_correct = perspective;
    let mut m = material(MaterialKind::Basic, Vec3::ONE, Side::Front);
    m.map = Some(checker_map(8, 4, [255, 255, 255], [40, 40, 40]));
    let mat = add_material(&mut scene, m);
    let mesh = plane_mesh(20.0, 20.0);
    let transform = Transform { rotation: Vec3::new(-std::f32::consts::FRAC_PI_2, 0.0, 0.0), ..Default::default() };
    add_object(&mut scene, mesh.clone(), mat, transform);
    (scene, mesh, transform)
}

/// The plane's uv at a world point on it: local (x, y, 0) -> world (x, 0, -y),
/// and PlaneGeometry's uv is ((x + w/2) / w, (y + h/2) / h).
fn plane_uv(p: DVec3) -> (f64, f64) {
    ((p.x + 10.0) / 20.0, (-p.z + 10.0) / 20.0)
}

fn render_uv(scene: &chiaro::Scene) -> (Vec<Vec2>, chiaro::render::RenderStats) {
    let passes = PassSet { uv: true, ..Default::default() };
    let frame = chiaro::Renderer::builder().threads(2).build().unwrap().render(scene, &scene.camera, passes).unwrap();
    (frame.uv.unwrap(), frame.stats)
}

#[test]
fn grazing_plane_uv_is_the_ray_plane_intersection() {
    let (scene, _, _) = grazing_scene(true);
    let (uv, stats) = render_uv(&scene);
    assert_eq!(stats.raster_triangles, 2, "the plane should not need clipping");
    let covered = uv.iter().filter(|v| !v.x.is_nan()).count();
    let inner = interior(W, H, |i| !uv[i].x.is_nan());
    assert!(covered > 5000, "plane covers {covered} pixels");
    assert!(inner.len() * 10 > covered * 8, "{} interior of {covered}", inner.len());
    let mut max_err = 0f64;
    for &(x, y) in &inner {
        let (o, d) = camera_ray(&scene.camera, W, H, x as f64 + 0.5, y as f64 + 0.5);
        let t = ray_plane(o, d, DVec3::ZERO, DVec3::Y).expect("interior pixel sees the plane");
        let (u, v) = plane_uv(o + d * t);
        let got = uv[(y * W + x) as usize];
        let err = (got.x as f64 - u).abs().max((got.y as f64 - v).abs());
        max_err = max_err.max(err);
        assert!(err < 1e-3, "pixel ({x},{y}): uv {got} vs analytic ({u}, {v})");
    }
    // Every pixel the analytic ray says is inside the plane (with a margin) is covered.
    for y in 0..H {
        for x in 0..W {
            let (o, d) = camera_ray(&scene.camera, W, H, x as f64 + 0.5, y as f64 + 0.5);
            if let Some(t) = ray_plane(o, d, DVec3::ZERO, DVec3::Y) {
                let (u, v) = plane_uv(o + d * t);
                if u > 0.01 && u < 0.99 && v > 0.01 && v < 0.99 {
                    assert!(!uv[(y * W + x) as usize].x.is_nan(), "pixel ({x},{y}) should show the plane");
                }
            }
        }
    }
    eprintln!("grazing plane: {} interior pixels, max uv error {max_err:e}", inner.len());
}

#[test]
fn affine_mode_is_screen_linear_per_triangle() {
    let (scene, mesh, transform) = grazing_scene(false);
    let (uv, stats) = render_uv(&scene);
    assert_eq!(stats.raster_triangles, 2);
    let (correct, _) = render_uv(&grazing_scene(true).0);
    // Project the mesh's vertices with our own camera model.
    let model = transform.matrix();
    let screen: Vec<(f64, f64)> = mesh
        .positions
        .iter()
        .map(|&p| {
            let (x, y, _) = project(&scene.camera, W, H, model.transform_point3(p).as_dvec3());
            (x, y)
        })
        .collect();
    let inner = interior(W, H, |i| !uv[i].x.is_nan());
    assert!(inner.len() > 4000);
    let mut max_mode_diff = 0f64;
    let mut checked = 0;
    for &(x, y) in &inner {
        let p = (x as f64 + 0.5, y as f64 + 0.5);
        // The triangle containing the pixel centre (on the shared diagonal both agree).
        let mut expected = None;
        for t in mesh.indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
            let l = bary2(screen[a], screen[b], screen[c], p);
            if l.iter().all(|&v| v >= -1e-9) {
                let u = l[0] * mesh.uvs[a].x as f64 + l[1] * mesh.uvs[b].x as f64 + l[2] * mesh.uvs[c].x as f64;
                let v = l[0] * mesh.uvs[a].y as f64 + l[1] * mesh.uvs[b].y as f64 + l[2] * mesh.uvs[c].y as f64;
                expected = Some((u, v));
                break;
            }
        }
        let (u, v) = expected.expect("interior pixel lies in one of the quad's triangles");
        let got = uv[(y * W + x) as usize];
        let err = (got.x as f64 - u).abs().max((got.y as f64 - v).abs());
        assert!(err < 1e-3, "pixel ({x},{y}): affine uv {got} vs screen-linear ({u}, {v})");
        let c = correct[(y * W + x) as usize];
        if !c.x.is_nan() {
            max_mode_diff = max_mode_diff.max((c - got).abs().max_element() as f64);
        }
        checked += 1;
    }
    assert!(checked > 4000);
    assert!(max_mode_diff > 0.05, "affine and perspective uv differ by only {max_mode_diff}");
    eprintln!("affine vs perspective: max uv difference {max_mode_diff}");
}
