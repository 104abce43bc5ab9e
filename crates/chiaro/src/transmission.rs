//! three.js r187's transmission (KHR_materials_transmission + _volume), a
//! rasterizer's approximation: the opaque objects are drawn first into a linear
//! HDR target (`WebGLRenderer.renderTransmissionPass`), which is mipmapped;
//! a transmissive surface then samples it where its refracted ray leaves the
//! volume, blurred by a mip level chosen from its roughness
//! (`transmission_pars_fragment.glsl.js`: `getIBLVolumeRefraction`,
//! `getTransmissionSample`, `textureBicubic`). docs/threejs-r187-transmission.md
//! lists the formulas.

use glam::{Mat4, Vec3, Vec4Swizzles};

/// One level of the target's mip chain: linear RGB, row 0 at the top.
#[derive(Clone, Debug)]
struct Level {
    width: usize,
    height: usize,
    texels: Vec<Vec3>,
}

impl Level {
    /// The texel at (x, y), clamped to the edge (the target's wrap mode).
    #[inline]
    fn at(&self, x: i64, y: i64) -> Vec3 {
        let x = x.clamp(0, self.width as i64 - 1) as usize;
        let y = y.clamp(0, self.height as i64 - 1) as usize;
        self.texels[y * self.width + x]
    }

    /// The next level: each texel the mean of a 2 × 2 block (WebGL's
    /// `generateMipmap`, a box filter), sides halved and floored, at least 1;
    /// a block past an odd edge repeats the edge.
    fn down(&self) -> Level {
        let (width, height) = ((self.width / 2).max(1), (self.height / 2).max(1));
        let mut texels = Vec::with_capacity(width * height);
        for y in 0..height as i64 {
            for x in 0..width as i64 {
                let (x2, y2) = (2 * x, 2 * y);
                let sum = self.at(x2, y2) + self.at(x2 + 1, y2) + self.at(x2, y2 + 1) + self.at(x2 + 1, y2 + 1);
                texels.push(sum * 0.25);
            }
        }
        Level { width, height, texels }
    }

    /// `bicubic`: a cubic B-spline over the 4 × 4 texels around `uv`
    /// ((0, 0) the top-left corner of the image, (1, 1) the bottom-right).
    /// three.js computes the same sum as four bilinear fetches.
    fn bicubic(&self, u: f32, v: f32) -> Vec3 {
        // Far outside, every tap is an edge texel anyway: clamping there keeps
        // the indices small; a point that does not project (NaN) reads the centre.
        let keep = |t: f32| if t.is_nan() { 0.5 } else { t.clamp(-1.0, 2.0) };
        let (u, v) = (keep(u), keep(v));
        let (sx, sy) = (u * self.width as f32 + 0.5, v * self.height as f32 + 0.5);
        let (ix, iy) = (sx.floor(), sy.floor());
        let (wx, wy) = (bspline_weights(sx - ix), bspline_weights(sy - iy));
        // The weights fall on texels ix − 2 ..= ix + 1 (centres at i + 0.5).
        let (ix, iy) = (ix as i64 - 2, iy as i64 - 2);
        let mut sum = Vec3::ZERO;
        for (j, wy) in wy.iter().enumerate() {
            let mut row = Vec3::ZERO;
            for (i, wx) in wx.iter().enumerate() {
                row += self.at(ix + i as i64, iy + j as i64) * *wx;
            }
            sum += row * *wy;
        }
        sum
    }
}

/// The cubic B-spline weights w0..w3 of three.js's `bicubic` at fraction `a`.
#[inline]
fn bspline_weights(a: f32) -> [f32; 4] {
    const SIXTH: f32 = 1.0 / 6.0;
    [
        SIXTH * (a * (a * (-a + 3.0) - 3.0) + 1.0),
        SIXTH * (a * a * (3.0 * a - 6.0) + 4.0),
        SIXTH * (a * (a * (-3.0 * a + 3.0) + 3.0) + 1.0),
        SIXTH * (a * a * a),
    ]
}

/// The transmission target: the opaque scene as seen by the camera, linear
/// radiance before tone mapping, with its mip chain.
#[derive(Clone, Debug)]
pub struct TransmissionTarget {
    levels: Vec<Level>,
}

impl TransmissionTarget {
    /// The target from a frame's linear colour (`width` × `height`, row 0 at
    /// the top), with every mip level down to 1 × 1.
    pub fn new(width: u32, height: u32, color: Vec<Vec3>) -> TransmissionTarget {
        let (width, height) = (width as usize, height as usize);
        assert_eq!(color.len(), width * height, "transmission target size");
        let mut levels = vec![Level { width, height, texels: color }];
        while let Some(last) = levels.last()
            && (last.width > 1 || last.height > 1)
        {
            let next = last.down();
            levels.push(next);
        }
        TransmissionTarget { levels }
    }

    /// Number of mip levels.
    #[cfg(test)]
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// `textureBicubic`: the B-spline samples of levels ⌊lod⌋ and ⌈lod⌉
    /// mixed by lod's fraction, at `uv` ((0, 0) top-left). Levels past the
    /// last are the last (where ⌈log2 width⌉ passes it).
    pub fn sample(&self, u: f32, v: f32, lod: f32) -> Vec3 {
        let lod = lod.max(0.0);
        let last = self.levels.len() - 1;
        let lo = (lod.floor() as usize).min(last);
        let hi = (lod.ceil() as usize).min(last);
        let f = lod.fract();
        let a = self.levels[lo].bicubic(u, v);
        if f == 0.0 {
            return a;
        }
        let b = self.levels[hi].bicubic(u, v);
        // GLSL mix(a, b, f) = a (1 − f) + b f.
        a * (1.0 - f) + b * f
    }

    /// `getTransmissionSample`: lod = log2(width) × applyIorToRoughness(roughness, ior).
    pub fn transmission_sample(&self, u: f32, v: f32, roughness: f32, ior: f32) -> Vec3 {
        let lod = (self.levels[0].width as f32).log2() * apply_ior_to_roughness(roughness, ior);
        self.sample(u, v, lod)
    }
}

/// `applyIorToRoughness`: ior 1 refracts without microfacet blur, 1.5 and
/// above with the full roughness.
#[inline]
pub fn apply_ior_to_roughness(roughness: f32, ior: f32) -> f32 {
    roughness * (ior * 2.0 - 2.0).clamp(0.0, 1.0)
}

/// GLSL `refract(i, n, eta)`: zero on total internal reflection.
#[inline]
pub fn refract(i: Vec3, n: Vec3, eta: f32) -> Vec3 {
    let d = n.dot(i);
    let k = 1.0 - eta * eta * (1.0 - d * d);
    if k < 0.0 { Vec3::ZERO } else { i * eta - n * (eta * d + k.sqrt()) }
}

/// `getVolumeTransmissionRay`: the refracted direction (into the surface,
/// ior from air) times `thickness` in object units, scaled per axis by the
/// object's scale `model_scale`.
#[inline]
pub fn volume_transmission_ray(n: Vec3, v: Vec3, thickness: f32, ior: f32, model_scale: Vec3) -> Vec3 {
    let r = refract(-v, n.normalize_or_zero(), 1.0 / ior);
    r.normalize_or_zero() * thickness * model_scale
}

/// `volumeAttenuation`: Beer–Lambert transmittance over `distance`,
/// exp(ln(colour) / attenuation distance × distance) = colour^(distance /
/// attenuation distance); 1 for an infinite attenuation distance.
#[inline]
pub fn volume_attenuation(distance: f32, color: Vec3, attenuation_distance: f32) -> Vec3 {
    // (Distance 0 is the limit 1, also for a black colour, where ln 0 × 0 is NaN.)
    if attenuation_distance.is_infinite() || distance == 0.0 {
        return Vec3::ONE;
    }
    let coefficient = -Vec3::new(color.x.ln(), color.y.ln(), color.z.ln()) / attenuation_distance;
    let t = -coefficient * distance;
    Vec3::new(t.x.exp(), t.y.exp(), t.z.exp())
}

/// Where a world point lands in the target: `view_proj` to normalised device
/// coordinates, then to uv with (0, 0) at the top-left (three.js's
/// `(ndc + 1) / 2` has y up; the target's row 0 is the top).
#[inline]
pub fn project_to_uv(view_proj: Mat4, p: Vec3) -> (f32, f32) {
    let clip = view_proj * p.extend(1.0);
    let ndc = clip.xy() / clip.w;
    ((ndc.x + 1.0) * 0.5, 1.0 - (ndc.y + 1.0) * 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bspline_weights_sum_to_one_and_are_symmetric() {
        for a in [0.0f32, 0.25, 0.5, 0.9] {
            let w = bspline_weights(a);
            assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6);
            let m = bspline_weights(1.0 - a);
            for k in 0..4 {
                assert!((w[k] - m[3 - k]).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn a_flat_target_samples_flat_at_any_lod() {
        let t = TransmissionTarget::new(13, 7, vec![Vec3::new(0.25, 0.5, 1.0); 13 * 7]);
        assert_eq!(t.level_count(), 4); // 13x7, 6x3, 3x1, 1x1
        for lod in [0.0, 0.5, 1.7, 3.0, 9.0] {
            let s = t.sample(0.3, 0.8, lod);
            assert!((s - Vec3::new(0.25, 0.5, 1.0)).abs().max_element() < 1e-6, "{lod}: {s}");
        }
    }

    #[test]
    fn texel_centres_of_level_zero_are_the_spline_of_their_neighbours() {
        // At a texel centre the B-spline weights are 1/6, 4/6, 1/6.
        let mut c = vec![Vec3::ZERO; 5];
        c[2] = Vec3::ONE;
        let t = TransmissionTarget::new(5, 1, c);
        let s = t.sample(2.5 / 5.0, 0.5, 0.0);
        assert!((s.x - 4.0 / 6.0).abs() < 1e-6, "{s}");
        let s = t.sample(1.5 / 5.0, 0.5, 0.0);
        assert!((s.x - 1.0 / 6.0).abs() < 1e-6, "{s}");
    }

    #[test]
    fn points_that_do_not_project_sample_something_finite() {
        let c: Vec<Vec3> = (0..12).map(|i| Vec3::splat(i as f32)).collect();
        let t = TransmissionTarget::new(4, 3, c);
        for (u, v) in [(f32::NAN, 0.5), (f32::INFINITY, -f32::INFINITY), (1e30, -1e30)] {
            assert!(t.sample(u, v, 0.7).is_finite(), "({u}, {v})");
        }
        // Clamping far outside changes nothing: the edge texels either way.
        assert_eq!(t.sample(-5.0, 0.5, 0.0), t.sample(-1.0, 0.5, 0.0));
        assert_eq!(t.sample(9.0, 0.2, 1.0), t.sample(2.0, 0.2, 1.0));
    }

    #[test]
    fn beer_lambert_is_the_colour_to_the_distance_ratio() {
        let c = Vec3::new(0.8, 0.4, 0.1);
        let a = volume_attenuation(2.0, c, 4.0);
        let expected = Vec3::new(0.8f32.powf(0.5), 0.4f32.powf(0.5), 0.1f32.powf(0.5));
        assert!((a - expected).abs().max_element() < 1e-6);
        assert_eq!(volume_attenuation(2.0, c, f32::INFINITY), Vec3::ONE);
    }

    #[test]
    fn refraction_bends_towards_the_normal() {
        let n = Vec3::Z;
        let i = Vec3::new(1.0, 0.0, -1.0).normalize();
        let r = refract(i, n, 1.0 / 1.5);
        // Snell: sin θt = sin θi / 1.5.
        assert!((r.x - (0.5f32.sqrt() / 1.5)).abs() < 1e-6, "{r}");
        assert!((r.length() - 1.0).abs() < 1e-6);
        assert_eq!(refract(i, n, 1.0), i);
    }
}
