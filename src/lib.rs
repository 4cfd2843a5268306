//! # octobeam
//!
//! A Whitted ray tracer built to measure one idea: tracing primary rays in
//! **beams through an octree**, so that crossing empty space costs per beam
//! rather than per ray, against every classic acceleration structure, each
//! exact against brute force.
//!
//! Module map, in layers: each module imports only from those above it
//! (checked by `tests/layers.rs`).
//! - [`math`], [`random`], [`stats`], [`limits`], [`output`]: vectors,
//!   rays and boxes; the seeded generator; per-thread counters; the caps on
//!   every size a user gives; atomic file output.
//! - [`geometry`]: the NFF primitives and their intersection routines.
//! - [`scene`]: scenes, the exact NFF camera, the NFF parser, generators.
//! - [`sampling`]: the sample lattice of an image and its tiles.
//! - [`accel`]: ray-by-ray accelerators, each with its own options.
//! - [`visibility`]: primary visibility as its own stage.
//! - [`beam`]: the beam tracer: primary rays in beams through the octree.
//! - [`method`]: methods as compositions of a primary stage and an
//!   accelerator, by name; the default method.
//! - [`render`]: Whitted shading and its shadow stage, tiles and regions,
//!   image output.
//! - [`hits`]: the first-hit dump for cross-checking renderers.
//! - [`part`]: region files, the parts of an image rendered apart, and
//!   their exact merge.
//! - [`bench`]: the paper's experiments: the matrix, its tables and plots.
//!
//! ```
//! use octobeam::{method::{Method, MethodName}, render, scene::Scene};
//!
//! let scene = Scene::default_scene();
//! let method = Method::of(MethodName::DEFAULT).build(&scene.objects);
//! let mut settings = render::RenderSettings::for_scene(&scene);
//! (settings.width, settings.height) = (32, 32);
//! let out = render::render(&scene, method.accel(), &method, &settings, &|| {}).unwrap();
//! assert_eq!(out.image.pixels.len(), 32 * 32);
//! assert!(out.stats.primary_hits > 0);
//! ```

pub mod accel;
pub mod beam;
pub mod bench;
pub mod geometry;
pub mod hits;
pub mod limits;
pub mod math;
pub mod method;
pub mod output;
pub mod part;
pub mod random;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod stats;
pub mod visibility;
