//! The packet form of the plain standard material ([`super::standard`]):
//! three.js r187's `MeshStandardMaterial` for N lanes at once, with the scalar
//! `Surface` code's formulas and operation order in lane operations
//! (`simd::vector`), so the result differs from the scalar reference only by
//! f32 barycentrics and the polynomial `exp2` / `pow` / `atan2` / `asin`, and
//! is the same on every ISA path and packet width.
//!
//! Covered: base colour (map, vertex colour), metalness / roughness (factors
//! and maps: blue / green channels, glTF's metallicRoughness), normal and
//! bump maps (the packet kernel's tangent, object-space and bump paths run
//! before this),
//! emissive (map, intensity), the AO map, every direct light with its shadow,
//! ambient and hemisphere light and the environment (SH irradiance,
//! prefiltered radiance, DFG table, multi-scattering). The physical
//! material's layers (`StandardParams::physical`) are left to the scalar
//! shader ([`StandardUniforms::new`] says so per triangle).

// Lane loops index several parallel arrays by lane on purpose.
#![allow(clippy::needless_range_loop)]

use std::f32::consts::PI;

use glam::Vec3;

use super::ShadeContext;
use super::packet::incident;
use crate::scene::{Material, StandardParams};
use crate::shadow::lookup_simd::packet_filter;
use crate::shadow::terminator::SmoothPacket;
use crate::simd::math::{exp2, pow};
use crate::simd::vector::{F, M, V3};
use crate::texture::sample_simd::{PacketMap, UvPacket};

/// A standard material's per-triangle state for the packet kernel.
pub(super) struct StandardUniforms<'a> {
    params: &'a StandardParams,
    metalness_map: Option<PacketMap<'a>>,
    roughness_map: Option<PacketMap<'a>>,
    ao_map: Option<PacketMap<'a>>,
}

impl<'a> StandardUniforms<'a> {
    /// `None` where the material needs the scalar shader: the physical
    /// material's parameters (ior, specular, coat, sheen, iridescence,
    /// anisotropy, transmission).
    pub(super) fn new(material: &'a Material) -> Option<StandardUniforms<'a>> {
        let params = &material.standard;
        if params.physical.is_some() {
            return None;
        }
        Some(StandardUniforms {
            params,
            metalness_map: params.metalness_map.as_ref().map(PacketMap::new),
            roughness_map: params.roughness_map.as_ref().map(PacketMap::new),
            ao_map: params.ao_map.as_ref().map(PacketMap::new),
        })
    }
}

/// What the packet kernel has computed for one packet before the material.
pub(super) struct Point<'p, const N: usize> {
    pub position: V3<N>,
    /// The shading normal (normal map applied, flipped to the viewer's side).
    pub normal: V3<N>,
    pub view: V3<N>,
    /// three.js `diffuseColor`: colour × map × vertex colour.
    pub base: V3<N>,
    /// Emissive × map (intensity not applied).
    pub emissive: V3<N>,
    /// Barycentrics and their screen derivatives.
    pub w: &'p [F<N>; 3],
    pub dx: &'p [F<N>; 3],
    pub dy: &'p [F<N>; 3],
    pub uv: &'p UvPacket<N>,
    /// The triangle's vertex normals (for `geometryRoughness`).
    pub vertex_normals: [Vec3; 3],
    /// The shadow receiver's geometric normal and smooth surface, as the packet kernel's.
    pub receiver: Option<Vec3>,
    pub smooth: Option<SmoothPacket<N>>,
    /// The points relative to the tile origin `tile`.
    pub lx: F<N>,
    pub ly: F<N>,
    pub tile: (u32, u32),
    pub mask: M<N>,
}

/// The outgoing radiance of a standard surface (`ShadeContext::shade`'s
/// standard branch with `Surface::new`, `at_view`, `direct`, `indirect`, `compose`).
#[inline(always)]
pub(super) fn shade<const N: usize>(ctx: &ShadeContext, s: &StandardUniforms, p: &Point<N>) -> V3<N> {
    let (n, v, mask) = (p.normal, p.view, p.mask);
    let params = s.params;
    // Surface::new: metalness from blue, roughness from green, AO from red (three.js
    // metalnessmap_fragment, roughnessmap_fragment, aomap_fragment).
    let mut metalness = F::splat(params.metalness);
    let mut roughness = F::splat(params.roughness);
    if let Some(map) = &s.metalness_map {
        metalness *= map.sample(p.uv, mask)[2];
    }
    if let Some(map) = &s.roughness_map {
        roughness *= map.sample(p.uv, mask)[1];
    }
    // A match, not Option::map: a closure would be compiled out of line,
    // without the kernel's target features (as every closure below would).
    #[allow(clippy::manual_map)]
    let ao = match &s.ao_map {
        Some(map) => Some((map.sample(p.uv, mask)[0] - F::ONE) * params.ao_map_intensity + F::ONE),
        None => None,
    };
    // Surface::from_factors (lights_physical_fragment): f0 0.04, f90 1.
    let metalness = metalness.clamp(0.0, 1.0);
    // 1 − m, the weight of mix(·, ·, m)'s first operand.
    let dielectric = F::ONE - metalness;
    let diffuse = p.base.scale(dielectric);
    let f0 = F::splat(0.04);
    let blended = V3::new(
        f0 * dielectric + p.base.x * metalness,
        f0 * dielectric + p.base.y * metalness,
        f0 * dielectric + p.base.z * metalness,
    );
    // Surface::at_view: the roughness floor plus geometryRoughness, DFG at dot(N, V),
    // the direct-light multi-scattering compensation (lights_fragment_begin).
    let geometry_roughness = geometry_roughness(ctx.view_rotation, p);
    let roughness = (roughness.max(F::splat(super::standard::MIN_ROUGHNESS)) + geometry_roughness).min(F::ONE);
    let dot_nv = n.dot(v).clamp(0.0, 1.0);
    let (dfg_x, dfg_y) = super::dfg::dfg_packet(roughness, dot_nv);
    let ess = dfg_x + dfg_y;
    let k = F::ONE / ess - F::ONE;
    let compensation = V3::new(F::ONE + blended.x * k, F::ONE + blended.y * k, F::ONE + blended.z * k);

    // Direct lights (RE_Direct_Physical), shadows as the packet kernel's.
    let alpha = roughness * roughness;
    let mut reflected = V3::ZERO;
    for (k, (_, light)) in ctx.lights.direct.iter().enumerate() {
        let (l, color, valid) = incident(light, p.position);
        let dot_nl = n.dot(l).clamp(0.0, 1.0);
        let active = valid & dot_nl.gt(F::ZERO) & mask;
        if !active.any() {
            continue;
        }
        let visibility = light_visibility(ctx, k, p, l, active);
        let irradiance = color.scale(visibility).scale(dot_nl);
        // BRDF_GGX × compensation, and the diffuse less the dielectric Fresnel (Surface::direct_brdf).
        let h = (l + v).normalize_or_zero();
        let dot_nh = n.dot(h).clamp(0.0, 1.0);
        let dot_vh = v.dot(h).clamp(0.0, 1.0);
        let vd = v_ggx_smith_correlated(alpha, dot_nl, dot_nv) * d_ggx(alpha, dot_nh);
        let fresnel = exp2((dot_vh * -5.55473 - F::splat(6.98316)) * dot_vh);
        let one_minus = F::ONE - fresnel;
        let specular = V3::new(
            (blended.x * one_minus + fresnel) * vd * compensation.x,
            (blended.y * one_minus + fresnel) * vd * compensation.y,
            (blended.z * one_minus + fresnel) * vd * compensation.z,
        );
        let f_dielectric = f0 * one_minus + fresnel;
        let lambert = diffuse.scale(F::splat(1.0 / PI)).scale(F::ONE - f_dielectric);
        let sum = irradiance.mul_elem(lambert) + irradiance.mul_elem(specular);
        reflected = (reflected + sum).select(active, reflected);
    }

    // Ambient and hemisphere light (LightSetup::indirect_irradiance).
    let mut irradiance = V3::splat(ctx.lights.ambient);
    for h in &ctx.lights.hemispheres {
        let weight = n.dot(V3::splat(h.up)) * 0.5 + F::splat(0.5);
        irradiance += V3::splat(h.ground).scale(F::ONE - weight) + V3::splat(h.sky).scale(weight);
    }
    // The environment (ShadeContext::standard_indirect, envmap_physical_pars_fragment):
    // radiance along mix(reflect(−V, N), N, roughness⁴), bent towards N as roughness grows.
    let (env_irradiance, env_radiance) = match ctx.environment {
        Some(env) => {
            let k = F::splat(params.env_map_intensity);
            let r2 = roughness * roughness;
            let r4 = r2 * r2;
            let iv = -v;
            let reflect = iv - n.scale(iv.dot(n) * 2.0);
            let t = F::ONE - r4;
            let bent = V3::new(reflect.x * t + n.x * r4, reflect.y * t + n.y * r4, reflect.z * t + n.z * r4);
            let dir = bent.normalize_or(n);
            (env.irradiance_packet(n).scale(k), env.radiance_packet(dir, roughness, mask).scale(k))
        }
        None => (V3::ZERO, V3::ZERO),
    };
    // Surface::indirect_base: computeMultiscattering for the dielectric f0 (one
    // value for all channels) and the metal's (the base colour), mixed by metalness.
    let ems = F::ONE - ess;
    let single_d = f0 * dfg_x + dfg_y;
    let favg_d = 0.04f32 + (1.0 - 0.04f32) * 0.047619;
    let multi_d = (single_d * favg_d / (F::ONE - ems * favg_d)) * ems;
    let (dfg, d_, m_) = ((dfg_x, dfg_y, ems), dielectric, metalness);
    let ((sx, mx), (sy, my), (sz, mz)) = (metal(p.base.x, dfg), metal(p.base.y, dfg), metal(p.base.z, dfg));
    let single = V3::new(mix(single_d, sx, d_, m_), mix(single_d, sy, d_, m_), mix(single_d, sz, d_, m_));
    let multi = V3::new(mix(multi_d, mx, d_, m_), mix(multi_d, my, d_, m_), mix(multi_d, mz, d_, m_));
    let diffuse_weight = diffuse.scale(F::ONE - single_d - multi_d);
    let cosine_weighted = env_irradiance.scale(F::splat(1.0 / PI));
    let mut indirect_diffuse =
        irradiance.scale(F::splat(1.0 / PI)).mul_elem(diffuse_weight) + diffuse_weight.mul_elem(cosine_weighted);
    let mut indirect_specular = env_radiance.mul_elem(single) + multi.mul_elem(cosine_weighted);
    if let Some(ao) = ao {
        // aomap_fragment: AO on indirect diffuse, Lagarde's specular occlusion
        // (computeSpecularOcclusion) where ao < 1.
        let occlusion = (pow(dot_nv + ao, exp2(roughness * -16.0 - F::ONE)) - F::ONE + ao).clamp(0.0, 1.0);
        let spec_ao = ao.lt(F::ONE).select(occlusion, F::ONE);
        indirect_diffuse = indirect_diffuse.scale(ao);
        indirect_specular = indirect_specular.scale(spec_ao);
    }
    // Surface::compose (meshphysical.glsl.js): direct + indirect + emissive.
    let emissive = p.emissive.scale(F::splat(params.emissive_intensity));
    (reflected + (indirect_diffuse + indirect_specular)) + emissive
}

/// three.js `geometryRoughness`: the largest |component| of the view-space
/// derivatives of the non-perturbed normal (`shade::normal_derivatives`, then
/// `shade::geometry_roughness`).
#[inline(always)]
fn geometry_roughness<const N: usize>(view: glam::Mat3, p: &Point<N>) -> F<N> {
    let m = V3::lerp3(p.w, p.vertex_normals);
    let dm_dx = V3::lerp3(p.dx, p.vertex_normals);
    let dm_dy = V3::lerp3(p.dy, p.vertex_normals);
    let len = m.length();
    let degenerate = len.le(F::ZERO);
    let nm = V3::new(m.x / len, m.y / len, m.z / len);
    let (dx, dy) = (derivative(dm_dx, nm, len), derivative(dm_dy, nm, len));
    let (rx, ry) = (rotate(view, dx), rotate(view, dy));
    let g = V3::new(rx.x.abs().max(ry.x.abs()), rx.y.abs().max(ry.y.abs()), rx.z.abs().max(ry.z.abs()));
    // max_element: x.max(y.max(z)).
    let r = g.x.max(g.y.max(g.z));
    degenerate.select(F::ZERO, r)
}

/// `computeMultiscattering` for one channel of a metal's f0 `c` with f90 = 1
/// (standard::multiscattering): (single, multi) for DFG (x, y) and Ems.
#[inline(always)]
fn metal<const N: usize>(c: F<N>, (dfg_x, dfg_y, ems): (F<N>, F<N>, F<N>)) -> (F<N>, F<N>) {
    let single = c * dfg_x + dfg_y;
    let favg = c + (F::ONE - c) * 0.047619;
    (single, (single * favg / (F::ONE - ems * favg)) * ems)
}

/// GLSL mix(d, m, metalness) as glam's lerp: d·(1 − metalness) + m·metalness.
#[inline(always)]
fn mix<const N: usize>(d: F<N>, m: F<N>, dielectric: F<N>, metalness: F<N>) -> F<N> {
    d * dielectric + m * metalness
}

/// The derivative of the normalised `m` from that of m (`shade::normal_derivatives`):
/// (dm − n (n·dm)) / |m|.
#[inline(always)]
fn derivative<const N: usize>(dm: V3<N>, n: V3<N>, len: F<N>) -> V3<N> {
    let d = dm - n.scale(n.dot(dm));
    V3::new(d.x / len, d.y / len, d.z / len)
}

/// glam's Mat3 × Vec3: x_axis·v.x + y_axis·v.y + z_axis·v.z.
#[inline(always)]
fn rotate<const N: usize>(m: glam::Mat3, d: V3<N>) -> V3<N> {
    let (cx, cy, cz) = (m.x_axis, m.y_axis, m.z_axis);
    V3::new(
        d.x * cx.x + d.y * cy.x + d.z * cz.x,
        d.x * cx.y + d.y * cy.y + d.z * cz.y,
        d.x * cx.z + d.y * cy.z + d.z * cz.z,
    )
}

/// three.js `V_GGX_SmithCorrelated` (standard::v_ggx_smith_correlated).
#[inline(always)]
fn v_ggx_smith_correlated<const N: usize>(alpha: F<N>, dot_nl: F<N>, dot_nv: F<N>) -> F<N> {
    let a2 = alpha * alpha;
    let one_minus = F::ONE - a2;
    let gv = dot_nl * (a2 + one_minus * dot_nv * dot_nv).sqrt();
    let gl = dot_nv * (a2 + one_minus * dot_nl * dot_nl).sqrt();
    F::splat(0.5) / (gv + gl).max(F::splat(1e-6))
}

/// three.js `D_GGX` (standard::d_ggx).
#[inline(always)]
fn d_ggx<const N: usize>(alpha: F<N>, dot_nh: F<N>) -> F<N> {
    let a2 = alpha * alpha;
    let denom = dot_nh * dot_nh * (a2 - F::ONE) + F::ONE;
    F::splat(1.0 / PI) * a2 / (denom * denom)
}

/// Light `k`'s shadow visibility for the lanes of `active`: the packet lookup
/// where its filter has one, else the scalar `ShadowSet::visibility` per lane
/// (the same lookups as the Phong packet kernel's light loop).
#[inline(always)]
fn light_visibility<const N: usize>(ctx: &ShadeContext, k: usize, p: &Point<N>, to_light: V3<N>, active: M<N>) -> F<N> {
    let mut visibility = F::ONE;
    let (Some(gn), Some(maps)) = (p.receiver, ctx.shadows.direct[k].as_ref()) else {
        return visibility;
    };
    let kind = ctx.shadows.kind;
    let (position, n) = match p.smooth {
        Some(s) => s.lookup(p.position, to_light),
        None => (p.position, V3::splat(gn)),
    };
    let (x0, y0) = p.tile;
    if packet_filter(maps, kind) {
        // GL window position (bottom-left origin), as ShadowSet::visibility.
        let fx = p.lx + F::splat(x0 as f32);
        let fy = F::splat(ctx.shadows.image_height as f32) - (p.ly + F::splat(y0 as f32));
        return maps.visibility_packet(position, n, kind, fx, fy, active);
    }
    for i in 0..N {
        if active.lane(i) {
            let (px, py) = (x0 as f64 + p.lx.0[i] as f64, y0 as f64 + p.ly.0[i] as f64);
            visibility.0[i] = ctx.shadows.visibility(k, position.lane(i), n.lane(i), px, py);
        }
    }
    visibility
}
