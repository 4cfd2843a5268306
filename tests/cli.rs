//! The `octobeam` command line end to end: the binary is run as a user
//! would run it, and its files, stdout, stderr and exit codes are checked.

mod common;

use common::{failed, octobeam, parse_dump, stderr, stdout, succeeded};
use octobeam::accel::AccelKind;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

/// A fresh directory for one test's files.
fn scratch(test: &str) -> PathBuf {
    common::scratch("cli", test)
}

fn s(path: &Path) -> &str {
    path.to_str().expect("UTF-8 path")
}

/// Decodes a PNG: width, height, colour type, bit depth and bytes.
fn decode_png(path: &Path) -> (u32, u32, png::ColorType, png::BitDepth, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap_or_else(|e| panic!("{}: not a PNG: {e}", path.display()));
    let mut bytes = vec![0; reader.output_buffer_size()];
    let info = reader
        .next_frame(&mut bytes)
        .unwrap_or_else(|e| panic!("{}: bad PNG data: {e}", path.display()));
    bytes.truncate(info.buffer_size());
    (
        info.width,
        info.height,
        info.color_type,
        info.bit_depth,
        bytes,
    )
}

fn json(out: &Output, what: &str) -> Value {
    succeeded(out, what);
    serde_json::from_str(&stdout(out))
        .unwrap_or_else(|e| panic!("{what}: stdout is not JSON ({e}):\n{}", stdout(out)))
}

#[test]
fn render_default_scene_writes_a_png() {
    // The README's quickstart, at the default scene's own 512x512.
    let dir = scratch("render_default");
    let png = dir.join("default.png");
    let out = octobeam(&["render", "-o", s(&png)]);
    succeeded(&out, "render");
    let (w, h, colour, depth, bytes) = decode_png(&png);
    assert_eq!((w, h), (512, 512));
    assert_eq!((colour, depth), (png::ColorType::Rgb, png::BitDepth::Eight));
    // Not a blank image: many distinct colours.
    let distinct: std::collections::HashSet<&[u8]> = bytes.chunks_exact(3).collect();
    assert!(distinct.len() > 1000, "{} colours", distinct.len());
}

#[test]
fn render_spd_scene_small_with_options() {
    let dir = scratch("render_spd");
    let png = dir.join("teapot.png");
    let out = octobeam(&[
        "render",
        "scenes/teapot-6.nff",
        "-o",
        s(&png),
        "--width",
        "40",
        "--height",
        "24",
        "--spp",
        "4",
        "--jitter",
        "--seed",
        "9",
        "--threads",
        "2",
        "--tile",
        "5",
        "--max-depth",
        "2",
        "--accel",
        "brute",
    ]);
    succeeded(&out, "render teapot");
    let (w, h, _, _, _) = decode_png(&png);
    assert_eq!((w, h), (40, 24));
}

#[test]
fn render_ppm() {
    let dir = scratch("render_ppm");
    let ppm = dir.join("out.ppm");
    let out = octobeam(&["render", "-o", s(&ppm), "--width", "30", "--height", "20"]);
    succeeded(&out, "render ppm");
    let bytes = std::fs::read(&ppm).unwrap();
    let header = b"P6\n30 20\n255\n";
    assert!(bytes.starts_with(header), "{:?}", &bytes[..16]);
    assert_eq!(bytes.len(), header.len() + 30 * 20 * 3);
    // The same pixels as the PNG of the same render.
    let png = dir.join("out.png");
    succeeded(
        &octobeam(&["render", "-o", s(&png), "--width", "30", "--height", "20"]),
        "render png",
    );
    assert_eq!(decode_png(&png).4, bytes[header.len()..]);
}

#[test]
fn render_stats_prints_json() {
    let dir = scratch("render_stats");
    let png = dir.join("stats.png");
    let out = octobeam(&[
        "render",
        "-o",
        s(&png),
        "--width",
        "32",
        "--height",
        "32",
        "--stats",
    ]);
    let report = json(&out, "render --stats");
    let number = |pointer: &str| {
        report
            .pointer(pointer)
            .and_then(Value::as_f64)
            .unwrap_or_else(|| panic!("no number at {pointer} in {report:#}"))
    };
    for key in [
        "/rays/primary",
        "/rays/shadow",
        "/rays/reflected",
        "/rays/refracted",
        "/primary_hits",
        "/shadow_blocked",
        "/intersection_tests",
    ] {
        let v = number(key);
        assert!(v >= 0.0 && v.fract() == 0.0, "{key} = {v}");
    }
    for key in [
        "/seconds/parse",
        "/seconds/build",
        "/seconds/primary_visibility",
        "/seconds/shading",
        "/seconds/write",
    ] {
        assert!(number(key) >= 0.0, "{key}");
    }
    assert_eq!(number("/rays/primary"), 1024.0);
    assert!(number("/primary_hits") > 0.0 && number("/primary_hits") <= 1024.0);
    // The default scene has a mirror and a glass ball.
    assert!(number("/rays/shadow") > 0.0);
    assert!(number("/rays/reflected") > 0.0);
    assert!(number("/rays/refracted") > 0.0);
    assert!(number("/intersection_tests") > 0.0);
    // The default method: beams for primary rays, the wide BVH for the rest.
    assert_eq!(report["method"], "beam+bvh-wide");
    assert_eq!(report["primary"], "beam");
    assert_eq!(report["accel"], "bvh-wide");
    assert!(png.exists());
}

/// Without `--primary`, `render`, `hits` and `stats` with `bvh-wide` (the
/// default accelerator) trace primary rays in beams from 16 samples per
/// object up and one by one below; other accelerators keep beams; an
/// explicit `--primary` is taken as asked, and the image is the same either
/// way.
#[test]
fn default_primary_stage_follows_samples_per_object() {
    let dir = scratch("default_primary");
    // 4096 objects: beams from 65,536 samples.
    let scene = "scenes/tetra-6.nff";
    // Runs `command` on the scene at `width`x`height`; its stdout and the
    // file it wrote.
    let run = |command: &str, name: &str, (width, height): (&str, &str), extra: &[&str]| {
        let file = dir.join(name);
        let mut args = vec![
            command,
            scene,
            "-o",
            s(&file),
            "--width",
            width,
            "--height",
            height,
        ];
        args.extend_from_slice(extra);
        let out = octobeam(&args);
        succeeded(&out, name);
        (stdout(&out), std::fs::read(&file).expect("file written"))
    };
    // render --stats: the primary stage it took, and the image.
    let render = |name: &str, size: (&str, &str), extra: &[&str]| {
        let (report, image) = run("render", name, size, &[&["--stats"], extra].concat());
        let report: Value = serde_json::from_str(&report).expect("JSON");
        (
            report["primary"].as_str().expect("primary").to_string(),
            image,
        )
    };
    let stage = |name: &str, size: (&str, &str), extra: &[&str]| render(name, size, extra).0;
    let (few, few_image) = render("few.ppm", ("256", "255"), &[]);
    assert_eq!(few, "rays", "65,280 samples: just under 16 per object");
    let (forced, forced_image) = render("forced.ppm", ("256", "255"), &["--primary", "beam"]);
    assert_eq!(forced, "beam");
    assert!(
        few_image == forced_image,
        "the same image with beams and rays"
    );
    assert_eq!(
        stage("enough.ppm", ("256", "256"), &[]),
        "beam",
        "65,536 samples"
    );
    let spp = ["--spp", "16"];
    assert_eq!(
        stage("spp.ppm", ("64", "64"), &spp),
        "beam",
        "64x64 at 16 spp"
    );
    let asked = stage("rays.ppm", ("256", "256"), &["--primary", "rays"]);
    assert_eq!(asked, "rays");
    // Other accelerators keep beams, the paper's method too.
    for accel in ["bvh-sah", "beam"] {
        assert_eq!(
            stage("other.ppm", ("8", "8"), &["--accel", accel]),
            "beam",
            "{accel}"
        );
    }
    assert_eq!(
        stage("wide.ppm", ("8", "8"), &["--accel", "bvh-wide"]),
        "rays"
    );
    // A region takes the whole image's stage (so that its parts merge).
    let region = ["--region", "0,0,16,16", "--stats"];
    let (report, _) = run("render", "part.region", ("256", "256"), &region);
    let report: Value = serde_json::from_str(&report).expect("JSON");
    assert_eq!(report["primary"], "beam", "a 16x16 region of 256x256");
    // stats: the stage render takes at the scene's own resolution, 512x512:
    // 64 samples per object here, 7 for teapot-24's 37,248 objects.
    let stats = |scene: &str| json(&octobeam(&["stats", scene]), "stats")["primary"].clone();
    assert_eq!(stats(scene), "beam");
    assert_eq!(stats("scenes/teapot-24.nff"), "rays");
    // hits: the same dump by default (rays here) and with beams (a dump does
    // not say which stage made it).
    let size = ("256", "255");
    let default_dump = run("hits", "default.hits", size, &[]).1;
    assert!(default_dump == run("hits", "beam.hits", size, &["--primary", "beam"]).1);
}

#[test]
fn malformed_file_fails_with_its_line() {
    let dir = scratch("malformed");
    let scene = dir.join("bad.nff");
    std::fs::write(
        &scene,
        "v from 0 0 5 at 0 0 0 up 0 1 0 angle 45 resolution 8 8\n\ns 0 0 oops 1\n",
    )
    .unwrap();
    let png = dir.join("bad.png");
    for args in [
        vec!["render", s(&scene), "-o", s(&png)],
        vec!["hits", s(&scene), "--summary"],
        vec!["info", s(&scene)],
        vec!["stats", s(&scene)],
    ] {
        let out = octobeam(&args);
        failed(&out, args[0]);
        let err = stderr(&out);
        assert!(
            err.contains(&format!("{}:3:7:", s(&scene))),
            "{}: stderr should name file:line:col, got:\n{err}",
            args[0]
        );
        assert!(err.contains("found 'oops'"), "{err}");
    }
    assert!(!png.exists(), "no image is written for a malformed scene");
}

#[test]
fn degenerate_objects_fail_unless_lenient() {
    let dir = scratch("lenient");
    let scene = dir.join("degenerate.nff");
    std::fs::write(
        &scene,
        "v from 0 0 5 at 0 0 0 up 0 1 0 angle 45 resolution 8 8\ns 0 0 0 1\ns 1 1 1 0\n",
    )
    .unwrap();
    let png = dir.join("out.png");
    let out = octobeam(&["render", s(&scene), "-o", s(&png)]);
    failed(&out, "strict");
    assert!(stderr(&out).contains(&format!("{}:3:1:", s(&scene))));
    let out = octobeam(&["render", s(&scene), "-o", s(&png), "--lenient"]);
    succeeded(&out, "lenient");
    let err = stderr(&out);
    assert!(
        err.contains(&format!(
            "{}:3:1: warning: skipped a degenerate sphere",
            s(&scene)
        )),
        "{err}"
    );
    assert_eq!(decode_png(&png).0, 8);
}

#[test]
fn missing_file_and_bad_arguments_fail_cleanly() {
    let dir = scratch("bad_arguments");
    let png = dir.join("x.png");
    let out = octobeam(&["render", "no/such/scene.nff", "-o", s(&png)]);
    failed(&out, "missing file");
    assert!(
        stderr(&out).contains("no/such/scene.nff"),
        "{}",
        stderr(&out)
    );

    let out = octobeam(&["render", "-o", s(&png), "--spp", "3"]);
    failed(&out, "--spp 3");
    assert!(stderr(&out).contains("square"), "{}", stderr(&out));
    for spp in ["0", "-4", "two"] {
        failed(&octobeam(&["render", "-o", s(&png), "--spp", spp]), spp);
    }
    let out = octobeam(&["render", "-o", s(&png), "--width", "0"]);
    failed(&out, "--width 0");
    assert!(stderr(&out).contains("--width"), "{}", stderr(&out));
    failed(
        &octobeam(&["render", "-o", s(&png), "--accel", "no-such-method"]),
        "unknown accelerator",
    );
    let out = octobeam(&[
        "render",
        "-o",
        s(&png),
        "--accel",
        "beam",
        "--primary",
        "rays",
    ]);
    failed(&out, "--accel beam with --primary rays");
    assert!(stderr(&out).contains("--primary rays"), "{}", stderr(&out));
    failed(
        &octobeam(&["render", "-o", s(&png), "--threads", "0"]),
        "--threads 0",
    );
    failed(&octobeam(&["frobnicate"]), "unknown subcommand");
    failed(&octobeam(&[]), "no subcommand");
    // An unwritable output.
    let out = octobeam(&[
        "render",
        "-o",
        s(&dir.join("no/such/dir/x.png")),
        "--width",
        "4",
        "--height",
        "4",
    ]);
    failed(&out, "unwritable output");
    assert!(stderr(&out).contains("cannot write"), "{}", stderr(&out));
    assert!(!png.exists());
}

#[test]
fn hits_dump_and_summary() {
    let dir = scratch("hits");
    let dump = dir.join("teapot.hits");
    let out = octobeam(&[
        "hits",
        "scenes/teapot-6.nff",
        "-o",
        s(&dump),
        "--width",
        "48",
        "--height",
        "36",
    ]);
    succeeded(&out, "hits -o");
    let bytes = std::fs::read(&dump).unwrap();
    assert!(bytes.starts_with(b"HITS 48 36\n"));
    let (w, h, records) = parse_dump(&bytes);
    assert_eq!((w, h), (48, 36));
    let objects = 36 + 2256; // teapot-6: polygons and patches
    let mut hits = 0;
    for &(ordinal, t) in &records {
        if ordinal >= 0 {
            assert!((ordinal as usize) < objects, "{ordinal}");
            assert!(t > 0.0 && t.is_finite(), "{t}");
            hits += 1;
        } else {
            assert_eq!((ordinal, t), (-1, -1.0));
        }
    }
    assert!(hits > 0 && hits < records.len());

    let out = octobeam(&[
        "hits",
        "scenes/teapot-6.nff",
        "--summary",
        "--width",
        "48",
        "--height",
        "36",
    ]);
    succeeded(&out, "hits --summary");
    assert_eq!(stdout(&out).trim(), hits.to_string());

    // The same dump on one thread and on three; no threads is refused.
    for threads in ["1", "3"] {
        let again = dir.join(format!("teapot-{threads}.hits"));
        let out = octobeam(&[
            "hits",
            "scenes/teapot-6.nff",
            "-o",
            s(&again),
            "--width",
            "48",
            "--height",
            "36",
            "--threads",
            threads,
        ]);
        succeeded(&out, "hits --threads");
        assert!(std::fs::read(&again).unwrap() == bytes, "{threads} threads");
    }
    let out = octobeam(&["hits", "scenes/teapot-6.nff", "--summary", "--threads", "0"]);
    failed(&out, "hits --threads 0");

    // Both at once, at the scene's own resolution on a scene with cones.
    let dump = dir.join("rings.hits");
    let out = octobeam(&[
        "hits",
        "scenes/rings-7.nff",
        "--summary",
        "--width",
        "20",
        "--height",
        "20",
        "-o",
        s(&dump),
    ]);
    succeeded(&out, "hits --summary -o");
    let (_, _, records) = parse_dump(&std::fs::read(&dump).unwrap());
    let count = records.iter().filter(|(o, _)| *o >= 0).count();
    assert_eq!(stdout(&out).trim(), count.to_string());

    // Without -o or --summary there is nothing to do.
    failed(
        &octobeam(&["hits", "scenes/teapot-6.nff"]),
        "hits without output",
    );
}

#[test]
fn info_prints_json_counts() {
    let report = json(&octobeam(&["info", "scenes/teapot-6.nff"]), "info teapot");
    assert_eq!(report["objects"], 2292);
    assert_eq!(report["by_kind"]["polygons"], 36);
    assert_eq!(report["by_kind"]["patches"], 2256);
    assert_eq!(report["by_kind"]["spheres"], 0);
    assert_eq!(report["by_kind"]["cones"], 0);
    assert_eq!(report["lights"], 2);
    assert_eq!(
        report["camera"]["resolution"],
        serde_json::json!([512, 512])
    );
    assert_eq!(report["camera"]["angle"], 45.0);

    let report = json(&octobeam(&["info", "scenes/rings-7.nff"]), "info rings");
    assert_eq!(report["objects"], 8401);
    assert_eq!(report["by_kind"]["spheres"], 4200);
    assert_eq!(report["by_kind"]["cones"], 4200);
    assert_eq!(report["by_kind"]["polygons"], 1);
    assert_eq!(report["lights"], 3);
}

#[test]
fn stats_prints_the_structure_report() {
    let report = json(&octobeam(&["stats", "scenes/balls-4.nff"]), "stats");
    assert_eq!(report["method"], "beam+bvh-wide");
    assert_eq!(report["accel"], "bvh-wide");
    assert_eq!(report["objects"], 7382);
    assert!(report["build_seconds"].as_f64().is_some());
    // The wide BVH's shape: width, the build's object cost, leaf sizes.
    assert_eq!(report["width"], 4);
    assert_eq!(report["object_cost"], 4);
    let leaves = report["leaves"].as_f64().unwrap();
    let mean_leaf = report["mean_leaf_objects"].as_f64().unwrap();
    assert!((leaves * mean_leaf - 7382.0).abs() < 1e-6, "{report}");
    assert!(report["max_leaf_objects"].as_f64().unwrap() >= mean_leaf);
    // All the memory of the method: the BVH, the beams' octree and links,
    // its cells and the camera's view of the objects.
    let beam = &report["beam"];
    let bytes = |r: &serde_json::Value, key: &str| {
        r[key].as_u64().unwrap_or_else(|| panic!("{key} in {r}"))
    };
    assert!(bytes(beam, "link_bytes") > 0 && bytes(beam, "cell_bytes") > 0);
    assert!(bytes(beam, "camera_view_bytes") > 0);
    assert_eq!(report["accel_is_beam_walk"], false);
    assert_eq!(
        bytes(&report, "bytes"),
        bytes(beam, "bytes") + bytes(&report, "accel_bytes")
    );

    // The paper's beam method: one octree and one set of links serve both.
    let report = json(
        &octobeam(&["stats", "balls-4", "--accel", "beam"]),
        "stats beam",
    );
    assert_eq!(report["method"], "beam");
    assert_eq!(report["accel_is_beam_walk"], true);
    assert_eq!(bytes(&report, "bytes"), bytes(&report["beam"], "bytes"));

    let report = json(
        &octobeam(&["stats", "balls-4", "--primary", "rays", "--accel", "brute"]),
        "stats brute",
    );
    assert_eq!(report["method"], "brute");
    assert!(report.get("beam").is_none());
}

#[test]
fn help_for_every_subcommand() {
    let out = octobeam(&["--help"]);
    succeeded(&out, "--help");
    for sub in ["render", "hits", "info", "stats", "bench"] {
        assert!(stdout(&out).contains(sub), "--help lists {sub}");
        let out = octobeam(&[sub, "--help"]);
        succeeded(&out, &format!("{sub} --help"));
        assert!(
            stdout(&out).contains(&format!("Usage: octobeam {sub}")),
            "{sub} --help:\n{}",
            stdout(&out)
        );
        succeeded(&octobeam(&["help", sub]), &format!("help {sub}"));
    }
    let out = octobeam(&["render", "--help"]);
    for kind in AccelKind::all() {
        assert!(
            stdout(&out).contains(kind.name()),
            "render --help lists the accelerator '{}'",
            kind.name()
        );
    }
    succeeded(&octobeam(&["--version"]), "--version");
}
