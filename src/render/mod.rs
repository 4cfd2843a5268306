//! The renderer: primary visibility for every tile, then Whitted shading of
//! every sample, then a box filter into pixels; of the whole image or of a
//! region of it ([`region`]).
//!
//! Tiles run in parallel on rayon's current pool; each keeps its own
//! counters, and results are gathered in tile order, so the image and the
//! counters are the same for every thread count, and a region's pixels
//! are those of the whole render.

pub mod image;
pub mod region;
pub mod shadows;
pub mod show;
pub mod wavefront;
pub mod whitted;

use crate::accel::light_buffer::LightBuffer;
use crate::accel::shadow_beam::BeamScratch;
use crate::accel::{Accelerator, Hit};
use crate::limits::{self, LimitError, MemoryLimit};
use crate::math::Vec3;
use crate::sampling::{SampleGrid, Tile};
use crate::scene::{Camera, CameraError, Scene};
use crate::stats::TraceStats;
use crate::visibility::{PrimaryVisibility, SampleTrace};
use image::Image;
use rayon::prelude::*;
use region::{Region, RegionError};
use shadows::{ShadowKind, ShadowStructures, Shadows};
use std::time::Instant;
use wavefront::{ShadingOrder, Wavefront};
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
    /// Picture primary visibility's work instead of shading.
    pub show: Option<show::Show>,
    /// Time the stages' phases into the counters (`--stats`).
    pub time_phases: bool,
    /// Render only these pixels of the image (`None`: all of them).
    pub region: Option<Region>,
    /// How shadow rays are answered.
    pub shadows: ShadowKind,
    /// The order hits are shaded in.
    pub shading: ShadingOrder,
}

/// Most samples in a tile of the default side: 64 pixels at 16 spp.
pub const DEFAULT_TILE_SAMPLES: u64 = 1 << 16;

/// The default side of a screen tile at `spp` samples per pixel: 64
/// pixels, halved until a tile holds at most [`DEFAULT_TILE_SAMPLES`]
/// samples (each thread keeps a tile's per-sample arrays, about 64 bytes a
/// sample). Tiles are the beams' starting beams: larger ones start fewer
/// beams and cross empty space in fewer pieces (`docs/design/defaults.md`,
/// "Screen tile").
pub const fn default_tile(spp: u32) -> u32 {
    let mut side = 64u32;
    while side > 1 && side as u64 * side as u64 * spp as u64 > DEFAULT_TILE_SAMPLES {
        side /= 2;
    }
    side
}

impl RenderSettings {
    /// The scene's own resolution, one sample per pixel, depth 5, tiles of
    /// the default side.
    pub fn for_scene(scene: &Scene) -> RenderSettings {
        RenderSettings {
            width: scene.view.width,
            height: scene.view.height,
            spp: 1,
            jitter_seed: None,
            max_depth: 5,
            tile_pixels: default_tile(1),
            show: None,
            time_phases: false,
            region: None,
            shadows: ShadowKind::default(),
            shading: ShadingOrder::default(),
        }
    }

    /// The pixels to render: the region asked for, once it fits the image
    /// (and is no picture of `--show`, whose scale is the whole image's),
    /// or the whole image.
    pub fn region(&self) -> Result<Region, RenderError> {
        let Some(region) = self.region else {
            return Ok(Region::whole(self.width, self.height));
        };
        region.check_within(self.width, self.height)?;
        if self.show.is_some() && !region.is_whole(self.width, self.height) {
            return Err(RenderError::ShowOfRegion);
        }
        Ok(region)
    }

    /// Checks every size against [`crate::limits`], and the memory the
    /// render would hold against `memory`.
    pub fn check(&self, memory: &MemoryLimit) -> Result<(), LimitError> {
        let side = limits::MAX_SIDE as u64;
        limits::check("a width in pixels", self.width as u64, 1, side)?;
        limits::check("a height in pixels", self.height as u64, 1, side)?;
        let spp = limits::MAX_SPP as u64;
        limits::check("samples per pixel", self.spp as u64, 1, spp)?;
        let tile = limits::MAX_TILE as u64;
        limits::check("a tile side in pixels", self.tile_pixels as u64, 1, tile)?;
        let depth = limits::MAX_DEPTH as u64;
        limits::check("a ray depth", self.max_depth as u64, 1, depth)?;
        let (tile_width, tile_height) = (
            self.tile_pixels.min(self.width),
            self.tile_pixels.min(self.height),
        );
        let tile_samples = tile_width as u64 * tile_height as u64 * self.spp as u64;
        let most = limits::MAX_TILE_SAMPLES;
        limits::check(
            "samples in one tile (--tile squared times --spp)",
            tile_samples,
            1,
            most,
        )?;
        // A region holds the samples of the tiles it meets: at most a tile
        // more on each side.
        let (width, height) = match self.region {
            Some(r) => (
                (r.width() as u64 + 2 * self.tile_pixels as u64).min(self.width as u64) as u32,
                (r.height() as u64 + 2 * self.tile_pixels as u64).min(self.height as u64) as u32,
            ),
            None => (self.width, self.height),
        };
        let needed = limits::render_bytes(width, height, self.spp, self.show.is_some());
        memory.check(
            || {
                format!(
                    "a render of {}x{} pixels at {} samples per pixel",
                    width, height, self.spp
                )
            },
            needed,
        )
    }

    /// Primary samples of the whole image (whatever region is rendered).
    pub fn image_samples(&self) -> u64 {
        u64::from(self.width) * u64::from(self.height) * u64::from(self.spp)
    }

    /// The sample grid of `scene`'s camera at these settings, once their
    /// sizes pass [`RenderSettings::check`] (without a memory limit).
    pub fn sample_grid(&self, scene: &Scene) -> Result<SampleGrid, RenderError> {
        self.check(&MemoryLimit::NONE)?;
        let camera = Camera::new(&scene.view, self.width, self.height)?;
        Ok(SampleGrid::new(camera, self.spp, self.jitter_seed))
    }
}

/// Why a render could not start.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Camera(#[from] CameraError),
    #[error(transparent)]
    Limit(#[from] LimitError),
    #[error(transparent)]
    Region(#[from] RegionError),
    #[error("--show pictures the whole image (its scale is the whole image's): it cannot go with a region")]
    ShowOfRegion,
}

/// A rendered image (of the region rendered) with what it cost.
#[derive(Clone, Debug)]
pub struct RenderOutput {
    /// The region's pixels.
    pub image: Image,
    /// Where the image lies in the whole one.
    pub region: Region,
    pub stats: TraceStats,
    pub primary_seconds: f64,
    /// Shading, the shadow stage's set-up included.
    pub shading_seconds: f64,
    /// Building the shadow stage's structures (light buffers, the shadow
    /// beams' octree).
    pub shadow_setup_seconds: f64,
    /// The light buffers' structure reports, one per light.
    pub light_buffers: Vec<serde_json::Value>,
    /// The shadow beams' octree's report (`beam`).
    pub shadow_beams: Option<serde_json::Value>,
}

/// A tile with the first hit of each of its samples, in the tile's sample
/// order, and (when asked for) what each sample cost.
pub struct TileHits {
    pub tile: Tile,
    pub hits: Vec<Option<Hit>>,
    pub traces: Vec<SampleTrace>,
}

/// The first hits of every tile of `grid`, in tile order, with their
/// counters (phases timed with `time_phases`); with `with_traces`, each
/// sample's cost and beam as well.
pub fn trace_primary(
    grid: &SampleGrid,
    primary: &dyn PrimaryVisibility,
    tile_pixels: u32,
    with_traces: bool,
    time_phases: bool,
    progress: &(dyn Fn() + Sync),
) -> (Vec<TileHits>, TraceStats) {
    let traced = trace_tiles(
        grid,
        primary,
        grid.tiles(tile_pixels),
        with_traces,
        time_phases,
        progress,
    );
    let mut total = TraceStats::default();
    let tiles = traced
        .into_iter()
        .map(|(tile, stats)| {
            total += stats;
            tile
        })
        .collect();
    (tiles, total)
}

/// The tiles of a render of `region`: those of the whole render (tiles of
/// `tile_pixels` pixels) that hold a pixel of it, in tile order.
pub fn region_tiles(grid: &SampleGrid, tile_pixels: u32, region: &Region) -> Vec<Tile> {
    let mut tiles = grid.tiles(tile_pixels);
    tiles.retain(|t| region.meets(t, grid.k));
    tiles
}

/// The first hits of each of `tiles`, in their order, each with its own
/// counters.
pub fn trace_tiles(
    grid: &SampleGrid,
    primary: &dyn PrimaryVisibility,
    tiles: Vec<Tile>,
    with_traces: bool,
    time_phases: bool,
    progress: &(dyn Fn() + Sync),
) -> Vec<(TileHits, TraceStats)> {
    tiles
        .into_par_iter()
        .map(|tile| {
            let mut hits = Vec::new();
            let mut traces = vec![SampleTrace::default(); if with_traces { tile.len() } else { 0 }];
            let wanted = with_traces.then_some(traces.as_mut_slice());
            let stats = trace_tile(grid, primary, &tile, &mut hits, wanted, time_phases);
            progress();
            (TileHits { tile, hits, traces }, stats)
        })
        .collect()
}

/// The first hits of `tile` into `hits` (made the tile's length), with
/// their counters.
fn trace_tile(
    grid: &SampleGrid,
    primary: &dyn PrimaryVisibility,
    tile: &Tile,
    hits: &mut Vec<Option<Hit>>,
    traces: Option<&mut [SampleTrace]>,
    time_phases: bool,
) -> TraceStats {
    let mut stats = TraceStats::new(time_phases);
    hits.clear();
    hits.resize(tile.len(), None);
    primary.first_hits(grid, tile, hits, &mut stats, traces);
    stats.primary.rays += tile.len() as u64;
    stats.primary_hits += hits.iter().filter(|h| h.is_some()).count() as u64;
    stats
}

/// The counters of primary visibility over every tile of `grid`, each
/// tile's hits made in a buffer reused from tile to tile and then dropped:
/// primary visibility alone, as the benchmark times it (keeping every hit
/// for shading costs the same for every method: a page fault per 256 hits).
pub fn count_primary(
    grid: &SampleGrid,
    primary: &dyn PrimaryVisibility,
    tile_pixels: u32,
    time_phases: bool,
) -> TraceStats {
    grid.tiles(tile_pixels)
        .into_par_iter()
        .map_init(Vec::new, |hits, tile| {
            trace_tile(grid, primary, &tile, hits, None, time_phases)
        })
        .reduce(TraceStats::default, |mut total, stats| {
            total += stats;
            total
        })
}

/// Renders `scene` with `accel` for secondary rays and `primary` for first
/// hits, the whole image or `settings.region` of it; with `settings.show`,
/// pictures what primary visibility did instead of shading.
pub fn render(
    scene: &Scene,
    accel: &dyn Accelerator,
    primary: &dyn PrimaryVisibility,
    settings: &RenderSettings,
    progress: &(dyn Fn() + Sync),
) -> Result<RenderOutput, RenderError> {
    let grid = settings.sample_grid(scene)?;
    let region = settings.region()?;
    let k = grid.k;
    let start = Instant::now();
    let traced = trace_tiles(
        &grid,
        primary,
        region_tiles(&grid, settings.tile_pixels, &region),
        settings.show.is_some(),
        settings.time_phases,
        progress,
    );
    let mut stats = TraceStats::default();
    let mut tiles: Vec<TileHits> = traced
        .into_iter()
        .map(|(tile, tile_stats)| {
            if region.owns(&tile.tile, k) {
                stats += tile_stats;
            }
            tile
        })
        .collect();
    let primary_seconds = start.elapsed().as_secs_f64();

    let start = Instant::now();
    let structures = ShadowStructures::build(settings.shadows, scene, settings.shading);
    let shadow_setup_seconds = start.elapsed().as_secs_f64();
    let shader = Whitted::new(scene, accel, settings.max_depth);
    if settings.show == Some(show::Show::ShadowCost) {
        stats += charge_shadow_work(&shader, &structures, settings, &grid, &mut tiles);
    }
    let image = match settings.show {
        Some(show) => {
            let picture = show::Picture::new(show, &tiles);
            let colours = tiles
                .iter()
                .map(|t| {
                    (
                        t.tile,
                        t.traces
                            .iter()
                            .zip(&t.hits)
                            .map(|(tr, h)| picture.colour(tr, h.is_some()))
                            .collect(),
                    )
                })
                .collect();
            let mut image = box_filter(&region, k, colours);
            picture.draw_legend(&mut image);
            image
        }
        None => {
            let shaded: Vec<(Tile, Vec<Vec3>, TraceStats)> = tiles
                .into_par_iter()
                .map_init(TileScratch::default, |scratch, t| {
                    let (colours, tile_stats) = shade_tile(
                        &shader,
                        &structures,
                        settings,
                        &grid,
                        (&t.tile, &t.hits),
                        None,
                        scratch,
                    );
                    progress();
                    (t.tile, colours, tile_stats)
                })
                .collect();
            let colours = shaded
                .into_iter()
                .map(|(tile, colours, tile_stats)| {
                    if region.owns(&tile, k) {
                        stats += tile_stats;
                    }
                    (tile, colours)
                })
                .collect();
            box_filter(&region, k, colours)
        }
    };
    Ok(RenderOutput {
        image,
        region,
        stats,
        primary_seconds,
        shading_seconds: start.elapsed().as_secs_f64(),
        shadow_setup_seconds,
        light_buffers: structures
            .light_buffers
            .iter()
            .map(LightBuffer::structure)
            .collect(),
        shadow_beams: structures.beams.as_ref().map(|b| b.structure()),
    })
}

/// Shades every sample of `tile` (whose first hits are `hits`) in
/// `settings.shading`'s order, with one shadow stage state for the tile: a
/// tile cut by a region is shaded whole all the same, so that the shadow
/// cache sees the samples it sees in the whole render. Returns the colours
/// of all the tile's samples, in order, and their shading counters;
/// with `costs`, writes each sample's shadow work (intersection tests plus
/// traversal steps of its shadow rays, at every depth; for segments a
/// shadow beam answers, the tests on them) into its trace; the wavefront
/// and the shadow beams work in `scratch`, kept from tile to tile.
#[allow(clippy::too_many_arguments)]
fn shade_tile<'s>(
    shader: &Whitted<'s>,
    structures: &ShadowStructures,
    settings: &RenderSettings,
    grid: &SampleGrid,
    (tile, hits): (&Tile, &[Option<Hit>]),
    mut costs: Option<&mut [SampleTrace]>,
    scratch: &mut TileScratch<'s>,
) -> (Vec<Vec3>, TraceStats) {
    let lights = shader.scene.lights.len();
    let kind = settings.shadows;
    let mut shadows = Shadows::new(kind, structures, lights, settings.max_depth)
        .with_scratch(std::mem::take(&mut scratch.beams));
    let rays = || tile.cells().map(|(a, b)| grid.ray(a, b));
    let mut stats = TraceStats::new(settings.time_phases);
    if let Some(costs) = costs.as_deref_mut() {
        costs.iter_mut().for_each(|trace| trace.cost = 0);
    }
    let colours = match settings.shading {
        ShadingOrder::Wavefront => {
            let wavefront = &mut scratch.wavefront;
            wavefront.shade_tile(shader, &mut shadows, rays(), hits, &mut stats, costs)
        }
        ShadingOrder::DepthFirst => rays()
            .zip(hits)
            .enumerate()
            .map(|(slot, (ray, &hit))| {
                let before = stats.shadow;
                let colour = shader.shade_primary(&ray, hit, &mut shadows, &mut stats);
                if let Some(costs) = costs.as_deref_mut() {
                    costs[slot].cost = stats.shadow.work_since(&before);
                }
                colour
            })
            .collect(),
    };
    scratch.beams = shadows.into_scratch();
    (colours, stats)
}

/// The working memory of shading, kept from tile to tile (by each of
/// rayon's jobs: a run of tiles on one thread).
#[derive(Default)]
struct TileScratch<'s> {
    beams: BeamScratch,
    wavefront: Wavefront<'s>,
}

/// For `--show shadow-cost`: shades every sample of `tiles`, charging its
/// shadow work to its trace's cost; returns the counters of the shading.
fn charge_shadow_work(
    shader: &Whitted,
    structures: &ShadowStructures,
    settings: &RenderSettings,
    grid: &SampleGrid,
    tiles: &mut [TileHits],
) -> TraceStats {
    tiles
        .par_iter_mut()
        .map_init(TileScratch::default, |scratch, t| {
            let costs = Some(t.traces.as_mut_slice());
            let tile = (&t.tile, t.hits.as_slice());
            shade_tile(shader, structures, settings, grid, tile, costs, scratch).1
        })
        .reduce(TraceStats::default, |mut total, s| {
            total += s;
            total
        })
}

/// The box filter: each pixel of `region` is the mean of its `k * k`
/// samples; `tiles` hold the colours of all their samples, in sample order
/// (those of pixels outside the region are left out), and start on pixel
/// boundaries. The samples of a pixel are added in sample order.
fn box_filter(region: &Region, k: u32, tiles: Vec<(Tile, Vec<Vec3>)>) -> Image {
    let mut image = Image::new(region.width(), region.height());
    let weight = 1.0 / (k * k) as f64;
    for (tile, colours) in tiles {
        debug_assert!(tile.a0 % k == 0 && colours.len() == tile.cells().count());
        let whole = region.holds(&tile, k);
        let mut colours = colours.into_iter();
        for b in tile.b0..tile.b1 {
            let y = b / k;
            // The cell's pixel column, and the cells left in it.
            let (mut x, mut left) = (tile.a0 / k, k);
            for colour in colours.by_ref().take(tile.width() as usize) {
                if whole || region.contains(x, y) {
                    image.pixels[region.index(x, y)] += colour * weight;
                }
                left -= 1;
                if left == 0 {
                    (x, left) = (x + 1, k);
                }
            }
        }
    }
    image
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_tiles_hold_at_most_their_samples() {
        assert_eq!(default_tile(1), 64);
        assert_eq!(default_tile(16), 64);
        assert_eq!(default_tile(25), 32);
        assert_eq!(default_tile(256), 16);
        assert_eq!(default_tile(limits::MAX_SPP), 1);
        for spp in 1..=limits::MAX_SPP {
            let side = default_tile(spp) as u64;
            assert!(side * side * spp as u64 <= DEFAULT_TILE_SAMPLES.max(spp as u64));
            assert!(side == 64 || 4 * side * side * spp as u64 > DEFAULT_TILE_SAMPLES);
        }
        const { assert!(DEFAULT_TILE_SAMPLES <= limits::MAX_TILE_SAMPLES) };
    }
}
