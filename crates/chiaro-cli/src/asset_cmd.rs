//! `chiaro render`'s view, framing and lighting flags: for a bare asset,
//! staged by [`chiaro_io::stage`] (framed by its bounds or its own first
//! camera, its own lights or a default rig, a neutral environment, an
//! optional ground plane); `--azimuth`, `--elevation` and `--radius` also turn
//! a scene file's camera about its `look_at`.

/// Options for bare models (`--view`, `--fov`, `--ground`: refused with a
/// scene file, whose `[camera]` and objects say the same), the view angles,
/// and `--background`, `--environment`, `--tone-mapping`, `--exposure` for
/// every render.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct AssetArgs {
    /// Bare model only: view direction, front (+Z), back, left, right, top or
    /// bottom [default: front, raised 15°; a flat model is never seen edge-on].
    #[arg(long)]
    pub view: Option<String>,
    /// Degrees around the vertical axis, added to the view (a bare model's, or
    /// a scene file's camera turned about its look_at).
    #[arg(long, allow_negative_numbers = true)]
    pub azimuth: Option<f32>,
    /// Degrees above the horizon, in [-90, 90] (top is 90): added to a bare
    /// model's view [default: 15 without --view]; a scene file's camera is
    /// raised to it about its look_at.
    #[arg(long, allow_negative_numbers = true)]
    pub elevation: Option<f32>,
    /// Distance of the camera from its target (a bare model's centre, a scene
    /// file's look_at) [default: what frames the model; the scene's camera distance].
    #[arg(long)]
    pub radius: Option<f32>,
    /// Bare model only: vertical field of view in degrees, in (0, 180) [default: 40].
    #[arg(long)]
    pub fov: Option<f32>,
    /// Bare model only: add a ground plane under the model that catches its
    /// shadow (with --transparent, only the shadow is drawn).
    #[arg(long)]
    pub ground: bool,
    /// Write RGBA PNG with alpha 0 where nothing was drawn (with --ground: alpha
    /// from the ground's shadow, so the PNG composites onto any background).
    #[arg(long)]
    pub transparent: bool,
    /// Background colour, "#rrggbb" (sRGB).
    #[arg(long)]
    pub background: Option<String>,
    /// Let asset URIs point outside the asset's folder.
    #[arg(long)]
    pub allow_outside_paths: bool,
    /// The memory a run may take for what its inputs make big (each file's
    /// arrays and textures as it loads; the loaded scene and the frame's
    /// buffers before rendering): 4G, 512M, or bytes. Over it is an error
    /// that says what was too big and by how much.
    #[arg(long, value_name = "SIZE", default_value = "4G", value_parser = parse_memory)]
    pub max_memory: u64,
    /// Environment light: "neutral", "none" or an equirectangular .hdr path
    /// relative to the current folder (bare models default to neutral; a
    /// scene's `[environment]` intensity and background are kept).
    #[arg(long)]
    pub environment: Option<String>,
    /// Tone mapping: none, aces, agx, neutral, reinhard.
    #[arg(long)]
    pub tone_mapping: Option<String>,
    /// Exposure multiplier applied before tone mapping (three.js
    /// toneMappingExposure), ≥ 0 [default: the scene's, else 1].
    #[arg(long)]
    pub exposure: Option<f32>,
}

/// `--max-memory`'s value.
pub fn parse_memory(text: &str) -> Result<u64, String> {
    chiaro_io::memory_budget::parse_size(text)
}
