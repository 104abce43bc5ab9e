//! Normal-map baking: for each texel of the low-poly mesh's uv layout, a ray
//! starts `max_distance` out along the low surface's (interpolated) normal and
//! travels inwards; the first high-poly surface it meets within twice that
//! distance gives the normal (interpolated vertex normals). The normal is
//! written in the low mesh's MikkTSpace tangent frame (the frame
//! `shade::normal_map::mesh_frame` reads it back in) or in object space.
//! Islands are then dilated by a few texels so mip levels do not pull in
//! the background.

use glam::{Vec2, Vec3, Vec4};
use rayon::prelude::*;

use super::bvh::Bvh;
use crate::mesh::Mesh;
use crate::shade::normal_map::{encode8, mesh_frame};
use crate::tangent::with_mikktspace;

/// Which space baked normals are written in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BakeSpace {
    /// The low mesh's MikkTSpace tangent frame (default; for
    /// [`NormalMapType::Tangent`](crate::NormalMapType::Tangent)).
    #[default]
    Tangent,
    /// The mesh's object space (for [`NormalMapType::Object`](crate::NormalMapType::Object)).
    Object,
}

/// Options for [`bake_normals`]; `Default` is a 1024² tangent-space map,
/// automatic search distance, 4 texels of dilation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BakeOptions {
    /// Map width and height in texels, 1..=16384 (default 1024).
    pub size: u32,
    /// How far from the low surface the high one is searched; `None` = 10% of
    /// the low mesh's bounding-box diagonal.
    pub max_distance: Option<f32>,
    /// Tangent or object space (default tangent).
    pub space: BakeSpace,
    /// Texels of dilation around each uv island (default 4).
    pub dilate: u32,
}

impl Default for BakeOptions {
    fn default() -> Self {
        BakeOptions { size: 1024, max_distance: None, space: BakeSpace::Tangent, dilate: 4 }
    }
}

/// Why a bake could not run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BakeError {
    /// One mesh (`"high-poly"` or `"low-poly"`) has no triangles.
    #[error("the {0} mesh has no triangles")]
    Empty(&'static str),
    /// The low mesh has no uvs to lay the map out with.
    #[error("the low-poly mesh has no uvs; baking needs a uv layout")]
    NoUvs,
    /// The low mesh has no vertex normals to cast rays along.
    #[error("the low-poly mesh has no normals")]
    NoNormals,
    /// A low-mesh uv lies outside the unit square.
    #[error("low-poly uv {uv} of triangle {triangle} is outside [0, 1]; baking needs uvs inside the unit square")]
    UvOutside {
        /// Index of the low-mesh triangle.
        triangle: usize,
        /// The offending uv.
        uv: Vec2,
    },
    /// Two low-mesh triangles cover the same texel centre.
    #[error(
        "low-poly uvs overlap: triangles {first} and {second} both cover texel ({x}, {y}); baking needs a non-overlapping layout"
    )]
    UvOverlap {
        /// The triangle that covered the texel first.
        first: usize,
        /// The triangle that covers it again.
        second: usize,
        /// Texel column.
        x: u32,
        /// Texel row, from the top.
        y: u32,
    },
    /// `BakeOptions::size` outside 1..=16384.
    #[error("map size {0}: must be 1..=16384")]
    Size(u32),
    /// `BakeOptions::max_distance` is not positive and finite.
    #[error("max distance {0}: must be a positive finite number")]
    Distance(f32),
    /// MikkTSpace could not build the low mesh's tangents (tangent-space bakes).
    #[error("low-poly tangents: {0}")]
    Tangents(#[from] crate::tangent::TangentError),
}

/// A baked map: `size * size` unit normals (row 0 at the top of the image)
/// and which texels the low mesh covers (before dilation).
pub struct BakedMap {
    /// Width and height in texels.
    pub size: u32,
    /// `size * size` unit normals in the chosen space, row-major from the top row.
    pub normals: Vec<Vec3>,
    /// Per texel: whether a low triangle covers its centre (before dilation).
    pub covered: Vec<bool>,
    /// Covered texels whose ray found the high mesh; the others (`misses`)
    /// keep the low mesh's own normal.
    pub hits: usize,
    /// Covered texels whose ray missed the high mesh.
    pub misses: usize,
}

impl BakedMap {
    /// 8-bit RGB, `rgb * 2 - 1` encoding.
    pub fn to_rgb8(&self) -> Vec<u8> {
        self.normals.iter().flat_map(|&n| encode8(n)).collect()
    }
}

/// Which low triangle owns each texel centre, with its barycentrics.
fn uv_coverage(low: &Mesh, size: u32) -> Result<Vec<Option<(u32, Vec3)>>, BakeError> {
    let n = size as usize;
    let mut owner: Vec<Option<(u32, Vec3)>> = vec![None; n * n];
    // Texels strictly inside a triangle, to tell overlaps from shared edges.
    let mut strict: Vec<u32> = vec![u32::MAX; n * n];
    for (t, tri) in low.indices.chunks_exact(3).enumerate() {
        let uv = [0, 1, 2].map(|k| low.uvs[tri[k] as usize]);
        for &p in &uv {
            if !(p.x >= -1e-6 && p.x <= 1.0 + 1e-6 && p.y >= -1e-6 && p.y <= 1.0 + 1e-6) {
                return Err(BakeError::UvOutside { triangle: t, uv: p });
            }
        }
        let area = (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]);
        if area.abs() < 1e-12 {
            continue;
        }
        // Texel (x, y) has centre u = (x + 0.5) / n, v = 1 - (y + 0.5) / n.
        let lo = uv[0].min(uv[1]).min(uv[2]);
        let hi = uv[0].max(uv[1]).max(uv[2]);
        let x0 = ((lo.x * size as f32 - 0.5).floor().max(0.0)) as usize;
        let x1 = ((hi.x * size as f32 - 0.5).ceil().max(0.0) as usize).min(n - 1);
        let y0 = (((1.0 - hi.y) * size as f32 - 0.5).floor().max(0.0)) as usize;
        let y1 = ((((1.0 - lo.y) * size as f32 - 0.5).ceil()).max(0.0) as usize).min(n - 1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let p = Vec2::new((x as f32 + 0.5) / size as f32, 1.0 - (y as f32 + 0.5) / size as f32);
                let b1 = (p - uv[0]).perp_dot(uv[2] - uv[0]) / area;
                let b2 = (uv[1] - uv[0]).perp_dot(p - uv[0]) / area;
                let b = Vec3::new(1.0 - b1 - b2, b1, b2);
                let k = y * n + x;
                if b.min_element() > 1e-4 {
                    if strict[k] != u32::MAX {
                        return Err(BakeError::UvOverlap {
                            first: strict[k] as usize,
                            second: t,
                            x: x as u32,
                            y: y as u32,
                        });
                    }
                    strict[k] = t as u32;
                }
                if b.min_element() >= -1e-5 && owner[k].is_none() {
                    owner[k] = Some((t as u32, b));
                }
            }
        }
    }
    Ok(owner)
}

/// Bakes `high`'s normals onto `low`'s uv layout. `progress(rows_done)` is
/// called as rows finish (from worker threads).
pub fn bake_normals(
    high: &Mesh,
    low: &Mesh,
    options: &BakeOptions,
    progress: &(dyn Fn(u32) + Sync),
) -> Result<BakedMap, BakeError> {
    if high.triangle_count() == 0 {
        return Err(BakeError::Empty("high-poly"));
    }
    if low.triangle_count() == 0 {
        return Err(BakeError::Empty("low-poly"));
    }
    if !low.has_uvs() {
        return Err(BakeError::NoUvs);
    }
    if low.normals.len() != low.positions.len() {
        return Err(BakeError::NoNormals);
    }
    if options.size == 0 || options.size > 16384 {
        return Err(BakeError::Size(options.size));
    }
    let size = options.size;
    // Validate the layout on the caller's mesh, then get the MikkTSpace frame.
    uv_coverage(low, size)?;
    let low = with_mikktspace(low)?;
    let owner = uv_coverage(&low, size)?;
    let max_distance = match options.max_distance {
        Some(d) if d > 0.0 && d.is_finite() => d,
        Some(d) => return Err(BakeError::Distance(d)),
        None => {
            let lo = low.positions.iter().fold(Vec3::INFINITY, |a, &p| a.min(p));
            let hi = low.positions.iter().fold(Vec3::NEG_INFINITY, |a, &p| a.max(p));
            ((hi - lo).length() * 0.1).max(1e-6)
        }
    };
    let bvh = Bvh::new(high);
    let n = size as usize;
    let high_normal = |triangle: u32, u: f32, v: f32| {
        let k = triangle as usize * 3;
        let [a, b, c] = [0, 1, 2].map(|j| high.indices[k + j] as usize);
        let face = (high.positions[b] - high.positions[a]).cross(high.positions[c] - high.positions[a]);
        if high.normals.len() == high.positions.len() {
            (high.normals[a] * (1.0 - u - v) + high.normals[b] * u + high.normals[c] * v).normalize_or(face.normalize())
        } else {
            face.normalize()
        }
    };
    let rows: Vec<(Vec<Vec3>, usize, usize)> = (0..n)
        .into_par_iter()
        .map(|y| {
            let mut row = vec![Vec3::Z; n];
            let (mut hits, mut misses) = (0, 0);
            for (x, out) in row.iter_mut().enumerate() {
                let Some((t, b)) = owner[y * n + x] else { continue };
                let k = t as usize * 3;
                let [i0, i1, i2] = [0, 1, 2].map(|j| low.indices[k + j] as usize);
                let w = [b.x, b.y, b.z];
                let lerp = |v: [Vec3; 3]| v[0] * w[0] + v[1] * w[1] + v[2] * w[2];
                let p = lerp([low.positions[i0], low.positions[i1], low.positions[i2]]);
                let normal = lerp([low.normals[i0], low.normals[i1], low.normals[i2]]).normalize_or_zero();
                let tangent: Vec4 = low.tangents[i0] * w[0] + low.tangents[i1] * w[1] + low.tangents[i2] * w[2];
                let found = bvh.closest_hit(p + normal * max_distance, -normal, 0.0, 2.0 * max_distance);
                let target = match found {
                    Some(hit) => {
                        hits += 1;
                        high_normal(hit.triangle, hit.u, hit.v)
                    }
                    None => {
                        misses += 1;
                        normal
                    }
                };
                *out = match options.space {
                    BakeSpace::Object => target,
                    BakeSpace::Tangent => match mesh_frame(normal, tangent) {
                        // Orthonormal frame: its transpose is its inverse.
                        Some(frame) => (frame.transpose() * target).normalize_or(Vec3::Z),
                        None => Vec3::Z,
                    },
                };
            }
            progress(1);
            (row, hits, misses)
        })
        .collect();
    let mut normals = Vec::with_capacity(n * n);
    let (mut hits, mut misses) = (0, 0);
    for (row, h, m) in rows {
        normals.extend(row);
        hits += h;
        misses += m;
    }
    let covered: Vec<bool> = owner.iter().map(Option::is_some).collect();
    if options.space == BakeSpace::Object {
        // Uncovered texels: straight up in object space is as good as any.
        for (n, c) in normals.iter_mut().zip(&covered) {
            if !c {
                *n = Vec3::Z;
            }
        }
    }
    dilate(&mut normals, &covered, n, options.dilate);
    Ok(BakedMap { size, normals, covered, hits, misses })
}

/// Grows covered regions by `passes` texels: each empty texel next to filled
/// ones (8-neighbourhood) takes their normalised mean.
fn dilate(normals: &mut [Vec3], covered: &[bool], n: usize, passes: u32) {
    let mut filled = covered.to_vec();
    for _ in 0..passes {
        let before = filled.clone();
        let source = normals.to_vec();
        for y in 0..n {
            for x in 0..n {
                if before[y * n + x] {
                    continue;
                }
                let mut sum = Vec3::ZERO;
                for (dx, dy) in [(-1i64, -1i64), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx >= 0
                        && ny >= 0
                        && (nx as usize) < n
                        && (ny as usize) < n
                        && before[ny as usize * n + nx as usize]
                    {
                        sum += source[ny as usize * n + nx as usize];
                    }
                }
                if sum != Vec3::ZERO {
                    normals[y * n + x] = sum.normalize_or(Vec3::Z);
                    filled[y * n + x] = true;
                }
            }
        }
    }
}
