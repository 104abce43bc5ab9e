//! three.js `MeshStandardMaterial` (`lights_physical_pars_fragment.glsl.js`,
//! `bsdfs.glsl.js`): Lambert diffuse and GGX specular with the height-correlated
//! Smith visibility, metalness / roughness workflow, multi-scattering energy
//! compensation for indirect light (Fdez-Agüera), the analytic DFG term of
//! Karis for the split-sum environment lookup, and the AO map applied to
//! indirect light only.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

pub use crate::scene::StandardParams;

/// A standard-material surface at one point, after its maps were read.
#[derive(Clone, Copy, Debug)]
pub struct Surface {
    /// base colour × (1 − metalness).
    pub diffuse: Vec3,
    /// f0: mix(0.04, base colour, metalness); f90 is 1.
    pub specular: Vec3,
    /// Perceptual roughness in [0.0525, 1] (three.js clamps it so).
    pub roughness: f32,
    /// Ambient occlusion factor for indirect light (1 = none).
    pub ao: f32,
}

impl Surface {
    /// Reads the maps, each on its uv set, and builds the surface from a base colour.
    pub fn new(params: &StandardParams, base: Vec3, uvs: &super::UvSets) -> Surface {
        let sample = |map: &crate::texture::TextureMap| {
            let (uv, dx, dy) = uvs.of(map);
            map.sample(uv, dx, dy)
        };
        let mut metalness = params.metalness;
        let mut roughness = params.roughness;
        if let Some(map) = &params.metalness_map {
            metalness *= sample(map).z;
        }
        if let Some(map) = &params.roughness_map {
            roughness *= sample(map).y;
        }
        let ao = match &params.ao_map {
            Some(map) => (sample(map).x - 1.0) * params.ao_map_intensity + 1.0,
            None => 1.0,
        };
        Surface::from_factors(base, metalness, roughness, ao)
    }

    pub fn from_factors(base: Vec3, metalness: f32, roughness: f32, ao: f32) -> Surface {
        let metalness = metalness.clamp(0.0, 1.0);
        Surface {
            diffuse: base * (1.0 - metalness),
            specular: Vec3::splat(0.04).lerp(base, metalness),
            roughness: roughness.clamp(0.0525, 1.0),
            ao,
        }
    }

    /// Direct light: (diffuse, specular) reflected radiance for unit irradiance
    /// `dot(N, L) × light colour`, to be multiplied by it.
    #[inline]
    pub fn direct(&self, l: Vec3, v: Vec3, n: Vec3) -> (Vec3, Vec3) {
        (self.diffuse * (1.0 / PI), brdf_ggx(l, v, n, self.specular, 1.0, self.roughness))
    }

    /// Indirect light (three.js `RE_IndirectDiffuse_Physical` and
    /// `RE_IndirectSpecular_Physical`): `irradiance` is ambient + hemisphere
    /// irradiance, `env_irradiance` the environment's irradiance at the normal
    /// and `env_radiance` its prefiltered radiance along the reflection.
    /// Returns (diffuse, specular) with ambient occlusion applied.
    pub fn indirect(
        &self,
        n: Vec3,
        v: Vec3,
        irradiance: Vec3,
        env_irradiance: Vec3,
        env_radiance: Vec3,
    ) -> (Vec3, Vec3) {
        let dot_nv = n.dot(v).clamp(0.0, 1.0);
        let (single, multi) = multiscattering(dot_nv, self.specular, 1.0, self.roughness);
        let total = single + multi;
        let cosine_weighted = env_irradiance * (1.0 / PI);
        let diffuse_env = self.diffuse * (1.0 - total.max_element()) * cosine_weighted;
        let diffuse = irradiance * self.diffuse * (1.0 / PI) + diffuse_env;
        let specular = env_radiance * single + multi * cosine_weighted;
        let spec_ao = if self.ao < 1.0 { specular_occlusion(dot_nv, self.ao, self.roughness) } else { 1.0 };
        (diffuse * self.ao, specular * spec_ao)
    }
}

/// three.js `F_Schlick` with a general f90.
#[inline]
pub fn f_schlick(f0: Vec3, f90: f32, dot_vh: f32) -> Vec3 {
    let fresnel = ((-5.55473 * dot_vh - 6.98316) * dot_vh).exp2();
    f0 * (1.0 - fresnel) + Vec3::splat(f90 * fresnel)
}

/// three.js `V_GGX_SmithCorrelated` (Heitz 2014, height-correlated Smith,
/// with the 1/(4 NL NV) folded in).
#[inline]
pub fn v_ggx_smith_correlated(alpha: f32, dot_nl: f32, dot_nv: f32) -> f32 {
    let a2 = alpha * alpha;
    let gv = dot_nl * (a2 + (1.0 - a2) * dot_nv * dot_nv).sqrt();
    let gl = dot_nv * (a2 + (1.0 - a2) * dot_nl * dot_nl).sqrt();
    0.5 / (gv + gl).max(1e-6)
}

/// three.js `D_GGX` (Trowbridge-Reitz).
#[inline]
pub fn d_ggx(alpha: f32, dot_nh: f32) -> f32 {
    let a2 = alpha * alpha;
    let denom = dot_nh * dot_nh * (a2 - 1.0) + 1.0;
    (1.0 / PI) * a2 / (denom * denom)
}

/// three.js `BRDF_GGX`: F × V × D, alpha = roughness².
#[inline]
pub fn brdf_ggx(l: Vec3, v: Vec3, n: Vec3, f0: Vec3, f90: f32, roughness: f32) -> Vec3 {
    let alpha = roughness * roughness;
    let h = (l + v).normalize_or_zero();
    let dot_nl = n.dot(l).clamp(0.0, 1.0);
    let dot_nv = n.dot(v).clamp(0.0, 1.0);
    let dot_nh = n.dot(h).clamp(0.0, 1.0);
    let dot_vh = v.dot(h).clamp(0.0, 1.0);
    f_schlick(f0, f90, dot_vh) * (v_ggx_smith_correlated(alpha, dot_nl, dot_nv) * d_ggx(alpha, dot_nh))
}

/// three.js `DFGApprox`: Karis's analytic fit of the split-sum DFG terms
/// (scale, bias) for f0.
#[inline]
pub fn dfg_approx(dot_nv: f32, roughness: f32) -> Vec2 {
    let c0 = [-1.0f32, -0.0275, -0.572, 0.022];
    let c1 = [1.0f32, 0.0425, 1.04, -0.04];
    let r = [0, 1, 2, 3].map(|i| roughness * c0[i] + c1[i]);
    let a004 = (r[0] * r[0]).min((-9.28 * dot_nv).exp2()) * r[0] + r[1];
    Vec2::new(-1.04 * a004 + r[2], 1.04 * a004 + r[3])
}

/// three.js `computeMultiscattering`: (single, multi) scattering weights.
#[inline]
pub fn multiscattering(dot_nv: f32, f0: Vec3, f90: f32, roughness: f32) -> (Vec3, Vec3) {
    let fab = dfg_approx(dot_nv, roughness);
    let fss_ess = f0 * fab.x + Vec3::splat(f90 * fab.y);
    let ess = fab.x + fab.y;
    let ems = 1.0 - ess;
    let f_avg = f0 + (Vec3::ONE - f0) * 0.047619;
    let fms = fss_ess * f_avg / (Vec3::ONE - ems * f_avg);
    (fss_ess, fms * ems)
}

/// three.js `computeSpecularOcclusion` (Lagarde).
#[inline]
pub fn specular_occlusion(dot_nv: f32, ao: f32, roughness: f32) -> f32 {
    ((dot_nv + ao).powf((-16.0 * roughness - 1.0).exp2()) - 1.0 + ao).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_rough_dielectric_head_on_is_lambert_plus_a_little_specular() {
        let s = Surface::from_factors(Vec3::ONE, 0.0, 1.0, 1.0);
        let (d, sp) = s.direct(Vec3::Z, Vec3::Z, Vec3::Z);
        assert!((d.x - 1.0 / PI).abs() < 1e-6);
        // F = 0.04, V = 0.5/(2·1) = 0.25, D = 1/π: 0.04 × 0.25 / π ≈ 0.0032.
        assert!((sp.x - 0.04 * 0.25 / PI).abs() < 5e-5, "{sp}");
        assert!(sp.x < 0.02 * d.x);
    }

    #[test]
    fn smooth_metal_has_no_diffuse_and_a_base_coloured_highlight() {
        let base = Vec3::new(1.0, 0.5, 0.2);
        let s = Surface::from_factors(base, 1.0, 0.0, 1.0);
        let (d, sp) = s.direct(Vec3::Z, Vec3::Z, Vec3::Z);
        assert_eq!(d, Vec3::ZERO);
        let ratio = sp / sp.x;
        assert!((ratio - base).abs().max_element() < 1e-3, "{ratio}");
        let (di, _) = s.indirect(Vec3::Z, Vec3::Z, Vec3::ONE, Vec3::ONE, Vec3::ONE);
        assert_eq!(di, Vec3::ZERO);
    }

    #[test]
    fn highlight_falls_with_roughness() {
        let mut last = f32::INFINITY;
        for r in [0.1, 0.3, 0.5, 0.7, 1.0] {
            let s = Surface::from_factors(Vec3::ONE, 0.0, r, 1.0);
            let peak = s.direct(Vec3::Z, Vec3::Z, Vec3::Z).1.x;
            assert!(peak < last);
            last = peak;
        }
    }

    #[test]
    fn white_furnace_energy_is_close_to_one() {
        // A white metal under a uniform white environment (radiance 1,
        // irradiance π) reflects about 1 with energy compensation.
        for r in [0.1f32, 0.5, 1.0] {
            let s = Surface::from_factors(Vec3::ONE, 1.0, r, 1.0);
            let (d, sp) = s.indirect(Vec3::Z, Vec3::Z, Vec3::ZERO, Vec3::splat(PI), Vec3::ONE);
            assert!((d + sp).x > 0.9 && (d + sp).x < 1.1, "r {r}: {}", (d + sp).x);
        }
    }

    #[test]
    fn dfg_is_in_range() {
        for i in 0..=10 {
            for j in 0..=10 {
                let f = dfg_approx(i as f32 / 10.0, j as f32 / 10.0);
                assert!(f.x >= -0.05 && f.y >= -0.05 && f.x + f.y <= 1.05, "{f}");
            }
        }
    }
}
