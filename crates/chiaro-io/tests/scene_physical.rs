//! Scene files' `type = "physical"` materials (three.js MeshPhysicalMaterial keys).

use std::path::Path;

use chiaro::scene::MaterialKind;
use chiaro_io::{SceneFormat, parse_scene};
use glam::{Vec2, Vec3};

fn parse(text: &str) -> Result<chiaro::Scene, chiaro_io::SceneError> {
    parse_scene(text, SceneFormat::Toml, Path::new("."), "scene.toml")
}

#[test]
fn physical_keys_are_read_with_three_js_defaults() {
    let text = r##"
[materials.coat]
type = "physical"
color = "#ff0000"
ior = 1.8
specular_intensity = 0.5
specular_color = [1.0, 0.5, 0.25]
clearcoat = 0.75
clearcoat_roughness = 0.2
clearcoat_normal_scale = [0.5, -0.5]
sheen_color = [0.3, 0.2, 0.1]
sheen_roughness = 0.4

[materials.plain]
type = "physical"

[[objects]]
geometry = { type = "sphere" }
material = "coat"
"##;
    let scene = parse(text).unwrap();
    let m = scene.materials.iter().find(|m| m.name == "coat").unwrap();
    assert_eq!(m.kind, MaterialKind::Standard);
    let p = m.standard.physical.as_ref().unwrap();
    assert_eq!((p.ior, p.specular_intensity, p.specular_color), (1.8, 0.5, Vec3::new(1.0, 0.5, 0.25)));
    assert_eq!((p.clearcoat, p.clearcoat_roughness, p.clearcoat_normal_scale), (0.75, 0.2, Vec2::new(0.5, -0.5)));
    assert_eq!((p.sheen_color, p.sheen_roughness), (Vec3::new(0.3, 0.2, 0.1), 0.4));
    let d = scene.materials.iter().find(|m| m.name == "plain").unwrap().standard.physical.as_ref().unwrap();
    assert_eq!((d.ior, d.specular_intensity, d.specular_color), (1.5, 1.0, Vec3::ONE));
    assert_eq!((d.clearcoat, d.clearcoat_roughness, d.sheen_color, d.sheen_roughness), (0.0, 0.0, Vec3::ZERO, 1.0));
    // A standard material has none.
    let s = parse("[materials.s]\ntype = \"standard\"\n").unwrap();
    assert!(s.materials[0].standard.physical.is_none());
}

#[test]
fn physical_keys_elsewhere_and_out_of_range_are_refused_at_their_line() {
    let text = "[materials.s]\ntype = \"standard\"\nclearcoat = 0.5\n";
    let e = parse(text).unwrap_err();
    assert_eq!(e.line, Some(3), "{e}");
    assert!(e.message.contains("only a material of type = \"physical\" has clearcoat"), "{e}");
    let text = "[materials.p]\ntype = \"physical\"\nior = 3.5\n";
    let e = parse(text).unwrap_err();
    assert_eq!(e.line, Some(3), "{e}");
    assert!(e.message.contains("ior = 3.5") && e.message.contains("1..=2.333"), "{e}");
    let text = "[materials.p]\ntype = \"physical\"\nsheen_roughness = -1\n";
    assert!(parse(text).unwrap_err().message.contains("sheen_roughness"));
}

#[test]
fn a_clear_coat_brightens_a_rough_sphere_under_a_light() {
    let sphere = |extra: &str| {
        format!(
            "[renderer]\nwidth = 48\nheight = 48\n[camera]\nposition = [0, 0, 4]\nfov = 40\n\
             [[lights]]\ntype = \"directional\"\nposition = [0, 0, 1]\nintensity = 2\n\
             [materials.m]\ntype = \"physical\"\ncolor = [0.5, 0.1, 0.1]\nroughness = 0.8\n{extra}\n\
             [[objects]]\ngeometry = {{ type = \"sphere\", width_segments = 64, height_segments = 32 }}\nmaterial = \"m\"\n"
        )
    };
    let r = chiaro::Renderer::builder().threads(2).build().unwrap();
    let centre = |text: &str| {
        let s = parse(text).unwrap();
        r.render(&s, &s.camera, chiaro::PassSet::default()).unwrap().color[24 * 48 + 24]
    };
    let (base, coated) = (centre(&sphere("")), centre(&sphere("clearcoat = 1\nclearcoat_roughness = 0")));
    // Head-on with the light behind the camera: the coat's sharp, colourless
    // highlight adds to every channel (the base under it loses Fcc ≈ 4 %).
    let added = coated - base * (1.0 - 0.04);
    assert!(added.min_element() > 0.1, "{coated} vs {base}");
    assert!((added - Vec3::splat(added.x)).abs().max_element() < 1e-3, "a grey highlight: {added}");
}

#[test]
fn anisotropy_stretches_the_highlight_along_the_tangent() {
    // A sphere's tangents run around its y axis (horizontal at the front), so
    // an anisotropic highlight (roughness along T raised to mix(α², 1, a²))
    // widens horizontally, and with rotation = 90 vertically.
    let sphere = |extra: &str| {
        format!(
            "[renderer]\nwidth = 96\nheight = 96\n[camera]\nposition = [0, 0, 4]\nfov = 40\n\
             [[lights]]\ntype = \"directional\"\nposition = [0, 0, 1]\nintensity = 2\n\
             [materials.m]\ntype = \"physical\"\ncolor = [0.05, 0.05, 0.05]\nroughness = 0.25\n{extra}\n\
             [[objects]]\ngeometry = {{ type = \"sphere\", width_segments = 96, height_segments = 48 }}\nmaterial = \"m\"\n"
        )
    };
    let r = chiaro::Renderer::builder().threads(2).build().unwrap();
    // Extents (pixels above half the peak) along the row and the column through the peak.
    let extents = |text: &str| {
        let s = parse(text).unwrap();
        let f = r.render(&s, &s.camera, chiaro::PassSet::default()).unwrap();
        let lum: Vec<f32> = f.color.iter().map(|c| c.x).collect();
        let (peak, &max) = lum.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).unwrap();
        let (px, py) = (peak % 96, peak / 96);
        let row = (0..96).filter(|&x| lum[py * 96 + x] > max * 0.5).count();
        let col = (0..96).filter(|&y| lum[y * 96 + px] > max * 0.5).count();
        (row as f32, col as f32)
    };
    let (r0, c0) = extents(&sphere(""));
    assert!((r0 - c0).abs() <= 1.0, "isotropic: {r0} x {c0}");
    let (r1, c1) = extents(&sphere("anisotropy = 0.8"));
    assert!(r1 > 1.5 * c1, "along the tangent: {r1} x {c1}");
    let (r2, c2) = extents(&sphere("anisotropy = 0.8\nanisotropy_rotation = 90"));
    assert!(c2 > 1.5 * r2, "rotated 90°: {r2} x {c2}");
}

#[test]
fn transmission_and_volume_keys_are_read_with_three_js_defaults() {
    let text = r##"
[renderer]
transmission_resolution_scale = 0.5

[materials.glass]
type = "physical"
transmission = 0.9
thickness = 0.25
attenuation_distance = 2.0
attenuation_color = [0.5, 0.25, 1.0]

[materials.plain]
type = "physical"
"##;
    let scene = parse(text).unwrap();
    assert_eq!(scene.renderer.transmission_resolution_scale, 0.5);
    let p = scene.materials.iter().find(|m| m.name == "glass").unwrap().standard.physical.as_ref().unwrap();
    assert_eq!((p.transmission, p.thickness, p.attenuation_distance), (0.9, 0.25, 2.0));
    assert_eq!(p.attenuation_color, Vec3::new(0.5, 0.25, 1.0));
    let d = scene.materials.iter().find(|m| m.name == "plain").unwrap().standard.physical.as_ref().unwrap();
    assert_eq!((d.transmission, d.thickness, d.attenuation_color), (0.0, 0.0, Vec3::ONE));
    assert!(d.attenuation_distance.is_infinite() && d.transmission_map.is_none() && d.thickness_map.is_none());
    assert_eq!(parse("").unwrap().renderer.transmission_resolution_scale, 1.0);
}

#[test]
fn bad_transmission_keys_are_refused_at_their_line() {
    let cases = [
        (
            "[materials.s]\ntype = \"standard\"\ntransmission = 0.5\n",
            "only a material of type = \"physical\" has transmission",
        ),
        ("[materials.s]\ntype = \"phong\"\nthickness = 1\n", "only a material of type = \"physical\" has thickness"),
        ("[materials.p]\ntype = \"physical\"\ntransmission = 1.5\n", "transmission = 1.5: must be in 0..=1"),
        ("[materials.p]\ntype = \"physical\"\ntransmission = -0.1\n", "transmission = -0.1: must be in 0..=1"),
        ("[materials.p]\ntype = \"physical\"\nthickness = -2\n", "thickness = -2: must be in 0..=1000000000"),
        (
            "[materials.p]\ntype = \"physical\"\nattenuation_distance = 0\n",
            "attenuation_distance = 0: must be greater than 0",
        ),
        (
            "[materials.p]\ntype = \"physical\"\nattenuation_distance = -1\n",
            "attenuation_distance = -1: must be greater than 0",
        ),
        ("[materials.p]\ntype = \"physical\"\nattenuation_distance = inf\n", "attenuation_distance"),
        ("[materials.p]\ntype = \"physical\"\nattenuation_color = [1, 2]\n", "attenuation_color"),
    ];
    for (text, want) in cases {
        let e = parse(text).unwrap_err();
        assert_eq!(e.line, Some(3), "{text}: {e}");
        assert!(e.message.contains(want), "{text}: {e}");
        assert!(e.to_string().contains("scene.toml"), "{e}");
    }
    for bad in ["0", "1.5", "-1"] {
        let e = parse(&format!("[renderer]\ntransmission_resolution_scale = {bad}\n")).unwrap_err();
        assert_eq!(e.line, Some(2), "{e}");
        assert!(e.message.contains("transmission_resolution_scale") && e.message.contains("0.001..=1"), "{e}");
    }
}
