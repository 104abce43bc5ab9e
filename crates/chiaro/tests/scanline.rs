//! The lecture's scanline form of perspective-correct interpolation, written
//! independently here, must agree with the renderer's barycentric form: walk
//! the triangle's edges and spans interpolating 1/z, u/z and v/z linearly in
//! screen space, divide per pixel, and compare with the `uv` pass. The affine
//! variant (interpolating u and v themselves) must match the `--affine` mode.

mod common;

use chiaro::{MaterialKind, Mesh, PassSet, Side, Transform};
use common::*;
use glam::{DVec3, Vec2, Vec3};

/// Per-vertex data the scanline walk interpolates: screen x, then either
/// (1/z, u/z, v/z) for the perspective form or (1, u, v) for the affine form.
#[derive(Clone, Copy)]
struct EdgePoint {
    x: f64,
    q: [f64; 3],
}

fn lerp(a: EdgePoint, b: EdgePoint, t: f64) -> EdgePoint {
    EdgePoint { x: a.x + (b.x - a.x) * t, q: std::array::from_fn(|i| a.q[i] + (b.q[i] - a.q[i]) * t) }
}

/// Scan-converts one triangle given in pixel space; returns uv per covered pixel centre.
fn scanline_uv(screen: [(f64, f64); 3], q: [[f64; 3]; 3], width: u32, height: u32) -> Vec<Option<Vec2>> {
    let mut out = vec![None; (width * height) as usize];
    let mut v: Vec<usize> = vec![0, 1, 2];
    v.sort_by(|&a, &b| screen[a].1.total_cmp(&screen[b].1));
    let point = |i: usize| EdgePoint { x: screen[i].0, q: q[i] };
    let (top, mid, bot) = (v[0], v[1], v[2]);
    let on_edge = |a: usize, b: usize, y: f64| {
        let t = (y - screen[a].1) / (screen[b].1 - screen[a].1);
        lerp(point(a), point(b), t)
    };
    for row in 0..height {
        let y = row as f64 + 0.5;
        if y < screen[top].1 || y >= screen[bot].1 {
            continue;
        }
        // The long edge top->bottom, and the short edge on the same rows.
        let long = on_edge(top, bot, y);
        let short = if y < screen[mid].1 { on_edge(top, mid, y) } else { on_edge(mid, bot, y) };
        let (l, r) = if long.x <= short.x { (long, short) } else { (short, long) };
        for col in 0..width {
            let x = col as f64 + 0.5;
            if x < l.x || x >= r.x {
                continue;
            }
            let p = lerp(l, r, (x - l.x) / (r.x - l.x));
            out[(row * width + col) as usize] = Some(Vec2::new((p.q[1] / p.q[0]) as f32, (p.q[2] / p.q[0]) as f32));
        }
    }
    out
}

fn triangle_scene(perspective_correct: bool) -> (chiaro::Scene, [DVec3; 3], [Vec2; 3]) {
    let camera = perspective_camera(60.0, Vec3::new(0.0, 1.0, 2.0), Vec3::new(0.0, 0.0, -4.0));
    let mut scene = empty_scene(160, 120, camera);
    scene.renderer.perspective_correct = perspective_correct;
    // A floor triangle receding from 0.5 to 12 units in front of the camera.
    let positions = [Vec3::new(-2.0, 0.0, 1.5), Vec3::new(2.5, 0.0, 0.5), Vec3::new(0.5, 0.0, -10.0)];
    let uvs = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.1), Vec2::new(0.3, 1.0)];
    let mesh = Mesh {
        positions: positions.to_vec(),
        normals: vec![Vec3::Y; 3],
        uvs: uvs.to_vec(),
        indices: vec![0, 1, 2],
        ..Default::default()
    };
    let m = add_material(&mut scene, material(MaterialKind::Basic, Vec3::ONE, Side::Double));
    add_object(&mut scene, mesh, m, Transform::default());
    (scene, positions.map(|p| p.as_dvec3()), uvs)
}

fn compare(perspective_correct: bool) -> (usize, f32) {
    let (scene, world, uvs) = triangle_scene(perspective_correct);
    let (w, h) = (scene.renderer.width, scene.renderer.height);
    let frame = chiaro::Renderer::builder()
        .threads(1)
        .build()
        .and_then(|r| r.render(&scene, &scene.camera, PassSet { uv: true, ..PassSet::default() }))
        .unwrap();
    let uv_pass = frame.uv.unwrap();
    let projected = world.map(|p| project(&scene.camera, w, h, p));
    let screen = projected.map(|(x, y, _)| (x, y));
    let q: [[f64; 3]; 3] = std::array::from_fn(|i| {
        let (u, v) = (uvs[i].x as f64, uvs[i].y as f64);
        if perspective_correct {
            let z = projected[i].2;
            [1.0 / z, u / z, v / z]
        } else {
            [1.0, u, v]
        }
    });
    let reference = scanline_uv(screen, q, w, h);
    let mut compared = 0;
    let mut worst = 0f32;
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            // Interior pixels only: the 3x3 neighbourhood is inside in both, so
            // edge rounding (fill rule vs half-open spans) does not matter.
            let inside = |dx: i32, dy: i32| reference[((y as i32 + dy) as u32 * w + (x as i32 + dx) as u32) as usize];
            if (-1..=1).any(|dy| (-1..=1).any(|dx| inside(dx, dy).is_none())) {
                continue;
            }
            let expected = reference[(y * w + x) as usize].unwrap();
            let got = uv_pass[(y * w + x) as usize];
            worst = worst.max((got - expected).abs().max_element());
            compared += 1;
        }
    }
    (compared, worst)
}

#[test]
fn scanline_perspective_form_equals_the_barycentric_uv_pass() {
    let (compared, worst) = compare(true);
    assert!(compared > 2000, "only {compared} interior pixels");
    assert!(worst < 1e-4, "max |uv - scanline uv| = {worst}");
}

#[test]
fn scanline_affine_form_equals_the_affine_mode() {
    let (compared, worst) = compare(false);
    assert!(compared > 2000, "only {compared} interior pixels");
    assert!(worst < 1e-4, "max |uv - affine scanline uv| = {worst}");
}

#[test]
fn the_two_forms_differ_on_this_triangle() {
    // Guards the two tests above: if the forms agreed here, they could not tell
    // perspective-correct from affine interpolation.
    let (scene, world, uvs) = triangle_scene(true);
    let (w, h) = (scene.renderer.width, scene.renderer.height);
    let projected = world.map(|p| project(&scene.camera, w, h, p));
    let screen = projected.map(|(x, y, _)| (x, y));
    let correct = scanline_uv(
        screen,
        std::array::from_fn(|i| {
            let z = projected[i].2;
            [1.0 / z, uvs[i].x as f64 / z, uvs[i].y as f64 / z]
        }),
        w,
        h,
    );
    let affine = scanline_uv(screen, std::array::from_fn(|i| [1.0, uvs[i].x as f64, uvs[i].y as f64]), w, h);
    let max = correct
        .iter()
        .zip(&affine)
        .filter_map(|(a, b)| Some((a.as_ref()? - b.as_ref()?).abs().max_element()))
        .fold(0f32, f32::max);
    assert!(max > 0.1, "forms differ by only {max}");
}
