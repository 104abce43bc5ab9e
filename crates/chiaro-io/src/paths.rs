//! Keeping the files an asset names inside the asset's folder.

use std::path::{Component, Path, PathBuf};

/// Why a refused path was refused, and how to lift it.
const LIFT: &str = "only paths inside the asset's folder are allowed (--allow-outside-paths lifts this)";

/// Resolves `rel` (as written in an asset file, relative to the folder `from`,
/// which is `root` or inside it) and keeps it inside `root` unless
/// `allow_outside`: no absolute paths, no `..` above `root`, no symbolic link
/// out of it. `what` names the path in messages (e.g. "URI 'a%20b.png'").
pub fn resolve_inside(root: &Path, from: &Path, rel: &str, what: &str, allow_outside: bool) -> Result<PathBuf, String> {
    let rel_path = Path::new(rel);
    if allow_outside {
        return Ok(from.join(rel_path));
    }
    if rel_path.is_absolute() || rel.starts_with('/') || rel.starts_with('\\') || rel_path.has_root() {
        return Err(format!("{what} is an absolute path; {LIFT}"));
    }
    let mut depth = from.strip_prefix(root).map_or(0, |sub| sub.components().count() as i64);
    let mut joined = from.to_path_buf();
    for c in rel_path.components() {
        match c {
            Component::Normal(p) => {
                depth += 1;
                joined.push(p);
            }
            Component::ParentDir => {
                depth -= 1;
                if depth < 0 {
                    return Err(format!("{what} leaves the asset's folder; {LIFT}"));
                }
                joined.push("..");
            }
            Component::CurDir => {}
            _ => return Err(format!("{what} is not a relative path; {LIFT}")),
        }
    }
    if let (Ok(b), Ok(t)) = (root.canonicalize(), joined.canonicalize())
        && !t.starts_with(&b)
    {
        return Err(format!("{what} resolves outside the asset's folder (through a link); {LIFT}"));
    }
    Ok(joined)
}
