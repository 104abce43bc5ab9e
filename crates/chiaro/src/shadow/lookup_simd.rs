//! Packet shadow lookups (directional, spot and point lights): the same
//! receiver-plane probe, tolerance and filters as [`super::lookup`] and
//! [`super::filter`], with N receivers per call. Light-space positions,
//! slopes, the per-texel receiver depths, the Vogel taps, the bilinear
//! weights and the 2×2 depth fetches are vector operations. A point light's
//! lanes are grouped by cube face; a tap that leaves its face's core (it must
//! move to the neighbouring face, `LightMaps::tap`) runs the scalar lookup for
//! that lane. PCSS and VSM (with moments) stay on the scalar path
//! ([`LightMaps::visibility`]), called lane by lane.

// Lane loops index several parallel arrays by lane on purpose.
#![allow(clippy::needless_range_loop)]

use glam::Mat4;

use super::LightMaps;
use super::camera::{ShadowView, ViewLens};
use super::lookup::{MAX_SLOPE, Probe};
use crate::scene::ShadowType;
use crate::simd::math::sin_cos;
use crate::simd::vector::{F, I, M, V3};

/// Whether [`LightMaps::visibility_packet`] handles this light and filter in
/// vector form (else the caller runs the scalar lookup per lane).
pub fn packet_filter(maps: &LightMaps, kind: ShadowType) -> bool {
    match kind {
        ShadowType::Basic | ShadowType::Pcf | ShadowType::PcfSoft => true,
        // Without moments (cube maps) VSM filters as PCF (`LightMaps::filtered`).
        ShadowType::Vsm => maps.moments.is_none(),
        ShadowType::Pcss => false,
    }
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

/// Loads `depth[index]` per lane (a vector gather on AVX2 / AVX-512, see
/// [`crate::texture::sample_simd::gather_checked`]); every index must be in range.
#[inline(always)]
fn gather<const N: usize>(depth: &[f32], index: I<N>) -> F<N> {
    crate::texture::sample_simd::gather_checked(depth, index)
}

/// Loads `(depth[index], depth[index + 1])` per lane (one 64-bit gather
/// element per pair on AVX2, see [`crate::texture::sample_simd::gather_pairs_checked`]).
#[inline(always)]
fn gather_pairs<const N: usize>(depth: &[f32], index: I<N>) -> (F<N>, F<N>) {
    crate::texture::sample_simd::gather_pairs_checked(depth, index)
}

/// A packet of receivers prepared for one view (the vector [`Probe`]).
struct Probes<const N: usize> {
    view: usize,
    /// View-space unit normals (for the scalar fallback of cube taps).
    n: V3<N>,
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
impl<const N: usize> Probes<N> {
    /// Lane `i` as the scalar [`Probe`].
    fn lane(&self, i: usize) -> Probe {
        Probe {
            view: self.view,
            n: self.n.lane(i),
            tx: self.tx.0[i],
            ty: self.ty.0[i],
            depth: self.depth.0[i],
            tolerance: self.tolerance.0[i],
            texel: self.texel.0[i],
            plane: [self.plane[0].0[i], self.plane[1].0[i], self.plane[2].0[i]],
            n_dot_p: self.n_dot_p.map(|d| d.0[i]),
        }
    }
}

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
        let phi = ign_angle(fx, fy);
        if !self.is_cube() {
            return self.view_packet(0, p, n, kind, phi, mask);
        }
        // Each lane's cube face (GL's major-axis rule), then one pass per face present.
        let mut face = [0i32; N];
        for i in 0..N {
            face[i] = ShadowView::cube_face(p.lane(i) - self.position) as i32;
        }
        let face = I(face);
        let mut vis = F::ONE;
        let mut left = mask;
        while let Some(first) = (0..N).find(|&i| left.lane(i)) {
            let lanes = left & face.eq(I::splat(face.0[first]));
            vis = lanes.select(self.view_packet(face.0[first] as usize, p, n, kind, phi, lanes), vis);
            left = left & !lanes;
        }
        vis
    }

    /// The lookup of the lanes of `mask` in view `view` (a 2D map, or the
    /// cube face each of them falls in); lanes outside `mask` read 1.
    #[inline(always)]
    fn view_packet<const N: usize>(
        &self,
        view: usize,
        p: V3<N>,
        n: V3<N>,
        kind: ShadowType,
        phi: F<N>,
        mask: M<N>,
    ) -> F<N> {
        let probes = self.probes(view, p, n);
        let (v, size) = (&self.views[view], self.views[view].size as f32);
        let (tx, ty, depth) = (probes.tx, probes.ty, probes.depth);
        // Outside the light's frustum or the map: lit (three.js). A cube
        // face's lanes are inside it by the choice of face.
        let mut inside = depth.ge(F::splat(v.near)) & depth.le(F::splat(v.far));
        if !self.is_cube() {
            inside = inside & tx.ge(F::ZERO) & ty.ge(F::ZERO) & tx.le(F::splat(size)) & ty.le(F::splat(size));
        }
        let active = inside & mask;
        if !active.any() {
            return F::ONE;
        }
        let radius = self.params.radius.max(0.0);
        let vis = match kind {
            ShadowType::Basic => self.tap_packet(&probes, tx, ty, false, active),
            ShadowType::PcfSoft => self.pcf_packet(&probes, 16, 2.0 * radius + 1.0, phi, active),
            // PCF, and VSM where no moments exist (as `filtered`).
            _ => self.pcf_packet(&probes, 5, radius, phi, active),
        };
        active.select(vis, F::ONE)
    }

    /// Receivers at world points `p` (unit normals `n`, facing the light,
    /// normal bias applied) prepared for view `view` (as `LightMaps::probe`).
    #[inline(always)]
    fn probes<const N: usize>(&self, view: usize, p: V3<N>, n: V3<N>) -> Probes<N> {
        let v = &self.views[view];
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
        Probes { view, n: nv, tx, ty, depth, tolerance, texel, plane, n_dot_p }
    }

    /// Percentage-closer filtering (as `filter::pcf`): `taps` bilinear compares
    /// on the Vogel disk of `radius` texels rotated by `phi`. A packet whose
    /// every footprint [`LightMaps::decided_packet`] settles skips the compares.
    #[inline(always)]
    fn pcf_packet<const N: usize>(&self, pr: &Probes<N>, taps: usize, radius: f32, phi: F<N>, mask: M<N>) -> F<N> {
        if !self.is_cube()
            && let Some(vis) = self.decided_packet(pr, taps, radius, mask)
        {
            return vis;
        }
        self.pcf_taps(pr, taps, radius, phi, mask)
    }

    /// The PCF compares themselves (see [`LightMaps::pcf_packet`]).
    #[inline(always)]
    fn pcf_taps<const N: usize>(&self, pr: &Probes<N>, taps: usize, radius: f32, phi: F<N>, mask: M<N>) -> F<N> {
        let (s, c) = sin_cos(phi);
        let mut sum = F::ZERO;
        for &(x, y) in super::filter::vogel_disk(taps) {
            let ox = F::splat(x) * c - F::splat(y) * s;
            let oy = F::splat(x) * s + F::splat(y) * c;
            sum += self.tap_packet(pr, pr.tx + ox * radius, pr.ty + oy * radius, true, mask);
        }
        sum / F::splat(taps as f32)
    }

    /// PCF's result for the lanes of `mask`, when every one of them is
    /// settled by its map window's depth range ([`ShadowMap::ranges`]): the
    /// receiver's depths over the texels its taps can reach all lie at or
    /// above the least stored depth there (every compare lit: exactly 1, as
    /// the taps would sum) or all below the greatest (every compare
    /// shadowed: exactly 0). `None` when some lane is not settled: a
    /// penumbra, a footprint at the map's edge or across a window, or a
    /// receiver plane that is not finite over it. The same bits as
    /// [`LightMaps::pcf_taps`] whenever it answers (tested).
    ///
    /// [`ShadowMap::ranges`]: super::map::ShadowMap::ranges
    #[inline(always)]
    fn decided_packet<const N: usize>(&self, pr: &Probes<N>, taps: usize, radius: f32, mask: M<N>) -> Option<F<N>> {
        let map = &self.maps[pr.view];
        // Every tap's offset is within the disk's outer tap radius, sqrt((n − ½)/n)
        // (`filter::vogel`), times `radius`; the slack covers the rotation's rounding.
        let reach = radius * (((taps as f32 - 0.5) / taps as f32).sqrt() + 1e-4);
        // Texel columns xa..=xb and rows ya..=yb hold every tap's 2×2 footprint.
        let xa = (pr.tx - F::splat(reach + 0.5)).floor();
        let xb = (pr.tx + F::splat(reach - 0.5)).floor() + F::ONE;
        let ya = (pr.ty - F::splat(reach + 0.5)).floor();
        let yb = (pr.ty + F::splat(reach - 0.5)).floor() + F::ONE;
        // Inside the map, so no fetch is clamped (NaN positions fail here).
        let last = F::splat(map.size as f32 - 1.0);
        let inside = xa.ge(F::ZERO) & ya.ge(F::ZERO) & xb.le(last) & yb.le(last);
        if !(inside | !mask).all() {
            return None;
        }
        let (ia, ib) = (xa.to_i32(), xb.to_i32());
        let (ja, jb) = (ya.to_i32(), yb.to_i32());
        // The window of the footprint's first block must reach its last texel.
        let (bx, by) = (ia.shift_right(3), ja.shift_right(3));
        let span = I::splat(2 * super::map::RANGE_BLOCK as i32);
        let fits = (ib - bx.shift_left(3)).lt(span) & (jb - by.shift_left(3)).lt(span);
        let window = by * I::splat(map.blocks() as i32) + bx;
        // Lanes left out read window 0 (their answer is not used).
        let window = (inside & fits).select(window.from_bits(), F::ZERO).to_bits();
        let (stored_lo, stored_hi) = gather_pairs(&map.ranges, window.shift_left(1));
        // The receiver's depth along each texel ray, at the footprint's corner
        // texel centres: linear in (cx, cy) (orthographic), or n·p over a
        // linear q (perspective), so its extremes over the footprint are there.
        let (cx0, cx1) = (xa + F::splat(0.5), xb + F::splat(0.5));
        let (cy0, cy1) = (ya + F::splat(0.5), yb + F::splat(0.5));
        let [p0, p1, p2] = pr.plane;
        let q = [p0 + p1 * cx0 + p2 * cy0, p0 + p1 * cx1 + p2 * cy0, p0 + p1 * cx0 + p2 * cy1, p0 + p1 * cx1 + p2 * cy1];
        // Rounding of the plane's terms (the compares evaluate it another way).
        let terms = p0.abs() + (p1.abs() + p2.abs()) * F::splat(map.size as f32 + 2.0);
        let (t, finite, error) = match pr.n_dot_p {
            None => {
                let finite = q[0].is_finite() & q[1].is_finite() & q[2].is_finite() & q[3].is_finite();
                (q, finite, terms)
            }
            Some(ndp) => {
                // q keeps one sign over the footprint, so n·p / q is monotonic there.
                let positive = q[0].gt(F::ZERO) & q[1].gt(F::ZERO) & q[2].gt(F::ZERO) & q[3].gt(F::ZERO);
                let negative = q[0].lt(F::ZERO) & q[1].lt(F::ZERO) & q[2].lt(F::ZERO) & q[3].lt(F::ZERO);
                let t = [ndp / q[0], ndp / q[1], ndp / q[2], ndp / q[3]];
                let finite = (positive | negative)
                    & t[0].is_finite()
                    & t[1].is_finite()
                    & t[2].is_finite()
                    & t[3].is_finite();
                let q_min = q[0].abs().min(q[1].abs()).min(q[2].abs()).min(q[3].abs());
                let t_max = t[0].abs().max(t[1].abs()).max(t[2].abs()).max(t[3].abs());
                (t, finite, t_max * terms / q_min)
            }
        };
        let t_lo = t[0].min(t[1]).min(t[2]).min(t[3]);
        let t_hi = t[0].max(t[1]).max(t[2]).max(t[3]);
        // Each compare's receiver depth is its clamped t minus the tolerance;
        // the clamp's range always holds the receiver's own depth, so it lies
        // in [min(t, depth), max(t, depth)] − tolerance.
        let margin = (error + pr.depth.abs() + pr.tolerance.abs()) * 1e-5;
        let receiver_lo = t_lo.min(pr.depth) - pr.tolerance - margin;
        let receiver_hi = t_hi.max(pr.depth) - pr.tolerance + margin;
        let sound = inside & fits & finite & pr.texel.is_positive_finite() & margin.is_finite();
        let lit = sound & receiver_hi.le(stored_lo);
        let shadowed = sound & receiver_lo.gt(stored_hi);
        if ((lit | shadowed) | !mask).all() { Some(lit.select(F::ONE, F::ZERO)) } else { None }
    }

    /// A filter tap at texel position (tx, ty) (as `LightMaps::tap`): bilinear
    /// or nearest. On a cube, lanes whose tap leaves the face's core take the
    /// scalar tap, which moves it to the face that sees it.
    #[inline(always)]
    fn tap_packet<const N: usize>(&self, pr: &Probes<N>, tx: F<N>, ty: F<N>, bilinear: bool, mask: M<N>) -> F<N> {
        let mut vis = if bilinear {
            self.bilinear_packet(pr, tx, ty, mask)
        } else {
            self.compare_packet(pr, tx.floor(), ty.floor(), mask)
        };
        if self.is_cube() {
            let v = &self.views[pr.view];
            let (lo, hi) = (F::splat(v.border as f32), F::splat((v.size - v.border) as f32));
            let out = (tx.lt(lo) | ty.lt(lo) | tx.gt(hi) | ty.gt(hi)) & mask;
            if out.any() {
                for i in 0..N {
                    if out.lane(i) {
                        vis.0[i] = self.tap(&pr.lane(i), tx.0[i], ty.0[i], bilinear);
                    }
                }
            }
        }
        vis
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
        let map = &self.maps[pr.view];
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
        // The 2x2 texels, each clamped to the edge as `ShadowMap::quad` does;
        // far-out or NaN positions convert to i32::MIN and clamp to texel 0.
        let map = &self.maps[pr.view];
        let last = map.size as i32 - 1;
        let (xi, yi) = (x0.to_i32(), y0.to_i32());
        let one = I::splat(1);
        let (xa, xb) = (xi.clamp(0, last), (xi.max(I::splat(-1)) + one).clamp(0, last));
        let (ya, yb) = (yi.clamp(0, last), (yi.max(I::splat(-1)) + one).clamp(0, last));
        let row = I::splat(map.size as i32);
        let (ra, rb) = (ya * row, yb * row);
        let _ = mask;
        let (s00, s10, s01, s11) = if last >= 1 {
            // Each row's two texels as one pair (x, x + 1) from x = clamp(x0, 0, last − 1):
            // left of the map both are texel 0 (the pair's first), right of it
            // both are the last texel (the pair's second); the same values as
            // the four clamped fetches, in half the gather elements.
            let x = xi.clamp(0, last - 1);
            let (left, right) = (xi.lt(I::splat(0)), xi.gt(I::splat(last - 1)));
            let (a0, a1) = gather_pairs(&map.depth, ra + x);
            let (b0, b1) = gather_pairs(&map.depth, rb + x);
            (right.select(a1, a0), left.select(a0, a1), right.select(b1, b0), left.select(b0, b1))
        } else {
            (
                gather(&map.depth, ra + xa),
                gather(&map.depth, ra + xb),
                gather(&map.depth, rb + xa),
                gather(&map.depth, rb + xb),
            )
        };
        let top = lerp(lit(d00, s00), lit(d10, s10), fx);
        let bottom = lerp(lit(d01, s01), lit(d11, s11), fx);
        lerp(top, bottom, fy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives::{BoxGeometry, PlaneGeometry};
    use crate::scene::{Light, LightKind, Material, Object, Scene, Transform};
    use crate::shadow::ShadowSet;
    use crate::shadow::camera::ShadowView;
    use glam::Vec3;
    use std::sync::Arc;

    /// A ground plane under a box, lit by a casting directional and spot light.
    fn scene() -> Scene {
        let mut scene = Scene::default();
        scene.materials.push(Material::default());
        let ground = PlaneGeometry { width: 10.0, height: 10.0, width_segments: 1, height_segments: 1 }.mesh();
        let cube = BoxGeometry {
            width: 1.0,
            height: 1.0,
            depth: 1.0,
            width_segments: 1,
            height_segments: 1,
            depth_segments: 1,
        }
        .mesh();
        for (mesh, t) in [
            (ground, Transform { rotation: Vec3::new(-std::f32::consts::FRAC_PI_2, 0.0, 0.0), ..Transform::default() }),
            (
                cube,
                Transform {
                    position: Vec3::new(0.2, 0.8, -0.3),
                    rotation: Vec3::new(0.3, 0.5, 0.0),
                    ..Transform::default()
                },
            ),
        ] {
            scene.objects.push(Object {
                name: String::new(),
                mesh: Arc::new(mesh),
                material: 0,
                transform: t,
                cast_shadow: true,
                receive_shadow: true,
                visible: true,
            });
        }
        let mut sun =
            Light::new(LightKind::Directional { target: Vec3::ZERO }, Vec3::ONE, 1.0, Vec3::new(2.0, 5.0, 1.0));
        sun.cast_shadow = true;
        sun.shadow.map_size = 128;
        sun.shadow.radius = 2.0;
        let mut spot = Light::new(
            LightKind::Spot { target: Vec3::ZERO, angle: 0.7, penumbra: 0.2, distance: 20.0, decay: 2.0 },
            Vec3::ONE,
            10.0,
            Vec3::new(-2.0, 4.0, 2.0),
        );
        spot.cast_shadow = true;
        spot.shadow.map_size = 96;
        // Low over the ground, so receivers fall on the −Y face and the four side faces.
        let mut point = Light::new(
            LightKind::Point { distance: 30.0, decay: 2.0 },
            Vec3::ONE,
            10.0,
            Vec3::new(1.0, 1.6, 0.5),
        );
        point.cast_shadow = true;
        point.shadow.map_size = 48;
        scene.lights = vec![sun, spot, point];
        scene.renderer.shadow_map.enabled = true;
        scene
    }

    /// The packet bilinear compare (paired 64-bit fetches) gives the scalar
    /// `LightMaps::bilinear` on every footprint position across the map,
    /// its edges and beyond them (clamped), and for non-finite positions.
    #[test]
    fn bilinear_footprints_match_the_scalar_compare_at_the_edges() {
        let scene = scene();
        let set = ShadowSet::prepare(&scene, &scene.camera);
        for k in 0..3 {
            let maps = set.direct[k].as_ref().unwrap();
            let size = maps.views[0].size as f32;
            // A receiver on the ground, seen by view 0.
            let probe = maps.probe(0, Vec3::new(0.3, 0.0, -0.2), Vec3::Y);
            let pr = Probes::<8> {
                view: 0,
                n: V3::splat(probe.n),
                tx: F::splat(probe.tx),
                ty: F::splat(probe.ty),
                depth: F::splat(probe.depth),
                tolerance: F::splat(probe.tolerance),
                texel: F::splat(probe.texel),
                plane: probe.plane.map(F::splat),
                n_dot_p: probe.n_dot_p.map(F::splat),
            };
            let mut positions: Vec<f32> = (0..=40).map(|i| -3.0 + (size + 6.0) * i as f32 / 40.0).collect();
            positions.extend([-0.5, 0.0, 0.49, 0.5, 0.51, 1.0, size - 1.0, size - 0.5, size, size + 0.5]);
            // Far out on either side, and NaN (the packet form reads texel 0 there, as the scalar).
            positions.extend([f32::NAN, -1e30, -1e9, 1e9]);
            for &ty in &positions {
                for chunk in positions.chunks(8) {
                    let mut tx = F::splat(size * 0.5);
                    tx.0[..chunk.len()].copy_from_slice(chunk);
                    let got = maps.bilinear_packet(&pr, tx, F::splat(ty), M::ALL);
                    for i in 0..8 {
                        let want = maps.bilinear(&probe, tx.0[i], ty);
                        assert!(
                            (got.0[i] - want).abs() < 1e-6 || (got.0[i].is_nan() && want.is_nan()),
                            "light {k}: ({}, {ty}): {} vs {want}",
                            tx.0[i],
                            got.0[i]
                        );
                    }
                }
            }
        }
    }

    /// Where the window-range decision answers, it gives the PCF taps' own
    /// bits, and it answers most packets away from shadow edges: lit ground
    /// (when the ground casts no shadow of its own) and ground deep in the
    /// box's shadow, on the directional and the spot map, with partial masks.
    #[test]
    fn decided_packets_equal_their_taps() {
        let mut state = 0x5851_F42D_4C95_7F2Du64;
        let mut unit = move || crate::test_rng::unit(&mut state);
        for ground_casts in [false, true] {
            let mut scene = scene();
            scene.objects[0].cast_shadow = ground_casts;
            // Fine maps, so a 16-texel window fits inside the box's shadow.
            scene.lights[0].shadow.map_size = 1024;
            scene.lights[1].shadow.map_size = 1024;
            for kind in [ShadowType::Pcf, ShadowType::PcfSoft] {
                scene.renderer.shadow_map.kind = kind;
                // PCF soft at three.js's default radius (a 3-texel disk, so its footprint fits a window).
                if kind == ShadowType::PcfSoft {
                    scene.lights.iter_mut().for_each(|l| l.shadow.radius = 1.0);
                }
                let set = ShadowSet::prepare(&scene, &scene.camera);
                for k in 0..2 {
                    let maps = set.direct[k].as_ref().unwrap();
                    assert!(!maps.is_cube());
                    let r = maps.params.radius;
                    let (taps, radius) = if kind == ShadowType::PcfSoft { (16, 2.0 * r + 1.0) } else { (5, r) };
                    let (mut lit, mut shadowed, mut open, mut rounds) = (0, 0, 0, 0);
                    for round in 0..3000 {
                        // Eight receivers in a row on the ground, close together
                        // (as a packet's pixels) or spread apart.
                        let start = Vec3::new(unit() * 6.0 - 3.0, 0.0, unit() * 6.0 - 3.0);
                        let step = if round % 5 == 0 { 0.3 } else { 0.01 };
                        let mut p = V3::<8>::ZERO;
                        let mut phi = [0f32; 8];
                        for i in 0..8 {
                            p.set_lane(i, start + Vec3::new(i as f32 * step, 0.0, 0.0));
                            phi[i] = unit() * std::f32::consts::TAU;
                        }
                        let pr = maps.probes(0, p, V3::splat(Vec3::Y));
                        let mask = M::first(if round % 4 == 0 { 3 } else { 8 });
                        let full = maps.pcf_taps(&pr, taps, radius, F(phi), mask);
                        rounds += 1;
                        let Some(vis) = maps.decided_packet(&pr, taps, radius, mask) else {
                            open += 1;
                            continue;
                        };
                        for i in (0..8).filter(|&i| mask.lane(i)) {
                            assert_eq!(vis.0[i].to_bits(), full.0[i].to_bits(), "{kind:?} light {k} lane {i}");
                            if vis.0[i] == 1.0 {
                                lit += 1;
                            } else {
                                shadowed += 1;
                            }
                        }
                    }
                    let what = format!("{kind:?} light {k}, ground casts {ground_casts}: {lit} lit, {shadowed} shadowed lanes, {open} of {rounds} packets open");
                    // Lanes deep in the box's shadow are settled either way.
                    assert!(shadowed > 100, "{what}");
                    if !ground_casts {
                        assert!(lit > rounds * 3, "{what}");
                    }
                }
            }
        }
    }

    /// The packet lookup equals the scalar `LightMaps::visibility` on random
    /// receivers of the ground, for every packet filter, with partial masks,
    /// for a 2D directional and spot map and a point light's cube (lanes on
    /// different faces in one packet, taps crossing face edges); only a
    /// compare sitting exactly on an edge may flip.
    #[test]
    fn packets_match_the_scalar_lookup() {
        let mut scene = scene();
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut unit = move || crate::test_rng::unit(&mut state);
        for kind in [ShadowType::Basic, ShadowType::Pcf, ShadowType::PcfSoft, ShadowType::Vsm] {
            scene.renderer.shadow_map.kind = kind;
            let set = ShadowSet::prepare(&scene, &scene.camera);
            for k in 0..3 {
                let maps = set.direct[k].as_ref().unwrap();
                if kind == ShadowType::Vsm {
                    // 2D maps filter VSM from their moments (scalar); a cube has none and filters as PCF.
                    assert_eq!(packet_filter(maps, kind), maps.is_cube());
                    if !maps.is_cube() {
                        continue;
                    }
                }
                assert!(packet_filter(maps, kind));
                assert_eq!(maps.is_cube(), k == 2);
                let mut faces = [0usize; 6];
                let mut mixed_packets = 0;
                let (mut total, mut differ, mut shadowed) = (0, 0, 0);
                for round in 0..400 {
                    let mut p = V3::<8>::ZERO;
                    let (mut fx, mut fy) = ([0f32; 8], [0f32; 8]);
                    // The ground (normal +Y) around the box, where its shadows fall.
                    let n = Vec3::Y;
                    for i in 0..8 {
                        p.set_lane(i, Vec3::new(unit() * 6.0 - 3.0, 0.0, unit() * 6.0 - 3.0));
                        fx[i] = (unit() * 1920.0).floor() + 0.5;
                        fy[i] = (unit() * 1080.0).floor() + 0.5;
                    }
                    let mask = M::first(if round % 4 == 0 { 3 } else { 8 });
                    if maps.is_cube() {
                        let face = |i: usize| ShadowView::cube_face(p.lane(i) - maps.position);
                        (0..8).for_each(|i| faces[face(i)] += 1);
                        mixed_packets += usize::from((1..8).any(|i| face(i) != face(0)));
                    }
                    let got = maps.visibility_packet(p, V3::splat(n), kind, F(fx), F(fy), mask);
                    for i in 0..8 {
                        if !mask.lane(i) {
                            assert_eq!(got.0[i], 1.0);
                            continue;
                        }
                        let want = maps.visibility(p.lane(i), n, kind, (fx[i], fy[i]));
                        total += 1;
                        if want < 0.5 {
                            shadowed += 1;
                        }
                        // One PCF tap flipping moves the result by 1/taps at most.
                        if (got.0[i] - want).abs() > 1e-4 {
                            differ += 1;
                            assert!((got.0[i] - want).abs() <= 1.0 / 16.0 + 1e-4 || kind == ShadowType::Basic);
                        }
                    }
                }
                assert!(shadowed > total / 50, "{kind:?} light {k}: only {shadowed} of {total} receivers in shadow");
                if maps.is_cube() {
                    // −X, +X, −Y, +Z, −Z all receive, and most packets mix faces.
                    assert!([0, 1, 3, 4, 5].iter().all(|&f| faces[f] > 100), "{faces:?}");
                    assert!(mixed_packets > 100, "{mixed_packets}");
                }
                assert!(differ * 200 < total, "{kind:?} light {k}: {differ} of {total} lookups differ");
            }
        }
    }
}
