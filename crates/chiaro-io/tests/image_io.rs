//! Reading and writing images and render passes.

use std::fs;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use chiaro_io::image::{
    ExrChannel, ExrCompression, ImageError, Pass, PassData, PassKind, Rgba8Image, decode_image, read_image,
    write_atomic, write_exr, write_exr_with, write_npy_f32, write_npy_u32, write_pass, write_png_gray8, write_png_rgb8,
    write_png_rgba8,
};

/// A fresh, empty directory for one test.
fn test_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chiaro-io-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

fn data_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

/// Encodes a PNG in memory with the png crate.
fn encode_png(
    width: u32,
    height: u32,
    color: png::ColorType,
    depth: png::BitDepth,
    palette: Option<(&[u8], Option<&[u8]>)>,
    data: &[u8],
) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(color);
        enc.set_depth(depth);
        if let Some((plte, trns)) = palette {
            enc.set_palette(plte.to_vec());
            if let Some(t) = trns {
                enc.set_trns(t.to_vec());
            }
        }
        let mut w = enc.write_header().unwrap();
        w.write_image_data(data).unwrap();
        w.finish().unwrap();
    }
    out
}

// ---- PNG reading and writing -------------------------------------------

#[test]
fn png_rgba_and_rgb_round_trip() {
    let dir = test_dir("png-round-trip");
    let (w, h) = (5u32, 3u32);
    let rgba: Vec<u8> = (0..w * h * 4).map(|i| (i * 37 % 256) as u8).collect();
    let path = dir.join("rgba.png");
    write_png_rgba8(&path, w, h, &rgba).unwrap();
    let img = read_image(&path).unwrap();
    assert_eq!(img, Rgba8Image { width: w, height: h, pixels: rgba.clone() });

    let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i * 11 % 256) as u8).collect();
    let path = dir.join("rgb.png");
    write_png_rgb8(&path, w, h, &rgb).unwrap();
    let img = read_image(&path).unwrap();
    assert_eq!((img.width, img.height), (w, h));
    for (i, px) in img.pixels.chunks_exact(4).enumerate() {
        assert_eq!(px, [rgb[i * 3], rgb[i * 3 + 1], rgb[i * 3 + 2], 255]);
    }
    // Row 0 is the top: pixel (1, 2) is the 12th pixel.
    assert_eq!(img.pixel(1, 2)[..3], rgb[33..36]);

    let gray: Vec<u8> = (0..w * h).map(|i| (i * 17) as u8).collect();
    let path = dir.join("gray.png");
    write_png_gray8(&path, w, h, &gray).unwrap();
    let img = read_image(&path).unwrap();
    for (i, px) in img.pixels.chunks_exact(4).enumerate() {
        assert_eq!(px, [gray[i], gray[i], gray[i], 255]);
    }
    assert_eq!(entries(&dir), ["gray.png", "rgb.png", "rgba.png"]);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn png_writer_refuses_wrong_length_and_leaves_nothing() {
    let dir = test_dir("png-wrong-length");
    let path = dir.join("bad.png");
    let e = write_png_rgb8(&path, 4, 4, &[0; 47]).unwrap_err();
    let m = e.to_string();
    assert!(m.contains("bad.png") && m.contains("needs 48 values, but 47"), "{m}");
    let e = write_png_gray8(&path, 0, 4, &[]).unwrap_err();
    assert!(e.to_string().contains("0x4"), "{e}");
    assert!(entries(&dir).is_empty());
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn png_sixteen_bit_is_rounded() {
    use png::{BitDepth, ColorType};
    // RGB16: 0x8080 -> 128, 0x807F -> 128 (127.99), 0x7F80 -> 127 (127.0),
    // 65535 -> 255, 0 -> 0, 257 * 200 -> 200.
    let samples: [u16; 6] = [0x8080, 0x807F, 0x7F80, 65535, 0, 257 * 200];
    let bytes: Vec<u8> = samples.iter().flat_map(|s| s.to_be_bytes()).collect();
    let png = encode_png(2, 1, ColorType::Rgb, BitDepth::Sixteen, None, &bytes);
    let img = decode_image(&png, "rgb16.png").unwrap();
    assert_eq!(img.pixels, [128, 128, 127, 255, 255, 0, 200, 255]);

    // Gray+alpha 16-bit.
    let samples: [u16; 4] = [65535, 32767, 100, 65535];
    let bytes: Vec<u8> = samples.iter().flat_map(|s| s.to_be_bytes()).collect();
    let png = encode_png(2, 1, ColorType::GrayscaleAlpha, BitDepth::Sixteen, None, &bytes);
    let img = decode_image(&png, "ga16.png").unwrap();
    assert_eq!(img.pixels, [255, 255, 255, 127, 0, 0, 0, 255]);

    // RGBA 16-bit.
    let samples: [u16; 4] = [1000, 20000, 40000, 60000];
    let bytes: Vec<u8> = samples.iter().flat_map(|s| s.to_be_bytes()).collect();
    let png = encode_png(1, 1, ColorType::Rgba, BitDepth::Sixteen, None, &bytes);
    let img = decode_image(&png, "rgba16.png").unwrap();
    let want: Vec<u8> = samples.iter().map(|&s| (f64::from(s) * 255.0 / 65535.0).round() as u8).collect();
    assert_eq!(img.pixels, want);
}

#[test]
fn png_palette_and_low_bit_depths() {
    use png::{BitDepth, ColorType};
    let plte = [255, 0, 0, 0, 255, 0, 0, 0, 255, 10, 20, 30];
    // 8-bit palette with tRNS for the first two entries.
    let png = encode_png(4, 1, ColorType::Indexed, BitDepth::Eight, Some((&plte, Some(&[0, 128]))), &[0, 1, 2, 3]);
    let img = decode_image(&png, "pal8.png").unwrap();
    assert_eq!(img.pixels, [255, 0, 0, 0, 0, 255, 0, 128, 0, 0, 255, 255, 10, 20, 30, 255]);

    // 2-bit palette, no tRNS: indices 0, 1, 2, 3 packed in one byte,
    // the first in the high bits.
    let png = encode_png(4, 1, ColorType::Indexed, BitDepth::Two, Some((&plte, None)), &[0b0001_1011]);
    let img = decode_image(&png, "pal2.png").unwrap();
    assert_eq!(img.pixels, [255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 10, 20, 30, 255]);

    // 1-bit gray: 1 0 1 1 0 0 0 0 (one byte per row of 3 pixels).
    let png = encode_png(3, 2, ColorType::Grayscale, BitDepth::One, None, &[0b1010_0000, 0b0100_0000]);
    let img = decode_image(&png, "gray1.png").unwrap();
    let g: Vec<u8> = img.pixels.chunks_exact(4).map(|p| p[0]).collect();
    assert_eq!(g, [255, 0, 255, 0, 255, 0]);
    assert!(img.pixels.chunks_exact(4).all(|p| p[3] == 255 && p[0] == p[1] && p[1] == p[2]));

    // 4-bit gray: 0x0 -> 0, 0xF -> 255, 0x8 -> 136.
    let png = encode_png(3, 1, ColorType::Grayscale, BitDepth::Four, None, &[0x0F, 0x80]);
    let img = decode_image(&png, "gray4.png").unwrap();
    let g: Vec<u8> = img.pixels.chunks_exact(4).map(|p| p[0]).collect();
    assert_eq!(g, [0, 255, 136]);
}

/// CRC-32 (ISO-HDLC, as PNG uses), bit by bit.
fn crc32(data: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

fn chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let mut out = (data.len() as u32).to_be_bytes().to_vec();
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    let mut crc_input = kind.to_vec();
    crc_input.extend_from_slice(data);
    out.extend_from_slice(&crc32(&crc_input).to_be_bytes());
    out
}

/// A PNG with only a signature, an IHDR (8-bit RGBA) and an IEND.
fn header_only_png(width: u32, height: u32) -> Vec<u8> {
    let mut ihdr = width.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&height.to_be_bytes());
    ihdr.extend_from_slice(&[8, 6, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend(chunk(b"IHDR", &ihdr));
    png.extend(chunk(b"IEND", &[]));
    png
}

#[test]
fn crc32_matches_the_known_check_value() {
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    // The IEND chunk's CRC every PNG ends with.
    assert_eq!(crc32(b"IEND"), 0xAE42_6082);
}

#[test]
fn huge_png_is_refused_by_its_header() {
    let dir = test_dir("png-huge");
    let path = dir.join("huge.png");
    fs::write(&path, header_only_png(60000, 60000)).unwrap();
    let e = read_image(&path).unwrap_err();
    assert!(matches!(e, ImageError::TooLarge { width: 60000, height: 60000, .. }), "{e:?}");
    let m = e.to_string();
    assert!(m.contains("huge.png"), "{m}");
    assert!(m.contains("image is 60000x60000; the limit is 16384"), "{m}");

    // Too many pixels although each side is allowed.
    let e = decode_image(&header_only_png(10000, 10000), "many.png").unwrap_err();
    assert!(e.to_string().contains("image is 10000x10000"), "{e}");
    // One side too long.
    let e = decode_image(&header_only_png(16385, 1), "wide.png").unwrap_err();
    assert!(matches!(e, ImageError::TooLarge { .. }), "{e}");
    // Right at the limits is fine as far as the size goes (then it fails
    // for lack of image data, not for its size).
    let e = decode_image(&header_only_png(16384, 4096), "edge.png").unwrap_err();
    assert!(matches!(e, ImageError::Decode { .. }), "{e}");
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn truncated_and_corrupt_png_are_errors() {
    let rgba: Vec<u8> = (0..64 * 64 * 4).map(|i| (i * 7 % 251) as u8).collect();
    let png = encode_png(64, 64, png::ColorType::Rgba, png::BitDepth::Eight, None, &rgba);
    assert!(decode_image(&png, "ok.png").is_ok());
    for cut in [8, 12, 20, 33, 40, png.len() / 2, png.len() - 13, png.len() - 1] {
        match decode_image(&png[..cut], "cut.png") {
            Ok(_) => panic!("cut at {cut} of {} decoded", png.len()),
            Err(e) => assert!(e.to_string().starts_with("cut.png: "), "{e}"),
        }
    }
    let e = decode_image(&png[..png.len() / 2], "cut.png").unwrap_err();
    assert!(matches!(e, ImageError::Decode { .. }), "{e:?}");

    // A flipped byte inside the image data.
    let mut bad = png.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x55;
    assert!(decode_image(&bad, "flipped.png").is_err());

    // A zero width.
    let e = decode_image(&header_only_png(0, 5), "zero.png").unwrap_err();
    assert!(e.to_string().starts_with("zero.png: "), "{e}");
}

#[test]
fn missing_file_keeps_the_io_cause() {
    let e = read_image(Path::new("/nonexistent/dir/file.png")).unwrap_err();
    let m = e.to_string();
    assert!(m.starts_with("/nonexistent/dir/file.png: cannot read: "), "{m}");
    match &e {
        ImageError::Io { cause, .. } => assert_eq!(cause.kind(), std::io::ErrorKind::NotFound),
        other => panic!("{other:?}"),
    }
    // The cause is in the message once, not repeated by an error chain.
    assert!(std::error::Error::source(&e).is_none());
    assert_eq!(m.matches("No such file").count(), 1, "{m}");
}

// ---- JPEG ----------------------------------------------------------------

/// Checks the middle of each 16x16 quadrant of the test JPEGs.
fn check_quadrants(img: &Rgba8Image, want: [[u8; 3]; 4]) {
    assert_eq!((img.width, img.height), (32, 32));
    for (q, rgb) in want.iter().enumerate() {
        let (x, y) = (4 + 16 * (q as u32 % 2), 4 + 16 * (q as u32 / 2));
        for dy in 0..8 {
            for dx in 0..8 {
                let px = img.pixel(x + dx, y + dy);
                for c in 0..3 {
                    let d = (i32::from(px[c]) - i32::from(rgb[c])).abs();
                    assert!(d <= 12, "quadrant {q} at ({}, {}): {px:?} vs {rgb:?}", x + dx, y + dy);
                }
                assert_eq!(px[3], 255);
            }
        }
    }
}

const QUADRANTS: [[u8; 3]; 4] = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]];

#[test]
fn jpeg_baseline_progressive_and_gray_decode() {
    let img = read_image(&data_file("quadrants_baseline.jpg")).unwrap();
    check_quadrants(&img, QUADRANTS);
    let img = read_image(&data_file("quadrants_progressive.jpg")).unwrap();
    check_quadrants(&img, QUADRANTS);
    let img = read_image(&data_file("quadrants_gray.jpg")).unwrap();
    check_quadrants(&img, [[0; 3], [85; 3], [170; 3], [255; 3]]);
}

#[test]
fn format_comes_from_the_bytes_not_the_name() {
    let dir = test_dir("magic");
    let path = dir.join("actually_a_jpeg.png");
    fs::copy(data_file("quadrants_baseline.jpg"), &path).unwrap();
    check_quadrants(&read_image(&path).unwrap(), QUADRANTS);

    let path = dir.join("text.jpg");
    fs::write(&path, "hello").unwrap();
    let e = read_image(&path).unwrap_err();
    assert!(e.to_string().contains("not a PNG or JPEG file"), "{e}");
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn truncated_and_corrupt_jpeg_are_errors() {
    for name in ["quadrants_baseline.jpg", "quadrants_progressive.jpg", "quadrants_gray.jpg"] {
        let bytes = fs::read(data_file(name)).unwrap();
        for cut in [3, 4, 20, 100, bytes.len() / 2, bytes.len() - 10, bytes.len() - 2] {
            let e = decode_image(&bytes[..cut], name).unwrap_err();
            assert!(e.to_string().starts_with(name), "{e}");
        }
        // Garbage in place of the data: an error or some image, never a panic.
        let mut bad = bytes.clone();
        for b in bad.iter_mut().skip(bytes.len() / 3).step_by(7) {
            *b = b.wrapping_mul(31).wrapping_add(3);
        }
        let _ = decode_image(&bad, name);
    }
}

#[test]
fn huge_jpeg_is_refused_by_its_header() {
    // Patch the frame header (SOF) of the test JPEG to say 60000x60000.
    let mut bytes = fs::read(data_file("quadrants_baseline.jpg")).unwrap();
    let sof = bytes.windows(2).position(|w| w == [0xFF, 0xC0]).expect("baseline SOF0");
    bytes[sof + 5..sof + 9].copy_from_slice(&[0xEA, 0x60, 0xEA, 0x60]);
    let e = decode_image(&bytes, "huge.jpg").unwrap_err();
    assert!(e.to_string().contains("huge.jpg: image is 60000x60000; the limit"), "{e}");
}

// ---- NPY -----------------------------------------------------------------

/// Splits an .npy file into its header text and data, checking the framing.
fn parse_npy(bytes: &[u8]) -> (String, &[u8]) {
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    assert_eq!(&bytes[6..8], [1, 0]);
    let len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
    let start = 10 + len;
    assert_eq!(start % 64, 0, "data starts at {start}");
    let header = std::str::from_utf8(&bytes[10..start]).unwrap();
    assert!(header.ends_with('\n'));
    (header.trim_end().to_string(), &bytes[start..])
}

#[test]
fn npy_header_and_data() {
    let dir = test_dir("npy");
    let path = dir.join("a.npy");
    let data: Vec<f32> = (0..24).map(|i| i as f32 * 0.5 - 3.0).collect();
    write_npy_f32(&path, &[2, 3, 4], &data).unwrap();
    let bytes = fs::read(&path).unwrap();
    let (header, body) = parse_npy(&bytes);
    assert_eq!(header, "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4), }");
    let back: Vec<f32> = body.chunks_exact(4).map(|b| f32::from_le_bytes(b.try_into().unwrap())).collect();
    assert_eq!(back, data);

    let path = dir.join("b.npy");
    write_npy_u32(&path, &[5], &[1, 2, 3, 0xFFFF_FFFF, 7]).unwrap();
    let bytes = fs::read(&path).unwrap();
    let (header, body) = parse_npy(&bytes);
    assert_eq!(header, "{'descr': '<u4', 'fortran_order': False, 'shape': (5,), }");
    assert_eq!(&body[12..16], [0xFF; 4]);
    assert_eq!(body.len(), 20);

    let e = write_npy_u32(&dir.join("c.npy"), &[2, 2], &[1, 2, 3]).unwrap_err();
    assert!(e.to_string().contains("c.npy"), "{e}");
    assert_eq!(entries(&dir), ["a.npy", "b.npy"]);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn npy_pass_shapes() {
    let dir = test_dir("npy-pass");
    let depth = Pass {
        kind: PassKind::Depth,
        width: 3,
        height: 2,
        data: PassData::F32 { channels: 1, data: vec![1.0, 2.0, 3.0, 4.0, 5.0, f32::INFINITY] },
    };
    write_pass(&dir.join("depth.npy"), &depth).unwrap();
    let bytes = fs::read(dir.join("depth.npy")).unwrap();
    let (header, body) = parse_npy(&bytes);
    assert!(header.contains("'shape': (2, 3), }"), "{header}");
    assert_eq!(&body[20..24], f32::INFINITY.to_le_bytes());

    let uv =
        Pass { kind: PassKind::Uv, width: 3, height: 2, data: PassData::F32 { channels: 2, data: vec![0.25; 12] } };
    write_pass(&dir.join("uv.NPY"), &uv).unwrap();
    let bytes = fs::read(dir.join("uv.NPY")).unwrap();
    assert!(parse_npy(&bytes).0.contains("'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 2), }"));

    let ids = Pass {
        kind: PassKind::ObjectId,
        width: 2,
        height: 2,
        data: PassData::U32 { data: vec![0, 1, 2, 0xFFFF_FFFF] },
    };
    write_pass(&dir.join("id.npy"), &ids).unwrap();
    let bytes = fs::read(dir.join("id.npy")).unwrap();
    assert!(parse_npy(&bytes).0.contains("'descr': '<u4', 'fortran_order': False, 'shape': (2, 2), }"));
    fs::remove_dir_all(dir).unwrap();
}

// ---- EXR -----------------------------------------------------------------

type ExrImage = exr::prelude::Image<exr::prelude::Layer<exr::prelude::AnyChannels<exr::prelude::FlatSamples>>>;

fn read_exr(path: &Path) -> ExrImage {
    use exr::prelude::*;
    read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .non_parallel()
        .from_file(path)
        .unwrap()
}

fn exr_channel<'a>(image: &'a ExrImage, name: &str) -> &'a exr::prelude::FlatSamples {
    &image
        .layer_data
        .channel_data
        .list
        .iter()
        .find(|c| c.name.to_string() == name)
        .unwrap_or_else(|| panic!("no channel {name}"))
        .sample_data
}

#[test]
fn exr_round_trip() {
    use exr::prelude::FlatSamples;
    let dir = test_dir("exr");
    let (w, h) = (7u32, 5u32);
    let n = (w * h) as usize;
    let r: Vec<f32> = (0..n).map(|i| i as f32 * 0.25).collect();
    let z: Vec<f32> = (0..n).map(|i| if i == 3 { f32::INFINITY } else { 1e6 / (i + 1) as f32 }).collect();
    let id: Vec<u32> = (0..n as u32).map(|i| if i == 4 { u32::MAX } else { i * 3 }).collect();
    for (compression, file) in [(ExrCompression::None, "raw.exr"), (ExrCompression::Zip, "zip.exr")] {
        let path = dir.join(file);
        let channels = [ExrChannel::f32("R", &r), ExrChannel::f32("Z", &z), ExrChannel::u32("id", &id)];
        write_exr_with(&path, w, h, &channels, compression).unwrap();
        let image = read_exr(&path);
        let layer = &image.layer_data;
        assert_eq!((layer.size.0, layer.size.1), (w as usize, h as usize));
        assert_eq!(layer.channel_data.list.len(), 3);
        assert_eq!(exr_channel(&image, "R"), &FlatSamples::F32(r.clone()));
        assert_eq!(exr_channel(&image, "Z"), &FlatSamples::F32(z.clone()));
        assert_eq!(exr_channel(&image, "id"), &FlatSamples::U32(id.clone()));
    }

    // Wrong length, duplicate name: errors, nothing written.
    let e = write_exr(&dir.join("bad.exr"), w, h, &[ExrChannel::f32("R", &r[1..])]).unwrap_err();
    assert!(e.to_string().contains("EXR channel \"R\""), "{e}");
    let e = write_exr(&dir.join("bad.exr"), w, h, &[ExrChannel::f32("R", &r), ExrChannel::f32("R", &r)]).unwrap_err();
    assert!(e.to_string().contains("used twice"), "{e}");
    assert_eq!(entries(&dir), ["raw.exr", "zip.exr"]);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn exr_pass_channels() {
    use exr::prelude::FlatSamples;
    let dir = test_dir("exr-pass");
    // 2x1 normals, interleaved.
    let normal = Pass {
        kind: PassKind::Normal,
        width: 2,
        height: 1,
        data: PassData::F32 { channels: 3, data: vec![1.0, 0.0, 0.0, 0.0, -1.0, 0.5] },
    };
    let path = dir.join("n.exr");
    write_pass(&path, &normal).unwrap();
    let image = read_exr(&path);
    assert_eq!(exr_channel(&image, "X"), &FlatSamples::F32(vec![1.0, 0.0]));
    assert_eq!(exr_channel(&image, "Y"), &FlatSamples::F32(vec![0.0, -1.0]));
    assert_eq!(exr_channel(&image, "Z"), &FlatSamples::F32(vec![0.0, 0.5]));

    let ids = Pass { kind: PassKind::ObjectId, width: 1, height: 2, data: PassData::U32 { data: vec![5, u32::MAX] } };
    let path = dir.join("id.exr");
    write_pass(&path, &ids).unwrap();
    assert_eq!(exr_channel(&read_exr(&path), "id"), &FlatSamples::U32(vec![5, u32::MAX]));
    fs::remove_dir_all(dir).unwrap();
}

// ---- write_atomic ----------------------------------------------------------

#[test]
fn write_atomic_failure_leaves_no_file() {
    let dir = test_dir("atomic");
    let path = dir.join("out.txt");
    let r = write_atomic(&path, |w| {
        w.write_all(b"half of it")?;
        Err(std::io::Error::other("disk on fire"))
    });
    assert_eq!(r.unwrap_err().to_string(), "disk on fire");
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
    write_atomic(&path, |w| w.write_all(b"all of it")).unwrap();
    assert_eq!(fs::read_to_string(&path).unwrap(), "all of it");
    assert_eq!(entries(&dir), ["out.txt"]);
    fs::remove_dir_all(dir).unwrap();
}

// ---- write_pass PNG views ------------------------------------------------

fn gray_of(img: &Rgba8Image) -> Vec<u8> {
    img.pixels.chunks_exact(4).map(|p| p[0]).collect()
}

fn rgb_of(img: &Rgba8Image) -> Vec<[u8; 3]> {
    img.pixels.chunks_exact(4).map(|p| [p[0], p[1], p[2]]).collect()
}

#[test]
fn depth_view_near_white_far_black() {
    let dir = test_dir("view-depth");
    let path = dir.join("depth.png");
    let pass = Pass {
        kind: PassKind::Depth,
        width: 5,
        height: 1,
        data: PassData::F32 { channels: 1, data: vec![2.0, 4.0, 3.0, f32::INFINITY, f32::NAN] },
    };
    write_pass(&path, &pass).unwrap();
    assert_eq!(gray_of(&read_image(&path).unwrap()), [255, 0, 128, 0, 0]);

    // One finite depth only: it is white.
    let pass = Pass {
        kind: PassKind::Depth,
        width: 2,
        height: 1,
        data: PassData::F32 { channels: 1, data: vec![7.0, f32::INFINITY] },
    };
    write_pass(&path, &pass).unwrap();
    assert_eq!(gray_of(&read_image(&path).unwrap()), [255, 0]);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn uv_normal_color_views() {
    let dir = test_dir("view-misc");
    let path = dir.join("uv.png");
    let uv = Pass {
        kind: PassKind::Uv,
        width: 4,
        height: 1,
        data: PassData::F32 { channels: 2, data: vec![0.0, 1.0, 0.5, 0.25, f32::NAN, f32::NAN, 1.5, -0.5] },
    };
    write_pass(&path, &uv).unwrap();
    assert_eq!(rgb_of(&read_image(&path).unwrap()), [[0, 255, 0], [128, 64, 0], [0, 0, 0], [255, 0, 0]]);

    let path = dir.join("normal.png");
    let normal = Pass {
        kind: PassKind::Normal,
        width: 3,
        height: 1,
        data: PassData::F32 { channels: 3, data: vec![0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0] },
    };
    write_pass(&path, &normal).unwrap();
    assert_eq!(rgb_of(&read_image(&path).unwrap()), [[128, 128, 255], [0, 128, 128], [0, 0, 0]]);

    let path = dir.join("color.png");
    let color = Pass {
        kind: PassKind::Color,
        width: 2,
        height: 1,
        data: PassData::F32 { channels: 3, data: vec![0.0, 0.2159, 1.0, 5.0, -1.0, f32::NAN] },
    };
    write_pass(&path, &color).unwrap();
    assert_eq!(rgb_of(&read_image(&path).unwrap()), [[0, 128, 255], [255, 0, 0]]);

    let path = dir.join("ids.png");
    let ids =
        Pass { kind: PassKind::ObjectId, width: 3, height: 1, data: PassData::U32 { data: vec![0, 1, u32::MAX] } };
    write_pass(&path, &ids).unwrap();
    let px = rgb_of(&read_image(&path).unwrap());
    assert_ne!(px[0], px[1]);
    // Ids are the view's colours, never black (nothing).
    assert_eq!(px[0], chiaro_io::image::object_id_color(0));
    assert!(px[0].iter().chain(&px[1]).any(|&c| c >= 110));
    assert_eq!(px[2], [0, 0, 0]);

    let path = dir.join("shadow.png");
    let shadow = Pass {
        kind: PassKind::Shadow,
        width: 2,
        height: 1,
        data: PassData::F32 { channels: 2, data: vec![1.0, 0.0, 0.5, 1.0] },
    };
    write_pass(&path, &shadow).unwrap();
    assert_eq!(rgb_of(&read_image(&path).unwrap()), [[255, 0, 0], [128, 255, 0]]);

    let path = dir.join("light_depth.png");
    let ld = Pass {
        kind: PassKind::LightDepth,
        height: 1,
        width: 4,
        data: PassData::F32 { channels: 1, data: vec![0.01, 0.02, 0.015, 1.0] },
    };
    write_pass(&path, &ld).unwrap();
    // The drawn range 0.01..0.02 is stretched to 0..200; empty (1.0) is white.
    assert_eq!(gray_of(&read_image(&path).unwrap()), [0, 200, 100, 255]);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn write_pass_refuses_bad_input() {
    let dir = test_dir("pass-bad");
    let pass =
        Pass { kind: PassKind::Depth, width: 2, height: 2, data: PassData::F32 { channels: 1, data: vec![1.0; 4] } };
    let e = write_pass(&dir.join("depth.tiff"), &pass).unwrap_err();
    let m = e.to_string();
    assert!(m.contains("depth.tiff") && m.contains("\"tiff\""), "{m}");
    assert!(m.contains(".npy") && m.contains(".exr") && m.contains(".png"), "{m}");
    assert!(write_pass(&dir.join("depth"), &pass).unwrap_err().to_string().contains("no extension"));

    let short = Pass { data: PassData::F32 { channels: 1, data: vec![1.0; 3] }, ..pass.clone() };
    let e = write_pass(&dir.join("depth.png"), &short).unwrap_err();
    assert!(e.to_string().contains("needs 4 values, but 3"), "{e}");

    let wrong_type = Pass { data: PassData::U32 { data: vec![1; 4] }, ..pass.clone() };
    assert!(write_pass(&dir.join("depth.exr"), &wrong_type).is_err());
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn decode_image_from_memory() {
    let png = encode_png(1, 1, png::ColorType::Rgb, png::BitDepth::Eight, None, &[1, 2, 3]);
    let img = decode_image(&png, "embedded image 0").unwrap();
    assert_eq!(img.pixels, [1, 2, 3, 255]);
    let e = decode_image(&png[..30], "embedded image 0").unwrap_err();
    assert!(e.to_string().starts_with("embedded image 0: "), "{e}");
    let _ = Cursor::new(png);
}
