//! KHR_materials_variants: named material sets. The root lists the variants'
//! names; a primitive's `mappings` say which material it takes in which
//! variants, and a primitive without a mapping for the chosen variant keeps
//! its own material (KHR_materials_variants spec, "Schema").

/// The variants' names, in the file's order.
pub fn names(doc: &gltf::Document) -> Vec<String> {
    let Some(ext) = doc.extensions().and_then(|e| e.get("KHR_materials_variants")) else { return Vec::new() };
    let list = ext.get("variants").and_then(|v| v.as_array()).map_or(&[][..], Vec::as_slice);
    list.iter()
        .enumerate()
        .map(|(i, v)| v.get("name").and_then(|n| n.as_str()).map_or_else(|| format!("variants[{i}]"), str::to_string))
        .collect()
}

/// The index of the variant named `name`, or an error listing the known ones.
pub fn resolve(doc: &gltf::Document, name: &str) -> Result<usize, String> {
    let known = names(doc);
    known.iter().position(|n| n == name).ok_or_else(|| {
        if known.is_empty() {
            format!("variant '{name}': the file has no material variants (KHR_materials_variants)")
        } else {
            format!("no material variant is named '{name}'; the file has {}: {}", known.len(), known.join(", "))
        }
    })
}

/// The material `prim` takes in `variant`, if its mappings name one.
pub fn material(prim: &gltf::Primitive, variant: usize, materials: usize) -> Result<Option<usize>, String> {
    let what = "extensions.KHR_materials_variants";
    let Some(ext) = prim.extension_value("KHR_materials_variants") else { return Ok(None) };
    let mappings = ext.get("mappings").and_then(|m| m.as_array()).ok_or(format!("{what}: has no mappings"))?;
    for (i, m) in mappings.iter().enumerate() {
        let variants =
            m.get("variants").and_then(|v| v.as_array()).ok_or(format!("{what}.mappings[{i}]: has no variants"))?;
        if variants.iter().any(|v| v.as_u64() == Some(variant as u64)) {
            let material =
                m.get("material").and_then(|v| v.as_u64()).ok_or(format!("{what}.mappings[{i}]: has no material"))?
                    as usize;
            if material >= materials {
                return Err(format!(
                    "{what}.mappings[{i}]: material {material} does not exist (the file has {materials})"
                ));
            }
            return Ok(Some(material));
        }
    }
    Ok(None)
}
