//! Malformed glTF that the `gltf` crate's accessors would unwrap, and values
//! that are nonsense: each is an error naming the element, never a panic
//! (the loader's last-line guard would say "internal error").

use std::path::Path;

use base64::Engine;
use chiaro_io::gltf::{LoadOptions, load_gltf_slice};
use serde_json::{Value, json};

/// A one-triangle document (positions in a data: URI), changed by `edit`.
fn doc(edit: impl FnOnce(&mut Value)) -> Vec<u8> {
    doc_with_positions(&[0., 0., 0., 1., 0., 0., 0., 1., 0.], edit)
}

fn doc_with_positions(p: &[f32], edit: impl FnOnce(&mut Value)) -> Vec<u8> {
    let bytes: Vec<u8> = p.iter().flat_map(|v| v.to_le_bytes()).collect();
    let uri =
        format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(&bytes));
    let mut v = json!({
        "asset": {"version": "2.0"},
        "buffers": [{"uri": uri, "byteLength": bytes.len()}],
        "bufferViews": [{"buffer": 0, "byteLength": bytes.len()}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": p.len() / 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}]
    });
    edit(&mut v);
    v.to_string().into_bytes()
}

fn load(bytes: &[u8]) -> Result<chiaro_io::gltf::Asset, String> {
    load_gltf_slice(bytes, Path::new("."), Path::new("t.gltf"), &LoadOptions::default()).map_err(|e| e.to_string())
}

fn refused(bytes: &[u8]) -> String {
    let e = load(bytes).expect_err("must be refused");
    assert!(!e.contains("internal error"), "reached the panic guard: {e}");
    assert!(e.starts_with("t.gltf: "), "{e}");
    e
}

/// A material whose base colour texture is image 0, with `image` as that image.
fn textured(image: Value) -> impl FnOnce(&mut Value) {
    move |v| {
        v["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
        v["textures"] = json!([{"source": 0}]);
        v["images"] = json!([image]);
        v["meshes"][0]["primitives"][0]["material"] = json!(0);
    }
}

#[test]
fn the_base_document_loads() {
    assert_eq!(load(&doc(|_| {})).unwrap().parts.len(), 1);
}

#[test]
fn an_image_with_neither_uri_nor_buffer_view_is_refused() {
    let e = refused(&doc(textured(json!({}))));
    assert!(e.contains("images[0]: has neither a uri nor a bufferView"), "{e}");
    let e = refused(&doc(textured(json!({"bufferView": 0}))));
    assert!(e.contains("images[0]: has a bufferView but no mimeType"), "{e}");
}

#[test]
fn a_texture_without_source_is_refused() {
    let e = refused(&doc(|v| {
        textured(json!({"uri": "a.png"}))(v);
        v["textures"] = json!([{}]);
    }));
    assert!(e.contains("textures[0].source"), "{e}");
}

#[test]
fn accessor_indices_out_of_range_are_refused() {
    let e = refused(&doc(|v| v["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(7)));
    assert!(
        e.contains("meshes[0].primitives[0].attributes.POSITION: accessor 7 does not exist (the file has 1)"),
        "{e}"
    );
    let e = refused(&doc(|v| v["meshes"][0]["primitives"][0]["indices"] = json!(3)));
    assert!(e.contains("meshes[0].primitives[0].indices: accessor 3 does not exist"), "{e}");
    let e = refused(&doc(|v| v["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(1)));
    assert!(e.contains("attributes.NORMAL: accessor 1 does not exist"), "{e}");
}

#[test]
fn cameras_and_lights_missing_their_parameters_are_refused() {
    let e = refused(&doc(|v| {
        v["cameras"] =
            json!([{"type": "perspective", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}}]);
        v["nodes"][0]["camera"] = json!(0);
    }));
    assert!(e.contains("cameras[0]: type is \"perspective\" but it has no perspective object"), "{e}");
    let e = refused(&doc(|v| {
        v["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        v["extensions"] = json!({"KHR_lights_punctual": {"lights": [{"type": "spot"}]}});
        v["nodes"][0]["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
    }));
    assert!(e.contains("KHR_lights_punctual.lights[0]: type is \"spot\" but it has no spot object"), "{e}");
    let e = refused(&doc(|v| {
        v["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        v["nodes"][0]["extensions"] = json!({"KHR_lights_punctual": {"light": 2}});
    }));
    assert!(
        e.contains("nodes[0].extensions.KHR_lights_punctual.light: light 2 does not exist (the file has 0)"),
        "{e}"
    );
}

#[test]
fn a_glb_header_shorter_than_itself_is_refused() {
    let mut glb = b"glTF".to_vec();
    glb.extend(2u32.to_le_bytes());
    glb.extend(4u32.to_le_bytes());
    glb.extend([0u8; 16]);
    let e = refused(&glb);
    assert!(e.contains("GLB header length 4"), "{e}");
}

#[test]
fn other_versions_are_refused() {
    let e = refused(&doc(|v| v["asset"]["version"] = json!("1.0")));
    assert!(e.contains("asset.version is \"1.0\"; only glTF 2.x is supported"), "{e}");
    let e = refused(&doc(|v| v["asset"]["minVersion"] = json!("2.1")));
    assert!(e.contains("asset.minVersion is \"2.1\""), "{e}");
    assert!(load(&doc(|v| v["asset"]["version"] = json!("2.1"))).is_ok());
}

/// Adds a TEXCOORD_0 accessor (accessor 1, from a second data: buffer) and a
/// normal-mapped material, so MikkTSpace would run at load.
fn with_uvs(uvs: [f32; 6]) -> impl FnOnce(&mut Value) {
    move |v| {
        let bytes: Vec<u8> = uvs.iter().flat_map(|x| x.to_le_bytes()).collect();
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&bytes)
        );
        v["buffers"].as_array_mut().unwrap().push(json!({"uri": uri, "byteLength": 24}));
        v["bufferViews"].as_array_mut().unwrap().push(json!({"buffer": 1, "byteLength": 24}));
        v["accessors"]
            .as_array_mut()
            .unwrap()
            .push(json!({"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}));
        v["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = json!(1);
    }
}

#[test]
fn non_finite_vertex_attributes_are_refused_naming_the_accessor() {
    let nan = f32::NAN;
    let e = refused(&doc_with_positions(&[0., 0., 0., nan, 0., 0., 0., 1., 0.], with_uvs([0., 0., 1., 0., 0., 1.])));
    assert!(e.contains("meshes[0].primitives[0]: POSITION (accessors[0]) element 1 is [NaN, 0.0, 0.0]"), "{e}");
    let e = refused(&doc(with_uvs([0., 0., f32::INFINITY, 0., 0., 1.])));
    assert!(e.contains("TEXCOORD_0 (accessors[1]) element 1 is [inf, 0.0]; vertex attributes must be finite"), "{e}");
}

#[test]
fn a_transform_that_overflows_the_positions_is_refused() {
    let e = refused(&doc(|v| {
        v["nodes"][0]["scale"] = json!([3e38, 3e38, 3e38]);
        v["nodes"][0]["translation"] = json!([3e38, 0, 0]);
    }));
    assert!(e.contains("POSITION (accessors[0]) element 1 is not finite once placed by its node's transform"), "{e}");
}

fn with_camera(camera: Value) -> impl FnOnce(&mut Value) {
    move |v| {
        v["cameras"] = json!([camera]);
        v["nodes"].as_array_mut().unwrap().push(json!({"camera": 0, "translation": [0, 0, 3]}));
        v["scenes"][0]["nodes"] = json!([0, 1]);
    }
}

#[test]
fn cameras_that_would_render_nothing_are_refused() {
    let persp = |yfov: f64| json!({"type": "perspective", "perspective": {"yfov": yfov, "znear": 0.1}});
    assert_eq!(load(&doc(with_camera(persp(0.8)))).unwrap().cameras.len(), 1);
    let e = refused(&doc(with_camera(persp(0.0))));
    assert!(e.contains("cameras[0]: perspective.yfov is 0; it must be in (0, pi) radians"), "{e}");
    let e = refused(&doc(with_camera(persp(std::f64::consts::PI))));
    assert!(e.contains("cameras[0]: perspective.yfov is 3.14"), "{e}");
    let ortho = json!({"type": "orthographic", "orthographic": {"xmag": 0, "ymag": 1, "znear": 0.1, "zfar": 10}});
    let e = refused(&doc(with_camera(ortho)));
    assert!(e.contains("cameras[0]: orthographic.xmag is 0; it must be finite and not zero"), "{e}");
    let e = refused(&doc(|v| {
        with_camera(persp(0.8))(v);
        v["nodes"][1]["translation"] = json!([1e39, 0, 0]);
    }));
    assert!(e.contains("cameras[0]") || e.contains("nodes[1]: transform is not finite"), "{e}");
    let e = refused(&doc(with_camera(
        json!({"type": "perspective", "perspective": {"yfov": 0.8, "znear": 1, "zfar": 0.5}}),
    )));
    assert!(e.contains("cameras[0]: perspective.zfar is 0.5; it must be finite and beyond znear 1"), "{e}");
}
