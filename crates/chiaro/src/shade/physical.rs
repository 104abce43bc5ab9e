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

/// `BRDF_GGX`'s V × D under `USE_ANISOTROPY` (Filament's anisotropic GGX):
/// α_B = roughness², α_T = max(alpha_t, α_B) along `t`, `b` its perpendicular.
/// Returns (V × D, dot(V, H)).
#[allow(clippy::too_many_arguments)]
pub fn ggx_vd_anisotropic(l: Vec3, v: Vec3, n: Vec3, roughness: f32, alpha_t: f32, t: Vec3, b: Vec3) -> (f32, f32) {
    let roughness = roughness.max(MIN_ROUGHNESS);
    let alpha = roughness * roughness;
    let alpha_t = alpha_t.max(alpha);
    let h = (l + v).normalize_or_zero();
    let dot_nl = n.dot(l).clamp(0.0, 1.0);
    let dot_nv = n.dot(v).clamp(0.0, 1.0);
    let dot_nh = n.dot(h).clamp(0.0, 1.0);
    let dot_vh = v.dot(h).clamp(0.0, 1.0);
    let (dot_tl, dot_tv, dot_th) = (t.dot(l), t.dot(v), t.dot(h));
    let (dot_bl, dot_bv, dot_bh) = (b.dot(l), b.dot(v), b.dot(h));
    // V_GGX_SmithCorrelated_Anisotropic.
    let gv = dot_nl * Vec3::new(alpha_t * dot_tv, alpha * dot_bv, dot_nv).length();
    let gl = dot_nv * Vec3::new(alpha_t * dot_tl, alpha * dot_bl, dot_nl).length();
    let vis = 0.5 / (gv + gl).max(1e-6);
    // D_GGX_Anisotropic.
    let a2 = alpha_t * alpha;
    let w = Vec3::new(alpha * dot_th, alpha_t * dot_bh, a2 * dot_nh);
    // (w·w > 0 unless H is orthogonal to T, B and N at once; kept finite.)
    let w2 = a2 / w.dot(w).max(1e-30);
    (vis * ((1.0 / PI) * a2 * w2 * w2), dot_vh)
}

/// The environment lookup's bent normal under anisotropy
/// (`getIBLAnisotropyRadiance`, Filament): the normal bent across the
/// anisotropy bitangent, back towards `n` as anisotropy or roughness fall.
#[inline]
pub fn anisotropic_bent_normal(v: Vec3, n: Vec3, roughness: f32, bitangent: Vec3, anisotropy: f32) -> Vec3 {
    let bent = bitangent.cross(v).cross(bitangent).normalize_or(n);
    let k = 1.0 - anisotropy * (1.0 - roughness);
    let k2 = k * k;
    bent.lerp(n, k2 * k2).normalize_or(n)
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

/// `Schlick_to_F0`: the f0 whose Schlick curve passes through `f` at `dot_vh`.
#[inline]
pub fn schlick_to_f0(f: Vec3, f90: f32, dot_vh: f32) -> Vec3 {
    let x = (1.0 - dot_vh).clamp(0.0, 1.0);
    let x2 = x * x;
    let x5 = (x * x2 * x2).clamp(0.0, 0.9999);
    (f - Vec3::splat(f90 * x5)) / (1.0 - x5)
}

/// XYZ to linear sRGB (three.js `XYZ_TO_REC709`, column-major there).
#[allow(clippy::excessive_precision)] // three.js's constants, kept as written there.
const XYZ_TO_REC709: [[f32; 3]; 3] =
    [[3.2404542, -0.9692660, 0.0556434], [-1.5371385, 1.8760108, -0.2040259], [-0.4985314, 0.0415560, 1.0572252]];

/// `evalSensitivity` (Belcour & Barla 2017): the XYZ sensitivity curves in
/// Fourier space at optical path difference `opd` (nm), as linear sRGB.
fn eval_sensitivity(opd: f32, shift: Vec3) -> Vec3 {
    let phase = 2.0 * PI * opd * 1.0e-9;
    let val = Vec3::new(5.4856e-13, 4.4201e-13, 5.2481e-13);
    let pos = Vec3::new(1.6810e+06, 1.7953e+06, 2.2084e+06);
    let var = Vec3::new(4.3278e+09, 9.3046e+09, 6.6121e+09);
    let cos = |v: Vec3| Vec3::new(v.x.cos(), v.y.cos(), v.z.cos());
    let exp = |v: Vec3| Vec3::new(v.x.exp(), v.y.exp(), v.z.exp());
    let sqrt = |v: Vec3| Vec3::new(v.x.sqrt(), v.y.sqrt(), v.z.sqrt());
    let mut xyz = val * sqrt(var * (2.0 * PI)) * cos(pos * phase + shift) * exp(-(var * (phase * phase)));
    xyz.x += 9.7470e-14 * (2.0 * PI * 4.5282e+09f32).sqrt() * (2.2399e+06 * phase + shift.x).cos()
        * (-4.5282e+09 * phase * phase).exp();
    xyz /= 1.0685e-7;
    let m = XYZ_TO_REC709;
    Vec3::new(
        m[0][0] * xyz.x + m[1][0] * xyz.y + m[2][0] * xyz.z,
        m[0][1] * xyz.x + m[1][1] * xyz.y + m[2][1] * xyz.z,
        m[0][2] * xyz.x + m[1][2] * xyz.y + m[2][2] * xyz.z,
    )
}

/// `evalIridescence` (Belcour & Barla 2017, "A Practical Extension to
/// Microfacet Theory for the Modeling of Varying Iridescence"): the Fresnel
/// reflectance of a thin film of index `eta2` and `thickness` nm over a base
/// of f0 `base_f0`, seen at cos θ₁ from outside index `outside`.
pub fn eval_iridescence(outside: f32, eta2: f32, cos_theta1: f32, thickness: f32, base_f0: Vec3) -> Vec3 {
    // The film's index goes to the outside's as the film vanishes.
    let t = (thickness / 0.03).clamp(0.0, 1.0);
    let smooth = t * t * (3.0 - 2.0 * t);
    let ior = outside + (eta2 - outside) * smooth;
    let sin_theta2_sq = (outside / ior) * (outside / ior) * (1.0 - cos_theta1 * cos_theta1);
    let cos_theta2_sq = 1.0 - sin_theta2_sq;
    if cos_theta2_sq < 0.0 {
        // Total internal reflection.
        return Vec3::ONE;
    }
    let cos_theta2 = cos_theta2_sq.sqrt();
    // First interface.
    let r0 = (ior - outside) / (ior + outside);
    let r0 = r0 * r0;
    let r12 = super::standard::f_schlick(Vec3::splat(r0), 1.0, cos_theta1).x;
    let t121 = 1.0 - r12;
    let phi12 = if ior < outside { PI } else { 0.0 };
    let phi21 = PI - phi12;
    // Second interface.
    let f0 = base_f0.clamp(Vec3::ZERO, Vec3::splat(0.9999));
    let sqrt_f0 = Vec3::new(f0.x.sqrt(), f0.y.sqrt(), f0.z.sqrt());
    let base_ior = (Vec3::ONE + sqrt_f0) / (Vec3::ONE - sqrt_f0);
    let d = (base_ior - Vec3::splat(ior)) / (base_ior + Vec3::splat(ior));
    let r1 = d * d;
    let r23 = super::standard::f_schlick(r1, 1.0, cos_theta2);
    let phi23 = Vec3::new(
        if base_ior.x < ior { PI } else { 0.0 },
        if base_ior.y < ior { PI } else { 0.0 },
        if base_ior.z < ior { PI } else { 0.0 },
    );
    // Phase shift.
    let opd = 2.0 * ior * thickness * cos_theta2;
    let phi = Vec3::splat(phi21) + phi23;
    // Compound terms.
    let r123 = (r23 * r12).clamp(Vec3::splat(1e-5), Vec3::splat(0.9999));
    let sqrt_r123 = Vec3::new(r123.x.sqrt(), r123.y.sqrt(), r123.z.sqrt());
    let rs = r23 * (t121 * t121) / (Vec3::ONE - r123);
    // m = 0: the DC term; m = 1, 2: pairs of diracs.
    let mut i = Vec3::splat(r12) + rs;
    let mut cm = rs - Vec3::splat(t121);
    for m in 1..=2 {
        cm *= sqrt_r123;
        let sm = eval_sensitivity(m as f32 * opd, phi * m as f32) * 2.0;
        i += cm * sm;
    }
    // Out-of-gamut colours are clamped to 0.
    i.max(Vec3::ZERO)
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
