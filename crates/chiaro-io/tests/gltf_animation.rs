//! glTF animation, skins and morph targets posed at load time, checked
//! against hand computations from the files' keyframes (the expected values
//! below were worked out from the accessors' numbers with the glTF 2.0
//! formulas, independently of this code: see each test). Models:
//! tests/data/gltf (Khronos glTF-Sample-Assets, with their licences).

use std::path::{Path, PathBuf};

use chiaro::{PassSet, Renderer};
use chiaro_io::gltf::{AnimationRef, Asset, LoadOptions, PoseRequest, load_gltf_slice, open_gltf};
use glam::{Quat, Vec3};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gltf").join(rel)
}

fn at(animation: Option<&str>, time: Option<f32>) -> PoseRequest {
    PoseRequest { animation: animation.map(|a| AnimationRef::Name(a.into())), time, variant: None }
}

fn pose(rel: &str, request: &PoseRequest) -> Asset {
    open_gltf(&data(rel), &LoadOptions::default()).unwrap().pose(request).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

/// InterpolationTest: one animation per interpolation and property. Its
/// keyframes (accessors 40-57): scale 1, 0.5, 1, 0.5, 1 at t = 0.0417,
/// 0.4167, 0.875, 1.25, 1.667 (cubic: zero tangents); rotations about z of 0,
/// -45°, -90°, -135°, -180° at t = 0, 0.4167, 0.875, 1.25, 1.708;
/// translations y = 6.665 (step) / 6.621 (linear), 10, 6, 10, 6 at t = 0,
/// 0.4167 (step: 0.4583), 0.8333, 1.25, 1.667.
#[test]
fn step_linear_and_cubic_spline_match_hand_computed_keyframes() {
    let model =
        open_gltf(&data("InterpolationTest/glTF-Binary/InterpolationTest.glb"), &LoadOptions::default()).unwrap();
    let node = |anim: &str, t: f32, node: usize| {
        let (s, r, tr) = model.node_pose(&at(Some(anim), Some(t))).unwrap()[node].local.to_scale_rotation_translation();
        (s, r, tr)
    };
    let quat_close = |a: Quat, b: Quat| a.dot(b).abs() > 1.0 - 1e-7;
    // Step: the earlier keyframe's value up to the next keyframe.
    assert!(close(node("Step Scale", 0.5, 0).0, Vec3::splat(0.5), 1e-6));
    assert!(close(node("Step Scale", 0.0, 0).0, Vec3::ONE, 1e-6), "before the first keyframe: the first value");
    assert!(close(node("Step Translation", 0.6, 8).2, Vec3::new(0.0, 10.0, 0.0), 1e-6));
    let half45 = (-22.5f32).to_radians();
    assert!(quat_close(node("Step Rotation", 0.5, 5).1, Quat::from_xyzw(0.0, 0.0, half45.sin(), half45.cos())));
    // Linear: midway in [0.4167, 0.875] the scale is (0.5 + 1) / 2.
    assert!(close(node("Linear Scale", 0.6458333, 3).0, Vec3::splat(0.75), 1e-5));
    // Midway in [0.4167, 0.8333]: y = (10 + 6) / 2.
    assert!(close(node("Linear Translation", 0.625, 10).2, Vec3::new(-3.2975807, 8.0, 0.0), 1e-5));
    // Slerp a quarter of the way from -45° to -90° about z is -56.25° (half angle
    // 28.125°); a normalized lerp would give z = -0.46637, w = 0.88459.
    let h = (-28.125f32).to_radians();
    assert!(quat_close(node("Linear Rotation", 0.53125, 7).1, Quat::from_xyzw(0.0, 0.0, h.sin(), h.cos())));
    // Cubic spline with zero tangents, u = 0.25: h00 = 2u³-3u²+1 = 0.84375, h01 = 0.15625.
    assert!(close(node("CubicSpline Scale", 0.53125, 4).0, Vec3::splat(0.84375 * 0.5 + 0.15625), 1e-5));
    let t = 0.4166667 + 0.25 * (0.8333333 - 0.4166667);
    assert!(close(
        node("CubicSpline Translation", t, 9).2,
        Vec3::new(3.3051798, 0.84375 * 10.0 + 0.15625 * 6.0, 0.0),
        1e-4
    ));
    // Cubic rotation with the file's tangents (out of key 1: z -0.047891 w 0.998853;
    // into key 2: z -0.035464 w 0.999371), dt = 0.458333, u = 0.25:
    // h00·v1 + h10·dt·b1 + h01·v2 + h11·dt·a2 normalized = (0, 0, -0.4231551, 0.9060573).
    assert!(quat_close(node("CubicSpline Rotation", 0.53125, 6).1, Quat::from_xyzw(0.0, 0.0, -0.4231551, 0.9060573)));
    // After the last keyframe: the last value.
    assert!(close(node("Linear Scale", 5.0, 3).0, Vec3::ONE, 1e-6));
}

#[test]
fn animations_are_chosen_by_name_or_index_and_bad_choices_say_why() {
    let model =
        open_gltf(&data("InterpolationTest/glTF-Binary/InterpolationTest.glb"), &LoadOptions::default()).unwrap();
    assert_eq!(model.animations().len(), 9);
    let by_name = model.node_pose(&at(Some("Linear Scale"), Some(0.6458333))).unwrap();
    let by_index = model
        .node_pose(&PoseRequest { animation: Some(AnimationRef::Index(1)), time: Some(0.6458333), variant: None })
        .unwrap();
    assert_eq!(by_name[3].local, by_index[3].local);
    let by_text = model.node_pose(&at(Some("1"), Some(0.6458333))).unwrap();
    assert_eq!(by_name[3].local, by_text[3].local);
    let e = model.pose(&at(Some("Walk"), None)).unwrap_err().to_string();
    assert!(
        e.contains("no animation is named 'Walk'") && e.contains("Step Scale") && e.contains("Linear Translation"),
        "{e}"
    );
    let e = model.pose(&at(Some("9"), None)).unwrap_err().to_string();
    assert!(e.contains("animation index 9 is out of range"), "{e}");
    for bad in [-1.0, f32::NAN, f32::INFINITY] {
        let e = model.pose(&at(None, Some(bad))).unwrap_err().to_string();
        assert!(e.contains("must be a finite number of seconds"), "{e}");
    }
    let e = open_gltf(&data("Box/glTF/Box.gltf"), &LoadOptions::default())
        .unwrap()
        .pose(&at(None, Some(1.0)))
        .unwrap_err()
        .to_string();
    assert!(e.contains("the file has no animations"), "{e}");
}

/// RiggedSimple: a two-joint cylinder. Vertex 66 (the tip, weight 1 on
/// joint 1) and vertex 2 (joints 0 and 1, weights 0.7386 / 0.2614) skinned by an
/// independent script: the nodes' matrices and Bone.001's TRS (lerp/slerp of
/// keyframes 23 and 24 at t = 1.0), M = Σ w·world(joint)·inverseBind, the
/// normal by M's inverse transpose.
#[test]
fn skinned_vertices_land_where_the_joints_put_them() {
    let rest = pose("RiggedSimple/glTF/RiggedSimple.gltf", &PoseRequest::default());
    let later = pose("RiggedSimple/glTF/RiggedSimple.gltf", &at(None, Some(1.0)));
    let (r, l) = (&rest.parts[0].mesh, &later.parts[0].mesh);
    assert!(close(r.positions[66], Vec3::new(0.0878061, 4.5750775, -0.4414305), 1e-4), "{}", r.positions[66]);
    assert!(close(l.positions[66], Vec3::new(2.5624711, 3.8080043, -0.4414304), 1e-4), "{}", l.positions[66]);
    assert!(close(l.normals[66], Vec3::new(0.543806, 0.839211, 0.0), 1e-4), "{}", l.normals[66]);
    assert!(close(r.positions[2], Vec3::new(0.0954743, 0.0, 0.4799818), 1e-4), "{}", r.positions[2]);
    assert!(close(l.positions[2], Vec3::new(0.0916784, -0.0093110, 0.4799818), 1e-4), "{}", l.positions[2]);
    assert!(close(l.normals[2], Vec3::new(0.2077154, 0.0317510, 0.9776739), 1e-4), "{}", l.normals[2]);
    // t = 0 is the first keyframe, the same pose as the rest here.
    let zero = pose("RiggedSimple/glTF/RiggedSimple.gltf", &at(None, Some(0.0)));
    assert!(close(zero.parts[0].mesh.positions[66], r.positions[66], 1e-5));
}

/// RiggedSimple rendered at t = 1.0: the posed tip, projected through the
/// camera by hand, is covered by the object; where the rest pose has it is empty.
#[test]
fn a_projected_skinned_vertex_is_drawn_where_it_was_posed() {
    let rel = "RiggedSimple/glTF/RiggedSimple.gltf";
    let renderer = Renderer::builder().threads(2).build().unwrap();
    let later = pose(rel, &at(None, Some(1.0)));
    let options = chiaro_io::stage::StageOptions { aspect: 1.0, ..Default::default() };
    let mut scene = chiaro_io::stage::stage(&later, &options).scene;
    (scene.renderer.width, scene.renderer.height) = (128, 128);
    let frame = renderer.render(&scene, &scene.camera, PassSet { object_id: true, ..Default::default() }).unwrap();
    let ids = frame.object_id.unwrap();
    let project = |p: Vec3| {
        let clip = scene.camera.projection_matrix(128, 128) * scene.camera.view_matrix() * p.extend(1.0);
        let ndc = clip.truncate() / clip.w;
        (((ndc.x + 1.0) * 64.0) as usize, ((1.0 - ndc.y) * 64.0) as usize)
    };
    // The vertices of the top metre at rest (the file's z became y there).
    let rest = pose(rel, &PoseRequest::default());
    let top: Vec<usize> =
        (0..rest.parts[0].mesh.positions.len()).filter(|&i| rest.parts[0].mesh.positions[i].y > 3.5).collect();
    // The tip ring's centre, moved 0.3 (of the cylinder's 9) towards the whole
    // mesh's centroid so that it lies inside the drawn shape, not on its edge.
    let axis = |a: &Asset| {
        let p = &a.parts[0].mesh.positions;
        let tip = top.iter().map(|&i| p[i]).sum::<Vec3>() / top.len() as f32;
        let centre = p.iter().copied().sum::<Vec3>() / p.len() as f32;
        tip + (centre - tip).normalize() * 0.3
    };
    let (moved, still) = (axis(&later), axis(&rest));
    assert!((moved - still).length() > 1.0, "the tip moves: {still} -> {moved}");
    let (x, y) = project(moved);
    assert_eq!(ids[y * 128 + x], 0, "the posed tip is drawn at ({x}, {y})");
    let (x, y) = project(still);
    assert_eq!(ids[y * 128 + x], u32::MAX, "the rest tip's place ({x}, {y}) is empty at t = 1");
}

#[test]
fn draco_and_quantized_variants_pose_as_their_originals() {
    // Draco reorders vertices: match each original vertex at rest to its nearest Draco one.
    for (plain, draco, tol) in [
        ("RiggedSimple/glTF/RiggedSimple.gltf", "RiggedSimple/glTF-Draco/RiggedSimple.gltf", 0.01),
        ("CesiumMan/glTF-Binary/CesiumMan.glb", "CesiumMan/glTF-Draco/CesiumMan.gltf", 0.01),
    ] {
        let (a0, b0) = (pose(plain, &PoseRequest::default()), pose(draco, &PoseRequest::default()));
        let (a1, b1) = (pose(plain, &at(None, Some(1.0))), pose(draco, &at(None, Some(1.0))));
        let (pa, pb) = (&a0.parts[0].mesh.positions, &b0.parts[0].mesh.positions);
        let mut worst = 0.0f32;
        for (i, p) in pa.iter().enumerate().step_by(7) {
            let j = (0..pb.len()).min_by(|&x, &y| (pb[x] - *p).length().total_cmp(&(pb[y] - *p).length())).unwrap();
            worst = worst.max((a1.parts[0].mesh.positions[i] - b1.parts[0].mesh.positions[j]).length());
        }
        // Draco quantizes positions (and weights) to 11-14 bits of the bounds: about 1e-3 of the size here.
        assert!(worst < tol, "{draco}: posed vertices off by {worst}");
        // And the pose did move the model.
        let moved = a0.parts[0].mesh.positions.iter().zip(&a1.parts[0].mesh.positions).map(|(x, y)| (*x - *y).length());
        assert!(moved.fold(0.0f32, f32::max) > 0.05, "{plain} moves between rest and t = 1");
    }
    // The quantized cube (normalized 8-bit weights, 16-bit positions and targets,
    // its vertices reordered) poses as the float one, each vertex matched at rest.
    let request = at(None, Some(0.6));
    let cube = "AnimatedMorphCube/glTF-Binary/AnimatedMorphCube.glb";
    let quantized = "AnimatedMorphCube/glTF-Quantized/AnimatedMorphCube.gltf";
    let (a0, b0) = (pose(cube, &PoseRequest::default()), pose(quantized, &PoseRequest::default()));
    let (a1, b1) = (pose(cube, &request), pose(quantized, &request));
    let (pa, pb) = (&a0.parts[0].mesh.positions, &b0.parts[0].mesh.positions);
    assert_eq!(pa.len(), pb.len());
    let mut worst = 0.0f32;
    for (i, p) in pa.iter().enumerate() {
        // Coincident corners of different faces: the match with the closest normal too.
        let n = a0.parts[0].mesh.normals[i];
        let j = (0..pb.len())
            .min_by(|&x, &y| {
                let score = |k: usize| (pb[k] - *p).length() + (b0.parts[0].mesh.normals[k] - n).length();
                score(x).total_cmp(&score(y))
            })
            .unwrap();
        worst = worst.max((a1.parts[0].mesh.positions[i] - b1.parts[0].mesh.positions[j]).length());
    }
    // Weights in 1/255 steps move a vertex by at most (target length) / 510: about 4e-3 here.
    assert!(worst < 1e-2, "quantized cube off by {worst}");
    let moved = pa.iter().zip(&a1.parts[0].mesh.positions).map(|(x, y)| (*x - *y).length()).fold(0.0f32, f32::max);
    assert!(moved > 0.05, "the morph moved the cube ({moved})");
}

/// SimpleMorph: a triangle whose third vertex (0.5, 0.5, 0) has target
/// displacements (-1, 1, 0) and (1, 1, 0); the mesh's weights are 0.5, 0.5
/// and the animation's keyframes (0, 0), (0, 1), (1, 1), (1, 0), (0, 0) at t = 0..4.
#[test]
fn morph_targets_follow_their_weights() {
    let third = |a: &Asset| a.parts[0].mesh.positions[2];
    let rest = pose("SimpleMorph/glTF/SimpleMorph.gltf", &PoseRequest::default());
    assert!(close(third(&rest), Vec3::new(0.5, 1.5, 0.0), 1e-6), "{}", third(&rest));
    for (t, expected) in
        [(0.5, Vec3::new(1.0, 1.0, 0.0)), (1.5, Vec3::new(1.0, 2.0, 0.0)), (2.0, Vec3::new(0.5, 2.5, 0.0))]
    {
        let a = pose("SimpleMorph/glTF/SimpleMorph.gltf", &at(None, Some(t)));
        assert!(close(third(&a), expected, 1e-6), "t = {t}: {}", third(&a));
    }
    // The node's weights override the mesh's: target 0 at 0, 0.5 and 1.
    let text = std::fs::read_to_string(data("SimpleMorph/glTF/SimpleMorph.gltf")).unwrap();
    for (w, expected) in
        [(0.0, Vec3::new(0.5, 0.5, 0.0)), (0.5, Vec3::new(0.0, 1.0, 0.0)), (1.0, Vec3::new(-0.5, 1.5, 0.0))]
    {
        let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
        doc["nodes"][0]["weights"] = serde_json::json!([w, 0.0]);
        let a = load_gltf_slice(
            doc.to_string().as_bytes(),
            &data("SimpleMorph/glTF"),
            Path::new("m.gltf"),
            &LoadOptions::default(),
        )
        .unwrap();
        assert!(close(third(&a), expected, 1e-6), "weight {w}: {}", third(&a));
    }
    // Weights that do not match the targets are refused, naming the counts.
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    doc["nodes"][0]["weights"] = serde_json::json!([1.0]);
    let e = load_gltf_slice(
        doc.to_string().as_bytes(),
        &data("SimpleMorph/glTF"),
        Path::new("m.gltf"),
        &LoadOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("has 2 morph targets but its weights") && e.contains("have 1 values"), "{e}");
}

#[test]
fn bad_skins_and_channels_are_refused_with_the_reason() {
    let text = std::fs::read_to_string(data("RiggedSimple/glTF/RiggedSimple.gltf")).unwrap();
    let load = |doc: &serde_json::Value| {
        load_gltf_slice(
            doc.to_string().as_bytes(),
            &data("RiggedSimple/glTF"),
            Path::new("r.gltf"),
            &LoadOptions::default(),
        )
    };
    // One joint fewer: the vertices weighted to joint 1 name a joint the skin lacks.
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    doc["skins"][0]["joints"] = serde_json::json!([3]);
    let e = load(&doc).unwrap_err().to_string();
    assert!(e.contains("JOINTS_0 element") && e.contains("names joint 1, but the skin has 1 joints"), "{e}");
    // An output accessor with fewer values than the keyframes need.
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    doc["accessors"][6]["count"] = serde_json::json!(49);
    let model = chiaro_io::gltf::open_gltf_slice(
        doc.to_string().as_bytes(),
        &data("RiggedSimple/glTF"),
        Path::new("r.gltf"),
        &LoadOptions::default(),
    )
    .unwrap();
    let e = model.pose(&at(None, Some(1.0))).unwrap_err().to_string();
    assert!(e.contains("animations[0].channels[0]: output accessors[6] has 49 elements; 50 keyframes need 50"), "{e}");
    // The budget bounds what posing reads.
    let small = LoadOptions { max_memory: 16 << 10, ..LoadOptions::default() };
    let e = open_gltf(&data("CesiumMan/glTF-Binary/CesiumMan.glb"), &small).err().map(|e| e.to_string());
    assert!(e.is_some_and(|e| e.contains("memory")));
}

#[test]
fn animated_framing_covers_the_whole_animation_and_matches_at_every_time() {
    // BoxAnimated: the box rises and turns; every time is framed by the same
    // bounds, the union of the bounds at 17 evenly spaced times of its span.
    let model = open_gltf(&data("BoxAnimated/glTF-Binary/BoxAnimated.glb"), &LoadOptions::default()).unwrap();
    let (start, end) = model.animation_span(&AnimationRef::Index(0)).unwrap();
    let a = model.pose(&at(None, Some(0.5))).unwrap();
    let b = model.pose(&at(None, Some(2.5))).unwrap();
    assert_eq!(a.framing, b.framing);
    assert!(a.bounds() != b.bounds(), "the box moves between the two times");
    let (lo, hi) = a.framing.unwrap();
    for k in 0..=16 {
        let t = start + (end - start) * k as f32 / 16.0;
        let (l, h) = model.pose(&at(None, Some(t))).unwrap().bounds().unwrap();
        assert!(l.cmpge(lo - 1e-5).all() && h.cmple(hi + 1e-5).all(), "t = {t}: {l} {h} inside {lo} {hi}");
    }
    // Between samples a pose may pass the framing only slightly (here: not by 2% of its size).
    let slack = (hi - lo) * 0.02;
    for t in [0.37, 1.11, 2.9] {
        let (l, h) = model.pose(&at(None, Some(t))).unwrap().bounds().unwrap();
        assert!(l.cmpge(lo - slack).all() && h.cmple(hi + slack).all(), "t = {t}: {l} {h} vs {lo} {hi}");
    }
    // The rest pose has no separate framing.
    assert!(model.pose(&PoseRequest::default()).unwrap().framing.is_none());
}

/// RiggedSimple's two influences re-encoded: the first in JOINTS_0 (u8) with
/// WEIGHTS_0 (normalized u16), the second in JOINTS_1 (u16) with WEIGHTS_1
/// (normalized u8), each set's other slots 0. The skin poses as the float
/// original within the weights' quantization (1/255 of the joints' spread).
#[test]
fn eight_influences_and_integer_weights_pose_as_float_weights() {
    let dir = data("RiggedSimple/glTF");
    let text = std::fs::read_to_string(dir.join("RiggedSimple.gltf")).unwrap();
    let bin = std::fs::read(dir.join("RiggedSimple0.bin")).unwrap();
    let (joints_at, weights_at) = (8528, 928); // bufferViews 1 (u16 VEC4) and 3 (f32 VEC4)
    let mut extra = Vec::new();
    let (mut j0, mut w0, mut j1, mut w1) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for v in 0..160 {
        let joint = |c: usize| u16::from_le_bytes([bin[joints_at + v * 8 + 2 * c], bin[joints_at + v * 8 + 2 * c + 1]]);
        let weight = |c: usize| {
            let at = weights_at + v * 16 + 4 * c;
            f32::from_le_bytes([bin[at], bin[at + 1], bin[at + 2], bin[at + 3]])
        };
        j0.extend([joint(0) as u8, 0, 0, 0]);
        w0.extend([(weight(0) * 65535.0).round() as u16, 0, 0, 0].iter().flat_map(|x| x.to_le_bytes()));
        j1.extend([joint(1), 0, 0, 0].iter().flat_map(|x| x.to_le_bytes()));
        w1.extend([(weight(1) * 255.0).round() as u8, 0, 0, 0]);
    }
    let offsets: Vec<usize> = [&j0, &w0, &j1, &w1]
        .iter()
        .scan(0, |at, part| {
            let start = *at;
            *at += part.len();
            Some(start)
        })
        .collect();
    for part in [&j0, &w0, &j1, &w1] {
        extra.extend_from_slice(part);
    }
    let extra_file = tmp_file("influences.bin", &extra);
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    doc["buffers"][0]["uri"] = serde_json::json!(dir.join("RiggedSimple0.bin").to_str().unwrap());
    doc["buffers"].as_array_mut().unwrap().push(serde_json::json!({"uri": extra_file, "byteLength": extra.len()}));
    let views = doc["bufferViews"].as_array().unwrap().len();
    let accessors = doc["accessors"].as_array().unwrap().len();
    for (k, (&at, (len, ty, normalized))) in
        offsets.iter().zip([(640, 5121, false), (1280, 5123, true), (1280, 5123, false), (640, 5121, true)]).enumerate()
    {
        doc["bufferViews"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!({"buffer": 1, "byteOffset": at, "byteLength": len}));
        doc["accessors"].as_array_mut().unwrap().push(
            serde_json::json!({"bufferView": views + k, "componentType": ty, "normalized": normalized, "count": 160, "type": "VEC4"}),
        );
    }
    let attributes = &mut doc["meshes"][0]["primitives"][0]["attributes"];
    attributes["JOINTS_0"] = serde_json::json!(accessors);
    attributes["WEIGHTS_0"] = serde_json::json!(accessors + 1);
    attributes["JOINTS_1"] = serde_json::json!(accessors + 2);
    attributes["WEIGHTS_1"] = serde_json::json!(accessors + 3);
    let options = LoadOptions { allow_outside_paths: true, ..LoadOptions::default() };
    let model =
        chiaro_io::gltf::open_gltf_slice(doc.to_string().as_bytes(), &dir, Path::new("r.gltf"), &options).unwrap();
    let split = model.pose(&at(None, Some(1.0))).unwrap();
    let float = pose("RiggedSimple/glTF/RiggedSimple.gltf", &at(None, Some(1.0)));
    let (a, b) = (&split.parts[0].mesh.positions, &float.parts[0].mesh.positions);
    let worst = a.iter().zip(b).map(|(x, y)| (*x - *y).length()).fold(0.0f32, f32::max);
    // The joints' placements differ by at most ~2.5 at the bend: 2.5 / 255 ≈ 0.01.
    assert!(worst < 0.012, "re-encoded skin off by {worst}");
    assert!(close(a[66], Vec3::new(2.5624711, 3.8080043, -0.4414304), 1e-4), "{}", a[66]);
}

fn tmp_file(name: &str, bytes: &[u8]) -> String {
    let dir = std::env::temp_dir().join(format!("chiaro-gltf-animation-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path.to_str().unwrap().to_string()
}
