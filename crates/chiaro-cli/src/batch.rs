//! `chiaro batch jobs.jsonl -o OUT/`: many jobs (one JSON object per line,
//! [`JobSpec`]), each asset loaded once for all the jobs that name it,
//! outputs written atomically under OUT, finished jobs skipped on a rerun,
//! failed jobs reported by line while the rest go on.

use std::collections::HashMap;
use std::io::IsTerminal;
use std::path::{Component, Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use chiaro_io::job::{JobDirs, JobSpec, Loaded};

/// The largest jobs file read (a million short lines).
const MAX_JOBS_BYTES: u64 = 256 << 20;

#[derive(clap::Args)]
pub struct BatchArgs {
    /// Jobs file: one JSON object per line with "scene" (relative to this
    /// file), "output" (relative to OUT; `%04d` numbers views) and any of
    /// `chiaro render`'s options by their long names ("orbit", "passes", ...).
    pub jobs_file: PathBuf,
    /// Output folder (created if missing); every job's files go under it.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Jobs rendered at once; the threads are shared among them.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Worker threads in all (0 = one per core), split evenly among --jobs.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Render jobs whose files all exist already (default: skip them).
    #[arg(long)]
    pub force: bool,
    /// Render only shard K of N (`K/N`, K from 0): the assets in order of first
    /// appearance, every N-th from the K-th, with all their jobs. For a SLURM
    /// array: `--shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT`.
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Instruction set of the packet shader (as `chiaro render --simd`).
    #[arg(long, value_name = "PATH", default_value = "auto")]
    pub simd: chiaro::SimdPath,
}

fn parse_shard(text: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard {text}: expected K/N with 0 <= K < N, e.g. 0/4");
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let (k, n) = (k.trim().parse::<usize>().map_err(|_| bad())?, n.trim().parse::<usize>().map_err(|_| bad())?);
    if n == 0 || k >= n {
        return Err(bad());
    }
    Ok((k, n))
}

/// A parsed line.
struct Job {
    line: usize,
    spec: JobSpec,
}

/// What happened to the jobs.
#[derive(Default)]
struct Tally {
    done: AtomicUsize,
    skipped: AtomicUsize,
    failed: AtomicUsize,
    images: AtomicUsize,
    /// Scene files and models loaded (once per asset, however many jobs name it).
    loads: AtomicUsize,
}

/// Refuses output paths that leave the output folder.
fn inside(path: &Path, what: &str) -> Result<()> {
    if path.is_absolute() || path.components().any(|c| !matches!(c, Component::Normal(_) | Component::CurDir)) {
        bail!("{what} '{}': must be a relative path inside the output folder (no '..')", path.display());
    }
    Ok(())
}

/// The jobs that share one load: the same scene file and load options.
type Group = (PathBuf, bool, u64);

pub fn run(args: &BatchArgs) -> Result<()> {
    if args.jobs == 0 {
        bail!("--jobs 0: at least one job must run at a time");
    }
    if args.jobs > chiaro::MAX_THREADS {
        bail!("--jobs {}: at most {}", args.jobs, chiaro::MAX_THREADS);
    }
    let bytes = chiaro_io::input_file::read_regular(&args.jobs_file, MAX_JOBS_BYTES)
        .with_context(|| format!("reading {}", args.jobs_file.display()))?;
    let text = String::from_utf8(bytes).with_context(|| format!("{}: not UTF-8 text", args.jobs_file.display()))?;
    let inputs = args.jobs_file.parent().unwrap_or(Path::new("")).to_path_buf();
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("creating the output folder {}", args.output.display()))?;

    let name = args.jobs_file.display().to_string();
    let tally = Tally::default();
    let report = |line: usize, message: String| eprintln!("{name}:{line}: {message}");
    // Parse every line first: a bad line is reported and the rest go on.
    let mut groups: Vec<(Group, Vec<Job>)> = Vec::new();
    let mut index: HashMap<Group, usize> = HashMap::new();
    let mut total = 0;
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        total += 1;
        let parsed = JobSpec::from_json(line).and_then(|spec| {
            spec.validate()?;
            for p in std::iter::once(spec.output_pattern())
                .chain(spec.passes.iter().map(|p| p.1.clone()))
                .chain(spec.metadata.clone())
            {
                inside(&p, "output")?;
            }
            Ok(spec)
        });
        match parsed {
            Ok(spec) => {
                let key = (inputs.join(&spec.scene), spec.allow_outside_paths, spec.memory_limit());
                let slot = *index.entry(key.clone()).or_insert_with(|| {
                    groups.push((key, Vec::new()));
                    groups.len() - 1
                });
                groups[slot].1.push(Job { line: line_no, spec });
            }
            Err(e) => {
                report(line_no, format!("error: {e:#}"));
                tally.failed.fetch_add(1, Ordering::Relaxed);
            }
        }
    }

    if let Some((k, n)) = args.shard {
        // Every shard reports the bad lines; the assets are split.
        let mut i = 0;
        groups.retain(|_| {
            i += 1;
            (i - 1) % n == k
        });
        total = groups.iter().map(|g| g.1.len()).sum::<usize>() + tally.failed.load(Ordering::Relaxed);
    }
    let cores =
        if args.threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { args.threads };
    let workers = args.jobs.min(groups.len()).max(1);
    // Each worker's renderer gets its share of the threads: no oversubscription.
    let threads_each = (cores / workers).max(1);
    let bar = progress_bar(total as u64);
    let say = |message: String| {
        if bar.is_hidden() {
            eprintln!("{message}");
        } else {
            bar.println(message);
        }
    };
    let queue = Mutex::new(groups.into_iter());
    let start = Instant::now();
    let outputs = args.output.as_path();
    let dirs = JobDirs { inputs: &inputs, outputs };
    std::thread::scope(|s| -> Result<()> {
        let mut handles = Vec::new();
        for _ in 0..workers {
            let renderer = chiaro::Renderer::builder().threads(threads_each).simd(args.simd).build()?;
            let (queue, tally, bar, say, name) = (&queue, &tally, &bar, &say, &name);
            handles.push(s.spawn(move || {
                loop {
                    let next = queue.lock().map(|mut q| q.next()).unwrap_or(None);
                    let Some(((path, outside, memory), jobs)) = next else { break };
                    let mut loaded: Option<Result<Loaded, String>> = None;
                    for job in jobs {
                        let result = run_one(
                            &renderer,
                            (&path, outside, memory),
                            &mut loaded,
                            &job,
                            dirs,
                            args.force,
                            &tally.loads,
                        );
                        let line = job.line;
                        match result {
                            Ok(Some(views)) => {
                                tally.done.fetch_add(1, Ordering::Relaxed);
                                tally.images.fetch_add(views, Ordering::Relaxed);
                                if bar.is_hidden() {
                                    say(format!("{name}:{line}: done, {views} view(s)"));
                                }
                            }
                            Ok(None) => {
                                tally.skipped.fetch_add(1, Ordering::Relaxed);
                                if bar.is_hidden() {
                                    say(format!("{name}:{line}: skipped, its files exist (--force renders it again)"));
                                }
                            }
                            Err(e) => {
                                tally.failed.fetch_add(1, Ordering::Relaxed);
                                say(format!("{name}:{line}: error: {e:#}"));
                            }
                        }
                        bar.inc(1);
                    }
                }
            }));
        }
        for h in handles {
            if h.join().is_err() {
                bail!("a batch worker panicked");
            }
        }
        Ok(())
    })?;
    bar.finish_and_clear();
    let seconds = start.elapsed().as_secs_f64();
    let (done, skipped, failed) = (tally.done.into_inner(), tally.skipped.into_inner(), tally.failed.into_inner());
    let (images, loads) = (tally.images.into_inner(), tally.loads.into_inner());
    eprintln!(
        "batch: {done} done, {skipped} skipped, {failed} failed; {images} images in {seconds:.1} s ({:.2} images/s); \
         {loads} scene(s) loaded",
        images as f64 / seconds.max(1e-9)
    );
    if failed > 0 {
        bail!("{failed} of {total} job(s) failed (see the lines above)");
    }
    Ok(())
}

/// Renders one job, loading its scene on first use; `Ok(None)` when every
/// file it writes exists already.
fn run_one(
    renderer: &chiaro::Renderer,
    (path, allow_outside, memory): (&Path, bool, u64),
    loaded: &mut Option<Result<Loaded, String>>,
    job: &Job,
    dirs: JobDirs,
    force: bool,
    loads: &AtomicUsize,
) -> Result<Option<usize>> {
    // A finished job is known by its files, without loading its scene where the view count is known.
    let done = |files: &[PathBuf]| !force && files.iter().all(|f| dirs.outputs.join(f).is_file());
    if let Some(n) = job.spec.view_count()
        && done(&chiaro_io::job::files_of(&job.spec, n).map_err(|e| e.into_anyhow())?)
    {
        return Ok(None);
    }
    // One load per asset; a failed load fails each of its jobs with the same message.
    let loaded = loaded
        .get_or_insert_with(|| {
            loads.fetch_add(1, Ordering::Relaxed);
            chiaro_io::job::load(path, allow_outside, memory).map_err(|e| e.to_string())
        })
        .as_ref()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let files = chiaro_io::job::job_files(loaded, &job.spec, dirs).map_err(|e| e.into_anyhow())?;
    if done(&files) {
        return Ok(None);
    }
    for f in &files {
        if let Some(parent) = dirs.outputs.join(f).parent() {
            std::fs::create_dir_all(parent).with_context(|| format!("creating {}", parent.display()))?;
        }
    }
    let outcome =
        chiaro_io::job::run_job(renderer, loaded, &job.spec, dirs, &mut |_, _| {}).map_err(|e| e.into_anyhow())?;
    Ok(Some(outcome.views))
}

/// A bar with rate and ETA on a terminal; hidden (plain lines instead) otherwise.
fn progress_bar(jobs: u64) -> indicatif::ProgressBar {
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(jobs);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} jobs, {per_sec}, {eta} left")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}
