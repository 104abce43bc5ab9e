//! Skins: each vertex moved by the weighted sum of its joints' matrices,
//! M = Σ wᵢ · world(jointᵢ) · inverseBind(jointᵢ) (glTF 2.0 §3.7.3), with
//! up to 8 influences (JOINTS_0/WEIGHTS_0 and JOINTS_1/WEIGHTS_1). The
//! result is in world space: the skinned mesh node's own transform is
//! ignored, as the spec requires. Normals go through M's inverse transpose.

use glam::{Mat3, Mat4, Vec3, Vec4};

use super::accessor;
use crate::memory_budget::MemoryBudget;

/// A skin's joint matrices at a pose: world(joint) · inverseBind, one per joint.
pub fn joint_matrices(
    skin: &gltf::Skin,
    world: &[Mat4],
    buffers: &[Vec<u8>],
    budget: &MemoryBudget,
) -> Result<Vec<Mat4>, String> {
    let at = format!("skins[{}]", skin.index());
    let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
    if joints.is_empty() {
        return Err(format!("{at}: has no joints"));
    }
    let inverse: Vec<Mat4> = match skin.inverse_bind_matrices() {
        Some(a) => {
            let m = accessor::read_finite::<16>(&a, buffers, "inverseBindMatrices", budget)
                .map_err(|e| format!("{at}: {e}"))?;
            if m.len() < joints.len() {
                return Err(format!(
                    "{at}: inverseBindMatrices (accessors[{}]) has {} matrices for {} joints",
                    a.index(),
                    m.len(),
                    joints.len()
                ));
            }
            m.iter().map(Mat4::from_cols_array).collect()
        }
        // Absent: each is the identity (glTF 2.0 §3.7.3.1).
        None => vec![Mat4::IDENTITY; joints.len()],
    };
    joints
        .iter()
        .zip(&inverse)
        .map(|(&j, ib)| world.get(j).map(|w| *w * *ib).ok_or_else(|| format!("{at}: joint node {j} does not exist")))
        .collect()
}

/// One vertex's influences: up to 8 (joint, weight) pairs.
pub type Influences = Vec<[(u32, f32); 8]>;

/// One JOINTS_n / WEIGHTS_n pair as read: 4 joints and 4 weights per vertex.
pub type InfluenceSet = (Vec<[f32; 4]>, Vec<[f32; 4]>);

/// JOINTS_n / WEIGHTS_n pairs (each `count` long) into per-vertex influences,
/// checked against the skin's `joints`. Weights are normalized to sum 1
/// (three.js `normalizeSkinWeights`; a vertex whose weights are all 0 follows
/// its first joint, as there).
pub fn influences(sets: &[InfluenceSet], count: usize, joints: usize) -> Result<Influences, String> {
    let mut out = vec![[(0u32, 0.0f32); 8]; count];
    for (set, (j, w)) in sets.iter().enumerate() {
        if j.len() != count || w.len() != count {
            return Err(format!(
                "JOINTS_{set} has {} elements and WEIGHTS_{set} {}, but POSITION has {count}",
                j.len(),
                w.len()
            ));
        }
        for (v, (slot, (jv, wv))) in out.iter_mut().zip(j.iter().zip(w)).enumerate() {
            for c in 0..4 {
                let (joint, weight) = (jv[c], wv[c]);
                if !weight.is_finite() {
                    return Err(format!("WEIGHTS_{set} element {v} has weight {weight}; weights must be finite"));
                }
                // Quantized weights (Draco's) can dip just below 0: those count as 0.
                let weight = weight.max(0.0);
                // An unused slot may hold any joint; a weighted one must name a joint of the skin.
                if weight > 0.0 && !(joint >= 0.0 && joint.fract() == 0.0 && (joint as usize) < joints) {
                    return Err(format!(
                        "JOINTS_{set} element {v} names joint {joint}, but the skin has {joints} joints (0..{})",
                        joints.saturating_sub(1)
                    ));
                }
                slot[set * 4 + c] = (if weight > 0.0 { joint as u32 } else { 0 }, weight);
            }
        }
    }
    for v in &mut out {
        let sum: f32 = v.iter().map(|p| p.1).sum();
        if sum > 0.0 {
            for p in v.iter_mut() {
                p.1 /= sum;
            }
        } else {
            v[0].1 = 1.0;
        }
    }
    Ok(out)
}

/// Moves mesh-space positions, normals and tangents into world space by
/// their skin matrices. Returns, per vertex, whether its matrix mirrors
/// (negative determinant), which reverses its triangles' winding.
pub fn apply(
    influences: &Influences,
    matrices: &[Mat4],
    positions: &mut [Vec3],
    mut normals: Option<&mut [Vec3]>,
    mut tangents: Option<&mut [Vec4]>,
) -> Vec<bool> {
    let mut mirrored = vec![false; positions.len()];
    for (v, inf) in influences.iter().enumerate() {
        let mut m = Mat4::ZERO;
        for &(j, w) in inf.iter().filter(|p| p.1 > 0.0) {
            m += matrices[j as usize] * w;
        }
        positions[v] = m.transform_point3(positions[v]);
        let linear = Mat3::from_mat4(m);
        let det = linear.determinant();
        mirrored[v] = det < 0.0;
        if let Some(ns) = normals.as_deref_mut() {
            ns[v] = (linear.inverse().transpose() * ns[v]).normalize_or(Vec3::Y);
        }
        if let Some(ts) = tangents.as_deref_mut() {
            let t = ts[v];
            let w = if det < 0.0 { -t.w } else { t.w };
            ts[v] = (linear * t.truncate()).normalize_or_zero().extend(w);
        }
    }
    mirrored
}
