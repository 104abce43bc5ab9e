//! `chiaro render`: one scene file or model to images, passes and metadata,
//! for one view or several (`--camera`, `--all-cameras`, `--orbit`). The
//! flags become a [`JobSpec`] run by [`chiaro_io::job`], as each line of
//! `chiaro batch` is.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use chiaro_io::job::{JobDirs, JobSpec};

#[derive(clap::Args)]
pub struct RenderArgs {
    /// Scene file (.toml, or .json with the same structure), or a model
    /// (.gltf, .glb, .obj) rendered on its own.
    pub scene: PathBuf,
    /// Output image: .png (8-bit sRGB, tone-mapped), or .exr / .npy (linear
    /// float colour); with several views, `%04d` is the view number (else
    /// `_0000`, `_0001`, ... go before the extension) [default: the scene's
    /// file name with .png, in the current folder].
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Image width in pixels, 1..=16384 [default: the scene's, else 960].
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels, 1..=16384 [default: the scene's, else 540].
    #[arg(long)]
    pub height: Option<u32>,
    /// Worker threads (0 = one per core). The image is the same for any count.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Samples per pixel: 1, 4, 8 or 16 (MSAA).
    #[arg(long)]
    pub samples: Option<u32>,
    /// Instruction set of the packet shader: auto (the CHIARO_SIMD environment
    /// variable, else AVX2 where the CPU has it, else scalar), scalar, avx2 or
    /// avx512. Every path writes the same bytes.
    #[arg(long, value_name = "PATH", default_value = "auto")]
    pub simd: chiaro::SimdPath,
    /// Interpolate attributes affinely in screen space (the lecture's artifact).
    #[arg(long)]
    pub affine: bool,
    /// Render without shadows, whatever the scene says.
    #[arg(long)]
    pub no_shadows: bool,
    /// Shadow filter: basic, pcf, pcf-soft, vsm or pcss (overrides the scene).
    #[arg(long, value_name = "TYPE")]
    pub shadow_type: Option<String>,
    /// Write a render pass: NAME=PATH with NAME one of color, depth, uv, normal,
    /// object_id, albedo, shadow, light_depth.K (K-th shadow-casting light) and
    /// PATH ending in .npy, .exr or .png (numbered per view as the output). Repeatable.
    #[arg(long = "aov", value_name = "NAME=PATH")]
    pub aovs: Vec<String>,
    /// Write a JSON file describing the render and every view (size, K,
    /// camera-to-world in OpenCV and OpenGL axes, projection, near/far, the
    /// passes' meaning, objects by id); `.jsonl` writes one line per view.
    #[arg(long)]
    pub metadata: Option<PathBuf>,
    /// Render the scene's camera of this name (`[[cameras]]`, a glTF camera).
    #[arg(long, value_name = "NAME")]
    pub camera: Option<String>,
    /// Render each named camera of the scene, one image each.
    #[arg(long)]
    pub all_cameras: bool,
    /// Render N views evenly around the target (a turntable), loading the scene once.
    #[arg(long, value_name = "N")]
    pub orbit: Option<u32>,
    /// glTF model: pose it at this many seconds into its animation (the first
    /// unless --animation says) [default: the rest pose, as the file's nodes
    /// place it; with --animation, 0].
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub time: Option<f32>,
    /// glTF model: the animation to pose, by name, or by index where no
    /// animation has that name.
    #[arg(long, value_name = "NAME|INDEX")]
    pub animation: Option<String>,
    /// glTF model: render --frames N frames at evenly spaced times from START
    /// to END seconds, both included (numbered as --orbit numbers views).
    #[arg(long, value_name = "START:END")]
    pub time_range: Option<String>,
    /// The number of frames of --time-range.
    #[arg(long, value_name = "N")]
    pub frames: Option<u32>,
    /// glTF model: the KHR_materials_variants material variant, by name.
    #[arg(long, value_name = "NAME")]
    pub variant: Option<String>,
    #[command(flatten)]
    pub asset: crate::asset_cmd::AssetArgs,
}

/// `NAME=PATH` of `--aov`.
fn parse_aov(spec: &str) -> Result<(String, PathBuf)> {
    let Some((name, path)) = spec.split_once('=') else {
        bail!("--aov '{spec}': expected NAME=PATH, e.g. depth=depth.npy");
    };
    Ok((name.to_string(), PathBuf::from(path)))
}

/// The job the flags describe (paths as given: relative to the current folder).
pub fn job_spec(args: &RenderArgs) -> Result<JobSpec> {
    let a = &args.asset;
    Ok(JobSpec {
        scene: args.scene.clone(),
        output: args.output.clone(),
        width: args.width,
        height: args.height,
        samples: args.samples,
        affine: args.affine,
        no_shadows: args.no_shadows,
        shadow_type: args.shadow_type.clone(),
        passes: args.aovs.iter().map(|s| parse_aov(s)).collect::<Result<_>>()?,
        metadata: args.metadata.clone(),
        camera: args.camera.clone(),
        all_cameras: args.all_cameras,
        orbit: args.orbit,
        radius: a.radius,
        view: a.view.clone(),
        azimuth: a.azimuth,
        elevation: a.elevation,
        fov: a.fov,
        ground: a.ground,
        transparent: a.transparent,
        background: a.background.clone(),
        allow_outside_paths: a.allow_outside_paths,
        max_memory: Some(a.max_memory),
        environment: a.environment.clone(),
        tone_mapping: a.tone_mapping.clone(),
        exposure: a.exposure,
        animation: args.animation.clone(),
        time: args.time,
        time_range: args.time_range.clone(),
        frames: args.frames,
        variant: args.variant.clone(),
    })
}

pub fn run(args: &RenderArgs) -> Result<()> {
    let spec = job_spec(args)?;
    // Every option and output name is checked before the scene is read.
    spec.validate()?;
    let loaded = chiaro_io::job::load(&spec.scene, spec.allow_outside_paths, spec.memory_limit())
        .map_err(|e| e.into_anyhow())?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let renderer = chiaro::Renderer::builder().threads(args.threads).simd(args.simd).build()?;
    let here = Path::new("");
    let dirs = JobDirs { inputs: here, outputs: here };
    let outcome =
        chiaro_io::job::run_job(&renderer, &loaded, &spec, dirs, &mut |_, _| {}).map_err(|e| e.into_anyhow())?;
    for w in &outcome.warnings {
        eprintln!("warning: {w}");
    }
    let (w, h) = outcome.size;
    let first = outcome.files.first().map(|p| p.display().to_string()).unwrap_or_default();
    let views = if outcome.views == 1 { String::new() } else { format!("{} views of ", outcome.views) };
    let last = if outcome.views > 1 { format!(" ... ({} files)", outcome.files.len()) } else { String::new() };
    eprintln!(
        "{}: {views}{w}x{h} in {:.1} ms ({} triangles) -> {first}{last}",
        args.scene.display(),
        outcome.render_ms,
        outcome.triangles,
    );
    Ok(())
}
