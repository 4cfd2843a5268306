//! The renderer: primary visibility for every tile, then Whitted shading of
//! every sample, then a box filter into pixels.
//!
//! Tiles run in parallel on rayon's current pool; each keeps its own
//! counters, and results are gathered in tile order, so the image and the
//! counters are the same for every thread count.

pub mod image;
pub mod sampling;
pub mod whitted;

use crate::accel::{Accelerator, Hit};
use crate::math::Vec3;
use crate::scene::{Camera, CameraError, Scene};
use crate::stats::TraceStats;
use crate::visibility::PrimaryVisibility;
use image::Image;
use rayon::prelude::*;
use sampling::{SampleGrid, Tile};
use std::time::Instant;
use whitted::Whitted;

/// How to render.
#[derive(Clone, Debug)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// Samples per pixel, a square `k * k`.
    pub spp: u32,
    /// Seed of the jittered pattern; `None` for the regular lattice.
    pub jitter_seed: Option<u64>,
    /// Longest chain of rays, primary ray included.
    pub max_depth: u32,
    /// Side of a screen tile in pixels.
    pub tile_pixels: u32,
}

impl RenderSettings {
    /// The scene's own resolution, one sample per pixel, depth 5.
    pub fn for_scene(scene: &Scene) -> RenderSettings {
        RenderSettings {
            width: scene.view.width,
            height: scene.view.height,
            spp: 1,
            jitter_seed: None,
            max_depth: 5,
            tile_pixels: 16,
        }
    }

    pub fn sample_grid(&self, scene: &Scene) -> Result<SampleGrid, CameraError> {
        let camera = Camera::new(&scene.view, self.width, self.height)?;
        Ok(SampleGrid::new(camera, self.spp, self.jitter_seed))
    }
}

/// A rendered image with what it cost.
#[derive(Clone, Debug)]
pub struct RenderOutput {
    pub image: Image,
    pub stats: TraceStats,
    pub primary_seconds: f64,
    pub shading_seconds: f64,
}

/// A tile with the first hit of each of its samples, in the tile's sample order.
pub type TileHits = (Tile, Vec<Option<Hit>>);

/// The first hits of every tile of `grid`, in tile order, with their counters.
pub fn trace_primary(
    grid: &SampleGrid,
    primary: &dyn PrimaryVisibility,
    tile_pixels: u32,
    progress: &(dyn Fn() + Sync),
) -> (Vec<TileHits>, TraceStats) {
    let traced: Vec<(Tile, Vec<Option<Hit>>, TraceStats)> = grid
        .tiles(tile_pixels)
        .into_par_iter()
        .map(|tile| {
            let mut stats = TraceStats::default();
            let mut hits = vec![None; tile.len()];
            primary.first_hits(grid, &tile, &mut hits, &mut stats);
            stats.primary.rays += tile.len() as u64;
            stats.primary_hits += hits.iter().filter(|h| h.is_some()).count() as u64;
            progress();
            (tile, hits, stats)
        })
        .collect();
    let mut total = TraceStats::default();
    let tiles = traced
        .into_iter()
        .map(|(tile, hits, stats)| {
            total += stats;
            (tile, hits)
        })
        .collect();
    (tiles, total)
}

/// Renders `scene` with `accel` for secondary rays and `primary` for first hits.
pub fn render(
    scene: &Scene,
    accel: &dyn Accelerator,
    primary: &dyn PrimaryVisibility,
    settings: &RenderSettings,
    progress: &(dyn Fn() + Sync),
) -> Result<RenderOutput, CameraError> {
    let grid = settings.sample_grid(scene)?;
    let start = Instant::now();
    let (tiles, mut stats) = trace_primary(&grid, primary, settings.tile_pixels, progress);
    let primary_seconds = start.elapsed().as_secs_f64();

    let start = Instant::now();
    let shader = Whitted::new(scene, accel, settings.max_depth);
    let k = grid.k;
    let shaded: Vec<(Tile, Vec<Vec3>, TraceStats)> = tiles
        .into_par_iter()
        .map(|(tile, hits)| {
            let mut tile_stats = TraceStats::default();
            let mut pixels = vec![Vec3::ZERO; (tile.width() / k * (tile.height() / k)) as usize];
            for ((a, b), hit) in tile.cells().zip(hits) {
                let colour = shader.shade_primary(&grid.ray(a, b), hit, &mut tile_stats);
                let pixel = ((b - tile.b0) / k) * (tile.width() / k) + (a - tile.a0) / k;
                pixels[pixel as usize] += colour;
            }
            progress();
            (tile, pixels, tile_stats)
        })
        .collect();
    let mut image = Image::new(settings.width, settings.height);
    let weight = 1.0 / (k * k) as f64;
    for (tile, pixels, tile_stats) in shaded {
        stats += tile_stats;
        let tile_w = tile.width() / k;
        for (n, colour) in pixels.into_iter().enumerate() {
            let (i, j) = (
                tile.a0 / k + n as u32 % tile_w,
                tile.b0 / k + n as u32 / tile_w,
            );
            image.pixels[(j * settings.width + i) as usize] = colour * weight;
        }
    }
    Ok(RenderOutput {
        image,
        stats,
        primary_seconds,
        shading_seconds: start.elapsed().as_secs_f64(),
    })
}
