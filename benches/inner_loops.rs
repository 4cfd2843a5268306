//! Criterion benches of the accelerators' inner loops, on stable Rust
//! (`cargo bench`; `cargo bench -- closest_hit` for one group):
//!
//! - `closest_hit`: the closest hits of a fixed set of rays (the primary
//!   rays of a 64x64 view of `scenes/teapot-6.nff`) through `octree-links`,
//!   `bvh-sah` and `grid`, and a 64-ray subset through brute force;
//! - `primary_tile`: primary visibility of one 32x32 tile at the centre of
//!   a 256x256 view, by the beam tracer (`beam`) and ray by ray through
//!   `octree-links` and `bvh-sah`, on teapot-6 and on the paper's
//!   `paper-cluster`.
//!
//! Throughput is in rays; `octobeam bench` measures whole renders.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use octobeam::accel::{AccelKind, AccelSpec};
use octobeam::math::Ray;
use octobeam::method::{Method, MethodName};
use octobeam::sampling::{SampleGrid, Tile};
use octobeam::scene::{Camera, ParseOptions, Scene};
use octobeam::stats::{RayCounters, TraceStats};
use octobeam::visibility::PrimaryVisibility;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

/// The SPD teapot, by the name `octobeam` takes (benches run in the package's root).
const TEAPOT: &str = "teapot-6";

/// A scene by the name `octobeam` takes (a file, or a generated scene).
fn scene(spec: &str) -> Scene {
    Scene::open(Path::new(spec), &ParseOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn grid(scene: &Scene, side: u32) -> SampleGrid {
    let camera = Camera::new(&scene.view, side, side).expect("a valid camera");
    SampleGrid::new(camera, 1, None)
}

fn closest_hit(c: &mut Criterion) {
    let scene = scene(TEAPOT);
    let grid = grid(&scene, 64);
    let rays: Vec<Ray> = (0..64)
        .flat_map(|b| (0..64).map(move |a| (a, b)))
        .map(|(a, b)| grid.ray(a, b))
        .collect();
    let subset: Vec<Ray> = rays.iter().step_by(64).copied().collect();
    let mut group = c.benchmark_group("closest_hit/teapot-6");
    for kind in [
        AccelKind::OctreeLinks,
        AccelKind::BvhSah,
        AccelKind::Grid,
        AccelKind::Brute,
    ] {
        let accel = AccelSpec::of(kind).build(&scene.objects);
        let rays = if kind == AccelKind::Brute {
            &subset
        } else {
            &rays
        };
        group.throughput(Throughput::Elements(rays.len() as u64));
        group.bench_function(kind.name(), |b| {
            b.iter(|| {
                let mut counters = RayCounters::default();
                rays.iter()
                    .filter(|ray| accel.intersect(black_box(ray), &mut counters).is_some())
                    .count()
            })
        });
    }
    group.finish();
}

fn primary_tile(c: &mut Criterion) {
    for (name, spec) in [("teapot-6", TEAPOT), ("paper-cluster", "paper-cluster")] {
        let scene = scene(spec);
        let grid = grid(&scene, 256);
        let tile = Tile {
            a0: 112,
            b0: 112,
            a1: 144,
            b1: 144,
        };
        let mut group = c.benchmark_group(format!("primary_tile/{name}"));
        group.throughput(Throughput::Elements(tile.len() as u64));
        for name in [
            MethodName::PAPER_BEAM,
            MethodName::rays(AccelKind::OctreeLinks),
            MethodName::rays(AccelKind::BvhSah),
        ] {
            let primary = Method::of(name).build(&scene.objects);
            group.bench_function(name.to_string(), |b| {
                b.iter(|| {
                    let mut hits = vec![None; tile.len()];
                    let mut stats = TraceStats::default();
                    primary.first_hits(&grid, black_box(&tile), &mut hits, &mut stats, None);
                    hits
                })
            });
        }
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = closest_hit, primary_tile
}
criterion_main!(benches);
