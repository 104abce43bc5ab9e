//! Scene-file keys for surface detail (normal and bump maps, tangents) and
//! model-file mesh geometry, resolved into the scene model.

use std::path::PathBuf;
use std::sync::Arc;

use chiaro::scene::Material;
use chiaro::texture::ColorSpace;

use super::schema::MaterialDesc;
use super::{Resolver, SceneError};

impl Resolver<'_> {
    /// Fills the normal/bump fields of `material` from its description. Data
    /// maps are linear unless the texture table says otherwise.
    pub(super) fn surface_detail(
        &mut self,
        m: &MaterialDesc,
        key: &str,
        material: &mut Material,
    ) -> Result<(), SceneError> {
        material.normal_map = m
            .normal_map
            .as_ref()
            .map(|t| self.texture(t, ColorSpace::Linear, &format!("{key}.normal_map")))
            .transpose()?;
        material.bump_map =
            m.bump_map.as_ref().map(|t| self.texture(t, ColorSpace::Linear, &format!("{key}.bump_map"))).transpose()?;
        if let Some(s) = m.normal_scale {
            material.normal_scale = s.0;
        }
        if let Some(s) = m.bump_scale {
            material.bump_scale = s;
        }
        material.normal_map_type = m.normal_map_type.unwrap_or_default();
        material.tangents = m.tangents.unwrap_or_default();
        material.bump_filter = m.bump_filter.unwrap_or_default();
        Ok(())
    }

    /// A model file (glTF, or OBJ with its MTL) relative to the scene file,
    /// each file read once per pose.
    pub(super) fn asset(
        &mut self,
        path: &str,
        pose: &crate::gltf::PoseRequest,
        key: &str,
    ) -> Result<Arc<crate::asset::Asset>, SceneError> {
        let full: PathBuf = self.base_dir.join(path);
        let cache_key = (full.clone(), pose.key());
        if let Some(asset) = self.assets.get(&cache_key) {
            return Ok(asset.clone());
        }
        if !pose.is_rest() && !crate::asset::is_gltf_path(&full) {
            return Err(
                self.error_at(path, format!("{key}: animation, time and variant apply to glTF models (.gltf, .glb)"))
            );
        }
        // One budget for the whole scene: an asset may take what the scene
        // has left, and what it keeps is charged to the scene.
        let left = self.budget.limit().saturating_sub(self.budget.used()).max(1);
        let options = crate::gltf::LoadOptions { max_memory: left, ..self.options };
        let used = self.budget.used();
        let loaded = if pose.is_rest() {
            crate::asset::load_asset(&full, &options)
        } else {
            crate::gltf::open_gltf(&full, &options).and_then(|m| m.pose(pose))
        };
        let asset = loaded.map_err(|e| {
            let share = if used > 0 {
                format!(
                    " (the scene's other files already hold {} of --max-memory {})",
                    crate::memory_budget::human(used),
                    crate::memory_budget::human(self.budget.limit())
                )
            } else {
                String::new()
            };
            self.error_at(path, format!("{key}: {e}{share}"))
        })?;
        self.budget
            .charge(&format!("{key} ('{path}')"), crate::memory_budget::asset_bytes(&asset))
            .map_err(|e| self.error_at(path, e))?;
        for w in &asset.warnings {
            let at = self.error_at(path, format!("{key}: {path}: {w}"));
            self.warnings.push(at.to_string());
        }
        let asset = Arc::new(asset);
        self.assets.insert(cache_key, asset.clone());
        Ok(asset)
    }
}
