//! `chiaro.JobRunner`: runs lines of a `chiaro batch` jobs file through the
//! same engine as the CLI (`chiaro_io::job`), so a job writes the same bytes
//! from Python (and from `chiaro.ray`'s workers) as from `chiaro batch`.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use chiaro_io::job::{JobDirs, JobSpec, Loaded};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::chiaro_error;

/// The load a job needs: its scene path (joined to the jobs folder) and load options.
type Key = (PathBuf, bool, u64);

/// Renders jobs (one JSON object each, as a line of a jobs file), keeping the
/// last scene it loaded for the next job on the same asset.
#[pyclass(module = "chiaro")]
pub struct JobRunner {
    renderer: chiaro::Renderer,
    cache: Mutex<Option<(Key, std::sync::Arc<Loaded>)>>,
    loads: std::sync::atomic::AtomicUsize,
}

impl JobRunner {
    fn loaded(&self, key: Key) -> Result<std::sync::Arc<Loaded>, String> {
        let mut cache = self.cache.lock().map_err(|_| "a previous job panicked".to_string())?;
        if let Some((k, l)) = cache.as_ref()
            && *k == key
        {
            return Ok(l.clone());
        }
        // Only the last asset is kept: jobs come grouped by asset, and memory stays bounded.
        *cache = None;
        self.loads.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let loaded = std::sync::Arc::new(chiaro_io::job::load(&key.0, key.1, key.2).map_err(|e| e.to_string())?);
        *cache = Some((key, loaded.clone()));
        Ok(loaded)
    }
}

fn parse(line: &str) -> PyResult<JobSpec> {
    let spec = JobSpec::from_json(line).map_err(chiaro_error)?;
    spec.validate().map_err(chiaro_error)?;
    Ok(spec)
}

#[pymethods]
impl JobRunner {
    /// A runner with its own thread pool of `threads` (0 = one per core).
    #[new]
    #[pyo3(signature = (threads=0))]
    fn new(threads: usize) -> PyResult<Self> {
        let renderer = chiaro::Renderer::builder().threads(threads).build().map_err(chiaro_error)?;
        Ok(JobRunner { renderer, cache: Mutex::new(None), loads: Default::default() })
    }

    /// The files job `line` writes, relative to the output folder (the skip-if-done check).
    #[pyo3(signature = (line, jobs_dir))]
    fn files(&self, py: Python<'_>, line: &str, jobs_dir: PathBuf) -> PyResult<Vec<String>> {
        let spec = parse(line)?;
        let dirs_in = jobs_dir.clone();
        let files = py
            .detach(|| -> Result<Vec<PathBuf>, String> {
                if let Some(n) = spec.view_count() {
                    return chiaro_io::job::files_of(&spec, n).map_err(|e| e.to_string());
                }
                let loaded = self.loaded((dirs_in.join(&spec.scene), spec.allow_outside_paths, spec.memory_limit()))?;
                let dirs = JobDirs { inputs: &dirs_in, outputs: Path::new("") };
                chiaro_io::job::job_files(&loaded, &spec, dirs).map_err(|e| e.to_string())
            })
            .map_err(chiaro_error)?;
        Ok(files.iter().map(|p| p.to_string_lossy().into_owned()).collect())
    }

    /// Renders job `line` (scene relative to `jobs_dir`, outputs under
    /// `out_dir`, written atomically). Returns {"views": N, "files": [...],
    /// "render_ms": ...}; raises ChiaroError naming what failed.
    #[pyo3(signature = (line, jobs_dir, out_dir))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        line: &str,
        jobs_dir: PathBuf,
        out_dir: PathBuf,
    ) -> PyResult<Bound<'py, PyDict>> {
        let spec = parse(line)?;
        let outcome = py
            .detach(|| -> Result<chiaro_io::job::JobOutcome, String> {
                let loaded =
                    self.loaded((jobs_dir.join(&spec.scene), spec.allow_outside_paths, spec.memory_limit()))?;
                let dirs = JobDirs { inputs: &jobs_dir, outputs: &out_dir };
                let files = chiaro_io::job::job_files(&loaded, &spec, dirs).map_err(|e| e.to_string())?;
                for f in &files {
                    if let Some(parent) = out_dir.join(f).parent() {
                        std::fs::create_dir_all(parent).map_err(|e| format!("creating {}: {e}", parent.display()))?;
                    }
                }
                chiaro_io::job::run_job(&self.renderer, &loaded, &spec, dirs, &mut |_, _| {}).map_err(|e| e.to_string())
            })
            .map_err(chiaro_error)?;
        let out = PyDict::new(py);
        out.set_item("views", outcome.views)?;
        out.set_item("files", outcome.files.iter().map(|p| p.to_string_lossy().into_owned()).collect::<Vec<_>>())?;
        out.set_item("render_ms", outcome.render_ms)?;
        out.set_item("warnings", outcome.warnings)?;
        Ok(out)
    }

    /// How many scenes this runner has loaded (once per asset in a row of jobs).
    #[getter]
    fn loads(&self) -> usize {
        self.loads.load(std::sync::atomic::Ordering::Relaxed)
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<JobRunner>()
}
