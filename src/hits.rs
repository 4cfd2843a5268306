//! The first-hit dump, for cross-checking renderers.
//!
//! Format: the ASCII line `HITS W H` and a newline, then `W*H` records
//! row-major from the top row, each a little-endian `i32` object ordinal
//! (0-based, file order over `s`, `p`, `pp`, `c`; -1 for a miss) and a
//! little-endian `f32` distance from the eye along the unit ray (-1 for a miss).
//! One ray per pixel centre. The dump of a region of a `W x H` image has the
//! line `HITS W H X0 Y0 X1 Y1` and the records of the region's pixels,
//! row-major from its top row: each that pixel's record in the whole dump.

use crate::accel::Hit;
use crate::render::region::Region;
use crate::render::{region_tiles, trace_tiles};
use crate::sampling::SampleGrid;
use crate::visibility::PrimaryVisibility;

/// The side of the tiles the dump is traced in (one sample per pixel).
pub const TILE: u32 = crate::render::default_tile(1);

/// The first hit of every pixel centre, row-major from the top.
pub fn pixel_hits(grid: &SampleGrid, primary: &dyn PrimaryVisibility) -> Vec<Option<Hit>> {
    let whole = Region::whole(grid.lattice_width(), grid.lattice_height());
    region_hits(grid, primary, &whole)
}

/// The first hit of every pixel centre of `region`, row-major from its top
/// row, traced in the tiles of the whole image that meet it.
pub fn region_hits(
    grid: &SampleGrid,
    primary: &dyn PrimaryVisibility,
    region: &Region,
) -> Vec<Option<Hit>> {
    let mut all = vec![None; region.len() as usize];
    let tiles = region_tiles(grid, TILE, region);
    for (t, _) in trace_tiles(grid, primary, tiles, false, false, &|| {}) {
        for ((a, b), hit) in t.tile.cells().zip(t.hits) {
            if region.contains(a, b) {
                all[region.index(a, b)] = hit;
            }
        }
    }
    all
}

/// Encodes the hits of `region` of a `width` x `height` image in the dump
/// format.
pub fn encode(width: u32, height: u32, region: &Region, hits: &[Option<Hit>]) -> Vec<u8> {
    let mut out = if region.is_whole(width, height) {
        format!("HITS {width} {height}\n")
    } else {
        let Region { x0, y0, x1, y1 } = region;
        format!("HITS {width} {height} {x0} {y0} {x1} {y1}\n")
    }
    .into_bytes();
    out.reserve(hits.len() * 8);
    for hit in hits {
        let (object, t) = match hit {
            Some(h) => (h.object as i32, h.t as f32),
            None => (-1, -1.0),
        };
        out.extend_from_slice(&object.to_le_bytes());
        out.extend_from_slice(&t.to_le_bytes());
    }
    out
}
