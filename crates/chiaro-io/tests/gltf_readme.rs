//! Khronos sample models checked against what their READMEs say a correct
//! renderer shows (sampling passes at known places, never a golden image), and
//! small generated glTF files for TEXCOORD_1 and the file's own TANGENT.
//! Models: tests/data/gltf (with their licences).

use std::path::{Path, PathBuf};

use chiaro::scene::{Light, LightKind, Scene, Transform};
use chiaro::{Camera, Frame, PassSet, Projection};
use chiaro_io::gltf::{Asset, LoadOptions, load_gltf};
use glam::{Vec2, Vec3};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gltf").join(rel)
}

fn tmp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chiaro-gltf-readme-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A front orthographic camera (looking down -z) over [left, right] x [bottom, top].
fn ortho_front(left: f32, right: f32, bottom: f32, top: f32) -> Camera {
    Camera {
        projection: Projection::Orthographic { left, right, top, bottom },
        near: 0.1,
        far: 20.0,
        position: Vec3::new(0.0, 0.0, 5.0),
        look_at: Vec3::ZERO,
        up: Vec3::Y,
    }
}

fn render_asset(asset: &Asset, camera: Camera, width: u32, height: u32, passes: PassSet) -> (Scene, Frame) {
    let mut scene = Scene { camera, ..Scene::default() };
    scene.renderer.width = width;
    scene.renderer.height = height;
    asset.add_to_scene(&mut scene, "asset", Transform::default(), None);
    let frame =
        chiaro::Renderer::builder().threads(0).build().and_then(|r| r.render(&scene, &scene.camera, passes)).unwrap();
    (scene, frame)
}

fn angle_deg(a: Vec3, b: Vec3) -> f32 {
    a.normalize().dot(b.normalize()).clamp(-1.0, 1.0).acos().to_degrees()
}

// ---------------------------------------------------------------------------
// NormalTangentTest: "All of the test blocks show similar reflections": each
// normal-mapped cell (right of a pair) shades like the real-geometry cell on
// its left. The model is 3 columns x 5 rows of pairs; cells are 0.3 wide, the
// pair's right cell 0.32 to the right of its left one, pairs 0.8 apart in x
// and 0.4 in y, the top-left cell centred at (-0.96, 0.8).

/// Pixels per model unit of the NormalTangentTest render.
const NTT_SCALE: f32 = 200.0;
const NTT_LEFT: f32 = -1.2;
const NTT_TOP: f32 = 1.0;

/// Per pair: mean angle (degrees) between the normal-pass normals of the
/// geometry cell and the normal-mapped cell at matching points of the bump,
/// and how many points were compared.
fn normal_tangent_pairs(flip_green: bool) -> Vec<(f32, usize)> {
    let mut asset = load_gltf(&data("NormalTangentTest/NormalTangentTest.glb"), &LoadOptions::default()).unwrap();
    assert_eq!(asset.parts.len(), 1);
    if flip_green {
        let m = &mut asset.materials[asset.parts[0].material];
        m.normal_scale.y = -m.normal_scale.y;
    }
    let (w, h) = (480, 450);
    let camera = ortho_front(NTT_LEFT, NTT_LEFT + w as f32 / NTT_SCALE, NTT_TOP - h as f32 / NTT_SCALE, NTT_TOP);
    let (_, frame) = render_asset(&asset, camera, w, h, PassSet { normal: true, ..PassSet::default() });
    let normals = frame.normal.unwrap();
    let at = |x: i32, y: i32| normals[y as usize * w as usize + x as usize];
    let mut out = Vec::new();
    for row in 0..5 {
        for col in 0..3 {
            let centre = Vec2::new(-0.96 + 0.8 * col as f32, 0.8 - 0.4 * row as f32);
            let cx = ((centre.x - NTT_LEFT) * NTT_SCALE).floor() as i32;
            let cy = ((NTT_TOP - centre.y) * NTT_SCALE).floor() as i32;
            let shift = (0.32 * NTT_SCALE).round() as i32;
            let (mut sum, mut n) = (0.0, 0);
            // A 13 x 13 grid over the middle 0.24 x 0.24 of the cell.
            let step = (0.02 * NTT_SCALE).round() as i32;
            for dy in (-6..=6).map(|k| k * step) {
                for dx in (-6..=6).map(|k| k * step) {
                    let geometry = at(cx + dx, cy + dy);
                    let mapped = at(cx + shift + dx, cy + dy);
                    assert!(geometry.is_finite() && mapped.is_finite(), "pair {row},{col}: a sample missed its cell");
                    // Only points on the bump: on the flat border every renderer agrees.
                    if angle_deg(geometry, Vec3::Z) > 8.0 {
                        sum += angle_deg(geometry, mapped);
                        n += 1;
                    }
                }
            }
            assert!(n > 30, "pair {row},{col}: only {n} points on the bump");
            out.push((sum / n as f32, n));
        }
    }
    out
}

#[test]
fn normal_tangent_test_mapped_cells_match_their_geometry_twins() {
    let pairs = normal_tangent_pairs(false);
    let mean = pairs.iter().map(|p| p.0).sum::<f32>() / pairs.len() as f32;
    let worst = pairs.iter().map(|p| p.0).fold(0.0, f32::max);
    println!("NormalTangentTest: mean {mean:.2} deg, worst pair {worst:.2} deg over {:?}", pairs);
    assert!(worst < 4.0, "a normal-mapped cell differs from its geometry twin: {pairs:?}");

    // The README's failure: a flipped green channel. The same comparison must fail.
    let flipped = normal_tangent_pairs(true);
    let flipped_mean = flipped.iter().map(|p| p.0).sum::<f32>() / flipped.len() as f32;
    let best = flipped.iter().map(|p| p.0).fold(f32::MAX, f32::min);
    println!("NormalTangentTest, normal_scale.y flipped: mean {flipped_mean:.2} deg, best pair {best:.2} deg");
    assert!(best > 10.0, "flipping normal_scale.y must break every pair: {flipped:?}");
}

// ---------------------------------------------------------------------------
// OrientationTest: "if each colored arrow points directly at a target of the
// same color, the test passes". The targets' placement is baked into their
// vertices; the arrows are placed by node rotations (quaternions and matrices).

/// What a ray from `from` along `dir` sees first: the object id at the centre
/// of a tiny orthographic view.
fn first_hit(asset: &Asset, from: Vec3, dir: Vec3, up: Vec3) -> u32 {
    let camera = Camera {
        projection: Projection::Orthographic { left: -0.02, right: 0.02, top: 0.02, bottom: -0.02 },
        near: 1e-4,
        far: 20.0,
        position: from,
        look_at: from + dir,
        up,
    };
    let (_, frame) = render_asset(asset, camera, 5, 5, PassSet { object_id: true, ..PassSet::default() });
    frame.object_id.unwrap()[2 * 5 + 2]
}

#[test]
fn orientation_test_arrows_point_at_their_targets() {
    let a = load_gltf(&data("OrientationTest/OrientationTest.glb"), &LoadOptions::default()).unwrap();
    let cube = a.parts.iter().find(|p| p.name.contains("BaseCube")).expect("base cube");
    let half = cube.mesh.positions.iter().fold(0.0f32, |m, p| m.max(p.abs().max_element()));
    let arrows: Vec<usize> = (0..a.parts.len()).filter(|&i| a.parts[i].name.contains("Arrow")).collect();
    assert_eq!(arrows.len(), 6, "six arrows (X, Y, Z by quaternion and by matrix)");
    for &i in &arrows {
        let arrow = &a.parts[i];
        let n = arrow.mesh.positions.len() as f32;
        let mean = arrow.mesh.positions.iter().copied().sum::<Vec3>() / n;
        // The arrow's node sits at the centre of one cube face.
        let axis = (0..3).max_by(|&x, &y| mean[x].abs().total_cmp(&mean[y].abs())).unwrap();
        let mut face = Vec3::ZERO;
        face[axis] = mean[axis].signum();
        let origin = face * half;
        let tip = arrow.mesh.positions.iter().copied().max_by(|p, q| p.distance(origin).total_cmp(&q.distance(origin)));
        let tip = tip.unwrap();
        // In the face plane; the shafts are half sunk into the cube, so rays
        // start a little above the face to clear it.
        let along = tip - origin;
        let dir = (along - face * along.dot(face)).normalize();
        let lift = face * 0.15;
        let hit = first_hit(&a, tip + lift + dir * 1e-3, dir, face);
        let hit_part = a.parts.get(hit as usize).map(|p| (p.name.as_str(), p.material));
        assert!(
            matches!(hit_part, Some((name, m)) if name.contains("Target") && m == arrow.material),
            "{} points at {hit_part:?}, not its same-coloured target",
            arrow.name
        );
        // Discriminative: the arrow turned the other way about the face normal
        // (a transposed rotation) misses its target. Its unrotated direction is
        // the in-face axis nearest to it.
        let mut rest = Vec3::ZERO;
        let k = (0..3).filter(|&k| k != axis).max_by(|&x, &y| dir[x].abs().total_cmp(&dir[y].abs())).unwrap();
        rest[k] = dir[k].signum();
        let wrong = (2.0 * dir.dot(rest) * rest - dir).normalize();
        assert!(angle_deg(wrong, dir) > 5.0, "{}: the arrow is not rotated at all", arrow.name);
        let wrong_tip = origin + wrong * tip.distance(origin);
        let miss = first_hit(&a, wrong_tip + lift + wrong * 1e-3, wrong, face);
        let miss_part = a.parts.get(miss as usize);
        assert!(
            !miss_part.is_some_and(|p| p.name.contains("Target") && p.material == arrow.material),
            "{}: the check cannot tell a transposed rotation",
            arrow.name
        );
    }
}

// ---------------------------------------------------------------------------
// TextureTransformTest, bottom row: "The green marker indicates the correct
// rotation. The yellow marker indicates the rotation was not applied. The red
// marker indicates the rotation was applied in the opposite direction"; for
// scale "the green marker indicates the correct scale; the yellow marker
// indicates the scale was not applied"; for all three "the arrow should point
// to the green marker". Checked as: of its quad's markers, the green one is
// the nearest to the rendered arrow, and close to it.

#[test]
fn texture_transform_test_rotation_and_scale_arrows_point_to_green_markers() {
    let a = load_gltf(&data("TextureTransformTest/TextureTransformTest.gltf"), &LoadOptions::default()).unwrap();
    let scale = 100.0;
    let (left, top) = (-1.7, 1.2);
    let (w, h) = (340u32, 240u32);
    let camera = ortho_front(left, left + w as f32 / scale, top - h as f32 / scale, top);
    let passes = PassSet { object_id: true, albedo: true, ..PassSet::default() };
    let (scene, frame) = render_asset(&a, camera, w, h, passes);
    let ids = frame.object_id.unwrap();
    let albedo = frame.albedo.unwrap();
    let world = |i: usize| {
        Vec2::new(left + ((i % w as usize) as f32 + 0.5) / scale, top - ((i / w as usize) as f32 + 0.5) / scale)
    };
    let object_named = |name: &str| -> Vec<u32> {
        scene.objects.iter().enumerate().filter(|(_, o)| o.name.ends_with(name)).map(|(i, _)| i as u32).collect()
    };
    // The markers' rendered centroids, each given to its quad by x.
    let centroid = |id: u32| {
        let pts: Vec<Vec2> = (0..ids.len()).filter(|&i| ids[i] == id).map(world).collect();
        assert!(!pts.is_empty(), "marker {id} not drawn");
        pts.iter().copied().sum::<Vec2>() / pts.len() as f32
    };
    for (quad, quad_x, markers) in [
        ("Rotation", -1.1f32, &["Correct Marker", "Not Supported Marker", "Error Marker"][..]),
        ("Scale", 0.0, &["Correct Marker", "Not Supported Marker"][..]),
        ("All", 1.1, &["Correct Marker"][..]),
    ] {
        let quad_id = object_named(&format!("/{quad}"))[0];
        // The arrow: dark texels of the quad (the texture is a black arrow on white).
        let arrow: Vec<Vec2> =
            (0..ids.len()).filter(|&i| ids[i] == quad_id && albedo[i].max_element() < 0.1).map(world).collect();
        assert!(arrow.len() > 100, "{quad}: no arrow drawn");
        let distance_to_arrow = |p: Vec2| arrow.iter().map(|q| q.distance(p)).fold(f32::MAX, f32::min);
        let mut found = Vec::new();
        for &marker in markers {
            let c = object_named(&format!("/{marker}"))
                .into_iter()
                .map(centroid)
                .min_by(|p, q| (p.x - quad_x).abs().total_cmp(&(q.x - quad_x).abs()))
                .unwrap();
            assert!((c.x - quad_x).abs() < 0.7, "{quad}: no {marker} beside it");
            found.push((marker, distance_to_arrow(c)));
        }
        println!("{quad}: marker distances to the arrow {found:?}");
        let nearest = found.iter().min_by(|p, q| p.1.total_cmp(&q.1)).unwrap();
        assert_eq!(nearest.0, "Correct Marker", "{quad}: the arrow points to the wrong marker: {found:?}");
        assert!(found[0].1 < 0.2, "{quad}: the arrow stops short of the green marker: {found:?}");
    }
}

// ---------------------------------------------------------------------------
// Generated files: one 2x2 quad facing +z, written as .gltf + .bin + PNGs.

struct Quad<'a> {
    /// glTF uvs (top-left origin) of the corners (-1,-1), (1,-1), (1,1), (-1,1).
    uv0: [[f32; 2]; 4],
    uv1: Option<[[f32; 2]; 4]>,
    tangent: Option<[f32; 4]>,
    /// The material's JSON (images 0.. are `images`, one texture each).
    material: &'a str,
    /// Extra node fields, e.g. `"scale":[-1,1,1],`.
    node: &'a str,
    images: &'a [(u32, u32, Vec<u8>)],
}

fn write_quad(dir: &Path, name: &str, q: &Quad) -> PathBuf {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut attributes = Vec::new();
    let mut push = |bin: &mut Vec<u8>, floats: &[f32], ty: &str, count: usize, attr: Option<&str>| {
        let at = bin.len();
        bin.extend(floats.iter().flat_map(|v| v.to_le_bytes()));
        views.push(format!(r#"{{"buffer":0,"byteOffset":{at},"byteLength":{}}}"#, floats.len() * 4));
        let index = accessors.len();
        let bounds = if ty == "VEC3" && attr == Some("POSITION") { r#","min":[-1,-1,0],"max":[1,1,0]"# } else { "" };
        accessors
            .push(format!(r#"{{"bufferView":{index},"componentType":5126,"count":{count},"type":"{ty}"{bounds}}}"#));
        if let Some(a) = attr {
            attributes.push(format!(r#""{a}":{index}"#));
        }
    };
    let positions = [-1.0, -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 1.0, 0.0, -1.0, 1.0, 0.0];
    push(&mut bin, &positions, "VEC3", 4, Some("POSITION"));
    push(&mut bin, &[0.0, 0.0, 1.0].repeat(4), "VEC3", 4, Some("NORMAL"));
    push(&mut bin, q.uv0.as_flattened(), "VEC2", 4, Some("TEXCOORD_0"));
    if let Some(uv1) = &q.uv1 {
        push(&mut bin, uv1.as_flattened(), "VEC2", 4, Some("TEXCOORD_1"));
    }
    if let Some(t) = q.tangent {
        push(&mut bin, &t.repeat(4), "VEC4", 4, Some("TANGENT"));
    }
    let at = bin.len();
    bin.extend([0u16, 1, 2, 0, 2, 3].iter().flat_map(|v| v.to_le_bytes()));
    views.push(format!(r#"{{"buffer":0,"byteOffset":{at},"byteLength":12}}"#));
    let indices = accessors.len();
    accessors.push(format!(r#"{{"bufferView":{indices},"componentType":5123,"count":6,"type":"SCALAR"}}"#));
    std::fs::write(dir.join(format!("{name}.bin")), &bin).unwrap();
    let mut images = Vec::new();
    let mut textures = Vec::new();
    for (i, (w, h, rgb)) in q.images.iter().enumerate() {
        let file = format!("{name}_{i}.png");
        chiaro_io::image::write_png_rgb8(&dir.join(&file), *w, *h, rgb).unwrap();
        images.push(format!(r#"{{"uri":"{file}"}}"#));
        textures.push(format!(r#"{{"source":{i},"sampler":0}}"#));
    }
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},
        "buffers":[{{"uri":"{name}.bin","byteLength":{}}}],
        "bufferViews":[{}],"accessors":[{}],
        "samplers":[{{"magFilter":9728,"minFilter":9728}}],
        "images":[{}],"textures":[{}],
        "materials":[{}],
        "meshes":[{{"primitives":[{{"attributes":{{{}}},"indices":{indices},"material":0}}]}}],
        "nodes":[{{{}"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0}}"#,
        bin.len(),
        views.join(","),
        accessors.join(","),
        images.join(","),
        textures.join(","),
        q.material,
        attributes.join(","),
        q.node,
    );
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, json).unwrap();
    path
}

/// Renders a generated quad head-on at 16x16 with the given passes.
fn render_quad(path: &Path, passes: PassSet, ambient: bool) -> (Asset, Frame) {
    let a = load_gltf(path, &LoadOptions::default()).unwrap();
    let mut scene = Scene { camera: ortho_front(-1.0, 1.0, -1.0, 1.0), ..Scene::default() };
    scene.renderer.width = 16;
    scene.renderer.height = 16;
    if ambient {
        scene.lights.push(Light::new(LightKind::Ambient, Vec3::ONE, 1.0, Vec3::ZERO));
    }
    a.add_to_scene(&mut scene, "quad", Transform::default(), None);
    let frame =
        chiaro::Renderer::builder().threads(0).build().and_then(|r| r.render(&scene, &scene.camera, passes)).unwrap();
    (a, frame)
}

/// The uvs of a quad whose texture appears upright and unmirrored from the front.
const UPRIGHT: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
/// The same turned 90 degrees: the image's right (+u) is world +y, its top world -x.
const TURNED: [[f32; 2]; 4] = [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]];

#[test]
fn occlusion_texture_reads_texcoord_1() {
    let dir = tmp_dir("texcoord1");
    // Occlusion: black on the left half of the image, white on the right.
    let ao = (2, 1, vec![0, 0, 0, 255, 255, 255]);
    let mirrored: [[f32; 2]; 4] = [[1.0, 1.0], [0.0, 1.0], [0.0, 0.0], [1.0, 0.0]];
    let material = |set: u32| {
        format!(
            r#"{{"pbrMetallicRoughness":{{"metallicFactor":0,"roughnessFactor":1}},"occlusionTexture":{{"index":0,"texCoord":{set}}}}}"#
        )
    };
    let mut brightness = Vec::new();
    for set in [1u32, 0] {
        let m = material(set);
        let q = Quad {
            uv0: UPRIGHT,
            uv1: Some(mirrored),
            tangent: None,
            material: &m,
            node: "",
            images: std::slice::from_ref(&ao),
        };
        let path = write_quad(&dir, &format!("ao{set}"), &q);
        let (asset, frame) = render_quad(&path, PassSet::default(), true);
        assert_eq!(asset.materials[0].standard.ao_map.as_ref().unwrap().channel, set);
        assert!(asset.warnings.iter().all(|w| !w.contains("TEXCOORD")), "{:?}", asset.warnings);
        // Left and right quarters of the middle row (ambient light only: all AO).
        let left = frame.color[8 * 16 + 3].x;
        let right = frame.color[8 * 16 + 12].x;
        brightness.push((left, right));
    }
    println!("occlusion (left, right): texCoord 1 {:?}, texCoord 0 {:?}", brightness[0], brightness[1]);
    let ((l1, r1), (l0, r0)) = (brightness[0], brightness[1]);
    // TEXCOORD_1 mirrors u: the occluded (black) half is on the right.
    assert!(l1 > 0.2 && r1 < 0.01, "texCoord 1: {l1} {r1}");
    // The control through TEXCOORD_0 shows the opposite.
    assert!(r0 > 0.2 && l0 < 0.01, "texCoord 0: {l0} {r0}");
    // KHR_texture_transform on an occlusion texture: an offset of half the image (it repeats)
    // swaps the halves on TEXCOORD_0, and its texCoord 1 picks the mirrored set back.
    for (transform, black_on_right) in [(r#"{"offset":[0.5,0]}"#, true), (r#"{"offset":[0.5,0],"texCoord":1}"#, false)]
    {
        let m = format!(
            r#"{{"pbrMetallicRoughness":{{"metallicFactor":0,"roughnessFactor":1}},"occlusionTexture":{{"index":0,"extensions":{{"KHR_texture_transform":{transform}}}}}}}"#
        );
        let q = Quad {
            uv0: UPRIGHT,
            uv1: Some(mirrored),
            tangent: None,
            material: &m,
            node: "",
            images: std::slice::from_ref(&ao),
        };
        let path = write_quad(&dir, "ao_transform", &q);
        let (_, frame) = render_quad(&path, PassSet::default(), true);
        let (left, right) = (frame.color[8 * 16 + 3].x, frame.color[8 * 16 + 12].x);
        let (dark, lit) = if black_on_right { (right, left) } else { (left, right) };
        assert!(lit > 0.2 && dark < 0.01, "{transform}: left {left}, right {right}");
    }
}

/// A 16x16 texture whose texel (column i, row j from the top) is (16i + 8, 16j + 8, 0):
/// red tells u, green v, to the texel.
fn uv_texture() -> (u32, u32, Vec<u8>) {
    (16, 16, (0..16u8).flat_map(|j| (0..16u8).flat_map(move |i| [16 * i + 8, 16 * j + 8, 0])).collect())
}

/// The texel a nearest lookup at glTF uv (u, v) reads from [`uv_texture`], as linear colour.
fn uv_texel(u: f32, v: f32) -> Vec3 {
    let (i, j) = ((u * 16.0).floor().clamp(0.0, 15.0), (v * 16.0).floor().clamp(0.0, 15.0));
    let c = |k: f32| chiaro::color::srgb_to_linear((16.0 * k + 8.0) / 255.0);
    Vec3::new(c(i), c(j), 0.0)
}

/// glTF uv of [`UPRIGHT`] and [`TURNED`] at world (x, y) on the quad.
fn upright_uv(x: f32, y: f32) -> (f32, f32) {
    ((x + 1.0) / 2.0, (1.0 - y) / 2.0)
}
fn turned_uv(x: f32, y: f32) -> (f32, f32) {
    ((y + 1.0) / 2.0, (x + 1.0) / 2.0)
}

/// World (x, y) of pixel p's centre in [`render_quad`]'s 16x16 view of [-1, 1]².
fn pixel_world(p: usize) -> (f32, f32) {
    (-1.0 + ((p % 16) as f32 + 0.5) / 8.0, 1.0 - ((p / 16) as f32 + 0.5) / 8.0)
}

#[test]
fn every_map_reads_its_texcoord_set() {
    let dir = tmp_dir("texcoord-all");
    let uv_image = uv_texture();
    // (case, material JSON, which pass holds the map's colour, the uvs it should read).
    let unlit = r#""extensions":{"KHR_materials_unlit":{}}"#;
    type UvOf = fn(f32, f32) -> (f32, f32);
    let cases: Vec<(&str, String, &str, UvOf)> = vec![
        // Unlit: the packet shader's material kind (maps on set 1 go through the scalar shader).
        ("base colour, set 1", format!(r#"{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0,"texCoord":1}}}},{unlit}}}"#), "albedo", turned_uv),
        ("base colour, set 0", format!(r#"{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}}}},{unlit}}}"#), "albedo", upright_uv),
        // KHR_texture_transform's texCoord overrides the texture info's.
        (
            "base colour, transform texCoord 1",
            r#"{"pbrMetallicRoughness":{"baseColorTexture":{"index":0,"texCoord":0,"extensions":{"KHR_texture_transform":{"texCoord":1}}}}}"#.to_string(),
            "albedo",
            turned_uv,
        ),
        // Standard material, black base, no lights: the colour is the emissive map.
        (
            "emissive, set 1",
            r#"{"pbrMetallicRoughness":{"baseColorFactor":[0,0,0,1],"metallicFactor":0},"emissiveFactor":[1,1,1],"emissiveTexture":{"index":0,"texCoord":1}}"#.to_string(),
            "color",
            turned_uv,
        ),
    ];
    for (case, material, pass, expected_uv) in cases {
        let q = Quad {
            uv0: UPRIGHT,
            uv1: Some(TURNED),
            tangent: None,
            material: &material,
            node: "",
            images: std::slice::from_ref(&uv_image),
        };
        let path = write_quad(&dir, &case.replace([' ', ','], "_"), &q);
        let (asset, frame) = render_quad(&path, PassSet { albedo: true, ..PassSet::default() }, false);
        assert!(asset.warnings.is_empty(), "{case}: {:?}", asset.warnings);
        let image = if pass == "albedo" { frame.albedo.unwrap() } else { frame.color.clone() };
        let mut worst = 0.0f32;
        for (p, got) in image.iter().enumerate() {
            let (x, y) = pixel_world(p);
            let (u, v) = expected_uv(x, y);
            worst = worst.max((*got - uv_texel(u, v)).abs().max_element());
        }
        assert!(worst < 2e-3, "{case}: pixels differ from the texels at the analytic uv by up to {worst}");
    }
}

#[test]
fn a_normal_map_on_texcoord_1_uses_that_sets_tangent_frame() {
    let dir = tmp_dir("normal-set1");
    // As in file_tangents_match_mikktspace_and_the_map_convention: through TURNED uvs
    // the tangent-space (0.4, 0.3, 0.866) lands at world (-0.3, 0.4, 0.866).
    let n = Vec3::new(0.4, 0.3, 0.866).normalize();
    let texel = (n * 0.5 + 0.5) * 255.0;
    let rgb: Vec<u8> =
        (0..16).flat_map(|_| [texel.x.round() as u8, texel.y.round() as u8, texel.z.round() as u8]).collect();
    for (set, expect) in [(1, Vec3::new(-0.3, 0.4, 0.866)), (0, Vec3::new(0.4, 0.3, 0.866))] {
        let material = format!(
            r#"{{"pbrMetallicRoughness":{{"metallicFactor":0}},"normalTexture":{{"index":0,"texCoord":{set}}}}}"#
        );
        let q = Quad {
            uv0: UPRIGHT,
            uv1: Some(TURNED),
            tangent: None,
            material: &material,
            node: "",
            images: &[(4, 4, rgb.clone())],
        };
        let path = write_quad(&dir, &format!("set{set}"), &q);
        let (asset, frame) = render_quad(&path, PassSet { normal: true, ..PassSet::default() }, false);
        assert!(asset.parts[0].mesh.has_tangents(), "MikkTSpace tangents were made");
        let got = frame.normal.unwrap()[8 * 16 + 8];
        assert!(angle_deg(got, expect.normalize()) < 2.0, "texCoord {set}: normal {got}, expected {expect}");
    }
}

/// The normal pass at the middle of a generated normal-mapped quad.
fn mapped_normal(dir: &Path, name: &str, uv0: [[f32; 2]; 4], tangent: Option<[f32; 4]>, node: &str) -> Vec3 {
    // A constant tangent-space normal with both x and y set, so that the
    // tangent's direction and its handedness both show.
    let n = Vec3::new(0.4, 0.3, 0.866).normalize();
    let texel = (n * 0.5 + 0.5) * 255.0;
    let rgb: Vec<u8> =
        (0..16).flat_map(|_| [texel.x.round() as u8, texel.y.round() as u8, texel.z.round() as u8]).collect();
    let material = r#"{"pbrMetallicRoughness":{"metallicFactor":0},"normalTexture":{"index":0}}"#;
    let q = Quad { uv0, uv1: None, tangent, material, node, images: &[(4, 4, rgb)] };
    let path = write_quad(dir, name, &q);
    let (asset, frame) = render_quad(&path, PassSet { normal: true, ..PassSet::default() }, false);
    assert!(asset.parts[0].mesh.has_tangents(), "{name}: the loader gives the mesh tangents");
    frame.normal.unwrap()[8 * 16 + 8]
}

#[test]
fn file_tangents_match_mikktspace_and_the_map_convention() {
    let dir = tmp_dir("tangents");
    // glTF normal maps: +X is the image's right, +Y its top. For TURNED uvs the
    // image's right is world +y and its top world -x, so the tangent-space
    // (0.4, 0.3, 0.866) lands at world (-0.3, 0.4, 0.866); the tangent a file
    // holds there is +y with w = +1 (cross(N, T) = -x is the image's top).
    let expect = Vec3::new(-0.3, 0.4, 0.866).normalize();
    let rot90 = r#""rotation":[0,0,0.70710677,0.70710677],"#;
    for (case, uv0, tangent, node, expect) in [
        ("upright", UPRIGHT, [1.0, 0.0, 0.0, 1.0], "", Vec3::new(0.4, 0.3, 0.866).normalize()),
        ("turned", TURNED, [0.0, 1.0, 0.0, 1.0], "", expect),
        // A node turning the quad 90 degrees about z: (x, y) -> (-y, x).
        ("rotated node", TURNED, [0.0, 1.0, 0.0, 1.0], rot90, Vec3::new(-0.4, -0.3, 0.866).normalize()),
        // A mirroring node: the mapped normal mirrors with the surface.
        ("mirrored node", TURNED, [0.0, 1.0, 0.0, 1.0], r#""scale":[-1,1,1],"#, Vec3::new(0.3, 0.4, 0.866).normalize()),
    ] {
        let slug = case.replace(' ', "_");
        let from_file = mapped_normal(&dir, &format!("{slug}_file"), uv0, Some(tangent), node);
        let mikk = mapped_normal(&dir, &format!("{slug}_mikk"), uv0, None, node);
        let flipped_w = [tangent[0], tangent[1], tangent[2], -tangent[3]];
        let wrong = mapped_normal(&dir, &format!("{slug}_wrong"), uv0, Some(flipped_w), node);
        println!(
            "{case}: file {from_file} mikktspace {mikk} expected {expect}; file vs mikk {:.2} deg, w flipped vs mikk {:.2} deg",
            angle_deg(from_file, mikk),
            angle_deg(wrong, mikk)
        );
        assert!(angle_deg(from_file, mikk) < 1.0, "{case}: file tangent {from_file} vs MikkTSpace {mikk}");
        assert!(angle_deg(mikk, expect) < 2.0, "{case}: MikkTSpace {mikk} vs the map's convention {expect}");
        // Discriminative: the opposite handedness gives a visibly different normal.
        assert!(angle_deg(wrong, mikk) > 20.0, "{case}: w does not matter? {wrong} vs {mikk}");
    }
}
