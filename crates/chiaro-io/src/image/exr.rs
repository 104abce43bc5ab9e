//! OpenEXR writer (single layer, scan lines, f32 and u32 channels).

use std::io::Cursor;
use std::path::Path;

use exr::prelude::{
    AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer, LayerAttributes, SmallVec, Text, WritableImage,
};

use super::{ImageError, check_len, write_atomic, write_error};

/// The values of one EXR channel: `width * height` samples, row 0 at the top.
#[derive(Clone, Copy, Debug)]
pub enum ExrSamples<'a> {
    F32(&'a [f32]),
    U32(&'a [u32]),
}

impl ExrSamples<'_> {
    fn len(&self) -> usize {
        match self {
            ExrSamples::F32(v) => v.len(),
            ExrSamples::U32(v) => v.len(),
        }
    }
}

/// A named channel ("R", "Z", "u", "id", ...): ASCII, not empty, unique
/// within the file.
#[derive(Clone, Copy, Debug)]
pub struct ExrChannel<'a> {
    pub name: &'a str,
    pub samples: ExrSamples<'a>,
}

impl<'a> ExrChannel<'a> {
    /// A float (FLOAT) channel.
    pub fn f32(name: &'a str, samples: &'a [f32]) -> Self {
        ExrChannel { name, samples: ExrSamples::F32(samples) }
    }

    /// An unsigned integer (UINT) channel.
    pub fn u32(name: &'a str, samples: &'a [u32]) -> Self {
        ExrChannel { name, samples: ExrSamples::U32(samples) }
    }
}

/// How the scan lines are stored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ExrCompression {
    /// No compression.
    None,
    /// Lossless ZIP (deflate) over blocks of 16 scan lines.
    #[default]
    Zip,
}

/// Writes the channels as one scan-line EXR with ZIP compression.
pub fn write_exr(path: &Path, width: u32, height: u32, channels: &[ExrChannel<'_>]) -> Result<(), ImageError> {
    write_exr_with(path, width, height, channels, ExrCompression::Zip)
}

/// Writes the channels as one scan-line EXR with the given compression.
/// Channels are stored in name order (as EXR requires); each must hold
/// `width * height` samples.
pub fn write_exr_with(
    path: &Path,
    width: u32,
    height: u32,
    channels: &[ExrChannel<'_>],
    compression: ExrCompression,
) -> Result<(), ImageError> {
    if channels.is_empty() {
        return Err(ImageError::invalid(path, "an EXR file needs at least one channel"));
    }
    let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    for (i, channel) in channels.iter().enumerate() {
        if channels[..i].iter().any(|c| c.name == channel.name) {
            return Err(ImageError::invalid(path, format!("EXR channel name {:?} is used twice", channel.name)));
        }
        let name = Text::new_or_none(channel.name).filter(|_| !channel.name.is_empty()).ok_or_else(|| {
            ImageError::invalid(path, format!("{:?} cannot be an EXR channel name (ASCII, not empty)", channel.name))
        })?;
        check_len(path, width, height, 1, channel.samples.len()).map_err(|e| match e {
            ImageError::Invalid { path, message } => {
                ImageError::Invalid { message: format!("EXR channel {:?}: {message}", channel.name), path }
            }
            e => e,
        })?;
        let samples = match channel.samples {
            ExrSamples::F32(v) => FlatSamples::F32(v.to_vec()),
            ExrSamples::U32(v) => FlatSamples::U32(v.to_vec()),
        };
        list.push(AnyChannel::new(name, samples));
    }

    let encoding = match compression {
        ExrCompression::None => Encoding::UNCOMPRESSED,
        ExrCompression::Zip => Encoding::SMALL_LOSSLESS,
    };
    let layer =
        Layer::new((width as usize, height as usize), LayerAttributes::default(), encoding, AnyChannels::sort(list));
    let image = Image::from_layer(layer);

    // The exr writer needs to seek, so the file is made in memory first.
    let mut bytes = Cursor::new(Vec::new());
    image.write().to_buffered(&mut bytes).map_err(|e| ImageError::Encode {
        path: path.to_path_buf(),
        format: "EXR",
        message: e.to_string(),
    })?;
    let bytes = bytes.into_inner();
    write_atomic(path, |w| w.write_all(&bytes)).map_err(|e| write_error(path, e))
}
