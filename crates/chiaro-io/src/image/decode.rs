//! PNG, JPEG, WebP and KTX2 (Basis Universal) decoding to RGBA8.

use std::io::Cursor;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use png::{BitDepth, ColorType, Transformations};
use zune_jpeg::JpegDecoder;
use zune_jpeg::zune_core::bytestream::ZCursor;
use zune_jpeg::zune_core::colorspace::ColorSpace;
use zune_jpeg::zune_core::options::DecoderOptions;

use super::{ImageError, Rgba8Image, check_size, expected_len};
use crate::memory_budget::MemoryBudget;

const PNG_MAGIC: &[u8] = b"\x89PNG\r\n\x1a\n";
const JPEG_MAGIC: &[u8] = &[0xFF, 0xD8, 0xFF];

/// The KTX 2.0 file identifier («KTX 20»\r\n\x1a\n).
const KTX2_MAGIC: &[u8] = &[0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32, 0x30, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A];

/// A RIFF container whose form type is WEBP (bytes 8..12).
fn is_webp(bytes: &[u8]) -> bool {
    bytes.len() >= 12 && &bytes[..4] == b"RIFF" && &bytes[8..12] == b"WEBP"
}

/// Reads a PNG or JPEG file (recognised by its first bytes, whatever its
/// extension) as RGBA8. The size in the header is checked before the pixels
/// are allocated: a side of 0 or over [`super::MAX_SIDE`], or more than
/// [`super::MAX_PIXELS`] pixels, is refused. PNG gamma and colour-profile
/// chunks are ignored: the stored values are returned as they are.
pub fn read_image(path: &Path) -> Result<Rgba8Image, ImageError> {
    let bytes = crate::input_file::read_regular(path, crate::input_file::MAX_INPUT_BYTES)
        .map_err(|cause| ImageError::Io { path: path.to_path_buf(), action: "read", cause })?;
    decode(&bytes, path, None)
}

/// Decodes a PNG or JPEG held in memory (e.g. embedded in a glTF file);
/// `name` stands for the file in error messages. Otherwise as [`read_image`].
pub fn decode_image(bytes: &[u8], name: &str) -> Result<Rgba8Image, ImageError> {
    decode(bytes, Path::new(name), None)
}

/// Bytes a decoded image takes as a texture: the RGBA8 decode plus the
/// linear f32 RGBA mip chain (4/3 of the base level).
pub fn texture_bytes(width: u32, height: u32) -> u64 {
    u64::from(width) * u64::from(height) * (4 + 16 * 4 / 3)
}

/// [`decode_image`] that charges the texture the image becomes
/// ([`texture_bytes`]) to `budget` once the header gives its size, before
/// the pixels are allocated.
pub fn decode_image_within(bytes: &[u8], name: &str, budget: &MemoryBudget) -> Result<Rgba8Image, ImageError> {
    decode(bytes, Path::new(name), Some(budget))
}

/// The size check, and the budget's charge when there is one.
fn check_size_within(path: &Path, width: u32, height: u32, budget: Option<&MemoryBudget>) -> Result<(), ImageError> {
    check_size(path, width, height)?;
    if let Some(b) = budget {
        b.charge(&format!("a {width}x{height} texture"), texture_bytes(width, height))
            .map_err(|m| ImageError::invalid(path, m))?;
    }
    Ok(())
}

fn decode(bytes: &[u8], path: &Path, budget: Option<&MemoryBudget>) -> Result<Rgba8Image, ImageError> {
    let (format, result) = if bytes.starts_with(PNG_MAGIC) {
        ("PNG", catch_unwind(AssertUnwindSafe(|| decode_png(bytes, path, budget))))
    } else if bytes.starts_with(JPEG_MAGIC) {
        ("JPEG", catch_unwind(AssertUnwindSafe(|| decode_jpeg(bytes, path, budget))))
    } else if is_webp(bytes) {
        ("WebP", catch_unwind(AssertUnwindSafe(|| decode_webp(bytes, path, budget))))
    } else if bytes.starts_with(KTX2_MAGIC) {
        ("KTX2", catch_unwind(AssertUnwindSafe(|| decode_ktx2(bytes, path, budget))))
    } else {
        let why = if bytes.is_empty() {
            "the file is empty"
        } else {
            "it starts with none of the PNG, JPEG, WebP and KTX2 signatures"
        };
        return Err(ImageError::UnknownFormat { path: path.to_path_buf(), why: why.into() });
    };
    // The decoders are not expected to panic; should one do so on a strange
    // file, that is still an error about the file, not a crash.
    result.unwrap_or_else(|_| {
        crate::panic_guard::note_caught();
        Err(decode_error(path, format, "the decoder failed (panicked)"))
    })
}

fn decode_error(path: &Path, format: &'static str, message: impl ToString) -> ImageError {
    ImageError::Decode { path: path.to_path_buf(), format, message: message.to_string() }
}

/// 16-bit to 8-bit, rounded to nearest.
fn u16_to_u8(v: u16) -> u8 {
    ((u32::from(v) * 255 + 32767) / 65535) as u8
}

fn decode_png(bytes: &[u8], path: &Path, budget: Option<&MemoryBudget>) -> Result<Rgba8Image, ImageError> {
    let err = |e: png::DecodingError| {
        let message = match e {
            png::DecodingError::IoError(ref io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
                "the file is truncated".to_string()
            }
            e => e.to_string(),
        };
        decode_error(path, "PNG", message)
    };
    let mut decoder = png::Decoder::new(Cursor::new(bytes));
    // EXPAND: palette to RGB(A), tRNS to alpha, 1/2/4-bit to 8-bit; 16-bit
    // samples stay 16-bit and are rounded below (STRIP_16 would truncate).
    decoder.set_transformations(Transformations::EXPAND);
    let (width, height) = {
        let info = decoder.read_header_info().map_err(err)?;
        (info.width, info.height)
    };
    check_size_within(path, width, height, budget)?;

    let mut reader = decoder.read_info().map_err(err)?;
    let size =
        reader.output_buffer_size().ok_or_else(|| decode_error(path, "PNG", "the image does not fit in memory"))?;
    let mut buf = vec![0u8; size];
    let frame = reader.next_frame(&mut buf).map_err(err)?;
    // Read on to IEND, so that a file cut after its image data is refused
    // too.
    reader.finish().map_err(err)?;
    let (color, depth) = (frame.color_type, frame.bit_depth);
    let line = frame.line_size;

    let channels = match color {
        ColorType::Grayscale => 1,
        ColorType::GrayscaleAlpha => 2,
        ColorType::Rgb => 3,
        ColorType::Rgba => 4,
        ColorType::Indexed => {
            return Err(decode_error(path, "PNG", "palette was not expanded"));
        }
    };
    let bytes_per_sample = match depth {
        BitDepth::Eight => 1,
        BitDepth::Sixteen => 2,
        d => {
            return Err(decode_error(path, "PNG", format!("unexpected bit depth {d:?}")));
        }
    };

    let mut pixels = vec![0u8; expected_len(path, width, height, 4)?];
    let w = width as usize;
    for (y, out_row) in pixels.chunks_exact_mut(w * 4).enumerate() {
        let row = &buf[y * line..y * line + w * channels * bytes_per_sample];
        for (x, out) in out_row.chunks_exact_mut(4).enumerate() {
            let mut s = [0u8; 4];
            for (c, v) in s.iter_mut().take(channels).enumerate() {
                let i = (x * channels + c) * bytes_per_sample;
                *v = if bytes_per_sample == 2 { u16_to_u8(u16::from_be_bytes([row[i], row[i + 1]])) } else { row[i] };
            }
            let rgba = match channels {
                1 => [s[0], s[0], s[0], 255],
                2 => [s[0], s[0], s[0], s[1]],
                3 => [s[0], s[1], s[2], 255],
                _ => s,
            };
            out.copy_from_slice(&rgba);
        }
    }
    Ok(Rgba8Image { width, height, pixels })
}

/// WebP (lossy or lossless, still images; EXT_texture_webp) with image-webp,
/// the size checked and charged from its header before the pixels exist.
fn decode_webp(bytes: &[u8], path: &Path, budget: Option<&MemoryBudget>) -> Result<Rgba8Image, ImageError> {
    let err = |e: image_webp::DecodingError| decode_error(path, "WebP", e);
    let mut decoder = image_webp::WebPDecoder::new(Cursor::new(bytes)).map_err(err)?;
    if decoder.is_animated() {
        return Err(decode_error(path, "WebP", "an animated WebP is not a texture"));
    }
    let (width, height) = decoder.dimensions();
    check_size_within(path, width, height, budget)?;
    let size =
        decoder.output_buffer_size().ok_or_else(|| decode_error(path, "WebP", "the image does not fit in memory"))?;
    let mut buf = vec![0u8; size];
    decoder.read_image(&mut buf).map_err(err)?;
    let pixels =
        if decoder.has_alpha() { buf } else { buf.chunks_exact(3).flat_map(|c| [c[0], c[1], c[2], 255]).collect() };
    if pixels.len() != expected_len(path, width, height, 4)? {
        return Err(decode_error(path, "WebP", "the decoded size does not match the header"));
    }
    Ok(Rgba8Image { width, height, pixels })
}

/// KTX2 with Basis Universal (ETC1S or UASTC; KHR_texture_basisu), level 0
/// transcoded to RGBA8 by the pure-Rust `basisu` transcoder. The size comes
/// from the header and is checked and charged before transcoding. Rows are
/// top row first, as glTF requires of KTX2 images (KTXorientation "rd").
fn decode_ktx2(bytes: &[u8], path: &Path, budget: Option<&MemoryBudget>) -> Result<Rgba8Image, ImageError> {
    let err =
        |e: basisu::Error| decode_error(path, "KTX2", format!("not a Basis Universal texture Chiaro can read ({e:?})"));
    let t = basisu::Transcoder::new(bytes).map_err(err)?;
    if t.is_video() || t.face_count() != 1 || t.layer_count() > 1 {
        return Err(decode_error(path, "KTX2", "a video, cube map or array texture is not a 2D texture"));
    }
    let (width, height) = t.base_dimensions();
    check_size_within(path, width, height, budget)?;
    let pixels = t.transcode(0, basisu::TargetFormat::Rgba32, basisu::DecodeFlags::NONE).map_err(err)?;
    if pixels.len() != expected_len(path, width, height, 4)? {
        return Err(decode_error(path, "KTX2", "the transcoded size does not match the header"));
    }
    Ok(Rgba8Image { width, height, pixels })
}

fn decode_jpeg(bytes: &[u8], path: &Path, budget: Option<&MemoryBudget>) -> Result<Rgba8Image, ImageError> {
    let err = |e: zune_jpeg::errors::DecodeErrors| {
        let message = match e {
            // Reading past the end of the data.
            zune_jpeg::errors::DecodeErrors::IoErrors(io) => {
                format!("the file is truncated ({})", format!("{io:?}").trim())
            }
            e => e.to_string().trim().to_string(),
        };
        decode_error(path, "JPEG", message)
    };
    // Let the decoder accept any size JPEG can express, so that the size
    // check below gives the message.
    let options = DecoderOptions::default()
        .set_max_width(usize::from(u16::MAX))
        .set_max_height(usize::from(u16::MAX))
        .jpeg_set_out_colorspace(ColorSpace::RGBA);
    let mut decoder = JpegDecoder::new_with_options(ZCursor::new(bytes), options);
    decoder.decode_headers().map_err(err)?;
    let info = decoder.info().ok_or_else(|| decode_error(path, "JPEG", "no frame header"))?;
    let (width, height) = (u32::from(info.width), u32::from(info.height));
    check_size_within(path, width, height, budget)?;
    // zune-jpeg fills in missing data rather than failing; a complete file
    // ends with an EOI marker after its scans.
    check_jpeg_complete(bytes).map_err(|m| decode_error(path, "JPEG", m))?;

    let want = expected_len(path, width, height, 4)?;
    if decoder.output_buffer_size() != Some(want) {
        return Err(decode_error(path, "JPEG", "unexpected output size"));
    }
    let mut pixels = vec![0u8; want];
    decoder.decode_into(&mut pixels).map_err(err)?;
    Ok(Rgba8Image { width, height, pixels })
}

/// Walks the JPEG's segments from SOI to EOI, skipping over entropy-coded
/// scan data, and says what is wrong if the walk runs out of bytes first.
fn check_jpeg_complete(bytes: &[u8]) -> Result<(), String> {
    const TRUNCATED: &str = "the file is truncated (it ends before the end-of-image marker)";
    let mut i = 2; // after SOI
    let mut scans = 0;
    loop {
        // Find the next marker: 0xFF followed by a marker code (fill bytes
        // 0xFF may repeat).
        if i >= bytes.len() {
            return Err(TRUNCATED.into());
        }
        if bytes[i] != 0xFF {
            return Err(format!("expected a marker at byte {i}, found 0x{:02x}", bytes[i]));
        }
        while i < bytes.len() && bytes[i] == 0xFF {
            i += 1;
        }
        let Some(&marker) = bytes.get(i) else {
            return Err(TRUNCATED.into());
        };
        i += 1;
        match marker {
            0xD9 => {
                return if scans > 0 { Ok(()) } else { Err("the file has no image data".into()) };
            }
            0x01 | 0xD0..=0xD7 => continue, // markers without a length
            _ => {}
        }
        let len = match bytes.get(i..i + 2) {
            Some(b) => usize::from(u16::from_be_bytes([b[0], b[1]])),
            None => return Err(TRUNCATED.into()),
        };
        if len < 2 {
            return Err(format!("segment 0x{marker:02x} at byte {i} has length {len}"));
        }
        i += len;
        if i > bytes.len() {
            return Err(TRUNCATED.into());
        }
        if marker == 0xDA {
            // Start of scan: entropy-coded data until a marker other than a
            // stuffed 0xFF00 or a restart marker.
            scans += 1;
            loop {
                match bytes.get(i..i + 2) {
                    None => return Err(TRUNCATED.into()),
                    Some([0xFF, next]) if *next == 0x00 || (0xD0..=0xD7).contains(next) => i += 2,
                    Some([0xFF, 0xFF]) => i += 1,
                    Some([0xFF, _]) => break,
                    Some(_) => i += 1,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sixteen_bit_rounding() {
        assert_eq!(u16_to_u8(0), 0);
        assert_eq!(u16_to_u8(65535), 255);
        assert_eq!(u16_to_u8(0x8080), 128);
        assert_eq!(u16_to_u8(128), 0); // 0.498 -> 0
        assert_eq!(u16_to_u8(129), 1); // 0.502 -> 1
        for v in [1u16, 1000, 30000, 40000, 65000] {
            let exact = f64::from(v) * 255.0 / 65535.0;
            assert_eq!(u16_to_u8(v), exact.round() as u8, "{v}");
        }
    }

    #[test]
    fn unknown_format_never_quotes_the_bytes() {
        let e = decode_image(b"GIF89a....", "x.gif").unwrap_err();
        let m = e.to_string();
        assert!(m.starts_with("x.gif: not a PNG or JPEG"), "{m}");
        assert!(!m.contains("47 49") && !m.contains("GIF"), "{m}");
        let e = decode_image(b"", "empty.png").unwrap_err();
        assert!(e.to_string().contains("empty"), "{e}");
    }

    #[test]
    fn jpeg_walk_rejects_garbage() {
        assert!(check_jpeg_complete(&[0xFF, 0xD8]).is_err());
        assert!(check_jpeg_complete(&[0xFF, 0xD8, 0xFF, 0xD9]).is_err()); // no scan
        assert!(check_jpeg_complete(&[0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x00]).is_err());
        assert!(check_jpeg_complete(&[0xFF, 0xD8, 0xFF, 0xE0, 0xFF, 0xFF]).is_err());
    }
}
