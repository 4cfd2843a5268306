//! The tables of a benchmark run: `results.csv` and `results.json` (one row
//! per cell, the same columns in both, the method and the shadow stage
//! (`shadows`) among them, the JSON with every counter and the structure
//! report besides) and `report.md` (per scene: time by configuration and
//! resolution, ratios to the fastest, the phases, counters per primary ray,
//! the structures, and the cells skipped with why).
//!
//! A configuration is a (method, shadow stage) pair ([`Configuration`]):
//! each has a line of its own in every table, labelled by its method alone
//! when the run has one stage.
//!
//! Invariant: every column but the times is the same for two runs of the
//! same matrix on the same source; rows keep the order the cells ran in.

use super::{
    paper_name, BenchError, BenchResults, Configuration, Measurement, Meta, Outcome, Row, Spread,
    PAPER_MAX_OBJECTS,
};
use crate::stats::{BeamCounters, TraceStats};
use serde_json::{json, Value};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// A counter per primary ray: its column name, a short heading and the
/// counter.
struct PerRay {
    column: &'static str,
    heading: &'static str,
    count: fn(&TraceStats) -> u64,
}

/// The traversal counters reported per primary ray.
const RAY_COUNTERS: [PerRay; 8] = [
    PerRay {
        column: "tests_per_ray",
        heading: "intersection tests",
        count: |s| s.primary.intersection_tests,
    },
    PerRay {
        column: "steps_per_ray",
        heading: "traversal steps",
        count: |s| s.primary.traversal_steps,
    },
    PerRay {
        column: "leaves_per_ray",
        heading: "leaves visited",
        count: |s| s.primary.leaves_visited,
    },
    PerRay {
        column: "empty_leaves_per_ray",
        heading: "empty leaves",
        count: |s| s.primary.empty_leaves_visited,
    },
    PerRay {
        column: "neighbour_lookups_per_ray",
        heading: "neighbour look-ups",
        count: |s| s.primary.neighbour_lookups,
    },
    PerRay {
        column: "levels_climbed_per_ray",
        heading: "levels climbed",
        count: |s| s.primary.levels_climbed,
    },
    PerRay {
        column: "node_visits_per_ray",
        heading: "node visits",
        count: |s| s.primary.node_visits,
    },
    PerRay {
        column: "box_tests_per_ray",
        heading: "box tests",
        count: |s| s.primary.box_tests,
    },
];

/// The beam tracer's counters reported per primary ray.
const BEAM_COUNTERS: [PerRay; 7] = [
    PerRay {
        column: "beams_per_ray",
        heading: "beams",
        count: |s| s.beam.beams_created,
    },
    PerRay {
        column: "beam_splits_per_ray",
        heading: "beam splits",
        count: |s| s.beam.splits,
    },
    PerRay {
        column: "beam_leaves_per_ray",
        heading: "beam leaves",
        count: |s| s.beam.leaves_visited,
    },
    PerRay {
        column: "beam_neighbour_lookups_per_ray",
        heading: "beam neighbour look-ups",
        count: |s| s.beam.neighbour_lookups,
    },
    PerRay {
        column: "samples_enumerated_per_ray",
        heading: "samples enumerated",
        count: |s| s.beam.samples_enumerated,
    },
    PerRay {
        column: "samples_tested_again_per_ray",
        heading: "samples tested again",
        count: |s| s.beam.samples_tested_again,
    },
    PerRay {
        column: "handed_off_per_ray",
        heading: "handed off",
        count: |s| s.beam.rays_handed_off,
    },
];

/// Entries of the structure report copied into the tables.
const STRUCTURE: [&str; 5] = ["nodes", "leaves", "cells", "max_depth", "bytes"];

/// The names of the beam tracer's phases, in [`BeamCounters::phase_shares`]' order.
fn beam_phase_names() -> [&'static str; 4] {
    BeamCounters::default().phase_shares().map(|(name, _)| name)
}

/// Writes `results.csv`, `results.json` and `report.md` into `dir`.
pub fn write_tables(dir: &Path, results: &BenchResults) -> Result<Vec<PathBuf>, BenchError> {
    let json = serde_json::to_string_pretty(&json(results)).unwrap_or_default();
    let files = [
        ("results.csv", csv(results)),
        ("results.json", json + "\n"),
        ("report.md", markdown(results)),
    ];
    files
        .into_iter()
        .map(|(name, text)| {
            let path = dir.join(name);
            write(&path, text.as_bytes())?;
            Ok(path)
        })
        .collect()
}

/// Writes a file, naming it in the error.
pub(crate) fn write(path: &Path, bytes: &[u8]) -> Result<(), BenchError> {
    std::fs::write(path, bytes).map_err(|source| BenchError::Write {
        path: path.display().to_string(),
        source,
    })
}

/// A row's columns, in order: the cell, its times, its counters, its
/// structure and the run's context.
pub fn columns(meta: &Meta, row: &Row) -> Vec<(String, Value)> {
    let m = row.measured();
    let mut c: Vec<(String, Value)> = vec![
        ("scene".into(), json!(row.scene)),
        ("objects".into(), json!(row.objects)),
        ("method".into(), json!(row.method.to_string())),
        ("primary".into(), json!(row.method.primary.name())),
        ("accel".into(), json!(row.method.accel.name())),
        ("paper_name".into(), json!(paper_name(row.method))),
        ("shadows".into(), json!(row.shadows.name())),
        ("width".into(), json!(row.width)),
        ("height".into(), json!(row.height)),
        ("spp".into(), json!(row.spp)),
        ("tile".into(), json!(row.tile)),
        ("primary_rays".into(), json!(row.primary_rays)),
        (
            "status".into(),
            json!(if m.is_some() { "measured" } else { "skipped" }),
        ),
        (
            "reason".into(),
            match &row.outcome {
                Outcome::Skipped(reason) => json!(reason),
                Outcome::Measured(_) => Value::Null,
            },
        ),
        ("repeats".into(), json!(m.map(|m| m.repeats))),
    ];
    let phases: [(&str, Option<Spread>); 4] = [
        ("build", m.map(|m| m.build)),
        ("primary", m.map(|m| m.primary)),
        ("shading", m.and_then(|m| m.shading)),
        ("total", m.map(|m| m.total)),
    ];
    for (phase, spread) in phases {
        for (stat, value) in [
            ("median", spread.map(|s| s.median)),
            ("min", spread.map(|s| s.min)),
            ("max", spread.map(|s| s.max)),
        ] {
            c.push((format!("{phase}_s_{stat}"), json!(value)));
        }
    }
    c.push((
        "shadow_s_timed".into(),
        json!(m.and_then(|m| m.shadow_seconds)),
    ));
    c.push((
        "secondary_s_timed".into(),
        json!(m.and_then(|m| m.secondary_seconds)),
    ));
    c.push((
        "primary_rays_per_second".into(),
        json!(m.map(|m| row.primary_rays as f64 / m.primary.median)),
    ));
    let stats = m.map(|m| &m.stats);
    for (name, count) in [
        ("primary_hits", stats.map(|s| s.primary_hits)),
        ("shadow_rays", stats.map(|s| s.shadow.rays)),
        ("reflected_rays", stats.map(|s| s.reflected.rays)),
        ("refracted_rays", stats.map(|s| s.refracted.rays)),
        ("intersection_tests", stats.map(|s| s.intersection_tests())),
        ("shadow_blocked", stats.map(|s| s.shadow_blocked)),
        ("shadow_cache_hits", stats.map(|s| s.shadow_cache_hits)),
    ] {
        c.push((name.into(), json!(count)));
    }
    c.push((
        "tests_per_shadow_ray".into(),
        json!(stats
            .filter(|s| s.shadow.rays > 0)
            .map(|s| s.shadow.intersection_tests as f64 / s.shadow.rays as f64)),
    ));
    let rays = row.primary_rays.max(1) as f64;
    for p in RAY_COUNTERS.iter().chain(&BEAM_COUNTERS) {
        c.push((
            p.column.into(),
            json!(stats.map(|s| (p.count)(s) as f64 / rays)),
        ));
    }
    let shares = m.and_then(|m| m.beam_phases);
    for (i, name) in beam_phase_names().iter().enumerate() {
        c.push((format!("share_{name}"), json!(shares.map(|s| s[i].1))));
    }
    for key in STRUCTURE {
        c.push((
            key.into(),
            m.and_then(|m| m.structure.get(key).cloned())
                .unwrap_or(Value::Null),
        ));
    }
    c.push(("cores".into(), json!(meta.cores)));
    c.push(("threads".into(), json!(meta.threads)));
    c.push(("command".into(), json!(meta.command)));
    c
}

/// One line per cell under a header line of column names.
pub fn csv(results: &BenchResults) -> String {
    let mut out = String::new();
    for (i, row) in results.rows.iter().enumerate() {
        let columns = columns(&results.meta, row);
        if i == 0 {
            let names: Vec<&str> = columns.iter().map(|(k, _)| k.as_str()).collect();
            out += &names.join(",");
            out.push('\n');
        }
        let cells: Vec<String> = columns.iter().map(|(_, v)| csv_field(v)).collect();
        out += &cells.join(",");
        out.push('\n');
    }
    out
}

fn csv_field(value: &Value) -> String {
    match value {
        Value::Null => String::new(),
        Value::String(s) if s.contains([',', '"', '\n']) => {
            format!("\"{}\"", s.replace('"', "\"\""))
        }
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The run's context and one object per cell: the CSV's columns, every
/// counter and the structure report.
pub fn json(results: &BenchResults) -> Value {
    let cells: Vec<Value> = results
        .rows
        .iter()
        .map(|row| {
            let mut object: serde_json::Map<String, Value> =
                columns(&results.meta, row).into_iter().collect();
            if let Some(m) = row.measured() {
                object.insert("counters".into(), json!(m.stats));
                object.insert("structure".into(), m.structure.clone());
            }
            Value::Object(object)
        })
        .collect();
    json!({ "meta": results.meta, "cells": cells })
}

/// Seconds to three significant digits (at least three decimals).
fn seconds(s: f64) -> String {
    let decimals = if s > 0.0 && s < 1.0 {
        (2 - s.log10().floor() as i32).max(3) as usize
    } else if s < 10.0 {
        2
    } else {
        1
    };
    format!("{s:.decimals$}")
}

/// A counter per ray: whole numbers above 100, two decimals below.
fn per_ray(x: f64) -> String {
    if x >= 100.0 {
        format!("{x:.0}")
    } else {
        format!("{x:.2}")
    }
}

/// A Markdown table from a heading row and body rows.
fn table(out: &mut String, heading: &[String], rows: &[Vec<String>]) {
    let line = |cells: &[String]| format!("| {} |\n", cells.join(" | "));
    out.push_str(&line(heading));
    let rule: Vec<String> = (0..heading.len())
        .map(|i| if i == 0 { "---".into() } else { "---:".into() })
        .collect();
    out.push_str(&line(&rule));
    for row in rows {
        out.push_str(&line(row));
    }
    out.push('\n');
}

/// The heading of the first column, naming a line's configuration: its
/// method, and its shadow stage with `several_stages`.
fn first_heading(several_stages: bool) -> String {
    match several_stages {
        false => "method".into(),
        true => "method, shadow stage".into(),
    }
}

/// What a line of the tables is: a method, or with `several_stages` a
/// configuration (method and shadow stage).
fn noun(several_stages: bool) -> &'static str {
    match several_stages {
        false => "method",
        true => "configuration",
    }
}

/// A table with a row per configuration: `cells` gives a row's cells after
/// the configuration's label, or `None` to leave the row out.
fn configuration_table(
    out: &mut String,
    caption: &str,
    columns: &[&str],
    rows: &[&Row],
    several_stages: bool,
    cells: &dyn Fn(&Row, &Measurement) -> Option<Vec<String>>,
) {
    let body: Vec<Vec<String>> = rows
        .iter()
        .filter_map(|row| {
            let mut line = vec![row.configuration().label(several_stages)];
            line.extend(cells(row, row.measured()?)?);
            Some(line)
        })
        .collect();
    if body.is_empty() {
        return;
    }
    let _ = writeln!(out, "{caption}\n");
    let mut heading = vec![first_heading(several_stages)];
    heading.extend(columns.iter().map(|c| c.to_string()));
    table(out, &heading, &body);
}

/// The report: the run's context, then a section for each scene and
/// number of samples per pixel.
pub fn markdown(results: &BenchResults) -> String {
    let meta = &results.meta;
    let mut out = String::from("# octobeam bench\n\n");
    let what = if meta.primary_only {
        "primary visibility alone"
    } else {
        "a Whitted render (build, primary visibility, shading)"
    };
    let _ = writeln!(out, "- command: `{}`", meta.command);
    if let Some(source) = &meta.source {
        let _ = writeln!(out, "- source: {source}");
    }
    let _ = writeln!(
        out,
        "- octobeam {}, {} cores, {} worker thread(s)",
        meta.octobeam, meta.cores, meta.threads
    );
    let _ = writeln!(
        out,
        "- each cell: {what}, {} repeat(s); times are medians in seconds (min and max in results.csv)",
        meta.repeats
    );
    let rule = if meta.paper_octree_rule {
        format!(
            "at most {PAPER_MAX_OBJECTS} objects per leaf on the paper's scenes (its rule), {} on others",
            meta.octree_max_objects
        )
    } else {
        format!("at most {} objects per leaf", meta.octree_max_objects)
    };
    let stages: Vec<&str> = meta.shadows.iter().map(|s| s.name()).collect();
    let stages = match stages.len() {
        1 => format!("shadow rays: {}", stages[0]),
        _ => format!(
            "shadow stages compared, each cell run with each: {}",
            stages.join(", ")
        ),
    };
    let _ = writeln!(
        out,
        "- octree rule: {rule}, depth at most {}; rays at most {} deep; {stages}\n",
        meta.octree_max_depth, meta.max_depth,
    );
    for (scene, objects) in results.scenes() {
        for spp in results.spps() {
            let rows: Vec<&Row> = results.of_scene(scene).filter(|r| r.spp == spp).collect();
            let _ = writeln!(
                out,
                "## {scene} ({objects} objects), {spp} sample(s) per pixel\n"
            );
            time_tables(&mut out, results, &rows);
            largest_tables(&mut out, results, &rows);
            let skipped: Vec<String> = rows
                .iter()
                .filter_map(|r| match &r.outcome {
                    Outcome::Skipped(reason) => Some(format!(
                        "- {} at {}x{}: {reason}",
                        r.configuration().name(results.several_stages()),
                        r.width,
                        r.height
                    )),
                    Outcome::Measured(_) => None,
                })
                .collect();
            if !skipped.is_empty() {
                let _ = writeln!(out, "Skipped:\n\n{}\n", skipped.join("\n"));
            }
        }
    }
    out
}

/// Time by configuration and resolution, and the same over the fastest
/// configuration's.
fn time_tables(out: &mut String, results: &BenchResults, rows: &[&Row]) {
    let resolutions = results.resolutions();
    let several = results.several_stages();
    let find = |configuration: Configuration, (w, h): (u32, u32)| {
        rows.iter()
            .find(|r| r.configuration() == configuration && r.width == w && r.height == h)
    };
    let time_of = |configuration, res| {
        find(configuration, res)
            .and_then(|r| r.measured())
            .map(|m| m.time().median)
    };
    let configurations = results.configurations();
    let fastest: Vec<Option<f64>> = resolutions
        .iter()
        .map(|&res| {
            configurations
                .iter()
                .filter_map(|&c| time_of(c, res))
                .min_by(f64::total_cmp)
        })
        .collect();
    let mut heading = vec![first_heading(several)];
    heading.extend(resolutions.iter().map(|(w, h)| format!("{w}x{h}")));
    let ratio_heading = heading.clone();
    heading.push("slope (s per million rays)".into());
    let mut times = Vec::new();
    let mut ratios = Vec::new();
    for &configuration in &configurations {
        let mut t = vec![configuration.label(several)];
        let mut r = vec![configuration.label(several)];
        let points: Vec<(f64, f64)> = rows
            .iter()
            .filter(|row| row.configuration() == configuration)
            .filter_map(|row| Some((row.primary_rays as f64 / 1e6, row.measured()?.time().median)))
            .collect();
        for (&res, fastest) in resolutions.iter().zip(&fastest) {
            t.push(match find(configuration, res).map(|row| row.measured()) {
                None => String::new(),
                Some(None) => "skipped".into(),
                Some(Some(m)) => seconds(m.time().median),
            });
            r.push(match (time_of(configuration, res), fastest) {
                (Some(x), Some(f)) => format!("{:.2}", x / f),
                _ => String::new(),
            });
        }
        t.push(slope(&points).map_or(String::new(), |s| format!("{s:.3}")));
        times.push(t);
        ratios.push(r);
    }
    let what = if results.meta.primary_only {
        "Primary visibility time (s)"
    } else {
        "Render time (s): build + primary visibility + shading"
    };
    let _ = writeln!(
        out,
        "{what}; the slope is the least-squares fit of time against primary rays:\n"
    );
    table(out, &heading, &times);
    let _ = writeln!(
        out,
        "Time over the fastest {}'s at each resolution:\n",
        noun(several)
    );
    table(out, &ratio_heading, &ratios);
}

/// The least-squares slope of `points`, `None` with fewer than two
/// distinct abscissae.
fn slope(points: &[(f64, f64)]) -> Option<f64> {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p.0 / n, y + p.1 / n));
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (points.len() >= 2 && sxx > 0.0).then(|| sxy / sxx)
}

/// Phases, counters per primary ray, the beam tracer's counters and the
/// structures, each configuration at the largest resolution where it was
/// measured.
fn largest_tables(out: &mut String, results: &BenchResults, rows: &[&Row]) {
    let several = results.several_stages();
    let largest: Vec<&Row> = results
        .configurations()
        .into_iter()
        .filter_map(|c| {
            rows.iter()
                .filter(|r| r.configuration() == c && r.measured().is_some())
                .max_by_key(|r| r.primary_rays)
                .copied()
        })
        .collect();
    configuration_table(
        out,
        &format!(
            "Phases (s) and primary-visibility throughput, each {} at the largest resolution where it was measured:",
            noun(several)
        ),
        &[
            "resolution",
            "build",
            "primary visibility",
            "shading",
            "of which shadow rays (timed run)",
            "reflected and refracted rays (timed run)",
            "total",
            "primary rays/s (millions)",
        ],
        &largest,
        several,
        &|row, m| {
            Some(vec![
                format!("{}x{}", row.width, row.height),
                seconds(m.build.median),
                seconds(m.primary.median),
                m.shading.map_or("-".into(), |s| seconds(s.median)),
                m.shadow_seconds.map_or("-".into(), seconds),
                m.secondary_seconds.map_or("-".into(), seconds),
                seconds(m.total.median),
                format!("{:.2}", row.primary_rays as f64 / m.primary.median / 1e6),
            ])
        },
    );
    let per_ray_table = |out: &mut String, caption, counters: &[PerRay], extra: &[String]| {
        let used: Vec<&PerRay> = counters
            .iter()
            .filter(|p| {
                largest
                    .iter()
                    .filter_map(|r| r.measured())
                    .any(|m| (p.count)(&m.stats) > 0)
            })
            .collect();
        let mut columns: Vec<&str> = used.iter().map(|p| p.heading).collect();
        columns.extend(extra.iter().map(String::as_str));
        configuration_table(out, caption, &columns, &largest, several, &|row, m| {
            if used.iter().all(|p| (p.count)(&m.stats) == 0) {
                return None;
            }
            let rays = row.primary_rays.max(1) as f64;
            let mut cells: Vec<String> = used
                .iter()
                .map(|p| per_ray((p.count)(&m.stats) as f64 / rays))
                .collect();
            if !extra.is_empty() {
                let shares = m.beam_phases?;
                cells.extend(shares.iter().map(|(_, v)| format!("{:.0} %", v * 100.0)));
            }
            Some(cells)
        });
    };
    per_ray_table(
        out,
        "Counters per primary ray, at the same resolutions:",
        &RAY_COUNTERS,
        &[],
    );
    let shares: Vec<String> = beam_phase_names()
        .iter()
        .map(|p| format!("{} share", p.replace('_', " ")))
        .collect();
    per_ray_table(
        out,
        "The beam tracer's counters per primary ray, and the shares of its time (from a separate run with its phase timers on):",
        &BEAM_COUNTERS,
        &shares,
    );
    let structure: Vec<String> = STRUCTURE.iter().map(|k| k.replace('_', " ")).collect();
    let structure: Vec<&str> = structure.iter().map(String::as_str).collect();
    configuration_table(
        out,
        "Structures:",
        &structure,
        &largest,
        several,
        &|_, m| {
            Some(
                STRUCTURE
                    .iter()
                    .map(|k| m.structure.get(*k).map_or(String::new(), |v| v.to_string()))
                    .collect(),
            )
        },
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_fits_a_line() {
        assert_eq!(slope(&[(1.0, 3.0), (2.0, 5.0), (3.0, 7.0)]), Some(2.0));
        assert_eq!(slope(&[(1.0, 3.0)]), None);
        assert_eq!(slope(&[(1.0, 3.0), (1.0, 4.0)]), None);
    }

    #[test]
    fn seconds_keep_three_digits() {
        assert_eq!(seconds(0.000123456), "0.000123");
        assert_eq!(seconds(0.0456), "0.0456");
        assert_eq!(seconds(0.456), "0.456");
        assert_eq!(seconds(4.56), "4.56");
        assert_eq!(seconds(45.6), "45.6");
    }
}
