//! Render jobs: a scene file or a bare model, the options `chiaro render`
//! takes (by their long names), one or more views (a named camera, every
//! camera, an orbit), and the files they write. `chiaro render`, `chiaro
//! batch` and Python's `chiaro.ray` all run jobs through this module, so the
//! same job writes the same bytes whichever runs it.
//!
//! - [`spec`]: what a job asks for ([`JobSpec`], one line of a jobs file).
//! - [`views`]: the scene and camera of each view.
//! - [`run`]: loading ([`load`]), rendering and writing ([`run_job`]), metadata.
//! - [`outputs`]: all-or-nothing output files (temporary + rename).
//! - [`format`]: the output extension rule (.png, .exr, .npy).

pub mod format;
pub mod outputs;
pub mod run;
pub mod spec;
pub mod views;

use std::fmt;

pub use format::OutputFormat;
pub use outputs::Outputs;
pub use run::{JobDirs, JobOutcome, Loaded, files_of, frame_pass, job_files, light_depth_pass, load, run_job};
pub use spec::{JobSpec, view_path};

/// Why a job failed: a message chain naming the file, option or output
/// (options by their command-line names, e.g. `--orbit 0: ...`).
pub struct JobError(anyhow::Error);

impl JobError {
    /// The underlying error chain.
    pub fn into_anyhow(self) -> anyhow::Error {
        self.0
    }
}

impl From<anyhow::Error> for JobError {
    fn from(e: anyhow::Error) -> Self {
        JobError(e)
    }
}

impl fmt::Display for JobError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // The whole chain, as `{:#}` prints an anyhow error.
        write!(f, "{:#}", self.0)
    }
}

impl fmt::Debug for JobError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:#}", self.0)
    }
}

impl std::error::Error for JobError {}
