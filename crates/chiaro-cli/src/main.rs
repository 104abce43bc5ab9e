//! `chiaro`: render scene files, the lecture's demos, and benchmarks.

mod asset_cmd;
mod batch;
mod bench;
mod demo;
mod label;
mod maps_cmd;
mod peer;
mod render_cmd;
mod serve;
mod stone_wall;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "chiaro", version, about = "A deterministic CPU renderer for textured, lit 3D scenes")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file (TOML or JSON) or a model (.gltf, .glb, .obj) to an image and passes.
    Render(Box<render_cmd::RenderArgs>),
    /// Render many jobs from a JSON-lines file into a folder, each asset loaded once; resumable.
    Batch(batch::BatchArgs),
    /// Render the lecture's demos (scene files, textures and images) into a folder.
    Demo {
        /// Output folder (created if missing).
        #[arg(short, long, default_value = "demo-out")]
        output: PathBuf,
        /// Worker threads (0 = one per core).
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
    /// Time the example scenes at a given size for 1 and 2 threads.
    Bench(bench::BenchArgs),
    /// Turn a grayscale height map into a tangent-space normal map.
    HeightToNormal(maps_cmd::HeightToNormalArgs),
    /// Bake a high-poly mesh's normals into a normal map for a low-poly mesh.
    BakeNormals(maps_cmd::BakeNormalsArgs),
    /// Serve a local page that renders the scene live with the lecture's switches.
    Serve(serve::ServeArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render_cmd::run(&args),
        Command::Batch(args) => batch::run(&args),
        Command::Demo { output, threads } => demo::run(&output, threads),
        Command::Bench(args) => bench::run(&args),
        Command::HeightToNormal(args) => maps_cmd::run_height_to_normal(&args),
        Command::BakeNormals(args) => maps_cmd::run_bake_normals(&args),
        Command::Serve(args) => serve::run(&args, demo::write_textures),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
