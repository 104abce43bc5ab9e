//! Loading a model file by its extension: glTF (.gltf, .glb) or OBJ with its
//! MTL materials (.obj).

use std::path::Path;

pub use crate::gltf::{Asset, AssetError, LoadOptions, Part};

/// Loads `.gltf`, `.glb` and `.obj` assets.
pub fn load_asset(path: &Path, options: &LoadOptions) -> Result<Asset, AssetError> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    match ext.as_str() {
        "gltf" | "glb" => crate::gltf::load_gltf(path, options),
        "obj" => crate::mtl::load_obj_asset(path, options),
        _ => Err(AssetError::new(path, format!("unsupported model extension '.{ext}' (use .gltf, .glb or .obj)"))),
    }
}

/// Whether a path names a model file this crate can load.
pub fn is_asset_path(path: &Path) -> bool {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    matches!(ext.as_str(), "gltf" | "glb" | "obj")
}

/// Whether a path names a glTF file (.gltf, .glb).
pub fn is_gltf_path(path: &Path) -> bool {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    matches!(ext.as_str(), "gltf" | "glb")
}
