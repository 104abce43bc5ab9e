//! Buffer and image bytes for a glTF file: the .glb blob, data URIs and files
//! beside the asset, with paths kept inside the asset's folder and every size
//! checked before anything is allocated.

use std::path::{Path, PathBuf};

use base64::Engine;

use super::{AssetError, LoadOptions};

/// Largest single buffer, image or asset file read (1 GiB).
pub const MAX_BYTES: u64 = crate::input_file::MAX_INPUT_BYTES;

/// Decodes `%XX` escapes of a URI (glTF URIs are RFC 3986 references).
fn percent_decode(uri: &str) -> Result<String, String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3).and_then(|h| std::str::from_utf8(h).ok());
            let value =
                hex.and_then(|h| u8::from_str_radix(h, 16).ok()).ok_or_else(|| format!("bad escape in URI '{uri}'"))?;
            out.push(value);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("URI '{uri}' is not UTF-8 after decoding"))
}

/// The URI as a file path, with absolute paths (`C:`) and schemes other
/// than files refused unless allowed.
fn uri_path(uri: &str, options: &LoadOptions) -> Result<String, String> {
    let decoded = percent_decode(uri)?;
    if let Some(colon) = decoded.find(':') {
        let scheme = &decoded[..colon];
        if !scheme.is_empty() && scheme.chars().all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c)) {
            if scheme.len() == 1 && !options.allow_outside_paths {
                return Err(format!("URI '{uri}' is an absolute path"));
            }
            if scheme.len() > 1 {
                return Err(format!("URI '{uri}': only relative file paths and data: URIs are supported"));
            }
        }
    }
    Ok(decoded)
}

/// Resolves a relative URI against the asset's folder without opening it.
/// Without `allow_outside_paths`, absolute paths, other schemes and `..` that
/// leave the folder are refused; links are checked by [`read_uri`].
pub fn resolve_uri(base: &Path, uri: &str, options: &LoadOptions) -> Result<PathBuf, String> {
    let decoded = uri_path(uri, options)?;
    crate::paths::resolve_inside(base, base, &decoded, &format!("URI '{uri}'"), options.allow_outside_paths)
}

/// Reads the file a relative URI names, kept inside the asset's folder
/// (symbolic links included) unless allowed; a regular file only.
pub fn read_uri(base: &Path, uri: &str, options: &LoadOptions) -> Result<Vec<u8>, String> {
    let decoded = uri_path(uri, options)?;
    crate::paths::open_inside(base, base, &decoded, &format!("URI '{uri}'"), options.allow_outside_paths)?
        .read(MAX_BYTES)
}

/// Decodes a `data:` URI's payload (base64 or percent-encoded).
pub fn data_uri(uri: &str) -> Option<Result<Vec<u8>, String>> {
    let rest = uri.strip_prefix("data:")?;
    let Some((header, payload)) = rest.split_once(',') else {
        return Some(Err("data: URI without a ',' before its payload".into()));
    };
    if payload.len() as u64 / 4 * 3 > MAX_BYTES {
        return Some(Err(format!("data: URI payload is {} bytes; the limit is {MAX_BYTES}", payload.len())));
    }
    Some(if header.ends_with(";base64") {
        base64::engine::general_purpose::STANDARD
            .decode(payload.trim_end())
            .map_err(|e| format!("data: URI is not valid base64: {e}"))
    } else {
        percent_decode(payload).map(String::into_bytes)
    })
}

/// Loads every buffer: the blob for the GLB chunk, else its URI. Each must be
/// at least its declared `byteLength`. A meshopt placeholder buffer is not
/// read: it starts as zeros and receives the decoded compressed views.
pub fn load_buffers(
    doc: &gltf::Document,
    blob: Option<&[u8]>,
    base: &Path,
    options: &LoadOptions,
    file: &Path,
    budget: &crate::memory_budget::MemoryBudget,
) -> Result<Vec<Vec<u8>>, AssetError> {
    let mut out = Vec::new();
    for buffer in doc.buffers() {
        let declared = buffer.length() as u64;
        let err = |m: String| AssetError::new(file, format!("buffers[{}]: {m}", buffer.index()));
        if declared > MAX_BYTES {
            return Err(err(format!("byteLength {declared} exceeds the limit of {MAX_BYTES} bytes")));
        }
        budget.charge(&format!("buffers[{}] ({declared} bytes)", buffer.index()), declared).map_err(err)?;
        let bytes = match buffer.source() {
            _ if super::meshopt::is_placeholder(doc, &buffer, blob.is_some()) => vec![0; declared as usize],
            gltf::buffer::Source::Bin => match blob {
                Some(b) => b.to_vec(),
                None => return Err(err("refers to the GLB binary chunk, but the file has none".into())),
            },
            gltf::buffer::Source::Uri(uri) => match data_uri(uri) {
                Some(r) => r.map_err(err)?,
                None => read_uri(base, uri, options).map_err(err)?,
            },
        };
        if (bytes.len() as u64) < declared {
            return Err(err(format!("byteLength is {declared} but only {} bytes are there (truncated?)", bytes.len())));
        }
        out.push(bytes);
    }
    super::meshopt::decompress_views(doc, &mut out, budget).map_err(|e| AssetError::new(file, e))?;
    Ok(out)
}

/// The bytes of a buffer view, range-checked.
pub fn view_bytes<'b>(view: &gltf::buffer::View, buffers: &'b [Vec<u8>]) -> Result<&'b [u8], String> {
    let buffer = buffers.get(view.buffer().index()).ok_or("buffer view refers to a missing buffer")?;
    let end = view.offset().checked_add(view.length()).ok_or("buffer view range overflows")?;
    if end > buffer.len() {
        return Err(format!(
            "bufferViews[{}] spans bytes {}..{end} but buffer {} has {} bytes",
            view.index(),
            view.offset(),
            view.buffer().index(),
            buffer.len()
        ));
    }
    Ok(&buffer[view.offset()..end])
}
