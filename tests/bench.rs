//! `octobeam bench` end to end: the binary runs small matrices into
//! `target/`, and its CSV, JSON, Markdown and SVG files are checked for
//! shape (every cell present, numbers positive, plots well formed with every
//! configuration, method and shadow stage, in the legend), its counters for
//! determinism and for agreement between shadow stages, and bad arguments
//! for clean failures. No test asserts a time.

mod common;

use common::{failed, octobeam, stderr, succeeded};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A fresh directory under `target/`.
fn scratch(test: &str) -> PathBuf {
    common::scratch("bench", test)
}

/// Runs `bench` with `args` into `dir`, asserting success.
fn bench(dir: &Path, args: &[&str]) {
    let mut all = vec!["bench", "--quiet", "--out", dir.to_str().unwrap()];
    all.extend_from_slice(args);
    let out = octobeam(&all);
    succeeded(&out, &format!("bench {args:?}"));
    assert!(
        stderr(&out).is_empty(),
        "--quiet prints nothing: {}",
        stderr(&out)
    );
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The CSV's rows as column-name → value maps (fields may be quoted).
fn csv_rows(text: &str) -> Vec<BTreeMap<String, String>> {
    let split = |line: &str| -> Vec<String> {
        let mut fields = vec![String::new()];
        let mut quoted = false;
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match c {
                '"' if quoted && chars.peek() == Some(&'"') => {
                    chars.next();
                    fields.last_mut().unwrap().push('"');
                }
                '"' => quoted = !quoted,
                ',' if !quoted => fields.push(String::new()),
                c => fields.last_mut().unwrap().push(c),
            }
        }
        fields
    };
    let mut lines = text.lines();
    let header = split(lines.next().expect("a header line"));
    lines
        .map(|line| {
            let fields = split(line);
            assert_eq!(fields.len(), header.len(), "a full row: {line}");
            header.iter().cloned().zip(fields).collect()
        })
        .collect()
}

fn number(row: &BTreeMap<String, String>, column: &str) -> f64 {
    let text = &row[column];
    text.parse()
        .unwrap_or_else(|_| panic!("{column}: expected a number, found '{text}' in {row:?}"))
}

/// Checks that `svg` is a well-formed SVG document (tags balanced, one
/// `<svg>` root) and returns the text of its `<text>` elements.
fn svg_texts(svg: &str, what: &str) -> Vec<String> {
    let body = svg.trim();
    let body = match body.strip_prefix("<?xml") {
        Some(rest) => &rest[rest.find("?>").expect("end of the XML declaration") + 2..],
        None => body,
    }
    .trim_start();
    assert!(body.starts_with("<svg"), "{what}: starts with <svg");
    assert!(body.ends_with("</svg>"), "{what}: ends with </svg>");
    let mut stack: Vec<String> = Vec::new();
    let mut texts = Vec::new();
    let mut rest = body;
    let mut roots = 0;
    while let Some(open) = rest.find('<') {
        let content = &rest[..open];
        if stack.last().is_some_and(|t| t == "text") {
            texts.push(content.trim().to_string());
        }
        assert!(!content.contains('>'), "{what}: a stray '>' in {content:?}");
        let close = rest[open..].find('>').expect("a tag ends") + open;
        let tag = &rest[open + 1..close];
        rest = &rest[close + 1..];
        if let Some(name) = tag.strip_prefix('/') {
            let top = stack.pop();
            assert_eq!(
                top.as_deref(),
                Some(name.trim()),
                "{what}: </{name}> closes"
            );
        } else {
            let name: String = tag
                .chars()
                .take_while(|c| !c.is_whitespace() && *c != '/')
                .collect();
            assert!(!name.is_empty(), "{what}: a named tag in <{tag}>");
            if stack.is_empty() {
                roots += 1;
            }
            if !tag.ends_with('/') {
                stack.push(name);
            }
        }
    }
    assert!(stack.is_empty(), "{what}: unclosed {stack:?}");
    assert_eq!(roots, 1, "{what}: one root element");
    texts
}

fn check_svg(path: &Path, methods: &[&str]) {
    let svg = read(path);
    let what = path.display().to_string();
    assert!(svg.len() < 40_000, "{what}: small ({} bytes)", svg.len());
    let texts = svg_texts(&svg, &what);
    for method in methods {
        assert!(
            texts.iter().any(|t| t.starts_with(method)),
            "{what}: the legend names {method}: {texts:?}"
        );
    }
    assert!(
        texts.iter().any(|t| t.contains("(s)") || t.contains("per")),
        "{what}: an axis with its unit: {texts:?}"
    );
}

const QUICK_METHODS: [&str; 4] = ["bvh-gs", "octree-samet", "octree-links", "beam"];

#[test]
fn quick_writes_every_cell_table_and_plot() {
    let dir = scratch("quick");
    bench(&dir, &["--quick"]);

    let rows = csv_rows(&read(&dir.join("results.csv")));
    let scenes = ["paper-random", "paper-cluster"];
    let resolutions = [("320", "200"), ("640", "480")];
    assert_eq!(
        rows.len(),
        scenes.len() * resolutions.len() * QUICK_METHODS.len()
    );
    for scene in scenes {
        for (w, h) in resolutions {
            for method in QUICK_METHODS {
                let matching: Vec<_> = rows
                    .iter()
                    .filter(|r| {
                        r["scene"] == scene
                            && r["method"] == method
                            && r["width"] == w
                            && r["height"] == h
                    })
                    .collect();
                assert_eq!(matching.len(), 1, "{scene} {method} {w}x{h} once");
            }
        }
    }
    for row in &rows {
        assert_eq!(row["status"], "measured", "{row:?}");
        assert_eq!(row["shadows"], "light-buffer", "the default stage");
        assert_eq!(row["spp"], "1");
        assert_eq!(row["tile"], "64", "the default tile at 1 spp");
        assert_eq!(row["repeats"], "1");
        for column in [
            "primary_s_median",
            "shading_s_median",
            "total_s_median",
            "primary_rays_per_second",
            "tests_per_ray",
            "cores",
        ] {
            assert!(number(row, column) > 0.0, "{column} > 0 in {row:?}");
        }
        assert!(number(row, "build_s_median") >= 0.0);
        assert!(number(row, "total_s_min") <= number(row, "total_s_max"));
        let rays = number(row, "width") * number(row, "height");
        assert_eq!(number(row, "primary_rays"), rays);
        assert!(row["command"].contains("bench"), "{row:?}");
        if row["primary"] == "beam" {
            assert!(number(row, "beams_per_ray") > 0.0);
        } else {
            assert!(row["share_enumeration"].is_empty());
        }
    }

    let json: Value = serde_json::from_str(&read(&dir.join("results.json"))).unwrap();
    assert!(json["meta"]["cores"].as_u64().is_some_and(|n| n >= 1));
    assert_eq!(json["meta"]["threads"], 1);
    assert!(json["meta"]["command"]
        .as_str()
        .is_some_and(|c| c.contains("--quick")));
    let cells = json["cells"].as_array().unwrap();
    assert_eq!(cells.len(), rows.len());
    for (cell, row) in cells.iter().zip(&rows) {
        assert_eq!(cell["accel"].as_str(), Some(row["accel"].as_str()));
        assert_eq!(
            cell["counters"]["primary"]["rays"].as_f64(),
            Some(number(row, "primary_rays"))
        );
        assert!(cell["structure"].is_object());
    }

    let report = read(&dir.join("report.md"));
    for heading in [
        "## paper-random (400 objects)",
        "## paper-cluster (65 objects)",
    ] {
        assert!(report.contains(heading), "report.md has {heading}");
    }
    for label in [
        "bvh-gs (B.Box)",
        "octree-samet (Samet-Estándar)",
        "octree-links (Samet-Net)",
        "beam (T.Haces)",
    ] {
        assert!(report.contains(label), "report.md names {label}");
    }
    assert!(
        !report.contains(", shadows "),
        "one stage: rows named by method alone"
    );

    for scene in scenes {
        for figure in [
            "time-by-resolution",
            "time-vs-rays",
            "rays-per-second",
            "tests-per-ray",
        ] {
            check_svg(&dir.join(format!("{figure}-{scene}.svg")), &QUICK_METHODS);
        }
    }
}

/// The JSON without what depends on the clock or the command line.
fn untimed(mut json: Value) -> Value {
    fn strip(value: &mut Value) {
        match value {
            Value::Object(map) => {
                map.retain(|k, _| {
                    !(k.contains("_s_")
                        || k.contains("seconds")
                        || k.contains("nanos")
                        || k.starts_with("share_")
                        || k.ends_with("per_second")
                        || k == "command")
                });
                map.values_mut().for_each(strip);
            }
            Value::Array(items) => items.iter_mut().for_each(strip),
            _ => {}
        }
    }
    strip(&mut json);
    json
}

#[test]
fn primary_only_with_spd_scene_skips_and_is_deterministic() {
    let args = [
        "--scenes",
        "teapot-6,paper-cluster:7",
        "--methods",
        "brute,octree-links,beam+bvh-sah",
        "--resolutions",
        "48x32",
        "--spp",
        "1,4",
        "--primary-only",
        "--brute-limit",
        "200000",
        "--repeats",
        "2",
        "--threads",
        "2",
    ];
    let first = scratch("primary_only_a");
    let second = scratch("primary_only_b");
    bench(&first, &args);
    bench(&second, &args);

    let rows = csv_rows(&read(&first.join("results.csv")));
    assert_eq!(rows.len(), 2 * 2 * 3);
    assert!(rows
        .iter()
        .any(|r| r["method"] == "beam+bvh-sah" && r["primary"] == "beam"));
    for row in &rows {
        assert!(row["shading_s_median"].is_empty(), "no shading: {row:?}");
        let brute = row["method"] == "brute";
        // teapot-6: 2292 objects x 1536 rays; paper-cluster: 65 x 1536 or 65 x 6144.
        let skipped = brute && (row["scene"] == "teapot-6" || row["spp"] == "4");
        assert_eq!(
            row["status"],
            if skipped { "skipped" } else { "measured" },
            "{row:?}"
        );
        if skipped {
            assert!(row["reason"].contains("--brute-limit"), "{row:?}");
            assert!(row["total_s_median"].is_empty());
        } else {
            assert_eq!(row["repeats"], "2");
            assert!(number(row, "primary_s_median") > 0.0);
            assert_eq!(number(row, "shadow_rays"), 0.0);
        }
    }
    assert!(read(&first.join("report.md")).contains("Skipped"));
    for spp in ["spp1", "spp4"] {
        for scene in ["teapot-6", "paper-cluster-7"] {
            check_svg(
                &first.join(format!("time-by-resolution-{scene}-{spp}.svg")),
                &["brute", "octree-links", "beam"],
            );
        }
    }
    check_svg(
        &first.join("time-vs-rays-teapot-6.svg"),
        &["octree-links", "beam"],
    );

    let json =
        |dir: &Path| -> Value { serde_json::from_str(&read(&dir.join("results.json"))).unwrap() };
    assert_eq!(
        untimed(json(&first)),
        untimed(json(&second)),
        "everything but the times is the same from run to run"
    );
}

#[test]
fn shadow_stages_are_compared_side_by_side() {
    let dir = scratch("shadow_stages");
    bench(
        &dir,
        &[
            "--scenes",
            "teapot-6",
            "--methods",
            "bvh-sah,beam",
            "--resolutions",
            "32x24",
            "--repeats",
            "1",
            "--shadows",
            "rays,beam",
        ],
    );
    let text = read(&dir.join("results.csv"));
    let header = text.lines().next().unwrap();
    assert!(
        header.split(',').any(|c| c == "shadows"),
        "a shadows column: {header}"
    );
    let rows = csv_rows(&text);
    // One cell per method, each with both stages, the stage innermost.
    let order: Vec<(&str, &str)> = rows
        .iter()
        .map(|r| (r["method"].as_str(), r["shadows"].as_str()))
        .collect();
    assert_eq!(
        order,
        [
            ("bvh-sah", "rays"),
            ("bvh-sah", "beam"),
            ("beam", "rays"),
            ("beam", "beam"),
        ]
    );
    for row in &rows {
        assert_eq!(row["status"], "measured", "{row:?}");
        assert!(number(row, "shading_s_median") > 0.0, "{row:?}");
    }
    let json: Value = serde_json::from_str(&read(&dir.join("results.json"))).unwrap();
    assert_eq!(json["meta"]["shadows"], serde_json::json!(["rays", "beam"]));
    let cells = json["cells"].as_array().unwrap();
    assert_eq!(cells.len(), rows.len());
    for (cell, row) in cells.iter().zip(&rows) {
        assert_eq!(cell["shadows"].as_str(), Some(row["shadows"].as_str()));
    }
    // Every stage gives the same answers: the same rays, and the same
    // shadow rays blocked, in the two stages of a cell.
    assert!(number(&rows[0], "shadow_blocked") > 0.0, "some shadows");
    for (pair, json_pair) in rows.chunks(2).zip(cells.chunks(2)) {
        for column in [
            "primary_hits",
            "shadow_rays",
            "reflected_rays",
            "refracted_rays",
            "shadow_blocked",
        ] {
            assert_eq!(pair[0][column], pair[1][column], "{column}: {pair:?}");
        }
        let counters = |i: usize| &json_pair[i]["counters"];
        for kind in ["primary", "shadow", "reflected", "refracted"] {
            assert_eq!(
                counters(0)[kind]["rays"],
                counters(1)[kind]["rays"],
                "{kind} rays"
            );
        }
        assert_eq!(counters(0)["primary"], counters(1)["primary"]);
        assert_eq!(counters(0)["shadow_blocked"], counters(1)["shadow_blocked"]);
    }

    let labels = [
        "bvh-sah, shadows rays",
        "bvh-sah, shadows beam",
        "beam (T.Haces), shadows rays",
        "beam (T.Haces), shadows beam",
    ];
    let report = read(&dir.join("report.md"));
    for label in labels {
        assert!(report.contains(label), "report.md names {label}");
    }
    assert!(report.contains("rays, beam"), "report.md lists the stages");
    for figure in [
        "time-by-resolution",
        "time-vs-rays",
        "rays-per-second",
        "tests-per-ray",
    ] {
        check_svg(&dir.join(format!("{figure}-teapot-6.svg")), &labels);
    }
    // Each configuration its own colour: four different swatches.
    let svg = read(&dir.join("time-by-resolution-teapot-6.svg"));
    let mut fills: Vec<&str> = svg
        .split("fill=\"#")
        .skip(1)
        .map(|s| &s[..6])
        .filter(|c| !["000000", "FFFFFF", "505050"].contains(c))
        .collect();
    fills.sort();
    fills.dedup();
    assert_eq!(fills.len(), 4, "one colour per configuration: {fills:?}");
}

/// One shadow stage with primary visibility alone is fine (two are refused:
/// `bad_arguments_fail_cleanly`).
#[test]
fn one_shadow_stage_goes_with_primary_only() {
    let dir = scratch("primary_only_stage");
    let small = ["--scenes", "paper-cluster", "--resolutions", "32x24"];
    bench(
        &dir,
        &[&small[..], &["--shadows", "beam", "--primary-only"]].concat(),
    );
    let rows = csv_rows(&read(&dir.join("results.csv")));
    assert!(rows.iter().all(|r| r["shadows"] == "beam"), "{rows:?}");
}

#[test]
fn bad_arguments_fail_cleanly() {
    let dir = scratch("bad");
    let out_dir = dir.to_str().unwrap();
    for (args, message) in [
        (vec!["--scenes", "no-such-scene"], "no-such-scene"),
        (vec!["--scenes", "paper-random:x"], "seed"),
        (vec!["--accels", "octree-samet,frobnicate"], "frobnicate"),
        (vec!["--resolutions", "0x5"], "WIDTHxHEIGHT"),
        (vec!["--resolutions", "640"], "WIDTHxHEIGHT"),
        (vec!["--resolutions", "640x480,axb"], "axb"),
        (vec!["--spp", "1,3"], "square"),
        (vec!["--repeats", "0"], "repeats"),
        (vec!["--threads", "0"], "threads"),
        (vec!["--brute-limit", "0"], "positive"),
        (
            vec!["--shadows", "rays,beam", "--primary-only"],
            "--primary-only",
        ),
        (vec!["--shadows", "beam,rays,beam"], "beam twice"),
        (vec!["--shadows", "rays,frobnicate"], "frobnicate"),
    ] {
        let mut all = vec!["bench", "--quick", "--quiet", "--out", out_dir];
        all.extend_from_slice(&args);
        let out = octobeam(&all);
        failed(&out, &format!("{args:?}"));
        assert!(
            stderr(&out).contains(message),
            "{args:?}: the error names {message}: {}",
            stderr(&out)
        );
    }
    assert!(
        !dir.join("results.csv").exists(),
        "nothing is written after a bad argument"
    );
}
