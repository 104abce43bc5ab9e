//! 8-bit PNG writers.

use std::io;
use std::path::Path;

use png::{BitDepth, ColorType};

use super::{ImageError, check_len, write_atomic, write_error};

/// Writes `width * height * 4` bytes of RGBA (row 0 at the top) as a PNG.
pub fn write_png_rgba8(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), ImageError> {
    write_png(path, width, height, rgba, ColorType::Rgba, 4)
}

/// Writes `width * height * 3` bytes of RGB (row 0 at the top) as a PNG.
pub fn write_png_rgb8(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), ImageError> {
    write_png(path, width, height, rgb, ColorType::Rgb, 3)
}

/// Writes `width * height` bytes of gray (row 0 at the top) as a PNG.
pub fn write_png_gray8(path: &Path, width: u32, height: u32, gray: &[u8]) -> Result<(), ImageError> {
    write_png(path, width, height, gray, ColorType::Grayscale, 1)
}

fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    data: &[u8],
    color: ColorType,
    channels: usize,
) -> Result<(), ImageError> {
    check_len(path, width, height, channels, data.len())?;
    write_atomic(path, |w| {
        let mut encoder = png::Encoder::new(w, width, height);
        // Fast deflate: a 1080p frame's encode otherwise rivals its render time.
        encoder.set_compression(png::Compression::Fast);
        encoder.set_color(color);
        encoder.set_depth(BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(to_io)?;
        writer.write_image_data(data).map_err(to_io)?;
        writer.finish().map_err(to_io)
    })
    .map_err(|e| write_error(path, e))
}

fn to_io(e: png::EncodingError) -> io::Error {
    match e {
        png::EncodingError::IoError(e) => e,
        e => io::Error::other(format!("PNG encoder: {e}")),
    }
}
