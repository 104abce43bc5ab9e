//! Lights prepared for shading, with three.js's attenuation formulas
//! (`lights_pars_begin.glsl.js`), in world space.

use std::f32::consts::PI;

use glam::Vec3;

use crate::scene::{Light, LightKind};

/// Hemisphere light: irradiance mixes ground and sky by the normal's elevation.
#[derive(Clone, Copy, Debug)]
pub struct Hemisphere {
    pub sky: Vec3,
    pub ground: Vec3,
    pub up: Vec3,
}

/// A light that arrives from one direction at a point (it can cast shadows).
#[derive(Clone, Copy, Debug)]
pub enum DirectLight {
    Directional {
        to_light: Vec3,
        color: Vec3,
    },
    Point {
        position: Vec3,
        color: Vec3,
        distance: f32,
        decay: f32,
    },
    Spot {
        position: Vec3,
        /// Unit vector from the target towards the light (three.js `spotLight.direction`).
        direction: Vec3,
        cone_cos: f32,
        penumbra_cos: f32,
        color: Vec3,
        distance: f32,
        decay: f32,
    },
}

/// Incoming light at a point: unit direction towards the light and its colour
/// after distance and cone attenuation.
#[derive(Clone, Copy, Debug)]
pub struct Incident {
    pub to_light: Vec3,
    pub color: Vec3,
}

/// three.js `getDistanceAttenuation`: 1/d^decay (floored at 0.01), smoothly cut
/// off at `distance` when it is set.
#[inline]
pub fn distance_attenuation(d: f32, cutoff: f32, decay: f32) -> f32 {
    let mut falloff = 1.0 / d.powf(decay).max(0.01);
    if cutoff > 0.0 {
        let r = d / cutoff;
        let f = (1.0 - r * r * r * r).clamp(0.0, 1.0);
        falloff *= f * f;
    }
    falloff
}

/// GLSL smoothstep; with equal edges (penumbra 0) it is a hard step, as GPUs give.
#[inline]
pub fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    if e1 <= e0 {
        return if x >= e0 { 1.0 } else { 0.0 };
    }
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl DirectLight {
    /// The light arriving at world point `p`, or `None` where it contributes nothing.
    #[inline]
    pub fn incident(&self, p: Vec3) -> Option<Incident> {
        match *self {
            DirectLight::Directional { to_light, color } => Some(Incident { to_light, color }),
            DirectLight::Point { position, color, distance, decay } => {
                let v = position - p;
                let d = v.length();
                let l = v / d.max(1e-20);
                Some(Incident { to_light: l, color: color * distance_attenuation(d, distance, decay) })
            }
            DirectLight::Spot { position, direction, cone_cos, penumbra_cos, color, distance, decay } => {
                let v = position - p;
                let d = v.length();
                let l = v / d.max(1e-20);
                let spot = smoothstep(cone_cos, penumbra_cos, l.dot(direction));
                if spot <= 0.0 {
                    return None;
                }
                Some(Incident { to_light: l, color: color * (spot * distance_attenuation(d, distance, decay)) })
            }
        }
    }
}

/// All of a scene's lights in the form the shade stage reads.
#[derive(Clone, Debug, Default)]
pub struct LightSetup {
    /// Sum of ambient lights' colour × intensity.
    pub ambient: Vec3,
    pub hemispheres: Vec<Hemisphere>,
    /// Direct lights in scene order, with the index of the scene light each came from.
    pub direct: Vec<(usize, DirectLight)>,
}

impl LightSetup {
    pub fn new(lights: &[Light]) -> Self {
        let mut setup = LightSetup::default();
        for (index, light) in lights.iter().enumerate() {
            let color = light.color * light.intensity;
            match light.kind {
                LightKind::Ambient => setup.ambient += color,
                LightKind::Hemisphere { ground_color } => setup.hemispheres.push(Hemisphere {
                    sky: color,
                    ground: ground_color * light.intensity,
                    up: light.position.normalize_or(Vec3::Y),
                }),
                LightKind::Directional { target } => setup.direct.push((
                    index,
                    DirectLight::Directional { to_light: (light.position - target).normalize_or(Vec3::Y), color },
                )),
                LightKind::Point { distance, decay } => {
                    setup.direct.push((index, DirectLight::Point { position: light.position, color, distance, decay }))
                }
                LightKind::Spot { target, angle, penumbra, distance, decay } => setup.direct.push((
                    index,
                    DirectLight::Spot {
                        position: light.position,
                        direction: (light.position - target).normalize_or(Vec3::Y),
                        cone_cos: angle.cos(),
                        penumbra_cos: (angle * (1.0 - penumbra)).cos(),
                        color,
                        distance,
                        decay,
                    },
                )),
            }
        }
        setup
    }

    /// Ambient plus hemisphere irradiance for a normal (three.js
    /// `getAmbientLightIrradiance` + `getHemisphereLightIrradiance`).
    #[inline]
    pub fn indirect_irradiance(&self, n: Vec3) -> Vec3 {
        let mut irradiance = self.ambient;
        for h in &self.hemispheres {
            let weight = 0.5 * n.dot(h.up) + 0.5;
            irradiance += h.ground.lerp(h.sky, weight);
        }
        irradiance
    }
}

/// three.js `BRDF_Lambert`.
#[inline]
pub fn brdf_lambert(diffuse: Vec3) -> Vec3 {
    diffuse * (1.0 / PI)
}

/// three.js `F_Schlick` with f90 = 1, in its spherical-Gaussian form.
#[inline]
pub fn f_schlick(f0: Vec3, dot_vh: f32) -> Vec3 {
    let fresnel = ((-5.55473 * dot_vh - 6.98316) * dot_vh).exp2();
    f0 * (1.0 - fresnel) + Vec3::splat(fresnel)
}

/// three.js `BRDF_BlinnPhong`: Fresnel × visibility (1/4) × normalised Blinn-Phong D.
#[inline]
pub fn brdf_blinn_phong(l: Vec3, v: Vec3, n: Vec3, specular: Vec3, shininess: f32) -> Vec3 {
    let h = (l + v).normalize_or_zero();
    let dot_nh = n.dot(h).clamp(0.0, 1.0);
    let dot_vh = v.dot(h).clamp(0.0, 1.0);
    let f = f_schlick(specular, dot_vh);
    let d = (1.0 / PI) * (shininess * 0.5 + 1.0) * dot_nh.powf(shininess);
    f * (0.25 * d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_light_falls_off_as_inverse_square_with_decay_2() {
        for d in [0.5f32, 1.0, 2.0, 4.0, 10.0] {
            assert!((distance_attenuation(d, 0.0, 2.0) - 1.0 / (d * d)).abs() < 1e-6);
        }
        // Floored at 0.01 so a light on the surface does not blow up.
        assert_eq!(distance_attenuation(0.0, 0.0, 2.0), 100.0);
        // Decay 0 is no falloff.
        assert_eq!(distance_attenuation(7.0, 0.0, 0.0), 1.0);
        // The cut-off distance brings it smoothly to zero.
        assert_eq!(distance_attenuation(5.0, 5.0, 2.0), 0.0);
        assert!(distance_attenuation(4.9, 5.0, 2.0) > 0.0);
    }

    #[test]
    fn spot_cone_edge_is_a_smoothstep_between_the_two_cosines() {
        let angle = 30f32.to_radians();
        let spot = DirectLight::Spot {
            position: Vec3::new(0.0, 1.0, 0.0),
            direction: Vec3::Y,
            cone_cos: angle.cos(),
            penumbra_cos: (angle * 0.5).cos(),
            color: Vec3::ONE,
            distance: 0.0,
            decay: 0.0,
        };
        let at = |deg: f32| {
            let p = Vec3::new(deg.to_radians().tan(), 0.0, 0.0);
            spot.incident(p).map_or(0.0, |i| i.color.x)
        };
        assert!((at(0.0) - 1.0).abs() < 1e-6);
        assert!((at(14.0) - 1.0).abs() < 1e-6);
        assert_eq!(at(31.0), 0.0);
        // Halfway between the cosines, smoothstep gives exactly 0.5.
        let mid = ((angle.cos() + (angle * 0.5).cos()) * 0.5).acos().to_degrees();
        assert!((at(mid) - 0.5).abs() < 1e-3, "{}", at(mid));
        // Monotonic across the penumbra.
        let mut last = 2.0;
        for i in 0..=40 {
            let v = at(14.0 + i as f32 * 0.4);
            assert!(v <= last + 1e-6);
            last = v;
        }
    }

    #[test]
    fn hemisphere_is_sky_straight_up_and_ground_straight_down() {
        let setup = LightSetup::new(&[Light::new(
            LightKind::Hemisphere { ground_color: Vec3::new(0.0, 0.0, 1.0) },
            Vec3::new(1.0, 0.0, 0.0),
            2.0,
            Vec3::new(0.0, 5.0, 0.0),
        )]);
        assert_eq!(setup.indirect_irradiance(Vec3::Y), Vec3::new(2.0, 0.0, 0.0));
        assert_eq!(setup.indirect_irradiance(-Vec3::Y), Vec3::new(0.0, 0.0, 2.0));
        assert_eq!(setup.indirect_irradiance(Vec3::X), Vec3::new(1.0, 0.0, 1.0));
    }
}
