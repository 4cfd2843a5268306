//! The Embree methods (the `embree` feature): `embree` is exact, and the
//! equivalence driver (`tests/equivalence.rs`) checks it with every other
//! exact accelerator; `embree-native`, Embree's own f32 primitives, is not,
//! and is checked here for what a float renderer can promise: the same
//! object as brute force at all but a few samples, each on a silhouette
//! (a neighbouring sample sees the object `embree-native` reports there) or
//! where two objects are met at one distance to f32 precision.
#![cfg(feature = "embree")]

use octobeam::accel::embree::{NativeOptions, Packet, Quality};
use octobeam::accel::{AccelKind, AccelSpec};
use octobeam::method::{Method, MethodName};
use octobeam::render::trace_primary;
use octobeam::sampling::SampleGrid;
use octobeam::scene::generate::Generator;
use octobeam::scene::{Camera, Scene};

mod common;
use common::{failed, load_spd, octobeam, scratch, stderr, stdout, succeeded, SPD_SCENES};

/// The object seen at every sample of `grid` (row-major), by `method`.
fn objects_seen(grid: &SampleGrid, method: &Method, scene: &Scene) -> Vec<Option<u32>> {
    let built = method.build(&scene.objects);
    let (tiles, _) = trace_primary(grid, &built, 16, false, false, &|| {});
    let width = grid.lattice_width() as usize;
    let mut seen = vec![None; width * grid.lattice_height() as usize];
    for traced in tiles {
        for ((a, b), hit) in traced.tile.cells().zip(&traced.hits) {
            seen[b as usize * width + a as usize] = hit.map(|h| h.object);
        }
    }
    seen
}

/// Asserts that `got` differs from the exact `expected` at no more than
/// `per_10000` samples in 10,000, and only on a silhouette (a neighbour of
/// the sample, of the 8 around it, sees in `expected` what `got` reports)
/// or where both objects are met at the same distance to f32 precision
/// (`depth_tie`, given the sample's index and the two objects).
fn assert_agrees_on_silhouettes(
    expected: &[Option<u32>],
    got: &[Option<u32>],
    width: usize,
    per_10000: usize,
    depth_tie: impl Fn(usize, Option<u32>, Option<u32>) -> bool,
    what: &str,
) {
    let height = expected.len() / width;
    let mut differing = 0;
    for y in 0..height {
        for x in 0..width {
            let i = y * width + x;
            if got[i] == expected[i] {
                continue;
            }
            differing += 1;
            let on_silhouette = (y.saturating_sub(1)..(y + 2).min(height)).any(|ny| {
                (x.saturating_sub(1)..(x + 2).min(width))
                    .any(|nx| expected[ny * width + nx] == got[i])
            });
            assert!(
                on_silhouette || depth_tie(i, got[i], expected[i]),
                "{what}: sample ({x}, {y}) sees {:?}, exactly {:?}, and no neighbour sees {:?}",
                got[i],
                expected[i],
                got[i]
            );
        }
    }
    assert!(
        differing * 10_000 <= per_10000 * expected.len(),
        "{what}: {differing} of {} samples differ",
        expected.len()
    );
}

#[test]
fn embree_native_agrees_with_brute_force_but_on_silhouettes() {
    let mut scenes: Vec<(String, Scene)> = SPD_SCENES
        .iter()
        .map(|name| (name.to_string(), load_spd(name)))
        .collect();
    for generator in Generator::all() {
        scenes.push((generator.name().into(), generator.scene(1).unwrap()));
    }
    for (name, scene) in &scenes {
        let grid = SampleGrid::new(Camera::new(&scene.view, 513, 513).unwrap(), 1, None);
        // bvh-sah stands for brute force (the equivalence driver proves
        // them equal), which would take minutes here.
        let exact = objects_seen(
            &grid,
            &Method::of(MethodName::rays(AccelKind::BvhSah)),
            scene,
        );
        for packet in [Packet::Single, Packet::Four, Packet::Eight, Packet::Sixteen] {
            let method = Method {
                accel: AccelSpec::EmbreeNative(NativeOptions {
                    packet,
                    quality: Quality::default(),
                }),
                beam: None,
            };
            let got = objects_seen(&grid, &method, scene);
            let what = format!("{name}, packets of {}", packet.name());
            // One sample in 10,000 everywhere but on rings-7, whose
            // cylinders meet at joints seen edge-on: there Embree differs at
            // 30 (measured on a processor with AVX-512) to 63 (AVX2 only) of
            // 263,169 samples, each at a joint of two consecutive
            // cylinders, where merely rounding the exact rays to f32 changes
            // the first object at 218 samples: the bound is those 218 (8.3
            // in 10,000), whichever kernels Embree picks.
            let per_10000 = if name == "rings-7" { 9 } else { 1 };
            let depth_tie = |i: usize, a: Option<u32>, b: Option<u32>| {
                let ray = grid.ray((i % 513) as u32, (i / 513) as u32);
                let t = |o: Option<u32>| o.and_then(|o| scene.objects[o as usize].intersect(&ray));
                matches!((t(a), t(b)), (Some(x), Some(y)) if (x - y).abs() <= x.abs() * 1e-6)
            };
            assert_agrees_on_silhouettes(&exact, &got, 513, per_10000, depth_tie, &what);
        }
    }
}

/// Beams with `embree-native` for the other rays keep their primary
/// visibility exact: the samples they hand over walk the beams' octree, not
/// Embree's f32 kernels. A threshold above any beam's samples hands every
/// sample over after its first occupied cell.
#[test]
fn beams_never_hand_primary_rays_to_embree_native() {
    // rings-7 at 513x513: where embree-native alone differs most (above).
    for name in ["rings-7", "gears-4"] {
        let scene = load_spd(name);
        let grid = SampleGrid::new(Camera::new(&scene.view, 513, 513).unwrap(), 1, None);
        let exact = objects_seen(
            &grid,
            &Method::of(MethodName::rays(AccelKind::BvhSah)),
            &scene,
        );
        let mut method = Method::of(MethodName::beam(AccelKind::EmbreeNative));
        if let Some(beam) = &mut method.beam {
            beam.threshold = 1_000_000;
        }
        assert_eq!(objects_seen(&grid, &method, &scene), exact, "{name}");
    }
}

/// The shadow rays `render --stats` counts as blocked, with `options`.
fn shadow_blocked(scene: &str, options: &[&str]) -> u64 {
    let image = scratch("embree", "shadow_blocked").join("image.png");
    let mut args = vec![
        "render",
        scene,
        "--width",
        "160",
        "--height",
        "128",
        "--max-depth",
        "2",
    ];
    args.extend_from_slice(&["--stats", "-o", image.to_str().unwrap()]);
    args.extend_from_slice(options);
    let out = octobeam(&args);
    succeeded(&out, &format!("{scene} {options:?}"));
    let stats: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    stats["counters"]["shadow_blocked"].as_u64().unwrap()
}

#[test]
fn embree_native_shadows_have_no_acne_in_any_shadow_stage() {
    // Hit points from Embree are f32-precise: shadow and secondary rays
    // start at its surface offset in every stage, not only through its
    // own occlusion queries (the light buffers once blocked eight times
    // too many of teapot-6's shadow rays, by the surfaces they left).
    for scene in ["teapot-6", "mount-6", "balls-4"] {
        let exact = shadow_blocked(scene, &[]) as f64;
        for stage in ["rays", "cache", "light-buffer", "beam"] {
            let native = [
                "--accel",
                "embree-native",
                "--primary",
                "rays",
                "--shadows",
                stage,
            ];
            let blocked = shadow_blocked(scene, &native) as f64;
            assert!(
                (blocked - exact).abs() <= 0.01 * exact,
                "{scene} {stage}: {blocked} blocked against {exact}"
            );
        }
    }
}

#[test]
fn embree_native_refuses_scenes_beyond_its_f32_range() {
    let dir = scratch("embree", "f32_range");
    // A sphere and a triangle, `scale` across, `offset` from the origin.
    let scene = |name: &str, scale: f64, offset: f64| {
        let p =
            |x: f64, y: f64, z: f64| format!("{} {} {}", x * scale + offset, y * scale, z * scale);
        let text = format!(
            "v from {} at {} up 0 0 1 angle 40 hither {} resolution 32 24\nl {}\nf 1 1 1 0.7 0.3 10 0 1\n\
             s {} {}\np 3\n{}\n{}\n{}\n",
            p(0.0, -8.0, 2.0),
            p(0.0, 0.0, 0.0),
            scale,
            p(4.0, -4.0, 6.0),
            p(0.0, 0.0, 0.0),
            scale,
            p(-3.0, -1.0, -1.0),
            p(3.0, -1.0, -1.0),
            p(0.0, 3.0, -1.0),
        );
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let many = dir.join("many.nff");
    let circle: String = (0..20_000)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 20_000.0;
            format!("{} {} -1\n", 3.0 * a.cos(), 3.0 * a.sin())
        })
        .collect();
    // The same scene in range, and with a polygon of 20,000 vertices.
    let near = scene("near.nff", 1.0, 0.0);
    let text = std::fs::read_to_string(&near).unwrap();
    std::fs::write(&many, format!("{text}p 20000\n{circle}")).unwrap();
    let cases = [
        // Ear clipping is quadratic in a polygon's vertices.
        (many, "20000 vertices"),
        // Embree asserted (aborting the process) on rays from beyond 1.8e18.
        (scene("huge.nff", 1e18, 0.0), "above 1e15"),
        // Its f32 tests found wrong objects, or none.
        (scene("tiny.nff", 1e-20, 0.0), "below 1e-12"),
        // Shadow acne: f32 hit points rounded past its surface offset.
        (scene("far.nff", 1.0, 1e5), "times the"),
    ];
    for (path, why) in &cases {
        let path = path.to_str().unwrap();
        for command in ["hits", "stats"] {
            let mut args = vec![command, path, "--accel", "embree-native"];
            if command == "hits" {
                args.push("--summary");
            }
            let out = octobeam(&args);
            failed(&out, &format!("{command} {path}"));
            let message = stderr(&out);
            assert!(
                message.contains("embree-native (f32) cannot render this scene faithfully")
                    && message.contains(why),
                "{path}: {message}"
            );
            // The exact methods render it.
            let exact: Vec<&str> = args
                .iter()
                .copied()
                .filter(|a| !a.starts_with("--accel") && *a != "embree-native")
                .collect();
            succeeded(&octobeam(&exact), path);
        }
    }
    // A benchmark skips the cell, with the reason in its row.
    let out_dir = dir.join("bench");
    let scenes = format!("{},{}", cases[0].0.display(), near.display());
    let out = octobeam(&[
        "bench",
        "--scenes",
        &scenes,
        "--methods",
        "embree-native",
        "--resolutions",
        "32x24",
        "--primary-only",
        "--quiet",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    succeeded(&out, "bench");
    let table = std::fs::read_to_string(out_dir.join("results.csv")).unwrap();
    let rows: Vec<&str> = table.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "{table}");
    assert!(
        rows[0].contains("skipped") && rows[0].contains("its ear clipping takes"),
        "{table}"
    );
    assert!(rows[1].contains("measured"), "{table}");
}

#[test]
fn stats_report_embree_build_quality_and_time() {
    for (accel, geometry) in [("embree", "geometry"), ("embree-native", "triangles")] {
        let out = octobeam(&[
            "stats",
            "scenes/gears-4.nff",
            "--accel",
            accel,
            "--embree-quality",
            "high",
        ]);
        succeeded(&out, accel);
        let report: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
        let embree = &report["embree"];
        assert_eq!(embree["build_quality"], "high", "{accel}: {report}");
        assert!(embree.get(geometry).is_some(), "{accel}: {report}");
        assert!(
            report["build_seconds"].as_f64().is_some(),
            "{accel}: {report}"
        );
    }
}
