//! Regions: a rectangle of an image's pixels, rendered alone so that many
//! machines can share one image (pbrt-v4's `--pixelbounds`, POV-Ray's
//! `+SR/+ER`), and the balanced split of an image into parts for job arrays.
//!
//! A region is half-open, `[x0, x1) x [y0, y1)` in the whole image's own
//! pixel grid (column from the left, row from the top).
//!
//! Invariant, what makes a region's pixels bitwise those of the whole
//! render: a region render traces the **whole-render tiles** that meet the
//! region, each with all of its samples (so even a method whose answer
//! could depend on its neighbours in a packet or a beam sees exactly the
//! rays it sees in the whole render), and shades each of them whole too (so
//! that the shadow cache, which lives for a tile, sees the samples it sees
//! in the whole render), keeping the colours of the region's pixels. A
//! tile's counters, of primary visibility and of shading (a shadow beam's
//! work is the whole tile's), go to the region holding the tile's first
//! (top-left) pixel: so the counters of parts that cover the image once
//! sum to the whole render's.

use crate::limits;
use crate::sampling::Tile;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// A rectangle of pixels, `[x0, x1) x [y0, y1)`, never empty.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Region {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

/// Why a region does not fit an image, or a split cannot be made.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RegionError {
    #[error("the region {region} reaches past the image of {width}x{height} pixels")]
    Outside {
        region: Region,
        width: u32,
        height: u32,
    },
    #[error("part {index} of {parts}: expected a part from 1 to {parts}")]
    NoSuchPart { index: u32, parts: u32 },
    #[error(
        "{parts} parts: an image {height} pixels high splits into at most {height} parts \
         (one row of pixels each)"
    )]
    TooManyParts { parts: u32, height: u32 },
}

impl Region {
    /// The whole image.
    pub fn whole(width: u32, height: u32) -> Region {
        Region {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }

    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }

    /// Pixels in the region.
    pub fn len(&self) -> u64 {
        self.width() as u64 * self.height() as u64
    }

    /// Never true: regions are not empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn contains(&self, x: u32, y: u32) -> bool {
        (self.x0..self.x1).contains(&x) && (self.y0..self.y1).contains(&y)
    }

    /// The place of pixel `(x, y)`, which the region contains, among its
    /// pixels listed row by row from its top row.
    pub fn index(&self, x: u32, y: u32) -> usize {
        (y - self.y0) as usize * self.width() as usize + (x - self.x0) as usize
    }

    /// Whether the region is the whole `width` x `height` image.
    pub fn is_whole(&self, width: u32, height: u32) -> bool {
        *self == Region::whole(width, height)
    }

    /// The pixels both regions hold, if any.
    pub fn intersection(&self, other: &Region) -> Option<Region> {
        let r = Region {
            x0: self.x0.max(other.x0),
            y0: self.y0.max(other.y0),
            x1: self.x1.min(other.x1),
            y1: self.y1.min(other.y1),
        };
        (r.x0 < r.x1 && r.y0 < r.y1).then_some(r)
    }

    /// Refuses a region that reaches past a `width` x `height` image.
    pub fn check_within(&self, width: u32, height: u32) -> Result<(), RegionError> {
        if self.x1 <= width && self.y1 <= height {
            Ok(())
        } else {
            Err(RegionError::Outside {
                region: *self,
                width,
                height,
            })
        }
    }

    /// Part `index` (from 1) of `parts` balanced parts of a `width` x
    /// `height` image rendered in tiles of `tile` pixels: bands of whole
    /// rows of tiles when there are at least as many rows of tiles as parts
    /// (so no tile is traced by two parts), of rows of pixels otherwise.
    pub fn part(
        index: u32,
        parts: u32,
        width: u32,
        height: u32,
        tile: u32,
    ) -> Result<Region, RegionError> {
        if index == 0 || index > parts {
            return Err(RegionError::NoSuchPart { index, parts });
        }
        if parts > height {
            return Err(RegionError::TooManyParts { parts, height });
        }
        let tile_rows = height.div_ceil(tile.max(1));
        let (rows, unit) = if parts <= tile_rows {
            (tile_rows, tile.max(1))
        } else {
            (height, 1)
        };
        let bound = |i: u32| ((i as u64 * rows as u64 / parts as u64) as u32 * unit).min(height);
        Ok(Region {
            x0: 0,
            y0: bound(index - 1),
            x1: width,
            y1: bound(index),
        })
    }

    /// Whether `tile` (in lattice cells, `k` per pixel side) holds a pixel
    /// of the region.
    pub fn meets(&self, tile: &Tile, k: u32) -> bool {
        self.intersection(&Region::pixels_of(tile, k)).is_some()
    }

    /// Whether every pixel of `tile` is in the region.
    pub fn holds(&self, tile: &Tile, k: u32) -> bool {
        let pixels = Region::pixels_of(tile, k);
        self.intersection(&pixels) == Some(pixels)
    }

    /// The pixels `tile`'s cells lie in.
    fn pixels_of(tile: &Tile, k: u32) -> Region {
        Region {
            x0: tile.a0 / k,
            y0: tile.b0 / k,
            x1: tile.a1.div_ceil(k),
            y1: tile.b1.div_ceil(k),
        }
    }

    /// Whether the region holds `tile`'s first pixel, and so its counters.
    pub fn owns(&self, tile: &Tile, k: u32) -> bool {
        self.contains(tile.a0 / k, tile.b0 / k)
    }
}

impl fmt::Display for Region {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{},{},{},{}", self.x0, self.y0, self.x1, self.y1)
    }
}

/// `X0,Y0,X1,Y1`: pixel bounds, half-open, `X0 < X1` and `Y0 < Y1`.
impl FromStr for Region {
    type Err = String;

    fn from_str(s: &str) -> Result<Region, String> {
        let side = limits::MAX_SIDE;
        let numbers: Option<Vec<u32>> = s
            .split(',')
            .map(|t| t.trim().parse::<u32>().ok().filter(|&n| n <= side))
            .collect();
        let expected = || {
            format!(
                "expected X0,Y0,X1,Y1: whole numbers from 0 to {side}, the pixels from column \
                 X0 and row Y0 up to (not including) column X1 and row Y1, found '{s}'"
            )
        };
        match numbers.as_deref() {
            Some(&[x0, y0, x1, y1]) if x0 < x1 && y0 < y1 => Ok(Region { x0, y0, x1, y1 }),
            Some(&[x0, y0, x1, y1]) => Err(format!(
                "the region '{s}' is empty: expected X0 < X1 and Y0 < Y1, found {x0} >= {x1} \
                 or {y0} >= {y1}"
            )),
            _ => Err(expected()),
        }
    }
}

/// `I/N`: the `I`-th (from 1) of `N` parts.
pub fn parse_part(s: &str) -> Result<(u32, u32), String> {
    let parsed = s
        .split_once('/')
        .and_then(|(i, n)| Some((i.trim().parse::<u32>().ok()?, n.trim().parse::<u32>().ok()?)));
    match parsed {
        Some((i, n)) if (1..=n).contains(&i) => Ok((i, n)),
        _ => Err(format!(
            "expected I/N, part I of N with 1 <= I <= N (1/4 to 4/4 for four parts), found '{s}'"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_cover_the_image_once_in_balanced_bands() {
        for (width, height, tile) in [(64, 48, 16), (10, 7, 16), (33, 100, 7), (5, 5, 1)] {
            for parts in 1..=height {
                let mut next = 0;
                let mut sizes = Vec::new();
                for i in 1..=parts {
                    let r = Region::part(i, parts, width, height, tile).unwrap();
                    assert_eq!((r.x0, r.x1, r.y0), (0, width, next));
                    next = r.y1;
                    sizes.push(r.height());
                }
                assert_eq!(next, height);
                let tile_rows = height.div_ceil(tile);
                if parts <= tile_rows {
                    // Bands of whole tile rows, as even as rows allow.
                    let rows: Vec<u32> = sizes.iter().map(|s| s.div_ceil(tile)).collect();
                    assert!(rows.iter().max().unwrap() - rows.iter().min().unwrap() <= 1);
                } else {
                    assert!(sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1);
                }
            }
            assert!(Region::part(1, height + 1, width, height, tile).is_err());
        }
        assert!(Region::part(0, 3, 10, 10, 2).is_err());
        assert!(Region::part(4, 3, 10, 10, 2).is_err());
    }

    #[test]
    fn parses_bounds_and_parts() {
        assert_eq!(
            "1,2,3,4".parse(),
            Ok(Region {
                x0: 1,
                y0: 2,
                x1: 3,
                y1: 4
            })
        );
        for bad in [
            "",
            "1,2,3",
            "1,2,3,4,5",
            "3,0,3,1",
            "0,5,1,2",
            "-1,0,1,1",
            "a,b,c,d",
        ] {
            assert!(bad.parse::<Region>().is_err(), "{bad}");
        }
        assert_eq!(parse_part("2/5"), Ok((2, 5)));
        for bad in ["0/5", "6/5", "1", "1/0", "x/2"] {
            assert!(parse_part(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn tiles_meet_and_belong_to_regions() {
        let region = Region {
            x0: 3,
            y0: 3,
            x1: 5,
            y1: 4,
        };
        // Cells 0..8 with k = 2: pixels 0..4.
        let tile = |a0, b0| Tile {
            a0,
            b0,
            a1: a0 + 8,
            b1: b0 + 8,
        };
        assert!(region.meets(&tile(0, 0), 2));
        assert!(!region.owns(&tile(0, 0), 2));
        assert!(region.meets(&tile(8, 0), 2));
        assert!(!region.meets(&tile(0, 8), 2));
        assert!(Region::whole(4, 4).owns(&tile(0, 0), 2));
        // Held: every pixel of the tile in the region, at the image's
        // edges too (a tile cut short by them), for 1, 2 and 3 cells a side.
        let r = |x0, y0, x1, y1| Region { x0, y0, x1, y1 };
        assert!(Region::whole(4, 4).holds(&tile(0, 0), 2));
        assert!(!region.holds(&tile(0, 0), 2));
        let edge = Tile {
            a0: 6,
            b0: 9,
            a1: 8,
            b1: 12,
        };
        assert!(Region::whole(4, 4).holds(&edge, 3));
        assert!(Region::whole(8, 6).holds(&edge, 2) && !r(0, 0, 8, 5).holds(&edge, 2));
        assert!(Region::whole(8, 12).holds(&edge, 1) && !r(0, 0, 8, 11).holds(&edge, 1));
        assert!(r(6, 9, 8, 12).holds(&edge, 1) && !r(7, 9, 8, 12).holds(&edge, 1));
    }
}
