//! Image reading and writing.
//!
//! - [`read_image`] / [`decode_image`]: PNG (every colour type and bit depth)
//!   and JPEG (baseline and progressive, gray or colour), recognised by their
//!   first bytes, decoded to [`Rgba8Image`].
//! - [`write_atomic`]: every writer here writes a temporary file beside the
//!   target and renames it into place, so a failed write leaves nothing.
//! - [`write_png_rgba8`], [`write_png_rgb8`], [`write_png_gray8`],
//!   [`write_npy_f32`], [`write_npy_u32`], [`write_exr`]: plain writers.
//! - [`write_pass`]: a render pass (DESIGN.md section 4) as `.npy`, `.exr`
//!   or a `.png` view for people.

mod atomic;
mod decode;
mod exr;
mod npy;
mod pass;
mod png;

use std::io;
use std::path::{Path, PathBuf};

pub use self::atomic::write_atomic;
pub use self::decode::{decode_image, decode_image_within, read_image, texture_bytes};
pub use self::exr::{ExrChannel, ExrCompression, ExrSamples, write_exr, write_exr_with};
pub use self::npy::{write_npy_f32, write_npy_u32};
pub use self::pass::{Pass, PassData, PassKind, object_id_color, write_pass};
pub use self::png::{write_png_gray8, write_png_rgb8, write_png_rgba8};

/// The longest side an image read here may have, in pixels.
pub const MAX_SIDE: u32 = 16384;
/// The most pixels an image read here may have (2^26, e.g. 8192x8192).
pub const MAX_PIXELS: u64 = 1 << 26;

/// An 8-bit RGBA image; `pixels` holds `width * height * 4` bytes, row 0 at
/// the top, not premultiplied.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rgba8Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

impl Rgba8Image {
    /// The RGBA value at column `x`, row `y` (row 0 at the top).
    ///
    /// # Panics
    /// If `x` or `y` is outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        assert!(x < self.width && y < self.height, "pixel ({x}, {y}) outside the image");
        let i = (y as usize * self.width as usize + x as usize) * 4;
        [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2], self.pixels[i + 3]]
    }
}

/// What went wrong reading or writing an image. Every message names the file
/// (or, for [`decode_image`], the name it was given) and says what is wrong;
/// for [`ImageError::Io`] the message includes the io error.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The file could not be read or written.
    #[error("{}: cannot {action}: {cause}", path.display())]
    Io {
        path: PathBuf,
        /// "read", "write", ...
        action: &'static str,
        /// Kept in the message, not as `source()`, so an error chain printed
        /// with `{:#}` names it once.
        cause: io::Error,
    },
    /// Neither PNG nor JPEG. `why` never quotes the file's bytes: the file
    /// may be one that an asset was refused (or not meant) to read.
    #[error("{}: not a PNG or JPEG file ({why})", path.display())]
    UnknownFormat { path: PathBuf, why: String },
    /// The header says the image has no pixels.
    #[error("{}: image is {width}x{height}; an image needs at least one pixel", path.display())]
    Empty { path: PathBuf, width: u32, height: u32 },
    /// The header says the image is too large to read.
    #[error(
        "{}: image is {width}x{height}; the limit is {MAX_SIDE} pixels a side and {MAX_PIXELS} pixels in all",
        path.display()
    )]
    TooLarge { path: PathBuf, width: u32, height: u32 },
    /// The file is truncated, corrupt or uses something unsupported.
    #[error("{}: cannot decode {format}: {message}", path.display())]
    Decode { path: PathBuf, format: &'static str, message: String },
    /// The data handed to a writer does not fit what is asked of it (wrong
    /// length, wrong channel count, unsupported extension, ...).
    #[error("{}: {message}", path.display())]
    Invalid { path: PathBuf, message: String },
    /// The encoder refused the data.
    #[error("{}: cannot encode {format}: {message}", path.display())]
    Encode { path: PathBuf, format: &'static str, message: String },
}

impl ImageError {
    /// The file (or name) the error is about.
    pub fn path(&self) -> &Path {
        match self {
            ImageError::Io { path, .. }
            | ImageError::UnknownFormat { path, .. }
            | ImageError::Empty { path, .. }
            | ImageError::TooLarge { path, .. }
            | ImageError::Decode { path, .. }
            | ImageError::Invalid { path, .. }
            | ImageError::Encode { path, .. } => path,
        }
    }

    pub(crate) fn invalid(path: &Path, message: impl Into<String>) -> Self {
        ImageError::Invalid { path: path.to_path_buf(), message: message.into() }
    }
}

/// Refuses an image size before anything is allocated for it.
pub(crate) fn check_size(path: &Path, width: u32, height: u32) -> Result<(), ImageError> {
    if width == 0 || height == 0 {
        return Err(ImageError::Empty { path: path.to_path_buf(), width, height });
    }
    if width > MAX_SIDE || height > MAX_SIDE || u64::from(width) * u64::from(height) > MAX_PIXELS {
        return Err(ImageError::TooLarge { path: path.to_path_buf(), width, height });
    }
    Ok(())
}

/// `w * h * channels` as a length, or an error naming the file.
pub(crate) fn expected_len(path: &Path, width: u32, height: u32, channels: usize) -> Result<usize, ImageError> {
    (width as usize)
        .checked_mul(height as usize)
        .and_then(|n| n.checked_mul(channels))
        .ok_or_else(|| ImageError::invalid(path, format!("{width}x{height}x{channels} values do not fit in memory")))
}

/// Checks a writer's data length against `w * h * channels`.
pub(crate) fn check_len(
    path: &Path,
    width: u32,
    height: u32,
    channels: usize,
    actual: usize,
) -> Result<(), ImageError> {
    let want = expected_len(path, width, height, channels)?;
    if want != actual {
        return Err(ImageError::invalid(
            path,
            format!("{width}x{height} with {channels} channel(s) needs {want} values, but {actual} were given"),
        ));
    }
    if width == 0 || height == 0 {
        return Err(ImageError::invalid(path, format!("cannot write a {width}x{height} image")));
    }
    Ok(())
}

/// Wraps an io error from writing `path`.
pub(crate) fn write_error(path: &Path, source: io::Error) -> ImageError {
    ImageError::Io { path: path.to_path_buf(), action: "write", cause: source }
}
