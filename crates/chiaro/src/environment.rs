//! Environment (image-based) light from an equirectangular radiance map:
//! diffuse irradiance from 9 spherical-harmonic coefficients (Ramamoorthi &
//! Hanrahan 2001), specular from a chain of maps prefiltered with the GGX lobe
//! for rising roughness (the split-sum approximation; the DFG half is
//! three.js r187's table, `shade::dfg`).
//!
//! Directions map to the image as three.js's equirect lookup does:
//! u = atan2(z, x)/2π + 0.5, v = asin(y)/π + 0.5, with v = 1 the image's top row.

use std::f32::consts::PI;

use glam::Vec3;

use crate::simd::vector::{F, I, M, V3};

/// A linear RGB equirectangular image, row 0 at the top (+Y).
#[derive(Clone, Debug)]
pub struct Equirect {
    /// Width in texels, covering 360° of longitude (usually 2 × height).
    pub width: u32,
    /// Height in texels, covering 180° of latitude.
    pub height: u32,
    /// `width * height` linear RGB radiance values, row-major from the top row.
    pub texels: Vec<Vec3>,
}

impl Equirect {
    /// Unit direction through the centre of texel (x, y).
    fn direction(&self, x: u32, y: u32) -> Vec3 {
        let u = (x as f32 + 0.5) / self.width as f32;
        let v = 1.0 - (y as f32 + 0.5) / self.height as f32;
        direction_of(u, v)
    }

    /// Solid angle of a texel in row y.
    fn solid_angle(&self, y: u32) -> f32 {
        let theta = PI * (y as f32 + 0.5) / self.height as f32; // from +Y
        (2.0 * PI / self.width as f32) * (PI / self.height as f32) * theta.sin()
    }

    /// Bilinear lookup along a direction (wrapping in u, clamped in v).
    pub fn sample(&self, dir: Vec3) -> Vec3 {
        let d = dir.normalize_or(Vec3::Y);
        let u = d.z.atan2(d.x) * (0.5 / PI) + 0.5;
        let v = d.y.clamp(-1.0, 1.0).asin() / PI + 0.5;
        let fx = u * self.width as f32 - 0.5;
        let fy = (1.0 - v) * self.height as f32 - 0.5;
        let x0 = fx.floor();
        let y0 = fy.floor();
        let (tx, ty) = (fx - x0, fy - y0);
        let w = self.width as i64;
        let h = self.height as i64;
        let at = |x: i64, y: i64| {
            let x = x.rem_euclid(w) as usize;
            let y = y.clamp(0, h - 1) as usize;
            self.texels[y * w as usize + x]
        };
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = at(x0, y0).lerp(at(x0 + 1, y0), tx);
        let bottom = at(x0, y0 + 1).lerp(at(x0 + 1, y0 + 1), tx);
        top.lerp(bottom, ty)
    }

    /// Box-filters to half size (at least 8x4).
    fn half(&self) -> Equirect {
        let (w, h) = ((self.width / 2).max(1), (self.height / 2).max(1));
        let mut texels = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                let mut sum = Vec3::ZERO;
                let mut n = 0.0;
                for dy in 0..2 {
                    for dx in 0..2 {
                        let (sx, sy) = ((2 * x + dx).min(self.width - 1), (2 * y + dy).min(self.height - 1));
                        sum += self.texels[(sy * self.width + sx) as usize];
                        n += 1.0;
                    }
                }
                texels.push(sum / n);
            }
        }
        Equirect { width: w, height: h, texels }
    }

    /// Halves until the width is at most `max_width` (no full-size copy first).
    fn at_most(&self, max_width: u32) -> Equirect {
        if self.width <= max_width || self.height <= 2 {
            return self.clone();
        }
        let mut e = self.half();
        while e.width > max_width && e.height > 2 {
            e = e.half();
        }
        e
    }
}

/// Direction for equirect coordinates (u, v) in [0, 1], v = 1 up.
pub fn direction_of(u: f32, v: f32) -> Vec3 {
    let phi = (u - 0.5) * 2.0 * PI;
    let lat = (v - 0.5) * PI;
    Vec3::new(lat.cos() * phi.cos(), lat.sin(), lat.cos() * phi.sin())
}

/// The real SH basis up to band 2 at a unit direction.
fn sh_basis(d: Vec3) -> [f32; 9] {
    [
        0.282095,
        0.488603 * d.y,
        0.488603 * d.z,
        0.488603 * d.x,
        1.092548 * d.x * d.y,
        1.092548 * d.y * d.z,
        0.315392 * (3.0 * d.z * d.z - 1.0),
        1.092548 * d.x * d.z,
        0.546274 * (d.x * d.x - d.y * d.y),
    ]
}

/// Number of prefiltered levels; level k is for roughness k / (LEVELS - 1).
const LEVELS: usize = 6;

/// An environment ready for shading.
#[derive(Clone, Debug)]
pub struct Environment {
    /// Irradiance SH coefficients (radiance coefficients × the cosine lobe's Â_l).
    pub sh: [Vec3; 9],
    /// Prefiltered radiance for roughness 0, 0.2, ..., 1.
    pub levels: Vec<Equirect>,
    /// three.js `scene.environmentIntensity`.
    pub intensity: f32,
    /// Show the (unfiltered) environment where nothing is drawn.
    pub show_background: bool,
}

impl Environment {
    /// Prepares an equirectangular radiance map (any size from 2x1).
    pub fn from_equirect(source: Equirect) -> Environment {
        // Level 0 is at most 512 wide; SH and the prefiltered levels read a
        // copy of at most 128 wide made from it.
        let source = source.at_most(512);
        let small = source.at_most(128);
        let mut radiance_sh = [Vec3::ZERO; 9];
        for y in 0..small.height {
            let dw = small.solid_angle(y);
            for x in 0..small.width {
                let l = small.texels[(y * small.width + x) as usize];
                for (c, b) in radiance_sh.iter_mut().zip(sh_basis(small.direction(x, y))) {
                    *c += l * (b * dw);
                }
            }
        }
        let band =
            [PI, 2.0 * PI / 3.0, 2.0 * PI / 3.0, 2.0 * PI / 3.0, PI / 4.0, PI / 4.0, PI / 4.0, PI / 4.0, PI / 4.0];
        let sh = std::array::from_fn(|i| radiance_sh[i] * band[i]);

        let prefiltered: Vec<Equirect> =
            (1..LEVELS).map(|k| prefilter(&small, k as f32 / (LEVELS - 1) as f32, (128u32 >> k).max(16))).collect();
        let mut levels = vec![source];
        levels.extend(prefiltered);
        Environment { sh, levels, intensity: 1.0, show_background: false }
    }

    /// Irradiance E(n) = ∫ L(l) max(n·l, 0) dl.
    pub fn irradiance(&self, n: Vec3) -> Vec3 {
        let b = sh_basis(n);
        let mut e = Vec3::ZERO;
        for (c, b) in self.sh.iter().zip(b) {
            e += *c * b;
        }
        e.max(Vec3::ZERO) * self.intensity
    }

    /// Prefiltered radiance along `dir` for a perceptual roughness.
    pub fn radiance(&self, dir: Vec3, roughness: f32) -> Vec3 {
        let lvl = roughness.clamp(0.0, 1.0) * (LEVELS - 1) as f32;
        let k = (lvl.floor() as usize).min(LEVELS - 2);
        let t = lvl - k as f32;
        let a = self.levels[k].sample(dir);
        let b = self.levels[k + 1].sample(dir);
        a.lerp(b, t) * self.intensity
    }

    /// The environment seen along a view ray (for backgrounds).
    pub fn background(&self, dir: Vec3) -> Vec3 {
        self.levels[0].sample(dir) * self.intensity
    }

    /// A neutral studio made by code: a soft grey gradient (brighter above),
    /// a dark floor and three large soft-box lights, so metals show shape.
    pub fn neutral() -> Environment {
        let (w, h) = (256u32, 128u32);
        let mut texels = Vec::with_capacity((w * h) as usize);
        let boxes = [
            (Vec3::new(0.5, 0.7, 0.5).normalize(), 0.35f32, 6.0f32),
            (Vec3::new(-0.7, 0.4, 0.3).normalize(), 0.3, 3.0),
            (Vec3::new(0.0, 0.5, -0.9).normalize(), 0.4, 2.0),
        ];
        let tmp = Equirect { width: w, height: h, texels: Vec::new() };
        for y in 0..h {
            for x in 0..w {
                let d = tmp.direction(x, y);
                let mut l = if d.y >= 0.0 { 0.35 + 0.25 * d.y } else { 0.18 + 0.1 * d.y };
                for (c, size, power) in boxes {
                    let cos = d.dot(c);
                    let edge = (size * 0.5).cos();
                    if cos > edge {
                        l += power * ((cos - edge) / (1.0 - edge)).clamp(0.0, 1.0).sqrt();
                    }
                }
                texels.push(Vec3::splat(l));
            }
        }
        Environment::from_equirect(Equirect { width: w, height: h, texels })
    }
}

/// The environment's lookups for N lanes, with the scalar ones' operations
/// in lane form (the shade stage's packet kernel for the standard material):
/// the equirect angles from the polynomial `atan2` / `asin` (`simd::math`),
/// texel indices and bilinear weights as vectors, texels fetched per lane.
impl Environment {
    /// [`Environment::irradiance`] at unit normals `n`.
    #[inline(always)]
    pub fn irradiance_packet<const N: usize>(&self, n: V3<N>) -> V3<N> {
        let b = sh_basis_packet(n);
        let mut e = V3::ZERO;
        for (c, b) in self.sh.iter().zip(b) {
            e += V3::splat(*c).scale(b);
        }
        let zero = F::ZERO;
        let k = F::splat(self.intensity);
        V3::new(e.x.max(zero) * k, e.y.max(zero) * k, e.z.max(zero) * k)
    }

    /// [`Environment::radiance`] along `dir` at perceptual `roughness`, for the lanes of `mask`.
    #[inline(always)]
    pub fn radiance_packet<const N: usize>(&self, dir: V3<N>, roughness: F<N>, mask: M<N>) -> V3<N> {
        let lvl = roughness.clamp(0.0, 1.0) * (LEVELS - 1) as f32;
        let k = lvl.floor().min(F::splat((LEVELS - 2) as f32));
        let t = lvl - k;
        let level = k.to_i32();
        let (u, v) = equirect_uv(dir);
        let a = self.sample_levels(u, v, level, mask);
        let b = self.sample_levels(u, v, level + I::splat(1), mask);
        // glam's lerp, a·(1 − t) + b·t, then the intensity.
        let (s, i) = (F::ONE - t, F::splat(self.intensity));
        V3::new((a.x * s + b.x * t) * i, (a.y * s + b.y * t) * i, (a.z * s + b.z * t) * i)
    }

    /// [`Equirect::sample`] at (u, v) of each lane's level.
    #[inline(always)]
    fn sample_levels<const N: usize>(&self, u: F<N>, v: F<N>, level: I<N>, mask: M<N>) -> V3<N> {
        let (mut w, mut h) = (F::<N>::ONE, F::<N>::ONE);
        for i in 0..N {
            let e = &self.levels[level.0[i] as usize];
            (w.0[i], h.0[i]) = (e.width as f32, e.height as f32);
        }
        let fx = u * w - F::splat(0.5);
        let fy = (F::ONE - v) * h - F::splat(0.5);
        let (x0, y0) = (fx.floor(), fy.floor());
        let (tx, ty) = (fx - x0, fy - y0);
        let mut t = [V3::<N>::ZERO; 4];
        for i in 0..N {
            if !mask.lane(i) {
                continue;
            }
            let e = &self.levels[level.0[i] as usize];
            let (w, h) = (e.width as i64, e.height as i64);
            let (x0, y0) = (x0.0[i] as i64, y0.0[i] as i64);
            // Wrapping in u, clamped in v, as `Equirect::sample`.
            let at = |x: i64, y: i64| e.texels[y.clamp(0, h - 1) as usize * w as usize + x.rem_euclid(w) as usize];
            for (k, (x, y)) in [(x0, y0), (x0 + 1, y0), (x0, y0 + 1), (x0 + 1, y0 + 1)].into_iter().enumerate() {
                t[k].set_lane(i, at(x, y));
            }
        }
        let (sx, sy) = (F::ONE - tx, F::ONE - ty);
        let top = lerp3(t[0], t[1], sx, tx);
        let bottom = lerp3(t[2], t[3], sx, tx);
        lerp3(top, bottom, sy, ty)
    }
}

/// glam's `Vec3::lerp` per lane, a·(1 − t) + b·t with `s` = 1 − t (a
/// function, not a closure: closures are compiled without the kernel's target features).
#[inline(always)]
fn lerp3<const N: usize>(a: V3<N>, b: V3<N>, s: F<N>, t: F<N>) -> V3<N> {
    V3::new(a.x * s + b.x * t, a.y * s + b.y * t, a.z * s + b.z * t)
}

/// The equirect coordinates of directions (`Equirect::sample`'s u, v).
#[inline(always)]
fn equirect_uv<const N: usize>(dir: V3<N>) -> (F<N>, F<N>) {
    use crate::simd::math::{asin, atan2};
    let d = dir.normalize_or(V3::splat(Vec3::Y));
    let u = atan2(d.z, d.x) * (0.5 / PI) + F::splat(0.5);
    let v = asin(d.y) / F::splat(PI) + F::splat(0.5);
    (u, v)
}

/// [`sh_basis`] for N lanes.
#[inline(always)]
fn sh_basis_packet<const N: usize>(d: V3<N>) -> [F<N>; 9] {
    [
        F::splat(0.282095),
        d.y * 0.488603,
        d.z * 0.488603,
        d.x * 0.488603,
        (d.x * 1.092548) * d.y,
        (d.y * 1.092548) * d.z,
        ((d.z * 3.0) * d.z - F::ONE) * 0.315392,
        (d.x * 1.092548) * d.z,
        (d.x * d.x - d.y * d.y) * 0.546274,
    ]
}

/// Maps pixels to world view directions, for an environment background.
#[derive(Clone, Copy, Debug)]
pub struct BackgroundRays {
    /// Inverse of the camera's projection × view matrix (NDC to world).
    pub inv_view_proj: glam::Mat4,
    /// Image width in pixels.
    pub width: f32,
    /// Image height in pixels.
    pub height: f32,
}

impl BackgroundRays {
    /// World direction of the view ray through pixel point (x, y).
    pub fn direction(&self, x: f64, y: f64) -> Vec3 {
        let ndc_x = (x as f32 / self.width) * 2.0 - 1.0;
        let ndc_y = 1.0 - (y as f32 / self.height) * 2.0;
        let near = self.inv_view_proj.project_point3(Vec3::new(ndc_x, ndc_y, -1.0));
        let far = self.inv_view_proj.project_point3(Vec3::new(ndc_x, ndc_y, 1.0));
        (far - near).normalize_or(Vec3::NEG_Z)
    }
}

/// Convolves with the GGX lobe around each output direction, taking n = v = r.
fn prefilter(src: &Equirect, roughness: f32, out_w: u32) -> Equirect {
    let out_h = (out_w / 2).max(1);
    let alpha = roughness * roughness;
    let a2 = alpha * alpha;
    let dirs: Vec<(Vec3, Vec3, f32)> = (0..src.height)
        .flat_map(|y| (0..src.width).map(move |x| (x, y)))
        .map(|(x, y)| (src.direction(x, y), src.texels[(y * src.width + x) as usize], src.solid_angle(y)))
        .collect();
    let out = Equirect { width: out_w, height: out_h, texels: Vec::new() };
    // Each output texel is independent: rows in parallel, collected in order.
    use rayon::prelude::*;
    let rows: Vec<Vec<Vec3>> = (0..out_h)
        .into_par_iter()
        .map(|y| (0..out_w).map(|x| prefiltered_texel(src, &dirs, out.direction(x, y), a2)).collect())
        .collect();
    Equirect { width: out_w, height: out_h, texels: rows.concat() }
}

/// One GGX-weighted average of the source radiance around direction `r`.
fn prefiltered_texel(src: &Equirect, dirs: &[(Vec3, Vec3, f32)], r: Vec3, a2: f32) -> Vec3 {
    let mut sum = Vec3::ZERO;
    let mut wsum = 0.0;
    for &(l, radiance, dw) in dirs {
        let nl = r.dot(l);
        if nl <= 0.0 {
            continue;
        }
        let h = (r + l).normalize();
        let nh = r.dot(h);
        let denom = nh * nh * (a2 - 1.0) + 1.0;
        let d = a2 / (PI * denom * denom);
        // The pdf of l for a GGX half-vector sample is D·NH / (4 VH) with VH = NH here.
        let w = d * nl * dw;
        sum += radiance * w;
        wsum += w;
    }
    if wsum > 0.0 { sum / wsum } else { src.sample(r) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform(l: f32) -> Environment {
        Environment::from_equirect(Equirect { width: 64, height: 32, texels: vec![Vec3::splat(l); 64 * 32] })
    }

    #[test]
    fn uniform_environment_gives_pi_irradiance_and_flat_radiance() {
        let env = uniform(2.0);
        for n in [Vec3::Y, -Vec3::Y, Vec3::X, Vec3::new(0.3, -0.5, 0.8).normalize()] {
            assert!((env.irradiance(n).x - 2.0 * PI).abs() < 0.05, "{n}: {}", env.irradiance(n));
            assert!((env.radiance(n, 0.5).x - 2.0).abs() < 1e-3);
        }
    }

    #[test]
    fn sky_above_lights_upward_normals() {
        let (w, h) = (64u32, 32u32);
        let texels = (0..h).flat_map(|y| (0..w).map(move |_| Vec3::splat(if y < h / 2 { 1.0 } else { 0.0 }))).collect();
        let env = Environment::from_equirect(Equirect { width: w, height: h, texels });
        // Half-space light: E(up) = π, E(down) = 0, E(side) = π/2.
        assert!((env.irradiance(Vec3::Y).x - PI).abs() < 0.25, "{}", env.irradiance(Vec3::Y));
        assert!(env.irradiance(-Vec3::Y).x.abs() < 0.25);
        assert!((env.irradiance(Vec3::X).x - PI / 2.0).abs() < 0.1);
        // Mirror reflection straight up sees the sky; rough reflection is blurrier.
        assert!(env.radiance(Vec3::Y, 0.0).x > 0.99);
        let edge_sharp = env.radiance(Vec3::new(1.0, 0.1, 0.0).normalize(), 0.0).x;
        let edge_rough = env.radiance(Vec3::new(1.0, 0.1, 0.0).normalize(), 1.0).x;
        assert!(edge_sharp > edge_rough, "{edge_sharp} {edge_rough}");
    }

    #[test]
    fn equirect_orientation_matches_threejs() {
        // +Y is the top row, u = 0.5 looks along +X, u = 0.75 along +Z.
        assert!((direction_of(0.5, 1.0) - Vec3::Y).length() < 1e-5);
        assert!((direction_of(0.5, 0.5) - Vec3::X).length() < 1e-5);
        assert!((direction_of(0.75, 0.5) - Vec3::Z).length() < 1e-5);
    }

    #[test]
    fn packet_lookups_match_the_scalar_ones() {
        // Polynomial atan2 / asin against libm's: the bilinear weights move by
        // about 1e-4 texel at most, so values agree to a few 1e-6 relative.
        let env = Environment::neutral();
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut unit = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut worst = 0.0f32;
        for _ in 0..4000 {
            let d = Vec3::new(unit() * 2.0 - 1.0, unit() * 2.0 - 1.0, unit() * 2.0 - 1.0) * 3.0;
            let roughness = unit() * 1.2 - 0.1;
            let dirs = V3::<4>::new(F::splat(d.x), F::splat(d.y), F::splat(d.z));
            let got = env.radiance_packet(dirs, F::splat(roughness), M::ALL).lane(1);
            let want = env.radiance(d, roughness);
            worst = worst.max(((got - want).abs() / want.abs().max(Vec3::ONE)).max_element());
            let n = d.normalize();
            let got = env.irradiance_packet(V3::<4>::splat(n)).lane(2);
            assert!((got - env.irradiance(n)).abs().max_element() < 1e-5, "{got} vs {}", env.irradiance(n));
        }
        assert!(worst < 2e-5, "radiance differs by {worst}");
        // The poles and the seam (u = 0 = 1).
        for d in [Vec3::Y, -Vec3::Y, -Vec3::X, Vec3::new(-1.0, 0.0, -0.0), Vec3::new(-1.0, 0.2, 1e-7)] {
            let got = env.radiance_packet(V3::<4>::splat(d), F::splat(0.0), M::ALL).lane(0);
            let want = env.radiance(d, 0.0);
            assert!(((got - want).abs() / want).max_element() < 1e-4, "{d}: {got} vs {want}");
        }
    }
}
