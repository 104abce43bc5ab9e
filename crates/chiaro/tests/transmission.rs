//! KHR_materials_transmission + _volume as three.js r187 renders them
//! (docs/threejs-r187-transmission.md), checked against answers derived
//! here from r187's formulas and an independent f64 camera model:
//! - the transmitted light is the opaque frame behind, times
//!   (1 − EnvironmentBRDF) × diffuse colour × Beer–Lambert attenuation;
//! - roughness blurs it (a mip level of log2(width) × roughness);
//! - ior > 1 with a thickness offsets it as the refracted ray's exit point projects.

mod common;

use chiaro::scene::PhysicalParams;
use chiaro::{Frame, Material, MaterialKind, PassSet, Renderer, Scene, Side, SimdPath};
use common::*;
use glam::{DVec3, Vec3};

const SIZE: u32 = 96;

fn render(scene: &Scene) -> Frame {
    let r = Renderer::builder().threads(2).build().unwrap();
    r.render(scene, &scene.camera, PassSet::default()).unwrap()
}

fn basic(color: Vec3) -> Material {
    material(MaterialKind::Basic, color, Side::Front)
}

/// A physical material: white, dielectric, no lights in the scenes, so all
/// its light is transmitted (the reflected terms are zero without lights or
/// an environment).
fn glass(p: PhysicalParams, roughness: f32) -> Material {
    let mut m = material(MaterialKind::Standard, Vec3::ONE, Side::Front);
    m.standard.metalness = 0.0;
    m.standard.roughness = roughness;
    m.standard.physical = Some(Box::new(p));
    m
}

/// Camera at z = 5 looking down −z (fov 45); behind, at z = −1, two unlit
/// quads meeting at x = `edge` (red left, green right); the glass is a 4 × 4
/// plane at z = 0 when given.
fn scene_with(glass_material: Option<Material>, edge: f32) -> Scene {
    let camera = perspective_camera(45.0, Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO);
    let mut scene = empty_scene(SIZE, SIZE, camera);
    let red = add_material(&mut scene, basic(Vec3::new(0.8, 0.1, 0.05)));
    let green = add_material(&mut scene, basic(Vec3::new(0.05, 0.7, 0.1)));
    add_object(&mut scene, plane_mesh(20.0, 20.0), red, at(Vec3::new(edge - 10.0, 0.0, -1.0)));
    add_object(&mut scene, plane_mesh(20.0, 20.0), green, at(Vec3::new(edge + 10.0, 0.0, -1.0)));
    if let Some(m) = glass_material {
        let g = add_material(&mut scene, m);
        add_object(&mut scene, plane_mesh(4.0, 4.0), g, at(Vec3::ZERO));
    }
    scene
}

fn pixel(f: &Frame, x: u32, y: u32) -> Vec3 {
    f.color[(y * f.width + x) as usize]
}

/// three.js's EnvironmentBRDF weight f0 × dfg.x + f90 × dfg.y, the share
/// of the light the surface reflects and so does not transmit.
fn environment_f(roughness: f32, dot_nv: f32, f0: f32, f90: f32) -> f32 {
    let dfg = chiaro::shade::dfg::dfg(roughness, dot_nv);
    f0 * dfg.x + f90 * dfg.y
}

/// dot(N, V) at pixel (x, y) on the z = 0 plane facing the camera at z = 5.
fn dot_nv(camera: &chiaro::Camera, x: u32, y: u32) -> f32 {
    let (o, d) = camera_ray(camera, SIZE, SIZE, x as f64 + 0.5, y as f64 + 0.5);
    let t = ray_plane(o, d, DVec3::ZERO, DVec3::Z).unwrap();
    let p = o + d * t;
    ((o - p).normalize().z) as f32
}

#[test]
fn zero_transmission_renders_the_same_bytes_as_a_plain_physical_material() {
    let plain = scene_with(Some(glass(PhysicalParams::default(), 0.4)), 0.0);
    // Volume settings and a map do nothing while the factor is 0 (three.js
    // compiles USE_TRANSMISSION only for transmission > 0).
    let p = PhysicalParams {
        transmission: 0.0,
        transmission_map: Some(checker_map(2, 4, [255, 255, 255], [0, 0, 0])),
        thickness: 2.0,
        attenuation_distance: 0.5,
        attenuation_color: Vec3::new(0.2, 0.5, 0.9),
        ior: 1.5,
        ..Default::default()
    };
    let zero = scene_with(Some(glass(p, 0.4)), 0.0);
    let mut lit = [plain, zero];
    for s in &mut lit {
        s.lights.push(light(chiaro::LightKind::Directional { target: Vec3::ZERO }, 2.0, Vec3::new(1.0, 2.0, 3.0)));
    }
    assert_eq!(render(&lit[0]).srgb8(), render(&lit[1]).srgb8());
}

#[test]
fn clear_thin_glass_shows_the_scene_behind_less_its_reflectance() {
    // transmission 1, roughness 0, ior 1, thickness 0, white, dielectric.
    // r187: f0 = ((ior − 1)/(ior + 1))² = 0, f90 = 1, roughness = 0.045
    // (the floor), lod = log2(96) × applyIorToRoughness(0.045, 1) = 0, and
    // the ray does not leave the surface point, so the sample is the opaque
    // frame at this very pixel. totalDiffuse = mix(0, transmitted, 1) with
    // transmitted = (1 − F) × white × sample, F = dfg.y(0.045, N·V):
    // pixel = behind × (1 − dfg.y).
    let p = PhysicalParams { transmission: 1.0, ior: 1.0, thickness: 0.0, ..Default::default() };
    let with = scene_with(Some(glass(p, 0.0)), 0.0);
    let without = scene_with(None, 0.0);
    let (a, b) = (render(&with), render(&without));
    for (x, y) in [(20, 48), (30, 30), (70, 60), (60, 40)] {
        let f = environment_f(0.045, dot_nv(&with.camera, x, y), 0.0, 1.0);
        let expected = pixel(&b, x, y) * (1.0 - f);
        let got = pixel(&a, x, y);
        assert!(
            (got - expected).abs().max_element() < 1e-4 * expected.max_element().max(1.0),
            "({x}, {y}): {got} vs {expected}"
        );
    }
    // Outside the glass nothing changed.
    assert_eq!(pixel(&a, 0, 0), pixel(&b, 0, 0));
}

#[test]
fn volume_absorbs_by_beer_lambert() {
    // ior 1 keeps the ray on the line of sight, so its exit point projects to
    // the same pixel; the path length is the thickness t; the transmittance
    // is colour^(t / d) per channel (r187 volumeAttenuation).
    let (t, d, c) = (0.6f32, 0.4f32, Vec3::new(0.9, 0.5, 0.2));
    let clear = PhysicalParams { transmission: 1.0, ior: 1.0, thickness: t, ..Default::default() };
    let tinted = PhysicalParams { attenuation_distance: d, attenuation_color: c, ..clear.clone() };
    let (a, b) =
        (render(&scene_with(Some(glass(clear, 0.0)), 0.0)), render(&scene_with(Some(glass(tinted, 0.0)), 0.0)));
    let expected = Vec3::new(c.x.powf(t / d), c.y.powf(t / d), c.z.powf(t / d));
    let b8 = b.srgb8();
    for (x, y) in [(25, 48), (70, 48), (48, 30)] {
        let (ca, cb) = (pixel(&a, x, y), pixel(&b, x, y));
        let ratio = cb / ca;
        assert!((ratio - expected).abs().max_element() < 1e-4, "({x}, {y}): {ratio} vs {expected}");
        // And the 8-bit output is the encoded product, within rounding.
        let i = ((y * SIZE + x) * 3) as usize;
        for k in 0..3 {
            let want = chiaro::color::linear_to_srgb(ca[k] * expected[k]) * 255.0;
            assert!((b8[i + k] as f32 - want).abs() <= 1.0, "channel {k}: {} vs {want}", b8[i + k]);
        }
    }
}

/// Pixels of row `y` whose red share R/(R+G) lies strictly between 10 % and
/// 90 %: the width of the red–green edge.
fn edge_width(f: &Frame, y: u32) -> usize {
    (0..f.width)
        .filter(|&x| {
            let c = pixel(f, x, y);
            let share = c.x / (c.x + c.y);
            // The plateaus' shares: red 0.8/(0.8+0.1), green 0.05/(0.05+0.7).
            let (lo, hi) = (0.05 / 0.75, 0.8 / 0.9);
            let s = (share - lo) / (hi - lo);
            s > 0.1 && s < 0.9
        })
        .count()
}

#[test]
fn roughness_blurs_what_is_behind() {
    // ior 1.5: applyIorToRoughness keeps the roughness; lod = log2(96) × r.
    let widths: Vec<usize> = [0.0f32, 0.3, 0.6]
        .iter()
        .map(|&r| {
            let p = PhysicalParams { transmission: 1.0, ior: 1.5, thickness: 0.0, ..Default::default() };
            edge_width(&render(&scene_with(Some(glass(p, r)), 0.0)), 48)
        })
        .collect();
    let sharp = edge_width(&render(&scene_with(None, 0.0)), 48);
    eprintln!("edge widths {widths:?}, without glass {sharp}");
    assert!(widths[0] <= sharp + 2, "smooth glass keeps the edge sharp: {widths:?} vs {sharp}");
    assert!(widths[1] > widths[0] + 2 && widths[2] > widths[1] + 2, "widths grow with roughness: {widths:?}");
    // ior 1 refracts without microfacet blur, whatever the roughness (lod 0:
    // only the B-spline's own ±1.5 texel footprint).
    let p = PhysicalParams { transmission: 1.0, ior: 1.0, ..Default::default() };
    let clear = edge_width(&render(&scene_with(Some(glass(p, 0.6)), 0.0)), 48);
    assert!(clear <= sharp + 2, "{clear} vs {sharp}");
}

/// Where (in pixels, left to right) the red share of row `y` crosses one half.
fn edge_position(f: &Frame, y: u32) -> f64 {
    let share = |x: u32| {
        let c = pixel(f, x, y);
        let (lo, hi) = (0.05 / 0.75, 0.8 / 0.9);
        ((c.x / (c.x + c.y) - lo) / (hi - lo)) as f64
    };
    for x in 0..f.width - 1 {
        let (a, b) = (share(x), share(x + 1));
        if a >= 0.5 && b < 0.5 {
            // Pixel centres at x + 0.5.
            return x as f64 + 0.5 + (a - 0.5) / (a - b);
        }
    }
    panic!("no edge in row {y}");
}

#[test]
fn refraction_through_a_thick_slab_moves_the_image_outwards() {
    // The glass plane at z = 0 with thickness 1 and ior 1.5. For a pixel
    // right of centre the refracted ray bends towards the normal (−z), so its
    // exit point P + t·normalize(refract(−v, n, 1/ior)) projects closer to the
    // centre than the pixel: the edge at screen position X0 appears further
    // right, where the exit point's projection reaches X0. Solved here in
    // f64 with Snell's law.
    let (edge, thickness) = (1.1f32, 2.5f64);
    let p = PhysicalParams { transmission: 1.0, ior: 1.5, thickness: thickness as f32, ..Default::default() };
    let scene = scene_with(Some(glass(p, 0.0)), edge);
    let camera = &scene.camera;
    let refracted = render(&scene);
    let plain = render(&scene_with(None, edge));
    let y = 48;
    // The edge's own screen position (at z = −1) and where the glass shows it.
    let (x0, _, _) = project(camera, SIZE, SIZE, DVec3::new(edge as f64, 0.0, -1.0));
    let exit_x = |px: f64| {
        let (o, d) = camera_ray(camera, SIZE, SIZE, px, y as f64 + 0.5);
        let t = ray_plane(o, d, DVec3::ZERO, DVec3::Z).unwrap();
        let p = o + d * t;
        let v = (o - p).normalize();
        // Snell: tangential part scaled by 1/ior, into −z.
        let eta = 1.0 / 1.5;
        let tangential = (-v - DVec3::Z * (-v).z) * eta;
        let r = tangential - DVec3::Z * (1.0 - tangential.length_squared()).sqrt();
        project(camera, SIZE, SIZE, p + r * thickness).0
    };
    // Bisection for exit_x(px) = x0.
    let (mut lo, mut hi) = (x0, SIZE as f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if exit_x(mid) < x0 { lo = mid } else { hi = mid }
    }
    let expected = 0.5 * (lo + hi);
    let seen_plain = edge_position(&plain, y);
    let seen = edge_position(&refracted, y);
    eprintln!("edge {x0} plain {seen_plain} expected {expected} seen {seen}");
    assert!((seen_plain - x0).abs() < 0.5, "the opaque edge at {seen_plain}, projected {x0}");
    assert!(expected > x0 + 2.0, "the set-up moves the edge visibly: {expected} vs {x0}");
    assert!((seen - expected).abs() < 0.5, "edge seen at {seen}, expected {expected} (without glass {x0})");
}

#[test]
fn transmission_renders_the_same_bytes_on_every_simd_path_and_thread_count() {
    let p = PhysicalParams {
        transmission: 0.9,
        ior: 1.4,
        thickness: 0.7,
        attenuation_distance: 1.5,
        attenuation_color: Vec3::new(0.9, 0.6, 0.3),
        ..Default::default()
    };
    let mut m = glass(p, 0.35);
    m.side = Side::Double;
    let mut scene = scene_with(Some(m), 0.3);
    scene.lights.push(light(chiaro::LightKind::Directional { target: Vec3::ZERO }, 2.0, Vec3::new(1.0, 2.0, 3.0)));
    let reference = Renderer::builder().threads(1).simd(SimdPath::Scalar).build().unwrap();
    let expected = reference.render(&scene, &scene.camera, PassSet::default()).unwrap().srgb8().into_owned();
    for simd in [SimdPath::Scalar, SimdPath::Avx2, SimdPath::Avx512] {
        for threads in [1, 3] {
            let Ok(r) = Renderer::builder().threads(threads).simd(simd).build() else { continue };
            let got = r.render(&scene, &scene.camera, PassSet::default()).unwrap();
            assert!(got.srgb8() == expected, "{simd:?}, {threads} threads");
        }
    }
}

#[test]
fn a_hidden_transmissive_object_changes_nothing() {
    // Only visible transmissive objects start the transmission pass.
    let p = PhysicalParams { transmission: 1.0, ..Default::default() };
    let mut hidden = scene_with(Some(glass(p, 0.2)), 0.0);
    hidden.objects.last_mut().unwrap().visible = false;
    let without = scene_with(None, 0.0);
    assert_eq!(render(&hidden).srgb8(), render(&without).srgb8());
}

#[test]
fn a_bad_transmission_resolution_scale_is_an_error() {
    let mut scene = scene_with(None, 0.0);
    for bad in [0.0, -1.0, 1.5, f32::NAN] {
        scene.renderer.transmission_resolution_scale = bad;
        let e = Renderer::builder().threads(1).build().unwrap().render(&scene, &scene.camera, PassSet::default());
        let msg = e.err().expect("an error").to_string();
        assert!(msg.contains("transmission_resolution_scale"), "{msg}");
    }
}

#[test]
fn a_half_resolution_target_still_shows_the_scene_behind() {
    let p = PhysicalParams { transmission: 1.0, ior: 1.0, ..Default::default() };
    let mut scene = scene_with(Some(glass(p, 0.0)), 0.0);
    scene.renderer.transmission_resolution_scale = 0.5;
    let (a, b) = (render(&scene), render(&scene_with(None, 0.0)));
    // Inside a flat region the half-size target holds the same colour.
    let f = environment_f(0.045, dot_nv(&scene.camera, 25, 48), 0.0, 1.0);
    let expected = pixel(&b, 25, 48) * (1.0 - f);
    assert!((pixel(&a, 25, 48) - expected).abs().max_element() < 1e-4);
}

#[test]
fn double_sided_glass_sees_its_own_back_faces() {
    // r187 draws the back faces of double-sided transmissive objects into the
    // target (shaded against the opaque-only target) before the frame. A thin
    // (ior 1) glass box of colour c: front-sided, a pixel shows the opaque
    // scene × c (1 − F); double-sided, its front face sees the far face's
    // back, which itself shows the opaque scene × c (1 − F'), so the ratio
    // double / front is c (1 − F'), F' = dfg.y(0.045, N·V) on the far face.
    let c = Vec3::new(0.9, 0.6, 0.3);
    let frame_for = |side: Side| {
        let p = PhysicalParams { transmission: 1.0, ior: 1.0, ..Default::default() };
        let mut m = glass(p, 0.0);
        m.color = c;
        m.side = side;
        let mut scene = scene_with(None, 0.0);
        let g = add_material(&mut scene, m);
        let mesh = chiaro::primitives::BoxGeometry { width: 2.0, height: 2.0, depth: 2.0, ..Default::default() }.mesh();
        add_object(&mut scene, mesh, g, at(Vec3::ZERO));
        render(&scene)
    };
    let (front, double) = (frame_for(Side::Front), frame_for(Side::Double));
    for (x, y) in [(30, 48), (62, 50)] {
        // The far face at z = −1, where the pixel's ray meets it.
        let camera = perspective_camera(45.0, Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO);
        let (o, d) = camera_ray(&camera, SIZE, SIZE, x as f64 + 0.5, y as f64 + 0.5);
        let t = ray_plane(o, d, DVec3::new(0.0, 0.0, -1.0), DVec3::Z).unwrap();
        let dot_nv = (o - (o + d * t)).normalize().z as f32;
        let f = environment_f(0.045, dot_nv, 0.0, 1.0);
        let ratio = pixel(&double, x, y) / pixel(&front, x, y);
        let expected = c * (1.0 - f);
        assert!((ratio - expected).abs().max_element() < 1e-3, "({x}, {y}): {ratio} vs {expected}");
    }
}
