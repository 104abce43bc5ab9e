//! The node graph at one moment: every node's local transform and morph
//! weights, from the file (the rest pose three.js shows without an
//! animation) or with an animation's channels sampled at a time, and every
//! node's world matrix (skins need the joints' wherever they sit in the graph).

use glam::{Mat4, Quat, Vec3};

use super::animation::{Clip, Target};

/// Local transforms, morph weights and world matrices of all nodes, by node index.
pub struct NodePose {
    pub local: Vec<Mat4>,
    /// Morph weights per node: the animation's, else the node's `weights`,
    /// else its mesh's, else zeros (glTF 2.0 §3.7.2.3).
    pub weights: Vec<Vec<f32>>,
    pub world: Vec<Mat4>,
}

/// Deepest hierarchy followed for world matrices (the scene walk refuses deeper).
const MAX_DEPTH: usize = 256;

impl NodePose {
    /// The pose of `doc`'s nodes with `clip` (if any) sampled at `time` seconds.
    pub fn new(doc: &gltf::Document, clip: Option<(&Clip, f32)>) -> NodePose {
        let nodes: Vec<gltf::Node> = doc.nodes().collect();
        let mut trs: Vec<Option<(Vec3, Quat, Vec3)>> = vec![None; nodes.len()];
        let mut local: Vec<Mat4> = nodes.iter().map(|n| Mat4::from_cols_array_2d(&n.transform().matrix())).collect();
        let mut weights: Vec<Vec<f32>> = nodes
            .iter()
            .map(|n| {
                let count = super::animation::target_count(n);
                let given = n.weights().or_else(|| n.mesh().and_then(|m| m.weights()));
                given.map_or_else(|| vec![0.0; count], <[f32]>::to_vec)
            })
            .collect();
        if let Some((clip, t)) = clip {
            for ch in &clip.channels {
                let Some(slot) = trs.get_mut(ch.node) else { continue };
                let v = ch.sample(t);
                // A channel animates TRS; a node given as a matrix is decomposed
                // first, as three.js's GLTFLoader does for every node.
                let (mut tr, mut r, mut s) = slot.unwrap_or_else(|| {
                    let (s, r, t) = nodes[ch.node].transform().decomposed();
                    (Vec3::from_array(s), Quat::from_array(r), Vec3::from_array(t))
                });
                match ch.target {
                    Target::Translation => tr = Vec3::from_slice(&v),
                    Target::Rotation => r = Quat::from_slice(&v),
                    Target::Scale => s = Vec3::from_slice(&v),
                    Target::Weights => {
                        weights[ch.node] = v;
                        continue;
                    }
                }
                *slot = Some((tr, r, s));
            }
            for (i, t) in trs.iter().enumerate() {
                if let Some((tr, r, s)) = *t {
                    // `decomposed` gives (translation, rotation, scale); T * R * S (glTF 2.0 §3.5.3).
                    local[i] = Mat4::from_scale_rotation_translation(s, r, tr);
                }
            }
        }
        let world = world_matrices(&nodes, &local);
        NodePose { local, weights, world }
    }
}

/// World matrices from the parentless nodes down; a node the walk never
/// reaches (a cycle, which the scene walk refuses) keeps its local matrix.
fn world_matrices(nodes: &[gltf::Node], local: &[Mat4]) -> Vec<Mat4> {
    let mut has_parent = vec![false; nodes.len()];
    for n in nodes {
        for c in n.children() {
            if let Some(p) = has_parent.get_mut(c.index()) {
                *p = true;
            }
        }
    }
    let mut world = local.to_vec();
    let mut done = vec![false; nodes.len()];
    let mut stack: Vec<(usize, Mat4, usize)> =
        (0..nodes.len()).filter(|&i| !has_parent[i]).map(|i| (i, Mat4::IDENTITY, 0)).collect();
    while let Some((i, parent, depth)) = stack.pop() {
        if depth > MAX_DEPTH || std::mem::replace(&mut done[i], true) {
            continue;
        }
        world[i] = parent * local[i];
        for c in nodes[i].children() {
            stack.push((c.index(), world[i], depth + 1));
        }
    }
    world
}
