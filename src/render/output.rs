//! Writing images: PNG, PPM, EXR and HDR by extension, atomically (temporary file + rename).

use std::borrow::Cow;
use std::fmt;
use std::fs::{self, File};
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

use image::codecs::hdr::HdrEncoder;
use image::codecs::openexr::OpenExrEncoder;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::codecs::pnm::{PnmEncoder, PnmSubtype, SampleEncoding};
use image::{ExtendedColorType, ImageEncoder, ImageError, Rgb};

use super::film::{Film, Image};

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
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OutputError::UnknownExtension(p) => write!(
                f,
                "unknown image format for `{}` (expected .png, .ppm, .exr or .hdr)",
                p.display()
            ),
            OutputError::Io(e) => write!(f, "cannot write the image: {e}"),
            OutputError::Encode(e) => write!(f, "cannot encode the image: {e}"),
        }
    }
}

impl std::error::Error for OutputError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            OutputError::UnknownExtension(_) => None,
            OutputError::Io(e) => Some(e),
            OutputError::Encode(e) => Some(e),
        }
    }
}

impl From<io::Error> for OutputError {
    fn from(e: io::Error) -> Self {
        OutputError::Io(e)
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
    fn rgb8(&self) -> Vec<u8>;
    /// Linear RGB, unclamped.
    fn rgb_f32(&self) -> Cow<'_, [f32]>;
}

impl Picture for Image {
    fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    fn rgb8(&self) -> Vec<u8> {
        self.to_rgb8()
    }

    fn rgb_f32(&self) -> Cow<'_, [f32]> {
        Cow::Borrowed(&self.rgb)
    }
}

impl Picture for Film {
    fn size(&self) -> (u32, u32) {
        (self.width(), self.height())
    }

    fn rgb8(&self) -> Vec<u8> {
        self.to_rgb8()
    }

    fn rgb_f32(&self) -> Cow<'_, [f32]> {
        Cow::Owned(self.to_rgb_f32())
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
    let tmp = temp_path(path);
    let result = write_to(picture, format, &tmp).and_then(|()| Ok(fs::rename(&tmp, path)?));
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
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

fn write_to(picture: &impl Picture, format: Format, tmp: &Path) -> Result<(), OutputError> {
    let size = picture.size();
    let (w, h) = size;
    // The data is made and checked before the file is created, so a bad picture leaves nothing.
    let mut out;
    match format {
        Format::Png | Format::Ppm => {
            let rgb8 = picture.rgb8();
            check_len(rgb8.len(), size)?;
            out = BufWriter::new(File::create(tmp)?);
            if format == Format::Png {
                PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Adaptive)
                    .write_image(&rgb8, w, h, ExtendedColorType::Rgb8)?
            } else {
                PnmEncoder::new(&mut out)
                    .with_subtype(PnmSubtype::Pixmap(SampleEncoding::Binary))
                    .write_image(&rgb8, w, h, ExtendedColorType::Rgb8)?
            }
        }
        Format::Exr | Format::Hdr => {
            let rgb = picture.rgb_f32();
            check_len(rgb.len(), size)?;
            out = BufWriter::new(File::create(tmp)?);
            if format == Format::Exr {
                let bytes: Vec<u8> = rgb.iter().flat_map(|v| v.to_ne_bytes()).collect();
                OpenExrEncoder::new(&mut out).write_image(
                    &bytes,
                    w,
                    h,
                    ExtendedColorType::Rgb32F,
                )?
            } else {
                let pixels: Vec<Rgb<f32>> = rgb
                    .chunks_exact(3)
                    .map(|c| Rgb([c[0].max(0.0), c[1].max(0.0), c[2].max(0.0)]))
                    .collect();
                HdrEncoder::new(&mut out).encode(&pixels, w as usize, h as usize)?
            }
        }
    }
    let file = out.into_inner().map_err(|e| e.into_error())?;
    file.sync_all()?;
    Ok(())
}

/// `dir/.name.tmp-PID` next to `path`, so the final rename stays on one file system.
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}
