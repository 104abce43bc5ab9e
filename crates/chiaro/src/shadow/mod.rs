//! Shadow mapping (Williams 1978) for directional, spot and point lights.
//!
//! Per frame: [`ShadowSet::prepare`] renders each shadow-casting light's depth
//! from its light camera(s) ([`camera`]) with the depth-only pass
//! ([`depth_pass`]) into [`map::ShadowMap`]s (and VSM moments, [`vsm`]). The
//! shade stage then asks [`ShadowSet::visibility`] per light and pixel: the
//! receiver is probed against the map with per-texel receiver-plane depths
//! ([`lookup`]) and filtered ([`filter`]).

pub mod camera;
pub mod depth_pass;
pub mod filter;
pub mod fit;
pub mod lookup;
pub mod lookup_simd;
pub mod map;
pub mod terminator;
pub mod vsm;

use glam::{Mat4, Vec3};
use rayon::prelude::*;

pub use crate::scene::shadow::{LightShadow, ShadowType};

use crate::camera::Camera;
use crate::scene::{Light, LightKind, Scene};
use camera::ShadowView;
use depth_pass::{Casters, DepthScratch, render_depth_counted};
use map::ShadowMap;
use vsm::Moments;

/// three.js's far plane for spot and point shadow cameras when the light has no distance.
pub const DEFAULT_FAR: f32 = 500.0;

/// One light's shadow maps: one view (directional, spot) or six (point).
pub struct LightMaps {
    pub views: Vec<ShadowView>,
    pub inverse_views: Vec<Mat4>,
    pub maps: Vec<ShadowMap>,
    /// VSM moments (directional and spot lights under VSM only).
    pub moments: Option<Moments>,
    pub params: LightShadow,
    pub position: Vec3,
    /// Unit direction towards a directional light.
    pub to_light: Option<Vec3>,
}

impl LightMaps {
    pub fn is_cube(&self) -> bool {
        self.views.len() == 6
    }

    /// Visibility of world point `p` with geometric normal `n`; `frag` is the
    /// pixel's GL window position (bottom-left origin) for the filter noise.
    pub fn visibility(&self, p: Vec3, n: Vec3, kind: ShadowType, frag: (f32, f32)) -> f32 {
        let to_light = self.to_light.unwrap_or_else(|| (self.position - p).normalize_or_zero());
        let n = if n.dot(to_light) < 0.0 { -n } else { n };
        let p = p + n * self.params.normal_bias;
        let view = if self.is_cube() { ShadowView::cube_face(p - self.position) } else { 0 };
        let probe = self.probe(view, p, n);
        let v = &self.views[view];
        let size = v.size as f32;
        // Outside the light's frustum: lit (three.js).
        if !(probe.depth >= v.near && probe.depth <= v.far) {
            return 1.0;
        }
        let inside = probe.tx >= 0.0 && probe.ty >= 0.0 && probe.tx <= size && probe.ty <= size;
        if !self.is_cube() && !inside {
            return 1.0;
        }
        self.filtered(&probe, kind, filter::ign_angle(frag.0, frag.1))
    }

    /// The depth image for the `light_depth` pass: linear depth normalised to
    /// the shadow camera's range ((d − near)/(far − near), 1 where nothing);
    /// a cube's six faces side by side (+X −X +Y −Y +Z −Z), borders cropped.
    pub fn depth_image(&self) -> (u32, u32, Vec<f32>) {
        let core = self.views[0].size - 2 * self.views[0].border;
        let faces = self.views.len() as u32;
        let (w, h) = (core * faces, core);
        let mut out = vec![1.0; (w * h) as usize];
        for (f, (view, map)) in self.views.iter().zip(&self.maps).enumerate() {
            let b = view.border;
            for y in 0..core {
                for x in 0..core {
                    let d = map.depth[((y + b) * view.size + x + b) as usize];
                    let z =
                        if d.is_finite() { ((d - view.near) / (view.far - view.near)).clamp(0.0, 1.0) } else { 1.0 };
                    out[(y * w + f as u32 * core + x) as usize] = z;
                }
            }
        }
        (w, h, out)
    }
}

/// Whether a light kind can cast shadows (ambient and hemisphere lights cannot).
pub fn can_cast(kind: &LightKind) -> bool {
    matches!(kind, LightKind::Directional { .. } | LightKind::Point { .. } | LightKind::Spot { .. })
}

/// Every light's shadow state for a frame.
pub struct ShadowSet {
    pub kind: ShadowType,
    /// One entry per direct light (directional, point, spot) in scene order,
    /// the same order as `LightSetup::direct`: its maps when it casts.
    pub direct: Vec<Option<LightMaps>>,
    /// Indices into `direct` of the lights with `cast_shadow` on, in scene
    /// order: the channels of the `shadow` pass and the K of `light_depth.K`.
    pub channels: Vec<usize>,
    pub image_height: u32,
}

impl ShadowSet {
    /// A set with no maps (shadows off): every lookup is lit.
    pub fn none(scene: &Scene) -> ShadowSet {
        let direct: Vec<&Light> = scene.lights.iter().filter(|l| can_cast(&l.kind)).collect();
        ShadowSet {
            kind: scene.renderer.shadow_map.kind,
            channels: direct.iter().enumerate().filter(|(_, l)| l.cast_shadow).map(|(i, _)| i).collect(),
            direct: direct.iter().map(|_| None).collect(),
            image_height: scene.renderer.height,
        }
    }

    /// Renders the shadow maps the scene asks for (none unless
    /// `renderer.shadow_map.enabled`).
    #[cfg(any(test, feature = "internals"))]
    pub fn prepare(scene: &Scene, camera: &Camera) -> ShadowSet {
        ShadowSet::prepare_reusing(scene, camera, &mut Vec::new())
    }

    /// [`ShadowSet::prepare`] with the depth passes' lists and maps in
    /// `scratch` (an earlier frame's, one per light view, see
    /// [`ShadowSet::give_back`]): the same maps, without the page faults of
    /// fresh memory. On return `scratch` holds this frame's, one per view in
    /// order, their maps lent to the set.
    pub fn prepare_reusing(scene: &Scene, camera: &Camera, scratch: &mut Vec<DepthScratch>) -> ShadowSet {
        let mut spare = std::mem::take(scratch);
        spare.reverse();
        let mut set = ShadowSet::none(scene);
        if !scene.renderer.shadow_map.enabled || set.channels.is_empty() {
            return set;
        }
        let casters = Casters::gather(&scene.objects, &scene.materials, set.kind == ShadowType::Vsm);
        let direct: Vec<&Light> = scene.lights.iter().filter(|l| can_cast(&l.kind)).collect();
        for &k in &set.channels {
            set.direct[k] = Some(light_maps(scene, camera, direct[k], &casters, set.kind, &mut spare, scratch));
        }
        set
    }

    /// Returns the maps' storage to the `scratch` that
    /// [`ShadowSet::prepare_reusing`] filled, for the next frame.
    pub fn give_back(self, scratch: &mut [DepthScratch]) {
        let maps = self.direct.into_iter().flatten().flat_map(|m| m.maps);
        for (s, map) in scratch.iter_mut().zip(maps) {
            s.depth = map.depth;
        }
    }

    /// Visibility (1 lit, 0 shadowed) of world point `p` with geometric normal
    /// `n` from direct light `k`, at pixel-space point (x, y) (centres at .5).
    #[inline]
    pub fn visibility(&self, k: usize, p: Vec3, n: Vec3, x: f64, y: f64) -> f32 {
        match &self.direct[k] {
            Some(maps) => maps.visibility(p, n, self.kind, (x as f32, (self.image_height as f64 - y) as f32)),
            None => 1.0,
        }
    }

    /// The `light_depth` image of shadow-casting light `channel`, when its maps exist.
    pub fn depth_image(&self, channel: usize) -> Option<(u32, u32, Vec<f32>)> {
        self.direct[*self.channels.get(channel)?].as_ref().map(LightMaps::depth_image)
    }
}

/// The light cameras of one light, and their rendered maps.
fn light_maps(
    scene: &Scene,
    camera: &Camera,
    light: &Light,
    casters: &Casters,
    kind: ShadowType,
    spare: &mut Vec<DepthScratch>,
    used: &mut Vec<DepthScratch>,
) -> LightMaps {
    let s = light.shadow;
    let size = s.map_size.max(1);
    let mut to_light = None;
    let views: Vec<ShadowView> = match light.kind {
        LightKind::Directional { target } => {
            to_light = Some((light.position - target).normalize_or(Vec3::Y));
            let c = s.camera;
            let mut frustum = [c.left, c.right, c.top, c.bottom, c.near, c.far];
            let probe = ShadowView::orthographic(light.position, target, frustum, size);
            if s.auto_fit
                && let Some(fitted) = fit::fit_directional(scene, camera, probe.view, size)
            {
                frustum = fitted;
            }
            vec![ShadowView::orthographic(light.position, target, frustum, size)]
        }
        LightKind::Spot { target, angle, distance, .. } => {
            let far = if distance > 0.0 { distance } else { DEFAULT_FAR };
            let fov = (2.0 * angle).clamp(1e-3, 170f32.to_radians());
            vec![ShadowView::perspective(light.position, target, Vec3::Y, fov, s.camera.near, far, size)]
        }
        LightKind::Point { distance, .. } => {
            let far = if distance > 0.0 { distance } else { DEFAULT_FAR };
            ShadowView::cube(light.position, s.camera.near, far, size).to_vec()
        }
        LightKind::Ambient | LightKind::Hemisphere { .. } => unreachable!("filtered by can_cast"),
    };
    let first = used.len();
    used.extend(views.iter().map(|_| spare.pop().unwrap_or_default()));
    let maps: Vec<ShadowMap> =
        views.par_iter().zip(&mut used[first..]).map(|(v, s)| render_depth_counted(casters, v, s).0).collect();
    let moments = (kind == ShadowType::Vsm && views.len() == 1)
        .then(|| Moments::build(&maps[0], &views[0], s.radius.max(0.0), s.blur_samples));
    LightMaps {
        inverse_views: views.iter().map(|v| v.view.inverse()).collect(),
        views,
        maps,
        moments,
        params: s,
        position: light.position,
        to_light,
    }
}
