//! Wavefront OBJ with its MTL materials (via `tobj`) as an [`Asset`]: one
//! part per (group or object, material), Phong materials from the MTL.
//!
//! Decisions (see docs/scene-format.md, "OBJ and MTL"):
//! - `Kd`, `Ks`, `Ke` are sRGB display colours converted to linear, as
//!   three.js's MTLLoader does with colour management (r152+).
//! - `d` is opacity (`Tr` = 1 - opacity when `d` is absent); below 1 the
//!   material blends. `Ns` is the Phong shininess.
//! - `map_Kd` and `map_Ke` are sRGB colour maps; `bump` / `map_Bump`
//!   (with `-bm` as `bump_scale`) and `norm` are linear data maps. Maps
//!   repeat, as three.js's MTLLoader sets; `-clamp on`, `-s` and `-o` are read.
//! - `mtllib` paths are relative to the OBJ, texture paths to the MTL; both
//!   must stay inside the OBJ's folder unless `allow_outside_paths`.
//! - A missing MTL file is a warning (as three.js) and its parts get the
//!   default material; a missing texture, an MTL outside the folder or an
//!   unreadable MTL is an error naming the file and line.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use chiaro::Mesh;
use chiaro::color::srgb_to_linear;
use chiaro::scene::{AlphaMode, Material};
use chiaro::texture::{ColorSpace, Sampler, Texture, TextureMap, UvTransform, Wrap};
use glam::{Vec2, Vec3};

use crate::gltf::{Asset, AssetError, LoadOptions, Part};
use crate::memory_budget::MemoryBudget;
use crate::paths::{OpenError, Opened};

/// Largest OBJ or MTL file read (bytes).
const MAX_TEXT_BYTES: u64 = 1 << 30;

/// One MTL file that was read: where, its text, and which materials it gave.
struct MtlFile {
    path: PathBuf,
    text: String,
    first: usize,
    count: usize,
}

#[derive(Default)]
struct MtlState {
    files: Vec<MtlFile>,
    materials: usize,
    error: Option<AssetError>,
    warnings: Vec<String>,
}

/// The 1-based line of the first line in `text` that starts with `keyword`
/// and contains `value`.
fn line_of(text: &str, keyword: &str, value: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            let l = l.trim_start();
            l.split_whitespace().next() == Some(keyword) && l.contains(value)
        })
        .map(|i| i + 1)
}

fn read_text(path: &Path, what: &str) -> Result<String, AssetError> {
    let bytes = crate::input_file::read_regular(path, MAX_TEXT_BYTES)
        .map_err(|e| AssetError::new(path, format!("cannot read {what} file: {e}")))?;
    Ok(text_of(bytes))
}

fn text_of(bytes: Vec<u8>) -> String {
    String::from_utf8(bytes).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned())
}

fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Opens `rel` (a path as written in an OBJ/MTL file, relative to the
/// folder `from`) inside the OBJ's folder `root` (see [`crate::paths`]).
fn open(root: &Path, from: &Path, rel: &str, options: &LoadOptions) -> Result<Opened, OpenError> {
    crate::paths::open_inside(root, from, rel, &format!("path '{rel}'"), options.allow_outside_paths)
}

/// Loads an OBJ file and the MTL files it names.
pub fn load_obj_asset(path: &Path, options: &LoadOptions) -> Result<Asset, AssetError> {
    crate::panic_guard::guard(|| load_obj_and_mtl(path, options), |m| AssetError::new(path, m))
}

fn load_obj_and_mtl(path: &Path, options: &LoadOptions) -> Result<Asset, AssetError> {
    let text = read_text(path, "OBJ")?;
    let counts = crate::obj_check::check_obj_text(&text).map_err(|e| AssetError::new(path, e))?;
    let budget = MemoryBudget::new(options.max_memory);
    budget
        .charge(&format!("the OBJ's {} triangles", counts.triangles), counts.mesh_bytes())
        .map_err(|e| AssetError::new(path, e))?;
    let root = folder_of(path);
    let state = RefCell::new(MtlState::default());
    let load_options =
        tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    let loader = |mtllib: &Path| -> tobj::MTLLoadResult {
        let mut s = state.borrow_mut();
        if s.error.is_some() {
            return Err(tobj::LoadError::OpenFileFailed);
        }
        let rel = mtllib.to_string_lossy().into_owned();
        let line = line_of(&text, "mtllib", &rel).map_or(String::new(), |l| format!("line {l}: "));
        let opened = match open(&root, &root, &rel, options) {
            Ok(o) => o,
            Err(OpenError::Missing(e)) => {
                s.warnings.push(format!("{line}material library {e}; its materials are the default"));
                return Err(tobj::LoadError::OpenFileFailed);
            }
            Err(OpenError::Refused(e)) => {
                s.error = Some(AssetError::new(path, format!("{line}mtllib: {e}")));
                return Err(tobj::LoadError::OpenFileFailed);
            }
        };
        let full = opened.path.clone();
        let mtl_text = match opened.read(MAX_TEXT_BYTES) {
            Ok(t) => text_of(t),
            Err(e) => {
                s.error = Some(AssetError::new(path, format!("{line}mtllib: {e}")));
                return Err(tobj::LoadError::OpenFileFailed);
            }
        };
        if let Err(e) = crate::obj_check::check_mtl_text(&mtl_text) {
            s.error = Some(AssetError::new(&full, format!("not a usable MTL file: {e}")));
            return Err(tobj::LoadError::OpenFileFailed);
        }
        match tobj::load_mtl_buf(&mut mtl_text.as_bytes()) {
            Ok((materials, map)) => {
                let first = s.materials;
                s.materials += materials.len();
                s.files.push(MtlFile { path: full, text: mtl_text, first, count: materials.len() });
                Ok((materials, map))
            }
            Err(e) => {
                s.error = Some(AssetError::new(&full, format!("not a usable MTL file: {e}")));
                Err(tobj::LoadError::OpenFileFailed)
            }
        }
    };
    let result = tobj::load_obj_buf(&mut text.as_bytes(), &load_options, loader);
    let state = state.into_inner();
    if let Some(e) = state.error {
        return Err(e);
    }
    let (models, materials) = result.map_err(|e| AssetError::new(path, format!("not a usable OBJ file: {e}")))?;
    let materials = materials.unwrap_or_default();
    let mut asset = Asset { warnings: state.warnings, ..Asset::default() };
    let mut textures: HashMap<(PathBuf, bool), Arc<Texture>> = HashMap::new();
    for (i, m) in materials.iter().enumerate() {
        let file = state.files.iter().find(|f| (f.first..f.first + f.count).contains(&i));
        let material = match file {
            Some(f) => mtl_material(m, f, &root, options, &mut textures, &mut asset.warnings, &budget)?,
            None => Material { name: m.name.clone(), ..Material::default() },
        };
        asset.materials.push(material);
    }
    let mut default_material = None;
    let mut name_count: HashMap<&str, usize> = HashMap::new();
    for model in &models {
        *name_count.entry(model.name.as_str()).or_default() += 1;
    }
    for model in &models {
        let mesh =
            model_mesh(&model.mesh).map_err(|e| AssetError::new(path, format!("object '{}': {e}", model.name)))?;
        let Some(mesh) = mesh else { continue };
        let material = match model.mesh.material_id.filter(|&id| id < asset.materials.len()) {
            Some(id) => id,
            None => *default_material.get_or_insert_with(|| {
                asset.materials.push(Material { name: "obj default".into(), ..Material::default() });
                asset.materials.len() - 1
            }),
        };
        let name = if models.len() == 1 {
            String::new()
        } else if name_count[model.name.as_str()] > 1 {
            format!("{}/{}", model.name, asset.materials[material].name)
        } else {
            model.name.clone()
        };
        asset.parts.push(Part { name, mesh: Arc::new(mesh), material, placement: None });
    }
    if asset.parts.is_empty() {
        return Err(AssetError::new(path, "the file has no triangles"));
    }
    Ok(asset)
}

/// One tobj mesh as a Chiaro mesh (None when it has no triangles): smooth
/// normals where the file has none, zero uvs (and no tangents) where it has
/// no uvs, MikkTSpace tangents otherwise.
fn model_mesh(m: &tobj::Mesh) -> Result<Option<Mesh>, String> {
    let count = m.positions.len() / 3;
    if m.indices.is_empty() {
        return Ok(None);
    }
    // Whole triangles only (the OBJ check refuses shorter faces first).
    if !m.indices.len().is_multiple_of(3) {
        return Err(format!("{} face indices are not whole triangles", m.indices.len()));
    }
    if let Some(&bad) = m.indices.iter().find(|&&i| i as usize >= count) {
        return Err(format!("face index {bad} out of range"));
    }
    let mut mesh = Mesh {
        positions: m.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])).collect(),
        indices: m.indices.clone(),
        ..Mesh::default()
    };
    if m.normals.len() == count * 3 {
        mesh.normals = m.normals.chunks_exact(3).map(|n| Vec3::new(n[0], n[1], n[2]).normalize_or_zero()).collect();
    } else {
        mesh.normals = vec![Vec3::ZERO; count];
    }
    crate::obj::smooth_normals(&mut mesh);
    if m.texcoords.len() == count * 2 {
        mesh.uvs = m.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], t[1])).collect();
        return Ok(Some(chiaro::tangent::with_mikktspace(&mesh).unwrap_or(mesh)));
    }
    mesh.uvs = vec![Vec2::ZERO; count];
    Ok(Some(mesh))
}

fn srgb3(c: [f32; 3]) -> Vec3 {
    Vec3::new(srgb_to_linear(c[0]), srgb_to_linear(c[1]), srgb_to_linear(c[2]))
}

/// A texture statement's options and file name (`-bm 0.5 -s 2 2 bump.png`).
#[derive(Debug, Default, PartialEq)]
struct TexStatement {
    file: String,
    bump_multiplier: Option<f32>,
    clamp: bool,
    offset: Option<Vec2>,
    scale: Option<Vec2>,
}

fn parse_tex_statement(s: &str) -> Result<TexStatement, String> {
    let mut out = TexStatement::default();
    let words: Vec<&str> = s.split_whitespace().collect();
    let mut i = 0;
    let number = |w: Option<&&str>, opt: &str| -> Result<f32, String> {
        w.and_then(|w| w.parse::<f32>().ok())
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("option {opt} needs a number"))
    };
    while i < words.len() && words[i].starts_with('-') && words[i].len() > 1 {
        let opt = words[i];
        i += 1;
        match opt {
            "-bm" => {
                out.bump_multiplier = Some(number(words.get(i), opt)?);
                i += 1;
            }
            "-clamp" => {
                out.clamp = words.get(i) == Some(&"on");
                i += 1;
            }
            "-o" | "-s" | "-t" => {
                let mut v = Vec::new();
                while v.len() < 3 && words.get(i).is_some_and(|w| w.parse::<f32>().is_ok()) {
                    v.push(number(words.get(i), opt)?);
                    i += 1;
                }
                if v.is_empty() {
                    return Err(format!("option {opt} needs numbers"));
                }
                let uv = Vec2::new(v[0], v.get(1).copied().unwrap_or(if opt == "-s" { 1.0 } else { 0.0 }));
                match opt {
                    "-o" => out.offset = Some(uv),
                    "-s" => out.scale = Some(uv),
                    _ => {}
                }
            }
            "-mm" => i += 2,
            "-blendu" | "-blendv" | "-boost" | "-cc" | "-texres" | "-imfchan" | "-type" => i += 1,
            _ => return Err(format!("unknown texture option {opt}")),
        }
    }
    if i >= words.len() {
        return Err("no texture file named".into());
    }
    out.file = words[i..].join(" ");
    Ok(out)
}

/// Builds a Phong material from one MTL material.
fn mtl_material(
    m: &tobj::Material,
    file: &MtlFile,
    root: &Path,
    options: &LoadOptions,
    textures: &mut HashMap<(PathBuf, bool), Arc<Texture>>,
    warnings: &mut Vec<String>,
    budget: &MemoryBudget,
) -> Result<Material, AssetError> {
    let mut out = Material { name: m.name.clone(), ..Material::default() };
    // Lines are searched after the material's `newmtl`.
    let start = file
        .text
        .lines()
        .position(|l| {
            let mut w = l.split_whitespace();
            w.next() == Some("newmtl") && l.trim_start()[6..].trim() == m.name
        })
        .unwrap_or(0);
    let section: String = file.text.lines().skip(start).collect::<Vec<_>>().join("\n");
    let at = |keyword: &str, value: &str| -> String {
        let line = line_of(&section, keyword, value).map(|l| l + start);
        match line {
            Some(l) => format!("line {l}: {keyword}"),
            None => keyword.to_string(),
        }
    };
    if let Some(c) = m.diffuse {
        out.color = srgb3(c);
    }
    if let Some(c) = m.specular {
        out.specular = srgb3(c);
    }
    if let Some(c) = m.emissive {
        out.emissive = srgb3(c);
    }
    if let Some(n) = m.shininess.filter(|n| n.is_finite()) {
        out.shininess = n.max(0.0);
    }
    let tr = m.unknown_param.get("Tr").and_then(|t| t.trim().parse::<f32>().ok());
    if let Some(opacity) = m.dissolve.or(tr.map(|t| 1.0 - t)).filter(|o| o.is_finite()) {
        out.opacity = opacity.clamp(0.0, 1.0);
        if out.opacity < 1.0 {
            out.alpha_mode = AlphaMode::Blend;
        }
    }
    let mtl_dir = folder_of(&file.path);
    let mut map = |keyword: &str, value: &str, space: ColorSpace| -> Result<(TextureMap, TexStatement), AssetError> {
        let where_ = at(keyword, value);
        let err = |msg: String| AssetError::new(&file.path, format!("{where_}: {msg}"));
        let st = parse_tex_statement(value).map_err(err)?;
        let opened = match open(root, &mtl_dir, &st.file, options) {
            Ok(o) => o,
            Err(OpenError::Missing(e)) => return Err(err(format!("texture {e}"))),
            Err(OpenError::Refused(e)) => return Err(err(e)),
        };
        let key = (opened.path.clone(), space == ColorSpace::Srgb);
        let texture = match textures.get(&key) {
            Some(t) => t.clone(),
            None => {
                let name = opened.path.display().to_string();
                let bytes = opened.read(crate::input_file::MAX_INPUT_BYTES).map_err(err)?;
                let image = crate::image::decode_image_within(&bytes, &name, budget)
                    .map_err(|e| err(format!("cannot use texture: {e}")))?;
                let t = Texture::from_rgba8(image.width, image.height, &image.pixels, space)
                    .map_err(|e| err(format!("texture '{}': {e}", st.file)))?;
                let t = Arc::new(t);
                textures.insert(key, t.clone());
                t
            }
        };
        let wrap = if st.clamp { Wrap::Clamp } else { Wrap::Repeat };
        let sampler = Sampler { wrap_s: wrap, wrap_t: wrap, ..Sampler::default() };
        let transform = UvTransform {
            offset: st.offset.unwrap_or(Vec2::ZERO),
            repeat: st.scale.unwrap_or(Vec2::ONE),
            ..UvTransform::default()
        };
        // OBJ meshes have one uv set.
        Ok((TextureMap { texture, sampler, transform, channel: 0 }, st))
    };
    if let Some(t) = &m.diffuse_texture {
        out.map = Some(map("map_Kd", t, ColorSpace::Srgb)?.0);
    }
    if let Some(t) = m.unknown_param.get("map_Ke") {
        out.emissive_map = Some(map("map_Ke", t, ColorSpace::Srgb)?.0);
        if m.emissive.is_none() {
            // three.js multiplies the map with `emissive`, black by default; a
            // map without `Ke` would show nothing, so it is white then.
            out.emissive = Vec3::ONE;
        }
    }
    if let Some(t) = &m.normal_texture {
        // tobj reads both `bump` and `map_Bump` into `normal_texture`.
        let keyword = if line_of(&section, "bump", t).is_some() { "bump" } else { "map_Bump" };
        let (tex, st) = map(keyword, t, ColorSpace::Linear)?;
        out.bump_map = Some(tex);
        if let Some(bm) = st.bump_multiplier {
            out.bump_scale = bm;
        }
    }
    if let Some(t) = m.unknown_param.get("norm") {
        out.normal_map = Some(map("norm", t, ColorSpace::Linear)?.0);
    }
    if let Some(t) = &m.dissolve_texture {
        let same = m.diffuse_texture.as_ref().and_then(|d| parse_tex_statement(d).ok()).map(|d| d.file)
            == parse_tex_statement(t).ok().map(|d| d.file);
        if same {
            // The colour map's alpha is the cut-out (the common case): blend with it.
            out.alpha_mode = AlphaMode::Blend;
        } else {
            warnings.push(format!(
                "{}: {}: material '{}': map_d other than the map_Kd image is not supported; ignored",
                file.path.display(),
                at("map_d", t),
                m.name
            ));
        }
    }
    for (keyword, value) in
        [("map_Ks", &m.specular_texture), ("map_Ns", &m.shininess_texture), ("map_Ka", &m.ambient_texture)]
    {
        if let Some(v) = value {
            warnings.push(format!(
                "{}: {}: material '{}': not supported; ignored",
                file.path.display(),
                at(keyword, v),
                m.name
            ));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texture_statements_parse_options_and_names_with_spaces() {
        let st = parse_tex_statement("-bm 0.25 -s 2 3 1 -clamp on my bump.png").unwrap();
        assert_eq!(st.file, "my bump.png");
        assert_eq!(st.bump_multiplier, Some(0.25));
        assert_eq!(st.scale, Some(Vec2::new(2.0, 3.0)));
        assert!(st.clamp);
        assert_eq!(parse_tex_statement("a.png").unwrap().file, "a.png");
        assert!(parse_tex_statement("-bm").is_err());
        assert!(parse_tex_statement("-bm 1").is_err());
    }
}
