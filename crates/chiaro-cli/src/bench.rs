//! `chiaro bench`: ms per frame and Mpixels/s of the example scenes and of the
//! overdraw scene, for each thread count, as a Markdown table; with `--peer
//! llvmpipe`, the race scene against Mesa's llvmpipe (`crate::peer`).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Result;
use chiaro::primitives::PlaneGeometry;
use chiaro::scene::{Material, MaterialKind, Object, Transform};
use chiaro::texture::{ColorSpace, Sampler, Texture, TextureMap, UvTransform, Wrap};
use chiaro::{Camera, PassSet, Projection, Scene};
use glam::Vec3;

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Scene files to time (default: the demo scenes, written to a temporary folder).
    pub scenes: Vec<PathBuf>,
    #[arg(long, default_value_t = 1920)]
    pub width: u32,
    #[arg(long, default_value_t = 1080)]
    pub height: u32,
    /// Thread counts to compare, comma-separated.
    #[arg(long, default_value = "1,2", value_delimiter = ',')]
    pub threads: Vec<usize>,
    /// Timed frames per case (after one warm-up); the median is reported.
    #[arg(long, default_value_t = 5)]
    pub frames: usize,
    /// Time one scene (default bench/race.toml) against a peer renderer:
    /// `llvmpipe` (Mesa, through bench/llvmpipe/race.py; set up with
    /// bench/llvmpipe/setup.sh). Uses the scene's own size.
    #[arg(long, value_name = "PEER")]
    pub peer: Option<String>,
    /// One-shot process runs per thread count with --peer (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub oneshots: usize,
    /// Write the prepared scene (vertices, materials, textures, lights, shadow
    /// camera) for a peer renderer into DIR and exit (docs/benchmarks.md).
    #[arg(long, value_name = "DIR", hide = true)]
    pub export_scene: Option<PathBuf>,
}

/// The first scene given, else the race scene.
fn peer_scene(args: &BenchArgs) -> Result<PathBuf> {
    match args.scenes.as_slice() {
        [] => Ok(PathBuf::from("bench/race.toml")),
        [one] => Ok(one.clone()),
        _ => anyhow::bail!("--peer and --export-scene take one scene file"),
    }
}

/// `layers` full-screen textured quads, drawn back to front (worst case for overdraw).
pub fn overdraw_scene(layers: usize, width: u32, height: u32) -> Scene {
    let t = crate::demo::checker();
    let texture = Arc::new(Texture::from_rgba8(t.width, t.height, &t.rgba, ColorSpace::Srgb).expect("valid texture"));
    let map = TextureMap {
        texture,
        sampler: Sampler::default().with_wrap(Wrap::Repeat),
        transform: UvTransform { repeat: glam::Vec2::splat(8.0), ..UvTransform::default() },
        channel: 0,
    };
    let material = Material { kind: MaterialKind::Phong, map: Some(map), ..Material::default() };
    let mesh = Arc::new(PlaneGeometry { width: 4.0, height: 4.0, width_segments: 1, height_segments: 1 }.mesh());
    let objects = (0..layers)
        .map(|i| Object {
            name: format!("quad{i}"),
            mesh: mesh.clone(),
            material: 0,
            // Back to front: the first quad is the farthest.
            transform: Transform { position: Vec3::new(0.0, 0.0, -(layers as f32) + i as f32), ..Transform::default() },
            cast_shadow: false,
            receive_shadow: false,
            visible: true,
        })
        .collect();
    let mut scene = Scene {
        camera: Camera {
            projection: Projection::Orthographic { left: -1.0, right: 1.0, top: 1.0, bottom: -1.0 },
            near: 0.1,
            far: 100.0,
            position: Vec3::new(0.0, 0.0, 5.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
        },
        materials: vec![material],
        objects,
        lights: vec![chiaro::Light::new(
            chiaro::LightKind::Directional { target: Vec3::ZERO },
            Vec3::ONE,
            1.0,
            Vec3::new(1.0, 1.0, 3.0),
        )],
        ..Scene::default()
    };
    scene.renderer.width = width;
    scene.renderer.height = height;
    scene
}

/// A heavy asset made by code: a torus knot of 4096 x 128 segments
/// (1,048,576 triangles) in the standard material under the neutral environment.
pub fn heavy_scene(width: u32, height: u32) -> Scene {
    let knot = chiaro::primitives::TorusKnotGeometry {
        radius: 1.0,
        tube: 0.3,
        tubular_segments: 4096,
        radial_segments: 128,
        p: 2,
        q: 3,
    };
    let material = Material {
        kind: MaterialKind::Standard,
        color: Vec3::new(0.9, 0.6, 0.3),
        standard: chiaro::StandardParams { metalness: 0.7, roughness: 0.35, ..Default::default() },
        ..Material::default()
    };
    let mut scene = Scene {
        camera: Camera {
            projection: Projection::Perspective { fov_y: 40f32.to_radians() },
            near: 0.1,
            far: 100.0,
            position: Vec3::new(0.0, 1.0, 5.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
        },
        materials: vec![material],
        objects: vec![Object {
            name: "knot".into(),
            mesh: Arc::new(knot.mesh()),
            material: 0,
            transform: Transform::default(),
            cast_shadow: true,
            receive_shadow: true,
            visible: true,
        }],
        lights: vec![chiaro::Light::new(
            chiaro::LightKind::Directional { target: Vec3::ZERO },
            Vec3::ONE,
            2.0,
            Vec3::new(1.0, 2.0, 3.0),
        )],
        environment: Some(Arc::new(chiaro::environment::Environment::neutral())),
        ..Scene::default()
    };
    scene.renderer.width = width;
    scene.renderer.height = height;
    scene
}

fn time(scene: &Scene, threads: usize, frames: usize) -> Result<f64> {
    let renderer = chiaro::Renderer::builder().threads(threads).build()?;
    // Frame after frame into one kept frame, as a viewer draws (and as a GL
    // renderer draws into its framebuffer): no fresh pages per frame.
    let mut frame = renderer.render(scene, &scene.camera, PassSet::default())?;
    let mut ms: Vec<f64> = (0..frames.max(1))
        .map(|_| {
            let start = Instant::now();
            renderer
                .render_into(scene, &scene.camera, PassSet::default(), &mut frame)
                .map(|_| start.elapsed().as_secs_f64() * 1e3)
        })
        .collect::<Result<_, _>>()?;
    ms.sort_by(f64::total_cmp);
    Ok(ms[ms.len() / 2])
}

pub fn run(args: &BenchArgs) -> Result<()> {
    if let Some(dir) = &args.export_scene {
        let path = peer_scene(args)?;
        let e = crate::peer::export_scene(&chiaro_io::load_scene(&path)?, dir)?;
        println!("{}: {} vertices, {} triangles -> {}", path.display(), e.vertices, e.triangles, dir.display());
        return Ok(());
    }
    if let Some(peer) = &args.peer {
        if peer != "llvmpipe" {
            anyhow::bail!("unknown peer {peer:?} (known: llvmpipe)");
        }
        return crate::peer::run(&peer_scene(args)?, &args.threads, args.frames, args.oneshots);
    }
    let mut cases: Vec<(String, Scene)> = Vec::new();
    let scenes = if args.scenes.is_empty() {
        let dir = std::env::temp_dir().join(format!("chiaro-bench-{}", std::process::id()));
        crate::demo::write_textures(&dir.join("textures"))?;
        let mut paths = Vec::new();
        for (name, text) in crate::demo::SCENES {
            let p = dir.join(name);
            std::fs::write(&p, text)?;
            paths.push(p);
        }
        paths
    } else {
        args.scenes.clone()
    };
    for path in &scenes {
        let mut scene = chiaro_io::load_scene(path)?;
        scene.renderer.width = args.width;
        scene.renderer.height = args.height;
        cases.push((path.file_name().unwrap_or_default().to_string_lossy().into_owned(), scene));
    }
    // Shadows: one 2048² directional map, then all three light types casting.
    let shadows = crate::demo::SCENES.iter().find(|(n, _)| *n == "shadows.toml").map(|(_, t)| *t).unwrap_or("");
    let mut all =
        chiaro_io::parse_scene(shadows, chiaro_io::SceneFormat::Toml, std::path::Path::new("."), "shadows.toml")?;
    all.renderer.width = args.width;
    all.renderer.height = args.height;
    all.renderer.shadow_map.kind = chiaro::ShadowType::Pcf;
    let mut sun = all.clone();
    for l in &mut sun.lights {
        l.cast_shadow = matches!(l.kind, chiaro::LightKind::Directional { .. });
    }
    let mut none = all.clone();
    none.renderer.shadow_map.enabled = false;
    cases.push(("shadows.toml, shadows off".into(), none));
    cases.push(("shadows.toml, 2048² directional map (pcf)".into(), sun));
    cases.push(("shadows.toml, directional + spot + point cube (pcf)".into(), all));
    cases.push(("overdraw x1 (1 full-screen quad)".into(), overdraw_scene(1, args.width, args.height)));
    cases.push(("overdraw x8 (8 quads, back to front)".into(), overdraw_scene(8, args.width, args.height)));
    cases
        .push(("heavy: torus knot, 1M triangles, standard + environment".into(), heavy_scene(args.width, args.height)));

    let cpu = cpu_name();
    let isa = chiaro::SimdPath::Auto.resolve()?;
    println!(
        "{}x{}, median of {} frames, {cpu}, {} cores, {isa} packet shader\n",
        args.width,
        args.height,
        args.frames,
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    println!("| scene | triangles | threads | ms/frame | Mpixels/s |");
    println!("|---|---:|---:|---:|---:|");
    let mpix = args.width as f64 * args.height as f64 / 1e6;
    for (name, scene) in &cases {
        let tris: usize = scene.objects.iter().map(|o| o.mesh.triangle_count()).sum();
        for &t in &args.threads {
            let ms = time(scene, t, args.frames)?;
            println!("| {name} | {tris} | {t} | {ms:.1} | {:.1} |", mpix / (ms / 1e3));
        }
    }
    Ok(())
}

/// The CPU's model name from /proc/cpuinfo.
pub fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}
