//! EXT_meshopt_compression and KHR_meshopt_compression: buffer views whose
//! bytes are stored compressed in another buffer (modes ATTRIBUTES,
//! TRIANGLES, INDICES; filters NONE, OCTAHEDRAL, QUATERNION, EXPONENTIAL and,
//! for the KHR extension, COLOR). Every compressed view is decoded once at
//! load, after the buffers are read, into its place in its own (often
//! placeholder "fallback") buffer, so accessors, images and Draco streams
//! read it like any other view.
//!
//! The bitstreams are decoded by meshoptimizer 1.3 (the `meshopt` crate),
//! which reads vertex codec versions 0 and 1 and is written to be safe on
//! untrusted input; everything its C++ asserts (strides, counts) is checked
//! here first, per the spec's validity rules (KHR_meshopt_compression,
//! "JSON schema updates").

use crate::memory_budget::MemoryBudget;

/// The two extension names, KHR first (they share one bitstream; KHR adds
/// the vertex codec v1 and the COLOR filter).
pub const EXTENSIONS: [&str; 2] = ["KHR_meshopt_compression", "EXT_meshopt_compression"];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Attributes,
    Triangles,
    Indices,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Filter {
    None,
    Octahedral,
    Quaternion,
    Exponential,
    Color,
}

impl Mode {
    fn name(self) -> &'static str {
        match self {
            Mode::Attributes => "ATTRIBUTES",
            Mode::Triangles => "TRIANGLES",
            Mode::Indices => "INDICES",
        }
    }
}

impl Filter {
    fn name(self) -> &'static str {
        match self {
            Filter::None => "NONE",
            Filter::Octahedral => "OCTAHEDRAL",
            Filter::Quaternion => "QUATERNION",
            Filter::Exponential => "EXPONENTIAL",
            Filter::Color => "COLOR",
        }
    }
}

/// A view's compression extension, read and checked.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Compressed {
    ext: &'static str,
    buffer: usize,
    offset: usize,
    length: usize,
    stride: usize,
    count: usize,
    mode: Mode,
    filter: Filter,
}

/// The meshopt extension object of a buffer view or buffer, with its name.
fn extension(ext: Option<&serde_json::Map<String, serde_json::Value>>) -> Option<(&'static str, &serde_json::Value)> {
    let ext = ext?;
    EXTENSIONS.iter().find_map(|&name| ext.get(name).map(|v| (name, v)))
}

/// Reads and checks the extension of `view`, or None when it has none.
fn parse(view: &gltf::buffer::View) -> Result<Option<Compressed>, String> {
    let Some((ext, json)) = extension(view.extensions()) else { return Ok(None) };
    let at = format!("bufferViews[{}].extensions.{ext}", view.index());
    let int = |key: &str, default: Option<u64>| -> Result<usize, String> {
        match json.get(key) {
            Some(v) => v
                .as_u64()
                .and_then(|v| usize::try_from(v).ok())
                .ok_or_else(|| format!("{at}.{key} is {v}, not a non-negative integer")),
            None => default.map(|d| d as usize).ok_or_else(|| format!("{at}: has no {key}")),
        }
    };
    let word = |key: &str| json.get(key).map(|v| v.as_str().ok_or_else(|| format!("{at}.{key} is {v}, not a string")));
    let mode = match word("mode").ok_or_else(|| format!("{at}: has no mode"))?? {
        "ATTRIBUTES" => Mode::Attributes,
        "TRIANGLES" => Mode::Triangles,
        "INDICES" => Mode::Indices,
        m => return Err(format!("{at}.mode is \"{m}\"; it must be ATTRIBUTES, TRIANGLES or INDICES")),
    };
    let filter = match word("filter").transpose()?.unwrap_or("NONE") {
        "NONE" => Filter::None,
        "OCTAHEDRAL" => Filter::Octahedral,
        "QUATERNION" => Filter::Quaternion,
        "EXPONENTIAL" => Filter::Exponential,
        "COLOR" if ext == "KHR_meshopt_compression" => Filter::Color,
        f => {
            let known = if ext == "KHR_meshopt_compression" { ", EXPONENTIAL or COLOR" } else { " or EXPONENTIAL" };
            return Err(format!("{at}.filter is \"{f}\"; it must be NONE, OCTAHEDRAL, QUATERNION{known}"));
        }
    };
    let c = Compressed {
        ext,
        buffer: int("buffer", None)?,
        offset: int("byteOffset", Some(0))?,
        length: int("byteLength", None)?,
        stride: int("byteStride", None)?,
        count: int("count", None)?,
        mode,
        filter,
    };
    check(&c).map_err(|e| format!("{at}: {e}"))?;
    let size = c.stride.checked_mul(c.count).ok_or_else(|| format!("{at}: byteStride × count overflows"))?;
    // The spec asks for equality; a view longer than the data keeps its extra bytes as they are.
    if size > view.length() {
        return Err(format!(
            "{at}: count {} × byteStride {} = {size} bytes, more than the view's byteLength {}",
            c.count,
            c.stride,
            view.length()
        ));
    }
    Ok(Some(c))
}

/// The spec's rules on stride, count and filter per mode (which are also
/// meshoptimizer's preconditions).
fn check(c: &Compressed) -> Result<(), String> {
    let stride = c.stride;
    match c.mode {
        Mode::Attributes if !stride.is_multiple_of(4) || !(4..=256).contains(&stride) => {
            return Err(format!("byteStride {stride}: ATTRIBUTES needs a multiple of 4 from 4 to 256"));
        }
        Mode::Triangles | Mode::Indices if stride != 2 && stride != 4 => {
            return Err(format!("byteStride {stride}: {} needs 2 or 4", c.mode.name()));
        }
        Mode::Triangles if !c.count.is_multiple_of(3) => {
            return Err(format!("count {} is not a multiple of 3 (TRIANGLES)", c.count));
        }
        Mode::Triangles | Mode::Indices if c.filter != Filter::None => {
            return Err(format!("filter {} is only allowed with mode ATTRIBUTES", c.filter.name()));
        }
        _ => {}
    }
    let ok = match c.filter {
        Filter::None | Filter::Exponential => true,
        Filter::Octahedral | Filter::Color => stride == 4 || stride == 8,
        Filter::Quaternion => stride == 8,
    };
    if !ok {
        return Err(format!("byteStride {stride} is not allowed with filter {}", c.filter.name()));
    }
    Ok(())
}

/// Whether a buffer holds no data of its own, only room for decoded views:
/// every view that uses it is compressed, and it is tagged `fallback` or has
/// no URI (outside a GLB's binary chunk). Such a buffer is not read.
pub fn is_placeholder(doc: &gltf::Document, buffer: &gltf::Buffer, has_blob: bool) -> bool {
    let tagged = extension(buffer.extensions())
        .and_then(|(_, v)| v.get("fallback"))
        .and_then(serde_json::Value::as_bool)
        .unwrap_or(false);
    let no_data = matches!(buffer.source(), gltf::buffer::Source::Bin) && !(has_blob && buffer.index() == 0);
    if !tagged && !no_data {
        return false;
    }
    let mut views = doc.views().filter(|v| v.buffer().index() == buffer.index()).peekable();
    views.peek().is_some() && views.all(|v| extension(v.extensions()).is_some())
}

/// Decodes every compressed view of `doc` into its place in `buffers`. The
/// decoded bytes are charged to `budget` before they are made.
pub fn decompress_views(doc: &gltf::Document, buffers: &mut [Vec<u8>], budget: &MemoryBudget) -> Result<(), String> {
    for view in doc.views() {
        let Some(c) = parse(&view)? else { continue };
        let at = format!("bufferViews[{}].extensions.{}", view.index(), c.ext);
        let source = buffers.get(c.buffer).ok_or_else(|| {
            format!("{at}.buffer: buffer {} does not exist (the file has {})", c.buffer, buffers.len())
        })?;
        let end = c.offset.checked_add(c.length).filter(|&e| e <= source.len()).ok_or_else(|| {
            format!(
                "{at}: bytes {}..{} (+{}) are past the end of buffers[{}] ({} bytes)",
                c.offset,
                c.offset as u128 + c.length as u128,
                c.length,
                c.buffer,
                source.len()
            )
        })?;
        let target_len = buffers[view.buffer().index()].len();
        let size = c.stride * c.count;
        if view.offset().checked_add(size).is_none_or(|e| e > target_len) {
            return Err(format!(
                "{at}: the decoded {size} bytes at byteOffset {} do not fit in buffers[{}] ({target_len} bytes)",
                view.offset(),
                view.buffer().index()
            ));
        }
        budget.charge(&format!("{at} (decoded, {size} bytes)"), size as u64)?;
        let decoded = decode(&buffers[c.buffer][c.offset..end], c.count, c.stride, c.mode, c.filter)
            .map_err(|e| format!("{at}: the compressed data (buffers[{}] bytes {}..{end}) {e}", c.buffer, c.offset))?;
        let target = &mut buffers[view.buffer().index()][view.offset()..view.offset() + size];
        for (t, w) in target.chunks_mut(4).zip(&decoded) {
            t.copy_from_slice(&w.to_ne_bytes()[..t.len()]);
        }
    }
    Ok(())
}

/// Decodes one stream of `count` elements of `stride` bytes and applies its
/// filter; the bytes come back packed in native-endian words (the last one
/// zero-padded), so 16- and 32-bit components stay aligned. `stride` and `count` must satisfy the spec's rules for the mode
/// and filter (checked by [`parse`]); they are asserted here again, since
/// meshoptimizer aborts on them.
pub fn decode(data: &[u8], count: usize, stride: usize, mode: Mode, filter: Filter) -> Result<Vec<u32>, String> {
    let c = Compressed { ext: "", buffer: 0, offset: 0, length: 0, stride, count, mode, filter };
    check(&c)?;
    let size = stride.checked_mul(count).ok_or("byteStride × count overflows")?;
    // u32 storage: the filters read 16- and 32-bit components through aligned pointers.
    let mut words = vec![0u32; size.div_ceil(4)];
    let out = words.as_mut_ptr().cast::<std::ffi::c_void>();
    // SAFETY: `out` has room for `count × stride` bytes; the preconditions
    // meshoptimizer asserts (vertex size 4..=256 and a multiple of 4, index
    // size 2 or 4, a triangle count multiple of 3) were checked above, and
    // its decoders bound every read by `data.len()`.
    let code = unsafe {
        match mode {
            Mode::Attributes => meshopt::ffi::meshopt_decodeVertexBuffer(out, count, stride, data.as_ptr(), data.len()),
            Mode::Triangles => meshopt::ffi::meshopt_decodeIndexBuffer(out, count, stride, data.as_ptr(), data.len()),
            Mode::Indices => meshopt::ffi::meshopt_decodeIndexSequence(out, count, stride, data.as_ptr(), data.len()),
        }
    };
    if code != 0 {
        let header = data.first().map_or("none".to_string(), |h| format!("0x{h:02x}"));
        let why = match code {
            -1 => format!("has an unknown header byte ({header}) or codec version"),
            -2 => "is truncated (shorter than its count and byteStride need)".to_string(),
            _ => format!("is malformed (meshoptimizer error {code})"),
        };
        return Err(format!("does not decode as {}: it {why}", mode.name()));
    }
    // SAFETY: the buffer holds `count` elements of `stride` bytes; each
    // filter's stride rule was checked above.
    unsafe {
        match filter {
            Filter::None => {}
            Filter::Octahedral => meshopt::ffi::meshopt_decodeFilterOct(out, count, stride),
            Filter::Quaternion => meshopt::ffi::meshopt_decodeFilterQuat(out, count, stride),
            Filter::Exponential => meshopt::ffi::meshopt_decodeFilterExp(out, count, stride),
            Filter::Color => meshopt::ffi::meshopt_decodeFilterColor(out, count, stride),
        }
    }
    Ok(words)
}

/// The first `size` bytes of [`decode`]'s words.
#[cfg(test)]
pub fn bytes(words: &[u32], size: usize) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_ne_bytes()).take(size).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zigzag(d: i8) -> u8 {
        ((d as u8) << 1) ^ ((d >> 7) as u8)
    }

    /// A version-0 ATTRIBUTES stream written from the spec (Appendix A,
    /// mode 0) with every group in delta mode 3 (16 stored byte deltas): an
    /// encoder independent of meshoptimizer's.
    fn v0_stream(elements: &[u8], stride: usize, baseline: &[u8]) -> Vec<u8> {
        let count = elements.len() / stride;
        let max_block = ((8192 / stride) & !15).min(256);
        let mut out = vec![0xa0];
        let mut prev = baseline.to_vec();
        for block in (0..count).step_by(max_block) {
            let n = max_block.min(count - block);
            let groups = n.div_ceil(16);
            for k in 0..stride {
                for h in 0..groups.div_ceil(4) {
                    let in_byte = (groups - h * 4).min(4);
                    out.push((0..in_byte).fold(0u8, |b, g| b | (3 << (2 * g))));
                }
                let mut p = prev[k];
                for i in 0..groups * 16 {
                    let v = if i < n { elements[(block + i) * stride + k] } else { p };
                    out.push(zigzag(v.wrapping_sub(p) as i8));
                    p = v;
                }
            }
            prev.copy_from_slice(&elements[(block + n - 1) * stride..(block + n) * stride]);
        }
        out.extend(std::iter::repeat_n(0, 32usize.saturating_sub(stride)));
        out.extend_from_slice(baseline);
        out
    }

    fn attributes(stream: &[u8], count: usize, stride: usize, filter: Filter) -> Result<Vec<u8>, String> {
        decode(stream, count, stride, Mode::Attributes, filter).map(|w| bytes(&w, count * stride))
    }

    #[test]
    fn version_0_stored_deltas_add_to_the_baseline() {
        // Two elements of 4 bytes: byte 0 in mode 3 (deltas +2, -1), bytes 1-3 in mode 0 (all zero).
        let mut s = vec![0xa0, 0x03, zigzag(2), zigzag(-1)];
        s.extend([0; 14]);
        s.extend([0x00, 0x00, 0x00]);
        s.extend([0; 28]);
        s.extend([10, 20, 30, 40]);
        assert_eq!(attributes(&s, 2, 4, Filter::None).unwrap(), [12, 20, 30, 40, 11, 20, 30, 40]);
    }

    #[test]
    fn the_spec_4_bit_sentinel_example_decodes_to_its_deltas() {
        // KHR_meshopt_compression Appendix A: these ten bytes are 16 4-bit deltas
        // with two escaped to full bytes.
        let deltas = [-1i32, -4, -3, 26, -91, 0, -6, 6, -4, -4, 5, -5, 1, -1, 0, 0];
        let mut s = vec![0xa0, 0x02, 0x17, 0x5f, 0xf0, 0xbc, 0x77, 0xa9, 0x21, 0x00, 0x34, 0xb5];
        s.extend([0x00, 0x00, 0x00]);
        s.extend([0; 28]);
        s.extend([100, 0, 0, 0]);
        let got = attributes(&s, 16, 4, Filter::None).unwrap();
        let mut v = 100i32;
        for (i, d) in deltas.iter().enumerate() {
            v += d;
            assert_eq!(got[i * 4] as i32, v.rem_euclid(256), "element {i}");
            assert_eq!(&got[i * 4 + 1..i * 4 + 4], [0, 0, 0]);
        }
    }

    #[test]
    fn version_1_literal_control_and_xor_channel() {
        // Control byte: byte 0 literal (mode 3), bytes 1-3 all-zero (mode 2).
        let control = 3 | (2 << 2) | (2 << 4) | (2 << 6);
        let stream = |channel: u8| {
            // A literal byte stores one delta per element (2 here), not a whole group.
            let mut s = vec![0xa1, control, 6, 1];
            s.extend([0; 19]); // the tail (4 + 1 bytes) padded to 24
            s.extend([1, 0, 0, 0, channel]);
            s
        };
        // Channel mode 0: zigzag byte deltas (6 is +3, 1 is -1).
        assert_eq!(attributes(&stream(0), 2, 4, Filter::None).unwrap(), [4, 0, 0, 0, 3, 0, 0, 0]);
        // Channel mode 2: 32-bit XOR with the previous element (no rotation).
        assert_eq!(attributes(&stream(2), 2, 4, Filter::None).unwrap(), [7, 0, 0, 0, 6, 0, 0, 0]);
    }

    #[test]
    fn a_hand_encoded_stream_of_several_blocks_round_trips() {
        // stride 64: 128 elements a block, so 300 elements make three blocks.
        let (stride, count) = (64, 300);
        let data: Vec<u8> = (0..stride * count).map(|i| (i * 7 % 251) as u8 ^ (i / 64) as u8).collect();
        let base: Vec<u8> = (0..stride as u8).collect();
        assert_eq!(attributes(&v0_stream(&data, stride, &base), count, stride, Filter::None).unwrap(), data);
    }

    #[test]
    fn meshoptimizers_own_version_1_encoding_decodes() {
        let v: Vec<[u16; 6]> = (0..500u16).map(|i| [i, i * 3, 7, i ^ 0x5a5a, i / 5, 65535 - i]).collect();
        let enc = meshopt::encode_vertex_buffer_level(&v, 2, Some(1)).unwrap();
        assert_eq!(enc[0], 0xa1);
        let got = attributes(&enc, v.len(), 12, Filter::None).unwrap();
        let want: Vec<u8> = v.iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
        assert_eq!(got, want);
    }

    #[test]
    fn triangles_from_the_spec_codes() {
        // 0xfe with data 0x00: three new vertices (0, 1, 2); 0x00: the latest edge (0, 2)
        // and the next vertex 3; 0xff with data 0xff: three explicit zigzag deltas from `last`
        // (+5, +2, -1 -> 5, 7, 6). codeaux: 16 zero bytes.
        let mut s = vec![0xe1, 0xfe, 0x00, 0xff, 0x00, 0xff, 10, 4, 1];
        s.extend([0; 16]);
        for stride in [2, 4] {
            let w = decode(&s, 9, stride, Mode::Triangles, Filter::None).unwrap();
            let b = bytes(&w, 9 * stride);
            let got: Vec<u32> = b
                .chunks(stride)
                .map(|c| {
                    if stride == 2 {
                        u16::from_le_bytes([c[0], c[1]]) as u32
                    } else {
                        u32::from_le_bytes(c.try_into().unwrap())
                    }
                })
                .collect();
            assert_eq!(got, [0, 1, 2, 0, 2, 3, 5, 7, 6]);
        }
        // One byte short is an error, not a panic.
        assert!(decode(&s[..s.len() - 1], 9, 4, Mode::Triangles, Filter::None).unwrap_err().contains("TRIANGLES"));
    }

    #[test]
    fn indices_with_two_baselines() {
        // v = zigzag(delta) << 1 | baseline: 3 (+3), 4 (+1), 100 (+96, two varint bytes), 2 (baseline 1, +2).
        let s = [0xd1, 0x0c, 0x04, 0x80, 0x03, 0x09, 0, 0, 0, 0];
        let w = decode(&s, 4, 4, Mode::Indices, Filter::None).unwrap();
        assert_eq!(w, [3, 4, 100, 2]);
        assert!(decode(&s[..8], 4, 4, Mode::Indices, Filter::None).is_err());
    }

    /// The octahedral filter as the spec writes it (Appendix B, filter 1), for 8-bit components.
    fn octahedral(i: [i8; 4]) -> [i8; 4] {
        let one = i[2] as f32;
        let (mut x, mut y) = (i[0] as f32 / one, i[1] as f32 / one);
        let z = 1.0 - x.abs() - y.abs();
        let t = z.min(0.0);
        x -= t.copysign(x);
        y -= t.copysign(y);
        let len = (x * x + y * y + z * z).sqrt();
        [(x / len * 127.0).round() as i8, (y / len * 127.0).round() as i8, (z / len * 127.0).round() as i8, i[3]]
    }

    #[test]
    fn octahedral_filter_matches_the_spec_formula() {
        let inputs: Vec<[i8; 4]> = vec![
            [127, 0, 127, 5],
            [0, 0, 127, 9],
            [0, -127, 127, -1],
            [64, 64, 127, 0],
            [-100, 90, 127, 3],
            [20, -30, 63, 0], // K = 7
            [-7, 6, 7, 0],    // K = 4
        ];
        let raw: Vec<u8> = inputs.iter().flatten().map(|&c| c as u8).collect();
        let got = attributes(&v0_stream(&raw, 4, &[0; 4]), inputs.len(), 4, Filter::Octahedral).unwrap();
        // By hand: +X stays +X, +Z stays +Z, -Y stays -Y.
        assert_eq!(&got[..12], &[127, 0, 0, 5, 0, 0, 127, 9, 0, 129, 0, 255]);
        for (k, i) in inputs.iter().enumerate() {
            let want = octahedral(*i);
            for c in 0..4 {
                // The spec allows one unit in the last place.
                let g = got[k * 4 + c] as i8;
                assert!(
                    (g as i32 - want[c] as i32).abs() <= 1,
                    "{i:?}: got {:?}, spec {want:?}",
                    &got[k * 4..k * 4 + 4]
                );
            }
        }
    }

    #[test]
    fn quaternion_exponential_and_color_filters_by_hand() {
        // Quaternion, K = 12 ("one" = 2047 with the max-component index in its low two bits):
        // identity (w largest, index 3), and x largest (index 0) with y = 0.5·√2·(1/√2) = 0.5.
        let q: [[i16; 4]; 2] = [[0, 0, 0, 2044 | 3], [1024, 0, 0, 2044]];
        let raw: Vec<u8> = q.iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
        let got = attributes(&v0_stream(&raw, 8, &[0; 8]), 2, 8, Filter::Quaternion).unwrap();
        let got: Vec<i16> = got.chunks(2).map(|c| i16::from_le_bytes([c[0], c[1]])).collect();
        assert_eq!(&got[..4], &[0, 0, 0, 32767]);
        // input x -> output[1]: 1024/2047·(1/√2) = 0.35373; w = √(1 − 0.35373²) = 0.93535 -> output[0].
        let near = |g: i16, w: f32| (g as f32 - (w * 32767.0).round()).abs() <= 1.0;
        assert!(near(got[4], 0.93535) && near(got[5], 0.35373) && got[6] == 0 && got[7] == 0, "{got:?}");

        // Exponential: 2^e · m, exactly: e = -1, m = 3 -> 1.5; e = 2, m = -5 -> -20; e = 0, m = 0 -> 0.
        let e: [u32; 3] = [0xff00_0003, 0x02ff_fffb, 0];
        let raw: Vec<u8> = e.iter().flat_map(|c| c.to_le_bytes()).collect();
        let got = attributes(&v0_stream(&raw, 12, &[0; 12]), 1, 12, Filter::Exponential).unwrap();
        let f: Vec<f32> = got.chunks(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect();
        assert_eq!(f, [1.5, -20.0, 0.0]);

        // Color (8-bit, K = 8): Y 100, Co 10, Cg -5, alpha 0x40 with bit 7 set ->
        // R = Y + Co − Cg = 115, G = Y + Cg = 95, B = Y − Co − Cg = 95, A = 0x40 << 1 = 128.
        let raw = [100u8, 10, (-5i8) as u8, 0xc0];
        let got = attributes(&v0_stream(&raw, 4, &[0; 4]), 1, 4, Filter::Color).unwrap();
        assert_eq!(got, [115, 95, 95, 128]);
    }

    #[test]
    fn bad_strides_and_streams_are_errors() {
        let s = v0_stream(&[1, 2, 3, 4], 4, &[0; 4]);
        assert!(decode(&s, 1, 6, Mode::Attributes, Filter::None).unwrap_err().contains("multiple of 4"));
        assert!(decode(&s, 1, 260, Mode::Attributes, Filter::None).is_err());
        assert!(decode(&s, 1, 4, Mode::Attributes, Filter::Quaternion).unwrap_err().contains("QUATERNION"));
        assert!(decode(&s, 2, 4, Mode::Triangles, Filter::None).unwrap_err().contains("multiple of 3"));
        assert!(decode(&s, 3, 3, Mode::Indices, Filter::None).is_err());
        assert!(decode(&s, 3, 4, Mode::Indices, Filter::Exponential).is_err());
        // Truncated, wrong header, empty: errors.
        assert!(decode(&s[..20], 1, 4, Mode::Attributes, Filter::None).unwrap_err().contains("truncated"));
        let mut h = s.clone();
        h[0] = 0xb0;
        assert!(decode(&h, 1, 4, Mode::Attributes, Filter::None).unwrap_err().contains("header"));
        assert!(decode(&[], 1, 4, Mode::Attributes, Filter::None).is_err());
        // A count far beyond what the bytes hold fails (the caller bounds the allocation).
        assert!(decode(&s, 1 << 16, 4, Mode::Attributes, Filter::None).is_err());
        // Random bytes never panic.
        let mut x = 0x1234_5678u32;
        for n in 0..300 {
            let junk: Vec<u8> = (0..n)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 17;
                    x ^= x << 5;
                    x as u8
                })
                .collect();
            let mut j = junk.clone();
            if let Some(b) = j.first_mut() {
                *b = [0xa0, 0xa1, 0xe1, 0xd1][n % 4];
            }
            let _ = decode(&j, 48, 4, Mode::Attributes, Filter::Octahedral);
            let _ = decode(&j, 48, 4, Mode::Triangles, Filter::None);
            let _ = decode(&j, 48, 2, Mode::Indices, Filter::None);
        }
    }
}
