//! three.js r187 `MeshPhysicalMaterial`'s layers as plain functions
//! (`lights_physical_pars_fragment.glsl.js`): the clear coat's GGX lobe and
//! environment term, and the Charlie sheen with its albedo scaling. The
//! standard surface ([`super::standard::Surface`]) calls them; the formulas
//! are listed in docs/threejs-r187-standard.md.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use super::standard::{MIN_ROUGHNESS, brdf_ggx};

/// The clear coat's f0 and f90 (three.js: `clearcoatF0 = vec3(0.04)`, `clearcoatF90 = 1`).
pub const CLEARCOAT_F0: f32 = 0.04;

/// The dielectric f0 of the physical material (`lights_physical_fragment`):
/// min(((ior − 1)/(ior + 1))² × specularColor, 1) × specularIntensity.
#[inline]
pub fn dielectric_f0(ior: f32, specular_color: Vec3, specular_intensity: f32) -> Vec3 {
    let r = (ior - 1.0) / (ior + 1.0);
    (specular_color * (r * r)).min(Vec3::ONE) * specular_intensity
}

/// `BRDF_GGX_Clearcoat`: the coat's GGX lobe, f0 0.04, f90 1, roughness at least 0.045.
#[inline]
pub fn brdf_clearcoat(l: Vec3, v: Vec3, n: Vec3, roughness: f32) -> Vec3 {
    brdf_ggx(l, v, n, Vec3::splat(CLEARCOAT_F0), 1.0, roughness.max(MIN_ROUGHNESS))
}

/// `EnvironmentBRDF`: the split-sum specular weight f0 × dfg.x + f90 × dfg.y.
#[inline]
pub fn environment_brdf(dfg: Vec2, f0: Vec3, f90: f32) -> Vec3 {
    f0 * dfg.x + Vec3::splat(f90 * dfg.y)
}

/// `D_Charlie` (Estevez & Kulla 2017), alpha = roughness².
#[inline]
pub fn d_charlie(roughness: f32, dot_nh: f32) -> f32 {
    let alpha = roughness * roughness;
    let inv_alpha = 1.0 / alpha;
    let cos2h = dot_nh * dot_nh;
    // 2^(-14/2): keeps sin2h^2 > 0 in fp16 (three.js's floor, kept for equal results).
    let sin2h = (1.0 - cos2h).max(0.0078125);
    (2.0 + inv_alpha) * sin2h.powf(inv_alpha * 0.5) / (2.0 * PI)
}

/// `V_Neubelt` (Neubelt & Pettineo 2013).
#[inline]
pub fn v_neubelt(dot_nv: f32, dot_nl: f32) -> f32 {
    (1.0 / (4.0 * (dot_nl + dot_nv - dot_nl * dot_nv))).clamp(0.0, 1.0)
}

/// `BRDF_Sheen`: sheen colour × D_Charlie × V_Neubelt.
#[inline]
pub fn brdf_sheen(l: Vec3, v: Vec3, n: Vec3, color: Vec3, roughness: f32) -> Vec3 {
    let h = (l + v).normalize_or_zero();
    let dot_nl = n.dot(l).clamp(0.0, 1.0);
    let dot_nv = n.dot(v).clamp(0.0, 1.0);
    let dot_nh = n.dot(h).clamp(0.0, 1.0);
    color * (d_charlie(roughness, dot_nh) * v_neubelt(dot_nv, dot_nl))
}

/// `IBLSheenBRDF`: a curve fit of the Charlie sheen's directional albedo.
#[inline]
pub fn ibl_sheen_brdf(dot_nv: f32, roughness: f32) -> f32 {
    let dot_nv = dot_nv.clamp(0.0, 1.0);
    let r2 = roughness * roughness;
    let r_inv = 1.0 / (roughness + 0.1);
    let a = -1.9362 + 1.0678 * roughness + 0.4573 * r2 - 0.8469 * r_inv;
    let b = -0.6014 + 0.5538 * roughness - 0.4670 * r2 - 0.1255 * r_inv;
    (a * dot_nv + b).exp().clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ior_one_and_a_half_is_four_percent() {
        assert!((dielectric_f0(1.5, Vec3::ONE, 1.0) - Vec3::splat(0.04)).abs().max_element() < 1e-7);
        // ior 1 reflects nothing; a large specular colour saturates at 1 before the intensity.
        assert_eq!(dielectric_f0(1.0, Vec3::ONE, 1.0), Vec3::ZERO);
        assert_eq!(dielectric_f0(1.5, Vec3::splat(100.0), 0.5), Vec3::splat(0.5));
    }

    #[test]
    fn charlie_is_a_normalised_distribution() {
        // ∫ D(h) (n·h) dω over the hemisphere is 1 for a microfacet distribution.
        for r in [0.3f32, 0.6, 1.0] {
            let steps = 20000;
            let mut sum = 0.0f64;
            for i in 0..steps {
                let theta = (i as f64 + 0.5) / steps as f64 * std::f64::consts::FRAC_PI_2;
                let d = d_charlie(r, theta.cos() as f32) as f64;
                sum += d * theta.cos() * theta.sin() * std::f64::consts::TAU * (std::f64::consts::FRAC_PI_2 / steps as f64);
            }
            assert!((sum - 1.0).abs() < 0.02, "r {r}: {sum}");
        }
    }

    #[test]
    fn sheen_albedo_is_a_fraction() {
        for r in [0.05f32, 0.3, 0.7, 1.0] {
            for c in [0.0f32, 0.5, 1.0] {
                let a = ibl_sheen_brdf(c, r);
                assert!((0.0..=1.0).contains(&a), "{a}");
            }
        }
    }
}
