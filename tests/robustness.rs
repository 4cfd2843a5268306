//! Nothing a user types crashes the tool, exhausts memory or destroys a
//! file: every hostile or careless input ends in a clear error and a
//! non-zero exit (never a panic, an abort or a signal), or in a correct
//! result; a failed or interrupted run leaves a previous output file as it
//! was and no partial file beside it.

mod common;

use common::{failed, octobeam, parse_dump, stderr, stdout, succeeded};
use octobeam::output::{remove_pending, write_bytes, write_file, write_files_into};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Mutex;

fn scratch(test: &str) -> PathBuf {
    common::scratch("robustness", test)
}

fn s(path: &Path) -> &str {
    path.to_str().expect("UTF-8 path")
}

/// Writes an NFF scene of `objects` (NFF lines) under a small camera.
fn scene(dir: &Path, name: &str, objects: &str) -> PathBuf {
    let path = dir.join(name);
    let text = format!(
        "v from 0 -8 2 at 0 0 0 up 0 0 1 angle 40 hither 1 resolution 32 24\nl 4 -4 6\nf 1 1 1 0.7 0.3 10 0 1\n{objects}"
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// The file names in `dir`, sorted.
fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Fails with `what` in the message.
fn fails_saying(out: &Output, what: &str, context: &str) {
    failed(out, context);
    assert!(
        stderr(out).contains(what),
        "{context}: expected '{what}' in:\n{}",
        stderr(out)
    );
}

/// Runs octobeam through `sh -c` (for limits, traps and closed streams).
fn sh(script: &str) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(script)
        .env("OCTOBEAM", env!("CARGO_BIN_EXE_octobeam"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sh runs")
}

#[test]
fn overlapping_objects_build_bounded_trees_for_every_method() {
    let dir = scratch("overlapping");
    let coincident = scene(&dir, "coincident.nff", &"s 0 0 0 1\n".repeat(9));
    let concentric: String = (1..=20)
        .map(|r| format!("s 0 0 0 {}\n", r as f64 * 0.1))
        .collect();
    let concentric = scene(&dir, "concentric.nff", &concentric);
    for path in [&coincident, &concentric] {
        for accel in [
            "octree-root",
            "octree-samet",
            "octree-links",
            "octree-revelles",
            "grid",
            "beam",
        ] {
            let out = octobeam(&["stats", s(path), "--accel", accel, "--max-objects", "1"]);
            succeeded(&out, &format!("stats {accel} {}", path.display()));
            let png = dir.join("out.png");
            let out = octobeam(&[
                "render",
                s(path),
                "--accel",
                accel,
                "--max-objects",
                "1",
                "-o",
                s(&png),
            ]);
            succeeded(&out, &format!("render {accel} {}", path.display()));
        }
        let report: serde_json::Value = serde_json::from_str(&stdout(&octobeam(&[
            "stats",
            s(path),
            "--primary",
            "rays",
            "--accel",
            "octree-links",
            "--max-objects",
            "1",
        ])))
        .unwrap();
        assert!(
            report["leaves_unseparated"].as_u64().unwrap() > 0,
            "{report}"
        );
        assert!(report["nodes"].as_u64().unwrap() < 10_000, "{report}");
    }
    // The paper's own rule on a mesh whose triangles share vertices.
    let out = octobeam(&[
        "stats",
        "tetra-6",
        "--primary",
        "rays",
        "--accel",
        "octree-links",
        "--max-objects",
        "2",
    ]);
    succeeded(&out, "tetra-6 with at most two objects per leaf");
    let report: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert!(
        report["nodes"].as_u64().unwrap() <= 64 * 4096 + (1 << 20),
        "{report}"
    );
    fails_saying(
        &octobeam(&["stats", "tetra-6", "--max-objects", "0"]),
        "--max-objects",
        "--max-objects 0",
    );
}

#[test]
fn sizes_beyond_the_limits_are_refused_before_allocating() {
    let dir = scratch("sizes");
    let png = dir.join("out.png");
    let o = s(&png);
    for (args, what) in [
        (
            vec!["render", "-o", o, "--width", "100000", "--height", "100000"],
            "--width",
        ),
        (
            vec!["render", "-o", o, "--width", "4294968", "--height", "1"],
            "--width",
        ),
        (vec!["render", "-o", o, "--spp", "1000000"], "--spp"),
        (
            vec!["render", "-o", o, "--tile", "2147483648", "--spp", "4"],
            "--tile",
        ),
        (vec!["render", "-o", o, "--threads", "10000"], "--threads"),
        (
            vec!["render", "-o", o, "--max-depth", "100000"],
            "--max-depth",
        ),
        (
            vec![
                "render", "-o", o, "--width", "65536", "--height", "65536", "--spp", "16",
            ],
            "memory",
        ),
        (
            vec![
                "render",
                "-o",
                o,
                "--width",
                "4096",
                "--height",
                "4096",
                "--memory-limit",
                "1M",
            ],
            "--memory-limit",
        ),
        (
            vec![
                "hits",
                "balls-4",
                "-o",
                o,
                "--width",
                "65536",
                "--height",
                "65536",
                "--memory-limit",
                "1G",
            ],
            "memory",
        ),
        (
            vec![
                "bench",
                "--scenes",
                "paper-random",
                "--methods",
                "beam",
                "--resolutions",
                "65536x65536",
                "--memory-limit",
                "1G",
                "--out",
                s(&dir),
                "--quiet",
            ],
            "memory",
        ),
    ] {
        fails_saying(&octobeam(&args), what, &args.join(" "));
    }
    assert!(!png.exists(), "nothing written by refused runs");
    assert!(
        entries(&dir).is_empty(),
        "nothing in the bench directory either"
    );
}

#[test]
fn deep_mirrors_render_at_the_depth_cap() {
    let dir = scratch("mirrors");
    let mirrors = scene(
        &dir,
        "mirrors.nff",
        "f 1 1 1 0 1 10 0 1\np 4\n-5 -1 -5\n5 -1 -5\n5 -1 5\n-5 -1 5\np 4\n-5 1 -5\n-5 1 5\n5 1 5\n5 1 -5\n",
    );
    let png = dir.join("out.png");
    let out = octobeam(&[
        "render",
        s(&mirrors),
        "--max-depth",
        "64",
        "-o",
        s(&png),
        "--width",
        "8",
        "--height",
        "8",
    ]);
    succeeded(&out, "two facing mirrors at the depth cap");
}

#[test]
fn objects_beyond_the_largest_magnitude_are_errors_naming_the_value() {
    let dir = scratch("huge");
    let huge = scene(&dir, "huge.nff", "s 0 0 0 1\ns 1e200 0 0 1\n");
    let out = octobeam(&["render", s(&huge), "-o", s(&dir.join("out.png"))]);
    fails_saying(&out, "1e200", "a sphere at 1e200");
    assert!(stderr(&out).contains("huge.nff:5:"), "{}", stderr(&out));
}

#[test]
fn objects_at_the_largest_magnitude_are_handled_exactly() {
    let dir = scratch("far");
    let far = scene(
        &dir,
        "far.nff",
        "s 0 0 0 1\ns 1e150 0 0 1e149\np 3\n-1e150 -1e150 -5\n1e150 -1e150 -5\n0 1e150 -5\n",
    );
    assert_ne!(every_method_agrees(&far), "0");
}

#[test]
fn objects_at_the_smallest_sizes_are_handled_exactly_and_smaller_ones_refused() {
    let dir = scratch("tiny");
    // A quadrilateral and `more` (NFF), camera and all scaled by `scale`.
    let scaled = |name: &str, scale: &str, more: &str| {
        let path = dir.join(name);
        let text = format!(
            "v from 0 -8{scale} 2{scale} at 0 0 0 up 0 0 1 angle 40 hither 1{scale} resolution 32 24\n\
             l 4{scale} -4{scale} 6{scale}\nf 1 1 1 0.7 0.3 10 0 1\n\
             p 4\n-3{scale} -1{scale} -1{scale}\n3{scale} -1{scale} -1{scale}\n\
             3{scale} 3{scale} -1{scale}\n-2{scale} 3{scale} -1{scale}\n{more}"
        );
        std::fs::write(&path, text).unwrap();
        path
    };
    // A cylinder and a sphere at `scale`.
    let round = |scale: &str| {
        format!(
            "c\n-2{scale} 0 -1{scale} 0.5{scale}\n-2{scale} 0 1{scale} 0.5{scale}\n\
             s 1{scale} 0 0 1{scale}\n"
        )
    };
    // The object hit at each pixel centre, by the default method, after
    // every method agreed with brute force on how many pixels hit.
    let hit_objects = |scene: &Path| {
        every_method_agrees(scene);
        let dump = dir.join("hits.bin");
        succeeded(&octobeam(&["hits", s(scene), "-o", s(&dump)]), "hits");
        let (_, _, records) = parse_dump(&std::fs::read(&dump).unwrap());
        let objects: Vec<i32> = records.iter().map(|&(object, _)| object).collect();
        assert!(objects.iter().any(|&o| o >= 0), "{}", scene.display());
        objects
    };
    // Spheres and cones keep their hits down to radii of 1e-150, polygons
    // down to sizes of about 1e-161.
    let unit = hit_objects(&scaled("unit.nff", "", &round("")));
    let small = hit_objects(&scaled("small.nff", "e-149", &round("e-149")));
    assert_eq!(small, unit, "all at 1e-149");
    let unit = hit_objects(&scaled("flat.nff", "", ""));
    let smaller = hit_objects(&scaled("smaller.nff", "e-160", ""));
    assert_eq!(smaller, unit, "a polygon at 1e-160");
    // Smaller ones are refused, naming the line and the defect.
    let out = octobeam(&["hits", s(&scaled("polygon.nff", "e-165", "")), "--summary"]);
    fails_saying(
        &out,
        "polygon.nff:4:1: expected a non-degenerate polygon",
        "a polygon 1e-165 across",
    );
    // Below radii of 1e-150 the quadratic's squares underflow and the
    // object would be hit where it is not.
    let tiny = [
        (
            "sphere.nff",
            "sphere, found a radius",
            "s 1e-140 0 0 1e-151\n",
        ),
        (
            "cone.nff",
            "cone, found radii",
            "c\n0 0 -1e-140 1e-151\n0 0 1e-140 0\n",
        ),
    ];
    for (name, what, object) in tiny {
        fails_saying(
            &octobeam(&["hits", s(&scaled(name, "e-140", object)), "--summary"]),
            &format!("{name}:9:1: expected a non-degenerate {what} of magnitude below 1e-150"),
            name,
        );
    }
}

/// The number of pixel centres of `scene` that hit, by `hits --summary`
/// with `method`'s options.
fn hits_summary(scene: &Path, method: &[&str]) -> String {
    let mut args = vec!["hits", s(scene), "--summary"];
    args.extend_from_slice(method);
    let out = octobeam(&args);
    succeeded(&out, &format!("hits {} {method:?}", scene.display()));
    stdout(&out).trim().to_string()
}

/// Every accelerator, with beams and ray by ray, finds as many hits on
/// `scene` as brute force; returns that number.
fn every_method_agrees(scene: &Path) -> String {
    let brute = hits_summary(scene, &["--primary", "rays", "--accel", "brute"]);
    let mut accels = vec![
        "octree-links",
        "octree-revelles",
        "grid",
        "bvh-sah",
        "bvh-wide",
    ];
    if cfg!(feature = "embree") {
        accels.push("embree");
    }
    for accel in accels {
        assert_eq!(
            hits_summary(scene, &["--accel", accel]),
            brute,
            "beam+{accel}"
        );
        let rays = hits_summary(scene, &["--primary", "rays", "--accel", accel]);
        assert_eq!(rays, brute, "{accel}");
    }
    brute
}

#[test]
fn a_failed_write_keeps_the_previous_image_and_leaves_no_partial_file() {
    let dir = scratch("full_disk");
    let png = dir.join("out.png");
    succeeded(
        &octobeam(&["render", "-o", s(&png), "--width", "64", "--height", "64"]),
        "first render",
    );
    let previous = std::fs::read(&png).unwrap();
    // A file-size limit of 4 KiB, as a full disk: the next write fails.
    for (format, name) in [("png", "out.png"), ("ppm", "out.ppm")] {
        let target = dir.join(name);
        if format == "ppm" {
            succeeded(
                &octobeam(&[
                    "render",
                    "-o",
                    s(&target),
                    "--width",
                    "64",
                    "--height",
                    "64",
                ]),
                "ppm",
            );
        }
        let before = std::fs::read(&target).unwrap();
        let out = sh(&format!(
            "ulimit -f 4; exec \"$OCTOBEAM\" render -o '{}' --width 400 --height 400",
            s(&target)
        ));
        // Reported (SIGXFSZ is ignored), not killed by the signal.
        let context = format!("render {format} past the file-size limit");
        fails_saying(&out, "File too large", &context);
        assert_eq!(
            std::fs::read(&target).unwrap(),
            before,
            "{format} unchanged"
        );
    }
    assert_eq!(std::fs::read(&png).unwrap(), previous);
    assert_eq!(
        entries(&dir),
        ["out.png", "out.ppm"],
        "no partial file left"
    );
    // The same for a hits dump, a generated scene and a benchmark.
    let dump = dir.join("hits.bin");
    std::fs::write(&dump, b"previous dump").unwrap();
    let out = sh(&format!(
        "ulimit -f 4; exec \"$OCTOBEAM\" hits balls-4 -o '{}' --width 300 --height 300",
        s(&dump)
    ));
    failed(&out, "hits past the limit");
    assert_eq!(std::fs::read(&dump).unwrap(), b"previous dump");
    let nff = dir.join("scene.nff");
    std::fs::write(&nff, b"previous scene").unwrap();
    let out = sh(&format!(
        "ulimit -f 4; exec \"$OCTOBEAM\" gen paper-random -o '{}'",
        s(&nff)
    ));
    failed(&out, "gen past the limit");
    assert_eq!(std::fs::read(&nff).unwrap(), b"previous scene");
    assert_eq!(
        entries(&dir),
        ["hits.bin", "out.png", "out.ppm", "scene.nff"]
    );
}

#[test]
fn a_bench_writes_all_its_files_or_none() {
    let dir = scratch("bench_files");
    std::fs::write(dir.join("report.md"), b"previous report").unwrap();
    std::fs::write(dir.join("notes.txt"), b"the user's own").unwrap();
    let out = sh(&format!(
        "ulimit -f 8; exec \"$OCTOBEAM\" bench --quick --methods beam --resolutions 64x48 --quiet --out '{}'",
        s(&dir)
    ));
    failed(&out, "bench past the file-size limit");
    assert_eq!(
        std::fs::read(dir.join("report.md")).unwrap(),
        b"previous report"
    );
    assert_eq!(entries(&dir), ["notes.txt", "report.md"], "nothing partial");
    let out = octobeam(&[
        "bench",
        "--quick",
        "--methods",
        "beam",
        "--resolutions",
        "64x48",
        "--quiet",
        "--out",
        s(&dir),
    ]);
    succeeded(&out, "bench");
    assert_ne!(
        std::fs::read(dir.join("report.md")).unwrap(),
        b"previous report"
    );
    assert_eq!(
        std::fs::read(dir.join("notes.txt")).unwrap(),
        b"the user's own"
    );
    assert!(
        entries(&dir).iter().all(|n| !n.starts_with('.')),
        "{:?}",
        entries(&dir)
    );
}

#[test]
fn an_interrupted_render_leaves_the_previous_image() {
    let dir = scratch("interrupt");
    let png = dir.join("out.png");
    std::fs::write(&png, b"previous").unwrap();
    let out = sh(&format!(
        "\"$OCTOBEAM\" render balls-4 --primary rays --accel brute -o '{}' & pid=$!; sleep 1; kill -INT $pid; wait $pid",
        s(&png)
    ));
    assert_eq!(out.status.code(), Some(130), "{}", stderr(&out));
    assert_eq!(std::fs::read(&png).unwrap(), b"previous");
    assert_eq!(entries(&dir), ["out.png"]);
}

#[test]
fn output_streams_and_paths_that_cannot_be_written_are_errors() {
    let dir = scratch("streams");
    let out = sh("exec \"$OCTOBEAM\" gen paper-random > /dev/full");
    fails_saying(&out, "standard output", "gen to a full device");
    // A closed pipe is not an error: `octobeam gen ... | head`.
    let out = sh("\"$OCTOBEAM\" gen paper-random | head -n 1");
    succeeded(&out, "gen | head");
    let nff = scene(&dir, "scene.nff", "s 0 0 0 1\n");
    let before = std::fs::read(&nff).unwrap();
    let out = octobeam(&["render", s(&nff), "-o", s(&nff)]);
    fails_saying(&out, "refusing to overwrite", "-o naming the scene");
    assert_eq!(std::fs::read(&nff).unwrap(), before);
    // The scene reached by its SPD name, and through a hard link.
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/tetra-6.nff");
    let out = octobeam(&["render", "tetra-6", "-o", s(&shipped)]);
    fails_saying(&out, "refusing to overwrite", "-o naming the shipped scene");
    let link = dir.join("link.nff");
    std::fs::hard_link(&nff, &link).unwrap();
    let out = octobeam(&["render", s(&nff), "-o", s(&link)]);
    fails_saying(
        &out,
        "refusing to overwrite",
        "-o naming a hard link of the scene",
    );
    assert_eq!(std::fs::read(&nff).unwrap(), before);
    // Targets that are no regular files are written into, not replaced.
    succeeded(
        &octobeam(&["render", "-o", "/dev/null", "--width", "8", "--height", "8"]),
        "-o /dev/null",
    );
    assert!(Path::new("/dev/null")
        .metadata()
        .is_ok_and(|m| !m.is_file()));
}

#[test]
fn scene_files_that_are_not_files_are_refused_at_once() {
    let dir = scratch("not_files");
    let fifo = dir.join("fifo.nff");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let png = dir.join("out.png");
    fails_saying(
        &octobeam(&["render", s(&fifo), "-o", s(&png)]),
        "a FIFO",
        "a FIFO",
    );
    fails_saying(&octobeam(&["info", "/dev/zero"]), "a device", "/dev/zero");
    fails_saying(&octobeam(&["info", s(&dir)]), "a directory", "a directory");
}

#[test]
fn parsing_is_friendly_to_boms_bow_ties_and_long_tokens() {
    let dir = scratch("parsing");
    let bom = dir.join("bom.nff");
    let mut text = b"\xEF\xBB\xBF".to_vec();
    text.extend_from_slice(
        b"v from 0 -8 2 at 0 0 0 up 0 0 1 angle 40 hither 1 resolution 8 8\ns 0 0 0 1\n",
    );
    std::fs::write(&bom, text).unwrap();
    succeeded(&octobeam(&["info", s(&bom)]), "a UTF-8 byte-order mark");
    let bow_tie = scene(&dir, "bow-tie.nff", "p 4\n0 0 0\n1 0 1\n1 0 0\n0 0 1\n");
    fails_saying(
        &octobeam(&["info", s(&bow_tie)]),
        "self-intersecting",
        "a bow-tie",
    );
    let long = scene(
        &dir,
        "long.nff",
        &format!("s 0 0 0 {}\n", "9".repeat(1_000_000)),
    );
    let out = octobeam(&["info", s(&long)]);
    failed(&out, "a million-digit radius");
    assert!(
        stderr(&out).len() < 400,
        "the token is not echoed whole: {} bytes",
        stderr(&out).len()
    );
    assert!(stderr(&out).contains("(1000000 bytes)"), "{}", stderr(&out));
}

// ---- atomic output, through the library ------------------------------------

/// These tests share the process's list of pending temporaries.
static SERIAL: Mutex<()> = Mutex::new(());

#[test]
fn a_failed_write_leaves_the_previous_file_and_no_temporary() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let dir = scratch("failed");
    let target = dir.join("out.png");
    std::fs::write(&target, b"previous").unwrap();
    // A writer that fails after some bytes, as a full disk does.
    let result = write_file(&target, |out| {
        out.write_all(&[7; 100_000])?;
        Err(io::Error::other("disk full"))
    });
    assert!(result.is_err());
    assert_eq!(std::fs::read(&target).unwrap(), b"previous");
    assert_eq!(entries(&dir), ["out.png"]);
    write_bytes(&target, b"new").unwrap();
    assert_eq!(std::fs::read(&target).unwrap(), b"new");
    assert_eq!(entries(&dir), ["out.png"]);
}

#[test]
fn files_move_in_together_or_not_at_all() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let dir = scratch("together");
    std::fs::write(dir.join("report.md"), b"old report").unwrap();
    std::fs::write(dir.join("mine.txt"), b"the user's").unwrap();
    let failed: Result<((), Vec<PathBuf>), io::Error> = write_files_into(&dir, |tmp| {
        std::fs::write(tmp.join("report.md"), b"new report")?;
        Err(io::Error::other("interrupted"))
    });
    assert!(failed.is_err());
    assert_eq!(entries(&dir), ["mine.txt", "report.md"]);
    assert_eq!(std::fs::read(dir.join("report.md")).unwrap(), b"old report");
    let ((), written) = write_files_into(&dir, |tmp| {
        std::fs::write(tmp.join("report.md"), b"new report")?;
        std::fs::write(tmp.join("results.csv"), b"a,b")
    })
    .unwrap();
    assert_eq!(written, [dir.join("report.md"), dir.join("results.csv")]);
    assert_eq!(entries(&dir), ["mine.txt", "report.md", "results.csv"]);
    assert_eq!(std::fs::read(dir.join("report.md")).unwrap(), b"new report");
}

#[test]
fn pending_temporaries_are_removed_on_interrupt() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let dir = scratch("pending");
    let target = dir.join("out.ppm");
    let result = write_file(&target, |out| {
        out.write_all(b"partial")?;
        out.flush()?;
        assert_eq!(entries(&dir).len(), 1, "the temporary file exists");
        remove_pending();
        assert!(entries(&dir).is_empty(), "and is gone after an interrupt");
        Ok(())
    });
    // The rename then fails: the temporary is gone; nothing is left.
    assert!(result.is_err());
    assert!(entries(&dir).is_empty());
}
