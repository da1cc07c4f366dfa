//! Joining parts of a frame (`rayq render --tile`, `--region`) into the frame.
//!
//! Parts are checked from their headers before any pixel is read: the same scene fingerprint,
//! rayq version, frame and samples; no two overlapping; no pixel of the frame missing (the
//! error lists the missing rectangles). The frame is then written band by band, each part read
//! row by row as the bands reach it, so memory is one band plus a block of each part being
//! read, whatever the frame's size.

use std::path::{Path, PathBuf};

use super::output::exr::{PartReader, read_header};
use super::output::{BandSource, ImageHeader, OutputError, Pixels};
use super::region::Region;
use crate::limits::MAX_DIMENSION;

/// Most rectangles a missing-pixels error lists.
const LISTED: usize = 8;

/// Parts checked to make up one frame.
#[derive(Debug)]
pub struct Plan {
    /// The frame's header (its window is the whole frame).
    pub header: ImageHeader,
    /// Each part's file and window, by first row then column.
    pub parts: Vec<(PathBuf, Region)>,
}

/// Reads the parts' headers and checks that they make up one frame.
pub fn plan(paths: &[PathBuf]) -> Result<Plan, OutputError> {
    let mut first: Option<(PathBuf, ImageHeader)> = None;
    let mut parts = Vec::new();
    for path in paths {
        let header = read_header(path)?;
        let Some(tag) = &header.tag else {
            return Err(OutputError::Part(format!(
                "`{}` is not a part rayq rendered: it has no `rayq.part` attribute",
                path.display()
            )));
        };
        if let Some((first_path, first)) = &first {
            let first_tag = first.tag.as_ref().expect("checked when it was first");
            let differ = |what: &str, a: &str, b: &str| {
                OutputError::Part(format!(
                    "`{}` and `{}` are parts of different renders: {what} {a} and {b}",
                    first_path.display(),
                    path.display()
                ))
            };
            if first.frame != header.frame {
                let size = |(w, h): (u32, u32)| format!("{w}×{h}");
                return Err(differ(
                    "their frames are",
                    &size(first.frame),
                    &size(header.frame),
                ));
            }
            if first_tag.version != tag.version {
                return Err(differ(
                    "they come from rayq versions",
                    &first_tag.version,
                    &tag.version,
                ));
            }
            if first_tag.samples != tag.samples {
                return Err(differ(
                    "their samples per pixel are",
                    &first_tag.samples.to_string(),
                    &tag.samples.to_string(),
                ));
            }
            if first_tag.scene != tag.scene {
                return Err(differ(
                    "the scene or a setting that changes pixels differs; their fingerprints are",
                    &first_tag.scene,
                    &tag.scene,
                ));
            }
        } else {
            first = Some((path.clone(), header.clone()));
        }
        parts.push((path.clone(), header.window));
    }
    let Some((_, first)) = first else {
        return Err(OutputError::Part("no parts to merge".to_owned()));
    };
    let (w, h) = first.frame;
    if w > MAX_DIMENSION || h > MAX_DIMENSION {
        return Err(OutputError::Part(format!(
            "the parts' frame is {w}×{h}, larger than the {MAX_DIMENSION}×{MAX_DIMENSION} rayq renders"
        )));
    }
    parts.sort_by_key(|(_, w)| (w.y0, w.x0));
    let frame = Region::frame(first.frame.0, first.frame.1);
    check_coverage(frame, &parts)?;
    Ok(Plan {
        header: ImageHeader {
            frame: first.frame,
            window: frame,
            tag: first.tag,
        },
        parts,
    })
}

/// Checks that the windows cover `frame` exactly: no overlap, no gap.
///
/// The frame is cut into slabs of rows at every window's top and bottom edge; within a slab
/// the same windows span every row, so a slab's overlaps and gaps are those of one row.
fn check_coverage(frame: Region, parts: &[(PathBuf, Region)]) -> Result<(), OutputError> {
    let mut edges: Vec<u32> = parts
        .iter()
        .flat_map(|(_, w)| [w.y0, w.y1])
        .chain([frame.y0, frame.y1])
        .collect();
    edges.sort_unstable();
    edges.dedup();
    let mut missing: Vec<Region> = Vec::new();
    // The windows spanning the current slab; `parts` is sorted by top row.
    let mut active: Vec<(Region, &Path)> = Vec::new();
    let mut next = 0;
    for slab in edges.windows(2) {
        let (y0, y1) = (slab[0], slab[1]);
        active.retain(|(w, _)| w.y1 > y0);
        while let Some((path, w)) = parts.get(next).filter(|(_, w)| w.y0 <= y0) {
            active.push((*w, path.as_path()));
            next += 1;
        }
        let mut spans: Vec<(u32, u32, &Path)> =
            active.iter().map(|(w, p)| (w.x0, w.x1, *p)).collect();
        spans.sort_unstable_by_key(|s| (s.0, s.1));
        let mut x = frame.x0;
        let mut previous: Option<&Path> = None;
        for (x0, x1, path) in spans {
            if x0 < x {
                return Err(OutputError::Part(format!(
                    "`{}` and `{}` overlap at pixel ({x0}, {y0})",
                    previous.map_or(path, |p| p).display(),
                    path.display()
                )));
            }
            if x0 > x {
                missing.push(Region {
                    x0: x,
                    y0,
                    x1: x0,
                    y1,
                });
            }
            x = x1;
            previous = Some(path);
        }
        if x < frame.x1 {
            missing.push(Region {
                x0: x,
                y0,
                x1: frame.x1,
                y1,
            });
        }
    }
    if missing.is_empty() {
        return Ok(());
    }
    // Rectangles one above another with the same columns are one rectangle.
    let mut joined: Vec<Region> = Vec::new();
    for m in missing {
        match joined
            .iter_mut()
            .find(|j| j.y1 == m.y0 && j.x0 == m.x0 && j.x1 == m.x1)
        {
            Some(j) => j.y1 = m.y1,
            None => joined.push(m),
        }
    }
    let pixels: u64 = joined.iter().map(Region::pixels).sum();
    let mut list: Vec<String> = joined.iter().take(LISTED).map(|r| r.to_string()).collect();
    if joined.len() > LISTED {
        list.push(format!("and {} more", joined.len() - LISTED));
    }
    Err(OutputError::Part(format!(
        "the parts leave {pixels} pixels of the {}×{} frame uncovered, in these rectangles \
         (X0,Y0,X1,Y1, as `rayq render --region` takes them): {}",
        frame.width(),
        frame.height(),
        list.join("; ")
    )))
}

/// The frame's bands, read from the parts of a [`Plan`].
pub struct MergedBands<'a> {
    plan: &'a Plan,
    bands: Vec<Region>,
    next: usize,
    /// Parts being read: those whose rows the bands have reached and not passed.
    open: Vec<PartReader>,
    /// The next part (in the plan's order) not yet opened.
    next_part: usize,
    rgb: Vec<f32>,
}

impl<'a> MergedBands<'a> {
    /// Bands of at most `band_pixels` pixels (at least one tile row).
    pub fn new(plan: &'a Plan, band_pixels: u64) -> Self {
        MergedBands {
            plan,
            bands: plan.header.window.bands(band_pixels).collect(),
            next: 0,
            open: Vec::new(),
            next_part: 0,
            rgb: Vec::new(),
        }
    }
}

impl BandSource for MergedBands<'_> {
    fn next_band(&mut self) -> Result<Option<(Region, Pixels<'_>)>, OutputError> {
        let Some(&band) = self.bands.get(self.next) else {
            return Ok(None);
        };
        self.next += 1;
        self.open.retain(|part| part.header().window.y1 > band.y0);
        while let Some((path, window)) = self.plan.parts.get(self.next_part) {
            if window.y0 >= band.y1 {
                break;
            }
            let part = PartReader::open(path)?;
            if part.header().window != *window {
                return Err(OutputError::Part(format!(
                    "`{}` changed while it was being merged",
                    path.display()
                )));
            }
            self.open.push(part);
            self.next_part += 1;
        }
        let n = 3 * band.pixels() as usize;
        super::film::reserve(&mut self.rgb, n)?;
        self.rgb.resize(n, 0.0);
        for part in &mut self.open {
            part.read_rows(band, &mut self.rgb)?;
        }
        Ok(Some((band, Pixels::Rgb(&self.rgb))))
    }
}
