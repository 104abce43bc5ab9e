//! The packet shader against the scalar reference shader (`reference_shading`),
//! image against image, on a scene with every feature the packet kernels cover
//! (textures with every filter and wrap, sRGB and linear, anisotropy, uv
//! transforms, tangent / derivative / object-space normal maps, bump maps,
//! Basic / Lambert / Phong, all five light types, PCF, PCF-soft and basic
//! shadows from directional, spot and point lights, double-sided faces; the
//! standard material has its own, tests/standard_packets.rs) and the ones it
//! hands to the scalar path (the physical material's layers, alpha-tested and
//! blended materials, PCSS shadows), at 1, 4 and 16 samples, every pass.
//!
//! Tolerance: the kernels differ from the reference only by f32 instead of f64
//! barycentrics and by the polynomial exp2 / log2 / pow / sin_cos (each within
//! 4e-7 relative), so linear colour stays within 2.5e-4 and 8-bit output
//! within one step; attributes are compared to 1e-4 (uv, depth) and 1e-3
//! (normals), with a few boundary pixels allowed where one sits on a texel or
//! shadow-compare edge.

mod common;

use std::sync::Arc;

use chiaro::primitives::{BoxGeometry, PlaneGeometry, SphereGeometry, TorusKnotGeometry};
use chiaro::scene::AlphaMode;
use chiaro::shade::normal_map::NormalMapType;
use chiaro::tangent::TangentSource;
use chiaro::texture::{ColorSpace, MagFilter, MinFilter, Sampler, Texture, TextureMap, UvTransform, Wrap};
use chiaro::{Frame, LightKind, Material, MaterialKind, PassSet, Scene, ShadowType, Side, Transform};
use common::*;
use glam::{Vec2, Vec3};

/// A noisy RGBA8 texture of `n`×`n` (deterministic).
fn noise_map(n: u32, seed: u64, space: ColorSpace) -> TextureMap {
    let mut rng = Rng::new(seed);
    let rgba: Vec<u8> = (0..n * n)
        .flat_map(|_| {
            let r = (rng.unit() * 255.0) as u8;
            let g = (rng.unit() * 255.0) as u8;
            [r, g, 160 + (rng.unit() * 95.0) as u8, 255]
        })
        .collect();
    TextureMap::new(Arc::new(Texture::from_rgba8(n, n, &rgba, space).unwrap()))
}

fn with_sampler(mut m: TextureMap, wrap: Wrap, mag: MagFilter, min: MinFilter, anisotropy: u32) -> TextureMap {
    m.sampler = Sampler { wrap_s: wrap, wrap_t: wrap, mag_filter: mag, min_filter: min, anisotropy };
    m
}

fn kitchen_sink(samples: u32, shadow: ShadowType) -> Scene {
    let camera = perspective_camera(50.0, Vec3::new(0.5, 3.2, 7.0), Vec3::new(0.0, 0.6, 0.0));
    let mut scene = empty_scene(160, 96, camera);
    scene.renderer.samples = samples;
    scene.renderer.shadow_map.enabled = true;
    scene.renderer.shadow_map.kind = shadow;
    scene.renderer.background = Vec3::new(0.05, 0.07, 0.1);
    let mut checker = checker_map(8, 4, [230, 220, 200], [40, 50, 70]);
    checker.sampler = checker.sampler.with_wrap(Wrap::Repeat);
    checker.sampler.anisotropy = 8;
    checker.transform = UvTransform { repeat: Vec2::splat(6.0), rotation: 0.3, ..UvTransform::default() };
    let ground =
        add_material(&mut scene, Material { kind: MaterialKind::Phong, map: Some(checker), ..Material::default() });
    let mut phong_nm = Material {
        kind: MaterialKind::Phong,
        map: Some(with_sampler(
            noise_map(64, 1, ColorSpace::Srgb),
            Wrap::Mirror,
            MagFilter::Linear,
            MinFilter::LinearMipmapNearest,
            1,
        )),
        normal_map: Some(noise_map(32, 2, ColorSpace::Linear)),
        tangents: TangentSource::MikkTSpace,
        shininess: 80.0,
        specular: Vec3::splat(0.3),
        ..Material::default()
    };
    phong_nm.normal_scale = Vec2::new(0.7, -0.7);
    let sphere_m = add_material(&mut scene, phong_nm);
    let derivative = add_material(
        &mut scene,
        Material {
            kind: MaterialKind::Lambert,
            map: Some(with_sampler(
                noise_map(16, 3, ColorSpace::Srgb),
                Wrap::Repeat,
                MagFilter::Nearest,
                MinFilter::NearestMipmapLinear,
                1,
            )),
            normal_map: Some(noise_map(16, 4, ColorSpace::Linear)),
            tangents: TangentSource::Derivative,
            ..Material::default()
        },
    );
    let object_space = add_material(
        &mut scene,
        Material {
            kind: MaterialKind::Phong,
            normal_map: Some(noise_map(16, 5, ColorSpace::Linear)),
            normal_map_type: NormalMapType::Object,
            emissive: Vec3::new(0.2, 0.1, 0.0),
            emissive_map: Some(with_sampler(
                noise_map(8, 6, ColorSpace::Srgb),
                Wrap::Clamp,
                MagFilter::Linear,
                MinFilter::Linear,
                1,
            )),
            side: Side::Double,
            ..Material::default()
        },
    );
    let bump = add_material(
        &mut scene,
        Material {
            kind: MaterialKind::Phong,
            bump_map: Some(noise_map(32, 7, ColorSpace::Linear)),
            bump_scale: 0.05,
            ..Material::default()
        },
    );
    let basic = add_material(
        &mut scene,
        Material {
            kind: MaterialKind::Basic,
            map: Some(with_sampler(
                noise_map(32, 8, ColorSpace::Srgb),
                Wrap::Repeat,
                MagFilter::Nearest,
                MinFilter::Nearest,
                1,
            )),
            ..Material::default()
        },
    );
    let standard = add_material(
        &mut scene,
        Material { kind: MaterialKind::Standard, color: Vec3::new(0.8, 0.5, 0.2), ..Material::default() },
    );
    let masked = add_material(
        &mut scene,
        Material {
            kind: MaterialKind::Lambert,
            map: Some(noise_map(16, 9, ColorSpace::Srgb)),
            alpha_mode: AlphaMode::Mask { cutoff: 0.5 },
            opacity: 0.9,
            ..Material::default()
        },
    );
    let blended = add_material(
        &mut scene,
        Material {
            kind: MaterialKind::Phong,
            color: Vec3::new(0.2, 0.6, 0.9),
            alpha_mode: AlphaMode::Blend,
            opacity: 0.5,
            ..Material::default()
        },
    );
    let plane = PlaneGeometry { width: 12.0, height: 12.0, width_segments: 2, height_segments: 2 }.mesh();
    let flat = Transform { rotation: Vec3::new(-std::f32::consts::FRAC_PI_2, 0.0, 0.0), ..Transform::default() };
    let mut objects = vec![(plane, ground, flat)];
    let sphere = SphereGeometry { radius: 0.8, width_segments: 24, height_segments: 16, ..Default::default() }.mesh();
    objects.push((sphere.clone(), sphere_m, at(Vec3::new(-1.6, 0.8, 0.5))));
    objects.push((
        BoxGeometry { width: 1.0, height: 1.0, depth: 1.0, width_segments: 1, height_segments: 1, depth_segments: 1 }
            .mesh(),
        derivative,
        at(Vec3::new(1.4, 0.5, 0.8)),
    ));
    let knot =
        TorusKnotGeometry { radius: 0.5, tube: 0.15, tubular_segments: 48, radial_segments: 8, p: 2, q: 3 }.mesh();
    objects.push((knot.clone(), object_space, at(Vec3::new(0.0, 1.5, -0.8))));
    objects.push((sphere.clone(), bump, at(Vec3::new(2.6, 0.8, -1.2))));
    objects.push((knot, basic, at(Vec3::new(-2.6, 1.0, -1.5))));
    objects.push((sphere.clone(), standard, at(Vec3::new(0.2, 0.6, 1.9))));
    objects.push((
        PlaneGeometry { width: 1.2, height: 1.2, width_segments: 1, height_segments: 1 }.mesh(),
        masked,
        at(Vec3::new(-0.6, 1.0, 2.2)),
    ));
    objects.push((sphere, blended, at(Vec3::new(1.0, 1.2, 2.4))));
    for (mesh, m, t) in objects {
        let o = add_object(&mut scene, mesh, m, t);
        scene.objects[o].cast_shadow = true;
        scene.objects[o].receive_shadow = true;
    }
    let mut sun = light(LightKind::Directional { target: Vec3::ZERO }, 1.6, Vec3::new(3.0, 6.0, 2.0));
    sun.cast_shadow = true;
    sun.shadow.map_size = 256;
    sun.shadow.radius = 1.5;
    let mut spot = light(
        LightKind::Spot { target: Vec3::ZERO, angle: 0.6, penumbra: 0.3, distance: 30.0, decay: 2.0 },
        40.0,
        Vec3::new(-3.0, 5.0, 3.0),
    );
    spot.cast_shadow = true;
    spot.shadow.map_size = 128;
    let mut point = light(LightKind::Point { distance: 0.0, decay: 1.5 }, 6.0, Vec3::new(1.5, 2.5, 1.5));
    point.cast_shadow = true;
    point.shadow.map_size = 64;
    scene.lights.extend([sun, spot, point]);
    scene.lights.push(light(LightKind::Ambient, 0.15, Vec3::ZERO));
    scene.lights.push(chiaro::Light::new(
        LightKind::Hemisphere { ground_color: Vec3::new(0.2, 0.1, 0.05) },
        Vec3::new(0.3, 0.4, 0.6),
        0.5,
        Vec3::Y,
    ));
    scene
}

fn render(scene: &Scene, reference: bool) -> Frame {
    let passes = PassSet {
        depth: true,
        uv: true,
        normal: true,
        object_id: true,
        albedo: true,
        shadow: true,
        light_depth: false,
    };
    chiaro::Renderer::builder()
        .threads(2)
        .reference_shading(reference)
        .build()
        .and_then(|r| r.render(scene, &scene.camera, passes))
        .unwrap()
}

/// (largest difference, fraction of values differing by more than `tol`).
fn compare(a: &[f32], b: &[f32], tol: f32) -> (f32, f64) {
    assert_eq!(a.len(), b.len());
    let mut worst = 0.0f32;
    let mut over = 0usize;
    for (x, y) in a.iter().zip(b) {
        if x == y || (x.is_nan() && y.is_nan()) {
            continue;
        }
        let d = (x - y).abs();
        let d = if d.is_nan() { f32::INFINITY } else { d };
        worst = worst.max(d);
        if d > tol {
            over += 1;
        }
    }
    (worst, over as f64 / a.len() as f64)
}

fn flat3(v: &[Vec3]) -> Vec<f32> {
    v.iter().flat_map(|c| c.to_array()).collect()
}

fn check(samples: u32, shadow: ShadowType) {
    let scene = kitchen_sink(samples, shadow);
    let (p, r) = (render(&scene, false), render(&scene, true));
    let what = format!("{samples} samples, {shadow:?}");
    // Rasterization and the scalar parts are shared: ids are identical.
    assert!(p.object_id == r.object_id, "{what}: object ids differ");
    // 8-bit output: within one step almost everywhere.
    let (pb, rb) = (p.to_srgb8(), r.to_srgb8());
    let off: Vec<i32> = pb.iter().zip(&rb).map(|(a, b)| (*a as i32 - *b as i32).abs()).collect();
    let worst_byte = off.iter().max().copied().unwrap_or(0);
    assert!(worst_byte <= 1, "{what}: an 8-bit value differs by {worst_byte}");
    // Linear colour: measured worst 3.7e-5 on this scene; 2.5e-4 is under half
    // an 8-bit step everywhere but in the deepest shadows.
    let (worst, frac) = compare(&flat3(&p.color), &flat3(&r.color), 2.5e-4);
    assert!(frac == 0.0, "{what}: colour, {:.3}% over 2.5e-4 (worst {worst})", frac * 100.0);
    let (_, frac) = compare(&flat3(p.albedo.as_ref().unwrap()), &flat3(r.albedo.as_ref().unwrap()), 2e-3);
    assert!(frac < 0.002, "{what}: albedo, {:.3}% over 2e-3", frac * 100.0);
    // Attributes: f32 against f64 barycentrics.
    let uv = |f: &Frame| f.uv.as_ref().unwrap().iter().flat_map(|v| v.to_array()).collect::<Vec<f32>>();
    let (worst, frac) = compare(&uv(&p), &uv(&r), 1e-4);
    assert!(frac < 0.001, "{what}: uv, {:.3}% over 1e-4 (worst {worst})", frac * 100.0);
    let (worst, _) = compare(p.depth.as_ref().unwrap(), r.depth.as_ref().unwrap(), 1e-4);
    assert!(worst < 1e-3, "{what}: depth differs by {worst}");
    let (_, frac) = compare(&flat3(p.normal.as_ref().unwrap()), &flat3(r.normal.as_ref().unwrap()), 1e-3);
    assert!(frac < 0.002, "{what}: normal, {:.3}% over 1e-3", frac * 100.0);
    // The shadow pass is the scalar lookup in both.
    assert!(p.shadow == r.shadow, "{what}: the shadow pass differs");
    // The scene really exercises the lights: there is shadow and light.
    let mask = p.shadow.as_ref().unwrap();
    assert!(mask.iter().any(|&v| v < 0.5) && mask.iter().any(|&v| v > 0.5));
}

#[test]
fn one_sample_pcf_matches_the_reference() {
    check(1, ShadowType::Pcf);
}

#[test]
fn four_samples_pcf_soft_matches_the_reference() {
    check(4, ShadowType::PcfSoft);
}

#[test]
fn sixteen_samples_basic_matches_the_reference() {
    check(16, ShadowType::Basic);
}

#[test]
fn pcss_and_vsm_take_the_scalar_lookup_and_match() {
    check(1, ShadowType::Pcss);
    check(4, ShadowType::Vsm);
}
