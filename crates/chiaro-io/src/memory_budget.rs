//! One memory budget (`--max-memory`) that loaders and passes charge before
//! they allocate what an input makes big (accessor arrays after sparse
//! expansion, OBJ meshes, decoded textures, frame buffers, baked maps), so a
//! small hostile file is refused with what was too big and by how much
//! instead of taking the machine's memory.

use std::sync::atomic::{AtomicU64, Ordering};

/// The default budget: 4 GiB.
pub const DEFAULT_MAX_MEMORY: u64 = 4 << 30;

/// Bytes charged so far against a limit; shared by reference, thread-safe.
#[derive(Debug)]
pub struct MemoryBudget {
    limit: u64,
    used: AtomicU64,
}

impl MemoryBudget {
    pub fn new(limit: u64) -> Self {
        MemoryBudget { limit, used: AtomicU64::new(0) }
    }

    pub fn limit(&self) -> u64 {
        self.limit
    }

    pub fn used(&self) -> u64 {
        self.used.load(Ordering::Relaxed)
    }

    /// Charges `bytes` for `what` (e.g. "accessors[3] (2^26 VEC3 floats)"),
    /// or says by how much it would pass the budget.
    pub fn charge(&self, what: &str, bytes: u64) -> Result<(), String> {
        let before = self.used.fetch_add(bytes, Ordering::Relaxed);
        let after = before.saturating_add(bytes);
        if after <= self.limit {
            return Ok(());
        }
        self.used.fetch_sub(bytes, Ordering::Relaxed);
        // What is already charged is named when it matters (a MiB or more).
        let already = if before >= 1 << 20 { format!(" with {} already in use", human(before)) } else { String::new() };
        Err(format!(
            "{what} needs {}{already}, which passes the memory budget of {} by {} (--max-memory raises it)",
            human(bytes),
            human(self.limit),
            human(after - self.limit)
        ))
    }
}

impl Default for MemoryBudget {
    fn default() -> Self {
        MemoryBudget::new(DEFAULT_MAX_MEMORY)
    }
}

/// Bytes for people: "512 B", "3.0 MiB", "1.6 GiB".
pub fn human(bytes: u64) -> String {
    const UNITS: [&str; 4] = ["KiB", "MiB", "GiB", "TiB"];
    if bytes < 1024 {
        return format!("{bytes} B");
    }
    let mut v = bytes as f64 / 1024.0;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    format!("{v:.1} {}", UNITS[unit])
}

/// Parses a size: bytes, or a number with K, M, G, T (binary: 1G = 2^30),
/// optionally followed by "iB" or "B" ("4G", "512MiB", "1.5G").
pub fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let lower = t.to_ascii_lowercase();
    let lower = lower.trim_end_matches("ib").trim_end_matches('b');
    let (number, shift) = match lower.chars().last() {
        Some('k') => (&lower[..lower.len() - 1], 10),
        Some('m') => (&lower[..lower.len() - 1], 20),
        Some('g') => (&lower[..lower.len() - 1], 30),
        Some('t') => (&lower[..lower.len() - 1], 40),
        _ => (lower, 0),
    };
    let value: f64 = number.trim().parse().map_err(|_| format!("'{text}' is not a size (e.g. 4G, 512M, 1000000)"))?;
    let bytes = value * (1u64 << shift) as f64;
    if !(bytes.is_finite() && bytes >= 1.0 && bytes < 2f64.powi(63)) {
        return Err(format!("'{text}': a size must be at least one byte"));
    }
    Ok(bytes as u64)
}

/// Bytes the scene's meshes hold (a mesh shared by several objects once).
pub fn mesh_bytes(scene: &chiaro::Scene) -> u64 {
    let mut seen = std::collections::HashSet::new();
    let mut total = 0u64;
    for o in &scene.objects {
        if seen.insert(std::sync::Arc::as_ptr(&o.mesh)) {
            let m = &o.mesh;
            total += (m.positions.len() * 12 + m.normals.len() * 12 + m.uvs.len() * 8 + m.uvs1.len() * 8) as u64
                + (m.colors.len() * 16 + m.tangents.len() * 16 + m.indices.len() * 4) as u64;
        }
    }
    total
}

/// Bytes a loaded asset keeps: its meshes and textures.
pub fn asset_bytes(asset: &crate::asset::Asset) -> u64 {
    let mut scene = chiaro::Scene::default();
    asset.add_to_scene(&mut scene, "", chiaro::Transform::default(), None);
    mesh_bytes(&scene) + texture_bytes(&scene)
}

/// Bytes the scene's textures hold once loaded (a texture shared by several
/// maps or materials once): the f32 RGBA mip chain ([`crate::image::texture_bytes`]
/// less the RGBA8 decode, which is dropped after loading).
pub fn texture_bytes(scene: &chiaro::Scene) -> u64 {
    let mut seen = std::collections::HashSet::new();
    let mut total = 0u64;
    for m in &scene.materials {
        let s = &m.standard;
        let maps = [&m.map, &m.emissive_map, &m.normal_map, &m.bump_map, &s.metalness_map, &s.roughness_map, &s.ao_map];
        for map in maps.into_iter().flatten() {
            let t = &map.texture;
            if seen.insert(std::sync::Arc::as_ptr(t)) {
                total += u64::from(t.width()) * u64::from(t.height()) * (16 * 4 / 3);
            }
        }
    }
    total
}

/// Bytes the scene's environment holds (its radiance levels, f32 RGB).
pub fn environment_bytes(scene: &chiaro::Scene) -> u64 {
    scene.environment.as_ref().map_or(0, |e| e.levels.iter().map(|l| l.texels.len() as u64 * 12).sum())
}

/// Bytes the loaded scene holds: meshes, textures and environment.
pub fn scene_bytes(scene: &chiaro::Scene) -> u64 {
    mesh_bytes(scene) + texture_bytes(scene) + environment_bytes(scene)
}

/// Charges a loaded scene and one frame of it to one budget of `limit`
/// bytes, as a render holds them together; the error names which part passed
/// the budget, with the sizes.
pub fn charge_render(scene: &chiaro::Scene, passes: &chiaro::PassSet, limit: u64) -> Result<(), String> {
    let budget = MemoryBudget::new(limit);
    let (meshes, textures, environment) = (mesh_bytes(scene), texture_bytes(scene), environment_bytes(scene));
    budget.charge(
        &format!(
            "the loaded scene ({} of meshes, {} of textures, {} of environment)",
            human(meshes),
            human(textures),
            human(environment)
        ),
        meshes + textures + environment,
    )?;
    let (w, h) = (scene.renderer.width, scene.renderer.height);
    budget.charge(&format!("a {w}x{h} frame with its passes and shadow maps"), frame_bytes(scene, passes))
}

/// Bytes one frame of `scene` takes beyond the scene itself, estimated from
/// the frame's buffers: the visibility buffer (depth and triangle id per
/// sample), linear colour, 8-bit image and background weight, each requested pass, the transformed
/// vertices (clip and world positions, normals, uvs, tangents: 64 bytes each)
/// and the shadow maps (a VSM texel with its moments counted as 7).
pub fn frame_bytes(scene: &chiaro::Scene, passes: &chiaro::PassSet) -> u64 {
    let r = &scene.renderer;
    let pixels = u64::from(r.width) * u64::from(r.height);
    let per_sample = 8 * u64::from(r.samples.max(1));
    // Linear colour, the 8-bit image and the flat background's weight.
    let mut per_pixel = per_sample + 12 + 3 + 4;
    for (on, bytes) in [
        (passes.depth, 4),
        (passes.uv, 8),
        (passes.normal, 12),
        (passes.object_id, 4),
        (passes.albedo, 12),
        (passes.shadow, 4 * scene.lights.len() as u64),
    ] {
        if on {
            per_pixel += bytes;
        }
    }
    let vertices: u64 = scene.objects.iter().map(|o| o.mesh.positions.len() as u64).sum();
    let triangles: u64 = scene.objects.iter().map(|o| o.mesh.triangle_count() as u64).sum();
    let mut shadow = 0u64;
    if r.shadow_map.enabled {
        let weight = if r.shadow_map.kind == chiaro::ShadowType::Vsm { 7 } else { 1 };
        for l in scene.lights.iter().filter(|l| l.cast_shadow) {
            let faces = if matches!(l.kind, chiaro::LightKind::Point { .. }) { 6 } else { 1 };
            shadow += 4 * weight * faces * u64::from(l.shadow.map_size) * u64::from(l.shadow.map_size);
        }
    }
    // Setup keeps about 100 bytes per triangle (edges, planes, bins).
    pixels * per_pixel + vertices * 64 + triangles * 100 + shadow
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_in_binary_units() {
        assert_eq!(parse_size("4G").unwrap(), 4 << 30);
        assert_eq!(parse_size("512MiB").unwrap(), 512 << 20);
        assert_eq!(parse_size("1.5g").unwrap(), 3 << 29);
        assert_eq!(parse_size("1000").unwrap(), 1000);
        assert!(parse_size("lots").is_err());
        assert!(parse_size("0").is_err());
    }

    #[test]
    fn a_charge_past_the_limit_says_by_how_much() {
        let b = MemoryBudget::new(1 << 30);
        b.charge("first", 768 << 20).unwrap();
        let e = b.charge("images[2] (8192x8192)", 512 << 20).unwrap_err();
        assert_eq!(
            e,
            "images[2] (8192x8192) needs 512.0 MiB with 768.0 MiB already in use, which passes the memory budget of \
             1.0 GiB by 256.0 MiB (--max-memory raises it)"
        );
        assert_eq!(b.used(), 768 << 20, "a refused charge is not kept");
    }
}
