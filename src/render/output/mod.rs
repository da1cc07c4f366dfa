//! Writing images: PNG, PPM, EXR and HDR by extension, atomically (temporary file + rename),
//! band by band as they are rendered, so a poster needs memory for one band, not the frame.

mod encode;
pub mod exr;

use std::borrow::Cow;
use std::fmt;
use std::io;
use std::path::{Path, PathBuf};

use image::ImageError;

use super::RenderError;
use super::film::{Film, Image, OutOfMemory, reserve, to_u8};
use super::region::Region;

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
    Encode(String),
    /// A buffer of the image's size could not be had.
    OutOfMemory(OutOfMemory),
    /// Rendering the pixels failed.
    Render(RenderError),
    /// A part of a frame could not be read, or does not fit with the others.
    Part(String),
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
            OutputError::Render(e) => write!(f, "{e}"),
            OutputError::Part(e) => f.write_str(e),
        }
    }
}

impl std::error::Error for OutputError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            OutputError::UnknownExtension(_) | OutputError::Part(_) | OutputError::Encode(_) => {
                None
            }
            OutputError::Render(e) => Some(e),
            OutputError::Io(e) => Some(e),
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

impl From<RenderError> for OutputError {
    fn from(e: RenderError) -> Self {
        match e {
            RenderError::OutOfMemory(e) => OutputError::OutOfMemory(e),
            e => OutputError::Render(e),
        }
    }
}

impl From<ImageError> for OutputError {
    fn from(e: ImageError) -> Self {
        OutputError::Encode(e.to_string())
    }
}

/// Something [`write_image`] can write: an [`Image`], or a [`Film`] directly.
pub trait Picture {
    /// Width and height in pixels.
    fn size(&self) -> (u32, u32);
    /// Linear RGB, unclamped.
    fn rgb_f32(&self) -> Result<Cow<'_, [f32]>, OutOfMemory>;
}

impl Picture for Image {
    fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    fn rgb_f32(&self) -> Result<Cow<'_, [f32]>, OutOfMemory> {
        Ok(Cow::Borrowed(&self.rgb))
    }
}

impl Picture for Film {
    fn size(&self) -> (u32, u32) {
        (self.width(), self.height())
    }

    fn rgb_f32(&self) -> Result<Cow<'_, [f32]>, OutOfMemory> {
        self.try_to_rgb_f32().map(Cow::Owned)
    }
}

/// What an image file holds: a window of a frame, and for a part of a frame what it was
/// rendered from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ImageHeader {
    /// The whole frame's width and height (an EXR's display window).
    pub frame: (u32, u32),
    /// The pixels the file holds (an EXR's data window); other formats hold only these.
    pub window: Region,
    /// What the pixels were rendered from, written into an EXR as attributes.
    pub tag: Option<PartTag>,
}

impl ImageHeader {
    /// A whole image of `width × height` pixels, untagged.
    pub fn whole(width: u32, height: u32) -> Self {
        ImageHeader {
            frame: (width, height),
            window: Region::frame(width, height),
            tag: None,
        }
    }
}

/// What a part of a frame was rendered from: parts merge only if these agree.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PartTag {
    /// [`crate::scene::Scene::fingerprint`] in hex: the lowered scene with every setting that
    /// changes pixels.
    pub scene: String,
    /// The rayq version that rendered it.
    pub version: String,
    /// Samples per pixel.
    pub samples: u32,
}

/// The pixels of an image's window, delivered band by band from the top: each band is whole
/// rows of the window.
pub trait BandSource {
    /// The next band's rows (in frame coordinates, the window's full width) and pixels, or
    /// `None` after the last.
    fn next_band(&mut self) -> Result<Option<(Region, Pixels<'_>)>, OutputError>;
}

/// A band's pixels, as its source holds them.
#[derive(Clone, Copy, Debug)]
pub enum Pixels<'a> {
    /// Linear RGB, three floats per pixel, row-major.
    Rgb(&'a [f32]),
    /// A film whose window is the band (read without an intermediate copy, in parallel).
    Film(&'a Film),
}

impl Pixels<'_> {
    /// Channel values held.
    fn len(&self) -> usize {
        match self {
            Pixels::Rgb(rgb) => rgb.len(),
            Pixels::Film(film) => 3 * film.width() as usize * film.height() as usize,
        }
    }

    /// 8-bit RGB, clamped, into `out` (cleared first).
    fn rgb8_into(&self, out: &mut Vec<u8>) -> Result<(), OutOfMemory> {
        match self {
            Pixels::Rgb(rgb) => {
                reserve(out, rgb.len())?;
                out.extend(rgb.iter().map(|&v| to_u8(v)));
                Ok(())
            }
            Pixels::Film(film) => film.rgb8_into(out),
        }
    }

    /// Linear RGB: the slice itself, or the film's values copied into `buffer`.
    fn rgb_f32<'b>(&'b self, buffer: &'b mut Vec<f32>) -> Result<&'b [f32], OutOfMemory> {
        match self {
            Pixels::Rgb(rgb) => Ok(rgb),
            Pixels::Film(film) => {
                film.rgb_f32_into(buffer)?;
                Ok(buffer)
            }
        }
    }
}

/// One band: all of a [`Picture`].
struct Whole<'a> {
    window: Region,
    rgb: Cow<'a, [f32]>,
    delivered: bool,
}

impl BandSource for Whole<'_> {
    fn next_band(&mut self) -> Result<Option<(Region, Pixels<'_>)>, OutputError> {
        if std::mem::replace(&mut self.delivered, true) {
            return Ok(None);
        }
        Ok(Some((self.window, Pixels::Rgb(&self.rgb))))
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
    let (w, h) = picture.size();
    let rgb = picture.rgb_f32()?;
    check_len(rgb.len(), Region::frame(w, h))?;
    let header = ImageHeader::whole(w, h);
    let mut source = Whole {
        window: header.window,
        rgb,
        delivered: false,
    };
    write_bands(path, format, &header, &mut source)
}

/// Writes the image `source` delivers to `path`, band by band, atomically as [`write_image`]
/// does: memory is one band (plus what the encoder keeps), whatever the image's size.
pub fn write_bands(
    path: &Path,
    format: Format,
    header: &ImageHeader,
    source: &mut dyn BandSource,
) -> Result<(), OutputError> {
    crate::atomic::write_file(path, |out| encode_bands(format, header, source, out))
}

/// Encodes what `source` delivers into `out`.
fn encode_bands<W: io::Write + io::Seek>(
    format: Format,
    header: &ImageHeader,
    source: &mut dyn BandSource,
    out: W,
) -> Result<(), OutputError> {
    let mut recording = Recording {
        inner: out,
        error: None,
    };
    let result = encode::write(format, header, source, &mut recording);
    // An encoder's own wording of a failed write yields to the I/O error behind it.
    match (result, recording.error) {
        (Err(OutputError::Encode(_) | OutputError::Io(_)), Some(io)) => Err(OutputError::Io(io)),
        (result, _) => {
            result.and_then(|()| io::Write::flush(&mut recording.inner).map_err(OutputError::Io))
        }
    }
}

/// Whether `len` channel values fill `window` (the encoders panic otherwise).
fn check_len(len: usize, window: Region) -> Result<(), OutputError> {
    if len as u64 == 3 * window.pixels() {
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
pub(crate) struct Recording<W> {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A full disk is said to be one, whatever the encoder calls it (`/dev/full` fails every
    /// write with ENOSPC).
    #[cfg(target_os = "linux")]
    #[test]
    fn a_full_disk_reads_as_one() {
        let rgb = vec![0.5f32; 3 * 64 * 64];
        let header = ImageHeader::whole(64, 64);
        for format in [Format::Exr, Format::Png, Format::Hdr, Format::Ppm] {
            let file = std::fs::File::options()
                .write(true)
                .open("/dev/full")
                .unwrap();
            let mut source = Whole {
                window: header.window,
                rgb: Cow::Borrowed(&rgb),
                delivered: false,
            };
            let out = io::BufWriter::new(file);
            match encode_bands(format, &header, &mut source, out) {
                Err(OutputError::Io(e)) => {
                    assert_eq!(e.kind(), io::ErrorKind::StorageFull, "{format:?}")
                }
                other => panic!("{format:?}: {other:?}"),
            }
        }
    }
}
