//! Packet shadow lookups for 2D maps (directional and spot lights): the same
//! receiver-plane probe, tolerance and filters as [`super::lookup`] and
//! [`super::filter`], with N receivers per call. Light-space positions,
//! slopes, the per-texel receiver depths, the Vogel taps and the bilinear
//! weights are vector operations; only the 2×2 depth fetches are per lane.
//! Cube maps, PCSS and VSM stay on the scalar path ([`LightMaps::visibility`]),
//! called lane by lane.

// Lane loops index several parallel arrays by lane on purpose.
#![allow(clippy::needless_range_loop)]

use glam::Mat4;

use super::LightMaps;
use super::camera::ViewLens;
use super::lookup::MAX_SLOPE;
use super::settings::ShadowType;
use crate::simd::math::sin_cos;
use crate::simd::vector::{F, M, V3};

/// Whether [`LightMaps::visibility_packet`] handles this light and filter in
/// vector form (else the caller runs the scalar lookup per lane).
pub fn packet_filter(maps: &LightMaps, kind: ShadowType) -> bool {
    !maps.is_cube() && matches!(kind, ShadowType::Basic | ShadowType::Pcf | ShadowType::PcfSoft)
}

#[inline(always)]
fn point<const N: usize>(m: &Mat4, p: V3<N>) -> V3<N> {
    let (x, y, z, w) = (m.x_axis, m.y_axis, m.z_axis, m.w_axis);
    V3::new(
        F::splat(w.x) + (p.z * z.x + (p.y * y.x + p.x * x.x)),
        F::splat(w.y) + (p.z * z.y + (p.y * y.y + p.x * x.y)),
        F::splat(w.z) + (p.z * z.z + (p.y * y.z + p.x * x.z)),
    )
}

#[inline(always)]
fn vector<const N: usize>(m: &Mat4, p: V3<N>) -> V3<N> {
    let (x, y, z) = (m.x_axis, m.y_axis, m.z_axis);
    V3::new(
        p.z * z.x + (p.y * y.x + p.x * x.x),
        p.z * z.y + (p.y * y.y + p.x * x.y),
        p.z * z.z + (p.y * y.z + p.x * x.z),
    )
}

/// A packet of receivers prepared for one 2D view (the vector [`super::lookup::Probe`]).
struct Probes<const N: usize> {
    tx: F<N>,
    ty: F<N>,
    depth: F<N>,
    tolerance: F<N>,
    texel: F<N>,
    plane: [F<N>; 3],
    /// Perspective views: n·p (the depth along a texel ray is n·p / q).
    n_dot_p: Option<F<N>>,
}

/// three.js's interleaved gradient noise angle (as `filter::ign_angle`).
#[inline(always)]
fn ign_angle<const N: usize>(x: F<N>, y: F<N>) -> F<N> {
    let f = (x * 0.067_110_56 + y * 0.005_837_15).fract();
    (f * 52.982_918).fract() * std::f32::consts::TAU
}

#[inline(always)]
fn lit<const N: usize>(receiver: F<N>, stored: F<N>) -> F<N> {
    receiver.le(stored).select(F::ONE, F::ZERO)
}

#[inline(always)]
fn lerp<const N: usize>(a: F<N>, b: F<N>, t: F<N>) -> F<N> {
    a + (b - a) * t
}

impl LightMaps {
    /// [`LightMaps::visibility`] for N receivers at world points `p` with the
    /// geometric normal `n`, at GL window positions (`fx`, `fy`); lanes outside
    /// `mask` read 1. Only for lights and filters that [`packet_filter`] accepts.
    #[inline(always)]
    pub fn visibility_packet<const N: usize>(
        &self,
        p: V3<N>,
        n: V3<N>,
        kind: ShadowType,
        fx: F<N>,
        fy: F<N>,
        mask: M<N>,
    ) -> F<N> {
        let to_light = match self.to_light {
            Some(l) => V3::splat(l),
            None => (V3::splat(self.position) - p).normalize_or_zero(),
        };
        let facing = n.dot(to_light).lt(F::ZERO);
        let n = (-n).select(facing, n);
        let p = p + n.scale(F::splat(self.params.normal_bias));
        let v = &self.views[0];
        let pv = point(&v.view, p);
        let nv = vector(&v.view, n).normalize_or_zero();
        let size = v.size as f32;
        let depth = -pv.z;
        let (nx, ny, ray) = match v.lens {
            ViewLens::Orthographic { left, right, top, bottom } => (
                (pv.x - F::splat(left)) * 2.0 / F::splat(right - left) - F::ONE,
                (pv.y - F::splat(bottom)) * 2.0 / F::splat(top - bottom) - F::ONE,
                V3::new(F::ZERO, F::ZERO, F::splat(-1.0)),
            ),
            ViewLens::Perspective { tan_half } => {
                let s = depth * tan_half;
                let ray = pv.normalize_or(V3::new(F::ZERO, F::ZERO, F::splat(-1.0)));
                (pv.x / s, pv.y / s, ray)
            }
        };
        let tx = (nx * 0.5 + F::splat(0.5)) * size;
        let ty = (F::splat(0.5) - ny * 0.5) * size;
        let cos = nv.dot(ray).abs().max(F::splat(1e-6));
        let tan = ((F::ONE - cos * cos).max(F::ZERO).sqrt() / cos).min(F::splat(MAX_SLOPE));
        let s = &self.params;
        let (texel, bias_world) = match v.lens {
            ViewLens::Orthographic { left, right, .. } => {
                (F::splat((right - left) / size), F::splat(s.bias * (v.far - v.near)))
            }
            ViewLens::Perspective { tan_half } => (
                depth.max(F::splat(v.near)) * 2.0 * tan_half / F::splat(size),
                F::splat(s.bias) * depth * depth * (v.far - v.near) / F::splat(v.far * v.near),
            ),
        };
        let tolerance = texel * s.slope_bias * (tan + F::ONE) - bias_world;
        let (plane, n_dot_p) = match v.lens {
            ViewLens::Orthographic { left, right, top, bottom } => {
                let k = F::splat(-1.0) / nv.z;
                let a = (nv.dot(pv) - nv.x * left - nv.y * top) * k;
                let (w, h) = (F::splat(right - left), F::splat(top - bottom));
                ([a, -nv.x * w / F::splat(size) * k, nv.y * h / F::splat(size) * k], None)
            }
            ViewLens::Perspective { tan_half } => {
                let d0 = (nv.y - nv.x) * tan_half - nv.z;
                let sz = F::splat(size);
                ([d0, nv.x * 2.0 * tan_half / sz, -(nv.y * 2.0) * tan_half / sz], Some(nv.dot(pv)))
            }
        };
        let probes = Probes { tx, ty, depth, tolerance, texel, plane, n_dot_p };
        // Outside the light's frustum or the map: lit (three.js).
        let inside = depth.ge(F::splat(v.near))
            & depth.le(F::splat(v.far))
            & tx.ge(F::ZERO)
            & ty.ge(F::ZERO)
            & tx.le(F::splat(size))
            & ty.le(F::splat(size));
        let active = inside & mask;
        if !active.any() {
            return F::ONE;
        }
        let radius = self.params.radius.max(0.0);
        let phi = ign_angle(fx, fy);
        let vis = match kind {
            ShadowType::Basic => self.compare_packet(&probes, tx.floor(), ty.floor(), active),
            ShadowType::PcfSoft => self.pcf_packet(&probes, 16, 2.0 * radius + 1.0, phi, active),
            // PCF, and VSM where no moments exist (as `filtered`).
            _ => self.pcf_packet(&probes, 5, radius, phi, active),
        };
        active.select(vis, F::ONE)
    }

    /// Percentage-closer filtering (as `filter::pcf`): `taps` bilinear compares
    /// on the Vogel disk of `radius` texels rotated by `phi`.
    #[inline(always)]
    fn pcf_packet<const N: usize>(&self, pr: &Probes<N>, taps: usize, radius: f32, phi: F<N>, mask: M<N>) -> F<N> {
        let (s, c) = sin_cos(phi);
        let mut sum = F::ZERO;
        for &(x, y) in super::filter::vogel_disk(taps) {
            let ox = F::splat(x) * c - F::splat(y) * s;
            let oy = F::splat(x) * s + F::splat(y) * c;
            sum += self.bilinear_packet(pr, pr.tx + ox * radius, pr.ty + oy * radius, mask);
        }
        sum / F::splat(taps as f32)
    }

    /// The receiver depth at texel centre (cx, cy) minus the tolerance, kept
    /// within MAX_SLOPE texels of the receiver (as `plane_depth`); `reach`
    /// is the clamp distance in texels.
    #[inline(always)]
    fn receiver_at<const N: usize>(pr: &Probes<N>, q: F<N>, lo: F<N>, hi: F<N>) -> F<N> {
        let t = match pr.n_dot_p {
            Some(ndp) => ndp / q,
            None => q,
        };
        // max/min, not clamp: a ray parallel to the plane (±inf, NaN) lands on a bound.
        t.max(lo).min(hi) - pr.tolerance
    }

    /// One nearest compare at texel (ix, iy) (`ShadowType::Basic`).
    #[inline(always)]
    fn compare_packet<const N: usize>(&self, pr: &Probes<N>, ix: F<N>, iy: F<N>, mask: M<N>) -> F<N> {
        let (cx, cy) = (ix + F::splat(0.5), iy + F::splat(0.5));
        let q = pr.plane[0] + pr.plane[1] * cx + pr.plane[2] * cy;
        let reach = pr.texel * MAX_SLOPE * ((F::ONE + (cx - pr.tx).abs()) + (cy - pr.ty).abs());
        let (lo, hi) = (pr.depth - reach, pr.depth + reach);
        let t = match pr.n_dot_p {
            Some(ndp) => ndp / q,
            None => q,
        };
        // As `plane_depth`: a non-finite intersection falls back to the receiver's depth.
        let d = t.is_finite().select(t.max(lo).min(hi), pr.depth) - pr.tolerance;
        let map = &self.maps[0];
        let mut stored = [f32::INFINITY; N];
        let (xi, yi) = (ix.to_i32(), iy.to_i32());
        for (i, s) in stored.iter_mut().enumerate() {
            if mask.lane(i) {
                *s = map.texel(xi.0[i], yi.0[i]);
            }
        }
        lit(d, F(stored))
    }

    /// Bilinear blend of the four compares around (tx, ty) (as `bilinear`).
    #[inline(always)]
    fn bilinear_packet<const N: usize>(&self, pr: &Probes<N>, tx: F<N>, ty: F<N>, mask: M<N>) -> F<N> {
        let (u, v) = (tx - F::splat(0.5), ty - F::splat(0.5));
        let (x0, y0) = (u.floor(), v.floor());
        let (fx, fy) = (u - x0, v - y0);
        let (cx, cy) = (x0 + F::splat(0.5), y0 + F::splat(0.5));
        let q00 = pr.plane[0] + pr.plane[1] * cx + pr.plane[2] * cy;
        let (p1, p2) = (pr.plane[1], pr.plane[2]);
        let reach = pr.texel * MAX_SLOPE * ((F::splat(2.0) + (cx - pr.tx).abs()) + (cy - pr.ty).abs());
        let (lo, hi) = (pr.depth - reach, pr.depth + reach);
        let d00 = Self::receiver_at(pr, q00, lo, hi);
        let d10 = Self::receiver_at(pr, q00 + p1, lo, hi);
        let d01 = Self::receiver_at(pr, q00 + p2, lo, hi);
        let d11 = Self::receiver_at(pr, q00 + p1 + p2, lo, hi);
        let map = &self.maps[0];
        let mut s = [[f32::INFINITY; N]; 4];
        let (xi, yi) = (x0.to_i32(), y0.to_i32());
        for i in 0..N {
            if mask.lane(i) {
                let q = map.quad(xi.0[i], yi.0[i]);
                for k in 0..4 {
                    s[k][i] = q[k];
                }
            }
        }
        let top = lerp(lit(d00, F(s[0])), lit(d10, F(s[1])), fx);
        let bottom = lerp(lit(d01, F(s[2])), lit(d11, F(s[3])), fx);
        lerp(top, bottom, fy)
    }
}
