//! Bump maps in the packet kernel (shade/packet.rs `Detail::Bump`, the
//! packet height gradient of texture/gradient_simd.rs and
//! `bump::perturb_packet`) against the scalar reference shader
//! (`reference_shading`), image against image: bump-mapped Phong, Lambert,
//! basic and standard objects, both bump filters, repeat / mirror / clamp
//! wraps (and repeat along s with mirror along t), uv transforms (tiling and
//! rotation; offset, repeat and rotation about a centre), power-of-two and
//! other sizes, 8-bit (unorm16) and f32 height maps, a negative
//! bump scale, a double-sided sheet seen from its back (the flip after the
//! bump), and a material with both maps (the normal map wins), with PCF
//! shadows from a directional and a spot light, at 1 and 4 samples; the
//! packet kernel must have shaded every object (not the scalar fallback).
//! Then the same bytes on every SIMD path and for 1 and 2 threads.
//! (tests in texture/gradient_simd.rs and shade/bump.rs check the packet
//! height gradient and perturbation on their own, on random inputs.)
//!
//! Tolerance: the packet kernel differs from the reference by f32
//! barycentrics and the polynomial log2 (mip blend) / exp2 / pow: 8-bit
//! output within one step with under 0.2% of the bytes off by one; linear
//! colour within 1e-4 · max(1, value), mean below 1e-6; shading normals
//! within 2e-4. Measured: colour 7e-6 worst, mean 1.1e-7; normals 1.4e-5;
//! 2 of 18432 bytes off by one at 4 samples, none at 1.

mod common;

use std::sync::Arc;

use chiaro::primitives::{BoxGeometry, PlaneGeometry, SphereGeometry, TorusKnotGeometry};
use chiaro::texture::{BumpFilter, ColorSpace, Texture, TextureMap, UvTransform, Wrap};
use chiaro::{Frame, LightKind, Material, MaterialKind, Scene, ShadowType, Side, SimdPath, StandardParams, Transform};
use common::*;
use glam::{Vec2, Vec3, Vec4};

/// A smooth-ish random height field of `n`×`n`: 8-bit (stored unorm16) or f32.
fn height_map(n: u32, seed: u64, f32_texels: bool, wrap: Wrap) -> TextureMap {
    let mut rng = Rng::new(seed);
    let values: Vec<f32> = (0..n * n)
        .map(|k| {
            let (x, y) = ((k % n) as f32, (k / n) as f32);
            let wave = ((x * 0.9).sin() * (y * 0.7).cos()) * 0.35 + 0.5;
            (wave + (rng.unit() as f32 - 0.5) * 0.3).clamp(0.0, 1.0)
        })
        .collect();
    let texture = if f32_texels {
        Texture::from_linear_rgba(n, n, values.iter().map(|&v| Vec4::new(v, v, v, 1.0)).collect()).unwrap()
    } else {
        let rgba: Vec<u8> = values.iter().flat_map(|&v| [(v * 255.0) as u8, 0, 0, 255]).collect();
        Texture::from_rgba8(n, n, &rgba, ColorSpace::Linear).unwrap()
    };
    let mut map = TextureMap::new(Arc::new(texture));
    map.sampler = map.sampler.with_wrap(wrap);
    map
}

fn bumped(kind: MaterialKind, color: Vec3, map: TextureMap, scale: f32, filter: BumpFilter) -> Material {
    Material {
        kind,
        color,
        bump_map: Some(map),
        bump_scale: scale,
        bump_filter: filter,
        shininess: 60.0,
        standard: StandardParams { metalness: 0.3, roughness: 0.35, ..Default::default() },
        ..Material::default()
    }
}

fn wall(samples: u32) -> Scene {
    let camera = perspective_camera(55.0, Vec3::new(0.3, 2.6, 5.5), Vec3::new(0.0, 0.6, 0.0));
    let mut scene = empty_scene(96, 64, camera);
    scene.renderer.samples = samples;
    scene.renderer.shadow_map.enabled = true;
    scene.renderer.shadow_map.kind = ShadowType::Pcf;
    scene.environment = Some(Arc::new(chiaro::environment::Environment::neutral()));

    // Phong floor: bilinear, repeat along s and mirror along t, 8-bit, tiled
    // by a uv transform (minified far off).
    let mut floor_map = height_map(64, 1, false, Wrap::Repeat);
    floor_map.sampler.wrap_t = Wrap::Mirror;
    floor_map.transform = UvTransform { repeat: Vec2::splat(6.0), rotation: 0.3, ..Default::default() };
    let floor = bumped(MaterialKind::Phong, Vec3::new(0.8, 0.75, 0.7), floor_map, 0.02, BumpFilter::Bilinear);
    let floor = add_material(&mut scene, floor);
    // Phong sphere: bicubic, mirror, f32 texels, magnified.
    let sphere_map = height_map(16, 2, true, Wrap::Mirror);
    let phong = bumped(MaterialKind::Phong, Vec3::new(0.3, 0.5, 0.9), sphere_map, 0.04, BumpFilter::Bicubic);
    let phong = add_material(&mut scene, phong);
    // Lambert box: bilinear, clamp, a negative scale.
    let lambert = bumped(
        MaterialKind::Lambert,
        Vec3::new(0.9, 0.4, 0.3),
        height_map(32, 3, false, Wrap::Clamp),
        -0.03,
        BumpFilter::Bilinear,
    );
    let lambert = add_material(&mut scene, lambert);
    // Standard sphere and knot: bicubic repeat (8-bit) and bilinear mirror
    // (f32, a 24-texel side: per-lane wrapping) through an offset, rotated,
    // off-centre uv transform.
    let standard = bumped(
        MaterialKind::Standard,
        Vec3::new(0.9, 0.8, 0.5),
        height_map(32, 4, false, Wrap::Repeat),
        0.03,
        BumpFilter::Bicubic,
    );
    let standard = add_material(&mut scene, standard);
    let mut metal_map = height_map(24, 5, true, Wrap::Mirror);
    metal_map.transform = UvTransform {
        offset: Vec2::new(0.3, -0.2),
        repeat: Vec2::new(2.5, 1.5),
        rotation: -0.6,
        center: Vec2::new(0.5, 0.25),
        ..Default::default()
    };
    let mut metal = bumped(MaterialKind::Standard, Vec3::new(0.7, 0.7, 0.75), metal_map, 0.02, BumpFilter::Bilinear);
    metal.standard.metalness = 1.0;
    metal.standard.roughness = 0.25;
    let metal = add_material(&mut scene, metal);
    // A double-sided Phong sheet turned away from the camera (bumps flip with the face).
    let mut sheet = bumped(
        MaterialKind::Phong,
        Vec3::new(0.5, 0.9, 0.5),
        height_map(32, 6, false, Wrap::Repeat),
        0.05,
        BumpFilter::Bicubic,
    );
    sheet.side = Side::Double;
    let sheet = add_material(&mut scene, sheet);
    // Both maps: the normal map wins (standard, in packets either way).
    let mut both = bumped(
        MaterialKind::Standard,
        Vec3::new(0.6, 0.3, 0.8),
        height_map(16, 7, false, Wrap::Repeat),
        0.5,
        BumpFilter::Bilinear,
    );
    both.normal_map = Some(height_map(16, 8, false, Wrap::Repeat));
    let both = add_material(&mut scene, both);
    // Basic: the bump still shapes the normal pass.
    let basic = bumped(
        MaterialKind::Basic,
        Vec3::new(0.9, 0.9, 0.2),
        height_map(16, 9, false, Wrap::Repeat),
        0.05,
        BumpFilter::Bilinear,
    );
    let basic = add_material(&mut scene, basic);

    let plane = PlaneGeometry { width: 10.0, height: 10.0, width_segments: 2, height_segments: 2 }.mesh();
    let flat = Transform { rotation: Vec3::new(-std::f32::consts::FRAC_PI_2, 0.0, 0.0), ..Transform::default() };
    let sphere = SphereGeometry { radius: 0.6, width_segments: 32, height_segments: 20, ..Default::default() }.mesh();
    let knot =
        TorusKnotGeometry { radius: 0.45, tube: 0.15, tubular_segments: 64, radial_segments: 8, p: 2, q: 3 }.mesh();
    let cube =
        BoxGeometry { width: 0.8, height: 0.8, depth: 0.8, width_segments: 1, height_segments: 1, depth_segments: 1 }
            .mesh();
    let small = PlaneGeometry { width: 1.2, height: 0.9, width_segments: 1, height_segments: 1 }.mesh();
    let back = Transform {
        position: Vec3::new(-0.4, 0.8, 1.6),
        rotation: Vec3::new(0.0, std::f32::consts::PI * 0.9, 0.0),
        ..Transform::default()
    };
    let objects = [
        (plane, floor, flat),
        (sphere.clone(), phong, at(Vec3::new(-1.6, 0.6, 0.2))),
        (cube, lambert, at(Vec3::new(1.5, 0.4, 0.6))),
        (sphere.clone(), standard, at(Vec3::new(0.1, 0.6, -0.4))),
        (knot, metal, at(Vec3::new(0.6, 1.7, -1.5))),
        (small, sheet, back),
        (sphere.clone(), both, at(Vec3::new(-2.3, 0.6, -1.6))),
        (sphere, basic, at(Vec3::new(2.4, 0.6, -1.4))),
    ];
    for (mesh, m, t) in objects {
        let o = add_object(&mut scene, mesh, m, t);
        scene.objects[o].cast_shadow = true;
        scene.objects[o].receive_shadow = true;
    }
    let mut sun = light(LightKind::Directional { target: Vec3::ZERO }, 2.0, Vec3::new(3.0, 5.0, 2.5));
    sun.cast_shadow = true;
    sun.shadow.map_size = 256;
    let mut spot = light(
        LightKind::Spot { target: Vec3::ZERO, angle: 0.7, penumbra: 0.3, distance: 30.0, decay: 2.0 },
        25.0,
        Vec3::new(-3.0, 4.0, 3.0),
    );
    spot.cast_shadow = true;
    spot.shadow.map_size = 128;
    // A grazing point light (no shadow) so the bumps show strongly.
    let point = light(LightKind::Point { distance: 0.0, decay: 2.0 }, 3.0, Vec3::new(0.0, 0.4, 2.5));
    scene.lights.extend([sun, spot, point]);
    scene.lights.push(light(LightKind::Ambient, 0.15, Vec3::ZERO));
    scene
}

fn check(samples: u32) {
    let scene = wall(samples);
    let p = render_with(&scene, false, SimdPath::Auto, 2);
    let r = render_with(&scene, true, SimdPath::Auto, 2);
    let what = format!("{samples} samples");
    assert!(p.object_id == r.object_id, "{what}: object ids differ");
    let ids = p.object_id.as_ref().unwrap();
    // Every object is on screen (so each case is checked).
    for o in 0..scene.objects.len() as u32 {
        let n = ids.iter().filter(|&&id| id == o).count();
        assert!(n > 30, "{what}: object {o} covers only {n} pixels");
    }
    let (pb, rb) = (p.to_srgb8(), r.to_srgb8());
    let off: Vec<i32> = pb.iter().zip(&rb).map(|(a, b)| (*a as i32 - *b as i32).abs()).collect();
    let worst_byte = off.iter().max().copied().unwrap_or(0);
    assert!(worst_byte <= 1, "{what}: an 8-bit value differs by {worst_byte}");
    let differing_bytes = off.iter().filter(|&&d| d != 0).count();
    assert!(differing_bytes * 500 < off.len(), "{what}: {differing_bytes} of {} bytes differ", off.len());
    let (mut worst, mut worst_at, mut sum) = (0.0f32, (0, 0, 0.0, 0.0), 0.0f64);
    // Per object: (values, colour values not the reference's bits, normal values not its bits).
    let mut differing = vec![(0usize, 0usize, 0usize); scene.objects.len()];
    let (pn3, rn3) = (p.normal.as_ref().unwrap(), r.normal.as_ref().unwrap());
    for (i, (a, b)) in p.color.iter().zip(&r.color).enumerate() {
        let normals = pn3[i].to_array().into_iter().zip(rn3[i].to_array());
        for ((x, y), (nx, ny)) in a.to_array().into_iter().zip(b.to_array()).zip(normals) {
            let d = (x - y).abs() / y.abs().max(1.0);
            assert!(d.is_finite() || x == y, "{what}: pixel {i}: {x} vs {y}");
            if d > worst {
                (worst, worst_at) = (d, (i, ids[i], x, y));
            }
            sum += d as f64;
            if let Some(c) = differing.get_mut(ids[i] as usize) {
                c.0 += 1;
                c.1 += (x.to_bits() != y.to_bits()) as usize;
                c.2 += (nx.to_bits() != ny.to_bits()) as usize;
            }
        }
    }
    let values = p.color.len() * 3;
    let mean = sum / values as f64;
    eprintln!("{what}: worst {worst} at {worst_at:?}, mean {mean}, {differing_bytes} bytes off");
    assert!(
        worst < 1e-4,
        "{what}: colour differs by {worst} (relative above 1) at (pixel, object, packet, reference) {worst_at:?}"
    );
    assert!(mean < 1e-6, "{what}: mean colour difference {mean}");
    // The packet kernel shaded every bump-mapped object: the scalar fallback
    // (`ShadeContext::shade` per item) would give the reference's bits, the
    // packets' f32 barycentrics and vector log2 do not. Normals show it for
    // every kind (a basic material's colour is its constant), colour for the lit ones.
    for (o, &(n, dc, dn)) in differing.iter().enumerate() {
        assert!(dn * 4 > n, "{what}: object {o}: only {dn} of {n} normal values differ from the reference's bits");
        let kind = scene.materials[scene.objects[o].material].kind;
        if kind != MaterialKind::Basic {
            assert!(dc * 4 > n, "{what}: object {o}: only {dc} of {n} colour values differ from the reference's bits");
        }
    }
    // Shading normals (the bump shows most there, unlit by light or shadow).
    let flat3 = |v: &[Vec3]| v.iter().flat_map(|c| c.to_array()).collect::<Vec<f32>>();
    let (pn, rn) = (flat3(pn3), flat3(rn3));
    let normal_worst = pn
        .iter()
        .zip(&rn)
        .filter(|(a, b)| !(a.is_nan() && b.is_nan()))
        // A NaN against a number (background against surface) is the worst difference.
        .map(|(a, b)| if a.is_nan() || b.is_nan() { f32::INFINITY } else { (a - b).abs() })
        .fold(0.0f32, f32::max);
    eprintln!("{what}: normals worst {normal_worst}");
    assert!(normal_worst < 2e-4, "{what}: a normal differs by {normal_worst}");
}

#[test]
fn one_sample_matches_the_reference() {
    check(1);
}

#[test]
fn four_samples_match_the_reference() {
    check(4);
}

/// The bumps are really there: the same scene without bump maps shades
/// visibly differently on every bump-mapped object but the one whose normal
/// map wins (whose pixels do not change at all).
#[test]
fn bump_maps_change_the_shading() {
    let scene = wall(1);
    let mut flat = scene.clone();
    for m in &mut flat.materials {
        m.bump_map = None;
    }
    let a = render_with(&scene, false, SimdPath::Auto, 2);
    let b = render_with(&flat, false, SimdPath::Auto, 2);
    let ids = a.object_id.as_ref().unwrap();
    for o in 0..scene.objects.len() as u32 {
        let normal_map_wins = scene.materials[scene.objects[o as usize].material].normal_map.is_some();
        let changed = (0..ids.len())
            .filter(|&i| ids[i] == o && (a.normal.as_ref().unwrap()[i] - b.normal.as_ref().unwrap()[i]).length() > 1e-3)
            .count();
        if normal_map_wins {
            assert_eq!(changed, 0, "object {o}: the normal map must win over the bump map");
        } else {
            assert!(changed > 10, "object {o}: the bump map changed only {changed} normals");
        }
    }
}

/// Same bits on every SIMD path this CPU has and for 1 and 2 threads.
#[test]
fn every_simd_path_and_thread_count_gives_the_same_bytes() {
    let bits = |f: &Frame| f.color.iter().flat_map(|c| c.to_array().map(f32::to_bits)).collect::<Vec<u32>>();
    let normals = |f: &Frame| {
        f.normal.as_ref().unwrap().iter().flat_map(|c| c.to_array().map(f32::to_bits)).collect::<Vec<u32>>()
    };
    for samples in [1, 4] {
        let scene = wall(samples);
        let reference = render_with(&scene, false, SimdPath::Scalar, 1);
        let (colour, bytes, normal) = (bits(&reference), reference.to_srgb8(), normals(&reference));
        for (simd, isa) in [
            (SimdPath::Scalar, chiaro::Isa::Scalar),
            (SimdPath::Avx2, chiaro::Isa::Avx2),
            (SimdPath::Avx512, chiaro::Isa::Avx512),
        ] {
            if !isa.supported() {
                continue;
            }
            for threads in [1, 2] {
                let f = render_with(&scene, false, simd, threads);
                assert!(bits(&f) == colour, "{samples} samples, {simd:?}, {threads} threads: colour differs");
                assert!(normals(&f) == normal, "{samples} samples, {simd:?}, {threads} threads: normals differ");
                assert!(f.to_srgb8() == bytes, "{samples} samples, {simd:?}, {threads} threads: bytes differ");
            }
        }
    }
}
