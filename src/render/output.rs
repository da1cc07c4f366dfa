//! Writing images: PNG, PPM, EXR and HDR by extension, atomically (temporary file + rename).

use std::borrow::Cow;
use std::fmt;
use std::fs::File;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

use image::codecs::hdr::HdrEncoder;
use image::codecs::openexr::OpenExrEncoder;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::codecs::pnm::{PnmEncoder, PnmSubtype, SampleEncoding};
use image::{ExtendedColorType, ImageEncoder, ImageError, Rgb};

use super::film::{Film, Image, OutOfMemory, try_buffer};

/// The output formats, chosen by file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// `.png`: 8-bit, clamped, fast compression.
    Png,
    /// `.ppm`: 8-bit binary pixmap, clamped.
    Ppm,
    /// `.exr`: 32-bit float, unclamped.
    Exr,
    /// `.hdr`: Radiance RGBE, unclamped.
    Hdr,
}

impl Format {
    /// The format for `path`'s extension (case-insensitive), if it is one of the four.
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "png" => Some(Format::Png),
            "ppm" => Some(Format::Ppm),
            "exr" => Some(Format::Exr),
            "hdr" => Some(Format::Hdr),
            _ => None,
        }
    }
}

/// Why an image could not be written. An existing file at the path is left untouched.
#[derive(Debug)]
pub enum OutputError {
    /// The extension is not `.png`, `.ppm`, `.exr` or `.hdr`.
    UnknownExtension(PathBuf),
    /// Creating, writing or renaming the file failed.
    Io(io::Error),
    /// The encoder failed.
    Encode(ImageError),
    /// A buffer of the image's size could not be had.
    OutOfMemory(OutOfMemory),
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OutputError::UnknownExtension(p) => write!(
                f,
                "unknown image format for `{}` (expected .png, .ppm, .exr or .hdr)",
                p.display()
            ),
            OutputError::Io(e) => write!(f, "{e}"),
            OutputError::Encode(e) => write!(f, "cannot encode the image: {e}"),
            OutputError::OutOfMemory(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for OutputError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            OutputError::UnknownExtension(_) => None,
            OutputError::Io(e) => Some(e),
            OutputError::Encode(e) => Some(e),
            OutputError::OutOfMemory(e) => Some(e),
        }
    }
}

impl From<io::Error> for OutputError {
    fn from(e: io::Error) -> Self {
        OutputError::Io(e)
    }
}

impl From<OutOfMemory> for OutputError {
    fn from(e: OutOfMemory) -> Self {
        OutputError::OutOfMemory(e)
    }
}

impl From<ImageError> for OutputError {
    fn from(e: ImageError) -> Self {
        OutputError::Encode(e)
    }
}

/// Something [`write_image`] can write: an [`Image`], or a [`Film`] directly (which skips
/// copying the whole picture into an intermediate f32 image for 8-bit formats).
pub trait Picture {
    /// Width and height in pixels.
    fn size(&self) -> (u32, u32);
    /// 8-bit RGB, clamped to [0, 1], no gamma.
    fn rgb8(&self) -> Result<Vec<u8>, OutOfMemory>;
    /// Linear RGB, unclamped.
    fn rgb_f32(&self) -> Result<Cow<'_, [f32]>, OutOfMemory>;
}

impl Picture for Image {
    fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    fn rgb8(&self) -> Result<Vec<u8>, OutOfMemory> {
        try_buffer(self.rgb.len(), |out| {
            out.extend(self.rgb.iter().map(|&v| crate::render::film::to_u8(v)))
        })
    }

    fn rgb_f32(&self) -> Result<Cow<'_, [f32]>, OutOfMemory> {
        Ok(Cow::Borrowed(&self.rgb))
    }
}

impl Picture for Film {
    fn size(&self) -> (u32, u32) {
        (self.width(), self.height())
    }

    fn rgb8(&self) -> Result<Vec<u8>, OutOfMemory> {
        self.try_to_rgb8()
    }

    fn rgb_f32(&self) -> Result<Cow<'_, [f32]>, OutOfMemory> {
        self.try_to_rgb_f32().map(Cow::Owned)
    }
}

/// Writes `picture` to `path` in the format its extension names.
///
/// The image goes to a temporary file in the same folder, which is renamed over `path` only once
/// it is complete; on any error the temporary file is removed and an existing `path` is left as
/// it was.
pub fn write_image(picture: &impl Picture, path: &Path) -> Result<(), OutputError> {
    let format =
        Format::from_path(path).ok_or_else(|| OutputError::UnknownExtension(path.to_owned()))?;
    // The data is made and checked before the file is created, so a bad picture leaves nothing.
    let size = picture.size();
    let data = match format {
        Format::Png | Format::Ppm => Data::Rgb8(picture.rgb8()?),
        Format::Exr | Format::Hdr => Data::RgbF32(picture.rgb_f32()?),
    };
    check_len(data.len(), size)?;
    crate::atomic::write_file(path, |out| encode(&data, format, size, out))
}

/// An image's pixels, as a format takes them.
enum Data<'a> {
    Rgb8(Vec<u8>),
    RgbF32(Cow<'a, [f32]>),
}

impl Data<'_> {
    fn len(&self) -> usize {
        match self {
            Data::Rgb8(v) => v.len(),
            Data::RgbF32(v) => v.len(),
        }
    }
}

/// Whether `len` channel values fill `size` (the encoders panic otherwise).
fn check_len(len: usize, size: (u32, u32)) -> Result<(), OutputError> {
    if len == 3 * size.0 as usize * size.1 as usize {
        Ok(())
    } else {
        Err(OutputError::Io(io::Error::new(
            io::ErrorKind::InvalidInput,
            "the image's pixel data does not match its size",
        )))
    }
}

/// A writer that keeps the first I/O error it passes on: encoders report a full disk in their
/// own words ("Format error decoding OpenExr: …"), and it should read as what it is.
struct Recording<W> {
    inner: W,
    error: Option<io::Error>,
}

impl<W> Recording<W> {
    fn keep<T>(&mut self, result: io::Result<T>) -> io::Result<T> {
        if let Err(e) = &result
            && self.error.is_none()
        {
            self.error = Some(io::Error::new(e.kind(), e.to_string()));
        }
        result
    }
}

impl<W: io::Write> io::Write for Recording<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let result = self.inner.write(buf);
        self.keep(result)
    }

    fn flush(&mut self) -> io::Result<()> {
        let result = self.inner.flush();
        self.keep(result)
    }
}

impl<W: io::Seek> io::Seek for Recording<W> {
    fn seek(&mut self, pos: io::SeekFrom) -> io::Result<u64> {
        let result = self.inner.seek(pos);
        self.keep(result)
    }
}

fn encode(
    data: &Data<'_>,
    format: Format,
    size: (u32, u32),
    out: &mut BufWriter<&mut File>,
) -> Result<(), OutputError> {
    let mut recording = Recording {
        inner: out,
        error: None,
    };
    let result = encode_to(data, format, size, &mut recording);
    match (result, recording.error) {
        (Err(OutputError::Encode(_)), Some(io)) => Err(OutputError::Io(io)),
        (result, _) => result,
    }
}

fn encode_to(
    data: &Data<'_>,
    format: Format,
    (w, h): (u32, u32),
    out: &mut Recording<&mut BufWriter<&mut File>>,
) -> Result<(), OutputError> {
    match (format, data) {
        (Format::Png, Data::Rgb8(rgb8)) => {
            PngEncoder::new_with_quality(out, CompressionType::Fast, FilterType::Adaptive)
                .write_image(rgb8, w, h, ExtendedColorType::Rgb8)?
        }
        (Format::Ppm, Data::Rgb8(rgb8)) => PnmEncoder::new(out)
            .with_subtype(PnmSubtype::Pixmap(SampleEncoding::Binary))
            .write_image(rgb8, w, h, ExtendedColorType::Rgb8)?,
        (Format::Exr, Data::RgbF32(rgb)) => {
            let bytes = try_buffer(4 * rgb.len(), |b| {
                b.extend(rgb.iter().flat_map(|v| v.to_ne_bytes()))
            })?;
            OpenExrEncoder::new(out).write_image(&bytes, w, h, ExtendedColorType::Rgb32F)?
        }
        (Format::Hdr, Data::RgbF32(rgb)) => {
            let pixels = try_buffer(rgb.len() / 3, |p| {
                p.extend(
                    rgb.chunks_exact(3)
                        .map(|c| Rgb([c[0].max(0.0), c[1].max(0.0), c[2].max(0.0)])),
                )
            })?;
            HdrEncoder::new(out).encode(&pixels, w as usize, h as usize)?
        }
        _ => unreachable!("the data matches the format"),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A full disk is said to be one, whatever the encoder calls it (`/dev/full` fails every
    /// write with ENOSPC).
    #[cfg(target_os = "linux")]
    #[test]
    fn a_full_disk_reads_as_one() {
        let rgb = vec![0.5f32; 3 * 64 * 64];
        for format in [Format::Exr, Format::Png, Format::Hdr] {
            let mut file = File::options().write(true).open("/dev/full").unwrap();
            let mut out = BufWriter::new(&mut file);
            let data = match format {
                Format::Png => Data::Rgb8(vec![128; rgb.len()]),
                _ => Data::RgbF32(Cow::Borrowed(&rgb)),
            };
            let result = encode(&data, format, (64, 64), &mut out)
                .and_then(|()| io::Write::flush(&mut out).map_err(OutputError::Io));
            match result {
                Err(OutputError::Io(e)) => {
                    assert_eq!(e.kind(), io::ErrorKind::StorageFull, "{format:?}")
                }
                other => panic!("{format:?}: {other:?}"),
            }
        }
    }
}
