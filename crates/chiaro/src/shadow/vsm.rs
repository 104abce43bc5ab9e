//! Variance shadow maps (Donnelly & Lauritzen 2006), as three.js builds them:
//! depth moments blurred separably, then Chebyshev's bound at lookup.

use rayon::prelude::*;

use crate::shadow::camera::ShadowView;
use crate::shadow::lookup::Probe;
use crate::shadow::map::ShadowMap;

/// Blurred moments (E[z], E[z²]) of depth normalised to the view's range
/// (z = (d − near)/(far − near); 1 where nothing was drawn).
#[derive(Clone, Debug)]
pub struct Moments {
    pub size: u32,
    pub near: f32,
    pub range: f32,
    pub data: Vec<[f32; 2]>,
}

impl Moments {
    /// Builds the moments of a map and blurs them with `samples` taps spread
    /// over ±`radius` texels, vertically then horizontally (three.js `vsm.glsl`).
    pub fn build(map: &ShadowMap, view: &ShadowView, radius: f32, samples: u32) -> Moments {
        let (near, range) = (view.near, view.far - view.near);
        let size = map.size as usize;
        let data: Vec<[f32; 2]> = map
            .depth
            .iter()
            .map(|&d| {
                let z = if d.is_finite() { ((d - near) / range).clamp(0.0, 1.0) } else { 1.0 };
                [z, z * z]
            })
            .collect();
        let n = samples.max(1) as usize;
        let offsets: Vec<f32> =
            (0..n).map(|i| if n == 1 { 0.0 } else { (-1.0 + i as f32 * 2.0 / (n - 1) as f32) * radius }).collect();
        let vertical = blur(&data, size, &offsets, false);
        let data = blur(&vertical, size, &offsets, true);
        Moments { size: map.size, near, range, data }
    }

    #[inline]
    fn at(&self, x: i32, y: i32) -> [f32; 2] {
        let m = self.size as i32 - 1;
        self.data[(y.clamp(0, m) * self.size as i32 + x.clamp(0, m)) as usize]
    }

    /// Chebyshev's upper bound on the lit fraction, with three.js's
    /// light-bleeding reduction (p − 0.3)/0.65.
    pub fn visibility(&self, probe: &Probe) -> f32 {
        let (u, v) = (probe.tx - 0.5, probe.ty - 0.5);
        let (x0, y0) = (u.floor(), v.floor());
        let (fx, fy) = (u - x0, v - y0);
        let (x0, y0) = (x0 as i32, y0 as i32);
        let mix = |a: [f32; 2], b: [f32; 2], t: f32| [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t];
        let m = mix(
            mix(self.at(x0, y0), self.at(x0 + 1, y0), fx),
            mix(self.at(x0, y0 + 1), self.at(x0 + 1, y0 + 1), fx),
            fy,
        );
        let z = (probe.depth - probe.tolerance - self.near) / self.range;
        let (mean, square) = (m[0], m[1]);
        if z <= mean {
            return 1.0;
        }
        let variance = (square - mean * mean).max(1e-7);
        let dz = z - mean;
        let p = variance / (variance + dz * dz);
        ((p - 0.3) / 0.65).clamp(0.0, 1.0)
    }
}

/// One separable pass: the average of linearly interpolated samples at `offsets`
/// texels along x (`horizontal`) or y, clamped to the edge.
fn blur(src: &[[f32; 2]], size: usize, offsets: &[f32], horizontal: bool) -> Vec<[f32; 2]> {
    let m = size as i32 - 1;
    let inv = 1.0 / offsets.len() as f32;
    let mut out = vec![[0.0f32; 2]; src.len()];
    out.par_chunks_mut(size).enumerate().for_each(|(y, row)| {
        for (x, slot) in row.iter_mut().enumerate() {
            let mut acc = [0.0f32; 2];
            for &o in offsets {
                let base = if horizontal { x as f32 + o } else { y as f32 + o };
                let i0 = base.floor();
                let f = base - i0;
                let (a, b) = ((i0 as i32).clamp(0, m) as usize, (i0 as i32 + 1).clamp(0, m) as usize);
                let (pa, pb) = if horizontal {
                    (src[y * size + a], src[y * size + b])
                } else {
                    (src[a * size + x], src[b * size + x])
                };
                acc[0] += pa[0] + (pb[0] - pa[0]) * f;
                acc[1] += pa[1] + (pb[1] - pa[1]) * f;
            }
            *slot = [acc[0] * inv, acc[1] * inv];
        }
    });
    out
}
