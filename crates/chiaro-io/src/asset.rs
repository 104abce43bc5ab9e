//! Loading a model file by its extension: glTF (.gltf, .glb) here; OBJ/MTL
//! through the OBJ loader once it exists.

use std::path::Path;

pub use crate::gltf::{Asset, AssetError, LoadOptions, Part};

/// Loads `.gltf`, `.glb` (and, once supported, `.obj`) assets.
pub fn load_asset(path: &Path, options: &LoadOptions) -> Result<Asset, AssetError> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    match ext.as_str() {
        "gltf" | "glb" => crate::gltf::load_gltf(path, options),
        "obj" => {
            // The OBJ loader gives one mesh (no MTL materials yet): a default Phong material.
            let mesh = crate::obj::load_obj(path).map_err(|e| AssetError::new(path, e.to_string()))?;
            Ok(Asset {
                parts: vec![Part { name: String::new(), mesh: std::sync::Arc::new(mesh), material: 0 }],
                materials: vec![chiaro::Material { name: "obj default".into(), ..chiaro::Material::default() }],
                ..Asset::default()
            })
        }
        _ => Err(AssetError::new(path, format!("unsupported model extension '.{ext}' (use .gltf, .glb or .obj)"))),
    }
}

/// Whether a path names a model file this crate can load.
pub fn is_asset_path(path: &Path) -> bool {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    matches!(ext.as_str(), "gltf" | "glb" | "obj")
}
