//! Helpers shared by the test crates: running the `octobeam` binary, the
//! SPD scenes in `scenes/`, and the equivalence driver of primary
//! visibility (each test crate uses some of them).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn octobeam(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_octobeam"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the octobeam binary runs")
}

pub fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Asserts success, showing stderr otherwise.
pub fn succeeded(out: &Output, what: &str) {
    assert!(
        out.status.success(),
        "{what}: exit {:?}, stderr:\n{}",
        out.status.code(),
        stderr(out)
    );
}

/// Asserts an orderly failure: a non-zero exit code, not a panic or a signal.
pub fn failed(out: &Output, what: &str) {
    let code = out.status.code();
    assert!(
        matches!(code, Some(c) if c != 0 && c != 101),
        "{what}: exit {code:?} (expected an error exit, not success, a panic or a signal), stderr:\n{}",
        stderr(out)
    );
    assert!(!stderr(out).contains("panicked"), "{what}: {}", stderr(out));
}

/// A fresh directory for one test's files, `target/tmp/GROUP/TEST`.
pub fn scratch(group: &str, test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The eight SPD scenes shipped in `scenes/`.
pub const SPD_SCENES: [&str; 8] = [
    "balls-4",
    "gears-4",
    "mount-6",
    "rings-7",
    "teapot-6",
    "tetra-6",
    "tree-11",
    "lattice-12",
];

/// Loads `scenes/NAME.nff` as the command line opens it (the tests run in
/// the package's root).
pub fn load_spd(name: &str) -> octobeam::scene::Scene {
    octobeam::scene::Scene::open(Path::new(name), &Default::default())
        .expect("the SPD scenes in scenes/ parse")
}

/// Hits as bits: object and `t` to the bit.
pub fn bits(hit: Option<octobeam::accel::Hit>) -> Option<(u32, u64)> {
    hit.map(|h| (h.object, h.t.to_bits()))
}

/// The equivalence driver of primary visibility: `method`'s first hit of
/// every sample of `grid`, traced tile by tile (tiles of `tile` pixels, as
/// renders trace them), equals brute force's closest hit of the sample's
/// own ray, object and `t` to the bit.
pub fn assert_primary_exact(
    scene: &octobeam::scene::Scene,
    grid: &octobeam::sampling::SampleGrid,
    method: &octobeam::method::Composed,
    tile: u32,
    what: &str,
) {
    use octobeam::accel::AccelSpec;
    let brute = AccelSpec::Brute.build(&scene.objects);
    let mut counters = Default::default();
    let (tiles, _) = octobeam::render::trace_primary(grid, method, tile, false, false, &|| {});
    for traced in tiles {
        for ((a, b), &hit) in traced.tile.cells().zip(&traced.hits) {
            let expected = brute.intersect(&grid.ray(a, b), &mut counters);
            assert_eq!(
                bits(hit),
                bits(expected),
                "{what}: {} sample ({a}, {b}): {hit:?}, brute force {expected:?}",
                method.name()
            );
        }
    }
}

/// Renders `scene` with `method` (default options) in a pool of `threads`.
pub fn render_in_pool(
    scene: &octobeam::scene::Scene,
    settings: &octobeam::render::RenderSettings,
    threads: usize,
    method: octobeam::method::MethodName,
) -> octobeam::render::RenderOutput {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let method = octobeam::method::Method::of(method).build(&scene.objects);
        octobeam::render::render(scene, method.accel(), &method, settings, &|| {}).unwrap()
    })
}

/// Parses a hit dump: width, height and (ordinal, t) records.
pub fn parse_dump(bytes: &[u8]) -> (u32, u32, Vec<(i32, f32)>) {
    let newline = bytes
        .iter()
        .position(|&b| b == b'\n')
        .expect("a header line");
    let header = std::str::from_utf8(&bytes[..newline]).unwrap();
    let fields: Vec<&str> = header.split(' ').collect();
    assert_eq!(fields.len(), 3, "{header:?}");
    assert_eq!(fields[0], "HITS");
    let (w, h): (u32, u32) = (fields[1].parse().unwrap(), fields[2].parse().unwrap());
    let body = &bytes[newline + 1..];
    assert_eq!(body.len(), w as usize * h as usize * 8, "{header}");
    let records = body
        .chunks_exact(8)
        .map(|r| {
            (
                i32::from_le_bytes(r[..4].try_into().unwrap()),
                f32::from_le_bytes(r[4..].try_into().unwrap()),
            )
        })
        .collect();
    (w, h, records)
}
