//! The flat background colour is not tone-mapped (three.js clears to it; only
//! fragments run `tonemapping_fragment`), an environment background is.

mod common;

use std::sync::Arc;

use chiaro::color::linear_to_srgb8;
use chiaro::environment::{Environment, Equirect};
use chiaro::{Frame, LightKind, MaterialKind, PassSet, Scene, Side, ToneMapping};
use common::*;
use glam::Vec3;

const BACKGROUND: Vec3 = Vec3::new(0.6, 0.3, 0.1);

/// A 4 x 2 Lambert plane in the middle of a 64 x 48 view, lit head-on, ACES at
/// exposure 1.5, 4x MSAA.
fn scene() -> Scene {
    let camera = perspective_camera(45.0, Vec3::new(0.0, 0.0, 6.0), Vec3::ZERO);
    let mut scene = empty_scene(64, 48, camera);
    scene.renderer.background = BACKGROUND;
    scene.renderer.tone_mapping = ToneMapping::Aces;
    scene.renderer.exposure = 1.5;
    scene.renderer.samples = 4;
    let mat = add_material(&mut scene, material(MaterialKind::Lambert, Vec3::ONE, Side::Front));
    add_object(&mut scene, plane_mesh(4.0, 2.0), mat, chiaro::Transform::default());
    scene.lights.push(light(LightKind::Directional { target: Vec3::ZERO }, 2.0, Vec3::new(0.0, 0.0, 1.0)));
    scene
}

fn render(scene: &Scene, reference: bool) -> Frame {
    let passes = PassSet { object_id: true, ..Default::default() };
    let r = chiaro::Renderer::builder().threads(2).reference_shading(reference).build().unwrap();
    r.render(scene, &scene.camera, passes).unwrap()
}

fn encode(c: Vec3) -> [u8; 3] {
    [linear_to_srgb8(c.x), linear_to_srgb8(c.y), linear_to_srgb8(c.z)]
}

#[test]
fn flat_background_is_not_tone_mapped_and_surfaces_are() {
    for samples in [4, 1] {
        let mut scene = scene();
        scene.renderer.samples = samples;
        check_background(&scene);
    }
}

fn check_background(scene: &Scene) {
    let untouched = encode(BACKGROUND);
    let mapped = encode(ToneMapping::Aces.apply(BACKGROUND, 1.5));
    assert_ne!(untouched, mapped, "the test needs a colour tone mapping changes");
    for reference in [true, false] {
        let frame = render(scene, reference);
        let ids = frame.object_id.as_ref().unwrap();
        let srgb = frame.srgb8();
        let (corner, centre) = (0, 24 * 64 + 32);
        assert_eq!(ids[corner], u32::MAX);
        assert_eq!(&srgb[3 * corner..3 * corner + 3], &untouched, "reference {reference}");
        // The plane: E = 2, 2/π linear, tone-mapped.
        assert_eq!(ids[centre], 0);
        let plane = ToneMapping::Aces.apply(frame.color[centre], 1.5);
        assert_eq!(&srgb[3 * centre..3 * centre + 3], &encode(plane));
        assert!((frame.color[centre].x - 2.0 / std::f32::consts::PI).abs() < 1e-4);
        // Every background pixel untouched; edge pixels between the two.
        let mut edges = 0;
        for (i, &id) in ids.iter().enumerate() {
            let px = &srgb[3 * i..3 * i + 3];
            if id == u32::MAX && frame.color[i] == BACKGROUND {
                assert_eq!(px, &untouched, "pixel {i}");
            } else if id == u32::MAX || frame.color[i] != frame.color[centre] {
                edges += 1;
                for k in 0..3 {
                    let (a, b) = (untouched[k].min(srgb[3 * centre + k]), untouched[k].max(srgb[3 * centre + k]));
                    assert!(px[k] >= a.saturating_sub(1) && px[k] <= b + 1, "edge pixel {i}: {px:?}");
                }
            }
        }
        assert!(edges > 0 || scene.renderer.samples == 1);
        // Re-encoding the frame gives the same bytes.
        assert_eq!(frame.to_srgb8(), frame.srgb8().to_vec());
    }
}

#[test]
fn re_encoding_with_other_tone_mapping_keeps_the_background() {
    let mut frame = render(&scene(), false);
    frame.tone_mapping = ToneMapping::Reinhard;
    frame.exposure = 3.0;
    let srgb = frame.srgb8();
    assert_eq!(&srgb[..3], &encode(BACKGROUND));
    let centre = 24 * 64 + 32;
    assert_eq!(&srgb[3 * centre..3 * centre + 3], &encode(ToneMapping::Reinhard.apply(frame.color[centre], 3.0)));
}

#[test]
fn environment_background_is_tone_mapped() {
    let mut scene = scene();
    // A uniform environment of the same colour, shown as the background.
    let texels = vec![BACKGROUND; 8 * 4];
    let mut env = Environment::from_equirect(Equirect { width: 8, height: 4, texels });
    env.show_background = true;
    scene.environment = Some(Arc::new(env));
    let frame = render(&scene, false);
    let c = frame.color[0];
    assert!((c - BACKGROUND).abs().max_element() < 1e-3, "{c}");
    assert_eq!(&frame.srgb8()[..3], &encode(ToneMapping::Aces.apply(c, 1.5)));
}
