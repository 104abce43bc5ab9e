//! Render passes (DESIGN.md section 4) written by file extension.

use chiaro::color::linear_to_srgb8;
use std::path::Path;

use super::exr::{ExrChannel, write_exr};
use super::npy::{write_npy_f32, write_npy_u32};
use super::png::{write_png_gray8, write_png_rgb8, write_png_rgba8};
use super::{ImageError, check_len};

/// Which render pass a [`Pass`] holds; decides the channel count it must
/// have and how its `.png` view looks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PassKind {
    /// f32 x3 linear colour (x4 with alpha also accepted).
    Color,
    /// f32 x1 distance along the viewing axis; +inf where nothing.
    Depth,
    /// f32 x2 first uv set; NaN where nothing.
    Uv,
    /// f32 x3 world-space unit normal.
    Normal,
    /// u32 object index; `0xFFFFFFFF` where nothing.
    ObjectId,
    /// f32 x3 linear albedo (x4 with alpha also accepted).
    Albedo,
    /// f32 x L, one channel per shadow-casting light: 1 lit, 0 shadowed.
    Shadow,
    /// f32 x1 shadow-map depth of one light, 0..1.
    LightDepth,
}

impl PassKind {
    /// The name used on the command line (`--aov NAME=PATH`).
    pub fn name(self) -> &'static str {
        match self {
            PassKind::Color => "color",
            PassKind::Depth => "depth",
            PassKind::Uv => "uv",
            PassKind::Normal => "normal",
            PassKind::ObjectId => "object_id",
            PassKind::Albedo => "albedo",
            PassKind::Shadow => "shadow",
            PassKind::LightDepth => "light_depth",
        }
    }
}

/// A pass's values: row-major, row 0 at the top, channels interleaved.
#[derive(Clone, Debug, PartialEq)]
pub enum PassData {
    F32 { channels: usize, data: Vec<f32> },
    U32 { data: Vec<u32> },
}

/// One render pass of `width x height` pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct Pass {
    pub kind: PassKind,
    pub width: u32,
    pub height: u32,
    pub data: PassData,
}

/// The value [`PassKind::ObjectId`] holds where no object was hit.
const NO_OBJECT: u32 = 0xFFFF_FFFF;

/// Writes a pass, in the format its extension names (any case):
///
/// - `.npy`: the raw values, float32 or uint32, shape (H, W) for one
///   channel, else (H, W, C).
/// - `.exr`: one scan-line layer, ZIP-compressed; f32 passes as FLOAT
///   channels, object ids as a UINT channel. Channel names: colour and
///   albedo `R G B [A]`, depth and light depth `Z`, uv `u v`, normal
///   `X Y Z`, object id `id`, shadow `light0`, `light1`, ...
/// - `.png`: an 8-bit view for people, not the data:
///   - colour, albedo: linear values clamped to 0..1 and sRGB-encoded
///     (three.js's curve); a 4th channel is kept as linear alpha.
///   - depth: gray, the nearest finite depth white and the farthest black
///     (all white when every finite depth is the same); +inf, -inf and NaN
///     black.
///   - uv: R = u, G = v, each clamped to 0..1 (not wrapped), B = 0; a pixel
///     with a NaN coordinate is black.
///   - normal: RGB = n * 0.5 + 0.5; a zero or non-finite normal is black.
///   - object id: a fixed, contrasting colour per id ([`object_id_color`]);
///     `0xFFFFFFFF` black.
///   - shadow: one light gray; two or three lights as R, G(, B), a
///     missing channel 0; with more lights only the first three are shown.
///   - light depth: gray, the value clamped to 0..1 (+inf white).
///
///   NaN is black in every view.
///
/// The data must hold `width * height * channels` values with the channel
/// count the kind needs (see [`PassKind`]); otherwise, or for any other
/// extension, nothing is written and the error says why.
pub fn write_pass(path: &Path, pass: &Pass) -> Result<(), ImageError> {
    let channels = validate(path, pass)?;
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    match ext.as_str() {
        "npy" => write_npy(path, pass, channels),
        "exr" => write_pass_exr(path, pass, channels),
        "png" => write_view(path, pass, channels),
        _ => {
            let what = match path.extension() {
                Some(e) => format!("unsupported extension {:?}", e.to_string_lossy()),
                None => "no extension".to_string(),
            };
            Err(ImageError::invalid(
                path,
                format!("{what} for the {} pass; supported: .npy (raw), .exr (float), .png (a view)", pass.kind.name()),
            ))
        }
    }
}

/// Checks the channel count for the kind and the data length; returns the
/// channel count.
fn validate(path: &Path, pass: &Pass) -> Result<usize, ImageError> {
    let kind = pass.kind;
    let (channels, len) = match (&pass.data, kind) {
        (PassData::U32 { data }, PassKind::ObjectId) => (1, data.len()),
        (PassData::U32 { .. }, _) => {
            return Err(ImageError::invalid(path, format!("the {} pass must hold f32 values, not u32", kind.name())));
        }
        (PassData::F32 { .. }, PassKind::ObjectId) => {
            return Err(ImageError::invalid(path, "the object_id pass must hold u32 values, not f32"));
        }
        (PassData::F32 { channels, data }, _) => (*channels, data.len()),
    };
    let allowed: &[usize] = match kind {
        PassKind::Color | PassKind::Albedo => &[3, 4],
        PassKind::Depth | PassKind::LightDepth | PassKind::ObjectId => &[1],
        PassKind::Uv => &[2],
        PassKind::Normal => &[3],
        PassKind::Shadow => &[],
    };
    let ok = if kind == PassKind::Shadow { channels >= 1 } else { allowed.contains(&channels) };
    if !ok {
        let want = if kind == PassKind::Shadow {
            "at least 1".to_string()
        } else {
            allowed.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(" or ")
        };
        return Err(ImageError::invalid(
            path,
            format!("the {} pass needs {want} channel(s), not {channels}", kind.name()),
        ));
    }
    check_len(path, pass.width, pass.height, channels, len)?;
    Ok(channels)
}

fn write_npy(path: &Path, pass: &Pass, channels: usize) -> Result<(), ImageError> {
    let (h, w) = (pass.height as usize, pass.width as usize);
    let shape: Vec<usize> = if channels == 1 { vec![h, w] } else { vec![h, w, channels] };
    match &pass.data {
        PassData::F32 { data, .. } => write_npy_f32(path, &shape, data),
        PassData::U32 { data } => write_npy_u32(path, &shape, data),
    }
}

fn exr_names(kind: PassKind, channels: usize) -> Vec<String> {
    let fixed: &[&str] = match kind {
        PassKind::Color | PassKind::Albedo => &["R", "G", "B", "A"],
        PassKind::Depth | PassKind::LightDepth => &["Z"],
        PassKind::Uv => &["u", "v"],
        PassKind::Normal => &["X", "Y", "Z"],
        PassKind::ObjectId => &["id"],
        PassKind::Shadow => &[],
    };
    if kind == PassKind::Shadow {
        (0..channels).map(|i| format!("light{i}")).collect()
    } else {
        fixed[..channels].iter().map(|s| s.to_string()).collect()
    }
}

fn write_pass_exr(path: &Path, pass: &Pass, channels: usize) -> Result<(), ImageError> {
    let names = exr_names(pass.kind, channels);
    match &pass.data {
        PassData::U32 { data } => write_exr(path, pass.width, pass.height, &[ExrChannel::u32(&names[0], data)]),
        PassData::F32 { data, .. } => {
            let planes: Vec<Vec<f32>> =
                (0..channels).map(|c| data.iter().skip(c).step_by(channels).copied().collect()).collect();
            let list: Vec<ExrChannel<'_>> = names.iter().zip(&planes).map(|(n, p)| ExrChannel::f32(n, p)).collect();
            write_exr(path, pass.width, pass.height, &list)
        }
    }
}

/// 0..1 to 0..255, clamped and rounded; NaN gives 0.
fn to_u8(x: f32) -> u8 {
    if x.is_nan() { 0 } else { (x.clamp(0.0, 1.0) * 255.0 + 0.5) as u8 }
}

/// Sasha Trubetskoy's 20 distinct colours (https://sashamaps.net/docs/resources/20-colors/),
/// ordered so that ids up to 3 apart are over 100 apart in RGB.
const ID_PALETTE: [u32; 20] = [
    0xe6194b, 0x3cb44b, 0xffe119, 0x4363d8, 0xffd8b1, 0x911eb4, 0x808000, 0xbfef45, 0xfffac8, 0xa9a9a9, 0x9a6324,
    0x42d4f4, 0x000075, 0xdcbeff, 0xf58231, 0x800000, 0xf032e6, 0x469990, 0xfabed4, 0xaaffc3,
];

/// The colour the `.png` view of an object-id pass gives `id`: ids 0..20
/// from a fixed table of contrasting colours, later ids by golden-ratio hue
/// steps (each hue as far as possible from those before it) with three
/// saturations and values; never black, which is `0xFFFFFFFF` (nothing).
/// The raw ids are in the `.npy` and `.exr` files.
pub fn object_id_color(id: u32) -> [u8; 3] {
    if id == NO_OBJECT {
        return [0, 0, 0];
    }
    if let Some(&c) = ID_PALETTE.get(id as usize) {
        return [(c >> 16) as u8, (c >> 8) as u8, c as u8];
    }
    let hue = (f64::from(id) * 0.618_033_988_749_895).fract() * 6.0;
    let saturation = [0.9, 0.6, 0.75][id as usize % 3];
    let value = [0.95, 0.75, 0.6][(id as usize / 3) % 3];
    // HSV to RGB (Smith 1978): the hue's sextant picks which channel falls or rises.
    let (sextant, f) = (hue.floor(), hue.fract());
    let (p, q, t) =
        (value * (1.0 - saturation), value * (1.0 - saturation * f), value * (1.0 - saturation * (1.0 - f)));
    let (r, g, b) = match sextant as u32 {
        0 => (value, t, p),
        1 => (q, value, p),
        2 => (p, value, t),
        3 => (p, q, value),
        4 => (t, p, value),
        _ => (value, p, q),
    };
    [r, g, b].map(|c| (c * 255.0 + 0.5) as u8)
}

enum View {
    Gray(Vec<u8>),
    Rgb(Vec<u8>),
    Rgba(Vec<u8>),
}

fn write_view(path: &Path, pass: &Pass, channels: usize) -> Result<(), ImageError> {
    let (w, h) = (pass.width, pass.height);
    match make_view(pass, channels) {
        View::Gray(v) => write_png_gray8(path, w, h, &v),
        View::Rgb(v) => write_png_rgb8(path, w, h, &v),
        View::Rgba(v) => write_png_rgba8(path, w, h, &v),
    }
}

/// The 8-bit view of a validated pass.
fn make_view(pass: &Pass, channels: usize) -> View {
    let data = match &pass.data {
        PassData::U32 { data } => {
            return View::Rgb(data.iter().flat_map(|&id| object_id_color(id)).collect());
        }
        PassData::F32 { data, .. } => data,
    };
    let pixels = data.chunks_exact(channels);
    match pass.kind {
        PassKind::Color | PassKind::Albedo => {
            let srgb = |p: &[f32]| [linear_to_srgb8(p[0]), linear_to_srgb8(p[1]), linear_to_srgb8(p[2])];
            if channels == 4 {
                View::Rgba(
                    pixels
                        .flat_map(|p| {
                            let [r, g, b] = srgb(p);
                            [r, g, b, to_u8(p[3])]
                        })
                        .collect(),
                )
            } else {
                View::Rgb(pixels.flat_map(srgb).collect())
            }
        }
        PassKind::Depth => {
            let (lo, hi) = data
                .iter()
                .filter(|d| d.is_finite())
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &d| (lo.min(d), hi.max(d)));
            let range = hi - lo;
            View::Gray(
                data.iter()
                    .map(|&d| {
                        if !d.is_finite() {
                            0
                        } else if range > 0.0 && range.is_finite() {
                            to_u8((hi - d) / range)
                        } else if range > 0.0 {
                            // The span overflows f32: compute in f64.
                            to_u8(((f64::from(hi) - f64::from(d)) / (f64::from(hi) - f64::from(lo))) as f32)
                        } else {
                            255
                        }
                    })
                    .collect(),
            )
        }
        PassKind::Uv => View::Rgb(
            pixels
                .flat_map(|p| if p[0].is_nan() || p[1].is_nan() { [0, 0, 0] } else { [to_u8(p[0]), to_u8(p[1]), 0] })
                .collect(),
        ),
        PassKind::Normal => View::Rgb(
            pixels
                .flat_map(|p| {
                    let usable = p.iter().all(|v| v.is_finite()) && p.iter().any(|&v| v != 0.0);
                    if usable {
                        [to_u8(p[0] * 0.5 + 0.5), to_u8(p[1] * 0.5 + 0.5), to_u8(p[2] * 0.5 + 0.5)]
                    } else {
                        [0, 0, 0]
                    }
                })
                .collect(),
        ),
        PassKind::Shadow if channels == 1 => View::Gray(data.iter().map(|&v| to_u8(v)).collect()),
        PassKind::Shadow => View::Rgb(
            pixels
                .flat_map(|p| {
                    let get = |i: usize| p.get(i).map_or(0, |&v| to_u8(v));
                    [get(0), get(1), get(2)]
                })
                .collect(),
        ),
        PassKind::LightDepth => {
            // Depth from the light, as the lecture shows it: near casters dark,
            // far ones light, stretched over the drawn range so a small scene under
            // a far plane of 500 is not all black; empty texels (1) are white.
            let drawn = data.iter().filter(|d| d.is_finite() && **d < 1.0);
            let (lo, hi) = drawn.fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &d| (lo.min(d), hi.max(d)));
            let range = hi - lo;
            View::Gray(
                data.iter()
                    .map(|&d| {
                        if !d.is_finite() || d >= 1.0 {
                            255
                        } else if range > 0.0 {
                            (((d - lo) / range).clamp(0.0, 1.0) * 200.0 + 0.5) as u8
                        } else {
                            0
                        }
                    })
                    .collect(),
            )
        }
        PassKind::ObjectId => View::Gray(data.iter().map(|&v| to_u8(v)).collect()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_curve() {
        assert_eq!(linear_to_srgb8(0.0), 0);
        assert_eq!(linear_to_srgb8(1.0), 255);
        assert_eq!(linear_to_srgb8(2.0), 255);
        assert_eq!(linear_to_srgb8(-1.0), 0);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
        // Linear 0.2159 is sRGB 0.502, 128/255.
        assert_eq!(linear_to_srgb8(0.2159), 128);
        assert_eq!(linear_to_srgb8(0.002), 7);
        assert_eq!(linear_to_srgb8(0.5), 188);
    }

    #[test]
    fn object_colors_are_distinct_and_not_black() {
        assert_eq!(object_id_color(NO_OBJECT), [0, 0, 0]);
        let colors: Vec<[u8; 3]> = (0..256).map(object_id_color).collect();
        for (i, c) in colors.iter().enumerate() {
            assert!(c.iter().any(|&v| v >= 110), "id {i} is close to black (nothing): {c:?}");
            assert!(!colors[..i].contains(c), "id {i} repeats {c:?}");
        }
        assert_eq!(object_id_color(7), object_id_color(7));
    }

    fn distance(a: [u8; 3], b: [u8; 3]) -> f32 {
        a.iter().zip(b).map(|(&x, y)| (x as f32 - y as f32).powi(2)).sum::<f32>().sqrt()
    }

    #[test]
    fn object_colors_contrast() {
        // The first 20 ids (a scene's usual objects) are pairwise far apart in
        // RGB, ids a few apart (1 and 4, 2 and 5 looked alike) very far.
        for i in 0..20 {
            for j in i + 1..20 {
                let d = distance(object_id_color(i), object_id_color(j));
                assert!(d >= 40.0, "ids {i} and {j}: {d}");
                if j - i <= 3 {
                    assert!(d >= 100.0, "ids {i} and {j}: {d}");
                }
            }
        }
        // Later ids: golden-ratio hue steps keep neighbours apart too.
        for i in 20..1000 {
            let d = distance(object_id_color(i), object_id_color(i + 1));
            assert!(d >= 40.0, "ids {i} and {}: {d}", i + 1);
        }
    }

    #[test]
    fn wrong_channel_count_is_refused() {
        let pass =
            Pass { kind: PassKind::Uv, width: 2, height: 1, data: PassData::F32 { channels: 3, data: vec![0.0; 6] } };
        let e = write_pass(Path::new("/nonexistent/uv.npy"), &pass).unwrap_err();
        assert!(e.to_string().contains("the uv pass needs 2 channel(s), not 3"), "{e}");
    }
}
