//! The one rule every command follows for its output files: the extension
//! names the format (`.png`, `.exr`, `.npy`, any case), and any other is
//! refused before work starts, so nothing is written in a format the name
//! does not say.

use std::path::Path;

use anyhow::{Result, bail};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    /// 8-bit PNG (for colour: sRGB, tone-mapped).
    Png,
    /// OpenEXR, float.
    Exr,
    /// NumPy array, raw values.
    Npy,
}

impl OutputFormat {
    /// The format `path` names; `what` says which output it is in the refusal.
    pub fn of(path: &Path, what: &str) -> Result<OutputFormat> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        Ok(match ext.as_deref() {
            Some("png") => OutputFormat::Png,
            Some("exr") => OutputFormat::Exr,
            Some("npy") => OutputFormat::Npy,
            _ => bail!(
                "{what} '{}': unsupported extension; the extension names the format: .png, .exr or .npy",
                path.display()
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extension_names_the_format_in_any_case() {
        assert_eq!(OutputFormat::of(Path::new("a/b.PNG"), "output").unwrap(), OutputFormat::Png);
        assert_eq!(OutputFormat::of(Path::new("b.exr"), "output").unwrap(), OutputFormat::Exr);
        assert_eq!(OutputFormat::of(Path::new("b.Npy"), "output").unwrap(), OutputFormat::Npy);
        for bad in ["x.jpg", "x.jpeg", "x", "x.png.tmp"] {
            let e = OutputFormat::of(Path::new(bad), "--output").unwrap_err().to_string();
            assert!(e.contains(bad) && e.contains(".png, .exr or .npy"), "{e}");
        }
    }
}
