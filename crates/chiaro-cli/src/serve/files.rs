//! The served folder: the only files a request can read, by relative path.

use std::path::{Component, Path, PathBuf};

use super::http_error::HttpError;

/// Image files a material slot can name (what the scene loader decodes).
pub const IMAGE_EXTENSIONS: [&str; 3] = ["png", "jpg", "jpeg"];

/// The file `relative` names inside `root` (a canonical folder): 403 for a path
/// that leaves it (`..`, absolute, a link out), 404 for one that is not a file.
pub fn resolve(root: &Path, relative: &str) -> Result<PathBuf, HttpError> {
    let refused = || HttpError::forbidden(format!("'{relative}': only files under the served folder can be read"));
    if relative.is_empty() || relative.contains('\0') || relative.contains('\\') || relative.contains(':') {
        return Err(refused());
    }
    let path = Path::new(relative);
    if !path.components().all(|c| matches!(c, Component::Normal(_) | Component::CurDir)) {
        return Err(refused());
    }
    let full = root.join(path);
    // Canonical form follows links, so a link pointing out of the folder is refused too.
    let canonical = full.canonicalize().map_err(|_| HttpError::not_found(format!("'{relative}': no such file")))?;
    if !canonical.starts_with(root) {
        return Err(refused());
    }
    if !canonical.is_file() {
        return Err(HttpError::not_found(format!("'{relative}': not a file")));
    }
    Ok(canonical)
}

/// An image file inside the folder, for a material slot.
pub fn resolve_image(root: &Path, relative: &str) -> Result<PathBuf, HttpError> {
    let full = resolve(root, relative)?;
    let ext = full.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    if !IMAGE_EXTENSIONS.contains(&ext.as_str()) {
        return Err(HttpError::bad_request(format!("'{relative}': a map must be a .png or .jpg image")));
    }
    Ok(full)
}

/// Image files under `root` (relative, '/'-separated, sorted), at most
/// `limit` of them and 4 folders deep, for the page's map choices.
pub fn list_images(root: &Path, limit: usize) -> Vec<String> {
    let mut found = Vec::new();
    let mut stack = vec![(root.to_path_buf(), 0)];
    while let Some((dir, depth)) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        for entry in entries.flatten() {
            let Ok(kind) = entry.file_type() else { continue };
            let path = entry.path();
            if kind.is_dir() && depth < 4 {
                stack.push((path, depth + 1));
            } else if kind.is_file() {
                let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
                if let (true, Ok(rel)) = (IMAGE_EXTENSIONS.contains(&ext.as_str()), path.strip_prefix(root)) {
                    let parts: Vec<_> =
                        rel.components().map(|c| c.as_os_str().to_string_lossy().into_owned()).collect();
                    found.push(parts.join("/"));
                }
            }
        }
    }
    found.sort();
    found.truncate(limit);
    found
}

/// `%XX` escapes of a URL path decoded; `None` for a bad escape or non-UTF-8.
pub fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// The Content-Type of a served file, by extension.
pub fn content_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("png") => "image/png",
        Some("jpg" | "jpeg") => "image/jpeg",
        Some("toml") => "text/plain; charset=utf-8",
        Some("json") => "application/json",
        _ => "application/octet-stream",
    }
}
