//! The standard material in packets (shade/standard_simd.rs) against the
//! scalar reference shader (`reference_shading`), image against image, on
//! scenes with what the packet kernel covers for it: base colour maps, vertex
//! colours, metalness / roughness maps, AO maps, emissive maps, tangent /
//! derivative / object-space normal maps, metals and dielectrics, rough and
//! smooth, the neutral environment, shadowed directional, spot and point
//! lights, ambient and hemisphere light, double-sided faces, bump maps (more
//! of them in tests/bump_packets.rs); and the material it leaves to the
//! scalar shader (a clear coat), at 1 and 4 samples. Then the same bytes on
//! every SIMD path and thread count.
//!
//! Tolerance: the packet kernel differs from the reference by f32
//! barycentrics and by the polynomial exp2 / pow / atan2 / asin (each within
//! 4e-7): 8-bit output within one step, with under 0.5% of the bytes off by
//! one; linear colour within 2e-3 · max(1, value) (the GGX peaks of the
//! smoothest surfaces; under 0.1% of the values past 2.5e-4), mean below 2e-6.

mod common;

use std::sync::Arc;

use chiaro::primitives::{BoxGeometry, PlaneGeometry, SphereGeometry, TorusKnotGeometry};
use chiaro::scene::PhysicalParams;
use chiaro::shade::normal_map::NormalMapType;
use chiaro::tangent::TangentSource;
use chiaro::texture::{ColorSpace, Texture, TextureMap, Wrap};
use chiaro::{Frame, LightKind, Material, MaterialKind, Scene, ShadowType, Side, SimdPath, StandardParams, Transform};
use common::*;
use glam::Vec3;

/// A noisy RGBA8 texture of `n`×`n` (deterministic), values in [lo, 255].
fn noise_map(n: u32, seed: u64, lo: u8, space: ColorSpace) -> TextureMap {
    let mut rng = Rng::new(seed);
    let span = 255.0 - lo as f64;
    let rgba: Vec<u8> = (0..n * n)
        .flat_map(|_| {
            let mut c = || lo + (rng.unit() * span) as u8;
            [c(), c(), c(), 255]
        })
        .collect();
    let mut map = TextureMap::new(Arc::new(Texture::from_rgba8(n, n, &rgba, space).unwrap()));
    map.sampler = map.sampler.with_wrap(Wrap::Repeat);
    map
}

fn standard(color: Vec3, metalness: f32, roughness: f32) -> Material {
    Material {
        kind: MaterialKind::Standard,
        color,
        standard: StandardParams { metalness, roughness, ..Default::default() },
        ..Material::default()
    }
}

/// Which objects use a material the packet kernel shades (the rest fall back).
struct Staged {
    scene: Scene,
    packet_objects: Vec<u32>,
}

fn showroom(samples: u32, shadow: ShadowType) -> Staged {
    let camera = perspective_camera(50.0, Vec3::new(0.4, 3.0, 6.5), Vec3::new(0.0, 0.7, 0.0));
    let mut scene = empty_scene(192, 112, camera);
    scene.renderer.samples = samples;
    scene.renderer.shadow_map.enabled = true;
    scene.renderer.shadow_map.kind = shadow;
    scene.environment = Some(Arc::new(chiaro::environment::Environment::neutral()));

    // A rough textured dielectric floor: colour map, metalness-roughness map
    // (glTF: one texture, blue and green), AO map.
    let mut floor = standard(Vec3::ONE, 0.3, 0.9);
    let mut checker = checker_map(8, 4, [220, 210, 190], [60, 70, 90]);
    checker.sampler = checker.sampler.with_wrap(Wrap::Repeat);
    checker.transform.repeat = glam::Vec2::splat(4.0);
    floor.map = Some(checker);
    let mr = noise_map(32, 11, 40, ColorSpace::Linear);
    floor.standard.metalness_map = Some(mr.clone());
    floor.standard.roughness_map = Some(mr);
    floor.standard.ao_map = Some(noise_map(16, 12, 60, ColorSpace::Linear));
    floor.standard.ao_map_intensity = 0.8;
    let floor = add_material(&mut scene, floor);
    // A smooth metal with a tangent-space normal map (MikkTSpace frame).
    let mut metal = standard(Vec3::new(0.95, 0.7, 0.4), 1.0, 0.12);
    metal.normal_map = Some(noise_map(32, 13, 0, ColorSpace::Linear));
    metal.normal_scale = glam::Vec2::new(0.4, -0.4);
    metal.tangents = TangentSource::MikkTSpace;
    let metal = add_material(&mut scene, metal);
    // A smooth dielectric with an emissive map and a derivative-frame normal map,
    // a separate roughness map and the environment turned down.
    let mut glossy = standard(Vec3::new(0.2, 0.35, 0.8), 0.0, 0.05);
    glossy.normal_map = Some(noise_map(16, 14, 0, ColorSpace::Linear));
    glossy.tangents = TangentSource::Derivative;
    glossy.emissive = Vec3::new(0.3, 0.1, 0.0);
    glossy.emissive_map = Some(noise_map(8, 15, 0, ColorSpace::Srgb));
    glossy.standard.emissive_intensity = 1.5;
    glossy.standard.env_map_intensity = 0.6;
    glossy.standard.roughness_map = Some(noise_map(8, 16, 0, ColorSpace::Linear));
    let glossy = add_material(&mut scene, glossy);
    // A rough metal with an object-space normal map, double-sided, and a colour map.
    let mut rough_metal = standard(Vec3::new(0.6, 0.65, 0.7), 0.8, 0.6);
    rough_metal.normal_map = Some(noise_map(16, 17, 0, ColorSpace::Linear));
    rough_metal.normal_map_type = NormalMapType::Object;
    rough_metal.map = Some(noise_map(16, 18, 90, ColorSpace::Srgb));
    rough_metal.side = Side::Double;
    let rough_metal = add_material(&mut scene, rough_metal);
    // A half-metal box with vertex colours.
    let tinted = add_material(&mut scene, standard(Vec3::ONE, 0.5, 0.4));
    // Left to the scalar shader: a clear coat.
    let mut coated = standard(Vec3::new(0.7, 0.1, 0.1), 0.0, 0.5);
    coated.standard.physical = Some(Box::new(PhysicalParams { clearcoat: 1.0, ..PhysicalParams::default() }));
    let coated = add_material(&mut scene, coated);
    // A bump map (in packets: shade/packet.rs `Detail::Bump`).
    let mut bumped = standard(Vec3::new(0.8, 0.8, 0.6), 0.2, 0.4);
    bumped.bump_map = Some(noise_map(32, 19, 0, ColorSpace::Linear));
    bumped.bump_scale = 0.05;
    let bumped = add_material(&mut scene, bumped);

    let plane = PlaneGeometry { width: 12.0, height: 12.0, width_segments: 2, height_segments: 2 }.mesh();
    let flat = Transform { rotation: Vec3::new(-std::f32::consts::FRAC_PI_2, 0.0, 0.0), ..Transform::default() };
    let sphere = SphereGeometry { radius: 0.7, width_segments: 32, height_segments: 20, ..Default::default() }.mesh();
    let knot =
        TorusKnotGeometry { radius: 0.5, tube: 0.16, tubular_segments: 64, radial_segments: 8, p: 2, q: 3 }.mesh();
    let mut cube =
        BoxGeometry { width: 0.9, height: 0.9, depth: 0.9, width_segments: 2, height_segments: 2, depth_segments: 2 }
            .mesh();
    cube.colors = cube.positions.iter().map(|p| (*p * 0.5 + Vec3::splat(0.6)).extend(1.0)).collect();
    let objects = [
        (plane, floor, flat, true),
        (sphere.clone(), metal, at(Vec3::new(-1.5, 0.7, 0.4)), true),
        (sphere.clone(), glossy, at(Vec3::new(0.2, 0.7, 1.4)), true),
        (knot, rough_metal, at(Vec3::new(0.3, 1.5, -1.0)), true),
        (cube, tinted, at(Vec3::new(1.7, 0.45, 0.6)), true),
        (sphere.clone(), coated, at(Vec3::new(-2.4, 0.7, -1.6)), false),
        (sphere, bumped, at(Vec3::new(2.6, 0.7, -1.4)), true),
    ];
    let mut packet_objects = Vec::new();
    for (mesh, m, t, packets) in objects {
        let o = add_object(&mut scene, mesh, m, t);
        scene.objects[o].cast_shadow = true;
        scene.objects[o].receive_shadow = true;
        if packets {
            packet_objects.push(o as u32);
        }
    }
    let mut sun = light(LightKind::Directional { target: Vec3::ZERO }, 2.0, Vec3::new(3.0, 6.0, 2.0));
    sun.cast_shadow = true;
    sun.shadow.map_size = 256;
    let mut spot = light(
        LightKind::Spot { target: Vec3::ZERO, angle: 0.6, penumbra: 0.3, distance: 30.0, decay: 2.0 },
        30.0,
        Vec3::new(-3.0, 5.0, 3.0),
    );
    spot.cast_shadow = true;
    spot.shadow.map_size = 128;
    let mut point = light(LightKind::Point { distance: 0.0, decay: 2.0 }, 4.0, Vec3::new(1.5, 2.5, 1.5));
    point.cast_shadow = true;
    point.shadow.map_size = 64;
    scene.lights.extend([sun, spot, point]);
    scene.lights.push(light(LightKind::Ambient, 0.1, Vec3::ZERO));
    scene.lights.push(chiaro::Light::new(
        LightKind::Hemisphere { ground_color: Vec3::new(0.2, 0.1, 0.05) },
        Vec3::new(0.3, 0.4, 0.6),
        0.4,
        Vec3::Y,
    ));
    Staged { scene, packet_objects }
}

fn check(samples: u32, shadow: ShadowType) {
    let Staged { scene, packet_objects } = showroom(samples, shadow);
    let p = render_with(&scene, false, SimdPath::Auto, 2);
    let r = render_with(&scene, true, SimdPath::Auto, 2);
    let what = format!("{samples} samples, {shadow:?}");
    assert!(p.object_id == r.object_id, "{what}: object ids differ");
    // 8-bit output within one step, and nearly every byte equal.
    let (pb, rb) = (p.to_srgb8(), r.to_srgb8());
    let off: Vec<i32> = pb.iter().zip(&rb).map(|(a, b)| (*a as i32 - *b as i32).abs()).collect();
    let worst_byte = off.iter().max().copied().unwrap_or(0);
    assert!(worst_byte <= 1, "{what}: an 8-bit value differs by {worst_byte}");
    let differing_bytes = off.iter().filter(|&&d| d != 0).count();
    assert!(differing_bytes * 200 < off.len(), "{what}: {differing_bytes} of {} bytes differ", off.len());
    // Linear colour, relative above 1 (the environment's soft boxes and the
    // highlights go past 1). The largest differences are in the GGX peaks of
    // the smoothest surfaces (roughness 0.045 + geometryRoughness: α² ≈ 4e-6,
    // so an f32 rounding of N·H moves D by 1e-3): measured 6.6e-4 worst there,
    // 2e-4 elsewhere, mean 4e-7.
    let ids = p.object_id.as_ref().unwrap();
    let (mut worst, mut worst_at, mut sum, mut over) = (0.0f32, (0, 0, 0.0, 0.0), 0.0f64, 0usize);
    let (mut differing, mut packet_values) = (0usize, 0usize);
    for (i, (a, b)) in p.color.iter().zip(&r.color).enumerate() {
        for (x, y) in a.to_array().into_iter().zip(b.to_array()) {
            let d = (x - y).abs() / y.abs().max(1.0);
            assert!(d.is_finite() || x == y, "{what}: pixel {i}: {x} vs {y}");
            if d > worst {
                (worst, worst_at) = (d, (i, ids[i], x, y));
            }
            sum += d as f64;
            over += (d > 2.5e-4) as usize;
            if packet_objects.contains(&ids[i]) {
                packet_values += 1;
                differing += (x.to_bits() != y.to_bits()) as usize;
            }
        }
    }
    let values = p.color.len() * 3;
    let mean = sum / values as f64;
    let at = format!("(pixel, object, packet, reference) {worst_at:?}");
    assert!(worst < 2e-3, "{what}: colour differs by {worst} (relative above 1) at {at}");
    assert!(over * 1000 < values, "{what}: {over} of {values} colour values differ by more than 2.5e-4");
    assert!(mean < 2e-6, "{what}: mean colour difference {mean}");
    // The packet kernel really shaded the standard surfaces: their values are
    // not the reference's bits (rounding differs), where the scalar fallback's would be.
    assert!(differing * 4 > packet_values, "{what}: only {differing} of {packet_values} standard values differ");
    // Attributes as tests/packet_reference.rs.
    let flat3 = |v: &[Vec3]| v.iter().flat_map(|c| c.to_array()).collect::<Vec<f32>>();
    let (pa, ra) = (flat3(p.albedo.as_ref().unwrap()), flat3(r.albedo.as_ref().unwrap()));
    let over = pa.iter().zip(&ra).filter(|(a, b)| (*a - *b).abs() > 2e-3).count();
    assert!(over * 500 < pa.len(), "{what}: albedo, {over} values over 2e-3");
    let (pn, rn) = (flat3(p.normal.as_ref().unwrap()), flat3(r.normal.as_ref().unwrap()));
    let over =
        pn.iter().zip(&rn).filter(|(a, b)| a != b && !(a.is_nan() && b.is_nan()) && (*a - *b).abs() > 1e-3).count();
    assert!(over * 500 < pn.len(), "{what}: normal, {over} values over 1e-3");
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
fn basic_shadows_match_the_reference() {
    check(1, ShadowType::Basic);
}

/// Same bits on every SIMD path this CPU has and for any thread count.
#[test]
fn every_simd_path_and_thread_count_gives_the_same_bytes() {
    let bits = |f: &Frame| f.color.iter().flat_map(|c| c.to_array().map(f32::to_bits)).collect::<Vec<u32>>();
    for samples in [1, 4] {
        let scene = showroom(samples, ShadowType::PcfSoft).scene;
        let reference = render_with(&scene, false, SimdPath::Scalar, 1);
        let (colour, bytes) = (bits(&reference), reference.to_srgb8());
        for (simd, isa) in [
            (SimdPath::Scalar, chiaro::Isa::Scalar),
            (SimdPath::Avx2, chiaro::Isa::Avx2),
            (SimdPath::Avx512, chiaro::Isa::Avx512),
        ] {
            if !isa.supported() {
                continue;
            }
            for threads in [1, 3] {
                let f = render_with(&scene, false, simd, threads);
                assert!(bits(&f) == colour, "{samples} samples, {simd:?}, {threads} threads: colour differs");
                assert!(f.to_srgb8() == bytes, "{samples} samples, {simd:?}, {threads} threads: bytes differ");
                assert!(f.srgb8() == reference.srgb8(), "{samples} samples, {simd:?}: encoded frame differs");
            }
        }
    }
}
