//! Shadow filters: how many compares, where, and how they are averaged.
//! Every random rotation is interleaved gradient noise of the pixel position
//! (Jimenez 2014, as three.js r182), so images are deterministic; PCSS uses
//! a fixed, denser disk instead (see [`LightMaps::pcss`]).

use std::f32::consts::TAU;

use crate::shadow::LightMaps;
use crate::shadow::lookup::Probe;
use crate::scene::ShadowType;

/// The golden angle, radians: successive Vogel-disk taps turn by it.
const GOLDEN_ANGLE: f32 = 2.399_963_2;

/// three.js's IGN rotation for a pixel at GL window position (x, y) (bottom-left
/// origin, centres at .5): fract(52.9829189 · fract(0.06711056 x + 0.00583715 y)) · 2π.
#[inline]
pub fn ign_angle(x: f32, y: f32) -> f32 {
    let f = (0.067_110_56 * x + 0.005_837_15 * y).fract();
    (52.982_918 * f).fract() * TAU
}

/// Tap i of n on a unit Vogel disk rotated by `phi`: radius sqrt((i+.5)/n).
#[inline]
pub fn vogel(i: usize, n: usize, phi: f32) -> (f32, f32) {
    let r = ((i as f32 + 0.5) / n as f32).sqrt();
    let theta = i as f32 * GOLDEN_ANGLE + phi;
    (r * theta.cos(), r * theta.sin())
}

/// Most taps of any filter (PCSS's filter step).
const MAX_TAPS: usize = 64;

/// The unrotated Vogel disk of `n` taps (n ≤ 64), computed once per size, so a
/// pixel's taps cost one `sin_cos` for its rotation instead of one per tap.
pub(crate) fn vogel_disk(n: usize) -> &'static [(f32, f32)] {
    use std::sync::OnceLock;
    static DISKS: [OnceLock<[(f32, f32); MAX_TAPS]>; MAX_TAPS + 1] = [const { OnceLock::new() }; MAX_TAPS + 1];
    let n = n.min(MAX_TAPS);
    &DISKS[n].get_or_init(|| std::array::from_fn(|i| if i < n { vogel(i, n, 0.0) } else { (0.0, 0.0) }))[..n]
}

/// The `n` Vogel taps rotated by `phi`.
#[inline]
fn rotated_disk(n: usize, phi: f32) -> impl Iterator<Item = (f32, f32)> {
    let (s, c) = phi.sin_cos();
    vogel_disk(n).iter().map(move |&(x, y)| (x * c - y * s, x * s + y * c))
}

impl LightMaps {
    /// Visibility of a prepared receiver (1 lit, 0 shadowed) with filter `kind`;
    /// `phi` is the pixel's noise rotation.
    pub fn filtered(&self, probe: &Probe, kind: ShadowType, phi: f32) -> f32 {
        let radius = self.params.radius.max(0.0);
        match kind {
            ShadowType::Basic => self.tap(probe, probe.tx, probe.ty, false),
            ShadowType::Pcf => self.pcf(probe, 5, radius, phi),
            ShadowType::PcfSoft => self.pcf(probe, 16, 2.0 * radius + 1.0, phi),
            ShadowType::Pcss => self.pcss(probe),
            ShadowType::Vsm => match &self.moments {
                Some(m) => m.visibility(probe),
                // No VSM for cubes (three.js casts none there); PCF instead.
                None => self.pcf(probe, 5, radius, phi),
            },
        }
    }

    /// Percentage-closer filtering: `taps` bilinear compares on a Vogel disk of
    /// `radius` texels.
    pub fn pcf(&self, probe: &Probe, taps: usize, radius: f32, phi: f32) -> f32 {
        let mut sum = 0.0;
        for (ox, oy) in rotated_disk(taps, phi) {
            sum += self.tap(probe, probe.tx + ox * radius, probe.ty + oy * radius, true);
        }
        sum / taps as f32
    }

    /// Penumbra width (world units, at the receiver) for a blocker at depth `blocker`:
    /// similar triangles for a light of width `size`; for a directional light,
    /// `size` is the tangent of its angular width.
    fn penumbra(&self, receiver: f32, blocker: f32) -> f32 {
        let size = self.params.size.max(0.0);
        if self.views[0].is_orthographic() {
            size * (receiver - blocker).max(0.0)
        } else {
            size * (receiver - blocker).max(0.0) / blocker.max(1e-3)
        }
    }

    /// PCSS (Fernando 2005): average the depth of blockers found over the widest
    /// penumbra the receiver could have, then filter over the penumbra they give.
    /// The taps are not rotated per pixel: a penumbra many texels wide sampled
    /// by a few rotated taps is grain. A fixed 64-tap Vogel disk of bilinear
    /// compares projects onto any edge's normal at about one tap per texel even
    /// at the widest radius (64 taps over 64 texels), so a straight edge's
    /// penumbra is a smooth, monotonic ramp, the same on every pixel path.
    pub fn pcss(&self, probe: &Probe) -> f32 {
        const SEARCH_TAPS: usize = 32;
        const FILTER_TAPS: usize = MAX_TAPS;
        const MAX_TEXELS: f32 = 32.0;
        let view = &self.views[probe.view];
        let search = (self.penumbra(probe.depth, view.near) / probe.texel).clamp(1.0, MAX_TEXELS);
        let (mut found, mut total) = (0usize, 0.0f32);
        for &(ox, oy) in vogel_disk(SEARCH_TAPS) {
            let (cx, cy) = ((probe.tx + ox * search).floor(), (probe.ty + oy * search).floor());
            let stored = self.maps[probe.view].texel(cx as i32, cy as i32);
            let receiver = self.plane_depth(probe, cx + 0.5, cy + 0.5) - probe.tolerance;
            if stored < receiver {
                found += 1;
                total += stored;
            }
        }
        if found == 0 {
            return 1.0;
        }
        let blocker = total / found as f32;
        let radius = (0.5 * self.penumbra(probe.depth, blocker) / probe.texel).clamp(0.5, MAX_TEXELS);
        let mut sum = 0.0;
        for &(ox, oy) in vogel_disk(FILTER_TAPS) {
            sum += self.tap(probe, probe.tx + ox * radius, probe.ty + oy * radius, true);
        }
        sum / FILTER_TAPS as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotated_table_equals_the_direct_formula() {
        for n in [5, 16, 64] {
            for phi in [0.0, 1.0, 4.0] {
                for (i, (x, y)) in rotated_disk(n, phi).enumerate() {
                    let (ex, ey) = vogel(i, n, phi);
                    assert!((x - ex).abs() < 1e-5 && (y - ey).abs() < 1e-5);
                }
            }
        }
    }

    #[test]
    fn vogel_taps_stay_in_the_unit_disk_and_noise_is_an_angle() {
        for i in 0..16 {
            let (x, y) = vogel(i, 16, 1.0);
            assert!(x * x + y * y <= 1.0 + 1e-6);
        }
        for (x, y) in [(0.5, 0.5), (100.5, 37.5), (1919.5, 1079.5)] {
            let a = ign_angle(x, y);
            assert!((0.0..TAU).contains(&a));
            assert_eq!(a, ign_angle(x, y));
        }
    }
}
