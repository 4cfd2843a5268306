//! # octobeam
//!
//! A Whitted ray tracer built to measure one idea: tracing primary rays in
//! **beams through an octree**, so that crossing empty space costs per beam
//! rather than per ray, against every classic acceleration structure, each
//! exact against brute force.
//!
//! Module map:
//! - [`math`]: vectors, rays, boxes.
//! - [`geometry`]: the NFF primitives and their intersection routines.
//! - [`scene`]: scenes, the exact NFF camera, the NFF parser.
//! - [`accel`]: the accelerator interface and the methods by name.
//! - [`visibility`]: primary visibility as its own stage.
//! - [`beam`]: the beam tracer: primary rays in beams through the octree.
//! - [`render`]: Whitted shading, sampling, tiles, image output.
//! - [`hits`]: the first-hit dump for cross-checking renderers.
//! - [`random`]: the seeded generator.
//! - [`stats`]: per-thread counters.
//! - [`bench`]: the paper's experiments: the matrix, its tables and plots.
//!
//! ```
//! use octobeam::{accel, render, scene::Scene, visibility::RayByRay};
//!
//! let scene = Scene::default_scene();
//! let bvh = accel::build(accel::AccelKind::Brute, &scene, &Default::default());
//! let mut settings = render::RenderSettings::for_scene(&scene);
//! (settings.width, settings.height) = (32, 32);
//! let out = render::render(&scene, &*bvh, &RayByRay { accel: &*bvh }, &settings, &|| {}).unwrap();
//! assert_eq!(out.image.pixels.len(), 32 * 32);
//! assert!(out.stats.primary_hits > 0);
//! ```

pub mod accel;
pub mod beam;
pub mod bench;
pub mod geometry;
pub mod hits;
pub mod math;
pub mod random;
pub mod render;
pub mod scene;
pub mod stats;
pub mod visibility;
