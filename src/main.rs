//! The `octobeam` command line. Only this file prints and exits.

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use octobeam::accel::bvh::wide::Simd;
use octobeam::accel::grid::{GridOptions, MAX_CELLS};
use octobeam::accel::octree::OctreeOptions;
use octobeam::accel::{AccelKind, AccelSpec, InsertionOrder, SahOptions, WideOptions};
use octobeam::beam::{BeamNeighbours, BeamOptions};
use octobeam::bench::{self, Bench, BenchConfig, BenchProgress, Provenance};
use octobeam::limits::{self, MemoryLimit};
use octobeam::method::{Method, MethodName, PrimaryKind};
use octobeam::output;
use octobeam::part::merge::{self, Merged};
use octobeam::part::{self as region_file, PartHeader, PartReader, PartSeconds, RenderRecord};
use octobeam::render::image::{BitDepth, Format, Image};
use octobeam::render::region::{self, Region};
use octobeam::render::shadows::ShadowKind;
use octobeam::render::wavefront::ShadingOrder;
use octobeam::render::{self, RenderSettings};
use octobeam::scene::generate::{Generator, DEFAULT_SEED};
use octobeam::scene::nff::MAX_RESOLUTION;
use octobeam::scene::{Camera, ParseOptions, Scene};
use octobeam::stats::TraceStats;
use serde_json::json;
use std::error::Error;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "octobeam",
    version,
    about = "Whitted ray tracing with beams through an octree, and every classic accelerator side by side"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (the built-in default scene when none is given) to PNG or PPM.
    Render(RenderArgs),
    /// Dump the first hit of one ray per pixel centre, for cross-checking renderers.
    Hits(HitsArgs),
    /// Print counts by primitive kind, lights, materials, bounding box and camera.
    Info(InfoArgs),
    /// Build an accelerator and print its structure report as JSON.
    Stats(StatsArgs),
    /// Write one of the paper's generated scenes as NFF.
    Gen(GenArgs),
    /// Merge region files (render --region or --region-of, -o PART.region)
    /// into the whole image, checking that they cover it exactly once.
    Merge(MergeArgs),
    /// Run the paper's experiments (or another matrix of scenes, methods,
    /// resolutions and samples per pixel); write tables and SVG plots.
    Bench(BenchArgs),
}

#[derive(Args)]
struct SceneArgs {
    /// Skip degenerate objects with a warning instead of failing.
    #[arg(long)]
    lenient: bool,
}

#[derive(Args)]
struct MemoryArgs {
    /// Refuse work whose estimated memory exceeds this many bytes (K, M, G
    /// or T for powers of 1024) [default: three quarters of the available
    /// memory].
    #[arg(long, value_name = "BYTES", value_parser = parse_memory)]
    memory_limit: Option<u64>,
}

impl MemoryArgs {
    fn limit(&self) -> MemoryLimit {
        match self.memory_limit {
            Some(bytes) => MemoryLimit {
                bytes,
                origin: "--memory-limit",
            },
            None => limits::default_memory_limit(),
        }
    }
}

fn parse_memory(s: &str) -> Result<u64, String> {
    limits::parse_bytes(s)
        .ok_or_else(|| format!("expected a positive size in bytes such as 512M or 8G, found '{s}'"))
}

/// Which pixels to render.
#[derive(Args)]
struct RegionArgs {
    /// Render only the pixels from column X0 and row Y0 up to (not
    /// including) column X1 and row Y1 of the image, each bitwise as in the
    /// whole render (row 0 at the top).
    #[arg(long, value_name = "X0,Y0,X1,Y1", conflicts_with = "region_of")]
    region: Option<Region>,
    /// Render part I (from 1) of N balanced parts of the image: bands of
    /// rows of tiles, for job arrays (`--region-of $SLURM_ARRAY_TASK_ID/N`).
    #[arg(long, value_name = "I/N", value_parser = region::parse_part)]
    region_of: Option<(u32, u32)>,
}

impl RegionArgs {
    /// The region asked for in a `width` x `height` image of tiles of
    /// `tile` pixels, checked to fit it; `None` for the whole image.
    fn region(&self, width: u32, height: u32, tile: u32) -> Result<Option<Region>, Box<dyn Error>> {
        let region = match (self.region, self.region_of) {
            (Some(region), _) => region,
            (None, Some((index, parts))) => Region::part(index, parts, width, height, tile)?,
            (None, None) => return Ok(None),
        };
        region.check_within(width, height)?;
        Ok(Some(region))
    }
}

/// How shadow rays are answered.
#[derive(Args)]
struct ShadowArgs {
    /// Shadow rays one by one through the accelerator (rays); with the last
    /// occluder per light and ray depth tested first (cache; Haines &
    /// Greenberg 1986); or the cache, then each light's light buffer, a
    /// cube of direction cells listing the objects seen in them (light-buffer;
    /// Haines & Greenberg 1986); or a tile's segments toward a light traced
    /// together as shadow beams through an octree (beam). The same answers
    /// every way [default: light-buffer, the fastest measured].
    #[arg(long, value_enum, default_value_t = ShadowKind::default())]
    shadows: ShadowKind,
    /// Shade a tile breadth first, depth by depth, each depth's shadow
    /// segments in batches per light (wavefront); or sample by sample,
    /// Whitted's recursion (depth-first, the reference). The same image
    /// to the bit either way.
    #[arg(long, value_enum, default_value_t = ShadingOrder::default())]
    shading: ShadingOrder,
}

/// How images are written.
#[derive(Args)]
struct ImageArgs {
    /// Bits per channel of PNG and PPM output (clamped to [0, 1]); PFM is
    /// always 32-bit float, unclamped [default: 8].
    #[arg(long, value_name = "8|16", value_parser = parse_bit_depth)]
    bit_depth: Option<BitDepth>,
}

fn parse_bit_depth(s: &str) -> Result<BitDepth, String> {
    match s {
        "8" => Ok(BitDepth::Eight),
        "16" => Ok(BitDepth::Sixteen),
        _ => Err(format!("expected 8 or 16 bits per channel, found '{s}'")),
    }
}

impl ImageArgs {
    /// Refuses a bit depth for a format that has none, before any work.
    fn check(&self, output: &Path) -> CliResult {
        let float = region_file::is_region_path(output) || Format::of(output) == Format::Pfm;
        if float && self.bit_depth.is_some() {
            return Err(format!(
                "{}: --bit-depth is for PNG and PPM output; PFM and region files keep floats",
                output.display()
            )
            .into());
        }
        Ok(())
    }

    /// Writes `image` to `output`: a region file for a name ending in
    /// `.region`, with the header `header` makes (made only then: the
    /// scene's fingerprint takes a second on a scene of a million objects),
    /// else PNG, PPM or PFM by the name.
    fn save(&self, output: &Path, image: &Image, header: impl FnOnce() -> PartHeader) -> CliResult {
        if region_file::is_region_path(output) {
            return region_file::write(output, &header(), image).map_err(|e| {
                format!("{}: cannot write the region file: {e}", output.display()).into()
            });
        }
        Ok(image.save_with(output, self.bit_depth.unwrap_or_default())?)
    }
}

#[derive(Args)]
struct ResolutionArgs {
    /// Image width in pixels (default: the scene's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_SIDE as i64))]
    width: Option<u32>,
    /// Image height in pixels (default: the scene's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_SIDE as i64))]
    height: Option<u32>,
}

/// The method: a primary stage and an accelerator for the other rays.
#[derive(Args)]
struct MethodArgs {
    /// How primary rays are traced: `beam` (in beams through an octree) or
    /// `rays` (one by one through --accel) [default: beam, the fastest exact
    /// combination measured with --accel bvh-wide; with bvh-wide, rays when
    /// the image has fewer than 16 samples per object (stats: at the scene's
    /// own resolution); see the README].
    #[arg(long, value_enum)]
    primary: Option<PrimaryArg>,
    /// The accelerator of every ray the primary stage does not trace: brute,
    /// octree-root, octree-samet, octree-links, octree-revelles, grid,
    /// bvh-gs, bvh-sah or bvh-wide (built with the `embree` feature also
    /// embree, exact, and embree-native, Embree's own f32 primitives); or
    /// `beam`, short for --primary beam --accel octree-links (the paper's
    /// beam method) [default: bvh-wide].
    #[arg(long, value_name = "ACCEL", value_parser = parse_accel)]
    accel: Option<AccelChoice>,
    #[command(flatten)]
    build: BuildArgs,
}

/// `--primary` values.
#[derive(Clone, Copy, clap::ValueEnum)]
enum PrimaryArg {
    /// One by one through the accelerator.
    Rays,
    /// In beams through an octree.
    Beam,
}

/// What `--accel` names: an accelerator, or the paper's beam method.
#[derive(Clone, Copy)]
enum AccelChoice {
    Accel(AccelKind),
    PaperBeam,
}

fn parse_accel(s: &str) -> Result<AccelChoice, String> {
    match s {
        "beam" => Ok(AccelChoice::PaperBeam),
        _ => s.parse().map(AccelChoice::Accel).map_err(|e: String| {
            format!("{e}; or beam (short for --primary beam --accel octree-links)")
        }),
    }
}

impl MethodArgs {
    /// The method asked for, with the build options given, for an image of
    /// `samples` primary samples of `scene` (its objects and the samples
    /// decide the primary stage when none is asked for); an error when the
    /// method cannot render the scene faithfully ([`Method::check`]).
    fn method(&self, samples: u64, scene: &Scene) -> Result<Method, String> {
        let objects = scene.objects.len();
        let name =
            match (self.accel, self.primary) {
                (Some(AccelChoice::PaperBeam), Some(PrimaryArg::Rays)) => return Err(
                    "--accel beam means beams for primary rays: it cannot go with --primary rays"
                        .into(),
                ),
                (Some(AccelChoice::PaperBeam), _) => MethodName::PAPER_BEAM,
                (accel, primary) => {
                    let accel = match accel {
                        Some(AccelChoice::Accel(kind)) => kind,
                        _ => MethodName::DEFAULT.accel,
                    };
                    MethodName {
                        primary: match primary {
                            None => PrimaryKind::default_for(accel, samples, objects),
                            Some(PrimaryArg::Rays) => PrimaryKind::Rays,
                            Some(PrimaryArg::Beam) => PrimaryKind::Beam,
                        },
                        accel,
                    }
                }
            };
        let method = self.build.method(name);
        method.check(&scene.objects, scene.view.from)?;
        Ok(method)
    }
}

/// Options of the accelerators' builders.
#[derive(Args)]
struct BuildArgs {
    /// Octree: a node with at most this many objects becomes a leaf
    /// [default: 8; bench: 2, the paper's rule, on the paper's scenes].
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=u32::MAX as u64))]
    max_objects: Option<u64>,
    /// Octree: a node at this depth becomes a leaf (root depth 0).
    #[arg(long, default_value_t = OctreeOptions::default().max_depth,
          value_parser = clap::value_parser!(u32).range(0..=OctreeOptions::DEPTH_LIMIT as i64))]
    octree_max_depth: u32,
    /// Octree: store an object only in the cells its surface meets, not in
    /// every cell its bounding box overlaps.
    #[arg(long)]
    exact_overlap: bool,
    /// Octree and grid: test each object at most once per ray.
    #[arg(long, value_name = "on|off", default_value = if OctreeOptions::default().mailbox { "on" } else { "off" },
          value_parser = parse_on_off, action = clap::ArgAction::Set)]
    mailbox: bool,
    /// Grid: cells per axis, N or NxMxK (default: about --grid-lambda cells per object).
    #[arg(long, value_name = "N|NxMxK", value_parser = parse_grid_resolution)]
    grid_res: Option<[u32; 3]>,
    /// Grid: cells per object when --grid-res is not given.
    #[arg(long, default_value_t = GridOptions::default().lambda, value_parser = parse_lambda)]
    grid_lambda: f64,
    /// Order in which bvh-gs inserts the objects.
    #[arg(long, value_enum, default_value_t = OrderArg::Shuffled)]
    insertion_order: OrderArg,
    /// Seed of the shuffled insertion order of bvh-gs.
    #[arg(long, default_value_t = 1)]
    shuffle_seed: u64,
    /// Bins per axis of the bvh-sah build.
    #[arg(long, default_value_t = SahOptions::default().bins, value_parser = clap::value_parser!(u32).range(2..=32))]
    sah_bins: u32,
    /// The cost of an object test in box tests in the bvh-sah build (and in
    /// the binary tree bvh-wide is collapsed from): the dearer, the smaller
    /// the leaves [default: 1 for bvh-sah, 4 for bvh-wide]
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1000))]
    sah_object_cost: Option<u32>,
    /// bvh-wide: children per node.
    #[arg(long, default_value_t = WideOptions::default().width, value_parser = parse_wide_width)]
    wide_width: u32,
    /// bvh-wide: the box-test path (auto: the widest the processor has).
    #[arg(long, value_enum, default_value_t = SimdArg::Auto)]
    wide_simd: SimdArg,
    /// embree, embree-native: Embree's build quality (low, medium, high).
    #[cfg(feature = "embree")]
    #[arg(long, default_value = "medium", value_name = "low|medium|high")]
    embree_quality: octobeam::accel::embree::Quality,
    /// embree-native: primary rays one by one (1) or in packets of 4 (2x2
    /// samples), 8 (4x2) or 16 (4x4).
    #[cfg(feature = "embree")]
    #[arg(long, value_name = "1|4|8|16",
          default_value = octobeam::accel::embree::NativeOptions::default().packet.name())]
    embree_packet: octobeam::accel::embree::Packet,
    /// Beam: below this many unfinished samples a beam hands its rays over
    /// to ray-by-ray tracing.
    #[arg(long, default_value_t = BeamOptions::default().threshold)]
    beam_threshold: usize,
    /// Beam: how beams (and the rays they hand over, when the accelerator
    /// is the beams' own octree walk) find the neighbour across a face:
    /// links, samet or root.
    #[arg(long, value_name = "links|samet|root", default_value = BeamOptions::default().neighbours.name(),
          value_parser = parse_neighbours)]
    beam_neighbours: BeamNeighbours,
    /// Beam: beams cross the largest octree nodes holding at most this many
    /// distinct objects (the octree's own leaves when at most --max-objects).
    #[arg(long, default_value_t = BeamOptions::default().cell_objects)]
    beam_cell_objects: usize,
}

fn parse_wide_width(s: &str) -> Result<u32, String> {
    match s {
        "4" => Ok(4),
        "8" => Ok(8),
        _ => Err(format!("expected 4 or 8 children per node, found '{s}'")),
    }
}

fn parse_neighbours(s: &str) -> Result<BeamNeighbours, String> {
    BeamNeighbours::all()
        .iter()
        .copied()
        .find(|n| n.name() == s)
        .ok_or_else(|| format!("expected links, samet or root, found '{s}'"))
}

/// `--wide-simd` values.
#[derive(Clone, Copy, clap::ValueEnum)]
enum SimdArg {
    Auto,
    Scalar,
    Sse2,
    Avx,
}

impl From<SimdArg> for Simd {
    fn from(arg: SimdArg) -> Simd {
        match arg {
            SimdArg::Auto => Simd::Auto,
            SimdArg::Scalar => Simd::Scalar,
            SimdArg::Sse2 => Simd::Sse2,
            SimdArg::Avx => Simd::Avx,
        }
    }
}

/// `--insertion-order` values.
#[derive(Clone, Copy, clap::ValueEnum)]
enum OrderArg {
    /// The scene file's order.
    File,
    /// A seeded random permutation (Goldsmith & Salmon's recommendation).
    Shuffled,
}

impl BuildArgs {
    fn octree(&self) -> OctreeOptions {
        OctreeOptions {
            max_objects: self
                .max_objects
                .map_or(OctreeOptions::default().max_objects, |n| n as usize),
            max_depth: self.octree_max_depth,
            exact_overlap: self.exact_overlap,
            mailbox: self.mailbox,
        }
    }

    /// The binned-SAH build of `defaults` with the options given for it.
    fn sah_options(&self, defaults: SahOptions) -> SahOptions {
        SahOptions {
            bins: self.sah_bins,
            object_cost: self.sah_object_cost.unwrap_or(defaults.object_cost),
        }
    }

    /// The accelerator `kind` with the options given for it.
    fn accel(&self, kind: AccelKind) -> AccelSpec {
        let mut spec = AccelSpec::of(kind);
        if let Some(octree) = spec.octree_mut() {
            *octree = self.octree();
        }
        match &mut spec {
            AccelSpec::Grid(grid) => {
                *grid = GridOptions {
                    resolution: self.grid_res,
                    lambda: self.grid_lambda,
                    mailbox: self.mailbox,
                }
            }
            AccelSpec::BvhGs(order) => {
                *order = match self.insertion_order {
                    OrderArg::File => InsertionOrder::File,
                    OrderArg::Shuffled => InsertionOrder::Shuffled {
                        seed: self.shuffle_seed,
                    },
                }
            }
            AccelSpec::BvhSah(sah) => *sah = self.sah_options(SahOptions::default()),
            AccelSpec::BvhWide(wide) => {
                *wide = WideOptions {
                    width: self.wide_width,
                    sah: self.sah_options(WideOptions::default().sah),
                    simd: self.wide_simd.into(),
                }
            }
            #[cfg(feature = "embree")]
            AccelSpec::Embree(quality) => *quality = self.embree_quality,
            #[cfg(feature = "embree")]
            AccelSpec::EmbreeNative(native) => {
                native.quality = self.embree_quality;
                native.packet = self.embree_packet;
            }
            _ => {}
        }
        spec
    }

    /// The method `name` with the options given for its parts.
    fn method(&self, name: MethodName) -> Method {
        Method {
            accel: self.accel(name.accel),
            beam: (name.primary == PrimaryKind::Beam).then(|| BeamOptions {
                octree: self.octree(),
                neighbours: self.beam_neighbours,
                threshold: self.beam_threshold,
                cell_objects: self.beam_cell_objects,
                ..BeamOptions::default()
            }),
        }
    }
}

fn parse_on_off(s: &str) -> Result<bool, String> {
    match s {
        "on" => Ok(true),
        "off" => Ok(false),
        _ => Err(format!("expected 'on' or 'off', found '{s}'")),
    }
}

fn parse_grid_resolution(s: &str) -> Result<[u32; 3], String> {
    let parts: Vec<&str> = s.split('x').collect();
    let numbers = parts
        .iter()
        .map(|p| p.parse::<u32>().ok().filter(|&n| n > 0))
        .collect::<Option<Vec<u32>>>()
        .ok_or_else(|| format!("expected N or NxMxK with positive whole numbers, found '{s}'"))?;
    let res = match numbers[..] {
        [n] => [n, n, n],
        [x, y, z] => [x, y, z],
        _ => return Err(format!("expected N or NxMxK, found '{s}'")),
    };
    let cells: u64 = res.iter().map(|&n| n as u64).product();
    if cells > MAX_CELLS {
        return Err(format!("expected at most {MAX_CELLS} cells, found {cells}"));
    }
    Ok(res)
}

fn parse_lambda(s: &str) -> Result<f64, String> {
    s.parse::<f64>()
        .ok()
        .filter(|l| l.is_finite() && *l > 0.0)
        .ok_or_else(|| format!("expected a positive number of cells per object, found '{s}'"))
}

#[derive(Args)]
struct RenderArgs {
    /// NFF scene file, a generated scene (paper-random, paper-cluster,
    /// optionally NAME:SEED) or an SPD name (teapot-6 for
    /// scenes/teapot-6.nff); omitted, the built-in default scene.
    scene: Option<PathBuf>,
    /// Output image: PNG, PPM when the name ends in .ppm, PFM (32-bit
    /// float, unclamped) in .pfm, a region file for `octobeam merge` in
    /// .region.
    #[arg(short, long, default_value = "octobeam.png")]
    output: PathBuf,
    #[command(flatten)]
    image: ImageArgs,
    #[command(flatten)]
    resolution: ResolutionArgs,
    #[command(flatten)]
    region: RegionArgs,
    /// With a region file as output: if it exists, is complete and holds
    /// this region of this render, leave it and exit (to finish a render
    /// whose parts were cut short, run them all again with this).
    #[arg(long)]
    skip_existing: bool,
    #[command(flatten)]
    method: MethodArgs,
    /// Samples per pixel, a square number k*k on a regular sub-lattice.
    #[arg(long, default_value_t = 1, value_parser = parse_spp)]
    spp: u32,
    /// Jitter the samples inside their strata (stratified sampling, seeded).
    #[arg(long)]
    jitter: bool,
    /// Seed of the jittered pattern.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Longest chain of rays, primary ray included.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_DEPTH as i64))]
    max_depth: u32,
    #[command(flatten)]
    threads: ThreadArgs,
    /// Screen tile side in pixels [default: 64, halved until a tile holds
    /// at most 65,536 samples: 64 up to 16 spp]
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_TILE as i64))]
    tile: Option<u32>,
    #[command(flatten)]
    shadows: ShadowArgs,
    /// Print counters and phase times as JSON on stdout.
    #[arg(long)]
    stats: bool,
    /// Instead of the image, picture the beams that carried each sample, a
    /// heat map of each sample's intersection tests plus traversal steps
    /// (primary visibility), or one of its shadow rays' (shadow-cost).
    #[arg(long, value_enum)]
    show: Option<octobeam::render::show::Show>,
    #[command(flatten)]
    memory: MemoryArgs,
    #[command(flatten)]
    scene_args: SceneArgs,
}

/// How many threads work.
#[derive(Args)]
struct ThreadArgs {
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_THREADS as i64))]
    threads: Option<u32>,
}

#[derive(Args)]
struct HitsArgs {
    /// NFF scene file, a generated scene (NAME or NAME:SEED) or an SPD name
    /// (teapot-6 for scenes/teapot-6.nff).
    scene: PathBuf,
    /// Output file of the dump (required unless --summary).
    #[arg(short, long, required_unless_present = "summary")]
    output: Option<PathBuf>,
    #[command(flatten)]
    resolution: ResolutionArgs,
    #[command(flatten)]
    region: RegionArgs,
    #[command(flatten)]
    method: MethodArgs,
    /// Print only the number of rays that hit.
    #[arg(long)]
    summary: bool,
    #[command(flatten)]
    threads: ThreadArgs,
    #[command(flatten)]
    memory: MemoryArgs,
    #[command(flatten)]
    scene_args: SceneArgs,
}

#[derive(Args)]
struct MergeArgs {
    /// Region files that together cover one render's image exactly once.
    #[arg(required = true, value_name = "PART")]
    parts: Vec<PathBuf>,
    /// Output image: PNG, PPM (.ppm), PFM (.pfm) or a region file of the
    /// whole image (.region).
    #[arg(short, long)]
    output: PathBuf,
    #[command(flatten)]
    image: ImageArgs,
    /// Print the summed counters of the parts as JSON on stdout.
    #[arg(long)]
    stats: bool,
    #[command(flatten)]
    memory: MemoryArgs,
}

#[derive(Args)]
struct StatsArgs {
    /// NFF scene file, a generated scene (NAME or NAME:SEED) or an SPD name
    /// (teapot-6 for scenes/teapot-6.nff).
    scene: PathBuf,
    #[command(flatten)]
    method: MethodArgs,
    #[command(flatten)]
    scene_args: SceneArgs,
}

#[derive(Args)]
struct InfoArgs {
    /// NFF scene file, a generated scene (NAME or NAME:SEED) or an SPD name
    /// (teapot-6 for scenes/teapot-6.nff).
    scene: PathBuf,
    #[command(flatten)]
    scene_args: SceneArgs,
}

#[derive(Args)]
struct GenArgs {
    /// Which scene.
    #[arg(value_enum)]
    generator: Generator,
    /// Seed of the generator; the same seed gives the same file.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Output NFF file (default: standard output).
    #[arg(short, long)]
    output: Option<PathBuf>,
}

#[derive(Args)]
struct BenchArgs {
    /// Scenes, comma-separated: generated (paper-random, paper-cluster,
    /// NAME:SEED), SPD names (teapot-6 for scenes/teapot-6.nff) or NFF files
    /// [default: paper-random,paper-cluster].
    #[arg(long, value_delimiter = ',', value_name = "SCENE,...")]
    scenes: Option<Vec<String>>,
    /// Methods, comma-separated: an accelerator's name for every ray through
    /// it (brute, octree-root, octree-samet, octree-links, octree-revelles,
    /// grid, bvh-gs, bvh-sah, bvh-wide), beam+ACCEL for primary rays in beams and the
    /// rest through ACCEL, or beam for the paper's beam method
    /// (beam+octree-links) [default: every accelerator, beam and the default
    /// method with beams, beam+bvh-wide; with --quick the paper's four: bvh-gs,
    /// octree-samet, octree-links, beam].
    #[arg(long, alias = "accels", value_delimiter = ',', value_name = "METHOD,...",
          value_parser = parse_method)]
    methods: Option<Vec<MethodName>>,
    /// Resolutions, comma-separated [default: the paper's 320x200,
    /// 640x480, 800x600, 1024x768, 1280x1024; with --quick the first two].
    #[arg(long, value_delimiter = ',', value_name = "WxH,...", value_parser = parse_resolution)]
    resolutions: Option<Vec<(u32, u32)>>,
    /// Samples per pixel, comma-separated square numbers [default: 1].
    #[arg(long, value_delimiter = ',', value_name = "N,...", value_parser = parse_spp)]
    spp: Option<Vec<u32>>,
    /// Worker threads (one by default, for fair timing).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_THREADS as i64))]
    threads: u32,
    /// Timed runs of each cell; the tables keep median, min and max
    /// [default: 5; with --quick 1].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    repeats: Option<u32>,
    /// Directory of the results (created if missing).
    #[arg(long, default_value = "bench-out")]
    out: PathBuf,
    /// A small matrix for smoke tests (options given still apply).
    #[arg(long)]
    quick: bool,
    /// No progress display and no summary.
    #[arg(long)]
    quiet: bool,
    /// Time primary visibility alone, without shading.
    #[arg(long)]
    primary_only: bool,
    /// Skip brute force where objects x primary rays exceeds this.
    #[arg(long, default_value_t = bench::DEFAULT_BRUTE_LIMIT, value_parser = parse_positive)]
    brute_limit: f64,
    /// Longest chain of rays, primary ray included.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_DEPTH as i64))]
    max_depth: u32,
    /// Screen tile side in pixels [default: 64, halved until a tile holds
    /// at most 65,536 samples: 64 up to 16 spp]
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_TILE as i64))]
    tile: Option<u32>,
    /// Shadow stages of whole renders, comma-separated, compared side by
    /// side (every cell rendered with each, a row per stage; the same
    /// answers every way). One only with --primary-only, which casts no
    /// shadow rays.
    #[arg(long, value_enum, value_delimiter = ',', value_name = "STAGE,...",
          default_values_t = [ShadowKind::default()])]
    shadows: Vec<ShadowKind>,
    #[command(flatten)]
    build: BuildArgs,
    #[command(flatten)]
    memory: MemoryArgs,
    #[command(flatten)]
    scene_args: SceneArgs,
}

fn parse_method(s: &str) -> Result<MethodName, String> {
    s.parse()
}

fn parse_resolution(s: &str) -> Result<(u32, u32), String> {
    let side = |t: &str| {
        t.parse::<u32>()
            .ok()
            .filter(|&n| n > 0 && n as u64 <= MAX_RESOLUTION)
    };
    s.split_once('x')
        .and_then(|(w, h)| Some((side(w)?, side(h)?)))
        .ok_or_else(|| {
            format!(
                "expected WIDTHxHEIGHT with sides from 1 to {MAX_RESOLUTION} pixels, found '{s}'"
            )
        })
}

fn parse_positive(s: &str) -> Result<f64, String> {
    s.parse::<f64>()
        .ok()
        .filter(|x| x.is_finite() && *x > 0.0)
        .ok_or_else(|| format!("expected a positive number, found '{s}'"))
}

fn parse_spp(s: &str) -> Result<u32, String> {
    let n: u32 = s
        .parse()
        .ok()
        .filter(|&n| n <= limits::MAX_SPP)
        .ok_or_else(|| {
            format!(
                "expected a square number of samples from 1 to {}, found '{s}'",
                limits::MAX_SPP
            )
        })?;
    if !bench::is_square(n) {
        return Err(format!(
            "expected a square number of samples (1, 4, 9, 16, ...), found {n}"
        ));
    }
    Ok(n)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Ctrl-C: remove the files being written (their targets are untouched,
    // see `octobeam::output`), then exit as an interrupted process does.
    let _ = ctrlc::set_handler(|| {
        eprintln!("interrupted");
        output::remove_pending_and_exit(130);
    });
    // A file-size limit (`ulimit -f`): the write that passes it fails with
    // "File too large", reported, and the files being written removed,
    // instead of the signal killing the process and leaving them.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to "ignore" runs no handler.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    let result = match cli.command {
        Command::Render(args) => run_render(args),
        Command::Hits(args) => run_hits(args),
        Command::Info(args) => run_info(args),
        Command::Stats(args) => run_stats(args),
        Command::Gen(args) => run_gen(args),
        Command::Merge(args) => run_merge(args),
        Command::Bench(args) => run_bench(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

type CliResult = Result<(), Box<dyn Error>>;

impl SceneArgs {
    fn parse_options(&self) -> ParseOptions {
        ParseOptions {
            lenient: self.lenient,
        }
    }
}

/// Opens a scene by name ([`Scene::open`]) or, without one, the default
/// scene, printing lenient-mode warnings.
fn load_scene(spec: Option<&Path>, args: &SceneArgs) -> Result<Scene, Box<dyn Error>> {
    let scene = match spec {
        Some(spec) => Scene::open(spec, &args.parse_options())?,
        None => Scene::default_scene(),
    };
    print_warnings(&scene);
    Ok(scene)
}

fn print_warnings(scene: &Scene) {
    for warning in &scene.warnings {
        eprintln!("{warning}");
    }
}

fn resolution(scene: &Scene, args: &ResolutionArgs) -> (u32, u32) {
    (
        args.width.unwrap_or(scene.view.width),
        args.height.unwrap_or(scene.view.height),
    )
}

fn thread_pool(threads: Option<u32>) -> Result<rayon::ThreadPool, Box<dyn Error>> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0) as usize)
        .build()
        .map_err(|e| {
            let n = threads.map_or("the".to_string(), |n| n.to_string());
            format!("cannot start {n} worker threads: {e}").into()
        })
}

/// A progress bar on stderr that appears only when stderr is a terminal and
/// the work has already taken a second.
struct Progress {
    bar: ProgressBar,
    start: Instant,
    shown: AtomicBool,
    /// When stderr is not a terminal: the second of the last progress line.
    last_line: AtomicU64,
}

/// Seconds between progress lines when stderr is not a terminal (the first
/// after as long).
const LINE_EVERY: u64 = 10;

impl Progress {
    /// A bar of `units` with an indicatif `template`.
    fn new(units: u64, template: &str, what: &str) -> Progress {
        let bar = ProgressBar::with_draw_target(Some(units), ProgressDrawTarget::hidden());
        if let Ok(style) = ProgressStyle::with_template(template) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(what.to_string());
        Progress {
            bar,
            start: Instant::now(),
            shown: AtomicBool::new(false),
            last_line: AtomicU64::new(0),
        }
    }

    fn advance(&self, units: u64) {
        self.bar.inc(units);
        if !std::io::stderr().is_terminal() {
            // A line every LINE_EVERY seconds, for logs and batch jobs.
            let seconds = self.start.elapsed().as_secs();
            let last = self.last_line.load(Ordering::Relaxed);
            if seconds >= last + LINE_EVERY
                && self
                    .last_line
                    .compare_exchange(last, seconds, Ordering::Relaxed, Ordering::Relaxed)
                    .is_ok()
            {
                let (done, all) = (self.bar.position(), self.bar.length().unwrap_or(0));
                let percent = 100 * done / all.max(1);
                eprintln!(
                    "{}: {percent}% ({done} of {all}), {seconds} s so far",
                    self.bar.message()
                );
            }
            return;
        }
        if !self.shown.load(Ordering::Relaxed)
            && self.start.elapsed().as_secs_f64() > 1.0
            && !self.shown.swap(true, Ordering::Relaxed)
        {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    }
}

fn run_render(args: RenderArgs) -> CliResult {
    let total = Instant::now();
    let start = Instant::now();
    let scene = load_scene(args.scene.as_deref(), &args.scene_args)?;
    let parse_seconds = start.elapsed().as_secs_f64();
    let (width, height) = resolution(&scene, &args.resolution);
    let tile = args.tile.unwrap_or(render::default_tile(args.spp));
    let settings = RenderSettings {
        width,
        height,
        spp: args.spp,
        jitter_seed: args.jitter.then_some(args.seed),
        max_depth: args.max_depth,
        tile_pixels: tile,
        show: args.show,
        time_phases: args.stats,
        region: args.region.region(width, height, tile)?,
        shadows: args.shadows.shadows,
        shading: args.shadows.shading,
    };
    settings.check(&args.memory.limit())?;
    let region = settings.region()?;
    args.image.check(&args.output)?;
    refuse_to_overwrite(&args.output, args.scene.as_deref())?;
    let grid = settings.sample_grid(&scene)?;
    let method = args.method.method(settings.image_samples(), &scene)?;
    let record = || RenderRecord::new(&scene, &settings, &method);
    if args.skip_existing && already_rendered(&args.output, &record(), &region)? {
        eprintln!(
            "{}: already holds the region {region} of this render; skipped",
            args.output.display()
        );
        return Ok(());
    }
    let pool = thread_pool(args.threads.threads)?;
    let (output, build_seconds, structure) = pool
        .install(|| -> Result<_, Box<dyn Error + Send + Sync>> {
            let start = Instant::now();
            let built = method.build(&scene.objects);
            let build_seconds = start.elapsed().as_secs_f64();
            let tiles = render::region_tiles(&grid, settings.tile_pixels, &region).len() as u64;
            let progress = Progress::new(
                2 * tiles,
                "{msg} [{bar:40}] {pos}/{len} tiles, {eta} left",
                "rendering",
            );
            let output = render::render(&scene, built.accel(), &built, &settings, &|| {
                progress.advance(1)
            })?;
            progress.bar.finish_and_clear();
            Ok((output, build_seconds, built.structure()))
        })
        .map_err(|e| e as Box<dyn Error>)?;
    let scene_name = args
        .scene
        .as_ref()
        .map_or("<default scene>".to_string(), |p| p.display().to_string());
    let header = || PartHeader {
        render: record(),
        scene: scene_name.clone(),
        region,
        counters: output.stats,
        seconds: PartSeconds {
            build: build_seconds,
            primary_visibility: output.primary_seconds,
            shading: output.shading_seconds,
        },
    };
    let start = Instant::now();
    args.image.save(&args.output, &output.image, header)?;
    let write_seconds = start.elapsed().as_secs_f64();
    if args.stats {
        let mut report = json!({
            "scene": scene_name,
            "method": method.name().to_string(),
            "primary": method.name().primary.name(),
            "accel": method.name().accel.name(),
            "width": width,
            "height": height,
            "region": region_json(&region),
            "spp": args.spp,
            "shadows": settings.shadows.name(),
            "shading": settings.shading,
            "threads": pool.current_num_threads(),
        });
        extend_json(&mut report, counters_json(&output.stats));
        extend_json(
            &mut report,
            json!({
                "structure": structure,
                "light_buffers": output.light_buffers,
                "shadow_beam_octree": output.shadow_beams,
                "seconds": {
                    "parse": parse_seconds,
                    "build": build_seconds,
                    "primary_visibility": output.primary_seconds,
                    "shading": output.shading_seconds,
                    "shadow_rays_summed_over_threads": output.stats.shadow_nanos as f64 * 1e-9,
                    "secondary_rays_summed_over_threads": output.stats.secondary_nanos as f64 * 1e-9,
                    "shadow_setup": output.shadow_setup_seconds,
                    "write": write_seconds,
                    "total": total.elapsed().as_secs_f64(),
                },
            }),
        );
        print_json(&report)?;
    }
    Ok(())
}

/// For `--skip-existing`: whether `output` is a complete region file of
/// `region` of the render `record`; an error if it exists but is not.
fn already_rendered(
    output: &Path,
    record: &RenderRecord,
    region: &Region,
) -> Result<bool, Box<dyn Error>> {
    if !region_file::is_region_path(output) {
        return Err(format!(
            "{}: --skip-existing is for region files (a name ending in .region)",
            output.display()
        )
        .into());
    }
    if !output.exists() {
        return Ok(false);
    }
    let advice = "remove it, or drop --skip-existing to render it again";
    let header = PartReader::open(output)
        .map_err(|e| format!("{e}; it exists but is no complete region file: {advice}"))?
        .header;
    if let Some((field, there, here)) = header.render.difference(record) {
        return Err(format!(
            "{}: holds a part of another render (its {field} is {there}, this render's is \
             {here}): {advice}",
            output.display()
        )
        .into());
    }
    if header.region != *region {
        return Err(format!(
            "{}: holds the region {} of this render, not {region}: {advice}",
            output.display(),
            header.region
        )
        .into());
    }
    Ok(true)
}

fn region_json(region: &Region) -> serde_json::Value {
    json!([region.x0, region.y0, region.x1, region.y1])
}

/// The counters of a render, as `--stats` reports them.
fn counters_json(s: &TraceStats) -> serde_json::Value {
    json!({
        "rays": {
            "primary": s.primary.rays,
            "shadow": s.shadow.rays,
            "reflected": s.reflected.rays,
            "refracted": s.refracted.rays,
        },
        "primary_hits": s.primary_hits,
        "shadow_blocked": s.shadow_blocked,
        "shadow_cache_hits": s.shadow_cache_hits,
        "shadow_beams": s.shadow_beams,
        "shadow_handed_over": s.shadow_handed_over,
        "tests_per_shadow_ray": s.shadow.intersection_tests as f64 / s.shadow.rays.max(1) as f64,
        "intersection_tests": s.intersection_tests(),
        "counters": s,
        "beam_phase_shares": s.beam.phase_shares().iter().map(|&(k, v)| (k.to_string(), json!(v))).collect::<serde_json::Map<_, _>>(),
    })
}

/// Adds the fields of the object `more` to the object `report`.
fn extend_json(report: &mut serde_json::Value, more: serde_json::Value) {
    if let (Some(map), serde_json::Value::Object(more)) = (report.as_object_mut(), more) {
        map.extend(more);
    }
}

fn run_hits(args: HitsArgs) -> CliResult {
    let scene = load_scene(Some(&args.scene), &args.scene_args)?;
    let (width, height) = resolution(&scene, &args.resolution);
    let settings = RenderSettings {
        width,
        height,
        region: args.region.region(width, height, octobeam::hits::TILE)?,
        ..RenderSettings::for_scene(&scene)
    };
    settings.check(&args.memory.limit())?;
    let region = settings.region()?;
    if let Some(path) = &args.output {
        refuse_to_overwrite(path, Some(&args.scene))?;
    }
    let grid = settings.sample_grid(&scene)?;
    let method = args.method.method(settings.image_samples(), &scene)?;
    let hits = thread_pool(args.threads.threads)?.install(|| {
        let method = method.build(&scene.objects);
        octobeam::hits::region_hits(&grid, &method, &region)
    });
    if args.summary {
        print_line(&hits.iter().filter(|h| h.is_some()).count().to_string())?;
    }
    if let Some(path) = &args.output {
        let dump = octobeam::hits::encode(width, height, &region, &hits);
        output::write_bytes(path, &dump)
            .map_err(|e| format!("{}: cannot write the dump: {e}", path.display()))?;
    }
    Ok(())
}

fn run_merge(args: MergeArgs) -> CliResult {
    let start = Instant::now();
    args.image.check(&args.output)?;
    if let Some(part) = args.parts.iter().find(|p| same_file(p, &args.output)) {
        return Err(format!(
            "{}: is the part {} being merged; refusing to overwrite it (choose another -o)",
            args.output.display(),
            part.display()
        )
        .into());
    }
    let Merged { header, image } = merge::merge(&args.parts, &args.memory.limit())?;
    args.image.save(&args.output, &image, || header.clone())?;
    if args.stats {
        let r = &header.render;
        let mut report = json!({
            "scene": header.scene,
            "method": r.method,
            "width": r.width,
            "height": r.height,
            "spp": r.spp,
            "parts": args.parts.len(),
        });
        extend_json(&mut report, counters_json(&header.counters));
        extend_json(
            &mut report,
            json!({
                "seconds": {
                    "parts": header.seconds,
                    "merge": start.elapsed().as_secs_f64(),
                },
            }),
        );
        print_json(&report)?;
    }
    Ok(())
}

fn run_info(args: InfoArgs) -> CliResult {
    let scene = load_scene(Some(&args.scene), &args.scene_args)?;
    let v = &scene.view;
    let counts: serde_json::Map<String, serde_json::Value> = scene
        .counts_by_kind()
        .into_iter()
        .map(|(k, n)| (k.to_string(), json!(n)))
        .collect();
    let b = &scene.bounds;
    let report = json!({
        "scene": args.scene.display().to_string(),
        "objects": scene.objects.len(),
        "by_kind": counts,
        "lights": scene.lights.len(),
        "materials": scene.materials.len() - 1,
        "bounds": if b.is_empty() { json!(null) } else { json!({"min": [b.min.x, b.min.y, b.min.z], "max": [b.max.x, b.max.y, b.max.z]}) },
        "camera": {
            "from": [v.from.x, v.from.y, v.from.z],
            "at": [v.at.x, v.at.y, v.at.z],
            "up": [v.up.x, v.up.y, v.up.z],
            "angle": v.angle_degrees,
            "hither": v.hither,
            "resolution": [v.width, v.height],
        },
        "background": [scene.background.x, scene.background.y, scene.background.z],
    });
    print_json(&report)
}

fn run_stats(args: StatsArgs) -> CliResult {
    let scene = load_scene(Some(&args.scene), &args.scene_args)?;
    // The primary stage render would take at the scene's own resolution.
    let samples = RenderSettings::for_scene(&scene).image_samples();
    let method = args.method.method(samples, &scene)?;
    let start = Instant::now();
    let built = method.build(&scene.objects);
    let build_seconds = start.elapsed().as_secs_f64();
    if let Some(beam) = built.beam() {
        // The camera view beams use, made here so that its memory counts.
        beam.view_for(&Camera::from_view(&scene.view)?);
    }
    let mut report = built.structure();
    if let Some(map) = report.as_object_mut() {
        map.insert("primary".into(), json!(method.name().primary.name()));
        map.insert("accel".into(), json!(method.name().accel.name()));
        map.insert("build_seconds".into(), json!(build_seconds));
    }
    print_json(&report)
}

fn run_gen(args: GenArgs) -> CliResult {
    let text = args.generator.nff(args.seed);
    match &args.output {
        Some(path) => output::write_bytes(path, text.as_bytes())
            .map_err(|e| format!("{}: cannot write the scene: {e}", path.display()).into()),
        None => print_line(text.trim_end()),
    }
}

fn run_bench(args: BenchArgs) -> CliResult {
    let mut config = if args.quick {
        BenchConfig::quick()
    } else {
        BenchConfig::paper()
    };
    if let Some(scenes) = args.scenes {
        config.scenes = scenes;
    }
    if let Some(methods) = &args.methods {
        config.methods = methods.iter().map(|&m| args.build.method(m)).collect();
    } else {
        config.methods = config
            .methods
            .iter()
            .map(|m| args.build.method(m.name()))
            .collect();
    }
    if let Some(resolutions) = args.resolutions {
        config.resolutions = resolutions;
    }
    if let Some(spp) = args.spp {
        config.spp = spp;
    }
    if let Some(repeats) = args.repeats {
        config.repeats = repeats;
    }
    config.threads = args.threads as usize;
    config.primary_only = args.primary_only;
    config.brute_limit = args.brute_limit;
    config.max_depth = args.max_depth;
    config.tile_pixels = args.tile;
    config.shadows = args.shadows;
    config.memory_limit = args.memory.limit();
    config.paper_octree_rule = args.build.max_objects.is_none();
    config.parse = args.scene_args.parse_options();
    config.provenance = Provenance {
        command: command_line(),
        source: source_revision(),
    };
    let bench = Bench::new(config)?;
    // Fail now, not after hours of measurement, if the results cannot be written.
    output::prepare_directory(&args.out).map_err(|e| {
        format!(
            "{}: cannot write the results there: {e}",
            args.out.display()
        )
    })?;
    for s in bench.scenes() {
        print_warnings(&s.scene);
    }
    let progress = (!args.quiet).then(|| {
        Progress::new(
            0,
            "{msg}\n[{bar:40}] {percent}% of the estimated work, {elapsed} so far, {eta} left",
            "starting",
        )
    });
    let results = bench.run(&mut |p: &BenchProgress| {
        if let Some(progress) = &progress {
            progress.bar.set_length(p.work_total);
            progress.bar.set_message(format!(
                "run {}/{} ({} left): {}",
                p.index + 1,
                p.runs,
                p.runs - p.index - 1,
                p.what
            ));
            progress.advance(p.work_done - progress.bar.position());
        }
    })?;
    if let Some(progress) = progress {
        progress.bar.finish_and_clear();
    }
    // Every table and figure, or none: written aside, then moved in.
    let ((), written) = output::write_files_into(&args.out, |dir| -> Result<(), Box<dyn Error>> {
        bench::report::write_tables(dir, &results)?;
        bench::plot::write_plots(dir, &results)?;
        Ok(())
    })
    .map_err(|e| format!("{}: cannot write the results: {e}", args.out.display()))?;
    if !args.quiet {
        for row in &results.rows {
            if let bench::Outcome::Skipped(reason) = &row.outcome {
                eprintln!(
                    "skipped {} on {} at {}x{}: {reason}",
                    row.configuration().name(results.several_stages()),
                    row.scene,
                    row.width,
                    row.height
                );
            }
        }
        let measured = results
            .rows
            .iter()
            .filter(|r| r.measured().is_some())
            .count();
        eprintln!(
            "{measured} of {} cells measured; wrote {} files to {}, see {}",
            results.rows.len(),
            written.len(),
            args.out.display(),
            args.out.join("report.md").display()
        );
    }
    Ok(())
}

/// The command line as typed, arguments with spaces or quotes quoted.
fn command_line() -> String {
    let words: Vec<String> = std::env::args()
        .map(|a| {
            if a.is_empty() || a.contains(|c: char| c.is_whitespace() || "'\"$\\".contains(c)) {
                format!("'{}'", a.replace('\'', "'\\''"))
            } else {
                a
            }
        })
        .collect();
    words.join(" ")
}

/// The git commit of the checkout this binary was built from, marked when
/// its sources (`src/`, `Cargo.toml`, `Cargo.lock`) have uncommitted
/// changes (a benchmark's own output, under `docs/` say, does not count);
/// `None` without git.
fn source_revision() -> Option<String> {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .arg("-C")
            .arg(env!("CARGO_MANIFEST_DIR"))
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let commit = git(&["rev-parse", "HEAD"])?;
    let sources = ["src", "Cargo.toml", "Cargo.lock"];
    let mut status = vec!["status", "--porcelain", "--untracked-files=no", "--"];
    status.extend(sources);
    let dirty = git(&status).is_some_and(|s| !s.is_empty());
    Some(if dirty {
        format!("{commit} with uncommitted changes to the sources")
    } else {
        commit
    })
}

/// Prints a line on stdout; a closed pipe (`octobeam ... | head`) is not an
/// error, but a failing standard output (a full disk) is. (A standard
/// output closed before the program starts is opened on `/dev/null` by
/// Rust's runtime, so it cannot be told from `> /dev/null`.)
fn print_line(text: &str) -> CliResult {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(format!("cannot write to the standard output: {e}").into()),
        Ok(()) => Ok(()),
    }
}

/// Refuses an output path that is the scene file being read (the file the
/// scene's name resolves to, by device and inode: links and hard links too).
fn refuse_to_overwrite(output: &Path, scene: Option<&Path>) -> CliResult {
    let same = scene
        .and_then(Scene::file_of)
        .is_some_and(|file| same_file(&file, output));
    if same {
        return Err(format!(
            "{}: is the scene being read; refusing to overwrite it (choose another -o)",
            output.display()
        )
        .into());
    }
    Ok(())
}

/// Whether two paths name one existing file (by device and inode: links
/// and hard links too).
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    let identity = |path: &Path| std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()));
    let a = identity(a);
    a.is_some() && a == identity(b)
}

fn print_json(value: &serde_json::Value) -> CliResult {
    print_line(&serde_json::to_string_pretty(value)?)
}
