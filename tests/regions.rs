//! Region rendering and merging: every pixel of a region render is
//! bitwise the same pixel of the whole render, and region files that cover
//! the image once merge into exactly the whole render, pixels (`f64` bits)
//! and counters, for several methods, samples per pixel, jitter, thread
//! counts, tile sizes and covers (balanced bands aligned to tiles or not,
//! odd rectangles, 1x1 regions, regions at the edges); bad sets of parts
//! are refused with errors naming the files and pixels. Then the command
//! line: `render --region`/`--region-of`, `merge`, `--skip-existing`, PFM,
//! 16-bit PNG and PPM, and `hits --region`.

mod common;

use common::{failed, octobeam, render_in_pool, stderr, succeeded};
use octobeam::accel::AccelKind;
use octobeam::limits::MemoryLimit;
use octobeam::method::{Method, MethodName, PrimaryKind};
use octobeam::part::merge::{merge, MergeError};
use octobeam::part::{self, PartError, PartHeader, PartSeconds, RenderRecord};
use octobeam::render::image::Image;
use octobeam::render::region::Region;
use octobeam::render::shadows::ShadowKind;
use octobeam::render::{RenderOutput, RenderSettings};
use octobeam::scene::Scene;
use std::path::{Path, PathBuf};

fn scratch(test: &str) -> PathBuf {
    common::scratch("regions", test)
}

fn s(path: &Path) -> &str {
    path.to_str().expect("UTF-8 path")
}

fn region(x0: u32, y0: u32, x1: u32, y1: u32) -> Region {
    Region { x0, y0, x1, y1 }
}

fn settings(width: u32, height: u32, spp: u32, jitter: Option<u64>, tile: u32) -> RenderSettings {
    RenderSettings {
        width,
        height,
        spp,
        jitter_seed: jitter,
        max_depth: 5,
        tile_pixels: tile,
        show: None,
        time_phases: false,
        region: None,
        shadows: Default::default(),
        shading: Default::default(),
    }
}

fn bits(image: &Image) -> Vec<[u64; 3]> {
    image
        .pixels
        .iter()
        .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
        .collect()
}

/// Renders `region` of the render `base` of `scene` with `method` in a
/// pool of `threads` and writes it as the region file `path`.
fn write_part(
    scene: &Scene,
    base: &RenderSettings,
    method: MethodName,
    region: Region,
    threads: usize,
    path: &Path,
) -> RenderOutput {
    let settings = RenderSettings {
        region: Some(region),
        ..base.clone()
    };
    let out = render_in_pool(scene, &settings, threads, method);
    let header = PartHeader {
        render: RenderRecord::new(scene, base, &Method::of(method)),
        scene: "a test scene".into(),
        region,
        counters: out.stats,
        seconds: PartSeconds::default(),
    };
    part::write(path, &header, &out.image).unwrap();
    out
}

/// Renders each region of `cover` into a region file of `dir` (threads
/// varying from part to part), merges them, and checks the merge against
/// the whole render: pixels to the bit, counters equal. Each region's own
/// pixels are checked against the whole render's too.
fn check_cover(
    scene: &Scene,
    base: &RenderSettings,
    method: MethodName,
    cover: &[Region],
    dir: &Path,
    what: &str,
) {
    let whole = render_in_pool(scene, base, 1, method);
    let mut paths = Vec::new();
    for (i, &r) in cover.iter().enumerate() {
        let path = dir.join(format!("part-{i}.region"));
        let out = write_part(scene, base, method, r, 1 + i % 3, &path);
        assert_eq!(out.region, r);
        // The region's pixels are the whole render's.
        for y in r.y0..r.y1 {
            for x in r.x0..r.x1 {
                let got = out.image.pixels[r.index(x, y)];
                let expected = whole.image.pixels[(y * base.width + x) as usize];
                assert!(
                    got.x.to_bits() == expected.x.to_bits()
                        && got.y.to_bits() == expected.y.to_bits()
                        && got.z.to_bits() == expected.z.to_bits(),
                    "{what}: pixel {x},{y} of the region {r} differs from the whole render's"
                );
            }
        }
        paths.push(path);
    }
    let merged = merge(&paths, &MemoryLimit::NONE).unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_eq!(merged.header.region, Region::whole(base.width, base.height));
    assert!(
        bits(&merged.image) == bits(&whole.image),
        "{what}: the merged image differs from the whole render"
    );
    assert_eq!(
        merged.header.counters, whole.stats,
        "{what}: the parts' counters do not sum to the whole render's"
    );
}

/// Balanced parts of the image, as `--region-of I/N` makes them.
fn parts(settings: &RenderSettings, n: u32) -> Vec<Region> {
    (1..=n)
        .map(|i| Region::part(i, n, settings.width, settings.height, settings.tile_pixels).unwrap())
        .collect()
}

/// A cover of the image by the rectangles between the given column and
/// row edges (each list from 0 to the side).
fn grid_cover(xs: &[u32], ys: &[u32]) -> Vec<Region> {
    let mut cover = Vec::new();
    for y in ys.windows(2) {
        for x in xs.windows(2) {
            cover.push(region(x[0], y[0], x[1], y[1]));
        }
    }
    cover
}

const BRUTE: MethodName = MethodName::rays(AccelKind::Brute);
const SAH_RAYS: MethodName = MethodName::rays(AccelKind::BvhSah);

#[test]
fn balanced_parts_merge_into_the_whole_render() {
    let scene = Scene::default_scene();
    let dir = scratch("balanced");
    for (method, spp, jitter) in [
        (MethodName::DEFAULT, 1, None),
        (MethodName::DEFAULT, 4, Some(7)),
        (MethodName::PAPER_BEAM, 4, None),
        (SAH_RAYS, 9, Some(3)),
        (BRUTE, 1, Some(1)),
    ] {
        let base = settings(45, 37, spp, jitter, 16);
        // 1 and 3 parts: bands of tile rows; 5 and 37: of pixel rows.
        for n in [1, 3, 5, 37] {
            let what = format!("default scene, {method}, spp {spp}, jitter {jitter:?}, {n} parts");
            check_cover(&scene, &base, method, &parts(&base, n), &dir, &what);
        }
    }
}

#[test]
fn odd_rectangles_and_edges_merge_into_the_whole_render() {
    let scene = Scene::default_scene();
    let dir = scratch("odd");
    // Edges that cut tiles of 7 pixels anywhere, one-pixel strips at the
    // image's edges among them.
    let cover = grid_cover(&[0, 1, 8, 20, 38, 39], &[0, 1, 13, 14, 30, 31]);
    for (method, spp, jitter) in [
        (MethodName::DEFAULT, 4, Some(5)),
        (MethodName::rays(AccelKind::OctreeLinks), 1, None),
        (MethodName::rays(AccelKind::Grid), 4, None),
    ] {
        let base = settings(39, 31, spp, jitter, 7);
        let what = format!("odd rectangles, {method}, spp {spp}");
        check_cover(&scene, &base, method, &cover, &dir, &what);
    }
}

#[test]
fn one_pixel_regions_merge_into_the_whole_render() {
    let scene = common::load_spd("balls-4");
    let dir = scratch("pixels");
    let (w, h) = (6, 5);
    let xs: Vec<u32> = (0..=w).collect();
    let ys: Vec<u32> = (0..=h).collect();
    let cover = grid_cover(&xs, &ys);
    for method in [MethodName::DEFAULT, SAH_RAYS] {
        let base = settings(w, h, 4, Some(2), 4);
        check_cover(
            &scene,
            &base,
            method,
            &cover,
            &dir,
            &format!("balls-4 in 1x1 regions, {method}"),
        );
    }
}

#[test]
fn spd_and_paper_scenes_in_parts() {
    let dir = scratch("spd");
    for name in ["teapot-6", "gears-4"] {
        let scene = common::load_spd(name);
        // The default shadow stage, and shadow beams, whose work is a
        // tile's, not a sample's: a tile's counters go to one part.
        for shadows in [ShadowKind::default(), ShadowKind::Beam] {
            let base = RenderSettings {
                shadows,
                ..settings(40, 33, 4, Some(9), 8)
            };
            let what = format!("{name}, shadows {}", shadows.name());
            let cover = parts(&base, 4);
            check_cover(&scene, &base, MethodName::DEFAULT, &cover, &dir, &what);
        }
    }
    let scene = Scene::open(Path::new("paper-cluster"), &Default::default()).unwrap();
    let base = settings(41, 30, 1, None, 16);
    let beam = MethodName {
        primary: PrimaryKind::Beam,
        accel: AccelKind::OctreeSamet,
    };
    check_cover(&scene, &base, beam, &parts(&base, 7), &dir, "paper-cluster");
}

#[test]
fn region_hits_are_the_whole_dumps_pixels() {
    use octobeam::hits::{pixel_hits, region_hits};
    let scene = common::load_spd("tetra-6");
    let base = settings(50, 35, 1, None, 16);
    let grid = base.sample_grid(&scene).unwrap();
    let built = Method::of(MethodName::DEFAULT).build(&scene.objects);
    let whole = pixel_hits(&grid, &built);
    for r in [
        region(0, 0, 1, 1),
        region(17, 3, 50, 35),
        region(49, 34, 50, 35),
    ] {
        let hits = region_hits(&grid, &built, &r);
        for y in r.y0..r.y1 {
            for x in r.x0..r.x1 {
                let got = hits[r.index(x, y)];
                assert_eq!(
                    common::bits(got),
                    common::bits(whole[(y * 50 + x) as usize]),
                    "pixel {x},{y}"
                );
            }
        }
    }
}

/// Two parts of one small render, written to `dir` as `a.region` (top)
/// and `b.region` (bottom), with the settings and scene they came from.
fn two_parts(dir: &Path, spp: u32) -> (PathBuf, PathBuf) {
    let scene = Scene::default_scene();
    let base = settings(20, 10, spp, None, 16);
    let [a, b] = ["a", "b"].map(|name| dir.join(format!("{name}-spp{spp}.region")));
    write_part(&scene, &base, BRUTE, region(0, 0, 20, 4), 1, &a);
    write_part(&scene, &base, BRUTE, region(0, 4, 20, 10), 1, &b);
    (a, b)
}

fn merge_error(paths: &[&Path]) -> String {
    let paths: Vec<PathBuf> = paths.iter().map(|p| p.to_path_buf()).collect();
    match merge(&paths, &MemoryLimit::NONE) {
        Ok(_) => panic!("merging {paths:?} should fail"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_sets_of_parts_are_refused_with_clear_errors() {
    let dir = scratch("bad");
    let (a, b) = two_parts(&dir, 1);
    let (a4, _) = two_parts(&dir, 4);
    let paths = [a.clone(), b.clone()];
    assert!(merge(&paths, &MemoryLimit::NONE).is_ok());

    let gap = merge_error(&[&a]);
    assert!(
        gap.contains("0,4,20,10") && gap.contains("--region 0,4,20,10"),
        "{gap}"
    );
    let overlap = merge_error(&[&a, &b, &a]);
    assert!(
        overlap.contains("a-spp1.region") && overlap.contains("both hold"),
        "{overlap}"
    );
    let mismatch = merge_error(&[&b, &a4]);
    assert!(
        mismatch.contains("a-spp4.region")
            && mismatch.contains("spp is 4")
            && mismatch.contains("is 1"),
        "{mismatch}"
    );
    let bytes = std::fs::read(&b).unwrap();
    let truncated = dir.join("truncated.region");
    std::fs::write(&truncated, &bytes[..bytes.len() - 5]).unwrap();
    let e = merge_error(&[&a, &truncated]);
    assert!(e.contains("truncated.region: truncated"), "{e}");
    let longer = dir.join("longer.region");
    std::fs::write(&longer, [&bytes[..], b"x"].concat()).unwrap();
    let e = merge_error(&[&a, &longer]);
    assert!(
        e.contains("longer.region") && e.contains("more bytes"),
        "{e}"
    );
    let png = dir.join("image.region");
    std::fs::write(&png, b"\x89PNG\r\n").unwrap();
    let e = merge_error(&[&a, &png]);
    assert!(
        e.contains("image.region: is no octobeam region file"),
        "{e}"
    );
    // The header line, edited.
    let header_end = 1 + bytes.iter().skip(18).position(|&c| c == b'\n').unwrap() + 18;
    let text = std::str::from_utf8(&bytes[..header_end]).unwrap();
    let edited = |from: &str, to: &str, name: &str| {
        let changed = text.replacen(from, to, 1);
        assert_ne!(changed, text, "{from} is in the header");
        let path = dir.join(name);
        std::fs::write(&path, [changed.as_bytes(), &bytes[header_end..]].concat()).unwrap();
        path
    };
    let bad_json = edited("\"region\"", "\"regio\"", "json.region");
    let e = merge_error(&[&a, &bad_json]);
    assert!(e.contains("json.region: line 2"), "{e}");
    let outside = edited("\"y1\":10", "\"y1\":11", "outside.region");
    let e = merge_error(&[&a, &outside]);
    assert!(
        e.contains("outside.region") && e.contains("reaches past"),
        "{e}"
    );
    let e = merge_error(&[&a, &dir.join("missing.region")]);
    assert!(e.contains("missing.region"), "{e}");
    assert!(matches!(
        merge(&[], &MemoryLimit::NONE),
        Err(MergeError::NoParts)
    ));
    let limit = MemoryLimit {
        bytes: 100,
        origin: "a test",
    };
    assert!(matches!(merge(&paths, &limit), Err(MergeError::Limit(_))));
    assert!(matches!(
        merge(&[a, truncated], &MemoryLimit::NONE),
        Err(MergeError::Part(PartError::Truncated { .. }))
    ));
}

/// Another scene is another render, even at the same settings.
#[test]
fn parts_of_another_scene_are_refused() {
    let base = settings(20, 10, 1, None, 16);
    let method = Method::of(BRUTE);
    let default = RenderRecord::new(&Scene::default_scene(), &base, &method);
    let teapot = RenderRecord::new(&common::load_spd("teapot-6"), &base, &method);
    let (field, _, _) = default.difference(&teapot).expect("different scenes");
    assert_eq!(field, "scene_fingerprint");
    assert_eq!(default.difference(&default.clone()), None);
}

// The command line.

const SMALL: [&str; 8] = [
    "--width", "41", "--height", "23", "--spp", "4", "--jitter", "--tile=8",
];

fn render(scene: &str, output: &Path, more: &[&str]) -> std::process::Output {
    let mut args = vec!["render", scene, "-o", s(output)];
    args.extend(SMALL);
    args.extend(more);
    octobeam(&args)
}

#[test]
fn cli_parts_merge_into_the_whole_render_in_every_format() {
    let dir = scratch("cli_merge");
    let whole_pfm = dir.join("whole.pfm");
    succeeded(
        &render("balls-4", &whole_pfm, &["--threads", "2"]),
        "whole render",
    );
    let mut parts = Vec::new();
    for i in 1..=3 {
        let part = dir.join(format!("part-{i}.region"));
        let of = format!("{i}/3");
        succeeded(
            &render("balls-4", &part, &["--region-of", &of, "--threads", "1"]),
            "part",
        );
        parts.push(part);
    }
    for (name, extra) in [
        ("merged.pfm", None),
        ("merged.png", Some("16")),
        ("merged.ppm", Some("8")),
    ] {
        let merged = dir.join(name);
        let mut args = vec!["merge"];
        args.extend(parts.iter().map(|p| s(p)));
        args.extend(["-o", s(&merged)]);
        if let Some(depth) = extra {
            args.extend(["--bit-depth", depth]);
        }
        succeeded(&octobeam(&args), "merge");
        let whole = dir.join(format!("whole-{name}"));
        let mut more = vec![];
        if let Some(depth) = extra {
            more = vec!["--bit-depth", depth];
        }
        succeeded(&render("balls-4", &whole, &more), "whole render");
        assert_eq!(
            std::fs::read(&merged).unwrap(),
            std::fs::read(&whole).unwrap(),
            "{name}: the merge differs from the whole render"
        );
    }
    assert_eq!(
        std::fs::read(dir.join("merged.pfm")).unwrap(),
        std::fs::read(&whole_pfm).unwrap()
    );
}

#[test]
fn cli_merge_stats_are_the_whole_renders_counters() {
    let dir = scratch("cli_stats");
    let whole = octobeam(&[
        "render",
        "teapot-6",
        "-o",
        s(&dir.join("whole.png")),
        "--stats",
        "--width",
        "30",
        "--height",
        "20",
    ]);
    succeeded(&whole, "whole");
    let mut parts = Vec::new();
    for r in ["0,0,30,7", "0,7,11,20", "11,7,30,20"] {
        let part = dir.join(format!("{r}.region"));
        let out = octobeam(&[
            "render",
            "teapot-6",
            "-o",
            s(&part),
            "--width",
            "30",
            "--height",
            "20",
            "--region",
            r,
        ]);
        succeeded(&out, "part");
        parts.push(part);
    }
    let mut args = vec!["merge", "--stats", "-o"];
    let merged = dir.join("merged.png");
    args.push(s(&merged));
    args.extend(parts.iter().map(|p| s(p)));
    let out = octobeam(&args);
    succeeded(&out, "merge");
    let json = |out: &std::process::Output| -> serde_json::Value {
        serde_json::from_slice(&out.stdout).expect("JSON")
    };
    let (w, m) = (json(&whole), json(&out));
    for key in [
        "rays",
        "primary_hits",
        "shadow_blocked",
        "intersection_tests",
    ] {
        assert_eq!(w[key], m[key], "{key}");
    }
    // The beam tracer's phase times and those of the shadow and secondary
    // rays are timings, not counts.
    let counts = |v: &serde_json::Value| {
        let mut c = v["counters"].clone();
        for key in [
            "enumeration_nanos",
            "intersection_nanos",
            "handoff_nanos",
            "total_nanos",
        ] {
            c["beam"].as_object_mut().unwrap().remove(key);
        }
        c.as_object_mut().unwrap().remove("shadow_nanos");
        c.as_object_mut().unwrap().remove("secondary_nanos");
        c
    };
    assert_eq!(counts(&w), counts(&m));
    assert_eq!(m["parts"], 3);
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        std::fs::read(dir.join("whole.png")).unwrap()
    );
}

#[test]
fn cli_skip_existing_finishes_a_cut_render() {
    let dir = scratch("cli_skip");
    let part = |i: u32| dir.join(format!("part-{i}.region"));
    let run = |i: u32, more: &[&str]| {
        let of = format!("{i}/2");
        let mut args = vec!["--region-of", &of, "--skip-existing"];
        args.extend(more);
        render("mount-6", &part(i), &args)
    };
    succeeded(&run(1, &[]), "part 1");
    let first = std::fs::read(part(1)).unwrap();
    // Again: skipped, the file untouched.
    let again = run(1, &[]);
    succeeded(&again, "part 1 again");
    assert!(stderr(&again).contains("skipped"), "{}", stderr(&again));
    assert_eq!(std::fs::read(part(1)).unwrap(), first);
    // Other settings, or another region, in the file: refused, untouched.
    let other = run(1, &["--seed", "2"]);
    failed(&other, "other settings");
    assert!(stderr(&other).contains("jitter_seed"), "{}", stderr(&other));
    std::fs::copy(part(1), part(2)).unwrap();
    let moved = run(2, &[]);
    failed(&moved, "another region");
    assert!(
        stderr(&moved).contains("holds the region"),
        "{}",
        stderr(&moved)
    );
    std::fs::remove_file(part(2)).unwrap();
    succeeded(&run(2, &[]), "part 2");
    let merged = dir.join("merged.pfm");
    succeeded(
        &octobeam(&["merge", s(&part(1)), s(&part(2)), "-o", s(&merged)]),
        "merge",
    );
    let whole = dir.join("whole.pfm");
    succeeded(&render("mount-6", &whole, &[]), "whole");
    assert_eq!(
        std::fs::read(merged).unwrap(),
        std::fs::read(whole).unwrap()
    );
    // Only region files can be skipped.
    let png = render("mount-6", &dir.join("x.png"), &["--skip-existing"]);
    failed(&png, "skip a PNG");
}

#[test]
fn cli_refuses_bad_regions_and_merges() {
    let dir = scratch("cli_bad");
    let out = dir.join("x.png");
    for (args, expected) in [
        (&["--region", "0,0,42,1"][..], "reaches past"),
        (&["--region", "5,0,5,1"][..], "empty"),
        (&["--region", "1,2,3"][..], "X0,Y0,X1,Y1"),
        (&["--region-of", "4/3"][..], "I/N"),
        (&["--region-of", "1/24"][..], "at most 23 parts"),
        (
            &["--region", "0,0,1,1", "--region-of", "1/2"][..],
            "cannot be used",
        ),
        (&["--region", "0,0,1,1", "--show", "cost"][..], "--show"),
    ] {
        let got = render("tetra-6", &out, args);
        failed(&got, &format!("{args:?}"));
        assert!(
            stderr(&got).contains(expected),
            "{args:?}: {}",
            stderr(&got)
        );
        assert!(!out.exists());
    }
    let pfm = render("tetra-6", &dir.join("x.pfm"), &["--bit-depth", "16"]);
    failed(&pfm, "a bit depth for PFM");
    // A failed merge leaves the previous output as it was.
    let (a, _) = two_parts(&dir, 1);
    std::fs::write(&out, b"previous").unwrap();
    let merged = octobeam(&["merge", s(&a), "-o", s(&out)]);
    failed(&merged, "merge with a gap");
    assert!(stderr(&merged).contains("no part holds the pixels 0,4,20,10"));
    assert_eq!(std::fs::read(&out).unwrap(), b"previous");
    let onto = octobeam(&["merge", s(&a), "-o", s(&a)]);
    failed(&onto, "merge onto a part");
    assert!(stderr(&onto).contains("refusing to overwrite"));
}

#[test]
fn cli_float_and_sixteen_bit_output() {
    let dir = scratch("cli_formats");
    let pfm = dir.join("x.pfm");
    succeeded(&render("rings-7", &pfm, &[]), "pfm");
    let bytes = std::fs::read(&pfm).unwrap();
    let header = b"PF\n41 23\n-1.0\n";
    assert_eq!(&bytes[..header.len()], header);
    assert_eq!(bytes.len(), header.len() + 41 * 23 * 12);
    let floats: Vec<f32> = bytes[header.len()..]
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect();
    // Linear and unclamped: rings-7's highlights exceed 1.
    assert!(floats.iter().any(|&v| v > 1.0));
    assert!(floats.iter().all(|v| v.is_finite() && *v >= 0.0));
    // 16-bit PNG and PPM: each value the float's clamped, rounded value; the
    // PFM's rows run from the bottom.
    let png = dir.join("x.png");
    succeeded(&render("rings-7", &png, &["--bit-depth", "16"]), "png16");
    let decoder = png::Decoder::new(std::fs::File::open(&png).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut data = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut data).unwrap();
    assert_eq!(info.bit_depth, png::BitDepth::Sixteen);
    let ppm = dir.join("x.ppm");
    succeeded(&render("rings-7", &ppm, &["--bit-depth", "16"]), "ppm16");
    let ppm_bytes = std::fs::read(&ppm).unwrap();
    let ppm_header = b"P6\n41 23\n65535\n";
    assert_eq!(&ppm_bytes[..ppm_header.len()], ppm_header);
    assert_eq!(&ppm_bytes[ppm_header.len()..], &data[..info.buffer_size()]);
    for y in 0..23usize {
        for x in 0..41usize {
            for c in 0..3 {
                let at = (y * 41 + x) * 3 + c;
                let v = u16::from_be_bytes([data[2 * at], data[2 * at + 1]]);
                let f = floats[((22 - y) * 41 + x) * 3 + c] as f64;
                let expected = (f.clamp(0.0, 1.0) * 65535.0).round();
                // The PFM holds f32, the PNG was quantised from f64.
                assert!(
                    (v as f64 - expected).abs() <= 1.0,
                    "{x},{y}: {v} vs {expected}"
                );
            }
        }
    }
}

#[test]
fn cli_hits_of_a_region() {
    let dir = scratch("cli_hits");
    let whole = dir.join("whole.hits");
    let size = ["--width", "30", "--height", "20"];
    let mut args = vec!["hits", "tetra-6", "-o", s(&whole)];
    args.extend(size);
    succeeded(&octobeam(&args), "hits");
    let part = dir.join("part.hits");
    let mut args = vec!["hits", "tetra-6", "-o", s(&part), "--region", "3,5,17,20"];
    args.extend(size);
    succeeded(&octobeam(&args), "hits of a region");
    let whole = std::fs::read(whole).unwrap();
    let part = std::fs::read(part).unwrap();
    let whole_header = b"HITS 30 20\n".len();
    let header = b"HITS 30 20 3 5 17 20\n";
    assert_eq!(&part[..header.len()], header);
    for y in 5..20usize {
        for x in 3..17usize {
            let at = header.len() + ((y - 5) * 14 + x - 3) * 8;
            let whole_at = whole_header + (y * 30 + x) * 8;
            assert_eq!(part[at..at + 8], whole[whole_at..whole_at + 8], "{x},{y}");
        }
    }
    assert_eq!(part.len(), header.len() + 14 * 15 * 8);
}

/// Embree's own f32 method is not exact, and its packets hold neighbouring
/// samples: a region still traces the whole render's tiles, so its pixels
/// are the whole render's all the same.
#[cfg(feature = "embree")]
#[test]
fn embree_native_parts_merge_into_the_whole_render() {
    let scene = common::load_spd("gears-4");
    let dir = scratch("embree_native");
    let base = settings(43, 29, 4, Some(3), 8);
    let cover = grid_cover(&[0, 5, 30, 43], &[0, 3, 17, 29]);
    let method = MethodName::rays(AccelKind::EmbreeNative);
    check_cover(
        &scene,
        &base,
        method,
        &cover,
        &dir,
        "gears-4, embree-native",
    );
}
