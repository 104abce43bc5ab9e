//! NumPy `.npy` writers (format version 1.0, little-endian, C order).

use std::io::{self, Write};
use std::path::Path;

use super::{ImageError, write_atomic, write_error};

/// Writes `data` as a float32 (`<f4`) array of the given shape, e.g.
/// `[height, width, channels]`.
pub fn write_npy_f32(path: &Path, shape: &[usize], data: &[f32]) -> Result<(), ImageError> {
    write_npy(path, "<f4", shape, data.len(), |w| write_le_chunks(w, data, |v| v.to_le_bytes()))
}

/// Writes `data` as a uint32 (`<u4`) array of the given shape.
pub fn write_npy_u32(path: &Path, shape: &[usize], data: &[u32]) -> Result<(), ImageError> {
    write_npy(path, "<u4", shape, data.len(), |w| write_le_chunks(w, data, |v| v.to_le_bytes()))
}

fn write_npy(
    path: &Path,
    descr: &str,
    shape: &[usize],
    len: usize,
    body: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), ImageError> {
    let count = shape.iter().try_fold(1usize, |n, &d| n.checked_mul(d));
    if count != Some(len) {
        let need = count.map_or("more".to_string(), |n| n.to_string());
        return Err(ImageError::invalid(
            path,
            format!("an array of shape {shape:?} needs {need} values, but {len} were given"),
        ));
    }
    let header = npy_header(descr, shape)
        .ok_or_else(|| ImageError::invalid(path, format!("shape {shape:?} is too long for an NPY 1.0 header")))?;
    write_atomic(path, |w| {
        w.write_all(&header)?;
        body(w)
    })
    .map_err(|e| write_error(path, e))
}

fn write_le_chunks<T: Copy>(w: &mut dyn Write, data: &[T], to_le: impl Fn(T) -> [u8; 4]) -> io::Result<()> {
    let mut buf = Vec::with_capacity(4 * 4096);
    for chunk in data.chunks(4096) {
        buf.clear();
        for &v in chunk {
            buf.extend_from_slice(&to_le(v));
        }
        w.write_all(&buf)?;
    }
    Ok(())
}

/// The magic, version, header length and header dictionary, padded with
/// spaces and ended by `\n` so that the data starts at a multiple of 64
/// bytes. `None` if the header does not fit NPY 1.0's 16-bit length.
pub(crate) fn npy_header(descr: &str, shape: &[usize]) -> Option<Vec<u8>> {
    let shape_text = match shape {
        [n] => format!("({n},)"),
        dims => {
            let parts: Vec<String> = dims.iter().map(|d| d.to_string()).collect();
            format!("({})", parts.join(", "))
        }
    };
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_text}, }}");
    const PREFIX: usize = 6 + 2 + 2; // magic, version, header length
    let unpadded = PREFIX + dict.len() + 1; // + '\n'
    let padded = unpadded.div_ceil(64) * 64;
    dict.extend(std::iter::repeat_n(' ', padded - unpadded));
    dict.push('\n');
    let header_len = u16::try_from(dict.len()).ok()?;

    let mut out = Vec::with_capacity(padded);
    out.extend_from_slice(b"\x93NUMPY");
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&header_len.to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    debug_assert_eq!(out.len() % 64, 0);
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_layout() {
        let h = npy_header("<f4", &[2, 3, 4]).unwrap();
        assert_eq!(h.len() % 64, 0);
        assert_eq!(&h[..8], b"\x93NUMPY\x01\x00");
        let len = usize::from(u16::from_le_bytes([h[8], h[9]]));
        assert_eq!(10 + len, h.len());
        let text = std::str::from_utf8(&h[10..]).unwrap();
        assert!(text.starts_with("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4), }"));
        assert!(text.ends_with(" \n"));

        let h = npy_header("<u4", &[7]).unwrap();
        assert!(std::str::from_utf8(&h[10..]).unwrap().contains("'shape': (7,), }"));
        let h = npy_header("<u4", &[]).unwrap();
        assert!(std::str::from_utf8(&h[10..]).unwrap().contains("'shape': (), }"));
    }

    #[test]
    fn shape_must_match_data() {
        let dir = std::env::temp_dir();
        let path = dir.join(format!("chiaro-npy-mismatch-{}.npy", std::process::id()));
        let e = write_npy_f32(&path, &[2, 2], &[0.0; 3]).unwrap_err();
        assert!(e.to_string().contains("needs 4 values, but 3"), "{e}");
        assert!(!path.exists());
    }
}
