//! Primary visibility as a stage of its own: for a tile of samples it
//! produces each sample's first hit, which shading then consumes.
//!
//! Ray-by-ray methods answer it through [`RayByRay`], one
//! [`Accelerator::intersect`] per sample (the rays of a run of samples made
//! before the first of them is traced, so that the square roots and
//! divisions of their directions overlap: the same rays), or one
//! [`Accelerator::intersect_block`] per block of samples for an accelerator
//! with packets; the beam tracer
//! (`crate::beam`) answers the same question for the whole tile at once.
//! A method ([`crate::method`]) pairs one of these with an accelerator for
//! every other ray. Invariant: for each sample, the hit
//! equals `accel.intersect(grid.ray(a, b))` of brute force.

use crate::accel::{Accelerator, Hit};
use crate::sampling::{SampleGrid, Tile};
use crate::stats::TraceStats;

/// What finding one sample's first hit cost, for `--show` pictures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SampleTrace {
    /// Intersection tests plus traversal steps spent on this sample (for
    /// beams: its own tests and individual steps, plus one step per occupied
    /// leaf whose beam enumerated it; empty-leaf steps are shared by the
    /// whole beam and not charged to any sample).
    pub cost: u32,
    /// Identifier of the last beam that carried the sample (0 for ray-by-ray).
    pub beam: u32,
}

pub trait PrimaryVisibility: Sync {
    /// Writes the first hit of every sample of `tile` into `hits` (in the
    /// tile's sample order, `hits.len() == tile.len()`), counting traversal
    /// work into `stats` (the caller counts the rays and the hits). When
    /// `traces` is given (same length), also records what each sample cost.
    fn first_hits(
        &self,
        grid: &SampleGrid,
        tile: &Tile,
        hits: &mut [Option<Hit>],
        stats: &mut TraceStats,
        traces: Option<&mut [SampleTrace]>,
    );
}

/// Primary rays made together before they are traced one by one.
const RAYS_AT_ONCE: usize = 16;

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
        mut traces: Option<&mut [SampleTrace]>,
    ) {
        let (bw, bh) = self.accel.block();
        if (bw, bh) == (1, 1) {
            // The rays made a run at a time before any is traced, so that
            // their independent square roots and divisions overlap (and
            // their directions go four at a time where they can).
            let mut cells = tile.cells();
            let mut points = Vec::with_capacity(RAYS_AT_ONCE);
            let mut directions = Vec::with_capacity(RAYS_AT_ONCE);
            let mut rays = Vec::with_capacity(RAYS_AT_ONCE);
            let camera = &grid.camera;
            let mut i = 0;
            loop {
                points.clear();
                points.extend(
                    cells
                        .by_ref()
                        .take(RAYS_AT_ONCE)
                        .map(|(a, b)| grid.screen_point(a, b)),
                );
                if points.is_empty() {
                    return;
                }
                directions.clear();
                camera.primary_directions_into(&points, &mut directions);
                rays.clear();
                rays.extend(directions.iter().map(|&d| camera.primary_ray_along(d)));
                for ray in &rays {
                    let before = stats.primary;
                    hits[i] = self.accel.intersect(ray, &mut stats.primary);
                    if let Some(traces) = traces.as_deref_mut() {
                        traces[i].cost = stats.primary.work_since(&before);
                    }
                    i += 1;
                }
            }
        }
        // Blocks of bw x bh samples (smaller at the tile's edges), each
        // sample's cost its share of its block's.
        let mut cells = Vec::with_capacity((bw * bh) as usize);
        let mut rays = Vec::with_capacity((bw * bh) as usize);
        let mut block_hits = vec![None; (bw * bh) as usize];
        for b0 in (tile.b0..tile.b1).step_by(bh as usize) {
            for a0 in (tile.a0..tile.a1).step_by(bw as usize) {
                cells.clear();
                cells.extend(
                    (b0..(b0 + bh).min(tile.b1))
                        .flat_map(|b| (a0..(a0 + bw).min(tile.a1)).map(move |a| (a, b))),
                );
                rays.clear();
                rays.extend(cells.iter().map(|&(a, b)| grid.ray(a, b)));
                let before = stats.primary.work();
                let out = &mut block_hits[..cells.len()];
                self.accel.intersect_block(&rays, out, &mut stats.primary);
                let cost = (stats.primary.work() - before) / cells.len() as u64;
                for (&(a, b), hit) in cells.iter().zip(out.iter()) {
                    let slot = tile.slot(a, b);
                    hits[slot] = *hit;
                    if let Some(traces) = traces.as_deref_mut() {
                        traces[slot].cost = cost.min(u32::MAX as u64) as u32;
                    }
                }
            }
        }
    }
}
