//! glTF animations: which one a user asks for, its channels read and
//! checked, and each channel sampled at a time (glTF 2.0 §3.11 and Appendix
//! C: step, linear with slerp for rotations, cubic-spline Hermite).
//! Before the first keyframe a channel holds its first value, after the
//! last its last (the spec's clamping; three.js's `AnimationMixer` with
//! `LoopOnce` and `clampWhenFinished` shows the same).

use glam::{Quat, Vec4};
use gltf::animation::{Interpolation, Property};

use super::accessor;
use crate::memory_budget::MemoryBudget;

/// An animation as a user names it: by name, or by index where no animation has that name.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum AnimationRef {
    /// The name (`--animation Walk`, `animation = "Walk"`); an integer text
    /// that names no animation is taken as an index.
    Name(String),
    /// Index into the file's animations (`animation = 1` in a scene file).
    Index(usize),
}

impl std::fmt::Display for AnimationRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AnimationRef::Name(n) => write!(f, "'{n}'"),
            AnimationRef::Index(i) => write!(f, "{i}"),
        }
    }
}

/// The animations' names as shown to users (`animations[K]` for an unnamed one).
pub fn names(doc: &gltf::Document) -> Vec<String> {
    doc.animations().map(|a| a.name().map_or_else(|| format!("animations[{}]", a.index()), str::to_string)).collect()
}

/// The file's animations as an error's tail: "the file has 2 animations: 0 'Walk', 1 (unnamed)".
fn known(doc: &gltf::Document) -> String {
    let list: Vec<String> = doc
        .animations()
        .map(|a| a.name().map_or_else(|| format!("{} (unnamed)", a.index()), |n| format!("{} '{n}'", a.index())))
        .collect();
    match list.len() {
        0 => "the file has no animations".to_string(),
        1 => format!("the file has 1 animation: {}", list[0]),
        n => format!("the file has {n} animations: {}", list.join(", ")),
    }
}

/// The index of the animation `which` names.
pub fn resolve(doc: &gltf::Document, which: &AnimationRef) -> Result<usize, String> {
    let count = doc.animations().len();
    match which {
        AnimationRef::Index(i) if *i < count => Ok(*i),
        AnimationRef::Index(i) => Err(format!("animation index {i} is out of range ({})", known(doc))),
        AnimationRef::Name(name) => {
            if let Some(a) = doc.animations().find(|a| a.name() == Some(name.as_str())) {
                return Ok(a.index());
            }
            match name.parse::<usize>() {
                Ok(i) if i < count => Ok(i),
                Ok(i) => Err(format!("animation index {i} is out of range ({})", known(doc))),
                Err(_) => Err(format!("no animation is named '{name}' ({})", known(doc))),
            }
        }
    }
}

/// What a channel drives on its node.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    Translation,
    Rotation,
    Scale,
    /// Morph target weights, one per target of the node's mesh.
    Weights,
}

/// One channel, read: keyframe times and values, `width` floats per value.
#[derive(Clone, Debug)]
pub struct Channel {
    pub node: usize,
    pub target: Target,
    interpolation: Interpolation,
    times: Vec<f32>,
    /// Per keyframe: the value (step, linear) or in-tangent, value, out-tangent (cubic spline).
    values: Vec<f32>,
    width: usize,
}

/// A read animation: its channels and the time span they cover.
#[derive(Clone, Debug)]
pub struct Clip {
    pub channels: Vec<Channel>,
    /// First and last keyframe time over all channels, seconds.
    pub start: f32,
    pub end: f32,
}

/// Morph targets of the node's mesh (the most any of its primitives has).
pub fn target_count(node: &gltf::Node) -> usize {
    node.mesh().map_or(0, |m| m.primitives().map(|p| p.morph_targets().len()).max().unwrap_or(0))
}

/// Reads animation `index` of `doc`: every channel's accessors, checked.
pub fn read(doc: &gltf::Document, index: usize, buffers: &[Vec<u8>], budget: &MemoryBudget) -> Result<Clip, String> {
    let anim = doc.animations().nth(index).ok_or_else(|| format!("animations[{index}] does not exist"))?;
    let mut channels = Vec::new();
    let (mut start, mut end) = (f32::INFINITY, f32::NEG_INFINITY);
    for (ci, ch) in anim.channels().enumerate() {
        let at = format!("animations[{index}].channels[{ci}]");
        let node = ch.target().node();
        let sampler = ch.sampler();
        let (target, width) = match ch.target().property() {
            Property::Translation => (Target::Translation, 3),
            Property::Rotation => (Target::Rotation, 4),
            Property::Scale => (Target::Scale, 3),
            Property::MorphTargetWeights => (Target::Weights, target_count(&node)),
        };
        if width == 0 {
            return Err(format!(
                "{at}: animates the morph weights of nodes[{}], whose mesh has no morph targets",
                node.index()
            ));
        }
        let input = sampler.input();
        let times: Vec<f32> = accessor::read_f32::<1>(&input, buffers, budget)
            .map_err(|e| format!("{at}: input: {e}"))?
            .into_iter()
            .map(|[t]| t)
            .collect();
        if times.is_empty() {
            return Err(format!("{at}: input accessors[{}] has no keyframes", input.index()));
        }
        if let Some(k) = times.iter().position(|t| !t.is_finite()) {
            return Err(format!("{at}: keyframe time {k} is {}; times must be finite seconds", times[k]));
        }
        if let Some(k) = times.windows(2).position(|w| w[1] < w[0]) {
            return Err(format!(
                "{at}: keyframe times decrease at {} ({} after {}); they must increase",
                k + 1,
                times[k + 1],
                times[k]
            ));
        }
        let interpolation = sampler.interpolation();
        let per_key = if interpolation == Interpolation::CubicSpline { 3 } else { 1 };
        let output = sampler.output();
        let values = read_values(&output, target, buffers, budget).map_err(|e| format!("{at}: output: {e}"))?;
        let expected = times.len() * per_key * width;
        if values.len() != expected {
            let tangents = if per_key == 3 { " × 3 (in-tangent, value, out-tangent)" } else { "" };
            let (count, what) = match target {
                Target::Weights => {
                    (values.len(), format!("{} keyframes{tangents} × {width} morph targets", times.len()))
                }
                _ => (values.len() / width, format!("{} keyframes{tangents}", times.len())),
            };
            return Err(format!(
                "{at}: output accessors[{}] has {count} elements; {what} need {}",
                output.index(),
                expected / if target == Target::Weights { 1 } else { width }
            ));
        }
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(format!("{at}: output value {k} is {}; values must be finite", values[k]));
        }
        start = start.min(times[0]);
        end = end.max(times[times.len() - 1]);
        channels.push(Channel { node: node.index(), target, interpolation, times, values, width });
    }
    if channels.is_empty() {
        (start, end) = (0.0, 0.0);
    }
    Ok(Clip { channels, start, end })
}

/// An output accessor as flat floats: vec3/vec4 elements for TRS, scalars for weights.
fn read_values(
    output: &gltf::Accessor,
    target: Target,
    buffers: &[Vec<u8>],
    budget: &MemoryBudget,
) -> Result<Vec<f32>, String> {
    Ok(match target {
        Target::Translation | Target::Scale => {
            accessor::read_f32::<3>(output, buffers, budget)?.into_iter().flatten().collect()
        }
        Target::Rotation => accessor::read_f32::<4>(output, buffers, budget)?.into_iter().flatten().collect(),
        Target::Weights => accessor::read_f32::<1>(output, buffers, budget)?.into_iter().flatten().collect(),
    })
}

impl Channel {
    /// Keyframe `k`'s value (the middle element of a cubic-spline triple).
    fn value(&self, k: usize) -> &[f32] {
        let at =
            if self.interpolation == Interpolation::CubicSpline { (3 * k + 1) * self.width } else { k * self.width };
        &self.values[at..at + self.width]
    }

    /// Keyframe `k`'s in-tangent (a) and out-tangent (b), cubic spline only.
    fn tangents(&self, k: usize) -> (&[f32], &[f32]) {
        let w = self.width;
        (&self.values[3 * k * w..3 * k * w + w], &self.values[(3 * k + 2) * w..(3 * k + 2) * w + w])
    }

    /// The channel's value at `t` seconds, `width` floats (a rotation is a unit quaternion x, y, z, w).
    pub fn sample(&self, t: f32) -> Vec<f32> {
        let n = self.times.len();
        let last = n - 1;
        if t <= self.times[0] || n == 1 {
            return self.finish(self.value(0).to_vec());
        }
        if t >= self.times[last] {
            return self.finish(self.value(last).to_vec());
        }
        // The keyframe interval [t_k, t_k+1) holding t; t_k+1 > t_k since t_k <= t < t_k+1.
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let dt = t1 - t0;
        let u = (t - t0) / dt;
        let out = match self.interpolation {
            Interpolation::Step => self.value(k).to_vec(),
            Interpolation::Linear if self.target == Target::Rotation => {
                let q = |v: &[f32]| Quat::from_vec4(Vec4::from_slice(v));
                // glTF Appendix C: spherical linear interpolation along the shorter arc.
                slerp(q(self.value(k)), q(self.value(k + 1)), u).to_array().to_vec()
            }
            Interpolation::Linear => {
                self.value(k).iter().zip(self.value(k + 1)).map(|(&a, &b)| a + (b - a) * u).collect()
            }
            Interpolation::CubicSpline => {
                // glTF Appendix C: p(u) = (2u³-3u²+1)v_k + (u³-2u²+u)·dt·b_k + (-2u³+3u²)v_k+1 + (u³-u²)·dt·a_k+1.
                let (u2, u3) = (u * u, u * u * u);
                let (h00, h10, h01, h11) =
                    (2.0 * u3 - 3.0 * u2 + 1.0, u3 - 2.0 * u2 + u, -2.0 * u3 + 3.0 * u2, u3 - u2);
                let (_, b) = self.tangents(k);
                let (a, _) = self.tangents(k + 1);
                let (v0, v1) = (self.value(k), self.value(k + 1));
                (0..self.width).map(|i| h00 * v0[i] + h10 * dt * b[i] + h01 * v1[i] + h11 * dt * a[i]).collect()
            }
        };
        self.finish(out)
    }

    /// Rotations come out as unit quaternions (a cubic spline's need not be, glTF Appendix C).
    fn finish(&self, mut v: Vec<f32>) -> Vec<f32> {
        if self.target == Target::Rotation {
            let q = Quat::from_vec4(Vec4::from_slice(&v));
            let q = if q.length_squared() > 0.0 { q.normalize() } else { Quat::IDENTITY };
            v = q.to_array().to_vec();
        }
        v
    }
}

/// Slerp as glTF Appendix C writes it: the shorter arc, linear (then
/// normalized) when the two are nearly equal.
pub fn slerp(a: Quat, b: Quat, u: f32) -> Quat {
    let mut d = a.dot(b);
    let b = if d < 0.0 {
        d = -d;
        -b
    } else {
        b
    };
    if d > 0.9995 {
        return (a * (1.0 - u) + b * u).normalize();
    }
    let theta = d.acos();
    let s = theta.sin();
    a * (((1.0 - u) * theta).sin() / s) + b * ((u * theta).sin() / s)
}
