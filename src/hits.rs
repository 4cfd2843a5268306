//! The first-hit dump, for cross-checking against other renderers.
//!
//! Format: the ASCII line `HITS W H` and a newline, then `W*H` records
//! row-major from the top row, each a little-endian `i32` object ordinal
//! (0-based, file order over `s`, `p`, `pp`, `c`; -1 for a miss) and a
//! little-endian `f32` distance from the eye along the unit ray (-1 for a miss).
//! One ray per pixel centre.

use crate::accel::Hit;
use crate::render::trace_primary;
use crate::sampling::SampleGrid;
use crate::visibility::PrimaryVisibility;

/// The first hit of every pixel centre, row-major from the top.
pub fn pixel_hits(grid: &SampleGrid, primary: &dyn PrimaryVisibility) -> Vec<Option<Hit>> {
    let (w, h) = (grid.lattice_width(), grid.lattice_height());
    let mut all = vec![None; w as usize * h as usize];
    let (tiles, _) = trace_primary(grid, primary, 16, false, false, &|| {});
    for t in tiles {
        for ((a, b), hit) in t.tile.cells().zip(t.hits) {
            all[(b * w + a) as usize] = hit;
        }
    }
    all
}

/// Encodes hits in the dump format.
pub fn encode(width: u32, height: u32, hits: &[Option<Hit>]) -> Vec<u8> {
    let mut out = format!("HITS {width} {height}\n").into_bytes();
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
