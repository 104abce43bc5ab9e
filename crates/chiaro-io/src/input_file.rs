//! Reading the files a scene or an asset names: regular files only (a device
//! such as /dev/zero reads forever, a FIFO blocks), never more than a byte
//! limit whatever the metadata says, and errors that never quote the bytes.

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

/// Largest scene, asset, buffer, image or environment file read (1 GiB).
pub const MAX_INPUT_BYTES: u64 = 1 << 30;

/// Opens `path` for reading without blocking on a FIFO, and refuses anything
/// but a regular file (after following links). Errors are about `path`
/// without naming it; [`describe`] makes the message.
pub fn open_regular(path: &Path) -> io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt;
    // O_NONBLOCK: opening a FIFO would otherwise wait for a writer forever.
    let file = std::fs::OpenOptions::new().read(true).custom_flags(libc::O_NONBLOCK).open(path)?;
    check_regular(&file)?;
    Ok(file)
}

/// Refuses an opened file that is not a regular file.
pub fn check_regular(file: &File) -> io::Result<()> {
    let meta = file.metadata()?;
    if meta.is_file() {
        return Ok(());
    }
    let kind = if meta.is_dir() { "it is a directory" } else { "it is not a regular file (a device, FIFO or socket)" };
    Err(io::Error::new(io::ErrorKind::InvalidInput, format!("{kind}; only regular files are read")))
}

/// Reads an opened regular file, at most `limit` bytes (the read itself is
/// capped, so a file that grows or lies about its size cannot exceed it).
pub fn read_open(file: File, limit: u64) -> io::Result<Vec<u8>> {
    let too_big = |what: String| io::Error::new(io::ErrorKind::InvalidData, format!("{what}; the limit is {limit}"));
    let declared = file.metadata()?.len();
    if declared > limit {
        return Err(too_big(format!("it is {declared} bytes")));
    }
    let mut bytes = Vec::with_capacity(declared as usize);
    file.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_big(format!("it is more than {limit} bytes")));
    }
    Ok(bytes)
}

/// [`open_regular`] then [`read_open`].
pub fn read_regular(path: &Path, limit: u64) -> io::Result<Vec<u8>> {
    read_open(open_regular(path)?, limit)
}

/// "cannot read PATH: WHY", the message for an error of the functions here.
pub fn describe(path: &Path, e: &io::Error) -> String {
    format!("cannot read {}: {e}", path.display())
}

/// [`read_regular`] with the error as [`describe`]d.
pub fn read_file(path: &Path, limit: u64) -> Result<Vec<u8>, String> {
    read_regular(path, limit).map_err(|e| describe(path, &e))
}

/// [`read_file`] as UTF-8 text (invalid sequences replaced).
pub fn read_text(path: &Path, limit: u64) -> Result<String, String> {
    let bytes = read_file(path, limit)?;
    Ok(String::from_utf8(bytes).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_and_directories_are_refused_without_reading() {
        let e = read_file(Path::new("/dev/zero"), MAX_INPUT_BYTES).unwrap_err();
        assert!(e.contains("cannot read /dev/zero: it is not a regular file"), "{e}");
        let e = read_file(Path::new("/"), MAX_INPUT_BYTES).unwrap_err();
        assert!(e.contains("is a directory"), "{e}");
    }

    #[test]
    fn a_fifo_is_refused_without_blocking() {
        let dir = std::env::temp_dir().join(format!("chiaro-fifo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("pipe");
        let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
        // SAFETY: a valid NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let e = read_file(&fifo, MAX_INPUT_BYTES).unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_read_is_capped() {
        let dir = std::env::temp_dir().join(format!("chiaro-cap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("ten");
        std::fs::write(&path, [7u8; 10]).unwrap();
        assert_eq!(read_regular(&path, 10).unwrap().len(), 10);
        let e = read_file(&path, 9).unwrap_err();
        assert!(e.contains("it is 10 bytes; the limit is 9"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
