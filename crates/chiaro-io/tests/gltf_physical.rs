//! glTF's physical-material extensions on their Khronos samples
//! (tests/data/gltf/ClearCoatTest, SpecularTest), checked by sampled pixels
//! against hand-computed values, and KHR_materials_ior / _sheen on small
//! files written here.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use chiaro::environment::{Environment, Equirect};
use chiaro::{Camera, PassSet, Projection, Scene};
use chiaro_io::gltf::{Asset, LoadOptions, load_gltf};
use glam::Vec3;

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gltf").join(rel)
}

/// The asset under a uniform white environment (radiance 1, so irradiance
/// π), no lights, seen head-on by an orthographic camera framing `(lo, hi)`
/// (x, y) at `px` pixels per unit.
fn scene(asset: &Asset, lo: Vec3, hi: Vec3, px: f32) -> Scene {
    let mut scene = Scene::default();
    asset.add_to_scene(&mut scene, "model", Default::default(), None);
    let c = (lo + hi) * 0.5;
    let (w, h) = ((hi.x - lo.x) * 0.5, (hi.y - lo.y) * 0.5);
    scene.camera = Camera {
        projection: Projection::Orthographic { left: -w, right: w, top: h, bottom: -h },
        near: 0.01,
        far: 100.0,
        position: Vec3::new(c.x, c.y, 10.0),
        look_at: Vec3::new(c.x, c.y, 0.0),
        up: Vec3::Y,
    };
    scene.renderer.width = ((hi.x - lo.x) * px).round() as u32;
    scene.renderer.height = ((hi.y - lo.y) * px).round() as u32;
    scene.renderer.background = Vec3::ZERO;
    let env = Environment::from_equirect(Equirect { width: 16, height: 8, texels: vec![Vec3::ONE; 128] });
    scene.environment = Some(Arc::new(env));
    scene
}

fn render(scene: &Scene) -> chiaro::Frame {
    let r = chiaro::Renderer::builder().threads(2).build().unwrap();
    r.render(scene, &scene.camera, PassSet { object_id: true, ..Default::default() }).unwrap()
}

/// Bounds of the parts whose material is named `name`.
fn bounds_of(asset: &Asset, name: &str) -> (Vec3, Vec3) {
    let mut points = asset
        .parts
        .iter()
        .filter(|p| asset.materials[p.material].name == name)
        .flat_map(|p| p.mesh.positions.iter().copied());
    let first = points.next().unwrap_or_else(|| panic!("no part with material {name}"));
    points.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p)))
}

/// The linear colour at the point of the image where (x, y) projects.
fn at(scene: &Scene, frame: &chiaro::Frame, p: Vec3) -> Vec3 {
    let Projection::Orthographic { left, top, .. } = scene.camera.projection else { unreachable!() };
    let (w, h) = (scene.renderer.width as f32, scene.renderer.height as f32);
    let x = ((p.x - (scene.camera.position.x + left)) / (-2.0 * left) * w) as usize;
    let y = (((scene.camera.position.y + top) - p.y) / (2.0 * top) * h) as usize;
    frame.color[y * scene.renderer.width as usize + x]
}

fn centre(b: (Vec3, Vec3)) -> Vec3 {
    (b.0 + b.1) * 0.5
}

#[test]
fn specular_factor_and_colour_scale_the_reflection_as_computed_by_hand() {
    let asset = load_gltf(&data("SpecularTest/glTF-Binary/SpecularTest.glb"), &LoadOptions::default()).unwrap();
    assert!(asset.warnings.iter().all(|w| !w.contains("KHR_materials_specular")), "{:?}", asset.warnings);
    let (lo, hi) = asset.bounds().unwrap();
    let scene = scene(&asset, lo, hi, 400.0);
    let frame = render(&scene);
    // Black smooth dielectrics under radiance 1 seen head-on: the environment
    // term f0 × dfg.x + f90 × dfg.y with dfg ≈ (1, 0) at roughness 0.045,
    // dot(N, V) = 1, so about f0 (the multiple-scattering term is ~0 there).
    // Row 1: specularFactor s scales f0 = 0.04 s (and f90 = s).
    let row1 = [("M1.1_specFac", 0.0), ("M1.2_specFac", 0.051269), ("M1.3_specFac", 0.212231), ("M1.5_specFac", 1.0)];
    // Row 7: specularColorFactor c: f0 = min(0.04 c, 1).
    let row7 = [("M7.1_HDR", 0.0), ("M7.2_HDR", 1.184 * 0.04), ("M7.3_HDR", 5.441 * 0.04), ("M7.5_HDR", 1.0)];
    for (name, f0) in row1.iter().map(|&(n, s)| (n, 0.04 * s)).chain(row7) {
        let c = at(&scene, &frame, centre(bounds_of(&asset, name)));
        assert!((c.x - f0).abs() <= 0.03 * f0 + 0.002, "{name}: {c} vs f0 {f0}");
        assert!((c - Vec3::splat(c.x)).abs().max_element() < 1e-4, "{name}: grey {c}");
    }
    // Row 5: a yellow specular colour reflects no blue.
    let y = at(&scene, &frame, centre(bounds_of(&asset, "M5.5_yellowFac")));
    assert!(y.x > 0.035 && y.z < 0.002, "{y}");
}

#[test]
fn clear_coat_adds_the_coating_to_the_base_as_the_sample_shows() {
    let asset = load_gltf(&data("ClearCoatTest/glTF-Binary/ClearCoatTest.glb"), &LoadOptions::default()).unwrap();
    assert!(asset.warnings.iter().all(|w| !w.contains("KHR_materials_clearcoat")), "{:?}", asset.warnings);
    let (lo, hi) = asset.bounds().unwrap();
    let scene = scene(&asset, lo, hi, 40.0);
    let frame = render(&scene);
    // Simple coating: the coated sample is the base under the coat,
    // base × (1 − Fcc) + coat, with Fcc = F_Schlick(0.04, 1, 1) ≈ 0.04 and the
    // coat's reflection that of the coating-only sample (a black smooth
    // dielectric: ≈ 0.04 under radiance 1).
    let base = at(&scene, &frame, centre(bounds_of(&asset, "Simple_Base")));
    let coated = at(&scene, &frame, centre(bounds_of(&asset, "Simple_Coated")));
    let coating = at(&scene, &frame, centre(bounds_of(&asset, "Simple_Coating")));
    assert!((coating.x - 0.04).abs() < 0.004, "coating only {coating}");
    let expected = base * (1.0 - 0.0402) + coating;
    assert!((coated - expected).abs().max_element() < 0.003, "coated {coated} vs {expected} (base {base})");
    assert!(coated.x > base.x + 0.015, "the coat brightens: {coated} vs {base}");
}

#[test]
fn clear_coat_normal_map_changes_only_the_coat() {
    let asset = load_gltf(&data("ClearCoatTest/glTF-Binary/ClearCoatTest.glb"), &LoadOptions::default()).unwrap();
    let b = bounds_of(&asset, "CoatNorm_Coated");
    let base = bounds_of(&asset, "CoatNorm_Base");
    let (lo, hi) = (base.0.min(b.0), base.1.max(b.1));
    let mut with = scene(&asset, lo, hi, 60.0);
    // A light from the upper left, so a tilted coat normal moves the highlight.
    with.lights.push(chiaro::Light::new(
        chiaro::LightKind::Directional { target: Vec3::ZERO },
        Vec3::ONE,
        3.0,
        Vec3::new(-1.0, 1.0, 2.0),
    ));
    let mut without = with.clone();
    let coated = without.materials.iter().position(|m| m.name == "CoatNorm_Coated").unwrap();
    let p = without.materials[coated].standard.physical.as_mut().expect("physical parameters");
    assert!(p.clearcoat_normal_map.is_some(), "the coat's normal map is loaded");
    p.clearcoat_normal_map = None;
    let (a, z) = (render(&with), render(&without));
    let ids = a.object_id.as_ref().unwrap();
    let (mut changed, mut base_changed) = (0, 0);
    for (i, &id) in ids.iter().enumerate() {
        if id == u32::MAX {
            continue;
        }
        let differs = (a.color[i] - z.color[i]).abs().max_element() > 1e-3;
        match with.materials[with.objects[id as usize].material].name.as_str() {
            "CoatNorm_Coated" => changed += differs as usize,
            "CoatNorm_Base" => base_changed += differs as usize,
            _ => {}
        }
    }
    assert!(changed > 50, "the coat normal map changes the coated sample: {changed} pixels");
    assert_eq!(base_changed, 0);
}

/// A one-triangle glTF (a 2 x 2 quad's half, facing +z) with the material JSON given.
fn triangle_gltf(material: &str, required: &str) -> PathBuf {
    // Positions (-1,-1,0), (1,-1,0), (-1,1,0) as little-endian f32.
    let text = format!(
        concat!(
            "{{\"asset\": {{\"version\": \"2.0\"}}, {}\"buffers\": [{{\"byteLength\": 36, \"uri\": ",
            "\"data:application/octet-stream;base64,AACAvwAAgL8AAAAAAACAPwAAgL8AAAAAAACAvwAAgD8AAAAA\"}}], ",
            "\"bufferViews\": [{{\"buffer\": 0, \"byteLength\": 36}}], \"accessors\": [{{\"bufferView\": 0, ",
            "\"componentType\": 5126, \"count\": 3, \"type\": \"VEC3\", \"min\": [-1, -1, 0], \"max\": [1, 1, 0]}}], ",
            "\"materials\": [{}], ",
            "\"meshes\": [{{\"primitives\": [{{\"attributes\": {{\"POSITION\": 0}}, \"material\": 0}}]}}], ",
            "\"nodes\": [{{\"mesh\": 0}}], \"scenes\": [{{\"nodes\": [0]}}]}}"
        ),
        required, material
    );
    static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("chiaro-physical-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("t.gltf");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn ior_and_sheen_are_read_as_gltf_loader_maps_them() {
    let material = concat!(
        "{\"pbrMetallicRoughness\": {\"baseColorFactor\": [0.2, 0.2, 0.6, 1], \"metallicFactor\": 0, ",
        "\"roughnessFactor\": 0}, \"extensions\": {\"KHR_materials_ior\": {\"ior\": 1.33}, ",
        "\"KHR_materials_sheen\": {\"sheenColorFactor\": [0.9, 0.5, 0.1], \"sheenRoughnessFactor\": 0.5}}}"
    );
    let required = "\"extensionsUsed\": [\"KHR_materials_ior\", \"KHR_materials_sheen\"], \
                    \"extensionsRequired\": [\"KHR_materials_ior\", \"KHR_materials_sheen\"], ";
    let path = triangle_gltf(material, required);
    let asset = load_gltf(&path, &LoadOptions::default()).unwrap();
    let p = asset.materials[0].standard.physical.as_ref().expect("physical parameters");
    assert!((p.ior - 1.33).abs() < 1e-6);
    assert_eq!((p.sheen_color, p.sheen_roughness), (Vec3::new(0.9, 0.5, 0.1), 0.5));
    assert_eq!(p.specular_intensity, 1.0);

    // Rendered head-on under radiance 1 (irradiance π), roughness 0.045:
    // - ior 1.33: f0 = ((1.33 − 1)/2.33)² = 0.02006 in place of 0.04, so the
    //   reflection f0 × dfg.x (dfg ≈ (1, 0)) drops by 0.0199 and the diffuse,
    //   0.2 × (1 − f0), gains 0.2 × 0.0199: net 0.0159 in red;
    // - sheen: + colour × IBLSheenBRDF, the base × (1 − 0.9 IBLSheenBRDF), with
    //   IBLSheenBRDF(dot 1, r) = exp(a + b), a = −1.9362 + 1.0678 r + 0.4573 r² − 0.8469/(r + 0.1),
    //   b = −0.6014 + 0.5538 r − 0.4670 r² − 0.1255/(r + 0.1).
    let (lo, hi) = (Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.0));
    let mut s = scene(&asset, lo, hi, 32.0);
    let probe = Vec3::new(-0.5, -0.5, 0.0);
    let with = at(&s, &render(&s), probe);
    s.materials[0].standard.physical.as_mut().unwrap().sheen_color = Vec3::ZERO;
    let no_sheen = at(&s, &render(&s), probe);
    s.materials[0].standard.physical = None;
    let standard = at(&s, &render(&s), probe);
    let r = 0.5f64;
    let a = -1.9362 + 1.0678 * r + 0.4573 * r * r - 0.8469 / (r + 0.1);
    let b = -0.6014 + 0.5538 * r - 0.4670 * r * r - 0.1255 / (r + 0.1);
    let albedo = (a + b).exp() as f32;
    let expected = no_sheen * (1.0 - 0.9 * albedo) + Vec3::new(0.9, 0.5, 0.1) * albedo;
    assert!((with - expected).abs().max_element() < 1e-4, "{with} vs {expected}");
    assert!(with.x > no_sheen.x + 0.02, "the sheen shows: {with} vs {no_sheen}");
    let drop = (standard - no_sheen).x;
    assert!((drop - 0.0159).abs() < 0.0015, "ior 1.33 vs 1.5: {standard} vs {no_sheen}");
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();

    // GLTFLoader's defaults: sheenRoughness 0 when the file gives none (the
    // shader floors it at 1e-4); ior = 0 clamps to 1 (f0 = 0), as three.js's setter.
    let material = "{\"extensions\": {\"KHR_materials_ior\": {\"ior\": 0}, \
                    \"KHR_materials_sheen\": {\"sheenColorFactor\": [1, 1, 1]}}}";
    let path = triangle_gltf(material, "");
    let asset = load_gltf(&path, &LoadOptions::default()).unwrap();
    let p = asset.materials[0].standard.physical.as_ref().unwrap();
    assert_eq!((p.sheen_roughness, p.ior), (0.0, 1.0));
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}

#[test]
fn a_bad_texture_index_in_an_extension_is_named() {
    let material = "{\"extensions\": {\"KHR_materials_clearcoat\": {\"clearcoatFactor\": 1, \
                    \"clearcoatTexture\": {\"index\": 7}}}}";
    let path = triangle_gltf(material, "");
    let Err(e) = load_gltf(&path, &LoadOptions::default()) else { panic!("accepted a missing texture") };
    let shown = e.to_string();
    assert!(shown.contains("KHR_materials_clearcoat.clearcoatTexture.index") && shown.contains("got 7"), "{shown}");
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}

#[test]
fn iridescence_tints_the_reflection_by_film_thickness() {
    // A black smooth dielectric with a 1.3 film, head-on under radiance 1: the
    // reflection is the film's Fresnel at cos θ = 1 (Schlick_to_F0 is the
    // identity there, dfg ≈ (1, 0)): r187's evalIridescence gives
    // (0.00748, 0.03902, 0.01624) at 400 nm and (0.04886, 0.02729, 0.00489) at
    // 250 nm (tests/data/r187_standard.mjs in the chiaro crate).
    for (thickness, want) in
        [(400.0, Vec3::new(0.00748, 0.03902, 0.01624)), (250.0, Vec3::new(0.04886, 0.02729, 0.00489))]
    {
        let material = format!(
            "{{\"pbrMetallicRoughness\": {{\"baseColorFactor\": [0, 0, 0, 1], \"metallicFactor\": 0, \
             \"roughnessFactor\": 0}}, \"extensions\": {{\"KHR_materials_iridescence\": \
             {{\"iridescenceFactor\": 1, \"iridescenceThicknessMaximum\": {thickness}}}}}}}"
        );
        let path = triangle_gltf(
            &material,
            "\"extensionsRequired\": [\"KHR_materials_iridescence\"], \"extensionsUsed\": [\"KHR_materials_iridescence\"], ",
        );
        let asset = load_gltf(&path, &LoadOptions::default()).unwrap();
        let p = asset.materials[0].standard.physical.as_ref().unwrap();
        assert_eq!((p.iridescence, p.iridescence_ior, p.iridescence_thickness_maximum), (1.0, 1.3, thickness));
        let s = scene(&asset, Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.0), 32.0);
        let got = at(&s, &render(&s), Vec3::new(-0.5, -0.5, 0.0));
        assert!((got - want).abs().max_element() < 1.5e-3, "{thickness} nm: {got} vs {want}");
        std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
    }
}

#[test]
fn anisotropy_is_read_as_gltf_loader_maps_it() {
    let material = "{\"extensions\": {\"KHR_materials_anisotropy\": {\"anisotropyStrength\": 0.6, \
                    \"anisotropyRotation\": 1.25}}}";
    let path = triangle_gltf(material, "\"extensionsUsed\": [\"KHR_materials_anisotropy\"], ");
    let asset = load_gltf(&path, &LoadOptions::default()).unwrap();
    assert!(asset.warnings.is_empty(), "{:?}", asset.warnings);
    let p = asset.materials[0].standard.physical.as_ref().unwrap();
    assert_eq!((p.anisotropy, p.anisotropy_rotation), (0.6, 1.25));
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}

#[test]
fn transmission_and_volume_are_read_as_gltf_loader_maps_them() {
    let material = "{\"pbrMetallicRoughness\": {\"metallicFactor\": 0}, \"extensions\": {\
                    \"KHR_materials_transmission\": {\"transmissionFactor\": 0.75}, \
                    \"KHR_materials_volume\": {\"thicknessFactor\": 0.5, \"attenuationDistance\": 2.5, \
                    \"attenuationColor\": [0.9, 0.5, 0.25]}}}";
    let used = "\"extensionsUsed\": [\"KHR_materials_transmission\", \"KHR_materials_volume\"], \
                \"extensionsRequired\": [\"KHR_materials_transmission\", \"KHR_materials_volume\"], ";
    let path = triangle_gltf(material, used);
    let asset = load_gltf(&path, &LoadOptions::default()).unwrap();
    assert!(asset.warnings.is_empty(), "{:?}", asset.warnings);
    let p = asset.materials[0].standard.physical.as_ref().expect("physical parameters");
    assert_eq!((p.transmission, p.thickness, p.attenuation_distance), (0.75, 0.5, 2.5));
    assert_eq!(p.attenuation_color, Vec3::new(0.9, 0.5, 0.25));
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
    // GLTFLoader: `attenuationDistance || Infinity`, thickness 0 and white by default.
    let material = "{\"extensions\": {\"KHR_materials_transmission\": {}, \
                    \"KHR_materials_volume\": {\"attenuationDistance\": 0}}}";
    let path = triangle_gltf(material, "");
    let asset = load_gltf(&path, &LoadOptions::default()).unwrap();
    let p = asset.materials[0].standard.physical.as_ref().unwrap();
    assert_eq!((p.transmission, p.thickness, p.attenuation_color), (0.0, 0.0, Vec3::ONE));
    assert!(p.attenuation_distance.is_infinite());
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
    // A bad value is named with its place.
    let material = "{\"extensions\": {\"KHR_materials_volume\": {\"attenuationColor\": [1, 2]}}}";
    let path = triangle_gltf(material, "");
    let Err(e) = load_gltf(&path, &LoadOptions::default()) else { panic!("accepted a two-number colour") };
    assert!(e.to_string().contains("KHR_materials_volume.attenuationColor"), "{e}");
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
}

/// Pixels of the objects whose material is named `name`, away from their
/// outlines (all four neighbours are the same object).
fn interior_of(scene: &Scene, frame: &chiaro::Frame, name: &str) -> Vec<usize> {
    let ids = frame.object_id.as_ref().unwrap();
    let w = frame.width as usize;
    let of = |i: usize| {
        let id = ids[i];
        id != u32::MAX && scene.materials[scene.objects[id as usize].material].name == name
    };
    (w + 1..ids.len() - w - 1).filter(|&i| of(i) && of(i - 1) && of(i + 1) && of(i - w) && of(i + w)).collect()
}

/// Pearson correlation of the green channel of two frames over `pixels`.
fn correlation(a: &chiaro::Frame, b: &chiaro::Frame, pixels: &[usize]) -> f64 {
    let n = pixels.len() as f64;
    let (ma, mb) =
        pixels.iter().fold((0.0, 0.0), |(x, y), &i| (x + a.color[i].y as f64 / n, y + b.color[i].y as f64 / n));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for &i in pixels {
        let (x, y) = (a.color[i].y as f64 - ma, b.color[i].y as f64 - mb);
        sab += x * y;
        saa += x * x;
        sbb += y * y;
    }
    sab / (saa * sbb).sqrt().max(1e-30)
}

/// Mean absolute difference of horizontally adjacent pixels (green) over
/// `pixels`, relative to their mean: how much fine detail shows.
fn detail(f: &chiaro::Frame, pixels: &[usize]) -> f64 {
    let (mut d, mut m) = (0.0, 0.0);
    for &i in pixels {
        d += (f.color[i + 1].y - f.color[i].y).abs() as f64;
        m += f.color[i].y as f64;
    }
    d / m.max(1e-30)
}

#[test]
fn transmission_test_spheres_show_the_backdrop_as_the_sample_shows() {
    // TransmissionTest (Adobe, CC0): spheres with transmission 1 in front of a
    // patterned cloth backdrop; columns add a transmission texture, opacity
    // masks; rows smooth, rough and metallic. Its screenshot shows the cloth
    // through the smooth spheres tinted by their colour, blurred through the
    // rough ones, and the metallic ones mirror-like, without the cloth.
    let asset = load_gltf(&data("TransmissionTest/glTF-Binary/TransmissionTest.glb"), &LoadOptions::default()).unwrap();
    assert!(asset.warnings.iter().all(|w| !w.contains("KHR_materials_transmission")), "{:?}", asset.warnings);
    let named = |n: &str| asset.materials.iter().find(|m| m.name == n).unwrap().standard.physical.as_deref().unwrap();
    assert_eq!(named("YellowTrans").transmission, 1.0);
    assert!(named("RedTransTexture").transmission_map.is_some(), "the transmission texture is loaded");
    let (lo, hi) = asset.bounds().unwrap();
    let scene = scene(&asset, lo, hi, 200.0 / (hi.x - lo.x));
    let frame = render(&scene);
    // The same view without the transmissive objects: what is behind them.
    let mut behind = scene.clone();
    for o in &mut behind.objects {
        o.visible = !behind.materials[o.material].is_transmissive();
    }
    let back = render(&behind);
    let smooth = interior_of(&scene, &frame, "YellowTrans");
    let rough = interior_of(&scene, &frame, "YellowTransRough");
    let metal = interior_of(&scene, &frame, "YellowTransMetal");
    assert!(
        smooth.len() > 100 && rough.len() > 100 && metal.len() > 100,
        "{} {} {}",
        smooth.len(),
        rough.len(),
        metal.len()
    );
    let (c_smooth, c_rough) = (correlation(&frame, &back, &smooth), correlation(&frame, &back, &rough));
    let (d_smooth, d_rough) = (detail(&frame, &smooth), detail(&frame, &rough));
    let d_behind = detail(&back, &smooth);
    // Smooth: the cloth's pattern shows through, with its fine detail.
    assert!(c_smooth > 0.8, "smooth sphere vs backdrop: correlation {c_smooth}");
    assert!(d_smooth > 0.5 * d_behind, "smooth keeps the detail: {d_smooth} vs {d_behind}");
    // Rough: blurred, much less fine detail.
    assert!(d_rough < 0.6 * d_smooth && c_rough < c_smooth - 0.3, "rough blurs: {d_rough} vs {d_smooth}");
    // Yellow tint: a yellow sphere passes red and green, little blue.
    let mean = |f: &chiaro::Frame, px: &[usize]| px.iter().map(|&i| f.color[i]).sum::<Vec3>() / px.len() as f32;
    let (t, b) = (mean(&frame, &smooth), mean(&back, &smooth));
    assert!(t.z < 0.3 * b.z && t.y > 0.6 * b.y, "yellow tint: {t} over {b}");
    // Metallic: no transmitted diffuse; the cloth does not show.
    let c_metal = correlation(&frame, &back, &metal);
    assert!(c_metal < c_smooth - 0.2, "metal hides the backdrop: correlation {c_metal}");
    // The backdrop itself (opaque) is untouched by the transmissive objects.
    let cloth = interior_of(&scene, &frame, "Cloth Backdrop");
    assert!(cloth.len() > 1000 && cloth.iter().all(|&i| frame.color[i] == back.color[i]));
}
