//! A bounding-volume hierarchy over a mesh's triangles for closest-hit ray
//! queries (median split on the longest axis; slab test; Möller–Trumbore).

use glam::Vec3;

use crate::mesh::Mesh;

#[derive(Clone, Copy, Debug)]
struct Node {
    min: Vec3,
    max: Vec3,
    /// Leaf: first triangle in `order` and count; inner: left child index
    /// (right = left + 1) and count 0.
    start: u32,
    count: u32,
}

/// Triangles of one mesh under a BVH.
pub struct Bvh<'a> {
    mesh: &'a Mesh,
    nodes: Vec<Node>,
    /// Triangle indices, grouped by leaf.
    order: Vec<u32>,
}

/// The closest intersection: triangle, distance along the ray, barycentrics
/// (of vertices 1 and 2; vertex 0 gets 1 - u - v).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Index of the triangle hit (indices `3 * triangle ..` in the mesh).
    pub triangle: u32,
    /// Ray parameter: the hit is at `origin + t * dir`, in units of `dir`'s length.
    pub t: f32,
    /// Barycentric weight of the triangle's vertex 1.
    pub u: f32,
    /// Barycentric weight of the triangle's vertex 2.
    pub v: f32,
}

const LEAF_SIZE: usize = 4;

impl<'a> Bvh<'a> {
    /// Builds the hierarchy over every triangle of `mesh` (leaves of up to
    /// 4 triangles), borrowing the mesh for the queries.
    pub fn new(mesh: &'a Mesh) -> Bvh<'a> {
        let tri = |i: u32| {
            let k = i as usize * 3;
            [0, 1, 2].map(|j| mesh.positions[mesh.indices[k + j] as usize])
        };
        let n = mesh.triangle_count() as u32;
        let centroids: Vec<Vec3> = (0..n).map(|i| tri(i).iter().sum::<Vec3>() / 3.0).collect();
        let mut bvh = Bvh { mesh, nodes: Vec::new(), order: (0..n).collect() };
        if n == 0 {
            return bvh;
        }
        bvh.nodes.push(Node { min: Vec3::ZERO, max: Vec3::ZERO, start: 0, count: n });
        let mut stack = vec![0usize];
        while let Some(index) = stack.pop() {
            let Node { start, count, .. } = bvh.nodes[index];
            let range = start as usize..(start + count) as usize;
            let (mut min, mut max) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
            let (mut cmin, mut cmax) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
            for &t in &bvh.order[range.clone()] {
                for p in tri(t) {
                    min = min.min(p);
                    max = max.max(p);
                }
                cmin = cmin.min(centroids[t as usize]);
                cmax = cmax.max(centroids[t as usize]);
            }
            bvh.nodes[index].min = min;
            bvh.nodes[index].max = max;
            if (count as usize) <= LEAF_SIZE {
                continue;
            }
            let extent = cmax - cmin;
            let axis = if extent.x >= extent.y && extent.x >= extent.z {
                0
            } else if extent.y >= extent.z {
                1
            } else {
                2
            };
            let mid = range.len() / 2;
            bvh.order[range.clone()].select_nth_unstable_by(mid, |&a, &b| {
                centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
            });
            let left = bvh.nodes.len();
            let half = mid as u32;
            bvh.nodes.push(Node { min, max, start, count: half });
            bvh.nodes.push(Node { min, max, start: start + half, count: count - half });
            bvh.nodes[index] = Node { min, max, start: left as u32, count: 0 };
            stack.push(left);
            stack.push(left + 1);
        }
        bvh
    }

    /// The closest hit with `t` in `[t_min, t_max]`, either side of each triangle.
    pub fn closest_hit(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv = dir.recip();
        let mut best: Option<Hit> = None;
        let mut limit = t_max;
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = self.nodes[stack[top] as usize];
            if !slab(node.min, node.max, origin, inv, t_min, limit) {
                continue;
            }
            if node.count == 0 {
                stack[top] = node.start;
                stack[top + 1] = node.start + 1;
                top += 2;
                continue;
            }
            for &t in &self.order[node.start as usize..(node.start + node.count) as usize] {
                let k = t as usize * 3;
                let [a, b, c] = [0, 1, 2].map(|j| self.mesh.positions[self.mesh.indices[k + j] as usize]);
                if let Some((d, u, v)) = intersect(origin, dir, a, b, c)
                    && d >= t_min
                    && d <= limit
                {
                    limit = d;
                    best = Some(Hit { triangle: t, t: d, u, v });
                }
            }
        }
        best
    }
}

#[inline]
fn slab(min: Vec3, max: Vec3, origin: Vec3, inv: Vec3, t_min: f32, t_max: f32) -> bool {
    let t0 = (min - origin) * inv;
    let t1 = (max - origin) * inv;
    let near = t0.min(t1).max_element().max(t_min);
    let far = t0.max(t1).min_element().min(t_max);
    // NaN (a zero direction component on a slab face) counts as a hit: be conservative.
    near <= far || near.is_nan() || far.is_nan()
}

/// Möller–Trumbore ray/triangle intersection, two-sided: (t, u, v).
#[inline]
pub fn intersect(origin: Vec3, dir: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Option<(f32, f32, f32)> {
    let e1 = b - a;
    let e2 = c - a;
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - a;
    let u = s.dot(p) * inv;
    if !(-1e-6..=1.0 + 1e-6).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv;
    if v < -1e-6 || u + v > 1.0 + 1e-6 {
        return None;
    }
    Some((e2.dot(q) * inv, u, v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives::SphereGeometry;

    #[test]
    fn bvh_matches_brute_force() {
        let mesh = SphereGeometry { width_segments: 24, height_segments: 12, ..Default::default() }.mesh();
        let bvh = Bvh::new(&mesh);
        let mut seed = 7u32;
        let mut rnd = || {
            seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
            (seed >> 8) as f32 / (1u32 << 24) as f32 * 2.0 - 1.0
        };
        for _ in 0..200 {
            let origin = Vec3::new(rnd(), rnd(), rnd()) * 2.0;
            let dir = Vec3::new(rnd(), rnd(), rnd()).normalize();
            let brute = (0..mesh.triangle_count())
                .filter_map(|t| {
                    let [a, b, c] = [0, 1, 2].map(|j| mesh.positions[mesh.indices[t * 3 + j] as usize]);
                    intersect(origin, dir, a, b, c).filter(|h| h.0 >= 0.0).map(|h| h.0)
                })
                .fold(f32::INFINITY, f32::min);
            let hit = bvh.closest_hit(origin, dir, 0.0, f32::INFINITY).map_or(f32::INFINITY, |h| h.t);
            assert!((brute - hit).abs() < 1e-5 || brute == hit, "{brute} vs {hit}");
        }
    }
}
