//! Shared helpers for the integration tests: scene builders and an
//! independent camera model (f64, written from the three.js conventions, not
//! from the library's matrices) for analytic answers.
#![allow(dead_code)]

use std::sync::Arc;

use chiaro::primitives::PlaneGeometry;
use chiaro::texture::{ColorSpace, Texture, TextureMap};
use chiaro::{Camera, Light, LightKind, Material, MaterialKind, Mesh, Object, Projection, Scene, Side, Transform};
use glam::{DVec3, Vec3};

/// Every pass the packet kernels write per pixel (the packet-vs-reference tests compare them all).
pub fn surface_passes() -> chiaro::PassSet {
    chiaro::PassSet {
        depth: true,
        uv: true,
        normal: true,
        object_id: true,
        albedo: true,
        shadow: false,
        light_depth: false,
    }
}

/// `scene` from its own camera with [`surface_passes`]: the packet kernels or
/// the scalar reference shader (`reference`), on one SIMD path and thread count.
pub fn render_with(scene: &Scene, reference: bool, simd: chiaro::SimdPath, threads: usize) -> chiaro::Frame {
    chiaro::Renderer::builder()
        .threads(threads)
        .simd(simd)
        .reference_shading(reference)
        .build()
        .and_then(|r| r.render(scene, &scene.camera, surface_passes()))
        .unwrap()
}

/// A scene with no objects, no lights, a black background and the given camera.
pub fn empty_scene(width: u32, height: u32, camera: Camera) -> Scene {
    let mut scene = Scene { camera, ..Default::default() };
    scene.renderer.width = width;
    scene.renderer.height = height;
    scene.renderer.background = Vec3::ZERO;
    scene
}

pub fn perspective_camera(fov_deg: f32, position: Vec3, look_at: Vec3) -> Camera {
    Camera {
        projection: Projection::Perspective { fov_y: fov_deg.to_radians() },
        near: 0.1,
        far: 100.0,
        position,
        look_at,
        up: Vec3::Y,
    }
}

pub fn material(kind: MaterialKind, color: Vec3, side: Side) -> Material {
    Material { kind, color, side, ..Default::default() }
}

/// Adds a material and returns its index.
pub fn add_material(scene: &mut Scene, m: Material) -> usize {
    scene.materials.push(m);
    scene.materials.len() - 1
}

pub fn add_object(scene: &mut Scene, mesh: Mesh, material: usize, transform: Transform) -> usize {
    scene.objects.push(Object {
        name: format!("object{}", scene.objects.len()),
        mesh: Arc::new(mesh),
        material,
        transform,
        cast_shadow: false,
        receive_shadow: false,
        visible: true,
    });
    scene.objects.len() - 1
}

pub fn plane_mesh(width: f32, height: f32) -> Mesh {
    PlaneGeometry { width, height, width_segments: 1, height_segments: 1 }.mesh()
}

pub fn at(position: Vec3) -> Transform {
    Transform { position, ..Default::default() }
}

pub fn light(kind: LightKind, intensity: f32, position: Vec3) -> Light {
    Light::new(kind, Vec3::ONE, intensity, position)
}

/// A deterministic pseudo-random generator (xorshift64*), for jittered inputs.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A checkerboard colour map (sRGB), `cells` x `cells` squares of `cell` texels.
pub fn checker_map(cells: u32, cell: u32, a: [u8; 3], b: [u8; 3]) -> TextureMap {
    let n = cells * cell;
    let mut rgba = Vec::with_capacity((n * n * 4) as usize);
    for y in 0..n {
        for x in 0..n {
            let c = if ((x / cell) + (y / cell)) & 1 == 0 { a } else { b };
            rgba.extend_from_slice(&[c[0], c[1], c[2], 255]);
        }
    }
    TextureMap::new(Arc::new(Texture::from_rgba8(n, n, &rgba, ColorSpace::Srgb).unwrap()))
}

/// The camera's orthonormal frame (right, up, forward) in f64, as three.js's
/// `lookAt` defines it: forward towards the target, right = forward x up.
pub fn camera_frame(camera: &Camera) -> (DVec3, DVec3, DVec3) {
    let f = (camera.look_at - camera.position).as_dvec3().normalize();
    let r = f.cross(camera.up.as_dvec3()).normalize();
    let u = r.cross(f);
    (r, u, f)
}

/// Pixel centre (px + 0.5, py + 0.5) in NDC, row 0 at the top.
pub fn pixel_ndc(width: u32, height: u32, px: f64, py: f64) -> (f64, f64) {
    (2.0 * px / width as f64 - 1.0, 1.0 - 2.0 * py / height as f64)
}

/// The primary ray of a perspective camera through pixel-space point (x, y)
/// (pixel centres at .5): origin and unit direction.
pub fn camera_ray(camera: &Camera, width: u32, height: u32, x: f64, y: f64) -> (DVec3, DVec3) {
    let Projection::Perspective { fov_y } = camera.projection else { panic!("perspective only") };
    let (r, u, f) = camera_frame(camera);
    let t = (fov_y as f64 * 0.5).tan();
    let aspect = width as f64 / height as f64;
    let (nx, ny) = pixel_ndc(width, height, x, y);
    let d = f + r * (nx * t * aspect) + u * (ny * t);
    (camera.position.as_dvec3(), d.normalize())
}

/// Projects a world point to pixel space with a perspective camera: (x, y, view depth).
pub fn project(camera: &Camera, width: u32, height: u32, p: DVec3) -> (f64, f64, f64) {
    let Projection::Perspective { fov_y } = camera.projection else { panic!("perspective only") };
    let (r, u, f) = camera_frame(camera);
    let d = p - camera.position.as_dvec3();
    let (xv, yv, zv) = (d.dot(r), d.dot(u), d.dot(f));
    let t = (fov_y as f64 * 0.5).tan();
    let aspect = width as f64 / height as f64;
    let nx = xv / (zv * t * aspect);
    let ny = yv / (zv * t);
    ((nx + 1.0) * 0.5 * width as f64, (1.0 - ny) * 0.5 * height as f64, zv)
}

/// Ray / plane intersection distance (plane through `p0` with normal `n`).
pub fn ray_plane(origin: DVec3, dir: DVec3, p0: DVec3, n: DVec3) -> Option<f64> {
    let denom = dir.dot(n);
    if denom.abs() < 1e-12 {
        return None;
    }
    let t = (p0 - origin).dot(n) / denom;
    (t > 0.0).then_some(t)
}

/// Barycentric coordinates of `p` in the 2D triangle (a, b, c).
pub fn bary2(a: (f64, f64), b: (f64, f64), c: (f64, f64), p: (f64, f64)) -> [f64; 3] {
    let det = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
    let l1 = ((p.0 - a.0) * (c.1 - a.1) - (p.1 - a.1) * (c.0 - a.0)) / det;
    let l2 = ((b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0)) / det;
    [1.0 - l1 - l2, l1, l2]
}

/// Linear RGB of a white Lambert surface under irradiance E: E / pi.
pub fn lambert(e: f64) -> f64 {
    e / std::f64::consts::PI
}

/// Pixels whose 3x3 neighbourhood is entirely covered (by `covered`): away
/// from silhouettes, where coverage is decided by sub-pixel position.
pub fn interior(width: u32, height: u32, covered: impl Fn(usize) -> bool) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for y in 1..height.saturating_sub(1) {
        for x in 1..width.saturating_sub(1) {
            let all = (-1i32..=1).all(|dy| {
                (-1i32..=1).all(|dx| covered(((y as i32 + dy) as u32 * width + (x as i32 + dx) as u32) as usize))
            });
            if all {
                out.push((x, y));
            }
        }
    }
    out
}
