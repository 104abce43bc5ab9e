//! Shade stage: each visible pixel of a tile is shaded once per distinct triangle
//! covering it, with perspective-correct attributes and exact derivatives; then
//! samples are resolved into the tile's colour and passes.

pub mod bump;
pub mod detail;
pub mod dfg;
pub mod lights;
pub mod normal_map;
pub mod packet;
pub mod physical;
pub mod standard;
mod standard_simd;

use glam::{Vec2, Vec3};

use crate::geometry::VertexBuffer;
use crate::raster::{NO_TRIANGLE, VisBuffer};
use crate::scene::{Material, MaterialKind, Object, Side};
use crate::setup::ShadeTriangle;
use crate::interpolate::{self, barycentrics};
use crate::shadow::terminator::{SmoothPoint, SmoothTriangle};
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
    /// World-to-view rotation: three.js takes `geometryRoughness` from the
    /// view-space normal's derivatives.
    pub view_rotation: glam::Mat3,
    pub background: Vec3,
    /// Image-based light for the standard material (diffuse SH + prefiltered specular).
    pub environment: Option<&'a crate::environment::Environment>,
    /// Set when the environment is shown as the background.
    pub background_rays: Option<crate::environment::BackgroundRays>,
    pub shadows: &'a crate::shadow::ShadowSet,
    /// The camera's projection × view: where refracted rays land in the
    /// transmission target.
    pub view_proj: glam::Mat4,
    /// The opaque scene behind transmissive surfaces (set when the frame has
    /// any; a transmissive surface without one sees the flat background).
    pub transmission: Option<&'a crate::transmission::TransmissionTarget>,
}

/// A pixel's uv sets, each with its screen derivatives: (uv, ∂uv/∂x, ∂uv/∂y).
/// Every map reads the set its `channel` names.
#[derive(Clone, Copy, Debug)]
pub struct UvSets {
    pub uv0: (Vec2, Vec2, Vec2),
    /// The second set, when the material reads it and the meshes have it.
    pub uv1: Option<(Vec2, Vec2, Vec2)>,
}

impl UvSets {
    /// The set `map` reads (the first where there is no second).
    #[inline]
    pub fn of(&self, map: &crate::texture::TextureMap) -> (Vec2, Vec2, Vec2) {
        match (map.channel, self.uv1) {
            (1, Some(set)) => set,
            _ => self.uv0,
        }
    }
}

/// Whether any map of the material reads the second uv set.
pub fn reads_uv1(m: &Material) -> bool {
    let s = &m.standard;
    let core = [&m.map, &m.emissive_map, &m.normal_map, &m.bump_map, &s.metalness_map, &s.roughness_map, &s.ao_map];
    let physical = s.physical.as_deref().map_or(Vec::new(), |p| {
        vec![
            &p.specular_intensity_map,
            &p.specular_color_map,
            &p.clearcoat_map,
            &p.clearcoat_roughness_map,
            &p.clearcoat_normal_map,
            &p.sheen_color_map,
            &p.sheen_roughness_map,
            &p.iridescence_map,
            &p.iridescence_thickness_map,
            &p.anisotropy_map,
            &p.transmission_map,
            &p.thickness_map,
        ]
    });
    core.into_iter().chain(physical).any(|t| t.as_ref().is_some_and(|t| t.channel == 1))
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
        let smooth_normal = normal;
        let object = &self.objects[tri.object as usize];
        let material = &self.materials[object.material];
        let uvs = UvSets {
            uv0: (uv, duv_dx, duv_dy),
            uv1: (!vb.uv1.is_empty() && reads_uv1(material)).then(|| b.interpolate([vb.uv1[i0], vb.uv1[i1], vb.uv1[i2]])),
        };
        if let Some(map) = material.normal_map.as_ref().or(material.bump_map.as_ref()) {
            // The set of the map that perturbs (a normal map wins over a bump map).
            let (uv, duv_dx, duv_dy) = uvs.of(map);
            let vertices = [i0, i1, i2];
            let point = detail::SurfacePoint { bary: &b, vertices, buffer: vb, normal, uv, duv_dx, duv_dy };
            normal = detail::shading_normal(material, object, &point);
        }
        // Shadow lookups need the triangle's own plane (its geometric normal).
        let receives = object.receive_shadow && !self.shadows.channels.is_empty();
        let geometric_normal = if receives { geometric_normal(vb, [i0, i1, i2]) } else { Vec3::ZERO };
        // Low-poly smooth meshes are looked up on their smooth surface near the terminator.
        let smooth = if receives { self.smooth_point(tri, &b.w, position, smooth_normal, geometric_normal) } else { None };
        // three.js: BackSide negates the normal; DoubleSide flips it on back faces.
        if flips_normal(material.side, tri.front_facing) {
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
            let (uv, duv_dx, duv_dy) = uvs.of(map);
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
            let (uv, duv_dx, duv_dy) = uvs.of(map);
            emissive *= map.sample(uv, duv_dx, duv_dy).truncate();
        }
        let standard = (material.kind == MaterialKind::Standard).then(|| {
            let dn = normal_derivatives(&b, [vb.normal[i0], vb.normal[i1], vb.normal[i2]]);
            let geometry_roughness = geometry_roughness(self.view_rotation, dn);
            let surface = standard::Surface::new(&material.standard, diffuse, &uvs);
            // The surface point on the non-perturbed normal, on a given uv set.
            let smooth_point = |(uv, duv_dx, duv_dy)| detail::SurfacePoint {
                bary: &b,
                vertices: [i0, i1, i2],
                buffer: vb,
                normal: smooth_normal,
                uv,
                duv_dx,
                duv_dy,
            };
            // The coat's normal: its own normal map, else the geometry's (not the base map's).
            let coat_normal = match (&surface.clearcoat, material.standard.physical.as_deref()) {
                (Some(_), Some(p)) => {
                    let mut n = smooth_normal;
                    if let Some(map) = &p.clearcoat_normal_map {
                        let point = smooth_point(uvs.of(map));
                        n = detail::tangent_map_normal(material, &point, map, p.clearcoat_normal_scale);
                    }
                    if flips_normal(material.side, tri.front_facing) { -n } else { n }
                }
                _ => normal,
            };
            let surface = surface.at_view(geometry_roughness, normal.dot(view_dir), coat_normal, view_dir);
            match surface.anisotropy {
                // The tangent frame of the non-perturbed normal (three.js `tbn`),
                // flipped with the face as three.js's DOUBLE_SIDED does.
                Some(_) => {
                    // On the normal map's uv set, else the first (three.js getTangentFrame's uv).
                    let point = smooth_point(material.normal_map.as_ref().map_or(uvs.uv0, |m| uvs.of(m)));
                    let s = if flips_normal(material.side, tri.front_facing) { -1.0 } else { 1.0 };
                    match detail::tangent_axes(material, &point) {
                        Some((t, bt)) => surface.with_tangent_frame(t * s, bt * s),
                        // No tangent frame (no uvs, no tangents): isotropic.
                        None => standard::Surface { anisotropy: None, ..surface },
                    }
                }
                None => surface,
            }
        });
        let color = match material.kind {
            MaterialKind::Basic => diffuse,
            MaterialKind::Lambert | MaterialKind::Phong | MaterialKind::Standard => {
                let phong = material.kind == MaterialKind::Phong;
                let mut direct_diffuse = Vec3::ZERO;
                let mut direct_specular = Vec3::ZERO;
                let mut layers = standard::Reflected::default();
                let shininess = material.shininess.max(1e-4);
                for (k, (_, light)) in self.lights.direct.iter().enumerate() {
                    let Some(incident) = light.incident(position) else { continue };
                    let dot_nl = normal.dot(incident.to_light).clamp(0.0, 1.0);
                    // A coat with its own normal map may face a light the base does not.
                    if dot_nl <= 0.0 && !standard.is_some_and(|s| s.faces(incident.to_light, normal)) {
                        continue;
                    }
                    // The shadow scales this light's diffuse and specular only.
                    let visibility = if receives {
                        let (p, n) =
                            smooth.map_or((position, geometric_normal), |s| s.lookup(position, incident.to_light));
                        self.shadows.visibility(k, p, n, x, y)
                    } else {
                        1.0
                    };
                    if let Some(surface) = &standard {
                        layers += surface.direct(incident.to_light, view_dir, normal, incident.color * visibility);
                        continue;
                    }
                    let irradiance = incident.color * (dot_nl * visibility);
                    direct_diffuse += irradiance * brdf_lambert(diffuse);
                    if phong {
                        direct_specular += irradiance
                            * brdf_blinn_phong(incident.to_light, view_dir, normal, material.specular, shininess);
                    }
                }
                let irradiance = self.lights.indirect_irradiance(normal);
                // three.js applies emissiveIntensity on every lit material (emissivemap_fragment).
                emissive *= material.standard.emissive_intensity;
                match &standard {
                    Some(surface) => {
                        layers += self.standard_indirect(surface, material, normal, view_dir, irradiance);
                        match &surface.transmission {
                            Some(t) => {
                                let transmitted = self.volume_refraction(surface, t, object, position, normal);
                                surface.compose_transmitted(layers, emissive, transmitted, t.factor)
                            }
                            None => surface.compose(layers, emissive),
                        }
                    }
                    None => direct_diffuse + direct_specular + irradiance * brdf_lambert(diffuse) + emissive,
                }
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

    /// `getIBLVolumeRefraction` (three.js r187, without dispersion): the
    /// transmission target seen along the ray refracted through the volume
    /// under `position`, blurred by roughness, tinted by the diffuse colour and
    /// Beer–Lambert absorption, less the specular reflection (1 − F).
    fn volume_refraction(
        &self,
        surface: &standard::Surface,
        t: &standard::Transmission,
        object: &Object,
        position: Vec3,
        n: Vec3,
    ) -> Vec3 {
        use crate::transmission as tr;
        // transmission_fragment: v = normalize(cameraPosition − position), orthographic too.
        let v = (self.camera_position - position).normalize_or_zero();
        // The model matrix's column lengths: |scale| for T × R × S.
        let ray = tr::volume_transmission_ray(n, v, t.thickness, t.ior, object.transform.scale.abs());
        let light = match self.transmission {
            Some(target) => {
                let (u, w) = tr::project_to_uv(self.view_proj, position + ray);
                target.transmission_sample(u, w, surface.roughness, t.ior)
            }
            None => self.background,
        };
        let transmittance =
            surface.diffuse * tr::volume_attenuation(ray.length(), t.attenuation_color, t.attenuation_distance);
        let dfg = dfg::dfg(surface.roughness, n.dot(v).clamp(0.0, 1.0));
        let f = physical::environment_brdf(dfg, surface.specular_blended, surface.f90);
        (Vec3::ONE - f) * (transmittance * light)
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
    ) -> standard::Reflected {
        let env = match self.environment {
            Some(env) => {
                let k = material.standard.env_map_intensity;
                // three.js bends the lookup towards the normal as roughness grows (getIBLRadiance).
                let radiance = |n: Vec3, roughness: f32| {
                    let reflected = (-view_dir).reflect(n).lerp(n, roughness.powi(4)).normalize_or(n);
                    env.radiance(reflected, roughness) * k
                };
                let lookup_normal = match &surface.anisotropy {
                    Some(a) => physical::anisotropic_bent_normal(view_dir, normal, surface.roughness, a.b, a.strength),
                    None => normal,
                };
                standard::EnvLight {
                    irradiance: env.irradiance(normal) * k,
                    radiance: radiance(lookup_normal, surface.roughness),
                    clearcoat_radiance: surface.clearcoat.map_or(Vec3::ZERO, |c| radiance(c.normal, c.roughness)),
                }
            }
            None => standard::EnvLight::default(),
        };
        surface.indirect(irradiance, env, normal.dot(view_dir).clamp(0.0, 1.0))
    }
}

impl ShadeContext<'_> {
    /// The `shadow` pass at a pixel: per shadow-casting light, the visibility
    /// of triangle `index` (1 where it does not receive shadows).
    /// `out` holds one value per channel.
    pub fn shadow_values(&self, index: u32, x: f64, y: f64, out: &mut [f32]) {
        let tri = &self.triangles[index as usize];
        let [i0, i1, i2] = tri.vertices.map(|v| v as usize);
        let receives = self.objects[tri.object as usize].receive_shadow;
        let b = barycentrics(&tri.planes, x, y);
        let vb = self.vertices;
        let position = interpolate::lerp3(&b.w, [vb.world[i0], vb.world[i1], vb.world[i2]]);
        let n = geometric_normal(vb, [i0, i1, i2]);
        let smooth = if receives {
            let normal = interpolate::lerp3(&b.w, [vb.normal[i0], vb.normal[i1], vb.normal[i2]]).normalize_or_zero();
            self.smooth_point(tri, &b.w, position, normal, n)
        } else {
            None
        };
        for (&k, out) in self.shadows.channels.iter().zip(out) {
            *out = if receives {
                // The lookup point the shading used (a light that does not reach it keeps the facet's).
                let to_light = self.lights.direct[k].1.incident(position).map(|i| i.to_light);
                let (p, n) = match (smooth, to_light) {
                    (Some(s), Some(l)) => s.lookup(position, l),
                    _ => (position, n),
                };
                self.shadows.visibility(k, p, n, x, y)
            } else {
                1.0
            };
        }
    }

    /// The smooth-surface lookup point of a receiving triangle at barycentrics
    /// `w` (`shadow::terminator`); `None` for flat triangles and for faces
    /// shaded from their back (the normals describe the other side).
    #[inline]
    pub(crate) fn smooth_point(
        &self,
        tri: &ShadeTriangle,
        w: &[f32; 3],
        position: Vec3,
        normal: Vec3,
        geometric: Vec3,
    ) -> Option<SmoothPoint> {
        let material = &self.materials[self.objects[tri.object as usize].material];
        if flips_normal(material.side, tri.front_facing) {
            return None;
        }
        let vb = self.vertices;
        let v = tri.vertices.map(|v| v as usize);
        let t = SmoothTriangle::new(v.map(|i| vb.world[i]), v.map(|i| vb.normal[i]), geometric)?;
        Some(SmoothPoint::new(&t, *w, position, normal, geometric))
    }
}

/// three.js: BackSide negates the normal; DoubleSide flips it on back faces.
#[inline]
pub(crate) fn flips_normal(side: Side, front_facing: bool) -> bool {
    match side {
        Side::Front => false,
        Side::Back => true,
        Side::Double => !front_facing,
    }
}

/// Screen derivatives (d/dx, d/dy) of the normalised interpolated vertex
/// normal: n = m/|m| gives dn = (dm − n (n·dm)) / |m|, with dm exact.
#[inline]
pub(crate) fn normal_derivatives(b: &interpolate::Bary, normals: [Vec3; 3]) -> (Vec3, Vec3) {
    let (m, dm_dx, dm_dy) = b.interpolate(normals);
    let len = m.length();
    if len <= 0.0 {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    let n = m / len;
    ((dm_dx - n * n.dot(dm_dx)) / len, (dm_dy - n * n.dot(dm_dy)) / len)
}

/// three.js `geometryRoughness` (`lights_physical_fragment`): the largest
/// |component| of the view-space normal's screen derivatives, so that
/// curvature under a pixel widens the lobe (Kaplanyan & Hill style).
#[inline]
pub(crate) fn geometry_roughness(view_rotation: glam::Mat3, (dn_dx, dn_dy): (Vec3, Vec3)) -> f32 {
    let dxy = (view_rotation * dn_dx).abs().max((view_rotation * dn_dy).abs());
    dxy.max_element()
}

/// Unit normal of a triangle's plane in world space (either orientation).
#[inline]
pub(crate) fn geometric_normal(vb: &VertexBuffer, [i0, i1, i2]: [usize; 3]) -> Vec3 {
    (vb.world[i1] - vb.world[i0]).cross(vb.world[i2] - vb.world[i0]).normalize_or_zero()
}

/// Which render passes a frame fills besides colour; `Default` is none.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PassSet {
    /// Fill [`Frame::depth`](crate::Frame::depth): view-axis distance.
    pub depth: bool,
    /// Fill [`Frame::uv`](crate::Frame::uv): the first uv set.
    pub uv: bool,
    /// Fill [`Frame::normal`](crate::Frame::normal): world-space shading normals.
    pub normal: bool,
    /// Fill [`Frame::object_id`](crate::Frame::object_id): indices into `Scene::objects`.
    pub object_id: bool,
    /// Fill [`Frame::albedo`](crate::Frame::albedo): linear diffuse colour.
    pub albedo: bool,
    /// Per shadow-casting light: 1 lit, 0 shadowed.
    pub shadow: bool,
    /// The shadow maps themselves (`Frame::light_depth`).
    pub light_depth: bool,
}

/// Where a tile's resolved pixels go: the tile's rectangle of the frame's images
/// (colour, the requested passes and the 8-bit sRGB colour), written in place by
/// the tile's task, so tiles need no buffers of their own and no gather.
///
/// Pixels are addressed by tile-local (x, y). A pass
/// that was not requested has no image; writing it is a no-op, reading it panics.
pub struct TileOutput<'a> {
    /// The tile's size in pixels.
    pub width: usize,
    pub height: usize,
    /// Pixels per row of the frame's images.
    stride: usize,
    /// Each image's pixel at the tile's top-left corner.
    color: *mut Vec3,
    depth: *mut f32,
    uv: *mut Vec2,
    normal: *mut Vec3,
    object_id: *mut u32,
    albedo: *mut Vec3,
    /// `shadow_channels` values per pixel, interleaved.
    shadow: *mut f32,
    shadow_channels: usize,
    /// Three bytes per pixel.
    srgb8: *mut u8,
    /// The flat background's weight per pixel (null when the background is
    /// an environment, which is tone-mapped with the surfaces).
    background_weight: *mut f32,
    /// The flat background colour (with `background_weight`).
    background: Vec3,
    _images: std::marker::PhantomData<&'a mut [Vec3]>,
}

/// Base pointers of a frame's images, one per image (null when absent).
#[derive(Clone, Copy)]
pub(crate) struct ImagePointers {
    pub width: usize,
    pub height: usize,
    pub color: *mut Vec3,
    pub depth: *mut f32,
    pub uv: *mut Vec2,
    pub normal: *mut Vec3,
    pub object_id: *mut u32,
    pub albedo: *mut Vec3,
    pub shadow: *mut f32,
    pub shadow_channels: usize,
    pub srgb8: *mut u8,
    pub background_weight: *mut f32,
    pub background: Vec3,
}

// SAFETY: addresses only; every access goes through `TileOutput::from_raw`,
// whose contract keeps views of different threads disjoint.
unsafe impl Send for ImagePointers {}
unsafe impl Sync for ImagePointers {}

impl<'a> TileOutput<'a> {
    /// The view of the `width` x `height` rectangle at (x0, y0) of `images`.
    ///
    /// # Safety
    /// `images.color` is not null, and every non-null pointer of `images` must point to an image of
    /// `images.width * images.height` pixels (times `shadow_channels` values,
    /// or 3 bytes for `srgb8`) that stays valid for `'a`; the rectangle must
    /// lie inside the image; and while this view lives, no other view or
    /// reference may access the rectangle's pixels (views of disjoint tiles
    /// may coexist on different threads).
    pub(crate) unsafe fn from_raw(images: ImagePointers, x0: usize, y0: usize, width: usize, height: usize) -> Self {
        assert!(x0 + width <= images.width && y0 + height <= images.height, "tile outside the frame");
        assert!(!images.color.is_null(), "a frame always has colour");
        let corner = y0 * images.width + x0;
        /// `base + offset` elements, or null for an absent image.
        fn at<T>(base: *mut T, offset: usize) -> *mut T {
            // SAFETY: `offset` is the tile's corner pixel, inside the image
            // (checked above, and the caller's contract on sizes).
            if base.is_null() { base } else { unsafe { base.add(offset) } }
        }
        TileOutput {
            width,
            height,
            stride: images.width,
            color: at(images.color, corner),
            depth: at(images.depth, corner),
            uv: at(images.uv, corner),
            normal: at(images.normal, corner),
            object_id: at(images.object_id, corner),
            albedo: at(images.albedo, corner),
            shadow: at(images.shadow, corner * images.shadow_channels),
            shadow_channels: images.shadow_channels,
            srgb8: at(images.srgb8, corner * 3),
            background_weight: at(images.background_weight, corner),
            background: images.background,
            _images: std::marker::PhantomData,
        }
    }

    /// The frame offset (in pixels from the tile's corner) of tile pixel (x, y).
    #[inline]
    fn offset(&self, x: usize, y: usize) -> usize {
        assert!(x < self.width && y < self.height, "pixel ({x}, {y}) outside the tile");
        y * self.stride + x
    }

    /// A mutable reference to pixel `p` of the image at `base`.
    #[inline]
    fn pixel<T>(&mut self, base: *mut T, x: usize, y: usize) -> &mut T {
        assert!(!base.is_null(), "pass not requested");
        let offset = self.offset(x, y);
        // SAFETY: `offset` is inside the tile's rectangle (checked), which this
        // view accesses exclusively (`from_raw`'s contract), and `&mut self`
        // keeps the reference unique.
        unsafe { &mut *base.add(offset) }
    }

    #[inline]
    pub fn color(&mut self, x: usize, y: usize) -> &mut Vec3 {
        self.pixel(self.color, x, y)
    }

    #[inline]
    pub fn depth(&mut self, x: usize, y: usize) -> &mut f32 {
        self.pixel(self.depth, x, y)
    }

    #[inline]
    pub fn uv(&mut self, x: usize, y: usize) -> &mut Vec2 {
        self.pixel(self.uv, x, y)
    }

    #[inline]
    pub fn normal(&mut self, x: usize, y: usize) -> &mut Vec3 {
        self.pixel(self.normal, x, y)
    }

    #[inline]
    pub fn object_id(&mut self, x: usize, y: usize) -> &mut u32 {
        self.pixel(self.object_id, x, y)
    }

    #[inline]
    pub fn albedo(&mut self, x: usize, y: usize) -> &mut Vec3 {
        self.pixel(self.albedo, x, y)
    }

    /// The shadow pass's values of pixel (x, y), one per shadow-casting light.
    #[inline]
    pub fn shadow(&mut self, x: usize, y: usize) -> &mut [f32] {
        assert!(!self.shadow.is_null(), "pass not requested");
        let (offset, c) = (self.offset(x, y), self.shadow_channels);
        // SAFETY: as in `pixel`, for the pixel's `c` values.
        unsafe { std::slice::from_raw_parts_mut(self.shadow.add(offset * c), c) }
    }

    /// Zeroes the tile's values that shading only writes where it has
    /// something to say (the flat background's weight on surface pixels, and
    /// the shadow pass), for images reused from an earlier frame: with them,
    /// the tile's result is that of fresh zeroed images. Every other image is
    /// written at every pixel (`put`, `encode_srgb8`).
    pub(crate) fn clear_reused(&mut self) {
        for y in 0..self.height {
            let row = y * self.stride;
            // SAFETY: row `y` of the tile's rectangle in each image (see `pixel`);
            // all-zero bytes are 0.0 f32s.
            unsafe {
                if !self.background_weight.is_null() {
                    self.background_weight.add(row).write_bytes(0, self.width);
                }
                if !self.shadow.is_null() {
                    let c = self.shadow_channels;
                    self.shadow.add(row * c).write_bytes(0, self.width * c);
                }
            }
        }
    }

    /// Sets the flat background's weight in pixel (x, y) (no-op with an
    /// environment background).
    #[inline]
    pub(crate) fn set_background_weight(&mut self, x: usize, y: usize, weight: f32) {
        if !self.background_weight.is_null() {
            *self.pixel(self.background_weight, x, y) = weight;
        }
    }

    /// Scales the flat background's weight in pixel (x, y): a blended layer
    /// drawn over it with weight `w` leaves `1 − w` of it.
    #[inline]
    pub(crate) fn cover_background(&mut self, x: usize, y: usize, w: f32) {
        if !self.background_weight.is_null() {
            *self.pixel(self.background_weight, x, y) *= 1.0 - w;
        }
    }

    /// Writes what the resolve found for pixel (x, y) into every image it has.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn put(
        &mut self,
        (x, y): (usize, usize),
        color: Vec3,
        albedo: Vec3,
        depth: f32,
        uv: Vec2,
        normal: Vec3,
        id: u32,
    ) {
        let offset = self.offset(x, y);
        // SAFETY: as in `pixel`; null images are skipped.
        unsafe {
            self.color.add(offset).write(color);
            if !self.albedo.is_null() {
                self.albedo.add(offset).write(albedo);
            }
            if !self.depth.is_null() {
                self.depth.add(offset).write(depth);
            }
            if !self.uv.is_null() {
                self.uv.add(offset).write(uv);
            }
            if !self.normal.is_null() {
                self.normal.add(offset).write(normal);
            }
            if !self.object_id.is_null() {
                self.object_id.add(offset).write(id);
            }
        }
    }

    /// Encodes the tile's colour to 8-bit sRGB (tone mapping and exposure
    /// first), exactly as [`crate::render::Frame::to_srgb8`] encodes a pixel.
    pub fn encode_srgb8(&mut self, tone_mapping: crate::tonemap::ToneMapping, exposure: f32) {
        if self.srgb8.is_null() {
            return;
        }
        for y in 0..self.height {
            let row = y * self.stride;
            // SAFETY: row `y` of the tile's rectangle in the images (see `pixel`).
            let (colors, bytes) = unsafe {
                (
                    std::slice::from_raw_parts(self.color.add(row), self.width),
                    std::slice::from_raw_parts_mut(self.srgb8.add(row * 3), self.width * 3),
                )
            };
            let background = (!self.background_weight.is_null()).then(|| crate::tonemap::FlatBackground {
                color: self.background,
                // SAFETY: as above, row `y` of the weights.
                weights: unsafe { std::slice::from_raw_parts(self.background_weight.add(row), self.width) },
            });
            crate::tonemap::encode_srgb8(colors, bytes, tone_mapping, exposure, background);
        }
    }
}

/// Shades and resolves a rasterized tile. Each distinct triangle in a pixel is
/// shaded once at the pixel centre and weighted by the samples it covers (MSAA);
/// passes other than colour and albedo take the triangle covering most samples.
pub fn shade_tile(ctx: &ShadeContext, vis: &VisBuffer, x0: u32, y0: u32, passes: PassSet, out: &mut TileOutput) {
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
            let mut background = 0.0;
            // The triangle covering most samples (the first such in sample order).
            let mut dominant: Option<(u32, u32, Fragment)> = None;
            for &(id, covered, (sum_x, sum_y)) in &distinct[..count] {
                let weight = covered as f32 * inv_samples;
                if id == NO_TRIANGLE {
                    color += ctx.background_at(px, py) * weight;
                    background += weight;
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
            let p = (x as usize, y as usize);
            out.set_background_weight(p.0, p.1, background);
            let f = dominant.map(|(_, _, f)| f);
            out.put(
                p,
                color,
                albedo,
                f.map_or(f32::INFINITY, |f| f.depth),
                f.map_or(Vec2::NAN, |f| f.uv),
                f.map_or(Vec3::NAN, |f| f.normal),
                match dominant {
                    Some((_, id, _)) if passes.object_id => ctx.triangles[id as usize].object,
                    _ => u32::MAX,
                },
            );
            if passes.shadow {
                match dominant {
                    Some((_, id, _)) => ctx.shadow_values(id, px, py, out.shadow(p.0, p.1)),
                    None => out.shadow(p.0, p.1).fill(1.0),
                }
            }
        }
    }
}
