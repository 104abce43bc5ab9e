//! Checks the parsed glTF JSON for what the `gltf` crate would otherwise
//! unwrap (its accessors assume a valid document, and one of its own
//! validation hooks indexes before checking), so hostile files are errors,
//! never panics. Runs between parsing and the crate's validation.

use gltf::json::Root;
use gltf::json::validation::Checked;

/// Parses `.gltf` or `.glb` bytes into a validated document: the GLB header,
/// then [`check_root`], then the crate's own validation.
pub fn parse(bytes: &[u8]) -> Result<gltf::Gltf, String> {
    if bytes.starts_with(b"glTF") {
        let header = bytes.get(..12).ok_or("truncated GLB: shorter than its 12-byte header")?;
        let length = u32::from_le_bytes([header[8], header[9], header[10], header[11]]);
        if length < 12 {
            return Err(format!("GLB header length {length} is shorter than the header itself"));
        }
    }
    let parsed = gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| format!("not a valid glTF file: {e}"))?;
    let blob = parsed.blob;
    let root = parsed.document.into_json();
    // The cause first: a required extension Chiaro cannot read makes every later error moot.
    for ext in &root.extensions_required {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            return Err(format!(
                "requires extension {ext}, which Chiaro does not support (it supports {})",
                SUPPORTED_EXTENSIONS.join(", ")
            ));
        }
    }
    check_root(&root)?;
    validate(&root)?;
    Ok(gltf::Gltf { document: gltf::Document::from_json_without_validation(root), blob })
}

/// Extensions Chiaro reads (and so accepts in `extensionsRequired`).
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_draco_mesh_compression",
    "KHR_lights_punctual",
    "KHR_materials_anisotropy",
    "KHR_materials_clearcoat",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_iridescence",
    "KHR_materials_sheen",
    "KHR_materials_specular",
    "KHR_materials_transmission",
    "KHR_materials_unlit",
    "KHR_materials_variants",
    "KHR_materials_volume",
    "KHR_mesh_quantization",
    "KHR_texture_basisu",
    "KHR_texture_transform",
    "EXT_mesh_gpu_instancing",
    "EXT_meshopt_compression",
    "EXT_texture_webp",
    "KHR_meshopt_compression",
];

/// The `gltf` crate's validation, less what Chiaro handles itself: the
/// required extensions (checked above) and the missing `bufferView` of the
/// accessors a Draco stream supplies (KHR_draco_mesh_compression leaves
/// them without one).
fn validate(root: &Root) -> Result<(), String> {
    use gltf::json::validation::{Error, Validate};
    let mut draco = std::collections::HashSet::new();
    for prim in root.meshes.iter().flat_map(|m| &m.primitives) {
        let Some(ext) = prim.extensions.as_ref() else { continue };
        if ext.others.contains_key("KHR_draco_mesh_compression") {
            draco.extend(prim.attributes.values().map(|a| a.value()));
            draco.extend(prim.indices.iter().map(|a| a.value()));
        }
    }
    let mut errors = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |path: &dyn Fn() -> gltf::json::Path, error: Error| {
        let p = path().to_string();
        if p.starts_with("extensionsRequired") {
            return;
        }
        if let (Error::Missing, Some(rest)) = (&error, p.strip_prefix("accessors["))
            && let Some((i, field)) = rest.split_once(']')
            && field == ".bufferView"
            && i.parse().is_ok_and(|i: usize| draco.contains(&i))
        {
            return;
        }
        errors.push(format!("{p}: {error}"));
    });
    if errors.is_empty() { Ok(()) } else { Err(format!("not a valid glTF file: invalid glTF: {}", errors.join("; "))) }
}

/// `index` must name one of `len` `kind`s.
fn in_range(path: &str, kind: &str, index: usize, len: usize) -> Result<(), String> {
    if index < len { Ok(()) } else { Err(format!("{path}: {kind} {index} does not exist (the file has {len})")) }
}

/// The checks the `gltf` crate's accessors rely on and its validation misses.
pub fn check_root(root: &Root) -> Result<(), String> {
    let version = root.asset.version.as_str();
    if version.split('.').next() != Some("2") {
        return Err(format!("asset.version is \"{version}\"; only glTF 2.x is supported"));
    }
    if let Some(min) = &root.asset.min_version
        && min != "2.0"
    {
        return Err(format!("asset.minVersion is \"{min}\"; only glTF 2.0 is supported"));
    }
    let accessors = root.accessors.len();
    for (mi, mesh) in root.meshes.iter().enumerate() {
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            let at = format!("meshes[{mi}].primitives[{pi}]");
            for (semantic, index) in &prim.attributes {
                let name = match semantic {
                    Checked::Valid(s) => s.to_string(),
                    Checked::Invalid => "(unknown)".into(),
                };
                in_range(&format!("{at}.attributes.{name}"), "accessor", index.value(), accessors)?;
            }
            if let Some(index) = &prim.indices {
                in_range(&format!("{at}.indices"), "accessor", index.value(), accessors)?;
            }
            for (ti, target) in prim.targets.iter().flatten().enumerate() {
                for (name, index) in
                    [("POSITION", &target.positions), ("NORMAL", &target.normals), ("TANGENT", &target.tangents)]
                {
                    if let Some(index) = index {
                        in_range(&format!("{at}.targets[{ti}].{name}"), "accessor", index.value(), accessors)?;
                    }
                }
            }
        }
    }
    for (i, image) in root.images.iter().enumerate() {
        match (&image.uri, &image.buffer_view, &image.mime_type) {
            (Some(_), None, _) => {}
            (None, Some(_), Some(_)) => {}
            (None, Some(_), None) => return Err(format!("images[{i}]: has a bufferView but no mimeType")),
            (None, None, _) => return Err(format!("images[{i}]: has neither a uri nor a bufferView")),
            (Some(_), Some(_), _) => return Err(format!("images[{i}]: has both a uri and a bufferView")),
        }
    }
    for (i, camera) in root.cameras.iter().enumerate() {
        use gltf::json::camera::Type;
        match camera.type_ {
            Checked::Valid(Type::Perspective) if camera.perspective.is_none() => {
                return Err(format!("cameras[{i}]: type is \"perspective\" but it has no perspective object"));
            }
            Checked::Valid(Type::Orthographic) if camera.orthographic.is_none() => {
                return Err(format!("cameras[{i}]: type is \"orthographic\" but it has no orthographic object"));
            }
            _ => {}
        }
    }
    let lights = root.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref()).map_or(&[][..], |l| &l.lights);
    for (i, light) in lights.iter().enumerate() {
        use gltf::json::extensions::scene::khr_lights_punctual::Type;
        if light.type_ == Checked::Valid(Type::Spot) && light.spot.is_none() {
            return Err(format!("KHR_lights_punctual.lights[{i}]: type is \"spot\" but it has no spot object"));
        }
    }
    for (i, node) in root.nodes.iter().enumerate() {
        if let Some(l) = node.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref()) {
            in_range(
                &format!("nodes[{i}].extensions.KHR_lights_punctual.light"),
                "light",
                l.light.value(),
                lights.len(),
            )?;
        }
    }
    Ok(())
}
