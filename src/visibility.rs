//! Primary visibility as a stage of its own: for a tile of samples it
//! produces each sample's first hit, which shading then consumes.
//!
//! Ray-by-ray methods answer it through [`RayByRay`], one
//! [`Accelerator::intersect`] per sample; the beam tracer answers the same
//! question for the whole tile at once. Invariant: for each sample, the hit
//! equals `accel.intersect(grid.ray(a, b))` of brute force.

use crate::accel::{Accelerator, Hit};
use crate::render::sampling::{SampleGrid, Tile};
use crate::stats::TraceStats;

pub trait PrimaryVisibility: Sync {
    /// Writes the first hit of every sample of `tile` into `hits` (in the
    /// tile's sample order, `hits.len() == tile.len()`), counting traversal work into `stats` (the
    /// caller counts the rays and the hits).
    fn first_hits(
        &self,
        grid: &SampleGrid,
        tile: &Tile,
        hits: &mut [Option<Hit>],
        stats: &mut TraceStats,
    );
}

/// Primary visibility one ray at a time through an accelerator.
pub struct RayByRay<'a> {
    pub accel: &'a dyn Accelerator,
}

impl PrimaryVisibility for RayByRay<'_> {
    fn first_hits(
        &self,
        grid: &SampleGrid,
        tile: &Tile,
        hits: &mut [Option<Hit>],
        stats: &mut TraceStats,
    ) {
        for ((a, b), slot) in tile.cells().zip(hits.iter_mut()) {
            *slot = self.accel.intersect(&grid.ray(a, b), &mut stats.primary);
        }
    }
}
