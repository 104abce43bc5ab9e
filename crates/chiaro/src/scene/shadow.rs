//! Shadow settings as the scene model holds them: the renderer's `shadow_map`
//! switch and filter, and each light's `shadow` (three.js `LightShadow`).

/// How shadow maps are filtered at lookup (three.js `renderer.shadowMap.type`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(rename_all = "kebab-case"))]
pub enum ShadowType {
    /// One nearest-texel compare: hard edges, only 0 or 1.
    Basic,
    /// Five bilinear compares on a Vogel disk of `radius` texels, rotated per pixel (three.js r182).
    #[default]
    Pcf,
    /// Sixteen bilinear compares on a wider disk (2·radius + 1 texels): softer, less noisy.
    #[cfg_attr(feature = "serde", serde(alias = "pcf_soft"))]
    PcfSoft,
    /// Variance shadow maps: blurred depth moments and Chebyshev's bound.
    Vsm,
    /// Percentage-closer soft shadows: blocker search, then PCF sized by the light's `size`.
    Pcss,
}

impl ShadowType {
    /// The scene-file / command-line name.
    pub fn name(self) -> &'static str {
        match self {
            ShadowType::Basic => "basic",
            ShadowType::Pcf => "pcf",
            ShadowType::PcfSoft => "pcf-soft",
            ShadowType::Vsm => "vsm",
            ShadowType::Pcss => "pcss",
        }
    }

    /// The type for a [`name`](ShadowType::name), also accepting `_` for
    /// `-` (`pcf_soft`); `None` for anything else.
    pub fn from_name(name: &str) -> Option<ShadowType> {
        [ShadowType::Basic, ShadowType::Pcf, ShadowType::PcfSoft, ShadowType::Vsm, ShadowType::Pcss]
            .into_iter()
            .find(|t| t.name() == name || t.name().replace('-', "_") == name)
    }

    /// Every type, in the order of the variants.
    pub const ALL: [ShadowType; 5] =
        [ShadowType::Basic, ShadowType::Pcf, ShadowType::PcfSoft, ShadowType::Vsm, ShadowType::Pcss];
}

/// three.js `renderer.shadowMap`: off by default, PCF when on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShadowMapSettings {
    /// Render shadow maps at all (three.js `shadowMap.enabled`, default `false`);
    /// lights still need `cast_shadow`, objects `cast_shadow` / `receive_shadow`.
    pub enabled: bool,
    /// The lookup filter (three.js `shadowMap.type`, default PCF).
    pub kind: ShadowType,
}

/// The orthographic frustum of a directional light's shadow camera, in the
/// light's view space (three.js `DirectionalLightShadow.camera`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowFrustum {
    /// Left plane, world units from the light's axis (default -5).
    pub left: f32,
    /// Right plane (default 5).
    pub right: f32,
    /// Top plane (default 5).
    pub top: f32,
    /// Bottom plane (default -5).
    pub bottom: f32,
    /// Near plane, world units from the light along its direction (default 0.5).
    pub near: f32,
    /// Far plane (default 500).
    pub far: f32,
}

impl Default for ShadowFrustum {
    fn default() -> Self {
        ShadowFrustum { left: -5.0, right: 5.0, top: 5.0, bottom: -5.0, near: 0.5, far: 500.0 }
    }
}

/// A light's shadow parameters (three.js `LightShadow`, plus `slope_bias`,
/// `auto_fit` and `size`, which three.js lacks).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightShadow {
    /// Texels per side of the map (of each cube face for point lights),
    /// 1..=16384 (three.js `mapSize`, default 512).
    pub map_size: u32,
    /// Added to the receiver's depth, in units of the shadow camera's depth
    /// range (far − near), as three.js: negative moves it towards the light
    /// (default 0).
    pub bias: f32,
    /// World units the lookup point moves along the surface normal, towards
    /// the light (three.js `normalBias`, default 0).
    pub normal_bias: f32,
    /// Depth tolerance in shadow-map texels, scaled by 1 + tan(incidence).
    /// The lookup already follows each receiver's plane from texel to texel,
    /// so this only absorbs rounding and curvature (default 0.5).
    pub slope_bias: f32,
    /// Filter radius in texels for PCF, PCF-soft and the VSM blur (three.js
    /// `radius`, default 1).
    pub radius: f32,
    /// VSM blur taps per axis (three.js `blurSamples`, default 8).
    pub blur_samples: u32,
    /// Directional lights: the orthographic shadow camera. Spot and point
    /// lights use only `near` (their far is the light's distance, or 500).
    pub camera: ShadowFrustum,
    /// Directional lights: fit the frustum to the casters and receivers in
    /// view, replacing `camera`'s planes (default `false`).
    pub auto_fit: bool,
    /// PCSS light size: the emitter's width in world units for spot and point
    /// lights; for directional lights, the tangent of its angular width
    /// (default 0.1).
    pub size: f32,
}

impl Default for LightShadow {
    fn default() -> Self {
        LightShadow {
            map_size: 512,
            bias: 0.0,
            normal_bias: 0.0,
            slope_bias: 0.5,
            radius: 1.0,
            blur_samples: 8,
            camera: ShadowFrustum::default(),
            auto_fit: false,
            size: 0.1,
        }
    }
}
