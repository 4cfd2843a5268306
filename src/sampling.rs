//! Sampling patterns on the screen lattice, and the tiles that split it.
//!
//! With `spp = k*k` samples per pixel the image has a lattice of `W*k` by
//! `H*k` sub-pixel cells; cell `(a, b)` (column from the left, row from the
//! top) holds one sample, at its centre for the regular pattern or at a
//! seeded random point of the cell for the jittered (stratified) one. The
//! jitter of a cell is a hash of the seed and the cell, so it does not depend
//! on tiles, threads or order. Invariant: every stage asks
//! [`SampleGrid::screen_point`] for a sample's position.

use crate::math::Ray;
use crate::random::mix;
use crate::scene::Camera;

#[derive(Clone, Debug)]
pub struct SampleGrid {
    pub camera: Camera,
    /// Samples per pixel side (`spp = k * k`).
    pub k: u32,
    /// Seed of the jittered pattern, `None` for the regular one.
    pub jitter_seed: Option<u64>,
}

/// A rectangle of lattice cells `[a0, a1) x [b0, b1)`; its samples are listed
/// row by row from the top, left to right.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    pub a0: u32,
    pub b0: u32,
    pub a1: u32,
    pub b1: u32,
}

impl Tile {
    pub fn width(&self) -> u32 {
        self.a1 - self.a0
    }

    pub fn height(&self) -> u32 {
        self.b1 - self.b0
    }

    pub fn len(&self) -> usize {
        self.width() as usize * self.height() as usize
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Index of cell `(a, b)` in the tile's sample order.
    pub fn slot(&self, a: u32, b: u32) -> usize {
        (b - self.b0) as usize * self.width() as usize + (a - self.a0) as usize
    }

    /// The cell of slot `slot` (the inverse of [`Tile::slot`]).
    pub fn cell(&self, slot: usize) -> (u32, u32) {
        let w = self.width() as usize;
        (self.a0 + (slot % w) as u32, self.b0 + (slot / w) as u32)
    }

    /// The tile's cells in sample order.
    pub fn cells(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        (self.b0..self.b1).flat_map(move |b| (self.a0..self.a1).map(move |a| (a, b)))
    }
}

impl SampleGrid {
    pub fn new(camera: Camera, spp: u32, jitter_seed: Option<u64>) -> SampleGrid {
        let k = (spp as f64).sqrt().round().max(1.0) as u32;
        SampleGrid {
            camera,
            k,
            jitter_seed,
        }
    }

    pub fn lattice_width(&self) -> u32 {
        self.camera.width * self.k
    }

    pub fn lattice_height(&self) -> u32 {
        self.camera.height * self.k
    }

    /// Offset in `[0, 1)^2` of the sample inside cell `(a, b)`.
    pub fn offset(&self, a: u32, b: u32) -> (f64, f64) {
        match self.jitter_seed {
            None => (0.5, 0.5),
            Some(seed) => {
                let h = mix(seed ^ mix(((a as u64) << 32) | b as u64));
                let unit = |bits: u64| (bits >> 11) as f64 / (1u64 << 53) as f64;
                (unit(h), unit(mix(h)))
            }
        }
    }

    /// The screen point of the sample in cell `(a, b)`.
    pub fn screen_point(&self, a: u32, b: u32) -> (f64, f64) {
        let (da, db) = self.offset(a, b);
        self.camera
            .lattice_point(a as f64 + da, b as f64 + db, self.k)
    }

    /// The screen points of a tile's samples, in its sample order, into
    /// `points` (cleared first; for the regular pattern a column's `x` and a
    /// row's `y` are computed once: the same values, since each depends on
    /// one coordinate only).
    pub fn screen_points_into(&self, tile: &Tile, points: &mut Vec<(f64, f64)>) {
        points.clear();
        if self.jitter_seed.is_some() {
            points.extend(tile.cells().map(|(a, b)| self.screen_point(a, b)));
            return;
        }
        let xs: Vec<f64> = (tile.a0..tile.a1)
            .map(|a| self.screen_point(a, tile.b0).0)
            .collect();
        for b in tile.b0..tile.b1 {
            let y = self.screen_point(tile.a0, b).1;
            points.extend(xs.iter().map(|&x| (x, y)));
        }
    }

    /// The primary ray of the sample in cell `(a, b)`.
    pub fn ray(&self, a: u32, b: u32) -> Ray {
        let (x, y) = self.screen_point(a, b);
        self.camera.primary_ray(x, y)
    }

    /// Tiles of `pixels x pixels` pixels covering the image, row by row.
    pub fn tiles(&self, pixels: u32) -> Vec<Tile> {
        let side = pixels.max(1) * self.k;
        let (w, h) = (self.lattice_width(), self.lattice_height());
        let mut tiles = Vec::new();
        for b0 in (0..h).step_by(side as usize) {
            for a0 in (0..w).step_by(side as usize) {
                tiles.push(Tile {
                    a0,
                    b0,
                    a1: (a0 + side).min(w),
                    b1: (b0 + side).min(h),
                });
            }
        }
        tiles
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn screen_points_are_the_samples_points() {
        let view = crate::scene::View {
            from: crate::math::Vec3::ZERO,
            at: crate::math::Vec3::new(0.0, 1.0, 0.0),
            up: crate::math::Vec3::new(0.0, 0.0, 1.0),
            angle_degrees: 40.0,
            hither: 0.0,
            width: 21,
            height: 13,
        };
        let camera = Camera::from_view(&view).unwrap();
        for jitter in [None, Some(4)] {
            let grid = SampleGrid::new(camera.clone(), 9, jitter);
            let tile = Tile {
                a0: 5,
                b0: 7,
                a1: 31,
                b1: 20,
            };
            let expected: Vec<(f64, f64)> =
                tile.cells().map(|(a, b)| grid.screen_point(a, b)).collect();
            let mut points = vec![(1.0, 2.0)];
            grid.screen_points_into(&tile, &mut points);
            assert_eq!(points, expected);
        }
    }

    use super::*;
    use crate::math::Vec3;
    use crate::scene::View;

    fn grid(spp: u32, jitter: Option<u64>) -> SampleGrid {
        let view = View {
            from: Vec3::ZERO,
            at: Vec3::new(0.0, 0.0, -1.0),
            up: Vec3::new(0.0, 1.0, 0.0),
            angle_degrees: 60.0,
            hither: 1.0,
            width: 10,
            height: 7,
        };
        SampleGrid::new(Camera::from_view(&view).unwrap(), spp, jitter)
    }

    #[test]
    fn tiles_cover_the_lattice_once() {
        let g = grid(4, None);
        let mut seen = vec![0u8; (g.lattice_width() * g.lattice_height()) as usize];
        for tile in g.tiles(3) {
            for (a, b) in tile.cells() {
                seen[(b * g.lattice_width() + a) as usize] += 1;
            }
        }
        assert!(seen.iter().all(|&n| n == 1));
    }

    #[test]
    fn jitter_stays_in_its_cell_and_is_reproducible() {
        let g = grid(16, Some(7));
        for (a, b) in [(0, 0), (3, 9), (39, 27)] {
            let (da, db) = g.offset(a, b);
            assert!((0.0..1.0).contains(&da) && (0.0..1.0).contains(&db));
            assert_eq!(g.offset(a, b), (da, db));
        }
        assert_ne!(g.offset(1, 2), grid(16, Some(8)).offset(1, 2));
    }
}
