//! Keeping the files an asset names inside the asset's folder.
//!
//! The check fails closed: a path is opened component by component under the
//! folder's handle (cap-std: `openat2(RESOLVE_BENEATH)` or a checked walk),
//! so a symbolic link that leads out, however long the chain or the path, is
//! refused, and what was checked is the file that is read (no second lookup).

use std::fs::File;
use std::path::{Component, Path, PathBuf};

use cap_std::fs::{Dir, OpenOptions, OpenOptionsExt};

/// Why a refused path was refused, and how to lift it.
const LIFT: &str = "only paths inside the asset's folder are allowed (--allow-outside-paths lifts this)";

/// Why a named file could not be opened.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OpenError {
    /// Nothing is there (some loaders only warn about this).
    Missing(String),
    /// Refused (outside the folder, not a regular file) or unreadable.
    Refused(String),
}

impl std::fmt::Display for OpenError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OpenError::Missing(m) | OpenError::Refused(m) => f.write_str(m),
        }
    }
}

impl From<OpenError> for String {
    fn from(e: OpenError) -> String {
        e.to_string()
    }
}

/// A file opened for reading (a regular file), with the path it was named by.
#[derive(Debug)]
pub struct Opened {
    pub path: PathBuf,
    pub file: File,
}

impl Opened {
    /// Reads it whole, at most `limit` bytes.
    pub fn read(self, limit: u64) -> Result<Vec<u8>, String> {
        crate::input_file::read_open(self.file, limit).map_err(|e| crate::input_file::describe(&self.path, &e))
    }
}

/// The textual part of the check: `rel` joined to `from`, and the same path
/// relative to `root`; absolute paths and `..` above `root` are refused here,
/// links when the file is opened.
fn join_checked(root: &Path, from: &Path, rel: &str, what: &str) -> Result<(PathBuf, PathBuf), String> {
    let rel_path = Path::new(rel);
    if rel_path.is_absolute() || rel.starts_with('/') || rel.starts_with('\\') || rel_path.has_root() {
        return Err(format!("{what} is an absolute path; {LIFT}"));
    }
    // `from` is `root` or a folder inside it (an MTL file's folder).
    let mut inner = from
        .strip_prefix(root)
        .map_err(|_| format!("{what}: {} is not inside the asset's folder; {LIFT}", from.display()))?
        .to_path_buf();
    let mut depth = inner.components().count() as i64;
    let mut joined = from.to_path_buf();
    for c in rel_path.components() {
        match c {
            Component::Normal(p) => {
                depth += 1;
                joined.push(p);
                inner.push(p);
            }
            Component::ParentDir => {
                depth -= 1;
                if depth < 0 {
                    return Err(format!("{what} leaves the asset's folder; {LIFT}"));
                }
                joined.push("..");
                inner.push("..");
            }
            Component::CurDir => {}
            _ => return Err(format!("{what} is not a relative path; {LIFT}")),
        }
    }
    Ok((joined, inner))
}

/// Resolves `rel` (as written in an asset file, relative to the folder `from`,
/// which is `root` or inside it) without opening it; the containment of links
/// is only checked by [`open_inside`], which is what loaders call.
pub fn resolve_inside(root: &Path, from: &Path, rel: &str, what: &str, allow_outside: bool) -> Result<PathBuf, String> {
    if allow_outside {
        return Ok(from.join(rel));
    }
    join_checked(root, from, rel, what).map(|(joined, _)| joined)
}

/// Opens `rel` (as [`resolve_inside`]) for reading, kept inside `root` unless
/// `allow_outside`: no absolute paths, no `..` above `root`, no symbolic link
/// out of it, and only a regular file. `what` names the path in messages
/// (e.g. "URI 'a%20b.png'"). Messages never contain the file's bytes.
pub fn open_inside(root: &Path, from: &Path, rel: &str, what: &str, allow_outside: bool) -> Result<Opened, OpenError> {
    let missing = |path: &Path| OpenError::Missing(format!("{what}: {} not found", path.display()));
    if allow_outside {
        let path = from.join(rel);
        if std::fs::symlink_metadata(&path).is_err_and(|e| e.kind() == std::io::ErrorKind::NotFound) {
            return Err(missing(&path));
        }
        let file = crate::input_file::open_regular(&path)
            .map_err(|e| OpenError::Refused(format!("{what}: {}", crate::input_file::describe(&path, &e))))?;
        return Ok(Opened { path, file });
    }
    let (joined, inner) = join_checked(root, from, rel, what).map_err(OpenError::Refused)?;
    let dir = Dir::open_ambient_dir(root, cap_std::ambient_authority())
        .map_err(|e| OpenError::Refused(format!("{what}: cannot open the asset's folder {}: {e}", root.display())))?;
    let mut options = OpenOptions::new();
    // O_NONBLOCK: opening a FIFO would otherwise wait for a writer forever.
    options.read(true).custom_flags(libc::O_NONBLOCK);
    let file = match dir.open_with(&inner, &options) {
        Ok(f) => f.into_std(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(missing(&joined)),
        Err(e) if e.kind() == std::io::ErrorKind::PermissionDenied && e.to_string().contains("outside") => {
            return Err(OpenError::Refused(format!(
                "{what} resolves outside the asset's folder (through a link); {LIFT}"
            )));
        }
        Err(e) => return Err(OpenError::Refused(format!("{what}: cannot open {}: {e}", joined.display()))),
    };
    crate::input_file::check_regular(&file)
        .map_err(|e| OpenError::Refused(format!("{what}: {}", crate::input_file::describe(&joined, &e))))?;
    Ok(Opened { path: joined, file })
}
