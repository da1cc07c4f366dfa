//! Rectangles of the frame: the window a film holds, a part of a frame (`--tile I/N`,
//! `--region`), and the bands a large render is cut into.
//!
//! A pixel's value depends only on its own coordinates (the tile grid is fixed and the film sums
//! in fixed point), so any rectangle of the frame renders to exactly the pixels the whole frame
//! has there: parts rendered anywhere merge into the single-machine image bit for bit.

use std::fmt;

use super::integrator::TILE;

/// A half-open rectangle of pixels, `x0..x1 × y0..y1`, in frame coordinates (the top-left
/// pixel is `(0, 0)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Region {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl fmt::Display for Region {
    /// `X0,Y0,X1,Y1`, as `--region` takes it.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{},{},{},{}", self.x0, self.y0, self.x1, self.y1)
    }
}

/// Why a part or region does not fit the frame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RegionError(pub String);

impl fmt::Display for RegionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RegionError {}

impl Region {
    /// The whole frame of `width × height` pixels.
    pub fn frame(width: u32, height: u32) -> Region {
        Region {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }

    /// Pixels inside.
    pub fn pixels(&self) -> u64 {
        u64::from(self.width()) * u64::from(self.height())
    }

    /// Whether it holds no pixel.
    pub fn is_empty(&self) -> bool {
        self.pixels() == 0
    }

    /// Whether `other` lies inside it.
    pub fn contains(&self, other: &Region) -> bool {
        self.x0 <= other.x0 && other.x1 <= self.x1 && self.y0 <= other.y0 && other.y1 <= self.y1
    }

    /// The pixels both hold (possibly none).
    pub fn intersect(&self, other: &Region) -> Region {
        let r = Region {
            x0: self.x0.max(other.x0),
            y0: self.y0.max(other.y0),
            x1: self.x1.min(other.x1),
            y1: self.y1.min(other.y1),
        };
        if r.x0 < r.x1 && r.y0 < r.y1 {
            r
        } else {
            Region {
                x0: r.x0,
                y0: r.y0,
                x1: r.x0,
                y1: r.y0,
            }
        }
    }

    /// Part `index` of `count` of a `width × height` frame: whole rows, as equal as can be.
    ///
    /// With no more parts than rows of the fixed tile grid, each part is whole tile rows (so no
    /// tile is cut); with more, each part is whole pixel rows, down to one-pixel strips. Part
    /// `i` of `n` takes rows `⌊i·R/n⌋ .. ⌊(i+1)·R/n⌋` of the `R` units.
    pub fn part(index: u32, count: u32, width: u32, height: u32) -> Result<Region, RegionError> {
        if count == 0 || index >= count {
            return Err(RegionError(format!(
                "part {index}/{count} does not exist: parts are numbered 0 to N-1 of N ≥ 1"
            )));
        }
        if count > height {
            return Err(RegionError(format!(
                "{count} parts cannot split {height} rows: each part is at least one whole row"
            )));
        }
        let tile_rows = height.div_ceil(TILE);
        let (unit, units) = if count <= tile_rows {
            (TILE, tile_rows)
        } else {
            (1, height)
        };
        let edge = |i: u32| {
            let u = (u64::from(i) * u64::from(units) / u64::from(count)) as u32;
            (u.saturating_mul(unit)).min(height)
        };
        Ok(Region {
            x0: 0,
            y0: edge(index),
            x1: width,
            y1: edge(index + 1),
        })
    }

    /// A rectangle checked against a `width × height` frame: non-empty and inside it.
    pub fn checked(self, width: u32, height: u32) -> Result<Region, RegionError> {
        if self.x0 >= self.x1 || self.y0 >= self.y1 {
            return Err(RegionError(format!(
                "the region {self} is empty: it needs X0 < X1 and Y0 < Y1"
            )));
        }
        if !Region::frame(width, height).contains(&self) {
            return Err(RegionError(format!(
                "the region {self} is not inside the {width}×{height} frame"
            )));
        }
        Ok(self)
    }

    /// Cuts it into bands of whole rows, top to bottom, each holding at most `max_pixels`
    /// pixels but at least one tile row: band edges fall on the tile grid, so no tile is cut
    /// that the region itself does not cut.
    pub fn bands(&self, max_pixels: u64) -> impl Iterator<Item = Region> + use<> {
        let rows_fit = (max_pixels / u64::from(self.width().max(1))).min(u64::from(u32::MAX));
        let rows = ((rows_fit as u32) / TILE).max(1) * TILE;
        let r = *self;
        let mut y = r.y0;
        std::iter::from_fn(move || {
            if y >= r.y1 {
                return None;
            }
            // The next tile-grid row edge at least `rows` below `y`'s tile row.
            let end = ((y / TILE).saturating_add(rows / TILE))
                .saturating_mul(TILE)
                .min(r.y1)
                .max(y + 1);
            let band = Region {
                y0: y,
                y1: end,
                ..r
            };
            y = end;
            Some(band)
        })
    }

    /// The tiles of the fixed grid that meet it, clipped to it, row by row.
    pub fn tiles(&self) -> impl Iterator<Item = Region> + use<> {
        let r = *self;
        let rows = (r.y0 / TILE..r.y1.div_ceil(TILE)).map(|t| t * TILE);
        rows.flat_map(move |ty| {
            (r.x0 / TILE..r.x1.div_ceil(TILE)).map(move |tx| {
                let x = tx * TILE;
                Region {
                    x0: x.max(r.x0),
                    y0: ty.max(r.y0),
                    x1: (x + TILE).min(r.x1),
                    y1: (ty + TILE).min(r.y1),
                }
            })
        })
    }
}

impl std::str::FromStr for Region {
    type Err = String;

    /// `X0,Y0,X1,Y1`: four whole numbers.
    fn from_str(text: &str) -> Result<Region, String> {
        let numbers: Vec<&str> = text.split(',').map(str::trim).collect();
        let [x0, y0, x1, y1] = numbers[..] else {
            return Err(format!(
                "`{text}` is not a region: expected X0,Y0,X1,Y1 (four whole numbers)"
            ));
        };
        let n = |s: &str| {
            s.parse::<u32>()
                .map_err(|_| format!("`{s}` in the region `{text}` is not a whole number"))
        };
        Ok(Region {
            x0: n(x0)?,
            y0: n(y0)?,
            x1: n(x1)?,
            y1: n(y1)?,
        })
    }
}

/// `I/N`: part `I` (from 0) of `N`, as `--tile` takes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PartIndex {
    /// Which part, from 0.
    pub index: u32,
    /// How many parts.
    pub count: u32,
}

impl std::str::FromStr for PartIndex {
    type Err = String;

    fn from_str(text: &str) -> Result<PartIndex, String> {
        let bad = || format!("`{text}` is not a part: expected I/N, as in 0/32 (I from 0 to N-1)");
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: u32 = i.trim().parse().map_err(|_| bad())?;
        let count: u32 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(PartIndex { index, count })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The parts of a frame, for every count up to its height, tile it: in order, without gap
    /// or overlap, each part a whole number of rows.
    #[test]
    fn parts_cover_the_frame_exactly() {
        for height in [1u32, 31, 32, 33, 100, 250] {
            let tile_rows = height.div_ceil(TILE);
            for count in 1..=height {
                let mut y = 0;
                for index in 0..count {
                    let p = Region::part(index, count, 7, height).unwrap();
                    assert_eq!((p.x0, p.x1, p.y0), (0, 7, y), "{index}/{count} of {height}");
                    assert!(p.y1 > p.y0, "part {index}/{count} of {height} is empty");
                    if count <= tile_rows && p.y1 != height {
                        assert_eq!(p.y1 % TILE, 0, "{index}/{count} cuts a tile row");
                    }
                    y = p.y1;
                }
                assert_eq!(y, height);
            }
            assert!(Region::part(0, height + 1, 7, height).is_err());
        }
        assert!(Region::part(3, 3, 7, 10).is_err());
    }

    /// 8 tile rows in 3 parts: ⌊8i/3⌋ = 0, 2, 5, 8 tile rows.
    #[test]
    fn parts_by_hand() {
        let rows = |i| {
            let p = Region::part(i, 3, 10, 250).unwrap();
            (p.y0, p.y1)
        };
        assert_eq!(
            [rows(0), rows(1), rows(2)],
            [(0, 64), (64, 160), (160, 250)]
        );
    }

    #[test]
    fn bands_and_tiles_follow_the_grid() {
        let r = Region {
            x0: 5,
            y0: 40,
            x1: 70,
            y1: 200,
        };
        let bands: Vec<_> = r.bands(65 * 64).collect();
        let edges: Vec<_> = bands.iter().map(|b| (b.y0, b.y1)).collect();
        assert_eq!(edges, [(40, 96), (96, 160), (160, 200)]);
        // At least one tile row, however narrow the budget.
        assert_eq!(r.bands(1).next().unwrap().y1, 64);
        let tiles: Vec<_> = bands[0].tiles().collect();
        assert_eq!(tiles.len(), 3 * 2);
        assert_eq!(
            tiles[0],
            Region {
                x0: 5,
                y0: 40,
                x1: 32,
                y1: 64
            }
        );
        assert_eq!(
            tiles[5],
            Region {
                x0: 64,
                y0: 64,
                x1: 70,
                y1: 96
            }
        );
        let area: u64 = r
            .bands(1000)
            .flat_map(|b| b.tiles())
            .map(|t| t.pixels())
            .sum();
        assert_eq!(area, r.pixels());
    }

    #[test]
    fn parsing() {
        assert_eq!(
            "1, 2,3,4".parse::<Region>(),
            Ok(Region {
                x0: 1,
                y0: 2,
                x1: 3,
                y1: 4
            })
        );
        assert!("1,2,3".parse::<Region>().is_err());
        assert!("1,2,3,-4".parse::<Region>().is_err());
        assert_eq!(
            "3/7".parse::<PartIndex>(),
            Ok(PartIndex { index: 3, count: 7 })
        );
        assert!("7/7".parse::<PartIndex>().is_err());
        assert!("0/0".parse::<PartIndex>().is_err());
        assert!(
            Region {
                x0: 0,
                y0: 0,
                x1: 9,
                y1: 4
            }
            .checked(8, 8)
            .is_err()
        );
        assert!(
            Region {
                x0: 2,
                y0: 0,
                x1: 2,
                y1: 4
            }
            .checked(8, 8)
            .is_err()
        );
    }
}
