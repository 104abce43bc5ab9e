//! `chiaro height-to-normal` and `chiaro bake-normals`: the tools that make
//! normal maps. Inputs are checked before anything is written, and outputs are
//! written atomically, so a failure leaves no file behind.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use chiaro::bake::encode_normal8;
use chiaro::bake::{BakeOptions, BakeSpace, GreenAxis, HeightToNormal, bake_normals, height_to_normal};
use chiaro_io::image::{Pass, PassData, PassKind, read_image, write_pass, write_png_rgb8};
use glam::Vec3;

use chiaro_io::job::OutputFormat;

/// Writes a normal map in the format its extension names: PNG as 8-bit
/// `n * 0.5 + 0.5`, EXR and NPY as the float unit vectors.
fn write_normal_map(path: &Path, format: OutputFormat, width: u32, height: u32, normals: &[Vec3]) -> Result<()> {
    match format {
        OutputFormat::Png => {
            let rgb: Vec<u8> = normals.iter().flat_map(|&n| encode_normal8(n)).collect();
            write_png_rgb8(path, width, height, &rgb)?;
        }
        OutputFormat::Exr | OutputFormat::Npy => {
            let data = normals.iter().flat_map(|n| n.to_array()).collect();
            write_pass(
                path,
                &Pass { kind: PassKind::Normal, width, height, data: PassData::F32 { channels: 3, data } },
            )?;
        }
    }
    Ok(())
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Green {
    /// OpenGL / three.js / glTF convention.
    Up,
    /// DirectX convention.
    Down,
}

#[derive(clap::Args)]
pub struct HeightToNormalArgs {
    /// Grayscale height image (PNG or JPEG; the red channel is read).
    pub height: PathBuf,
    /// Output normal map: .png (8-bit), or .exr / .npy (float unit vectors).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Slope multiplier: heights 0..1, one texel = one unit.
    #[arg(long, default_value_t = 1.0)]
    pub strength: f32,
    /// Wrap at the borders (for tiling textures).
    #[arg(long)]
    pub wrap: bool,
    /// Which way green points.
    #[arg(long, value_enum, default_value_t = Green::Up)]
    pub green: Green,
}

pub fn run_height_to_normal(args: &HeightToNormalArgs) -> Result<()> {
    let format = OutputFormat::of(&args.output, "--output")?;
    if !args.strength.is_finite() {
        bail!("--strength {}: must be a finite number", args.strength);
    }
    let image =
        read_image(&args.height).with_context(|| format!("{}: cannot read height map", args.height.display()))?;
    let heights: Vec<f32> = image.pixels.chunks_exact(4).map(|p| p[0] as f32 / 255.0).collect();
    let options = HeightToNormal {
        strength: args.strength,
        wrap: args.wrap,
        green: if args.green == Green::Up { GreenAxis::Up } else { GreenAxis::Down },
    };
    let normals = height_to_normal(image.width as usize, image.height as usize, &heights, options);
    write_normal_map(&args.output, format, image.width, image.height, &normals)
        .with_context(|| format!("writing {}", args.output.display()))?;
    eprintln!("{} ({}x{}) -> {}", args.height.display(), image.width, image.height, args.output.display());
    Ok(())
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Space {
    Tangent,
    Object,
}

#[derive(clap::Args)]
pub struct BakeNormalsArgs {
    /// High-poly OBJ whose normals are baked.
    #[arg(long)]
    pub high: PathBuf,
    /// Low-poly OBJ with the uv layout the map is for.
    #[arg(long)]
    pub low: PathBuf,
    /// Output normal map: .png (8-bit), or .exr / .npy (float unit vectors).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Map width and height in texels.
    #[arg(long, default_value_t = 1024)]
    pub size: u32,
    /// Search distance along the low surface's normal (default: 10% of its bounding box diagonal).
    #[arg(long)]
    pub max_distance: Option<f32>,
    #[arg(long, value_enum, default_value_t = Space::Tangent)]
    pub space: Space,
    /// Worker threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// The memory the bake may take (each mesh, and the map): 4G, 512M, or bytes.
    #[arg(long, value_name = "SIZE", default_value = "4G", value_parser = crate::asset_cmd::parse_memory)]
    pub max_memory: u64,
}

pub fn run_bake_normals(args: &BakeNormalsArgs) -> Result<()> {
    if args.threads > chiaro::MAX_THREADS {
        bail!("--threads {}: at most {} threads", args.threads, chiaro::MAX_THREADS);
    }
    if args.size == 0 || args.size > 16384 {
        bail!("--size {}: must be 1..=16384", args.size);
    }
    // The map, its hit mask and the dilation's copy: 32 bytes a texel.
    let budget = chiaro_io::memory_budget::MemoryBudget::new(args.max_memory);
    let texels = u64::from(args.size) * u64::from(args.size);
    budget.charge(&format!("a {0}x{0} baked map (--size)", args.size), texels * 32).map_err(anyhow::Error::msg)?;
    let format = OutputFormat::of(&args.output, "--output")?;
    let high = chiaro_io::obj::load_obj_within(&args.high, args.max_memory).context("high-poly mesh")?;
    let low = chiaro_io::obj::load_obj_within(&args.low, args.max_memory).context("low-poly mesh")?;
    let options = BakeOptions {
        size: args.size,
        max_distance: args.max_distance,
        space: if args.space == Space::Tangent { BakeSpace::Tangent } else { BakeSpace::Object },
        ..BakeOptions::default()
    };
    let bar = indicatif::ProgressBar::new(args.size as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("baking {bar:40} {pos}/{len} rows, {eta} left")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    // indicatif hides the bar by itself when stderr is not a terminal.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads).build()?;
    let baked = pool
        .install(|| bake_normals(&high, &low, &options, &|rows| bar.inc(rows as u64)))
        .with_context(|| format!("baking {} onto {}", args.high.display(), args.low.display()))?;
    bar.finish_and_clear();
    write_normal_map(&args.output, format, baked.size, baked.size, &baked.normals)
        .with_context(|| format!("writing {}", args.output.display()))?;
    let covered = baked.covered.iter().filter(|&&c| c).count();
    eprintln!(
        "baked {} ({}x{}): {covered} texels covered, {} rays hit the high mesh, {} missed",
        args.output.display(),
        baked.size,
        baked.size,
        baked.hits,
        baked.misses
    );
    Ok(())
}
