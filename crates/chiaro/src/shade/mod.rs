//! Shade stage: each visible pixel of a tile is shaded once per distinct triangle
//! covering it, with perspective-correct attributes and exact derivatives; then
//! samples are resolved into the tile's colour and passes.

pub mod bump;
pub mod detail;
pub mod interpolate;
pub mod lights;
pub mod normal_map;
pub mod packet;
pub mod standard;

use glam::{Vec2, Vec3};

use crate::geometry::VertexBuffer;
use crate::raster::{NO_TRIANGLE, VisBuffer};
use crate::scene::{Material, MaterialKind, Object, Side};
use crate::setup::ShadeTriangle;
use interpolate::barycentrics;
use lights::{LightSetup, brdf_blinn_phong, brdf_lambert};

/// Everything the shade stage reads, shared by all tiles.
pub struct ShadeContext<'a> {
    pub vertices: &'a VertexBuffer,
    pub triangles: &'a [ShadeTriangle],
    pub objects: &'a [Object],
    pub materials: &'a [Material],
    pub lights: &'a LightSetup,
    pub camera_position: glam::Vec3,
    /// Unit viewing direction; used as the view vector for orthographic cameras.
    pub camera_forward: glam::Vec3,
    pub orthographic: bool,
    pub background: Vec3,
    /// Image-based light for the standard material (diffuse SH + prefiltered specular).
    pub environment: Option<&'a crate::environment::Environment>,
    /// Set when the environment is shown as the background.
    pub background_rays: Option<crate::environment::BackgroundRays>,
    pub shadows: &'a crate::shadow::ShadowSet,
}

/// The shaded result of one triangle at one pixel.
#[derive(Clone, Copy, Debug)]
pub struct Fragment {
    /// Linear outgoing radiance.
    pub color: Vec3,
    pub albedo: Vec3,
    /// World-space unit shading normal, facing the viewer's side.
    pub normal: Vec3,
    /// First uv set before any texture transform.
    pub uv: Vec2,
    /// Distance along the camera's viewing axis.
    pub depth: f32,
    /// Base alpha × map alpha × vertex alpha × opacity (used by `AlphaMode`).
    pub alpha: f32,
}

impl ShadeContext<'_> {
    /// Shades triangle `index` at pixel-space point (x, y).
    pub fn shade(&self, index: u32, x: f64, y: f64) -> Fragment {
        let tri = &self.triangles[index as usize];
        let [i0, i1, i2] = tri.vertices.map(|v| v as usize);
        let b = barycentrics(&tri.planes, x, y);
        let vb = self.vertices;
        let position = interpolate::lerp3(&b.w, [vb.world[i0], vb.world[i1], vb.world[i2]]);
        let (uv, duv_dx, duv_dy) = b.interpolate([vb.uv[i0], vb.uv[i1], vb.uv[i2]]);
        let mut normal = interpolate::lerp3(&b.w, [vb.normal[i0], vb.normal[i1], vb.normal[i2]]).normalize_or_zero();
        let object = &self.objects[tri.object as usize];
        let material = &self.materials[object.material];
        if detail::has_detail(material) {
            let vertices = [i0, i1, i2];
            let point = detail::SurfacePoint { bary: &b, vertices, buffer: vb, normal, uv, duv_dx, duv_dy };
            normal = detail::shading_normal(material, object, &point);
        }
        // Shadow lookups need the triangle's own plane (its geometric normal).
        let receives = object.receive_shadow && !self.shadows.channels.is_empty();
        let geometric_normal = if receives { geometric_normal(vb, [i0, i1, i2]) } else { Vec3::ZERO };
        // three.js: BackSide negates the normal; DoubleSide flips it on back faces.
        let flip = match material.side {
            Side::Front => false,
            Side::Back => true,
            Side::Double => !tri.front_facing,
        };
        if flip {
            normal = -normal;
        }
        let view_dir = if self.orthographic {
            -self.camera_forward
        } else {
            (self.camera_position - position).normalize_or_zero()
        };
        let mut diffuse = material.color;
        let mut alpha = material.opacity;
        if let Some(map) = &material.map {
            let texel = map.sample(uv, duv_dx, duv_dy);
            diffuse *= texel.truncate();
            alpha *= texel.w;
        }
        if !vb.color.is_empty() {
            let c = interpolate::lerp3(&b.w, [vb.color[i0], vb.color[i1], vb.color[i2]]);
            diffuse *= c.truncate();
            alpha *= c.w;
        }
        let mut emissive = material.emissive;
        if let Some(map) = &material.emissive_map {
            emissive *= map.sample(uv, duv_dx, duv_dy).truncate();
        }
        let standard = (material.kind == MaterialKind::Standard).then(|| {
            // The AO map may read the second uv set (falls back to the first).
            let ao_uv = if material.standard.ao_map_channel == 1 && !vb.uv1.is_empty() {
                b.interpolate([vb.uv1[i0], vb.uv1[i1], vb.uv1[i2]])
            } else {
                (uv, duv_dx, duv_dy)
            };
            standard::Surface::new(&material.standard, diffuse, uv, duv_dx, duv_dy, ao_uv)
        });
        let color = match material.kind {
            MaterialKind::Basic => diffuse,
            MaterialKind::Lambert | MaterialKind::Phong | MaterialKind::Standard => {
                let phong = material.kind == MaterialKind::Phong;
                let mut direct_diffuse = Vec3::ZERO;
                let mut direct_specular = Vec3::ZERO;
                let shininess = material.shininess.max(1e-4);
                for (k, (_, light)) in self.lights.direct.iter().enumerate() {
                    let Some(incident) = light.incident(position) else { continue };
                    let dot_nl = normal.dot(incident.to_light).clamp(0.0, 1.0);
                    if dot_nl <= 0.0 {
                        continue;
                    }
                    // The shadow scales this light's diffuse and specular only.
                    let visibility =
                        if receives { self.shadows.visibility(k, position, geometric_normal, x, y) } else { 1.0 };
                    let irradiance = incident.color * (dot_nl * visibility);
                    if let Some(surface) = &standard {
                        let (d, s) = surface.direct(incident.to_light, view_dir, normal);
                        direct_diffuse += irradiance * d;
                        direct_specular += irradiance * s;
                        continue;
                    }
                    direct_diffuse += irradiance * brdf_lambert(diffuse);
                    if phong {
                        direct_specular += irradiance
                            * brdf_blinn_phong(incident.to_light, view_dir, normal, material.specular, shininess);
                    }
                }
                let irradiance = self.lights.indirect_irradiance(normal);
                let indirect = match &standard {
                    Some(surface) => {
                        emissive *= material.standard.emissive_intensity;
                        self.standard_indirect(surface, material, normal, view_dir, irradiance)
                    }
                    None => irradiance * brdf_lambert(diffuse),
                };
                direct_diffuse + direct_specular + indirect + emissive
            }
        };
        Fragment {
            color,
            albedo: diffuse,
            normal,
            uv,
            depth: (position - self.camera_position).dot(self.camera_forward),
            alpha,
        }
    }

    /// The background at a pixel point: the colour, or the environment behind it.
    /// Kept out of line: inlined into `shade_tile`, the compiler evaluated the
    /// environment ray for every pixel, covered or not, and a single-frame CLI
    /// render of a full-screen quad took 357 ms instead of 211.
    #[inline(never)]
    pub fn background_at(&self, x: f64, y: f64) -> Vec3 {
        match (self.environment, self.background_rays) {
            (Some(env), Some(rays)) => env.background(rays.direction(x, y)),
            _ => self.background,
        }
    }

    /// The standard material's indirect light: ambient and hemisphere
    /// irradiance plus the environment, AO applied (see [`standard::Surface::indirect`]).
    fn standard_indirect(
        &self,
        surface: &standard::Surface,
        material: &Material,
        normal: Vec3,
        view_dir: Vec3,
        irradiance: Vec3,
    ) -> Vec3 {
        let (env_irradiance, env_radiance) = match self.environment {
            Some(env) => {
                let k = material.standard.env_map_intensity;
                // three.js bends the lookup towards the normal as roughness grows.
                let r4 = surface.roughness.powi(4);
                let reflected = (-view_dir).reflect(normal).lerp(normal, r4).normalize_or(normal);
                (env.irradiance(normal) * k, env.radiance(reflected, surface.roughness) * k)
            }
            None => (Vec3::ZERO, Vec3::ZERO),
        };
        let (d, s) = surface.indirect(normal, view_dir, irradiance, env_irradiance, env_radiance);
        d + s
    }
}

impl ShadeContext<'_> {
    /// The `shadow` pass at a pixel: per shadow-casting light, the visibility
    /// of triangle `index` (1 where it does not receive shadows).
    pub fn shadow_values(&self, index: u32, x: f64, y: f64, out: &mut Vec<f32>) {
        let tri = &self.triangles[index as usize];
        let [i0, i1, i2] = tri.vertices.map(|v| v as usize);
        let receives = self.objects[tri.object as usize].receive_shadow;
        let b = barycentrics(&tri.planes, x, y);
        let vb = self.vertices;
        let position = interpolate::lerp3(&b.w, [vb.world[i0], vb.world[i1], vb.world[i2]]);
        let n = geometric_normal(vb, [i0, i1, i2]);
        for &k in &self.shadows.channels {
            out.push(if receives { self.shadows.visibility(k, position, n, x, y) } else { 1.0 });
        }
    }
}

/// Unit normal of a triangle's plane in world space (either orientation).
#[inline]
fn geometric_normal(vb: &VertexBuffer, [i0, i1, i2]: [usize; 3]) -> Vec3 {
    (vb.world[i1] - vb.world[i0]).cross(vb.world[i2] - vb.world[i0]).normalize_or_zero()
}

/// Which render passes a tile fills besides colour.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PassSet {
    pub depth: bool,
    pub uv: bool,
    pub normal: bool,
    pub object_id: bool,
    pub albedo: bool,
    /// Per shadow-casting light: 1 lit, 0 shadowed.
    pub shadow: bool,
    /// The shadow maps themselves (`Frame::light_depth`).
    pub light_depth: bool,
}

/// A tile's resolved pixels (row-major); pass vectors are empty unless requested.
#[derive(Default)]
pub struct TileOutput {
    pub color: Vec<Vec3>,
    pub depth: Vec<f32>,
    pub uv: Vec<Vec2>,
    pub normal: Vec<Vec3>,
    pub object_id: Vec<u32>,
    pub albedo: Vec<Vec3>,
    /// `channels` values per pixel, interleaved.
    pub shadow: Vec<f32>,
}

/// Shades and resolves a rasterized tile. Each distinct triangle in a pixel is
/// shaded once at the pixel centre and weighted by the samples it covers (MSAA);
/// passes other than colour and albedo take the triangle covering most samples.
pub fn shade_tile(ctx: &ShadeContext, vis: &VisBuffer, x0: u32, y0: u32, passes: PassSet) -> TileOutput {
    let n = (vis.width * vis.height) as usize;
    let mut out = TileOutput { color: Vec::with_capacity(n), ..Default::default() };
    let reserve = |on: bool| if on { n } else { 0 };
    out.depth.reserve(reserve(passes.depth));
    out.uv.reserve(reserve(passes.uv));
    out.normal.reserve(reserve(passes.normal));
    out.object_id.reserve(reserve(passes.object_id));
    out.albedo.reserve(reserve(passes.albedo));
    let inv_samples = 1.0 / vis.samples as f32;
    // Distinct triangles in a pixel with their sample counts and the sum of their
    // sample offsets, in sample order (hoisted: a per-pixel reset was a memset).
    let mut distinct: [(u32, u32, (i32, i32)); 16] = [(NO_TRIANGLE, 0, (0, 0)); 16];
    let offsets = crate::raster::sample_offsets(vis.samples);
    for y in 0..vis.height {
        for x in 0..vis.width {
            let ids = vis.pixel_ids(x, y);
            let px = (x0 + x) as f64 + 0.5;
            let py = (y0 + y) as f64 + 0.5;
            let mut count = 0;
            for (sample, &id) in ids.iter().enumerate() {
                let (ox, oy) = offsets[sample];
                match distinct[..count].iter_mut().find(|(d, _, _)| *d == id) {
                    Some(entry) => {
                        entry.1 += 1;
                        entry.2.0 += ox as i32;
                        entry.2.1 += oy as i32;
                    }
                    None => {
                        distinct[count] = (id, 1, (ox as i32, oy as i32));
                        count += 1;
                    }
                }
            }
            let mut color = Vec3::ZERO;
            let mut albedo = Vec3::ZERO;
            // The triangle covering most samples (the first such in sample order).
            let mut dominant: Option<(u32, u32, Fragment)> = None;
            for &(id, covered, (sum_x, sum_y)) in &distinct[..count] {
                let weight = covered as f32 * inv_samples;
                if id == NO_TRIANGLE {
                    color += ctx.background_at(px, py) * weight;
                    continue;
                }
                // Centroid sampling: a partly covered triangle is shaded at the mean
                // of its covered samples, which lie inside it, so attributes are
                // never extrapolated past its edges (or its horizon).
                let (px, py) = if covered == vis.samples {
                    (px, py)
                } else {
                    let n = covered as f64 * 16.0;
                    (px + sum_x as f64 / n, py + sum_y as f64 / n)
                };
                let f = ctx.shade(id, px, py);
                color += f.color * weight;
                albedo += f.albedo * weight;
                if dominant.is_none_or(|(c, _, _)| covered > c) {
                    dominant = Some((covered, id, f));
                }
            }
            out.color.push(color);
            if passes.albedo {
                out.albedo.push(albedo);
            }
            let f = dominant.map(|(_, _, f)| f);
            if passes.depth {
                out.depth.push(f.map_or(f32::INFINITY, |f| f.depth));
            }
            if passes.uv {
                out.uv.push(f.map_or(Vec2::NAN, |f| f.uv));
            }
            if passes.normal {
                out.normal.push(f.map_or(Vec3::NAN, |f| f.normal));
            }
            if passes.object_id {
                out.object_id.push(dominant.map_or(u32::MAX, |(_, id, _)| ctx.triangles[id as usize].object));
            }
            if passes.shadow {
                match dominant {
                    Some((_, id, _)) => ctx.shadow_values(id, px, py, &mut out.shadow),
                    None => out.shadow.extend(ctx.shadows.channels.iter().map(|_| 1.0)),
                }
            }
        }
    }
    out
}
