//! The shadow terminator of smooth-shaded low-poly meshes.
//!
//! Shading uses the interpolated vertex normals (a smooth surface), but the
//! shadow map holds the flat facets. Near the smooth terminator a facet can
//! face away from the light while its shading normal still faces it: the map
//! then (rightly, for the facet) says "shadowed", in streaks where the facet
//! is grazing, and lit-looking pixels go dark. The lookup point is therefore
//! moved onto the smooth surface the normals describe: the Phong-tessellation
//! point (Boubekeur & Alexa 2008), moved outward only (Hanika, "Hacking the
//! Shadow Terminator", Ray Tracing Gems II, 2021), and only near the terminator,
//! blended in as Cycles' `shadow_terminator_geometry_offset` does, so facets
//! that clearly face the light (and flat meshes) are looked up as before.

use glam::Vec3;

use crate::simd::vector::{F, V3};

/// Facets whose geometric n·l is above this get no offset (Cycles' default cutoff).
pub const CUTOFF: f32 = 0.1;

/// The triangle's smooth-surface data for the lookup, or `None` where its
/// vertex normals all equal its plane's (a flat triangle: no offset at all).
#[derive(Clone, Copy, Debug)]
pub struct SmoothTriangle {
    pub world: [Vec3; 3],
    /// Unit vertex normals.
    pub normals: [Vec3; 3],
}

impl SmoothTriangle {
    /// `g` is the triangle's unit geometric normal (either orientation).
    pub fn new(world: [Vec3; 3], normals: [Vec3; 3], g: Vec3) -> Option<SmoothTriangle> {
        let normals = normals.map(|n| n.normalize_or_zero());
        // cos 0.1°: normals this close to the plane's move the point by < 2e-6 of the edge.
        let flat = normals.iter().all(|n| n.dot(g).abs() >= 0.999_998_5);
        (!flat && g != Vec3::ZERO).then_some(SmoothTriangle { world, normals })
    }

    /// Phong tessellation's point minus `p`, for barycentrics `w` of `p`:
    /// Σ w_i (π_i(p) − p), π_i the projection onto vertex i's tangent plane,
    /// counting only projections that move `p` outward (Hanika 2021).
    #[inline]
    pub fn offset(&self, w: [f32; 3], p: Vec3) -> Vec3 {
        let mut offset = Vec3::ZERO;
        for ((&v, &n), &w) in self.world.iter().zip(&self.normals).zip(&w) {
            let d = (p - v).dot(n).min(0.0);
            offset -= n * (w * d);
        }
        offset
    }

    /// [`SmoothTriangle::offset`] for N points.
    #[inline(always)]
    pub fn offset_packet<const N: usize>(&self, w: &[F<N>; 3], p: V3<N>) -> V3<N> {
        let mut offset = V3::ZERO;
        for ((&v, &n), &w) in self.world.iter().zip(&self.normals).zip(w) {
            let n = V3::splat(n);
            let d = (p - V3::splat(v)).dot(n).min(F::ZERO);
            offset = offset - n.scale(w * d);
        }
        offset
    }
}

/// One receiver point's smooth-surface offset, with the normals that decide,
/// per light, how much of it a lookup takes.
#[derive(Clone, Copy, Debug)]
pub struct SmoothPoint {
    pub offset: Vec3,
    /// The unit interpolated vertex normal (before normal or bump maps).
    pub normal: Vec3,
    /// The unit geometric normal, on the side of `normal`.
    pub geometric: Vec3,
}

impl SmoothPoint {
    /// `p`'s smooth-surface point on triangle `t` (barycentrics `w`), with its
    /// interpolated normal `normal` and geometric normal `g`.
    #[inline]
    pub fn new(t: &SmoothTriangle, w: [f32; 3], p: Vec3, normal: Vec3, g: Vec3) -> SmoothPoint {
        let geometric = if g.dot(normal) < 0.0 { -g } else { g };
        SmoothPoint { offset: t.offset(w, p), normal, geometric }
    }

    /// The point and receiver-plane normal of the lookup for a light in
    /// direction `to_light`: moved by `amount` of the offset, the plane turned
    /// as far towards the smooth normal (the smooth surface's tangent plane
    /// keeps a convex mesh's other facets behind it, at every filter tap).
    #[inline]
    pub fn lookup(&self, p: Vec3, to_light: Vec3) -> (Vec3, Vec3) {
        let a = amount(self.normal.dot(to_light), self.geometric.dot(to_light));
        (p + self.offset * a, (self.geometric + (self.normal - self.geometric) * a).normalize_or(self.geometric))
    }
}

/// [`SmoothPoint`] for N points of one triangle.
#[derive(Clone, Copy, Debug)]
pub struct SmoothPacket<const N: usize> {
    pub offset: V3<N>,
    pub normal: V3<N>,
    pub geometric: V3<N>,
}

impl<const N: usize> SmoothPacket<N> {
    #[inline(always)]
    pub fn new(t: &SmoothTriangle, w: &[F<N>; 3], p: V3<N>, normal: V3<N>, g: Vec3) -> SmoothPacket<N> {
        let g = V3::splat(g);
        let geometric = (-g).select(g.dot(normal).lt(F::ZERO), g);
        SmoothPacket { offset: t.offset_packet(w, p), normal, geometric }
    }

    #[inline(always)]
    pub fn lookup(&self, p: V3<N>, to_light: V3<N>) -> (V3<N>, V3<N>) {
        let a = amount_packet(self.normal.dot(to_light), self.geometric.dot(to_light));
        let n = self.geometric + (self.normal - self.geometric).scale(a);
        (p + self.offset.scale(a), n.normalize_or(self.geometric))
    }
}

/// How much of the offset a lookup takes (Cycles, `shadow_ray_offset`): all of
/// it where the facet or the smooth normal is near or past the terminator,
/// none where the facet faces the light by more than [`CUTOFF`]. `nl` is the
/// smooth normal's n·l, `ngl` the geometric normal's (oriented like it).
/// Where the smooth normal faces away (n·l ≤ 0) the light adds nothing to the
/// shading, and the facet's own answer is kept (the `shadow` pass shows it).
#[inline]
pub fn amount(nl: f32, ngl: f32) -> f32 {
    if nl <= 0.0 {
        0.0
    } else if nl < CUTOFF { (2.0 - (ngl + nl) / CUTOFF).clamp(0.0, 1.0) } else { (1.0 - ngl / CUTOFF).clamp(0.0, 1.0) }
}

/// [`amount`] for N lanes.
#[inline(always)]
pub fn amount_packet<const N: usize>(nl: F<N>, ngl: F<N>) -> F<N> {
    let near = (F::splat(2.0) - (ngl + nl) / F::splat(CUTOFF)).clamp(0.0, 1.0);
    let far = (F::ONE - ngl / F::splat(CUTOFF)).clamp(0.0, 1.0);
    let a = nl.lt(F::splat(CUTOFF)).select(near, far);
    nl.gt(F::ZERO).select(a, F::ZERO)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_triangle_has_no_smooth_surface() {
        let world = [Vec3::ZERO, Vec3::X, Vec3::Y];
        assert!(SmoothTriangle::new(world, [Vec3::Z; 3], Vec3::Z).is_none());
        assert!(SmoothTriangle::new(world, [Vec3::NEG_Z * 2.0; 3], Vec3::Z).is_none());
    }

    #[test]
    fn on_a_coarse_sphere_the_offset_point_lies_outside_it() {
        // A facet of a unit sphere spanning about 22° (a 16x8 sphere's), normals
        // radial: the Phong point is the vertex at a vertex and outside the
        // sphere elsewhere (edge midpoint of a θ edge: cos(θ/2)(3 − cos θ)/2 > 1),
        // while the facet itself is inside it.
        let v = [Vec3::X, Vec3::new(1.0, 0.4, 0.0).normalize(), Vec3::new(1.0, 0.0, 0.4).normalize()];
        let g = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        let t = SmoothTriangle::new(v, v, g).unwrap();
        for w in [[0.5, 0.5, 0.0], [1.0 / 3.0; 3], [0.2, 0.3, 0.5]] {
            let p = v[0] * w[0] + v[1] * w[1] + v[2] * w[2];
            let q = p + t.offset(w, p);
            assert!(p.length() < 0.99 && q.length() > 1.01, "{w:?}: |p| = {}, |p'| = {}", p.length(), q.length());
            assert!((q - p).dot(g) > 0.0, "moved inward");
            let packet = t.offset_packet::<4>(&w.map(F::splat), V3::splat(p));
            assert_eq!(packet.lane(2), t.offset(w, p));
        }
        assert_eq!(t.offset([1.0, 0.0, 0.0], v[0]), Vec3::ZERO);
        let mid = (v[0] + v[1]) * 0.5;
        let q = mid + t.offset([0.5, 0.5, 0.0], mid);
        let theta = v[0].angle_between(v[1]);
        assert!((q.length() - (theta * 0.5).cos() * (3.0 - theta.cos()) * 0.5).abs() < 1e-5);
    }

    #[test]
    fn the_amount_is_full_past_the_terminator_and_none_on_lit_facets() {
        assert_eq!(amount(0.3, -0.05), 1.0);
        assert_eq!(amount(-0.01, -0.05), 0.0);
        assert_eq!(amount(0.05, 0.02), 1.0);
        assert_eq!(amount(0.5, 0.3), 0.0);
        assert!((amount(0.5, 0.05) - 0.5).abs() < 1e-6);
        for (nl, ngl) in [(0.3f32, -0.05f32), (0.05, 0.02), (0.5, 0.05), (0.08, 0.09), (-0.2, 0.05)] {
            assert_eq!(amount_packet::<4>(F::splat(nl), F::splat(ngl)).0[1], amount(nl, ngl));
        }
    }
}
