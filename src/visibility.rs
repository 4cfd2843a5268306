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
use crate::math::{Ray, Vec3};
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

/// Room for the primary rays of a run of samples.
#[derive(Default)]
struct RayBatch {
    points: Vec<(f64, f64)>,
    directions: Vec<Vec3>,
    rays: Vec<Ray>,
}

impl RayBatch {
    /// The primary rays of the samples in `cells` (lattice positions), their
    /// directions made together ([`crate::scene::Camera::primary_directions_into`]).
    fn make(&mut self, grid: &SampleGrid, cells: impl Iterator<Item = (u32, u32)>) -> &[Ray] {
        self.points.clear();
        self.points
            .extend(cells.map(|(a, b)| grid.screen_point(a, b)));
        self.directions.clear();
        let camera = &grid.camera;
        camera.primary_directions_into(&self.points, &mut self.directions);
        self.rays.clear();
        let rays = self.directions.iter().map(|&d| camera.primary_ray_along(d));
        self.rays.extend(rays);
        &self.rays
    }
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
        mut traces: Option<&mut [SampleTrace]>,
    ) {
        let (bw, bh) = self.accel.block();
        if (bw, bh) == (1, 1) {
            // The rays made a run at a time before any is traced, so that
            // their independent square roots and divisions overlap.
            let mut cells = tile.cells();
            let mut batch = RayBatch::default();
            let mut i = 0;
            loop {
                let rays = batch.make(grid, cells.by_ref().take(RAYS_AT_ONCE));
                if rays.is_empty() {
                    return;
                }
                for ray in rays {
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
        let mut batch = RayBatch::default();
        let mut block_hits = vec![None; (bw * bh) as usize];
        for b0 in (tile.b0..tile.b1).step_by(bh as usize) {
            for a0 in (tile.a0..tile.a1).step_by(bw as usize) {
                cells.clear();
                cells.extend(
                    (b0..(b0 + bh).min(tile.b1))
                        .flat_map(|b| (a0..(a0 + bw).min(tile.a1)).map(move |a| (a, b))),
                );
                let rays = batch.make(grid, cells.iter().copied());
                let before = stats.primary.work();
                let out = &mut block_hits[..cells.len()];
                self.accel.intersect_block(rays, out, &mut stats.primary);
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
