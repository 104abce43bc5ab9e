//! Shadow lookups: a receiver point's depth compared with the map, per texel.
//!
//! Bias: each compare evaluates the receiver's own plane (its geometric normal)
//! at the texel's centre, by intersecting the light ray through that centre with
//! the plane ("receiver plane depth bias", Isidoro, GDC 2006, done with rays so
//! it is exact for perspective maps too). A planar receiver then meets its own
//! stored depth exactly at every texel of every tap, at any incidence, so only a
//! small tolerance is left (`slope_bias` texels × (1 + tan θ)) for rounding and
//! curvature: no acne, and no visible peter-panning. `normal_bias` and `bias`
//! are three.js's and default to 0.

use glam::Vec3;

use crate::shadow::LightMaps;
use crate::shadow::camera::{ShadowView, ViewLens};

/// Largest receiver slope (tan of the incidence angle, about 87°) followed from texel to texel.
pub const MAX_SLOPE: f32 = 20.0;

/// A receiver point prepared for one light view.
#[derive(Clone, Copy, Debug)]
pub struct Probe {
    pub view: usize,
    /// View-space unit normal of the receiver.
    pub n: Vec3,
    /// Continuous texel position and depth along the view axis.
    pub tx: f32,
    pub ty: f32,
    pub depth: f32,
    /// Depth tolerance (world units) subtracted from the receiver before compares.
    pub tolerance: f32,
    /// World size of a texel at the receiver.
    pub texel: f32,
    /// The receiver plane's depth along the light ray through texel position
    /// (cx, cy) is q(cx, cy) = plane[0] + plane[1] cx + plane[2] cy (orthographic
    /// views), or n·p / q(cx, cy) (perspective views, `n_dot_p`): the ray–plane
    /// intersection of `texel_ray`, solved once per probe instead of per compare.
    pub(super) plane: [f32; 3],
    pub(super) n_dot_p: Option<f32>,
}

impl LightMaps {
    /// Prepares world point `p` with unit geometric normal `n` (facing the light).
    pub fn probe(&self, view: usize, p: Vec3, n: Vec3) -> Probe {
        let v = &self.views[view];
        let pv = v.to_view(p);
        let nv = v.view.transform_vector3(n).normalize_or_zero();
        let (tx, ty, depth) = v.to_texel(pv);
        let ray = if v.is_orthographic() { Vec3::NEG_Z } else { pv.normalize_or(Vec3::NEG_Z) };
        let cos = nv.dot(ray).abs().max(1e-6);
        let tan = ((1.0 - cos * cos).max(0.0).sqrt() / cos).min(MAX_SLOPE);
        let texel = v.texel_world(depth);
        let s = &self.params;
        // three.js adds `bias` to window depth. Orthographic window depth is
        // linear, one unit = far − near; a perspective one (spot, cube faces)
        // maps a step Δz at view depth d to Δd = Δz · d² (f − n) / (f n).
        let bias_world = if v.is_orthographic() {
            s.bias * (v.far - v.near)
        } else {
            s.bias * depth * depth * (v.far - v.near) / (v.far * v.near)
        };
        let tolerance = s.slope_bias * texel * (1.0 + tan) - bias_world;
        let size = v.size as f32;
        let (plane, n_dot_p) = match v.lens {
            // Ray origin (left + cx (r−l)/s, top − cy (t−b)/s, 0), direction −Z:
            // t = (n·p − n.x o.x − n.y o.y) / −n.z.
            ViewLens::Orthographic { left, right, top, bottom } => {
                let k = -1.0 / nv.z;
                let a = (nv.dot(pv) - nv.x * left - nv.y * top) * k;
                ([a, -nv.x * (right - left) / size * k, nv.y * (top - bottom) / size * k], None)
            }
            // Ray from the origin along (nx tan, ny tan, −1), nx = 2cx/s − 1, ny = 1 − 2cy/s:
            // t = n·p / n·dir, and n·dir is affine in (cx, cy).
            ViewLens::Perspective { tan_half } => {
                let d0 = (nv.y - nv.x) * tan_half - nv.z;
                ([d0, 2.0 * nv.x * tan_half / size, -2.0 * nv.y * tan_half / size], Some(nv.dot(pv)))
            }
        };
        Probe { view, n: nv, tx, ty, depth, tolerance, texel, plane, n_dot_p }
    }

    /// The receiver plane's depth on the light ray through texel position
    /// (cx, cy), kept within MAX_SLOPE of the receiver's own depth.
    #[inline]
    pub fn plane_depth(&self, probe: &Probe, cx: f32, cy: f32) -> f32 {
        let q = probe.plane[0] + probe.plane[1] * cx + probe.plane[2] * cy;
        let t = match probe.n_dot_p {
            Some(n_dot_p) => n_dot_p / q,
            None => q,
        };
        let reach = MAX_SLOPE * probe.texel * (1.0 + (cx - probe.tx).abs() + (cy - probe.ty).abs());
        if t.is_finite() { t.clamp(probe.depth - reach, probe.depth + reach) } else { probe.depth }
    }

    /// 1 if the receiver is lit at texel (ix, iy) of its view, else 0.
    #[inline]
    pub fn compare(&self, probe: &Probe, ix: i32, iy: i32) -> f32 {
        let stored = self.maps[probe.view].texel(ix, iy);
        let d = self.plane_depth(probe, ix as f32 + 0.5, iy as f32 + 0.5) - probe.tolerance;
        lit(d, stored)
    }

    /// Bilinear blend of the four compares around texel position (tx, ty)
    /// (GL's `sampler2DShadow` with LINEAR filtering). The four receiver depths
    /// come from one plane evaluation and its per-texel steps.
    #[inline]
    pub fn bilinear(&self, probe: &Probe, tx: f32, ty: f32) -> f32 {
        let (u, v) = (tx - 0.5, ty - 0.5);
        let (x0, y0) = (u.floor(), v.floor());
        let (fx, fy) = (u - x0, v - y0);
        let (cx, cy) = (x0 + 0.5, y0 + 0.5);
        let q00 = probe.plane[0] + probe.plane[1] * cx + probe.plane[2] * cy;
        let q = [q00, q00 + probe.plane[1], q00 + probe.plane[2], q00 + probe.plane[1] + probe.plane[2]];
        // One clamp range for the 2x2 footprint (its far corner bounds all four).
        let reach = MAX_SLOPE * probe.texel * (2.0 + (cx - probe.tx).abs() + (cy - probe.ty).abs());
        let (lo, hi) = (probe.depth - reach, probe.depth + reach);
        let d = q.map(|q| {
            let t = match probe.n_dot_p {
                Some(n_dot_p) => n_dot_p / q,
                None => q,
            };
            // max/min, not clamp: a ray parallel to the plane (±inf, NaN) lands on a bound.
            t.max(lo).min(hi) - probe.tolerance
        });
        let stored = self.maps[probe.view].quad(x0 as i32, y0 as i32);
        let top = lerp(lit(d[0], stored[0]), lit(d[1], stored[1]), fx);
        let bottom = lerp(lit(d[2], stored[2]), lit(d[3], stored[3]), fx);
        lerp(top, bottom, fy)
    }

    /// A filter tap at texel position (tx, ty) of the probe's view. On a cube,
    /// a tap that leaves its face's core is moved to the face that sees it (the
    /// receiver plane's point on that ray), so cube shadows have no seams.
    pub fn tap(&self, probe: &Probe, tx: f32, ty: f32, bilinear: bool) -> f32 {
        let view = &self.views[probe.view];
        if self.is_cube() {
            let (lo, hi) = (view.border as f32, (view.size - view.border) as f32);
            if tx < lo || ty < lo || tx > hi || ty > hi {
                let t = self.plane_depth(probe, tx, ty);
                let (o, dir) = view.texel_ray(tx, ty);
                let world = self.inverse_views[probe.view].transform_point3(o + dir * t);
                let face = ShadowView::cube_face(world - self.position);
                if face != probe.view {
                    let world_n = self.inverse_views[probe.view].transform_vector3(probe.n);
                    let mut moved = self.probe(face, world, world_n);
                    moved.tolerance = probe.tolerance;
                    return self.tap(&moved, moved.tx, moved.ty, bilinear);
                }
            }
        }
        if bilinear { self.bilinear(probe, tx, ty) } else { self.compare(probe, tx.floor() as i32, ty.floor() as i32) }
    }
}

/// The compare itself: lit when the receiver is no deeper than the stored
/// caster (an empty texel, +inf, is always lit).
#[inline]
fn lit(receiver: f32, stored: f32) -> f32 {
    if receiver <= stored { 1.0 } else { 0.0 }
}

#[inline]
fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}
