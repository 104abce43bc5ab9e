//! The standard material against three.js r187's GLSL, transcribed
//! independently (double precision, DFG table read from three.js's own
//! `DFGLUTData.js`) in `tests/data/r187_standard.mjs`; the expected values
//! below are that script's output, pasted.
#![allow(clippy::excessive_precision)] // The script's values, pasted as it prints them.

mod common;

use chiaro::shade::standard::Surface;
use chiaro::{LightKind, MaterialKind, PassSet, Side, Transform};
use common::*;
use glam::Vec3;

/// No maps are read: any uv will do.
const NO_UVS: chiaro::shade::UvSets =
    chiaro::shade::UvSets { uv0: (glam::Vec2::ZERO, glam::Vec2::ZERO, glam::Vec2::ZERO), uv1: None };

struct Case {
    base: Vec3,
    metalness: f32,
    roughness: f32,
    view: Vec3,
    light: Vec3,
    light_color: f32,
    irradiance: Vec3,
    env_irradiance: Vec3,
    env_radiance: Vec3,
    ao: f32,
}

/// (dfg, direct diffuse, direct specular, indirect diffuse, indirect specular), radiance.
fn shade(c: &Case) -> ([f32; 2], [Vec3; 4]) {
    let (n, v, l) = (Vec3::Z, c.view.normalize(), c.light.normalize());
    let s = Surface::from_factors(c.base, c.metalness, c.roughness, c.ao).at_view(0.0, n.dot(v), n, v);
    let (d, sp) = s.direct_brdf(l, v, n);
    let e = Vec3::splat(c.light_color * n.dot(l));
    let (id, is) = s.indirect_base(c.irradiance, c.env_irradiance, c.env_radiance, n.dot(v));
    (s.dfg.to_array(), [d * e, sp * e, id, is])
}

/// `rel`: relative tolerance; f32 cancellation in D_GGX's 1 − dot(N, H)² (as on
/// a GPU) costs about 1e-3 at the peak of a sharp lobe.
fn check(name: &str, c: Case, dfg: [f32; 2], expected: [[f32; 3]; 4], rel: f32) {
    let (got_dfg, got) = shade(&c);
    for k in 0..2 {
        assert!((got_dfg[k] - dfg[k]).abs() < 1e-6, "{name}: dfg {got_dfg:?} vs {dfg:?}");
    }
    let what = ["direct diffuse", "direct specular", "indirect diffuse", "indirect specular"];
    for k in 0..4 {
        let e = Vec3::from(expected[k]);
        let tol = rel * e.max_element().max(1.0);
        assert!((got[k] - e).abs().max_element() <= tol, "{name}: {} {} vs {e}", what[k], got[k]);
    }
}

#[test]
fn rough_metal_matches_r187() {
    let c = Case {
        base: Vec3::new(0.95, 0.64, 0.32),
        metalness: 1.0,
        roughness: 0.8,
        view: Vec3::new(0.0, 0.3, 1.0),
        light: Vec3::ONE,
        light_color: 2.0,
        irradiance: Vec3::splat(0.3),
        env_irradiance: Vec3::new(1.2, 1.0, 0.9),
        env_radiance: Vec3::new(0.5, 0.45, 0.4),
        ao: 1.0,
    };
    let expected = [
        [0.0, 0.0, 0.0],
        [0.270203406, 0.156560031, 0.0651554413],
        [0.0, 0.0, 0.0],
        [0.412258367, 0.207270170, 0.0809050586],
    ];
    check("rough metal", c, [0.557883692, 0.000135197871], expected, 2e-5);
}

#[test]
fn smooth_dielectric_matches_r187() {
    let c = Case {
        base: Vec3::new(0.8, 0.1, 0.1),
        metalness: 0.0,
        roughness: 0.1,
        view: Vec3::new(0.3, 0.0, 1.0),
        light: Vec3::new(-0.3, 0.02, 1.0),
        light_color: 1.0,
        irradiance: Vec3::new(0.2, 0.25, 0.3),
        env_irradiance: Vec3::new(0.6, 0.7, 0.9),
        env_radiance: Vec3::new(0.8, 0.9, 1.1),
        ao: 0.7,
    };
    let expected = [
        [0.234042785, 0.0292553481, 0.0292553481],
        [8.36779866, 8.36779866, 8.36779866],
        [0.136898769, 0.0203209111, 0.0256685192],
        [0.0251821421, 0.0283299111, 0.0346254490],
    ];
    check("smooth dielectric", c, [0.999942638, 0.00000172896267], expected, 3e-3);
}

#[test]
fn grazing_view_matches_r187() {
    let c = Case {
        base: Vec3::splat(0.9),
        metalness: 0.5,
        roughness: 0.5,
        view: Vec3::new(0.0, 1.0, 0.05),
        light: Vec3::new(0.0, -1.0, 0.4),
        light_color: 1.5,
        irradiance: Vec3::splat(0.1),
        env_irradiance: Vec3::splat(0.5),
        env_radiance: Vec3::splat(0.7),
        ao: 1.0,
    };
    let expected = [[0.0537478120; 3], [4.00840532; 3], [0.0689191281; 3], [0.372337832; 3]];
    check("grazing", c, [0.763492646, 0.166358766], expected, 2e-5);
}

/// The whole pipeline on a rough metal sphere: the centre pixel, with
/// `geometryRoughness` from the sphere's exact normal derivatives in the script.
#[test]
fn rough_metal_sphere_centre_pixel_matches_r187() {
    let camera = perspective_camera(45.0, Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO);
    let mut scene = empty_scene(64, 64, camera);
    let mut m = material(MaterialKind::Standard, Vec3::new(0.95, 0.64, 0.32), Side::Front);
    m.standard.metalness = 1.0;
    m.standard.roughness = 0.6;
    let mat = add_material(&mut scene, m);
    let sphere = chiaro::primitives::SphereGeometry { width_segments: 128, height_segments: 64, ..Default::default() };
    add_object(&mut scene, sphere.mesh(), mat, Transform::default());
    scene.lights.push(light(LightKind::Directional { target: Vec3::ZERO }, 2.0, Vec3::new(1.0, 1.0, 2.0)));
    scene.lights.push(light(LightKind::Ambient, 0.2, Vec3::ZERO));
    let mut hemi = light(LightKind::Hemisphere { ground_color: Vec3::splat(0.2) }, 0.5, Vec3::Y);
    hemi.color = Vec3::ONE;
    scene.lights.push(hemi);
    let frame = chiaro::Renderer::builder()
        .threads(2)
        .build()
        .unwrap()
        .render(&scene, &scene.camera, PassSet::default())
        .unwrap();
    let c = frame.color[32 * 64 + 32];
    // Script: geometryRoughness 0.0388422876, linear [0.530119066, 0.331954919, 0.153025975], srgb8 [192,156,109].
    let expected = Vec3::new(0.530119066, 0.331954919, 0.153025975);
    assert!((c - expected).abs().max_element() < 2e-3, "{c} vs {expected}");
    assert_eq!(&frame.srgb8()[3 * (32 * 64 + 32)..][..3], &[192, 156, 109]);
}

/// A physical-material surface shaded as `shade::mod` does: one light of
/// colour 1.5 from `l`, ambient (0.2, 0.2, 0.25), environment irradiance
/// (0.8, 0.7, 0.6), radiance (0.5, 0.6, 0.7), coat radiance (0.9, 0.8, 0.7).
fn physical_pixel(
    base: Vec3,
    metalness: f32,
    roughness: f32,
    p: chiaro::scene::PhysicalParams,
    coat_normal: Vec3,
) -> Vec3 {
    use chiaro::shade::standard::EnvLight;
    let (n, v, l) = (Vec3::Z, Vec3::new(0.2, 0.1, 1.0).normalize(), Vec3::new(-0.4, 0.3, 1.0).normalize());
    let params = chiaro::StandardParams { metalness, roughness, physical: Some(Box::new(p)), ..Default::default() };
    let s = Surface::new(&params, base, &NO_UVS).at_view(0.0, n.dot(v), coat_normal, v);
    let mut r = s.direct(l, v, n, Vec3::splat(1.5));
    let env = EnvLight {
        irradiance: Vec3::new(0.8, 0.7, 0.6),
        radiance: Vec3::new(0.5, 0.6, 0.7),
        clearcoat_radiance: Vec3::new(0.9, 0.8, 0.7),
    };
    r += s.indirect(Vec3::new(0.2, 0.2, 0.25), env, n.dot(v));
    s.compose(r, Vec3::ZERO)
}

fn assert_close(name: &str, got: Vec3, expected: [f32; 3]) {
    let e = Vec3::from(expected);
    assert!((got - e).abs().max_element() < 2e-5, "{name}: {got} vs {e}");
}

#[test]
fn physical_ior_and_specular_match_r187() {
    let p = chiaro::scene::PhysicalParams {
        ior: 1.8,
        specular_intensity: 0.7,
        specular_color: Vec3::new(1.0, 0.5, 0.25),
        ..Default::default()
    };
    let got = physical_pixel(Vec3::new(0.2, 0.5, 0.8), 0.3, 0.4, p, Vec3::Z);
    assert_close("ior + specular", got, [0.214290706, 0.456500744, 0.724496158]);
}

#[test]
fn physical_clearcoat_with_its_own_normal_matches_r187() {
    let p = chiaro::scene::PhysicalParams { clearcoat: 0.8, clearcoat_roughness: 0.1, ..Default::default() };
    let coat_normal = Vec3::new(0.1, -0.05, 1.0).normalize();
    let got = physical_pixel(Vec3::new(0.6, 0.1, 0.1), 0.0, 0.7, p, coat_normal);
    assert_close("clearcoat", got, [0.475408099, 0.123938076, 0.121922223]);
}

#[test]
fn physical_sheen_matches_r187() {
    let p = chiaro::scene::PhysicalParams {
        sheen_color: Vec3::new(0.9, 0.6, 0.3),
        sheen_roughness: 0.5,
        ..Default::default()
    };
    let got = physical_pixel(Vec3::new(0.1, 0.1, 0.4), 0.0, 0.9, p, Vec3::Z);
    assert_close("sheen", got, [0.0961418309, 0.0902688183, 0.281617836]);
}

#[test]
fn default_physical_is_the_standard_material() {
    let standard = {
        let params = chiaro::StandardParams { metalness: 0.4, roughness: 0.5, ..Default::default() };
        let (n, v) = (Vec3::Z, Vec3::new(0.2, 0.1, 1.0).normalize());
        let s = Surface::new(&params, Vec3::new(0.3, 0.6, 0.9), &NO_UVS).at_view(0.0, n.dot(v), n, v);
        let l = Vec3::new(-0.4, 0.3, 1.0).normalize();
        let mut r = s.direct(l, v, n, Vec3::splat(1.5));
        let env = chiaro::shade::standard::EnvLight {
            irradiance: Vec3::new(0.8, 0.7, 0.6),
            radiance: Vec3::new(0.5, 0.6, 0.7),
            clearcoat_radiance: Vec3::new(0.9, 0.8, 0.7),
        };
        r += s.indirect(Vec3::new(0.2, 0.2, 0.25), env, n.dot(v));
        s.compose(r, Vec3::ZERO)
    };
    let physical = physical_pixel(Vec3::new(0.3, 0.6, 0.9), 0.4, 0.5, Default::default(), Vec3::Z);
    // ior 1.5 gives f0 = ((0.5/2.5)²) = 0.04 up to rounding.
    assert!((standard - physical).abs().max_element() < 1e-6, "{standard} vs {physical}");
}

#[test]
fn physical_iridescence_matches_r187() {
    let p = chiaro::scene::PhysicalParams { iridescence: 1.0, ..Default::default() };
    let v = Vec3::new(0.2, 0.1, 1.0).normalize();
    let params = chiaro::StandardParams {
        metalness: 0.5,
        roughness: 0.3,
        physical: Some(Box::new(p.clone())),
        ..Default::default()
    };
    let s = Surface::new(&params, Vec3::splat(0.7), &NO_UVS).at_view(0.0, v.z, Vec3::Z, v);
    let fresnel = s.iridescence.expect("a film").fresnel;
    assert!((fresnel - Vec3::new(0.282202275, 0.365435023, 0.320690559)).abs().max_element() < 2e-5, "{fresnel}");
    let got = physical_pixel(Vec3::splat(0.7), 0.5, 0.3, p, Vec3::Z);
    assert_close("iridescence", got, [0.500066110, 0.594148430, 0.578797764]);
}

#[test]
fn physical_anisotropy_matches_r187() {
    let p = chiaro::scene::PhysicalParams { anisotropy: 0.8, anisotropy_rotation: 0.5, ..Default::default() };
    let base = Vec3::new(0.8, 0.6, 0.4);
    let params =
        chiaro::StandardParams { metalness: 0.6, roughness: 0.4, physical: Some(Box::new(p)), ..Default::default() };
    let (n, v, l) = (Vec3::Z, Vec3::new(0.2, 0.1, 1.0).normalize(), Vec3::new(-0.4, 0.3, 1.0).normalize());
    // Tangent frame T = +x, B = +y.
    let s = Surface::new(&params, base, &NO_UVS).at_view(0.0, n.dot(v), n, v).with_tangent_frame(Vec3::X, Vec3::Y);
    let mut r = s.direct(l, v, n, Vec3::splat(1.5));
    let env = chiaro::shade::standard::EnvLight {
        irradiance: Vec3::new(0.8, 0.7, 0.6),
        radiance: Vec3::new(0.5, 0.6, 0.7),
        clearcoat_radiance: Vec3::ZERO,
    };
    r += s.indirect(Vec3::new(0.2, 0.2, 0.25), env, n.dot(v));
    assert_close("anisotropy", s.compose(r, Vec3::ZERO), [0.549396058, 0.442536846, 0.320645202]);
    let a = s.anisotropy.unwrap();
    let bent = chiaro::shade::physical::anisotropic_bent_normal(v, n, s.roughness, a.b, a.strength);
    assert_close("bent normal", bent, [0.177680535, 0.0970673188, 0.979289315]);
}
