//! Radiance RGBE (`.hdr`) images: header checks, flat and run-length
//! encoded scanlines, into a linear equirectangular image.

use std::path::Path;

use chiaro::environment::Equirect;
use glam::Vec3;

use crate::memory_budget::MemoryBudget;

/// What is wrong with an `.hdr` file; the message names the file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}: {message}")]
pub struct HdrError {
    pub file: String,
    pub message: String,
}

/// Largest side accepted (equirect maps of 16k x 8k are the practical top).
pub const MAX_SIDE: usize = 16384;
/// Largest pixel count accepted, as for other images (a 16k x 4k map; 800 MiB as f32 RGB).
pub const MAX_PIXELS: usize = 1 << 26;

/// Reads an `.hdr` file with the default memory budget.
pub fn read_hdr(path: &Path) -> Result<Equirect, HdrError> {
    read_hdr_within(path, &MemoryBudget::default())
}

/// Reads an `.hdr` file, charging its decoded size to `budget` before decoding.
pub fn read_hdr_within(path: &Path, budget: &MemoryBudget) -> Result<Equirect, HdrError> {
    let file = path.display().to_string();
    let bytes = crate::input_file::read_regular(path, crate::input_file::MAX_INPUT_BYTES)
        .map_err(|e| HdrError { file: file.clone(), message: format!("cannot read: {e}") })?;
    decode_hdr_within(&bytes, &file, budget)
}

/// Bytes a decoded `width` x `height` environment takes: f32 RGB texels, the
/// RGBE scanline, and the at-most-512-wide copy and prefiltered levels
/// `Environment::from_equirect` makes from it (under 4 MiB whatever the size).
pub fn environment_bytes(width: usize, height: usize) -> u64 {
    (width as u64 * height as u64) * 12 + width as u64 * 4 + (4 << 20)
}

/// [`decode_hdr`], charging the decoded size to `budget` once the header is
/// read and before any pixel memory is reserved; errors name `file`.
pub fn decode_hdr_within(bytes: &[u8], file: &str, budget: &MemoryBudget) -> Result<Equirect, HdrError> {
    let error = |message: String| HdrError { file: file.to_string(), message };
    let header = read_header(bytes).map_err(error)?;
    let (width, height) = (header.width, header.height);
    budget.charge(&format!("the {width}x{height} environment map"), environment_bytes(width, height)).map_err(error)?;
    decode_pixels(&bytes[header.data..], width, height).map_err(error)
}

fn rgbe(p: [u8; 4]) -> Vec3 {
    if p[3] == 0 {
        return Vec3::ZERO;
    }
    let f = 2f32.powi(p[3] as i32 - 136);
    Vec3::new(p[0] as f32 * f, p[1] as f32 * f, p[2] as f32 * f)
}

/// Decodes an `.hdr` image held in memory (no budget: callers with one use
/// [`decode_hdr_within`]).
pub fn decode_hdr(bytes: &[u8]) -> Result<Equirect, String> {
    let header = read_header(bytes)?;
    decode_pixels(&bytes[header.data..], header.width, header.height)
}

/// The header's size, checked against the limits, and where the pixels start.
struct Header {
    width: usize,
    height: usize,
    data: usize,
}

fn read_header(bytes: &[u8]) -> Result<Header, String> {
    let mut pos = 0;
    let mut line = || -> Result<&[u8], String> {
        let rest = &bytes[pos..];
        let end = rest.iter().position(|&b| b == b'\n').ok_or("truncated header (no end of line)")?;
        pos += end + 1;
        Ok(&rest[..end])
    };
    let magic = line()?;
    if magic != b"#?RADIANCE" && magic != b"#?RGBE" {
        return Err("not a Radiance .hdr file (it must start with #?RADIANCE or #?RGBE)".into());
    }
    loop {
        let l = line()?;
        if l.is_empty() {
            break;
        }
        if let Some(format) = l.strip_prefix(b"FORMAT=")
            && format != b"32-bit_rle_rgbe"
        {
            return Err(format!("unsupported FORMAT={}; only 32-bit_rle_rgbe", String::from_utf8_lossy(format)));
        }
    }
    let res = String::from_utf8_lossy(line()?).into_owned();
    let parts: Vec<&str> = res.split_whitespace().collect();
    let (height, width) = match parts.as_slice() {
        ["-Y", h, "+X", w] => (h.parse::<usize>().ok(), w.parse::<usize>().ok()),
        _ => return Err(format!("unsupported resolution line '{res}'; expected '-Y H +X W'")),
    };
    let (Some(height), Some(width)) = (height, width) else {
        return Err(format!("bad resolution line '{res}'"));
    };
    if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
        return Err(format!("image is {width}x{height}; each side must be 1..={MAX_SIDE}"));
    }
    if width * height > MAX_PIXELS {
        return Err(format!("image is {width}x{height}; the limit is {MAX_PIXELS} pixels"));
    }
    Ok(Header { width, height, data: pos })
}

fn decode_pixels(data: &[u8], width: usize, height: usize) -> Result<Equirect, String> {
    // Even run-length data needs a 4-byte header and at least 2 bytes per 127
    // texels of each channel per scanline: refuse files too short for their
    // header's size before reserving memory for it.
    let least = height * (4 + 8 * width.div_ceil(127));
    if width >= 8 && data.len() < least.min(height * width * 4) {
        return Err(format!("truncated: {width}x{height} needs at least {least} bytes of pixel data"));
    }
    let mut texels = Vec::with_capacity(width * height);
    let mut at = 0;
    let mut scan = vec![[0u8; 4]; width];
    for y in 0..height {
        let truncated = || format!("truncated pixel data at scanline {y}");
        let head = data.get(at..at + 4).ok_or_else(truncated)?;
        if (8..0x8000).contains(&width) && head[0] == 2 && head[1] == 2 && head[2] & 0x80 == 0 {
            if ((head[2] as usize) << 8 | head[3] as usize) != width {
                return Err(format!("scanline {y}: run-length width does not match the image width"));
            }
            at += 4;
            for c in 0..4 {
                let mut x = 0;
                while x < width {
                    let count = *data.get(at).ok_or_else(truncated)? as usize;
                    at += 1;
                    if count > 128 {
                        let n = count - 128;
                        let v = *data.get(at).ok_or_else(truncated)?;
                        at += 1;
                        if x + n > width {
                            return Err(format!("scanline {y}: run overflows the line"));
                        }
                        for p in &mut scan[x..x + n] {
                            p[c] = v;
                        }
                        x += n;
                    } else {
                        if count == 0 || x + count > width {
                            return Err(format!("scanline {y}: bad run length"));
                        }
                        let src = data.get(at..at + count).ok_or_else(truncated)?;
                        for (p, &v) in scan[x..x + count].iter_mut().zip(src) {
                            p[c] = v;
                        }
                        at += count;
                        x += count;
                    }
                }
            }
        } else {
            for p in scan.iter_mut() {
                let px = data.get(at..at + 4).ok_or_else(truncated)?;
                *p = [px[0], px[1], px[2], px[3]];
                at += 4;
            }
        }
        texels.extend(scan.iter().map(|&p| rgbe(p)));
    }
    Ok(Equirect { width: width as u32, height: height as u32, texels })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(w: usize, h: usize, p: [u8; 4]) -> Vec<u8> {
        let mut b = format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n").into_bytes();
        for _ in 0..w * h {
            b.extend_from_slice(&p);
        }
        b
    }

    #[test]
    fn reads_flat_pixels() {
        let e = decode_hdr(&flat(4, 2, [128, 64, 0, 129])).unwrap();
        assert_eq!((e.width, e.height), (4, 2));
        // 128 × 2^(129-136) = 1.0, 64 × 2^-7 = 0.5.
        assert_eq!(e.texels[0], Vec3::new(1.0, 0.5, 0.0));
    }

    #[test]
    fn reads_run_length_scanlines() {
        let w = 16;
        let mut b = format!("#?RADIANCE\n\n-Y 1 +X {w}\n").into_bytes();
        b.extend_from_slice(&[2, 2, 0, w as u8]);
        for v in [128u8, 128, 128, 129] {
            b.extend_from_slice(&[128 + w as u8, v]);
        }
        let e = decode_hdr(&b).unwrap();
        assert!(e.texels.iter().all(|&t| t == Vec3::ONE));
    }

    #[test]
    fn refuses_bad_headers_and_truncation() {
        assert!(decode_hdr(b"P6\n1 1\n").unwrap_err().contains("not a Radiance"));
        assert!(decode_hdr(b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 1 +X 1\n").unwrap_err().contains("FORMAT"));
        assert!(decode_hdr(b"#?RADIANCE\n\n+Y 1 +X 1\n").unwrap_err().contains("resolution"));
        assert!(decode_hdr(b"#?RADIANCE\n\n-Y 99999 +X 99999\n").unwrap_err().contains("each side"));
        let mut t = flat(4, 4, [1, 1, 1, 128]);
        t.truncate(t.len() - 3);
        assert!(decode_hdr(&t).unwrap_err().contains("truncated"));
    }
}
