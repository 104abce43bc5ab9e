//! Normal and bump maps end to end: the lecture's decode through the render,
//! flat maps change nothing, mirrored uvs shade symmetrically, bump ramps tilt
//! by the analytic slope and follow the filtered height per pixel, and baked
//! maps reproduce the geometry they were baked from.

mod common;

use std::sync::Arc;

use chiaro::bake::{BakeOptions, BakeSpace, bake_normals};
use chiaro::primitives::{BoxGeometry, PlaneGeometry, SphereGeometry};
use chiaro::shade::normal_map::decode;
use chiaro::tangent::TangentSource;
use chiaro::texture::{BumpFilter, ColorSpace, Texture, TextureMap};
use chiaro::{Camera, Frame, LightKind, Material, MaterialKind, Mesh, PassSet, Projection, Scene, Side, Transform};
use common::*;
use glam::{Vec2, Vec3, Vec4};

const W: u32 = 64;

fn ortho(half: f32) -> Camera {
    Camera {
        projection: Projection::Orthographic { left: -half, right: half, top: half, bottom: -half },
        near: 0.1,
        far: 100.0,
        position: Vec3::new(0.0, 0.0, 5.0),
        look_at: Vec3::ZERO,
        up: Vec3::Y,
    }
}

fn constant_map(rgb: [u8; 3]) -> TextureMap {
    let px: Vec<u8> = (0..16).flat_map(|_| [rgb[0], rgb[1], rgb[2], 255]).collect();
    TextureMap::new(Arc::new(Texture::from_rgba8(4, 4, &px, ColorSpace::Linear).unwrap()))
}

fn render(scene: &Scene) -> Frame {
    let passes = PassSet { normal: true, uv: true, ..PassSet::default() };
    chiaro::Renderer::builder().threads(2).build().and_then(|r| r.render(scene, &scene.camera, passes)).unwrap()
}

fn lambert_scene(mesh: Mesh, m: Material) -> Scene {
    let mut scene = empty_scene(W, W, ortho(1.0));
    let mat = add_material(&mut scene, m);
    add_object(&mut scene, mesh, mat, Transform::default());
    scene.lights.push(light(LightKind::Directional { target: Vec3::ZERO }, 1.0, Vec3::new(0.3, 0.2, 1.0)));
    scene
}

#[test]
fn lecture_normal_end_to_end_in_every_tangent_mode() {
    let expect = decode(Vec3::new(174.0, 66.0, 230.0) / 255.0).normalize();
    let to_light = Vec3::new(0.3, 0.2, 1.0).normalize();
    for tangents in [TangentSource::Auto, TangentSource::Mesh, TangentSource::MikkTSpace, TangentSource::Derivative] {
        let m = Material {
            kind: MaterialKind::Lambert,
            normal_map: Some(constant_map([174, 66, 230])),
            tangents,
            ..Material::default()
        };
        let frame = render(&lambert_scene(plane_mesh(3.0, 3.0), m));
        let normals = frame.normal.as_ref().unwrap();
        for &(x, y) in &[(32u32, 32u32), (5, 7), (60, 50)] {
            let k = (y * W + x) as usize;
            let n = normals[k];
            assert!((n - expect).length() < 2e-3, "{tangents:?}: normal {n} vs {expect}");
            let shade = expect.dot(to_light) / std::f32::consts::PI;
            assert!(
                (frame.color[k] - Vec3::splat(shade)).abs().max_element() < 2e-3,
                "{tangents:?}: {}",
                frame.color[k]
            );
        }
    }
}

fn srgb_max_diff(a: &Frame, b: &Frame) -> i32 {
    a.to_srgb8().iter().zip(b.to_srgb8()).map(|(&x, y)| (x as i32 - y as i32).abs()).max().unwrap()
}

#[test]
fn flat_normal_map_changes_nothing() {
    let flat = constant_map([128, 128, 255]);
    let mut sphere_no_tangents = SphereGeometry::default().mesh();
    sphere_no_tangents.tangents.clear();
    let cases: Vec<(&str, Mesh, TangentSource)> = vec![
        ("plane", PlaneGeometry { width: 1.5, height: 1.2, ..Default::default() }.mesh(), TangentSource::Auto),
        ("box", BoxGeometry::default().mesh(), TangentSource::Auto),
        ("sphere", SphereGeometry::default().mesh(), TangentSource::Auto),
        ("sphere, mikktspace", sphere_no_tangents.clone(), TangentSource::MikkTSpace),
        ("sphere, derivative", sphere_no_tangents, TangentSource::Derivative),
    ];
    // Exactly flat (float texels 0.5, 0.5, 1): the same image even with highlights.
    let exact =
        TextureMap::new(Arc::new(Texture::from_linear_rgba(1, 1, vec![Vec4::new(0.5, 0.5, 1.0, 1.0)]).unwrap()));
    for (name, mesh, tangents) in cases {
        // 8-bit flat: the decode bias tilts normals by 0.32 degrees (sin = 0.0056),
        // so linear radiance may move by at most 0.0056 * (irradiance ≤ 4 here) / π.
        // Exact flat: the same 8-bit image, highlights included.
        for (map, kind, tolerance) in [(&flat, MaterialKind::Lambert, None), (&exact, MaterialKind::Phong, Some(1))] {
            let base = Material { kind, shininess: 20.0, ..Material::default() };
            let mapped = Material { normal_map: Some(map.clone()), tangents, ..base.clone() };
            let mut a = lambert_scene(mesh.clone(), base);
            let mut b = lambert_scene(mesh.clone(), mapped);
            for s in [&mut a, &mut b] {
                s.objects[0].transform.rotation = Vec3::new(0.4, 0.6, 0.0);
                s.lights.push(light(LightKind::Point { distance: 0.0, decay: 2.0 }, 8.0, Vec3::new(-1.0, 1.5, 2.0)));
            }
            let (fa, fb) = (render(&a), render(&b));
            match tolerance {
                Some(t) => {
                    let diff = srgb_max_diff(&fa, &fb);
                    assert!(diff <= t, "{name} {kind:?}: flat map differs by {diff}");
                }
                None => {
                    let diff =
                        fa.color.iter().zip(&fb.color).map(|(a, b)| (*a - *b).abs().max_element()).fold(0.0, f32::max);
                    assert!(diff <= 0.0056 * 4.0 / std::f32::consts::PI, "{name}: linear difference {diff}");
                }
            }
            let worst = fa
                .normal
                .unwrap()
                .iter()
                .zip(fb.normal.unwrap())
                .filter(|(a, _)| a.is_finite())
                .map(|(a, b)| a.angle_between(b).to_degrees())
                .fold(0.0f32, f32::max);
            // (128, 128, 255) decodes 0.32 degrees off the normal.
            assert!(worst < 0.35, "{name}: flat map tilts normals by {worst} degrees");
        }
    }
}

/// Two quads side by side; the right one's uvs mirror the left's about x = 0.
fn mirrored_strip() -> Mesh {
    let mut mesh = Mesh::default();
    for y in [-1.0f32, 1.0] {
        for (x, u) in [(-1.0f32, 0.0f32), (0.0, 1.0), (1.0, 0.0)] {
            mesh.positions.push(Vec3::new(x, y, 0.0));
            mesh.normals.push(Vec3::Z);
            mesh.uvs.push(Vec2::new(u, (y + 1.0) / 2.0));
        }
    }
    mesh.indices = vec![0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4];
    mesh
}

#[test]
fn mirrored_uvs_shade_symmetrically() {
    for tangents in [TangentSource::Auto, TangentSource::MikkTSpace, TangentSource::Derivative] {
        let m = Material {
            kind: MaterialKind::Lambert,
            normal_map: Some(constant_map([200, 150, 220])),
            tangents,
            ..Material::default()
        };
        let mut scene = lambert_scene(mirrored_strip(), m);
        scene.lights.clear();
        scene.lights.push(light(LightKind::Point { distance: 0.0, decay: 2.0 }, 3.0, Vec3::new(0.0, 0.3, 1.0)));
        let frame = render(&scene);
        let mut worst = 0.0f32;
        for y in 2..W - 2 {
            for x in 2..W / 2 {
                let a = frame.color[(y * W + x) as usize];
                let b = frame.color[(y * W + (W - 1 - x)) as usize];
                worst = worst.max((a - b).abs().max_element());
            }
        }
        assert!(worst < 1e-3, "{tangents:?}: asymmetry {worst}");
        // And the map does tilt the normal: the halves lean away from each other.
        let n = frame.normal.unwrap();
        assert!(n[(32 * W + 10) as usize].x > 0.2 && n[(32 * W + 53) as usize].x < -0.2, "{tangents:?}");
    }
}

/// A linear-data texture whose red channel is f(column, row from the bottom).
fn height_texture(width: u32, height: u32, f: impl Fn(u32, u32) -> f32) -> TextureMap {
    let texels = (0..width * height).map(|k| Vec4::new(f(k % width, height - 1 - k / width), 0.0, 0.0, 1.0)).collect();
    TextureMap::new(Arc::new(Texture::from_linear_rgba(width, height, texels).unwrap()))
}

#[test]
fn bump_ramp_tilts_by_the_analytic_slope() {
    // Red = column / 64 rises 1 per unit u; on a plane 2 wide, the height
    // bump_scale * H rises bump_scale / 2 per world unit along +x.
    let scale = 0.6;
    let m = Material {
        kind: MaterialKind::Lambert,
        bump_map: Some(height_texture(64, 1, |x, _| x as f32 / 64.0)),
        bump_scale: scale,
        ..Material::default()
    };
    let frame = render(&lambert_scene(plane_mesh(2.0, 2.0), m));
    let expect = Vec3::new(-scale / 2.0, 0.0, 1.0).normalize();
    let n = frame.normal.unwrap();
    for &(x, y) in &[(10u32, 10u32), (32, 40), (50, 20)] {
        let got = n[(y * W + x) as usize];
        assert!((got - expect).length() < 1e-3, "{got} vs {expect}");
    }
}

/// The plane covering the 64x64 image exactly, with an 8x8 height map: 8x magnified.
fn magnified(filter: BumpFilter) -> (Frame, TextureMap) {
    let mut rng = Rng::new(5);
    let values: Vec<f32> = (0..64).map(|_| rng.unit() as f32).collect();
    let map = height_texture(8, 8, |x, y| values[(y * 8 + x) as usize]);
    let m = Material {
        kind: MaterialKind::Lambert,
        bump_map: Some(map.clone()),
        bump_scale: 0.05,
        bump_filter: filter,
        ..Material::default()
    };
    (render(&lambert_scene(plane_mesh(2.0, 2.0), m)), map)
}

#[test]
fn magnified_bump_follows_the_filtered_height_per_pixel() {
    let mut jumps = Vec::new();
    for filter in [BumpFilter::Bilinear, BumpFilter::Bicubic] {
        let (frame, map) = magnified(filter);
        let (normals, uvs) = (frame.normal.unwrap(), frame.uv.unwrap());
        let d = 1.0 / W as f32; // du/dx per pixel; v falls as y grows.
        let mut blocks = 0;
        for y in 0..W {
            for x in 0..W {
                let k = (y * W + x) as usize;
                let (_, hx, hy) =
                    map.red_with_screen_derivatives(filter, uvs[k], Vec2::new(d, 0.0), Vec2::new(0.0, -d));
                // World units per pixel: 2 / 64 along x, and y down.
                let grad = Vec3::new(0.05 * hx / (2.0 / W as f32), -0.05 * hy / (2.0 / W as f32), 0.0);
                let expect = (Vec3::Z - grad).normalize();
                assert!((normals[k] - expect).length() < 2e-3, "{filter:?} ({x},{y}): {} vs {expect}", normals[k]);
                // Inside the outer half-texel (clamped, so constant along one axis).
                if x % 2 == 0 && y % 2 == 0 && (4..60).contains(&x) && (4..60).contains(&y) {
                    let q = [k, k + 1, k + W as usize, k + W as usize + 1].map(|i| normals[i]);
                    if q.iter().all(|&n| n == q[0]) {
                        blocks += 1;
                    }
                }
            }
        }
        assert!(blocks < 16, "{filter:?}: {blocks} of 784 interior 2x2 quads are constant");
        let mut worst = 0.0f32;
        for y in 0..W {
            for x in 0..W - 1 {
                let k = (y * W + x) as usize;
                worst = worst.max(normals[k].angle_between(normals[k + 1]));
            }
        }
        jumps.push(worst.to_degrees());
    }
    // Bilinear's gradient jumps at texel edges; the B-spline's is continuous.
    assert!(jumps[1] < 0.5 * jumps[0], "largest pixel-to-pixel turn: bilinear {} vs bicubic {}", jumps[0], jumps[1]);
}

fn angle_deg(a: Vec3, b: Vec3) -> f32 {
    a.normalize().dot(b.normalize()).clamp(-1.0, 1.0).acos().to_degrees()
}

#[test]
fn sphere_baked_onto_a_plane_renders_like_the_sphere() {
    let high = SphereGeometry { width_segments: 128, height_segments: 64, ..Default::default() }.mesh();
    let low = PlaneGeometry { width: 2.4, height: 2.4, ..Default::default() }.mesh();
    let options = BakeOptions { size: 256, max_distance: Some(1.5), ..Default::default() };
    let baked = bake_normals(&high, &low, &options, &|_| {}).unwrap();
    let rgba: Vec<u8> = baked.to_rgb8().chunks(3).flat_map(|c| [c[0], c[1], c[2], 255]).collect();
    let map = TextureMap::new(Arc::new(Texture::from_rgba8(256, 256, &rgba, ColorSpace::Linear).unwrap()));

    let size = 128;
    let mut truth = empty_scene(size, size, ortho(1.2));
    let mat = add_material(&mut truth, material(MaterialKind::Lambert, Vec3::ONE, Side::Front));
    add_object(&mut truth, high, mat, Transform::default());
    let mut fake = empty_scene(size, size, ortho(1.2));
    let m = Material { kind: MaterialKind::Lambert, normal_map: Some(map), ..Material::default() };
    let mat = add_material(&mut fake, m);
    add_object(&mut fake, low, mat, Transform::default());
    let (a, b) = (render(&truth), render(&fake));
    let (na, nb) = (a.normal.unwrap(), b.normal.unwrap());
    let errors: Vec<f32> =
        na.iter().zip(&nb).filter(|(a, b)| a.is_finite() && b.is_finite()).map(|(a, b)| angle_deg(*a, *b)).collect();
    let mean = errors.iter().sum::<f32>() / errors.len() as f32;
    eprintln!("sphere baked on a plane: {} covered pixels, mean normal error {mean:.3} degrees", errors.len());
    assert!(errors.len() > 8000);
    assert!(mean < 2.0, "mean angular error {mean}");
}

/// An icosahedron (radius 1) with smooth radial normals and one uv-atlas cell
/// per face (5 x 4 cells), so no uvs overlap.
pub fn icosahedron() -> (Mesh, Vec<[Vec2; 3]>) {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let v = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .map(|(x, y, z)| Vec3::new(x, y, z).normalize());
    let faces = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mut mesh = Mesh::default();
    let mut cells = Vec::new();
    for (f, face) in faces.iter().enumerate() {
        let (cx, cy) = ((f % 5) as f32 / 5.0, (f / 5) as f32 / 4.0);
        let uv = [Vec2::new(0.02, 0.02), Vec2::new(0.18, 0.02), Vec2::new(0.10, 0.23)].map(|p| Vec2::new(cx, cy) + p);
        for (k, &i) in face.iter().enumerate() {
            mesh.positions.push(v[i]);
            mesh.normals.push(v[i]);
            mesh.uvs.push(uv[k]);
            mesh.indices.push(mesh.positions.len() as u32 - 1);
        }
        cells.push(uv);
    }
    (mesh, cells)
}

#[test]
fn icosahedron_bake_reproduces_sphere_normals() {
    let high = SphereGeometry { width_segments: 256, height_segments: 128, ..Default::default() }.mesh();
    let (low, cells) = icosahedron();
    let size = 256;
    let d = 0.4;
    let options = BakeOptions { size, max_distance: Some(d), space: BakeSpace::Object, ..Default::default() };
    let baked = bake_normals(&high, &low, &options, &|_| {}).unwrap();
    assert_eq!(baked.misses, 0);
    let mut errors = Vec::new();
    for y in 0..size {
        for x in 0..size {
            let k = (y * size + x) as usize;
            if !baked.covered[k] {
                continue;
            }
            let p = Vec2::new((x as f32 + 0.5) / size as f32, 1.0 - (y as f32 + 0.5) / size as f32);
            for (f, uv) in cells.iter().enumerate() {
                let b = bary2(
                    (uv[0].x as f64, uv[0].y as f64),
                    (uv[1].x as f64, uv[1].y as f64),
                    (uv[2].x as f64, uv[2].y as f64),
                    (p.x as f64, p.y as f64),
                );
                if b.iter().any(|&w| w < -1e-4) {
                    continue;
                }
                let idx = [0, 1, 2].map(|j| low.indices[f * 3 + j] as usize);
                let pos: Vec3 = (0..3).map(|j| low.positions[idx[j]] * b[j] as f32).sum();
                let n: Vec3 = (0..3).map(|j| low.normals[idx[j]] * b[j] as f32).sum::<Vec3>().normalize();
                // The ray from pos + d n inwards meets the unit sphere where |o - t n| = 1.
                let o = pos + n * d;
                let (bq, cq) = (o.dot(n), o.length_squared() - 1.0);
                let t = bq - (bq * bq - cq).sqrt();
                errors.push(angle_deg(baked.normals[k], o - n * t));
                break;
            }
        }
    }
    let mean = errors.iter().sum::<f32>() / errors.len() as f32;
    let worst = errors.iter().cloned().fold(0.0f32, f32::max);
    eprintln!("icosahedron bake: {} texels, mean error {mean:.4} degrees, worst {worst:.4}", errors.len());
    assert!(errors.len() > 5000 && mean < 2.0, "mean angular error {mean}");
}

#[test]
fn bake_refuses_bad_layouts() {
    use chiaro::bake::BakeError;
    let high = SphereGeometry::default().mesh();
    let options = BakeOptions { size: 64, ..Default::default() };
    let (mut low, _) = icosahedron();
    low.uvs.clear();
    assert_eq!(bake_normals(&high, &low, &options, &|_| {}).err(), Some(BakeError::NoUvs));
    let (mut low, _) = icosahedron();
    low.uvs[4].x = 1.5;
    assert!(matches!(bake_normals(&high, &low, &options, &|_| {}), Err(BakeError::UvOutside { triangle: 1, .. })));
    let (mut low, _) = icosahedron();
    for k in 3..6 {
        low.uvs[k] = low.uvs[k - 3];
    }
    assert!(matches!(bake_normals(&high, &low, &options, &|_| {}), Err(BakeError::UvOverlap { .. })));
}
