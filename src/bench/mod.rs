//! The experiments of the paper (its figures 6 and 7), and more: a matrix
//! of scenes × samples per pixel × resolutions × methods × shadow stages
//! ([`ShadowKind`], how a whole render answers its shadow rays), each cell
//! rendered (or, with [`BenchConfig::primary_only`], its primary visibility
//! traced alone through [`count_primary`]) [`BenchConfig::repeats`] times.
//!
//! Each repeat builds the method's structures afresh, so a cell keeps four times
//! apart, as median, minimum and maximum over its repeats: build, primary
//! visibility, shading (none with `primary_only`) and the total of the
//! three. The paper's comparison is T.Haces (`beam`) against B.Box
//! (`bvh-gs`), Samet-Estándar (`octree-samet`) and Samet-Net
//! (`octree-links`) on its two scenes at five resolutions ([`BenchConfig::paper`]).
//! A row is named by its [`Configuration`]: its whole method
//! ([`MethodName`]: `bvh-sah` for every ray through the SAH BVH,
//! `beam+bvh-sah` for beams and the SAH BVH for the rest, `beam` for the
//! paper's beams and octree-links) and its shadow stage. A run of one stage
//! names its rows by method alone; with [`BenchConfig::primary_only`],
//! which casts no shadow rays, a run has one stage.
//!
//! The repeats run in rounds, every cell once per round, so that a burst
//! of load from elsewhere on a shared machine spoils one repeat of many
//! cells (which the medians discard) rather than every repeat of one.
//!
//! Invariants: rows come in a fixed order (scene, samples per pixel,
//! resolution, method, shadow stage, as listed in the configuration), one
//! per cell, a cell being a (method, shadow stage) pair at a scene, number
//! of samples and resolution; the counters of a cell are its first
//! repeat's, and they do not depend on timing or on the number of threads,
//! so every output but the times is the same from run to run. Every shadow
//! stage gives the same answers, so two cells that differ only in their
//! stage count the same rays and the same blocked shadow rays. Brute force
//! is skipped, with the reason recorded in its row, where its cost,
//! estimated as objects × primary rays, is above
//! [`BenchConfig::brute_limit`]. A beam cell, and every cell of whole
//! renders, has one more, untimed, run with the phase timers on: the shares
//! of the beam tracer's phases, the seconds of shadow rays and of reflected
//! and refracted rays (`shadow_s_timed`, `secondary_s_timed`).
//!
//! [`report`] writes the tables (CSV, JSON, Markdown), [`plot`] the figures
//! (SVG).

pub mod plot;
pub mod report;

use crate::accel::AccelKind;
use crate::limits::{LimitError, MemoryLimit};
use crate::method::{Method, MethodName};
use crate::render::shadows::ShadowKind;
use crate::render::RenderError;
use crate::render::{count_primary, render, RenderSettings};
use crate::sampling::SampleGrid;
use crate::scene::generate::Generator;
use crate::scene::{ParseOptions, Scene, SceneError};
use crate::stats::TraceStats;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// The paper's resolutions.
pub const PAPER_RESOLUTIONS: [(u32, u32); 5] = [
    (320, 200),
    (640, 480),
    (800, 600),
    (1024, 768),
    (1280, 1024),
];

/// The paper's two scenes, generated ([`crate::scene::generate`]).
pub const PAPER_SCENES: [&str; 2] = ["paper-random", "paper-cluster"];

/// The methods the paper compared.
pub const PAPER_METHODS: [MethodName; 4] = [
    MethodName::rays(AccelKind::BvhGs),
    MethodName::rays(AccelKind::OctreeSamet),
    MethodName::rays(AccelKind::OctreeLinks),
    MethodName::PAPER_BEAM,
];

/// The paper's octree build rule, a leaf holds at most two objects, which
/// the benchmarks use on the paper's generated scenes: with it
/// `paper-random` has 1,241 nodes (the paper: about 1,250) and
/// `paper-cluster` 457 (about 450). On the SPD scenes, whose polygons share
/// vertices, it drives the tree to its depth limit (teapot-6: 6.3 million
/// nodes, 800 MB), so they keep [`OctreeOptions::default`]'s rule.
pub const PAPER_MAX_OBJECTS: usize = 2;

/// The default bound on brute force's estimated cost (objects × primary
/// rays): about ten seconds of primary visibility on one core.
pub const DEFAULT_BRUTE_LIMIT: f64 = 1e9;

/// The paper's name of a method, for the methods it compared.
pub fn paper_name(method: MethodName) -> Option<&'static str> {
    const NAMES: [&str; 4] = ["B.Box", "Samet-Estándar", "Samet-Net", "T.Haces"];
    PAPER_METHODS
        .iter()
        .position(|&m| m == method)
        .map(|i| NAMES[i])
}

/// A method's name with the paper's in parentheses: `bvh-gs (B.Box)`.
pub fn method_label(method: MethodName) -> String {
    match paper_name(method) {
        Some(paper) => format!("{method} ({paper})"),
        None => method.to_string(),
    }
}

/// What identifies a row, and a line of its tables and plots: a method
/// and the shadow stage its renders ran with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Configuration {
    pub method: MethodName,
    pub shadows: ShadowKind,
}

impl Configuration {
    /// The method's label ([`method_label`]), followed, when the run has
    /// `several_stages`, by the stage: `beam (T.Haces), shadows rays`.
    pub fn label(&self, several_stages: bool) -> String {
        match several_stages {
            false => method_label(self.method),
            true => format!(
                "{}, shadows {}",
                method_label(self.method),
                self.shadows.name()
            ),
        }
    }

    /// The method's name, followed by the stage with `several_stages`:
    /// `beam, shadows rays`.
    pub fn name(&self, several_stages: bool) -> String {
        match several_stages {
            false => self.method.to_string(),
            true => format!("{}, shadows {}", self.method, self.shadows.name()),
        }
    }
}

/// What to run.
#[derive(Clone, Debug)]
pub struct BenchConfig {
    /// Scene names as [`Scene::open`] takes them.
    pub scenes: Vec<String>,
    /// The methods with their options (names unique).
    pub methods: Vec<Method>,
    /// `(width, height)` in pixels.
    pub resolutions: Vec<(u32, u32)>,
    /// Samples per pixel, each a square `k * k`.
    pub spp: Vec<u32>,
    /// Worker threads of the render.
    pub threads: usize,
    /// Timed runs of each cell.
    pub repeats: u32,
    /// Time primary visibility alone, without shading.
    pub primary_only: bool,
    /// Skip brute force above this many object × primary-ray pairs.
    pub brute_limit: f64,
    /// Whether octrees follow the paper's rule, at most
    /// [`PAPER_MAX_OBJECTS`] objects per leaf, on the paper's generated
    /// scenes (the methods' own rule applies to the other scenes).
    pub paper_octree_rule: bool,
    pub parse: ParseOptions,
    /// Longest chain of rays, primary ray included.
    pub max_depth: u32,
    /// Side of a screen tile in pixels; `None`: the default for each
    /// cell's samples per pixel ([`crate::render::default_tile`]).
    pub tile_pixels: Option<u32>,
    /// How shadow rays are answered in whole renders: each stage a
    /// dimension of the matrix (stages unique; exactly one with
    /// `primary_only`, which casts no shadow rays).
    pub shadows: Vec<ShadowKind>,
    /// The memory a cell's render may hold.
    pub memory_limit: MemoryLimit,
    /// How the run was asked for, recorded with the results.
    pub provenance: Provenance,
}

/// How a run was asked for.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Provenance {
    /// The command line, as typed.
    pub command: String,
    /// The source revision measured, when known.
    pub source: Option<String>,
}

impl BenchConfig {
    /// The paper's matrix: its two scenes at its five resolutions, one
    /// sample per pixel, its four methods, every other ray-by-ray method and
    /// the default method, the paper's octree rule on its scenes, five
    /// repeats on one thread.
    pub fn paper() -> BenchConfig {
        BenchConfig {
            scenes: PAPER_SCENES.iter().map(|s| s.to_string()).collect(),
            methods: BenchConfig::paper_matrix_methods()
                .into_iter()
                .map(Method::of)
                .collect(),
            resolutions: PAPER_RESOLUTIONS.to_vec(),
            spp: vec![1],
            threads: 1,
            repeats: 5,
            primary_only: false,
            brute_limit: DEFAULT_BRUTE_LIMIT,
            paper_octree_rule: true,
            parse: ParseOptions::default(),
            max_depth: 5,
            tile_pixels: None,
            shadows: vec![ShadowKind::default()],
            memory_limit: crate::limits::default_memory_limit(),
            provenance: Provenance::default(),
        }
    }

    /// A small matrix for smoke tests: the paper's scenes at its two
    /// smallest resolutions, its four methods, one repeat.
    pub fn quick() -> BenchConfig {
        BenchConfig {
            methods: PAPER_METHODS.into_iter().map(Method::of).collect(),
            resolutions: PAPER_RESOLUTIONS[..2].to_vec(),
            repeats: 1,
            ..BenchConfig::paper()
        }
    }

    /// The methods of the paper's matrix: every ray-by-ray method, the
    /// paper's beam method and the default method.
    pub fn paper_matrix_methods() -> Vec<MethodName> {
        let mut methods: Vec<MethodName> = AccelKind::all()
            .iter()
            .map(|&k| MethodName::rays(k))
            .collect();
        methods.extend([MethodName::PAPER_BEAM, MethodName::DEFAULT]);
        methods
    }
}

/// Why a benchmark could not run or write its results.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error("{0}")]
    Config(String),
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error("{scene}: {source}")]
    Render { scene: String, source: RenderError },
    #[error("{cell}: {source}")]
    Limit { cell: String, source: LimitError },
    #[error("cannot start the worker threads: {0}")]
    Threads(#[from] rayon::ThreadPoolBuildError),
    #[error("{path}: cannot write: {source}")]
    Write {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: cannot draw the plot: {message}")]
    Plot { path: String, message: String },
}

/// A scene of the matrix, loaded.
pub struct BenchScene {
    /// The name it was given by.
    pub spec: String,
    pub scene: Scene,
    /// The methods as this scene runs them (the paper's octree rule
    /// applied on the paper's scenes).
    pub methods: Vec<Method>,
}

/// One cell of the matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cell {
    /// Index into [`Bench::scenes`].
    pub scene: usize,
    /// Index into [`BenchConfig::methods`].
    pub method: usize,
    /// The shadow stage, one of [`BenchConfig::shadows`].
    pub shadows: ShadowKind,
    pub width: u32,
    pub height: u32,
    pub spp: u32,
}

impl Cell {
    pub fn primary_rays(&self) -> u64 {
        self.width as u64 * self.height as u64 * self.spp as u64
    }
}

/// Median, minimum and maximum of a cell's repeats.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Spread {
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Spread {
    /// The spread of `values` (at least one).
    pub fn of(values: &[f64]) -> Spread {
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let median = match n {
            0 => f64::NAN,
            _ if n % 2 == 1 => sorted[n / 2],
            _ => (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0,
        };
        Spread {
            median,
            min: sorted.first().copied().unwrap_or(f64::NAN),
            max: sorted.last().copied().unwrap_or(f64::NAN),
        }
    }
}

/// What a measured cell cost.
#[derive(Clone, Debug)]
pub struct Measurement {
    pub repeats: u32,
    pub build: Spread,
    pub primary: Spread,
    /// `None` with `primary_only`.
    pub shading: Option<Spread>,
    /// Build, primary visibility and shading together.
    pub total: Spread,
    /// The first repeat's counters.
    pub stats: TraceStats,
    /// The beam tracer's phase shares (beam cells only).
    pub beam_phases: Option<[(&'static str, f64); 4]>,
    /// Seconds answering shadow rays, and finding the first hits of
    /// reflected and refracted rays, in the phase-timing run (renders only:
    /// the clock read around each reflected or refracted ray, and each
    /// batch of shadow rays, slows that run, so the repeats are not timed
    /// so).
    pub shadow_seconds: Option<f64>,
    pub secondary_seconds: Option<f64>,
    /// The method's structure report.
    pub structure: serde_json::Value,
}

impl Measurement {
    /// The time the tables and plots compare: the total of a render, or
    /// primary visibility alone when there was no shading.
    pub fn time(&self) -> Spread {
        match self.shading {
            Some(_) => self.total,
            None => self.primary,
        }
    }
}

/// A cell's outcome.
#[derive(Clone, Debug)]
pub enum Outcome {
    Measured(Box<Measurement>),
    Skipped(String),
}

/// One row of the results: a cell and its outcome.
#[derive(Clone, Debug)]
pub struct Row {
    pub scene: String,
    pub objects: usize,
    pub method: MethodName,
    /// The shadow stage of the cell's renders.
    pub shadows: ShadowKind,
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    /// The side of the screen tiles in pixels.
    pub tile: u32,
    pub primary_rays: u64,
    pub outcome: Outcome,
}

impl Row {
    /// What identifies the row within its scene, samples and resolution.
    pub fn configuration(&self) -> Configuration {
        Configuration {
            method: self.method,
            shadows: self.shadows,
        }
    }

    pub fn measured(&self) -> Option<&Measurement> {
        match &self.outcome {
            Outcome::Measured(m) => Some(m),
            Outcome::Skipped(_) => None,
        }
    }
}

/// What every row shares: how and where the run was made.
#[derive(Clone, Debug, Serialize)]
pub struct Meta {
    pub octobeam: &'static str,
    pub command: String,
    pub source: Option<String>,
    /// `std::thread::available_parallelism`.
    pub cores: usize,
    pub threads: usize,
    pub repeats: u32,
    pub primary_only: bool,
    pub brute_limit: f64,
    /// Whether the paper's octree rule applied on its scenes.
    pub paper_octree_rule: bool,
    /// The first method's octree rule (objects per leaf, depth limit),
    /// which every octree of the run shares but for the paper's rule.
    pub octree_max_objects: usize,
    pub octree_max_depth: u32,
    pub max_depth: u32,
    /// The shadow stages, in the order each cell's run them.
    pub shadows: Vec<ShadowKind>,
}

/// A finished run.
#[derive(Clone, Debug)]
pub struct BenchResults {
    pub meta: Meta,
    pub rows: Vec<Row>,
}

impl BenchResults {
    /// The scenes, in the order they ran, with their object counts.
    pub fn scenes(&self) -> Vec<(&str, usize)> {
        distinct(self.rows.iter().map(|r| (r.scene.as_str(), r.objects)))
    }

    pub fn spps(&self) -> Vec<u32> {
        distinct(self.rows.iter().map(|r| r.spp))
    }

    pub fn resolutions(&self) -> Vec<(u32, u32)> {
        distinct(self.rows.iter().map(|r| (r.width, r.height)))
    }

    /// The (method, shadow stage) pairs, in the order they ran.
    pub fn configurations(&self) -> Vec<Configuration> {
        distinct(self.rows.iter().map(Row::configuration))
    }

    /// Whether the run compared more than one shadow stage, when rows are
    /// named by their stage as well as their method.
    pub fn several_stages(&self) -> bool {
        self.meta.shadows.len() > 1
    }

    /// The rows of one scene, in the order they ran.
    pub fn of_scene<'a>(&'a self, scene: &'a str) -> impl Iterator<Item = &'a Row> + 'a {
        self.rows.iter().filter(move |r| r.scene == scene)
    }
}

/// The distinct items of `items`, in order of first appearance.
fn distinct<T: PartialEq>(items: impl Iterator<Item = T>) -> Vec<T> {
    let mut seen = Vec::new();
    for item in items {
        if !seen.contains(&item) {
            seen.push(item);
        }
    }
    seen
}

/// Where a benchmark stands, told before each run of a cell.
pub struct BenchProgress<'a> {
    /// Index of the run about to start, of `runs` in all.
    pub index: usize,
    pub runs: usize,
    /// The cell and run: `paper-random 640x480 spp 1 octree-links, repeat
    /// 2/5`, the stage after the method (`octree-links, shadows beam`) when
    /// the run has several.
    pub what: &'a str,
    /// Estimated work done and in all, in primary rays traced.
    pub work_done: u64,
    pub work_total: u64,
}

/// A matrix ready to run: the configuration checked and its scenes loaded.
pub struct Bench {
    config: BenchConfig,
    scenes: Vec<BenchScene>,
}

/// Times and counters of one run of a cell.
struct Run {
    build: f64,
    primary: f64,
    shading: Option<f64>,
    total: f64,
    stats: TraceStats,
    structure: serde_json::Value,
}

impl Bench {
    /// Checks `config` and loads its scenes.
    pub fn new(config: BenchConfig) -> Result<Bench, BenchError> {
        let empty = [
            ("scenes", config.scenes.is_empty()),
            ("methods", config.methods.is_empty()),
            ("resolutions", config.resolutions.is_empty()),
            ("samples per pixel", config.spp.is_empty()),
            ("shadow stages", config.shadows.is_empty()),
        ];
        if let Some((what, _)) = empty.iter().find(|(_, e)| *e) {
            return Err(BenchError::Config(format!(
                "expected some {what}, found none"
            )));
        }
        if config.repeats == 0 || config.threads == 0 {
            return Err(BenchError::Config(
                "expected at least one repeat and one thread".into(),
            ));
        }
        let names: Vec<MethodName> = config.methods.iter().map(Method::name).collect();
        if let Some(m) = names
            .iter()
            .find(|&m| names.iter().filter(|&n| n == m).count() > 1)
        {
            return Err(BenchError::Config(format!(
                "expected each method once, found {m} twice"
            )));
        }
        if let Some(s) = config
            .shadows
            .iter()
            .find(|&s| config.shadows.iter().filter(|&t| t == s).count() > 1)
        {
            return Err(BenchError::Config(format!(
                "expected each shadow stage once, found {} twice",
                s.name()
            )));
        }
        if config.primary_only && config.shadows.len() > 1 {
            let stages: Vec<&str> = config.shadows.iter().map(|s| s.name()).collect();
            return Err(BenchError::Config(format!(
                "expected one shadow stage with primary visibility alone (--primary-only), found {} ({}): it casts no shadow rays, so every stage would measure the same",
                stages.len(),
                stages.join(", ")
            )));
        }
        if let Some(n) = config.spp.iter().find(|&&n| !is_square(n)) {
            return Err(BenchError::Config(format!(
                "expected square numbers of samples per pixel (1, 4, 9, ...), found {n}"
            )));
        }
        let scenes = config
            .scenes
            .iter()
            .map(|spec| {
                let scene = Scene::open(Path::new(spec), &config.parse)?;
                let generated = matches!(Generator::parse_spec(spec), Ok(Some(_)));
                let mut methods = config.methods.clone();
                if generated && config.paper_octree_rule {
                    for method in &mut methods {
                        method.set_octree(|o| o.max_objects = PAPER_MAX_OBJECTS);
                    }
                }
                Ok(BenchScene {
                    spec: spec.clone(),
                    scene,
                    methods,
                })
            })
            .collect::<Result<Vec<_>, BenchError>>()?;
        let bench = Bench { config, scenes };
        // Every cell within the limits before anything runs; primary
        // visibility alone keeps no sample beyond a tile.
        let memory = match bench.config.primary_only {
            true => MemoryLimit::NONE,
            false => bench.config.memory_limit,
        };
        for cell in bench.cells() {
            let settings = bench.settings(&cell);
            settings
                .check(&memory)
                .map_err(|source| BenchError::Limit {
                    cell: format!(
                        "{} {}x{} spp {}{}",
                        bench.scenes[cell.scene].spec,
                        cell.width,
                        cell.height,
                        cell.spp,
                        match bench.config.shadows.len() {
                            1 => String::new(),
                            _ => format!(" shadows {}", cell.shadows.name()),
                        }
                    ),
                    source,
                })?;
        }
        Ok(bench)
    }

    pub fn config(&self) -> &BenchConfig {
        &self.config
    }

    pub fn scenes(&self) -> &[BenchScene] {
        &self.scenes
    }

    /// The cells in the order they run.
    pub fn cells(&self) -> Vec<Cell> {
        let c = &self.config;
        let mut cells = Vec::new();
        for scene in 0..self.scenes.len() {
            for &spp in &c.spp {
                for &(width, height) in &c.resolutions {
                    for method in 0..c.methods.len() {
                        for &shadows in &c.shadows {
                            cells.push(Cell {
                                scene,
                                method,
                                shadows,
                                width,
                                height,
                                spp,
                            });
                        }
                    }
                }
            }
        }
        cells
    }

    /// The method of `cell`.
    pub fn method(&self, cell: &Cell) -> MethodName {
        self.config.methods[cell.method].name()
    }

    /// The method and shadow stage of `cell`.
    pub fn configuration(&self, cell: &Cell) -> Configuration {
        Configuration {
            method: self.method(cell),
            shadows: cell.shadows,
        }
    }

    /// Why `cell` is not run, if it is not: brute force for primary rays
    /// over the limit, or a method that cannot render the scene faithfully
    /// ([`Method::check`]).
    pub fn skip_reason(&self, cell: &Cell) -> Option<String> {
        let scene = &self.scenes[cell.scene].scene;
        if let Err(reason) = self.config.methods[cell.method].check(&scene.objects, scene.view.from)
        {
            return Some(reason);
        }
        let objects = scene.objects.len();
        let cost = objects as f64 * cell.primary_rays() as f64;
        let brute = self.method(cell) == MethodName::rays(AccelKind::Brute);
        (brute && cost > self.config.brute_limit).then(|| {
            format!(
                "brute force would make about {cost:.2e} intersection tests ({objects} objects x {} primary rays), above the limit of {:.0e} (--brute-limit)",
                cell.primary_rays(),
                self.config.brute_limit
            )
        })
    }

    /// Runs every cell: the repeats in rounds (every cell once, then every
    /// cell again, ...), so that a burst of load from elsewhere on the
    /// machine falls on one repeat of many cells, which their medians
    /// discard, rather than on every repeat of one cell; then the
    /// phase-timing runs (beam cells and renders). Tells `progress` before
    /// each run.
    pub fn run(
        &self,
        progress: &mut dyn FnMut(&BenchProgress),
    ) -> Result<BenchResults, BenchError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.config.threads)
            .build()?;
        let cells = self.cells();
        let skips: Vec<Option<String>> = cells.iter().map(|c| self.skip_reason(c)).collect();
        let prepared = cells
            .iter()
            .map(|c| self.prepare(c))
            .collect::<Result<Vec<_>, BenchError>>()?;
        let measured: Vec<usize> = (0..cells.len()).filter(|&i| skips[i].is_none()).collect();
        // (cell, whether this is its phase-timing run)
        let schedule: Vec<(usize, bool)> = (0..self.config.repeats)
            .flat_map(|_| measured.iter().map(|&i| (i, false)))
            .chain(
                measured
                    .iter()
                    .filter(|&&i| {
                        self.config.methods[cells[i].method].beam.is_some()
                            || !self.config.primary_only
                    })
                    .map(|&i| (i, true)),
            )
            .collect();
        let work_total = schedule.iter().map(|&(i, _)| cells[i].primary_rays()).sum();
        let mut work_done = 0;
        let mut runs: Vec<Vec<Run>> = cells.iter().map(|_| Vec::new()).collect();
        let mut phases = vec![None; cells.len()];
        for (index, &(i, timed)) in schedule.iter().enumerate() {
            let cell = &cells[i];
            let bench_scene = &self.scenes[cell.scene];
            let run_name = match timed {
                false => format!("repeat {}/{}", runs[i].len() + 1, self.config.repeats),
                true => "phase timing".to_string(),
            };
            let what = format!(
                "{} {}x{} spp {} {}, {run_name}",
                bench_scene.spec,
                cell.width,
                cell.height,
                cell.spp,
                self.configuration(cell).name(self.config.shadows.len() > 1)
            );
            progress(&BenchProgress {
                index,
                runs: schedule.len(),
                what: &what,
                work_done,
                work_total,
            });
            let method = &bench_scene.methods[cell.method];
            let (settings, grid) = &prepared[i];
            let settings = RenderSettings {
                time_phases: timed,
                ..settings.clone()
            };
            let run = pool
                .install(|| self.run_once(&bench_scene.scene, method, &settings, grid))
                .map_err(|source| BenchError::Render {
                    scene: bench_scene.spec.clone(),
                    source,
                })?;
            match timed {
                false => runs[i].push(run),
                true => phases[i] = Some(run.stats),
            }
            work_done += cell.primary_rays();
        }
        let rows = cells
            .iter()
            .zip(skips)
            .zip(runs.into_iter().zip(phases))
            .map(|((cell, skip), (runs, timed))| {
                let bench_scene = &self.scenes[cell.scene];
                let beam = self.config.methods[cell.method].beam.is_some();
                Row {
                    scene: bench_scene.spec.clone(),
                    objects: bench_scene.scene.objects.len(),
                    method: self.method(cell),
                    shadows: cell.shadows,
                    width: cell.width,
                    height: cell.height,
                    spp: cell.spp,
                    tile: self.tile_pixels(cell),
                    primary_rays: cell.primary_rays(),
                    outcome: match skip {
                        Some(reason) => Outcome::Skipped(reason),
                        None => Outcome::Measured(Box::new(measurement(&runs, timed, beam))),
                    },
                }
            })
            .collect();
        Ok(BenchResults {
            meta: self.meta(),
            rows,
        })
    }

    fn meta(&self) -> Meta {
        let c = &self.config;
        let octree = c
            .methods
            .iter()
            .find_map(|m| m.accel.octree().or(m.beam.map(|b| b.octree)))
            .unwrap_or_default();
        Meta {
            octobeam: env!("CARGO_PKG_VERSION"),
            command: c.provenance.command.clone(),
            source: c.provenance.source.clone(),
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            threads: c.threads,
            repeats: c.repeats,
            primary_only: c.primary_only,
            brute_limit: c.brute_limit,
            paper_octree_rule: c.paper_octree_rule,
            octree_max_objects: octree.max_objects,
            octree_max_depth: octree.max_depth,
            max_depth: c.max_depth,
            shadows: c.shadows.clone(),
        }
    }

    /// The screen tile side of `cell`: the one asked for, or the default
    /// for its samples per pixel.
    fn tile_pixels(&self, cell: &Cell) -> u32 {
        self.config
            .tile_pixels
            .unwrap_or(crate::render::default_tile(cell.spp))
    }

    /// The render settings of `cell`.
    fn settings(&self, cell: &Cell) -> RenderSettings {
        RenderSettings {
            width: cell.width,
            height: cell.height,
            spp: cell.spp,
            jitter_seed: None,
            max_depth: self.config.max_depth,
            tile_pixels: self.tile_pixels(cell),
            show: None,
            time_phases: false,
            region: None,
            shadows: cell.shadows,
            shading: Default::default(),
        }
    }

    /// The render settings and sample grid of `cell`.
    fn prepare(&self, cell: &Cell) -> Result<(RenderSettings, SampleGrid), BenchError> {
        let bench_scene = &self.scenes[cell.scene];
        let settings = self.settings(cell);
        let grid =
            settings
                .sample_grid(&bench_scene.scene)
                .map_err(|source| BenchError::Render {
                    scene: bench_scene.spec.clone(),
                    source,
                })?;
        Ok((settings, grid))
    }

    /// Builds `method`'s structures and renders (or traces primary rays).
    fn run_once(
        &self,
        scene: &Scene,
        method: &Method,
        settings: &RenderSettings,
        grid: &SampleGrid,
    ) -> Result<Run, RenderError> {
        let start = Instant::now();
        let built = method.build(&scene.objects);
        let build = start.elapsed().as_secs_f64();
        let (primary_seconds, shading, stats) = if self.config.primary_only {
            let start = Instant::now();
            let stats = count_primary(grid, &built, settings.tile_pixels, settings.time_phases);
            (start.elapsed().as_secs_f64(), None, stats)
        } else {
            let out = render(scene, built.accel(), &built, settings, &|| {})?;
            (out.primary_seconds, Some(out.shading_seconds), out.stats)
        };
        Ok(Run {
            build,
            primary: primary_seconds,
            shading,
            total: start.elapsed().as_secs_f64(),
            stats,
            structure: built.structure(),
        })
    }
}

/// A measured cell from its timed runs (at least one) and the counters of
/// its phase-timing run, if it had one (`beam`: whether the method's
/// primary stage is the beam tracer, whose phase shares it gives).
fn measurement(runs: &[Run], timed: Option<TraceStats>, beam: bool) -> Measurement {
    let seconds = |nanos: fn(&TraceStats) -> u64| timed.as_ref().map(|t| nanos(t) as f64 * 1e-9);
    let spread = |f: fn(&Run) -> f64| Spread::of(&runs.iter().map(f).collect::<Vec<_>>());
    let first = &runs[0];
    Measurement {
        repeats: runs.len() as u32,
        build: spread(|r| r.build),
        primary: spread(|r| r.primary),
        shading: first
            .shading
            .map(|_| spread(|r| r.shading.unwrap_or(f64::NAN))),
        total: spread(|r| r.total),
        stats: first.stats,
        beam_phases: timed.filter(|_| beam).map(|t| t.beam.phase_shares()),
        shadow_seconds: seconds(|t| t.shadow_nanos).filter(|_| first.shading.is_some()),
        secondary_seconds: seconds(|t| t.secondary_nanos).filter(|_| first.shading.is_some()),
        structure: first.structure.clone(),
    }
}

/// Whether `n` is a square `k * k` (`k >= 1`), as samples per pixel must be.
pub fn is_square(n: u32) -> bool {
    let k = (n as f64).sqrt().round() as u32;
    n > 0 && k * k == n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_takes_median_min_and_max() {
        let s = Spread::of(&[3.0, 1.0, 2.0]);
        assert_eq!((s.median, s.min, s.max), (2.0, 1.0, 3.0));
        let s = Spread::of(&[4.0, 1.0, 2.0, 3.0]);
        assert_eq!((s.median, s.min, s.max), (2.5, 1.0, 4.0));
    }

    #[test]
    fn brute_force_is_skipped_above_the_limit() {
        let mut config = BenchConfig::quick();
        config.methods = vec![
            Method::of(MethodName::rays(AccelKind::Brute)),
            Method::of(MethodName::PAPER_BEAM),
        ];
        config.brute_limit = 400.0 * 320.0 * 200.0;
        let bench = Bench::new(config).unwrap();
        let skipped: Vec<_> = bench
            .cells()
            .into_iter()
            .filter_map(|c| bench.skip_reason(&c).map(|_| (c.scene, c.method, c.width)))
            .collect();
        // paper-random (400 objects) is at the limit at 320x200, above it at
        // 640x480; paper-cluster (65 objects) stays below.
        assert_eq!(skipped, [(0, 0, 640)]);
    }

    #[test]
    fn shadow_stages_are_the_innermost_dimension() {
        let mut config = BenchConfig::quick();
        config.shadows = vec![ShadowKind::Rays, ShadowKind::Beam];
        let bench = Bench::new(config).unwrap();
        let cells = bench.cells();
        // 2 scenes x 2 resolutions x 4 methods, each with both stages.
        assert_eq!(cells.len(), 2 * 2 * 4 * 2);
        for pair in cells.chunks(2) {
            assert_eq!(
                (pair[0].shadows, pair[1].shadows),
                (ShadowKind::Rays, ShadowKind::Beam)
            );
            assert_eq!(
                (pair[0].scene, pair[0].width, pair[0].method),
                (pair[1].scene, pair[1].width, pair[1].method)
            );
            assert_eq!(bench.settings(&pair[1]).shadows, ShadowKind::Beam);
        }
        assert_eq!((cells[2].method, cells[2].shadows), (1, ShadowKind::Rays));
    }

    #[test]
    fn configurations_are_labelled_by_stage_when_there_are_several() {
        let c = Configuration {
            method: MethodName::PAPER_BEAM,
            shadows: ShadowKind::LightBuffer,
        };
        assert_eq!(c.label(false), "beam (T.Haces)");
        assert_eq!(c.label(true), "beam (T.Haces), shadows light-buffer");
        assert_eq!(c.name(true), "beam, shadows light-buffer");
    }

    #[test]
    fn bad_configurations_are_errors() {
        let mut config = BenchConfig::quick();
        config.spp = vec![3];
        assert!(matches!(Bench::new(config), Err(BenchError::Config(_))));
        let mut config = BenchConfig::quick();
        config.methods.clear();
        assert!(matches!(Bench::new(config), Err(BenchError::Config(_))));
        let mut config = BenchConfig::quick();
        config.methods.push(config.methods[0]);
        assert!(matches!(Bench::new(config), Err(BenchError::Config(_))));
        let mut config = BenchConfig::quick();
        config.shadows.clear();
        assert!(matches!(Bench::new(config), Err(BenchError::Config(_))));
        let mut config = BenchConfig::quick();
        config.shadows = vec![ShadowKind::Beam, ShadowKind::Rays, ShadowKind::Beam];
        let err = Bench::new(config).err().map(|e| e.to_string());
        assert!(err.is_some_and(|e| e.contains("beam twice")));
        let mut config = BenchConfig::quick();
        config.primary_only = true;
        config.shadows = vec![ShadowKind::Rays, ShadowKind::Beam];
        let err = Bench::new(config).err().map(|e| e.to_string());
        assert!(err.is_some_and(|e| e.contains("--primary-only") && e.contains("shadow")));
        let mut config = BenchConfig::quick();
        config.scenes = vec!["no-such-scene".into()];
        let err = Bench::new(config).err().map(|e| e.to_string());
        assert!(err.is_some_and(|e| e.contains("no-such-scene")));
    }
}
