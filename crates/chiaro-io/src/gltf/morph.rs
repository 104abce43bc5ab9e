//! Morph targets: a primitive's POSITION, NORMAL and TANGENT displacements
//! added with the node's weights, v = v₀ + Σ wᵢ·dᵢ (glTF 2.0 §3.7.2.2), in
//! the mesh's own space before skinning. Targets with weight 0 are not read.

use glam::{Vec3, Vec4};

use super::accessor;
use crate::memory_budget::MemoryBudget;

/// The mesh-space attributes a morph moves.
pub struct Morphable<'a> {
    pub positions: &'a mut [Vec3],
    pub normals: Option<&'a mut [Vec3]>,
    pub tangents: Option<&'a mut [Vec4]>,
}

/// Adds `weights`' share of each of `prim`'s targets to `v`.
pub fn apply(
    prim: &gltf::Primitive,
    weights: &[f32],
    v: Morphable,
    buffers: &[Vec<u8>],
    budget: &MemoryBudget,
) -> Result<(), String> {
    let targets = prim.morph_targets().len();
    if targets == 0 {
        return Ok(());
    }
    if weights.len() != targets {
        return Err(format!(
            "has {targets} morph targets but its weights (the node's, the mesh's or the animation's) have {} values",
            weights.len()
        ));
    }
    let n = v.positions.len();
    let Morphable { positions, mut normals, mut tangents } = v;
    for (k, (target, &w)) in prim.morph_targets().zip(weights).enumerate() {
        if w == 0.0 {
            continue;
        }
        let read = |a: Option<gltf::Accessor>, what: &str| -> Result<Option<Vec<[f32; 3]>>, String> {
            let Some(a) = a else { return Ok(None) };
            let d = accessor::read_finite::<3>(&a, buffers, &format!("targets[{k}].{what}"), budget)?;
            if d.len() != n {
                return Err(format!("targets[{k}].{what} has {} elements but POSITION has {n}", d.len()));
            }
            Ok(Some(d))
        };
        if let Some(d) = read(target.positions(), "POSITION")? {
            for (p, d) in positions.iter_mut().zip(d) {
                *p += w * Vec3::from_array(d);
            }
        }
        if let (Some(ns), Some(d)) = (normals.as_deref_mut(), read(target.normals(), "NORMAL")?) {
            for (p, d) in ns.iter_mut().zip(d) {
                *p += w * Vec3::from_array(d);
            }
        }
        // TANGENT displacements are xyz; the handedness w stays (glTF 2.0 §3.7.2.2).
        if let (Some(ts), Some(d)) = (tangents.as_deref_mut(), read(target.tangents(), "TANGENT")?) {
            for (p, d) in ts.iter_mut().zip(d) {
                *p += (w * Vec3::from_array(d)).extend(0.0);
            }
        }
    }
    Ok(())
}
