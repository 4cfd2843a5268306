//! Scan-line enumeration of the samples inside a beam's section
//! (the paper's "finding the rays in a beam"; `docs/design/beam-tracer.md`), into a
//! [`SampleMask`].
//!
//! For each lattice row whose samples can lie in the polygon, the polygon
//! cuts one `x` interval; the lattice columns inside it are the candidates.
//! Columns whose whole cell lies well inside the cut are taken a word at a
//! time; the few candidates near the cut's ends have their exact screen
//! point tested against the polygon grown by `eps`. For the regular pattern
//! a row's samples share one `y`; for the jittered pattern a row is a band of
//! cells, its candidates are taken over the whole band and its sure part is
//! the intersection of the cuts at the band's two lines (the polygon is
//! convex). Invariant: exactly the samples (among those asked about) whose
//! screen point lies in the grown polygon are reported.

use super::convex::{ConvexPolygon, Point};
use super::mask::{span_bits, SampleMask};
use crate::sampling::{SampleGrid, Tile};

/// Slack, in cells, on lattice coordinates computed from screen ones: far
/// above their rounding, far below a cell.
const CELL_MARGIN: f64 = 1e-3;

/// Where a tile's samples can lie: conversions between screen coordinates
/// and the tile's rows and columns (counted from the tile's top-left).
pub struct TileLattice<'g> {
    pub grid: &'g SampleGrid,
    pub tile: Tile,
    /// A sample's lattice coordinate within its cell: `[lo, hi]` offset.
    offsets: (f64, f64),
}

impl<'g> TileLattice<'g> {
    pub fn new(grid: &'g SampleGrid, tile: &Tile) -> TileLattice<'g> {
        let offsets = if grid.jitter_seed.is_some() {
            (0.0, 1.0)
        } else {
            (0.5, 0.5)
        };
        TileLattice {
            grid,
            tile: *tile,
            offsets,
        }
    }

    fn column_of(&self, x: f64) -> f64 {
        let camera = &self.grid.camera;
        (x / camera.pitch + camera.width as f64 / 2.0) * self.grid.k as f64 - self.tile.a0 as f64
    }

    fn row_of(&self, y: f64) -> f64 {
        let camera = &self.grid.camera;
        (camera.height as f64 / 2.0 - y / camera.pitch) * self.grid.k as f64 - self.tile.b0 as f64
    }

    /// Clamps `[first, last]` (lattice indices) to `0..count`; `None` if empty.
    fn clamp(first: f64, last: f64, count: u32) -> Option<(u32, u32)> {
        let (first, last) = (first.max(0.0), last.min(count as f64 - 1.0));
        (first <= last).then_some((first as u32, last as u32))
    }

    /// The indices whose samples can have lattice coordinate in `[lo, hi]`.
    fn meeting(&self, lo: f64, hi: f64, count: u32) -> Option<(u32, u32)> {
        let (lo_offset, hi_offset) = self.offsets;
        TileLattice::clamp(
            (lo - CELL_MARGIN - hi_offset).ceil(),
            (hi + CELL_MARGIN - lo_offset).floor(),
            count,
        )
    }

    /// The indices whose samples surely have lattice coordinate in `(lo, hi)`.
    fn within(&self, lo: f64, hi: f64, count: u32) -> Option<(u32, u32)> {
        let (lo_offset, hi_offset) = self.offsets;
        TileLattice::clamp(
            (lo + CELL_MARGIN - lo_offset).ceil(),
            (hi - CELL_MARGIN - hi_offset).floor(),
            count,
        )
    }

    /// Tile columns (inclusive) whose samples can have `x` in `[x_lo, x_hi]`.
    pub fn columns_meeting(&self, x_lo: f64, x_hi: f64) -> Option<(u32, u32)> {
        self.meeting(
            self.column_of(x_lo),
            self.column_of(x_hi),
            self.tile.width(),
        )
    }

    /// Tile columns (inclusive) whose samples surely have `x` in `(x_lo, x_hi)`.
    pub fn columns_within(&self, x_lo: f64, x_hi: f64) -> Option<(u32, u32)> {
        self.within(
            self.column_of(x_lo),
            self.column_of(x_hi),
            self.tile.width(),
        )
    }

    /// Tile rows (inclusive) whose samples can have `y` in `[y_lo, y_hi]`.
    pub fn rows_meeting(&self, y_lo: f64, y_hi: f64) -> Option<(u32, u32)> {
        self.meeting(self.row_of(y_hi), self.row_of(y_lo), self.tile.height())
    }

    /// `(min, max)` corners of a screen rectangle holding every sample of
    /// these tile columns and rows.
    pub fn rectangle_of(&self, columns: (u32, u32), rows: (u32, u32)) -> (Point, Point) {
        let (lo_offset, hi_offset) = self.offsets;
        let (a0, b0, k) = (self.tile.a0 as f64, self.tile.b0 as f64, self.grid.k);
        let camera = &self.grid.camera;
        let (x_lo, y_hi) = camera.lattice_point(
            a0 + columns.0 as f64 + lo_offset,
            b0 + rows.0 as f64 + lo_offset,
            k,
        );
        let (x_hi, y_lo) = camera.lattice_point(
            a0 + columns.1 as f64 + hi_offset,
            b0 + rows.1 as f64 + hi_offset,
            k,
        );
        ((x_lo, y_lo), (x_hi, y_hi))
    }

    /// The `y` band `[lo, hi]` where the samples of tile row `row` lie.
    fn band(&self, row: u32) -> (f64, f64) {
        let (lo_offset, hi_offset) = self.offsets;
        let b = (self.tile.b0 + row) as f64;
        let y = |offset: f64| {
            self.grid
                .camera
                .lattice_point(0.0, b + offset, self.grid.k)
                .1
        };
        (y(hi_offset), y(lo_offset))
    }
}

/// The samples inside `polygon` grown by `eps`, among those of `within`
/// (every sample of the tile when `None`); `points[slot]` is each sample's
/// screen point.
pub fn samples_inside(
    lattice: &TileLattice,
    points: &[Point],
    polygon: &ConvexPolygon,
    eps: f64,
    within: Option<&SampleMask>,
) -> SampleMask {
    let width = lattice.tile.width();
    let (y_min, y_max) = polygon.y_range();
    let rows = if polygon.is_empty() {
        None
    } else {
        lattice.rows_meeting(y_min - eps, y_max + eps)
    };
    let rows = rows.and_then(|rows| match within {
        None => Some(rows),
        Some(m) => m.held_rows_in(rows),
    });
    let Some((first_row, last_row)) = rows else {
        return SampleMask::empty_rows(width, 0, 0);
    };
    let mut mask = SampleMask::empty_rows(width, first_row, last_row - first_row + 1);
    for row in first_row..=last_row {
        let (band_lo, band_hi) = lattice.band(row);
        let Some((x_lo, x_hi)) = polygon.x_range_in_band(band_lo - eps, band_hi + eps) else {
            continue;
        };
        let Some(candidates) = lattice.columns_meeting(x_lo - eps, x_hi + eps) else {
            continue;
        };
        // The cut held at every y of the band, shrunk by half the tolerance
        // for the rounding of the vertices: its samples are inside for sure.
        let bottom = polygon.x_range_in_band(band_lo, band_lo);
        let top = if band_hi == band_lo {
            bottom
        } else {
            polygon.x_range_in_band(band_hi, band_hi)
        };
        let sure = match (bottom, top) {
            (Some(bottom), Some(top)) => lattice.columns_within(
                bottom.0.max(top.0) + eps / 2.0,
                bottom.1.min(top.1) - eps / 2.0,
            ),
            _ => None,
        };
        for w in candidates.0 / 64..=candidates.1 / 64 {
            let mut doubtful = span_bits(w, candidates.0, candidates.1)
                & within.map_or(u64::MAX, |m| m.word(row, w));
            let mut bits = sure.map_or(0, |(lo, hi)| span_bits(w, lo, hi)) & doubtful;
            doubtful &= !bits;
            while doubtful != 0 {
                let bit = doubtful.trailing_zeros();
                let slot = (row * width + w * 64 + bit) as usize;
                if polygon.contains_widened(points[slot], eps) {
                    bits |= 1 << bit;
                }
                doubtful &= doubtful - 1;
            }
            mask.set_word(row, w, bits);
        }
    }
    mask
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use crate::scene::{Camera, View};

    fn grid(spp: u32, jitter: Option<u64>) -> SampleGrid {
        let view = View {
            from: Vec3::ZERO,
            at: Vec3::new(0.0, 1.0, 0.0),
            up: Vec3::new(0.0, 0.0, 1.0),
            angle_degrees: 50.0,
            hither: 1.0,
            width: 23,
            height: 17,
        };
        SampleGrid::new(Camera::from_view(&view).unwrap(), spp, jitter)
    }

    fn points(grid: &SampleGrid, tile: &Tile) -> Vec<Point> {
        tile.cells().map(|(a, b)| grid.screen_point(a, b)).collect()
    }

    fn slots(mask: &SampleMask) -> Vec<usize> {
        let mut found = Vec::new();
        mask.for_each(|s| found.push(s));
        found
    }

    fn check(grid: &SampleGrid, tile: &Tile, polygon: &ConvexPolygon) {
        let eps = 1e-9;
        let lattice = TileLattice::new(grid, tile);
        let points = points(grid, tile);
        let found = slots(&samples_inside(&lattice, &points, polygon, eps, None));
        let inside: Vec<usize> = (0..tile.len())
            .filter(|&s| polygon.contains_widened(points[s], eps))
            .collect();
        assert_eq!(found, inside, "{polygon:?}");
        // Among a subset: exactly the subset's samples inside.
        let mut every_other = SampleMask::empty_rows(tile.width(), 0, tile.height());
        for row in 0..tile.height() {
            for w in 0..every_other.words_per_row() {
                every_other.set_word(
                    row,
                    w,
                    0x5555_5555_5555_5555 & span_bits(w, 0, tile.width() - 1),
                );
            }
        }
        let among = slots(&samples_inside(
            &lattice,
            &points,
            polygon,
            eps,
            Some(&every_other),
        ));
        let expected: Vec<usize> = inside
            .into_iter()
            .filter(|&s| (s as u32 % tile.width()).is_multiple_of(2))
            .collect();
        assert_eq!(among, expected);
    }

    fn polygons(pitch: f64) -> Vec<ConvexPolygon> {
        vec![
            ConvexPolygon::from_vertices(vec![
                (-0.3, -0.2),
                (0.25, -0.31),
                (0.4, 0.1),
                (0.0, 0.35),
                (-0.35, 0.1),
            ]),
            ConvexPolygon::from_vertices(vec![(-0.01, -0.5), (0.01, -0.5), (0.012, 0.5)]),
            ConvexPolygon::rectangle(-1.0, -1.0, 1.0, 1.0),
            // Exactly through sample rows and columns: regular 1 spp samples
            // sit at multiples of the pitch from the centre.
            ConvexPolygon::rectangle(0.0, 0.0, pitch * 3.0, pitch * 2.0),
            ConvexPolygon::default(),
        ]
    }

    #[test]
    fn every_lattice_point_inside_found_exactly_once() {
        for spp in [1, 4, 16, 36] {
            for jitter in [None, Some(3)] {
                let g = grid(spp, jitter);
                let whole = Tile {
                    a0: 0,
                    b0: 0,
                    a1: g.lattice_width(),
                    b1: g.lattice_height(),
                };
                let part = Tile {
                    a0: 10,
                    b0: 6,
                    a1: 20.min(g.lattice_width()),
                    b1: 14,
                };
                for p in &polygons(g.camera.pitch) {
                    check(&g, &whole, p);
                    check(&g, &part, p);
                }
            }
        }
    }

    #[test]
    fn ranges_hold_every_sample_in_the_interval() {
        for jitter in [None, Some(5)] {
            let g = grid(4, jitter);
            let tile = Tile {
                a0: 8,
                b0: 4,
                a1: 60,
                b1: 50,
            };
            let lattice = TileLattice::new(&g, &tile);
            let points = points(&g, &tile);
            for (lo, hi) in [(-0.2, 0.1), (0.05, 0.0501), (-9.0, 9.0), (3.0, 4.0)] {
                let columns = lattice.columns_meeting(lo, hi);
                let rows = lattice.rows_meeting(lo, hi);
                let within = lattice.columns_within(lo, hi);
                for (s, p) in points.iter().enumerate() {
                    let (column, row) = (s as u32 % tile.width(), s as u32 / tile.width());
                    let held =
                        |r: Option<(u32, u32)>, i: u32| r.is_some_and(|(a, b)| a <= i && i <= b);
                    if (lo..=hi).contains(&p.0) {
                        assert!(held(columns, column));
                    }
                    if (lo..=hi).contains(&p.1) {
                        assert!(held(rows, row));
                    }
                    if held(within, column) {
                        assert!(lo < p.0 && p.0 < hi);
                    }
                }
                let (min, max) =
                    lattice.rectangle_of((0, tile.width() - 1), (0, tile.height() - 1));
                assert!(points
                    .iter()
                    .all(|p| min.0 <= p.0 && p.0 <= max.0 && min.1 <= p.1 && p.1 <= max.1));
            }
        }
    }
}
