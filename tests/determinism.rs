//! The same image, to the bit, whatever the number of threads and the tile
//! size: every pixel's `f64` channels (compared by `to_bits`), its 8-bit
//! value and every counter agree between thread pools of 1, 2 and 3 threads,
//! for one and several samples per pixel, regular and jittered, and for
//! several tile sizes (including 1 pixel and one tile larger than the image).
//! (Counters that depend on the tiles by design, the beams' and the shadow
//! cache's, which starts empty in every tile, are compared between thread
//! counts at one tile size; brute force with shadow rays one by one across
//! tile sizes too.)
//!
//! Why it holds: a sample's colour depends only on its lattice cell (the
//! jitter is a hash of seed and cell), a pixel's samples always lie in one
//! tile and are summed in the same order, and tiles are gathered in tile
//! order; counters are integers.

use octobeam::accel::AccelKind;
use octobeam::method::MethodName;
use octobeam::render::shadows::ShadowKind;
use octobeam::render::{RenderOutput, RenderSettings};
use octobeam::scene::Scene;
use octobeam::stats::TraceStats;

mod common;

use common::render_in_pool;

const BRUTE: MethodName = MethodName::rays(AccelKind::Brute);

/// Everything a render produces that must be reproducible.
#[derive(Debug, PartialEq)]
struct Fingerprint {
    bits: Vec<[u64; 3]>,
    rgb8: Vec<u8>,
    stats: TraceStats,
}

fn fingerprint(out: &RenderOutput) -> Fingerprint {
    Fingerprint {
        bits: out
            .image
            .pixels
            .iter()
            .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
            .collect(),
        rgb8: out.image.to_rgb8(),
        stats: out.stats,
    }
}

/// Renders with every thread count and tile size; all must agree with the
/// first (1 thread, the first tile size).
fn check(scene: &Scene, what: &str, width: u32, height: u32, spp: u32, jitter: Option<u64>) {
    let settings = |tile_pixels| RenderSettings {
        width,
        height,
        spp,
        jitter_seed: jitter,
        max_depth: 5,
        tile_pixels,
        show: None,
        time_phases: false,
        region: None,
        shadows: ShadowKind::Rays,
        shading: Default::default(),
    };
    let mut reference: Option<Fingerprint> = None;
    for tile in [16, 7, 1, 1000] {
        for threads in [1, 2, 3] {
            let got = fingerprint(&render_in_pool(scene, &settings(tile), threads, BRUTE));
            assert_eq!(got.bits.len(), (width * height) as usize);
            match &reference {
                None => reference = Some(got),
                Some(r) => {
                    if *r != got {
                        let first = r.bits.iter().zip(&got.bits).position(|(a, b)| a != b);
                        panic!(
                            "{what}, spp {spp}, jitter {jitter:?}: {threads} threads with tiles of \
                             {tile} differ from 1 thread with tiles of 16 (first pixel differing: \
                             {first:?}; counters equal: {})",
                            r.stats == got.stats
                        );
                    }
                }
            }
        }
    }
    let r = reference.unwrap();
    // The default method with the default shadow stage (the cache): the
    // same pixels to the bit, and its own counters the same for every
    // thread count (its beams and caches depend on the tiles).
    let runs = [(16, 1), (16, 3), (7, 2)].map(|(tile, threads)| {
        let settings = RenderSettings {
            shadows: ShadowKind::default(),
            ..settings(tile)
        };
        fingerprint(&render_in_pool(
            scene,
            &settings,
            threads,
            MethodName::DEFAULT,
        ))
    });
    for run in &runs {
        assert!(
            run.bits == r.bits,
            "{what}, spp {spp}: the default method's pixels differ from brute force's"
        );
    }
    assert!(
        runs[0] == runs[1],
        "{what}, spp {spp}: the default method differs between 1 and 3 threads"
    );
    assert!(r.stats.primary_hits > 0, "{what}: nothing hit");
    assert_eq!(r.stats.primary.rays, (width * height * spp) as u64);
}

#[test]
fn default_scene_one_sample() {
    // Sides that no tile size divides.
    check(&Scene::default_scene(), "default scene", 45, 34, 1, None);
}

#[test]
fn default_scene_four_samples() {
    check(&Scene::default_scene(), "default scene", 37, 29, 4, None);
}

#[test]
fn default_scene_jittered() {
    check(&Scene::default_scene(), "default scene", 33, 27, 4, Some(7));
    check(
        &Scene::default_scene(),
        "default scene",
        19,
        23,
        9,
        Some(12345),
    );
}

#[test]
fn spd_teapot() {
    let scene = common::load_spd("teapot-6");
    check(&scene, "teapot-6", 30, 30, 1, None);
    check(&scene, "teapot-6", 21, 17, 4, Some(3));
}

/// Different seeds give different jitter (the test above is not vacuous).
#[test]
fn seeds_matter() {
    let scene = Scene::default_scene();
    let settings = |seed| RenderSettings {
        width: 24,
        height: 24,
        spp: 4,
        jitter_seed: seed,
        max_depth: 5,
        tile_pixels: 16,
        show: None,
        time_phases: false,
        region: None,
        shadows: Default::default(),
        shading: Default::default(),
    };
    let regular = fingerprint(&render_in_pool(&scene, &settings(None), 2, BRUTE));
    let a = fingerprint(&render_in_pool(&scene, &settings(Some(1)), 2, BRUTE));
    let b = fingerprint(&render_in_pool(&scene, &settings(Some(2)), 2, BRUTE));
    assert_ne!(regular.bits, a.bits);
    assert_ne!(a.bits, b.bits);
}
