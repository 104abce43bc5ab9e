//! Output is bit-identical for any thread count (tiles in a fixed order).

mod common;

use chiaro::primitives::{BoxGeometry, PlaneGeometry, SphereGeometry, TorusGeometry, TorusKnotGeometry};
use chiaro::{Frame, LightKind, MaterialKind, PassSet, Scene, Side, Transform};
use common::*;
use glam::Vec3;

fn busy_scene() -> Scene {
    let camera = perspective_camera(50.0, Vec3::new(1.5, 2.5, 6.0), Vec3::new(0.0, 0.3, 0.0));
    // 150 x 110: several 64 px tiles, partial tiles on the right and bottom.
    let mut scene = empty_scene(150, 110, camera);
    scene.renderer.samples = 4;
    scene.renderer.background = Vec3::new(0.05, 0.06, 0.08);
    let mut textured = |kind, a, b, side| {
        let mut m = material(kind, Vec3::ONE, side);
        m.map = Some(checker_map(8, 4, a, b));
        m.shininess = 60.0;
        m.specular = Vec3::splat(0.3);
        add_material(&mut scene, m)
    };
    let phong = textured(MaterialKind::Phong, [230, 200, 90], [40, 60, 160], Side::Front);
    let lambert = textured(MaterialKind::Lambert, [250, 250, 250], [90, 30, 30], Side::Double);
    let basic = textured(MaterialKind::Basic, [20, 200, 20], [200, 20, 200], Side::Front);
    let ground = PlaneGeometry { width: 10.0, height: 10.0, width_segments: 4, height_segments: 4 }.mesh();
    let flat = Transform { rotation: Vec3::new(-std::f32::consts::FRAC_PI_2, 0.0, 0.0), ..Default::default() };
    add_object(&mut scene, ground, lambert, flat);
    add_object(&mut scene, SphereGeometry::default().mesh(), phong, at(Vec3::new(-1.2, 1.0, 0.0)));
    let cube =
        Transform { position: Vec3::new(1.3, 0.6, 0.5), rotation: Vec3::new(0.3, 0.7, 0.1), ..Default::default() };
    add_object(&mut scene, BoxGeometry::default().mesh(), basic, cube);
    let torus =
        Transform { position: Vec3::new(0.2, 1.4, -1.5), rotation: Vec3::new(1.0, 0.2, 0.0), ..Default::default() };
    add_object(&mut scene, TorusGeometry::default().mesh(), phong, torus);
    let knot = Transform { position: Vec3::new(0.5, 0.8, 2.0), scale: Vec3::splat(0.4), ..Default::default() };
    add_object(&mut scene, TorusKnotGeometry::default().mesh(), lambert, knot);
    scene.lights.push(light(LightKind::Ambient, 0.2, Vec3::ZERO));
    scene.lights.push(light(LightKind::Hemisphere { ground_color: Vec3::new(0.2, 0.1, 0.0) }, 0.5, Vec3::Y));
    scene.lights.push(light(LightKind::Directional { target: Vec3::ZERO }, 1.5, Vec3::new(3.0, 5.0, 2.0)));
    scene.lights.push(light(LightKind::Point { distance: 0.0, decay: 2.0 }, 6.0, Vec3::new(-2.0, 2.0, 2.0)));
    scene.lights.push(light(
        LightKind::Spot { target: Vec3::ZERO, angle: 0.5, penumbra: 0.3, distance: 20.0, decay: 2.0 },
        30.0,
        Vec3::new(0.0, 5.0, 1.0),
    ));
    scene
}

fn frame(scene: &Scene, threads: usize) -> Frame {
    let passes = PassSet { depth: true, uv: true, normal: true, object_id: true, albedo: true, ..Default::default() };
    chiaro::Renderer::builder().threads(threads).build().and_then(|r| r.render(scene, &scene.camera, passes)).unwrap()
}

fn bits3(v: &[Vec3]) -> Vec<[u32; 3]> {
    v.iter().map(|c| [c.x.to_bits(), c.y.to_bits(), c.z.to_bits()]).collect()
}

#[test]
fn same_image_for_any_thread_count() {
    let scene = busy_scene();
    let reference = frame(&scene, 1);
    let bytes = reference.to_srgb8();
    // The scene is not trivial: many distinct colours and every object visible.
    let mut distinct: Vec<&[u8]> = bytes.chunks(3).collect();
    distinct.sort();
    distinct.dedup();
    assert!(distinct.len() > 500, "only {} distinct colours", distinct.len());
    let ids = reference.object_id.as_ref().unwrap();
    for o in 0..scene.objects.len() as u32 {
        assert!(ids.iter().filter(|&&i| i == o).count() > 50, "object {o} barely visible");
    }
    for threads in [2, 3, 1] {
        let f = frame(&scene, threads);
        assert!(f.to_srgb8() == bytes, "sRGB output differs with {threads} threads");
        assert!(bits3(&f.color) == bits3(&reference.color), "linear colour differs with {threads} threads");
        assert!(bits3(f.normal.as_ref().unwrap()) == bits3(reference.normal.as_ref().unwrap()));
        assert!(bits3(f.albedo.as_ref().unwrap()) == bits3(reference.albedo.as_ref().unwrap()));
        let depth_bits = |f: &Frame| f.depth.as_ref().unwrap().iter().map(|d| d.to_bits()).collect::<Vec<_>>();
        assert!(depth_bits(&f) == depth_bits(&reference));
        let uv_bits =
            |f: &Frame| f.uv.as_ref().unwrap().iter().map(|v| [v.x.to_bits(), v.y.to_bits()]).collect::<Vec<_>>();
        assert!(uv_bits(&f) == uv_bits(&reference));
        assert!(f.object_id == reference.object_id);
    }
}

/// The 8-bit colour each tile task encodes is `to_srgb8`'s full-image
/// encoding, tone mapping and exposure included, for any thread count; and
/// `srgb8` follows a later change of tone mapping.
#[test]
fn tile_encoded_srgb8_matches_to_srgb8() {
    let mut scene = busy_scene();
    for (tone, exposure) in [
        (chiaro::tonemap::ToneMapping::None, 1.0),
        (chiaro::tonemap::ToneMapping::Aces, 1.3),
        (chiaro::tonemap::ToneMapping::None, 0.7),
    ] {
        scene.renderer.tone_mapping = tone;
        scene.renderer.exposure = exposure;
        for threads in [1, 3] {
            let mut f = frame(&scene, threads);
            assert!(*f.srgb8() == *f.to_srgb8(), "{tone:?} x{exposure}, {threads} threads");
            // Moved out: the same bytes, and the frame still answers afterwards.
            let taken = f.take_srgb8();
            assert!(taken == f.to_srgb8() && *f.srgb8() == *taken, "take_srgb8");
            f.tone_mapping = chiaro::tonemap::ToneMapping::Reinhard;
            assert!(*f.srgb8() == *f.to_srgb8(), "after changing the tone mapping");
        }
    }
}

/// The scalar reference shader writes the same images through the same tile
/// views: every pass filled, the same visibility as the packet shader, and
/// the same bytes for any thread count.
#[test]
fn reference_shading_fills_every_pass() {
    let scene = busy_scene();
    let passes = PassSet { depth: true, uv: true, normal: true, object_id: true, albedo: true, ..Default::default() };
    let reference = |threads| {
        chiaro::Renderer::builder()
            .threads(threads)
            .reference_shading(true)
            .build()
            .and_then(|r| r.render(&scene, &scene.camera, passes))
            .unwrap()
    };
    let (one, three) = (reference(1), reference(3));
    assert!(bits3(&one.color) == bits3(&three.color));
    assert!(one.srgb8() == three.srgb8() && *one.srgb8() == *one.to_srgb8());
    let packets = frame(&scene, 2);
    assert!(one.object_id == packets.object_id, "reference and packet shaders see different triangles");
    let (d1, d2) = (one.depth.as_ref().unwrap(), packets.depth.as_ref().unwrap());
    for (a, b) in d1.iter().zip(d2) {
        assert!(a == b || (a - b).abs() <= 1e-3 * a.abs().max(1.0), "depth {a} vs {b}");
    }
}

/// One `Renderer` shared by several threads rendering at once gives each the
/// image a lone render gives (the kept setup lists go to one render at a time).
#[test]
fn one_renderer_renders_from_several_threads_at_once() {
    let scene = busy_scene();
    let renderer = chiaro::Renderer::builder().threads(2).build().unwrap();
    let alone = renderer.render(&scene, &scene.camera, PassSet::default()).unwrap().to_srgb8();
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|_| s.spawn(|| renderer.render(&scene, &scene.camera, PassSet::default()).unwrap().to_srgb8()))
            .collect();
        for h in handles {
            assert!(h.join().unwrap() == alone, "a concurrent render differs");
        }
    });
}

#[test]
fn a_cancelled_render_stops_and_an_uncancelled_one_is_the_same_frame() {
    use std::sync::atomic::{AtomicBool, Ordering};
    let scene = busy_scene();
    let renderer = chiaro::Renderer::builder().threads(2).build().unwrap();
    let all = PassSet { depth: true, object_id: true, ..PassSet::default() };
    // Never set: the same bytes as a plain render.
    let flag = AtomicBool::new(false);
    let plain = renderer.render(&scene, &scene.camera, all).unwrap();
    let cancellable = renderer.render_cancellable(&scene, &scene.camera, all, &flag).unwrap();
    assert_eq!(plain.srgb8(), cancellable.srgb8());
    assert_eq!(plain.depth.as_deref().map(bits), cancellable.depth.as_deref().map(bits));
    // Set before: refused at once.
    flag.store(true, Ordering::Relaxed);
    let refused = renderer.render_cancellable(&scene, &scene.camera, all, &flag);
    assert!(matches!(refused, Err(chiaro::RenderError::Cancelled)));
    // Set from another thread while it renders: it ends Cancelled, and the renderer renders on.
    let mut big = scene.clone();
    (big.renderer.width, big.renderer.height) = (2048, 2048);
    let flag = AtomicBool::new(false);
    std::thread::scope(|s| {
        let r = s.spawn(|| renderer.render_cancellable(&big, &big.camera, all, &flag));
        // Until the frame ends, setting the flag must cancel it.
        flag.store(true, Ordering::Relaxed);
        assert!(matches!(r.join().unwrap(), Err(chiaro::RenderError::Cancelled)));
    });
    assert_eq!(renderer.render(&scene, &scene.camera, all).unwrap().srgb8(), plain.srgb8());
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// `render_into` draws into a frame an earlier render left (other contents,
/// other passes, other sample counts, other sizes) and gives, pass for pass
/// and bit for bit, what a fresh render gives; the renderer's kept shadow
/// storage carries nothing over either.
#[test]
fn render_into_a_used_frame_is_a_fresh_frame() {
    let mut shadowed = busy_scene();
    // Tone mapped: the encode then reads the flat background's weight per pixel.
    shadowed.renderer.tone_mapping = chiaro::ToneMapping::Aces;
    shadowed.renderer.shadow_map.enabled = true;
    for l in &mut shadowed.lights {
        l.cast_shadow = true;
    }
    for o in &mut shadowed.objects {
        (o.cast_shadow, o.receive_shadow) = (true, true);
    }
    // A blended layer over the flat background (its weight is what reused images must clear).
    let mut glass = material(MaterialKind::Lambert, Vec3::new(0.2, 0.9, 0.4), Side::Double);
    (glass.alpha_mode, glass.opacity) = (chiaro::AlphaMode::Blend, 0.4);
    let glass = add_material(&mut shadowed, glass);
    add_object(&mut shadowed, PlaneGeometry::default().mesh(), glass, at(Vec3::new(-2.5, 1.5, 1.0)));
    let mut single = shadowed.clone();
    single.renderer.samples = 1;
    let mut moved = shadowed.clone();
    moved.camera = perspective_camera(40.0, Vec3::new(-3.0, 1.0, 4.0), Vec3::new(0.5, 0.5, 0.0));
    moved.renderer.shadow_map.kind = chiaro::ShadowType::Vsm;
    let mut bigger = busy_scene();
    (bigger.renderer.width, bigger.renderer.height) = (170, 90);
    let all =
        PassSet { depth: true, uv: true, normal: true, object_id: true, albedo: true, shadow: true, light_depth: true };
    let fresh = |scene: &Scene, passes: PassSet| {
        chiaro::Renderer::builder().threads(2).build().unwrap().render(scene, &scene.camera, passes).unwrap()
    };
    let renderer = chiaro::Renderer::builder().threads(2).build().unwrap();
    let mut frame = renderer.render(&moved, &moved.camera, all).unwrap();
    for (name, scene, passes) in [
        ("shadowed", &shadowed, all),
        ("one sample", &single, all),
        ("moved, VSM", &moved, PassSet { shadow: true, ..PassSet::default() }),
        ("shadowed again", &shadowed, all),
        ("other size", &bigger, all),
        ("one sample again", &single, all),
    ] {
        renderer.render_into(scene, &scene.camera, passes, &mut frame).unwrap();
        let want = fresh(scene, passes);
        assert!(frame.srgb8() == want.srgb8() && bits3(&frame.color) == bits3(&want.color), "{name}: colour");
        let v3 = |f: &Frame| (f.normal.as_deref().map(bits3), f.albedo.as_deref().map(bits3));
        assert!(v3(&frame) == v3(&want), "{name}: normal or albedo");
        assert!(frame.depth.as_deref().map(bits) == want.depth.as_deref().map(bits), "{name}: depth");
        assert!(frame.shadow.as_deref().map(bits) == want.shadow.as_deref().map(bits), "{name}: shadow");
        let uv =
            |f: &Frame| f.uv.as_ref().map(|v| v.iter().map(|p| [p.x.to_bits(), p.y.to_bits()]).collect::<Vec<_>>());
        assert!(uv(&frame) == uv(&want) && frame.object_id == want.object_id, "{name}: uv or ids");
        assert!(frame.light_depth == want.light_depth, "{name}: light depth");
        assert_eq!((frame.width, frame.height, frame.shadow_channels), (want.width, want.height, want.shadow_channels));
    }
    // A refused render leaves the frame as it was.
    let before = frame.srgb8().into_owned();
    let mut bad = single.camera;
    bad.near = -1.0;
    assert!(renderer.render_into(&single, &bad, all, &mut frame).is_err());
    assert!(*frame.srgb8() == *before && frame.depth.is_some());
}
