//! The encoders, fed band by band: PNG rows through the `png` crate's stream writer, PPM rows
//! after its one-line header, Radiance HDR scanlines, EXR scanline blocks (`exr.rs`).

use std::io::{Seek, Write};

use image::Rgb;
use image::codecs::hdr::HdrEncoder;

use super::{BandSource, Format, ImageHeader, OutputError, Pixels, check_len};
use crate::render::region::Region;

/// Encodes every band of `source` into `out` as `format`.
pub(super) fn write<W: Write + Seek>(
    format: Format,
    header: &ImageHeader,
    source: &mut dyn BandSource,
    out: &mut W,
) -> Result<(), OutputError> {
    match format {
        Format::Png => png(header.window, source, out),
        Format::Ppm => ppm(header.window, source, out),
        Format::Hdr => hdr(header.window, source, out),
        Format::Exr => super::exr::write(header, source, out),
    }
}

/// Calls `each` with every band of `source`, checking that together they are the window's
/// rows in order, whole and each once.
pub(super) fn each_band(
    window: Region,
    source: &mut dyn BandSource,
    mut each: impl FnMut(Region, Pixels<'_>) -> Result<(), OutputError>,
) -> Result<(), OutputError> {
    let mut y = window.y0;
    while let Some((band, pixels)) = source.next_band()? {
        if band.x0 != window.x0 || band.x1 != window.x1 || band.y0 != y || band.y1 > window.y1 {
            return Err(OutputError::Part(format!(
                "the band {band} does not continue the window {window} at row {y}"
            )));
        }
        check_len(pixels.len(), band)?;
        each(band, pixels)?;
        y = band.y1;
    }
    if y != window.y1 {
        return Err(OutputError::Part(format!(
            "the image's rows ended at {y}, before the window {window} did"
        )));
    }
    Ok(())
}

fn png_error(e: png::EncodingError) -> OutputError {
    match e {
        png::EncodingError::IoError(e) => OutputError::Io(e),
        e => OutputError::Encode(e.to_string()),
    }
}

/// 8-bit RGB PNG, fast compression, adaptive filters, clamped (as [`to_u8`] says).
fn png<W: Write>(
    window: Region,
    source: &mut dyn BandSource,
    out: &mut W,
) -> Result<(), OutputError> {
    let mut encoder = png::Encoder::new(out, window.width(), window.height());
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::Filter::Adaptive);
    let mut writer = encoder.write_header().map_err(png_error)?;
    let mut stream = writer.stream_writer().map_err(png_error)?;
    let mut rgb8 = Vec::new();
    each_band(window, source, |_, pixels| {
        pixels.rgb8_into(&mut rgb8)?;
        stream.write_all(&rgb8).map_err(OutputError::Io)
    })?;
    stream.finish().map_err(png_error)?;
    writer.finish().map_err(png_error)
}

/// Binary PPM (`P6`, maxval 255), clamped: the header is one line of text, the rows follow.
fn ppm<W: Write>(
    window: Region,
    source: &mut dyn BandSource,
    out: &mut W,
) -> Result<(), OutputError> {
    write!(out, "P6\n{} {}\n255\n", window.width(), window.height())?;
    let mut rgb8 = Vec::new();
    each_band(window, source, |_, pixels| {
        pixels.rgb8_into(&mut rgb8)?;
        out.write_all(&rgb8).map_err(OutputError::Io)
    })
}

/// Radiance RGBE (`32-bit_rle_rgbe`), negative values as 0. Every scanline of the format
/// stands alone (Ward, "Real Pixels", Graphics Gems II), so each band is encoded by the
/// `image` crate's encoder as an image of its own, and its scanlines, after that image's
/// header, follow one header for the whole window.
fn hdr<W: Write>(
    window: Region,
    source: &mut dyn BandSource,
    out: &mut W,
) -> Result<(), OutputError> {
    let w = window.width();
    write!(
        out,
        "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {} +X {w}\n",
        window.height()
    )?;
    let mut pixels = Vec::new();
    let mut encoded = Vec::new();
    let mut buffer = Vec::new();
    each_band(window, source, |band, band_pixels| {
        let rgb = band_pixels.rgb_f32(&mut buffer)?;
        pixels.clear();
        pixels.extend(
            rgb.chunks_exact(3)
                .map(|c| Rgb([c[0].max(0.0), c[1].max(0.0), c[2].max(0.0)])),
        );
        encoded.clear();
        HdrEncoder::new(&mut encoded)
            .encode(&pixels, w as usize, band.height() as usize)
            .map_err(|e| OutputError::Encode(e.to_string()))?;
        let end_of_header = format!("\n\n-Y {} +X {w}\n", band.height());
        let start = encoded
            .windows(end_of_header.len())
            .position(|s| s == end_of_header.as_bytes())
            .ok_or_else(|| {
                OutputError::Encode("the HDR encoder wrote no resolution line".to_owned())
            })?;
        out.write_all(&encoded[start + end_of_header.len()..])
            .map_err(OutputError::Io)
    })
}
