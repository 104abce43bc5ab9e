//! A job's output files, all or nothing: every path is checked before
//! rendering (its folder exists, no two outputs share a file), each output
//! is written to a temporary beside its target, and the temporaries are
//! renamed into place only once all are written. On failure the temporaries
//! are removed and existing files are never touched.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

struct Planned {
    /// How the command line names it ("the output image", "--aov depth").
    what: String,
    target: PathBuf,
    /// The file the output is written to first; None until [`Outputs::prepare`].
    staged: Option<PathBuf>,
    /// The target's identity: its canonical folder and name.
    key: PathBuf,
}

#[derive(Default)]
pub struct Outputs {
    files: Vec<Planned>,
}

impl Outputs {
    /// Adds an output (a file in an existing folder, not a folder itself, and
    /// not a file another output already writes); returns its index.
    pub fn plan(&mut self, what: &str, target: &Path) -> Result<usize> {
        let Some(name) = target.file_name() else {
            bail!("{what} '{}' does not name a file", target.display());
        };
        let dir = folder(target);
        if !dir.is_dir() {
            bail!("{what} '{}': the folder '{}' does not exist", target.display(), dir.display());
        }
        if target.is_dir() {
            bail!("{what} '{}' is a folder", target.display());
        }
        // An existing target is known by its real path (through links), a
        // new one by its folder's.
        let key = match target.canonicalize() {
            Ok(real) => real,
            Err(_) => dir.canonicalize().map(|d| d.join(name)).unwrap_or_else(|_| target.to_path_buf()),
        };
        if let Some(other) = self.files.iter().find(|f| f.key == key) {
            bail!(
                "{what} '{}' is the same file as {} '{}': give each output its own file",
                target.display(),
                other.what,
                other.target.display()
            );
        }
        self.files.push(Planned { what: what.to_string(), target: target.to_path_buf(), staged: None, key });
        Ok(self.files.len() - 1)
    }

    /// Creates every output's temporary file, so that an unwritable folder
    /// fails before the render rather than after it.
    pub fn prepare(&mut self) -> Result<()> {
        for (i, f) in self.files.iter_mut().enumerate() {
            let stem = f.target.file_stem().unwrap_or_default().to_string_lossy();
            // The extension is kept: writers choose the format by it.
            let ext = f.target.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
            let staged = folder(&f.target).join(format!(".{stem}.chiaro-{}-{i}{ext}", std::process::id()));
            std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&staged)
                .map_err(|e| anyhow::anyhow!("{} '{}': cannot write in its folder: {e}", f.what, f.target.display()))?;
            f.staged = Some(staged);
        }
        Ok(())
    }

    /// Where output `i` is to be written now (its temporary).
    pub fn staged(&self, i: usize) -> &Path {
        self.files[i].staged.as_deref().expect("Outputs::prepare ran")
    }

    /// Every output's final path, in the order planned.
    pub fn targets(&self) -> Vec<PathBuf> {
        self.files.iter().map(|f| f.target.clone()).collect()
    }

    /// Moves every written temporary onto its target.
    pub fn commit(mut self) -> Result<()> {
        for f in &mut self.files {
            let staged = f.staged.take().expect("Outputs::prepare ran");
            if let Err(e) = std::fs::rename(&staged, &f.target) {
                let _ = std::fs::remove_file(&staged);
                bail!("{} '{}': cannot move it into place: {e}", f.what, f.target.display());
            }
        }
        Ok(())
    }
}

impl Drop for Outputs {
    /// A run that did not commit leaves no temporaries behind.
    fn drop(&mut self) {
        for f in &self.files {
            if let Some(s) = &f.staged {
                let _ = std::fs::remove_file(s);
            }
        }
    }
}

fn folder(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}
