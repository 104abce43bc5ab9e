//! three.js r187 `MeshStandardMaterial` (`lights_physical_fragment.glsl.js`,
//! `lights_fragment_begin.glsl.js`, `lights_physical_pars_fragment.glsl.js`,
//! `bsdfs.glsl.js`): Lambert diffuse scaled by (1 − F) and GGX specular with the
//! height-correlated Smith visibility, metalness / roughness workflow, the DFG
//! lookup table ([`super::dfg`]) for the split-sum environment term and the
//! multi-scattering energy compensation (Fdez-Agüera for indirect light,
//! Turquin for direct light), minimum roughness 0.045 plus `geometryRoughness`,
//! and the AO map applied to indirect light only. docs/threejs-r187-standard.md
//! has every formula with its chunk.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

pub use crate::scene::StandardParams;

/// A standard-material surface at one point, after its maps were read.
#[derive(Clone, Copy, Debug)]
pub struct Surface {
    /// three.js `diffuseColor`: the base colour (the metal's f0).
    pub base: Vec3,
    /// three.js `diffuseContribution`: base colour × (1 − metalness).
    pub diffuse: Vec3,
    /// Metalness in [0, 1].
    pub metalness: f32,
    /// three.js `specularColor`: the dielectric f0 (0.04 for the standard
    /// material; from ior and the specular extension for the physical one).
    pub specular: Vec3,
    /// three.js `specularColorBlended`: mix(specular, base colour, metalness).
    pub specular_blended: Vec3,
    /// three.js `specularF90`: mix(specularIntensity, 1, metalness), 1 for standard.
    pub f90: f32,
    /// Perceptual roughness: max(roughness, 0.045) + geometryRoughness, at most 1.
    pub roughness: f32,
    /// DFG table (scale, bias) at (roughness, dot(N, V)); set by [`Surface::at_view`].
    pub dfg: Vec2,
    /// three.js `multiScatteringCompensation` for direct specular.
    pub ms_compensation: Vec3,
    /// Ambient occlusion factor for indirect light (1 = none).
    pub ao: f32,
    /// The physical material's clear coat (strength > 0).
    pub clearcoat: Option<Clearcoat>,
    /// The physical material's sheen (a colour other than black).
    pub sheen: Option<Sheen>,
    /// The physical material's thin-film iridescence (strength and thickness > 0).
    pub iridescence: Option<Iridescence>,
    /// The physical material's anisotropy (strength > 0).
    pub anisotropy: Option<Anisotropy>,
    /// The physical material's transmission (factor > 0 before its map).
    pub transmission: Option<Transmission>,
}

/// Transmission and volume at one point (`transmission_fragment`, `USE_TRANSMISSION`).
#[derive(Clone, Copy, Debug)]
pub struct Transmission {
    /// Factor × the map's red channel.
    pub factor: f32,
    /// Thickness in object units × the map's green channel.
    pub thickness: f32,
    /// The material's ior, clamped to [1, 2.333].
    pub ior: f32,
    pub attenuation_distance: f32,
    pub attenuation_color: Vec3,
}

/// Anisotropic roughness at one point (`lights_physical_fragment`, `USE_ANISOTROPY`).
#[derive(Clone, Copy, Debug)]
pub struct Anisotropy {
    /// Strength in (0, 1].
    pub strength: f32,
    /// Unit direction in tangent space (three.js `anisotropyV` normalised).
    pub direction: Vec2,
    /// Roughness along the direction: mix(roughness², 1, strength²); set by [`Surface::at_view`].
    pub alpha_t: f32,
    /// The direction and its perpendicular in world space (three.js
    /// `anisotropyT`, `anisotropyB`); set by [`Surface::with_tangent_frame`].
    pub t: Vec3,
    pub b: Vec3,
}

/// A thin film at one point (`lights_fragment_begin`, `USE_IRIDESCENCE`).
#[derive(Clone, Copy, Debug)]
pub struct Iridescence {
    /// Strength in [0, 1].
    pub factor: f32,
    /// The film's index of refraction.
    pub ior: f32,
    /// Thickness in nm.
    pub thickness: f32,
    /// three.js `iridescenceFresnel`: mix(dielectric, metallic film Fresnel, metalness);
    /// set by [`Surface::at_view`].
    pub fresnel: Vec3,
    /// `iridescenceF0Dielectric`, `iridescenceF0Metallic`: the f0s of those.
    pub f0_dielectric: Vec3,
    pub f0_metallic: Vec3,
}

/// A clear coat layer at one point.
#[derive(Clone, Copy, Debug)]
pub struct Clearcoat {
    /// Strength in [0, 1].
    pub factor: f32,
    /// Perceptual roughness, floored and widened as the base's.
    pub roughness: f32,
    /// The coat's normal (three.js `geometryClearcoatNormal`); set by [`Surface::at_view`].
    pub normal: Vec3,
    /// dot(coat normal, V), clamped.
    pub dot_nv: f32,
    /// The DFG table at (coat roughness, dot_nv).
    pub dfg: Vec2,
}

/// A sheen layer at one point.
#[derive(Clone, Copy, Debug)]
pub struct Sheen {
    pub color: Vec3,
    /// In [1e-4, 1] (times the roughness map).
    pub roughness: f32,
}

/// Reflected radiance by layer, summed over lights before [`Surface::compose`]
/// layers them (three.js `reflectedLight`, `sheenSpecular*`, `clearcoatSpecular*`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reflected {
    /// Diffuse + specular of the base.
    pub base: Vec3,
    /// `base`'s diffuse and specular parts (three.js `totalDiffuse`,
    /// `totalSpecular`), which transmission needs apart.
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub sheen: Vec3,
    pub clearcoat: Vec3,
}

impl std::ops::AddAssign for Reflected {
    fn add_assign(&mut self, o: Reflected) {
        self.base += o.base;
        self.diffuse += o.diffuse;
        self.specular += o.specular;
        self.sheen += o.sheen;
        self.clearcoat += o.clearcoat;
    }
}

/// The environment's light at a point: irradiance at the normal, prefiltered
/// radiance along the reflection, and along the coat's reflection.
#[derive(Clone, Copy, Debug, Default)]
pub struct EnvLight {
    pub irradiance: Vec3,
    pub radiance: Vec3,
    pub clearcoat_radiance: Vec3,
}

/// three.js's minimum perceptual roughness (Filament's MIN_PERCEPTUAL_ROUGHNESS).
pub const MIN_ROUGHNESS: f32 = 0.045;

impl Surface {
    /// Reads the maps, each on its uv set, and builds the surface from a base
    /// colour. Call [`Surface::at_view`] before shading.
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
        let mut s = Surface::from_factors(base, metalness, roughness, ao);
        if let Some(p) = &params.physical {
            let sample = |map: &Option<crate::texture::TextureMap>| map.as_ref().map(sample);
            // lights_physical_fragment, IOR + USE_SPECULAR.
            let mut intensity = p.specular_intensity;
            let mut color = p.specular_color;
            if let Some(t) = sample(&p.specular_color_map) {
                color *= t.truncate();
            }
            if let Some(t) = sample(&p.specular_intensity_map) {
                intensity *= t.w;
            }
            let ior = p.ior.clamp(crate::scene::PhysicalParams::IOR_RANGE.0, crate::scene::PhysicalParams::IOR_RANGE.1);
            s.specular = super::physical::dielectric_f0(ior, color, intensity);
            s.f90 = intensity + (1.0 - intensity) * s.metalness;
            s.specular_blended = s.specular.lerp(base, s.metalness);
            let mut factor = p.clearcoat;
            if let Some(t) = sample(&p.clearcoat_map) {
                factor *= t.x;
            }
            let factor = factor.clamp(0.0, 1.0);
            if factor > 0.0 {
                let mut roughness = p.clearcoat_roughness;
                if let Some(t) = sample(&p.clearcoat_roughness_map) {
                    roughness *= t.y;
                }
                s.clearcoat = Some(Clearcoat { factor, roughness, normal: Vec3::Z, dot_nv: 1.0, dfg: Vec2::ZERO });
            }
            let mut color = p.sheen_color;
            if let Some(t) = sample(&p.sheen_color_map) {
                color *= t.truncate();
            }
            if color != Vec3::ZERO {
                let mut roughness = p.sheen_roughness.clamp(0.0001, 1.0);
                if let Some(t) = sample(&p.sheen_roughness_map) {
                    roughness *= t.w;
                }
                s.sheen = Some(Sheen { color, roughness });
            }
            let mut factor = p.iridescence;
            if let Some(t) = sample(&p.iridescence_map) {
                factor *= t.x;
            }
            let thickness = match sample(&p.iridescence_thickness_map) {
                Some(t) => {
                    let (lo, hi) = (p.iridescence_thickness_minimum, p.iridescence_thickness_maximum);
                    (hi - lo) * t.y + lo
                }
                None => p.iridescence_thickness_maximum,
            };
            // anisotropyVector = strength (cos rotation, sin rotation); a map turns
            // it by its own direction and scales it by its blue channel.
            let (sin, cos) = p.anisotropy_rotation.sin_cos();
            let vector = Vec2::new(cos, sin) * p.anisotropy;
            let v = match sample(&p.anisotropy_map) {
                Some(t) => {
                    let d = (Vec2::new(t.x, t.y) * 2.0 - Vec2::ONE).normalize_or_zero() * t.z;
                    Vec2::new(vector.x * d.x - vector.y * d.y, vector.y * d.x + vector.x * d.y)
                }
                None => vector,
            };
            let strength = v.length();
            if p.anisotropy > 0.0 && strength > 0.0 {
                s.anisotropy = Some(Anisotropy {
                    strength: strength.min(1.0),
                    direction: v / strength,
                    alpha_t: 0.0,
                    t: Vec3::X,
                    b: Vec3::Y,
                });
            }
            // A film of thickness 0 is none (three.js sets the strength to 0).
            let factor = factor.clamp(0.0, 1.0);
            if factor > 0.0 && thickness != 0.0 {
                s.iridescence = Some(Iridescence {
                    factor,
                    ior: p.iridescence_ior,
                    thickness,
                    fresnel: Vec3::ZERO,
                    f0_dielectric: Vec3::ZERO,
                    f0_metallic: Vec3::ZERO,
                });
            }
            // transmission_fragment: USE_TRANSMISSION is set by the factor alone.
            if p.transmission > 0.0 {
                let mut factor = p.transmission;
                if let Some(t) = sample(&p.transmission_map) {
                    factor *= t.x;
                }
                let mut thickness = p.thickness;
                if let Some(t) = sample(&p.thickness_map) {
                    thickness *= t.y;
                }
                s.transmission = Some(Transmission {
                    factor,
                    thickness,
                    ior,
                    attenuation_distance: p.attenuation_distance,
                    attenuation_color: p.attenuation_color,
                });
            }
        }
        s
    }

    /// The surface from factors (maps already applied), before [`Surface::at_view`].
    pub fn from_factors(base: Vec3, metalness: f32, roughness: f32, ao: f32) -> Surface {
        let metalness = metalness.clamp(0.0, 1.0);
        let specular = Vec3::splat(0.04);
        Surface {
            base,
            diffuse: base * (1.0 - metalness),
            metalness,
            specular,
            specular_blended: specular.lerp(base, metalness),
            f90: 1.0,
            roughness,
            dfg: Vec2::ZERO,
            ms_compensation: Vec3::ONE,
            ao,
            clearcoat: None,
            sheen: None,
            iridescence: None,
            anisotropy: None,
            transmission: None,
        }
    }

    /// Finishes the surface for one view (`lights_physical_fragment` and
    /// `lights_fragment_begin`): the roughness floor and `geometryRoughness`
    /// (the largest |component| of the non-perturbed view-space normal's screen
    /// derivatives), the DFG lookup at dot(N, V) and the direct-light
    /// multi-scattering compensation; the coat's the same at its own normal
    /// `clearcoat_normal`.
    pub fn at_view(mut self, geometry_roughness: f32, dot_nv: f32, clearcoat_normal: Vec3, view: Vec3) -> Surface {
        let finish = |r: f32| (r.max(MIN_ROUGHNESS) + geometry_roughness).min(1.0);
        self.roughness = finish(self.roughness);
        self.dfg = super::dfg::dfg(self.roughness, dot_nv.clamp(0.0, 1.0));
        // Turquin 2019, eq. 16: 1 + f0 (1/Ess − 1), Ess the white-furnace energy.
        let ess = self.dfg.x + self.dfg.y;
        self.ms_compensation = Vec3::ONE + self.specular_blended * (1.0 / ess - 1.0);
        if let Some(a) = &mut self.anisotropy {
            let alpha = self.roughness * self.roughness;
            a.alpha_t = alpha + (1.0 - alpha) * (a.strength * a.strength);
        }
        if let Some(ir) = &mut self.iridescence {
            use super::physical::{eval_iridescence, schlick_to_f0};
            let dot_nv = dot_nv.clamp(0.0, 1.0);
            let dielectric = eval_iridescence(1.0, ir.ior, dot_nv, ir.thickness, self.specular);
            let metallic = eval_iridescence(1.0, ir.ior, dot_nv, ir.thickness, self.base);
            ir.fresnel = dielectric.lerp(metallic, self.metalness);
            ir.f0_dielectric = schlick_to_f0(dielectric, 1.0, dot_nv);
            ir.f0_metallic = schlick_to_f0(metallic, 1.0, dot_nv);
        }
        if let Some(c) = &mut self.clearcoat {
            c.roughness = finish(c.roughness);
            c.normal = clearcoat_normal;
            c.dot_nv = clearcoat_normal.dot(view).clamp(0.0, 1.0);
            c.dfg = super::dfg::dfg(c.roughness, c.dot_nv);
        }
        self
    }

    /// Places the anisotropy direction with the tangent frame (T, B, N):
    /// anisotropyT = T x + B y, anisotropyB = B x − T y.
    pub fn with_tangent_frame(mut self, t: Vec3, b: Vec3) -> Surface {
        if let Some(a) = &mut self.anisotropy {
            let d = a.direction;
            a.t = t * d.x + b * d.y;
            a.b = b * d.x - t * d.y;
        }
        self
    }

    /// Whether a light from `l` reaches any layer (the base at `n` or the coat).
    #[inline]
    pub fn faces(&self, l: Vec3, n: Vec3) -> bool {
        n.dot(l) > 0.0 || self.clearcoat.is_some_and(|c| c.normal.dot(l) > 0.0)
    }

    /// Direct light (`RE_Direct_Physical`) from direction `l` with colour
    /// `light` (shadow applied): the reflected radiance of each layer.
    #[inline]
    pub fn direct(&self, l: Vec3, v: Vec3, n: Vec3, light: Vec3) -> Reflected {
        let mut out = Reflected::default();
        let mut irradiance = light * n.dot(l).clamp(0.0, 1.0);
        if let Some(c) = &self.clearcoat {
            let cc_irradiance = light * c.normal.dot(l).clamp(0.0, 1.0);
            out.clearcoat = cc_irradiance * super::physical::brdf_clearcoat(l, v, c.normal, c.roughness);
        }
        if let Some(sh) = &self.sheen {
            use super::physical::{brdf_sheen, ibl_sheen_brdf};
            out.sheen = irradiance * brdf_sheen(l, v, n, sh.color, sh.roughness);
            let albedo_v = ibl_sheen_brdf(n.dot(v), sh.roughness);
            let albedo_l = ibl_sheen_brdf(n.dot(l), sh.roughness);
            irradiance *= 1.0 - sh.color.max_element() * albedo_v.max(albedo_l);
        }
        let (d, s) = self.direct_brdf(l, v, n);
        out.diffuse = irradiance * d;
        out.specular = irradiance * s;
        out.base = out.diffuse + out.specular;
        out
    }

    /// The base's direct BRDF: (diffuse, specular) reflected radiance for unit
    /// irradiance `dot(N, L) × light colour`.
    #[inline]
    pub fn direct_brdf(&self, l: Vec3, v: Vec3, n: Vec3) -> (Vec3, Vec3) {
        if let Some(a) = &self.anisotropy {
            let (vd, dot_vh) = super::physical::ggx_vd_anisotropic(l, v, n, self.roughness, a.alpha_t, a.t, a.b);
            let mut f = f_schlick(self.specular_blended, self.f90, dot_vh);
            if let Some(ir) = &self.iridescence {
                f = f.lerp(ir.fresnel, ir.factor);
            }
            let specular = f * vd * self.ms_compensation;
            let fd = f_schlick(self.specular, self.f90, dot_vh);
            return (self.diffuse * (1.0 / PI) * (Vec3::ONE - fd), specular);
        }
        let specular = match &self.iridescence {
            // BRDF_GGX with F = mix(F, iridescenceFresnel, iridescence).
            Some(ir) => {
                let (vd, dot_vh) = ggx_vd(l, v, n, self.roughness);
                f_schlick(self.specular_blended, self.f90, dot_vh).lerp(ir.fresnel, ir.factor) * vd
            }
            None => brdf_ggx(l, v, n, self.specular_blended, self.f90, self.roughness),
        } * self.ms_compensation;
        // Light reflected by the specular interface does not reach the diffuse layer
        // (glTF fresnel_mix): F with the dielectric f0.
        let h = (l + v).normalize_or_zero();
        let f = f_schlick(self.specular, self.f90, v.dot(h).clamp(0.0, 1.0));
        (self.diffuse * (1.0 / PI) * (Vec3::ONE - f), specular)
    }

    /// Indirect light (`RE_IndirectDiffuse_Physical`, `RE_IndirectSpecular_Physical`,
    /// `aomap_fragment`): `irradiance` is ambient + hemisphere irradiance,
    /// `env` the environment's light. Returns each layer's radiance with
    /// ambient occlusion applied.
    pub fn indirect(&self, irradiance: Vec3, env: EnvLight, dot_nv: f32) -> Reflected {
        let (diffuse, specular) = self.indirect_base(irradiance, env.irradiance, env.radiance, dot_nv);
        let mut out = Reflected { base: diffuse + specular, diffuse, specular, ..Default::default() };
        if let Some(sh) = &self.sheen {
            // The sheen's share is taken from the base (1 − max(colour) × albedo)
            // and added for ambient and environment irradiance alike.
            let albedo = super::physical::ibl_sheen_brdf(dot_nv, sh.roughness);
            let k = 1.0 - sh.color.max_element() * albedo;
            out.base *= k;
            out.diffuse *= k;
            out.specular *= k;
            out.sheen = (irradiance + env.irradiance) * sh.color * (albedo * (1.0 / PI)) * self.ao;
        }
        if let Some(c) = &self.clearcoat {
            let weight = super::physical::environment_brdf(c.dfg, Vec3::splat(super::physical::CLEARCOAT_F0), 1.0);
            out.clearcoat = env.clearcoat_radiance * weight * self.ao;
        }
        out
    }

    /// The base's indirect (diffuse, specular), AO applied.
    pub fn indirect_base(&self, irradiance: Vec3, env_irradiance: Vec3, env_radiance: Vec3, dot_nv: f32) -> (Vec3, Vec3) {
        // computeMultiscatteringIridescence: Fr = mix(f0, iridescence f0, iridescence).
        let (f0_d, f0_m) = match &self.iridescence {
            Some(ir) => (self.specular.lerp(ir.f0_dielectric, ir.factor), self.base.lerp(ir.f0_metallic, ir.factor)),
            None => (self.specular, self.base),
        };
        let (single_d, multi_d) = multiscattering(self.dfg, f0_d, self.f90);
        let (single_m, multi_m) = multiscattering(self.dfg, f0_m, self.f90);
        let single = single_d.lerp(single_m, self.metalness);
        let multi = multi_d.lerp(multi_m, self.metalness);
        // Energy reflected by the (dielectric) specular lobe does not reach the diffuse layer.
        let diffuse_weight = self.diffuse * (Vec3::ONE - single_d - multi_d);
        let cosine_weighted = env_irradiance * (1.0 / PI);
        let diffuse = irradiance * (1.0 / PI) * diffuse_weight + diffuse_weight * cosine_weighted;
        let specular = env_radiance * single + multi * cosine_weighted;
        let spec_ao = if self.ao < 1.0 { specular_occlusion(dot_nv, self.ao, self.roughness) } else { 1.0 };
        (diffuse * self.ao, specular * spec_ao)
    }

    /// The outgoing radiance (`meshphysical.glsl.js`): base + emissive + sheen,
    /// under the coat: × (1 − coat × Fcc) + coat × coat specular.
    pub fn compose(&self, r: Reflected, emissive: Vec3) -> Vec3 {
        self.coat(r.base + emissive + r.sheen, r)
    }

    /// [`Surface::compose`] for a transmissive surface (`transmission_fragment`):
    /// totalDiffuse = mix(totalDiffuse, transmitted, transmission), then
    /// totalDiffuse + totalSpecular + emissive + sheen under the coat.
    pub fn compose_transmitted(&self, r: Reflected, emissive: Vec3, transmitted: Vec3, factor: f32) -> Vec3 {
        // GLSL mix(x, y, a) = x (1 − a) + y a.
        let diffuse = r.diffuse * (1.0 - factor) + transmitted * factor;
        self.coat(diffuse + r.specular + emissive + r.sheen, r)
    }

    /// The clear coat over the layers beneath (`under`).
    fn coat(&self, under: Vec3, r: Reflected) -> Vec3 {
        match &self.clearcoat {
            Some(c) => {
                let fcc = f_schlick(Vec3::splat(super::physical::CLEARCOAT_F0), 1.0, c.dot_nv);
                under * (Vec3::ONE - fcc * c.factor) + r.clearcoat * c.factor
            }
            None => under,
        }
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
    let (vd, dot_vh) = ggx_vd(l, v, n, roughness);
    f_schlick(f0, f90, dot_vh) * vd
}

/// `BRDF_GGX`'s V × D, with the dot(V, H) its Fresnel term takes.
#[inline]
pub fn ggx_vd(l: Vec3, v: Vec3, n: Vec3, roughness: f32) -> (f32, f32) {
    let alpha = roughness * roughness;
    let h = (l + v).normalize_or_zero();
    let dot_nl = n.dot(l).clamp(0.0, 1.0);
    let dot_nv = n.dot(v).clamp(0.0, 1.0);
    let dot_nh = n.dot(h).clamp(0.0, 1.0);
    let dot_vh = v.dot(h).clamp(0.0, 1.0);
    (v_ggx_smith_correlated(alpha, dot_nl, dot_nv) * d_ggx(alpha, dot_nh), dot_vh)
}

/// three.js `computeMultiscattering` (Fdez-Agüera 2019): (single, multi)
/// scattering weights for a DFG pair `fab`.
#[inline]
pub fn multiscattering(fab: Vec2, f0: Vec3, f90: f32) -> (Vec3, Vec3) {
    let fss_ess = f0 * fab.x + Vec3::splat(f90 * fab.y);
    let ess = fab.x + fab.y;
    let ems = 1.0 - ess;
    let f_avg = f0 + (Vec3::ONE - f0) * 0.047619; // 1/21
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

    fn surface(base: Vec3, metalness: f32, roughness: f32, dot_nv: f32) -> Surface {
        Surface::from_factors(base, metalness, roughness, 1.0).at_view(0.0, dot_nv, Vec3::Z, Vec3::Z)
    }

    #[test]
    fn white_rough_dielectric_head_on_is_lambert_less_fresnel_plus_a_little_specular() {
        let s = surface(Vec3::ONE, 0.0, 1.0, 1.0);
        let (d, sp) = s.direct_brdf(Vec3::Z, Vec3::Z, Vec3::Z);
        // (1 − F), F = Schlick at dot(V, H) = 1: fresnel = exp2(−12.54) ≈ 1.7e-4.
        let fresnel = (-5.55473f32 - 6.98316).exp2();
        let f = 0.04 * (1.0 - fresnel) + fresnel;
        assert!((d.x - (1.0 - f) / PI).abs() < 1e-6, "{d}");
        // F = 0.04, V = 0.5/(2·1) = 0.25, D = 1/π, times the compensation 1 + 0.04 (1/Ess − 1).
        let ess = s.dfg.x + s.dfg.y;
        let expected = f * 0.25 / PI * (1.0 + 0.04 * (1.0 / ess - 1.0));
        assert!((sp.x - expected).abs() < 1e-6, "{sp} vs {expected}");
        assert!(sp.x < 0.02 * d.x);
    }

    #[test]
    fn smooth_metal_has_no_diffuse_and_a_base_coloured_highlight() {
        let base = Vec3::new(1.0, 0.5, 0.2);
        let s = surface(base, 1.0, 0.0, 1.0);
        assert_eq!(s.roughness, MIN_ROUGHNESS);
        let (d, sp) = s.direct_brdf(Vec3::Z, Vec3::Z, Vec3::Z);
        assert_eq!(d, Vec3::ZERO);
        let ratio = sp / sp.x;
        assert!((ratio - base).abs().max_element() < 1e-3, "{ratio}");
        let (di, _) = s.indirect_base(Vec3::ONE, Vec3::ONE, Vec3::ONE, 1.0);
        assert_eq!(di, Vec3::ZERO);
    }

    #[test]
    fn highlight_falls_with_roughness() {
        let mut last = f32::INFINITY;
        for r in [0.1, 0.3, 0.5, 0.7, 1.0] {
            let s = surface(Vec3::ONE, 0.0, r, 1.0);
            let peak = s.direct_brdf(Vec3::Z, Vec3::Z, Vec3::Z).1.x;
            assert!(peak < last);
            last = peak;
        }
    }

    #[test]
    fn geometry_roughness_adds_to_the_floor_and_caps_at_one() {
        let s = Surface::from_factors(Vec3::ONE, 0.0, 0.0, 1.0).at_view(0.1, 1.0, Vec3::Z, Vec3::Z);
        assert_eq!(s.roughness, MIN_ROUGHNESS + 0.1);
        let s = Surface::from_factors(Vec3::ONE, 0.0, 0.95, 1.0).at_view(0.1, 1.0, Vec3::Z, Vec3::Z);
        assert_eq!(s.roughness, 1.0);
    }

    #[test]
    fn white_furnace_energy_is_close_to_one() {
        // A white metal under a uniform white environment (radiance 1,
        // irradiance π) reflects about 1 with energy compensation.
        for r in [0.1f32, 0.5, 1.0] {
            let s = surface(Vec3::ONE, 1.0, r, 1.0);
            let (d, sp) = s.indirect_base(Vec3::ZERO, Vec3::splat(PI), Vec3::ONE, 1.0);
            assert!((d + sp).x > 0.98 && (d + sp).x < 1.02, "r {r}: {}", (d + sp).x);
        }
    }

    #[test]
    fn direct_compensation_restores_the_white_furnace_energy_of_a_white_metal() {
        // f0 = 1: the compensated lobe's directional albedo is Ess × (1/Ess) = 1;
        // check the factor itself.
        let s = surface(Vec3::ONE, 1.0, 1.0, 0.5);
        let ess = s.dfg.x + s.dfg.y;
        assert!((s.ms_compensation.x * ess - 1.0).abs() < 1e-6);
        assert!(s.ms_compensation.x > 1.2, "rough metal gains energy: {}", s.ms_compensation);
    }
}
