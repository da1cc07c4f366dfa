//! OpenEXR files of a frame or of a part of one, written and read block by block.
//!
//! The data window is the part and the display window the whole frame (as pbrt-v4 writes its
//! crops); one attribute says what the pixels were rendered from, so that `rayq merge` can
//! refuse parts that do not belong together. One, because the exr crate keeps custom
//! attributes in a hash map and writes them in its per-process order: with several, the same
//! image would not be the same file twice. Channels are R, G, B as 32-bit floats in
//! scanline blocks of one line, RLE-compressed (lossless), in increasing line order.

use std::fs::File;
use std::io::{BufReader, Seek, Write};
use std::path::{Path, PathBuf};

use exr::block::reader::{AllChunksReader, ChunksReader, SequentialBlockDecompressor};
use exr::block::writer::ChunksWriter;
use exr::block::{BlockIndex, UncompressedBlock};
use exr::math::Vec2;
use exr::meta::attribute::{
    AttributeValue, ChannelDescription, IntegerBounds, LineOrder, SampleType, Text,
};
use exr::meta::header::Header;
use exr::meta::{BlockDescription, MetaData};
use exr::prelude::SmallVec;

use super::encode::each_band;
use super::{BandSource, ImageHeader, OutputError, PartTag};
use crate::render::region::Region;

/// The attribute saying what a part was rendered from: `scene=HEX version=V samples=N`.
pub const PART_ATTRIBUTE: &str = "rayq.part";

impl PartTag {
    /// The attribute's text.
    fn to_text(&self) -> String {
        format!(
            "scene={} version={} samples={}",
            self.scene, self.version, self.samples
        )
    }

    /// The tag an attribute's text gives, if it is one [`PartTag::to_text`] wrote.
    fn from_text(text: &str) -> Option<PartTag> {
        let mut fields = text.split(' ');
        let mut field = |name: &str| fields.next()?.strip_prefix(name)?.strip_prefix('=');
        let tag = PartTag {
            scene: field("scene")?.to_owned(),
            version: field("version")?.to_owned(),
            samples: field("samples")?.parse().ok()?,
        };
        fields.next().is_none().then_some(tag)
    }
}

/// Channels in the file's order (alphabetical, as OpenEXR stores them).
const CHANNELS: [&str; 3] = ["B", "G", "R"];

fn exr_header(header: &ImageHeader) -> Header {
    let w = header.window;
    let channels: SmallVec<[ChannelDescription; 5]> = CHANNELS
        .iter()
        .map(|&name| ChannelDescription::named(name, SampleType::F32))
        .collect();
    let mut h = Header::new(
        Text::from("rgb"),
        (w.width() as usize, w.height() as usize),
        channels,
    )
    .with_encoding(
        exr::compression::Compression::RLE,
        BlockDescription::ScanLines,
        LineOrder::Increasing,
    )
    .with_display_window(IntegerBounds::new(
        (0, 0),
        (header.frame.0 as usize, header.frame.1 as usize),
    ))
    .with_position(Vec2(w.x0 as i32, w.y0 as i32));
    h.own_attributes.layer_name = None;
    if let Some(tag) = &header.tag {
        h.own_attributes.other.insert(
            Text::from(PART_ATTRIBUTE),
            AttributeValue::Text(Text::from(tag.to_text().as_str())),
        );
    }
    h
}

/// Writes the window `source` delivers, one scanline block per row as each band arrives.
pub(super) fn write<W: Write + Seek>(
    header: &ImageHeader,
    source: &mut dyn BandSource,
    out: &mut W,
) -> Result<(), OutputError> {
    let window = header.window;
    let width = window.width() as usize;
    let mut failure = None;
    let mut buffer = Vec::new();
    let headers = std::iter::once(exr_header(header)).collect();
    let written = exr::block::write(out, headers, true, |meta, chunks| {
        let mut compressor = chunks.sequential_blocks_compressor(&meta);
        let result = each_band(window, source, |band, pixels| {
            let rgb = pixels.rgb_f32(&mut buffer)?;
            for (row, pixels) in rgb.chunks_exact(3 * width).enumerate() {
                let y = (band.y0 - window.y0) as usize + row;
                let mut data = Vec::with_capacity(12 * width);
                // B, G, R: each channel's samples for the line in turn, little-endian.
                for channel in [2, 1, 0] {
                    data.extend(
                        pixels
                            .iter()
                            .skip(channel)
                            .step_by(3)
                            .flat_map(|v| v.to_le_bytes()),
                    );
                }
                let block = UncompressedBlock {
                    index: BlockIndex {
                        layer: 0,
                        pixel_position: Vec2(0, y),
                        pixel_size: Vec2(width, 1),
                        level: Vec2(0, 0),
                    },
                    data,
                };
                compressor
                    .compress_block(y, block)
                    .map_err(|e| exr_error(e, "cannot encode the image"))?;
            }
            Ok(())
        });
        result.map_err(|e| {
            failure = Some(e);
            exr::error::Error::Aborted
        })
    });
    match (written, failure) {
        (_, Some(e)) => Err(e),
        (Err(e), None) => Err(exr_error(e, "cannot encode the image")),
        (Ok(()), None) => Ok(()),
    }
}

fn exr_error(e: exr::error::Error, what: &str) -> OutputError {
    match e {
        exr::error::Error::Io(e) => OutputError::Io(e),
        e => OutputError::Encode(format!("{what}: {e}")),
    }
}

/// An EXR file written as [`write`] writes one, read row by row from the top: memory is one
/// block of the file, whatever its size.
pub struct PartReader {
    path: PathBuf,
    header: ImageHeader,
    blocks: SequentialBlockDecompressor<AllChunksReader<BufReader<File>>>,
    /// For each channel in the file's order, its place in an RGB pixel.
    place: Vec<usize>,
    /// A block read but not yet wholly delivered.
    pending: Option<UncompressedBlock>,
    /// The next row to deliver, in frame coordinates.
    next_row: u32,
}

impl PartReader {
    /// Opens `path` and reads its header.
    pub fn open(path: &Path) -> Result<PartReader, OutputError> {
        let reader = open(path)?;
        let header = image_header(path, reader.meta_data())?;
        let exr_header = &reader.meta_data().headers[0];
        if exr_header.line_order != LineOrder::Increasing {
            return Err(OutputError::Part(format!(
                "`{}` does not store its rows top to bottom, as rayq writes parts",
                path.display()
            )));
        }
        let place = exr_header
            .channels
            .list
            .iter()
            .map(|c| match c.name.to_string().as_str() {
                "R" => 0,
                "G" => 1,
                _ => 2,
            })
            .collect();
        let blocks = reader
            .all_chunks(true)
            .map_err(|e| invalid(path, &e))?
            .sequential_decompressor(true);
        Ok(PartReader {
            path: path.to_owned(),
            next_row: header.window.y0,
            header,
            blocks,
            place,
            pending: None,
        })
    }

    /// What the file says of itself.
    pub fn header(&self) -> &ImageHeader {
        &self.header
    }

    /// Copies the file's pixels in the rows of `band` (frame coordinates, the frame's full
    /// width) into `out`, the band's RGB rows. The bands must come top to bottom.
    pub fn read_rows(&mut self, band: Region, out: &mut [f32]) -> Result<(), OutputError> {
        let window = self.header.window;
        let rows = window.intersect(&band);
        if rows.is_empty() {
            return Ok(());
        }
        let band_width = band.width() as usize;
        while self.next_row < rows.y1 {
            let block = match self.pending.take() {
                Some(block) => block,
                None => match self.blocks.next() {
                    Some(block) => block.map_err(|e| invalid(&self.path, &e))?,
                    None => {
                        return Err(OutputError::Part(format!(
                            "`{}` ends at row {} of its rows {}..{}",
                            self.path.display(),
                            self.next_row,
                            window.y0,
                            window.y1
                        )));
                    }
                },
            };
            let first = window.y0 as usize + block.index.pixel_position.y();
            let end = first + block.index.pixel_size.height();
            let next = self.next_row as usize;
            if first > next || end <= next {
                return Err(OutputError::Part(format!(
                    "`{}` holds its rows out of order (row {first} where {next} was next)",
                    self.path.display()
                )));
            }
            let channels = &self.blocks.meta_data().headers[0].channels;
            for line in block.lines(channels) {
                let loc = line.location;
                let y = window.y0 as usize + loc.position.y();
                if y < next || y >= rows.y1 as usize {
                    continue;
                }
                let x = window.x0 as usize + loc.position.x();
                if x + loc.sample_count > band.x1 as usize {
                    return Err(OutputError::Part(format!(
                        "`{}` has a line outside its data window",
                        self.path.display()
                    )));
                }
                let start = (y - band.y0 as usize) * band_width + (x - band.x0 as usize);
                let place = self.place[loc.channel];
                for (i, v) in line.read_samples::<f32>().enumerate() {
                    out[3 * (start + i) + place] = v.map_err(|e| invalid(&self.path, &e))?;
                }
            }
            self.next_row = end.min(rows.y1 as usize) as u32;
            if end > rows.y1 as usize {
                self.pending = Some(block);
            }
        }
        Ok(())
    }
}

fn invalid(path: &Path, e: &exr::error::Error) -> OutputError {
    OutputError::Part(format!("`{}` cannot be read: {e}", path.display()))
}

/// Reads an EXR file's header (not its pixels), as [`write`] wrote it.
pub fn read_header(path: &Path) -> Result<ImageHeader, OutputError> {
    let reader = open(path)?;
    image_header(path, reader.meta_data())
}

fn open(path: &Path) -> Result<exr::block::reader::Reader<BufReader<File>>, OutputError> {
    let file = File::open(path)
        .map_err(|e| OutputError::Part(format!("cannot read `{}`: {e}", path.display())))?;
    exr::block::read(BufReader::new(file), true)
        .map_err(|e| OutputError::Part(format!("`{}` is not an EXR file: {e}", path.display())))
}

/// The frame, window and tag of a single-layer, float RGB EXR.
fn image_header(path: &Path, meta: &MetaData) -> Result<ImageHeader, OutputError> {
    let invalid = |what: String| {
        OutputError::Part(format!(
            "`{}` is not an image rayq wrote: {what}",
            path.display()
        ))
    };
    let [h] = meta.headers.as_slice() else {
        return Err(invalid(format!("it has {} layers", meta.headers.len())));
    };
    if h.deep || h.blocks != BlockDescription::ScanLines {
        return Err(invalid("it is not a flat scanline image".to_owned()));
    }
    let names: Vec<String> = h.channels.list.iter().map(|c| c.name.to_string()).collect();
    let floats = h
        .channels
        .list
        .iter()
        .all(|c| c.sample_type == SampleType::F32);
    if names != CHANNELS || !floats {
        return Err(invalid(format!(
            "its channels are {} where rayq writes B, G, R as 32-bit floats",
            names.join(", ")
        )));
    }
    let display = h.shared_attributes.display_window;
    let data = h.data_window();
    let bounds = |b: IntegerBounds| -> Option<Region> {
        let x0 = u32::try_from(b.position.x()).ok()?;
        let y0 = u32::try_from(b.position.y()).ok()?;
        Some(Region {
            x0,
            y0,
            x1: x0.checked_add(u32::try_from(b.size.x()).ok()?)?,
            y1: y0.checked_add(u32::try_from(b.size.y()).ok()?)?,
        })
    };
    let (Some(frame), Some(window)) = (bounds(display), bounds(data)) else {
        return Err(invalid("its windows have negative coordinates".to_owned()));
    };
    if frame.x0 != 0 || frame.y0 != 0 || !frame.contains(&window) || window.is_empty() {
        return Err(invalid(format!(
            "its data window {window} is not inside its display window {frame}"
        )));
    }
    let tag = match h.own_attributes.other.get(&Text::from(PART_ATTRIBUTE)) {
        Some(AttributeValue::Text(t)) => PartTag::from_text(&t.to_string()),
        _ => None,
    };
    Ok(ImageHeader {
        frame: (frame.x1, frame.y1),
        window,
        tag,
    })
}
