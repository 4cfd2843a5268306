//! The figures of a benchmark run, as SVG drawn with `plotters` (text as
//! SVG `<text>`, no font file needed). For each scene:
//!
//! - `time-by-resolution-SCENE[-sppN].svg`: grouped bars, one group per
//!   resolution and one bar per configuration, the median time with a
//!   min–max whisker (the paper's figures 6a and 7);
//! - `time-vs-rays-SCENE.svg`: the median time of each configuration
//!   against the number of primary rays (figure 6b);
//! - `rays-per-second-SCENE.svg`: primary rays per second of primary
//!   visibility, against the number of primary rays;
//! - `tests-per-ray-SCENE.svg`: ray–object intersection tests per primary
//!   ray, on a logarithmic axis.
//!
//! A configuration is a (method, shadow stage) pair ([`Configuration`]),
//! one bar or line each. Every configuration keeps its colour in every
//! figure: its method's, lightened or darkened by the stage's place in the
//! run's list of stages (the first stage keeps the method's own colour).
//! The legend, on the right, names every configuration, the method with
//! the paper's name where it has one and, when the run has several
//! stages, the stage. Skipped cells leave gaps.

use super::{BenchError, BenchResults, Configuration, Measurement, Row};
use crate::accel::AccelKind;
use crate::method::{MethodName, PrimaryKind};
use crate::render::shadows::ShadowKind;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

const SIZE: (u32, u32) = (800, 460);
const LEGEND_WIDTH: u32 = 210;
/// The legend's width when its labels name shadow stages too.
const LEGEND_WIDTH_STAGES: u32 = 350;
const FONT: &str = "sans-serif";

/// Each method's colour: Tableau 10 by accelerator for the ray-by-ray
/// methods, red for the paper's beam method, and the accelerator's colour
/// darkened for beams with another accelerator.
fn method_colour(method: MethodName) -> RGBColor {
    if method == MethodName::PAPER_BEAM {
        return RGBColor(214, 39, 40);
    }
    let RGBColor(r, g, b) = match method.accel {
        AccelKind::BvhGs => RGBColor(31, 119, 180),
        AccelKind::OctreeSamet => RGBColor(255, 127, 14),
        AccelKind::OctreeLinks => RGBColor(44, 160, 44),
        AccelKind::OctreeRoot => RGBColor(148, 103, 189),
        AccelKind::OctreeRevelles => RGBColor(140, 86, 75),
        AccelKind::Grid => RGBColor(227, 119, 194),
        AccelKind::BvhSah => RGBColor(188, 189, 34),
        AccelKind::BvhWide => RGBColor(23, 190, 207),
        #[cfg(feature = "embree")]
        AccelKind::Embree => RGBColor(0, 90, 160),
        #[cfg(feature = "embree")]
        AccelKind::EmbreeNative => RGBColor(0, 0, 0),
        AccelKind::Brute => RGBColor(127, 127, 127),
    };
    match method.primary {
        PrimaryKind::Rays => RGBColor(r, g, b),
        PrimaryKind::Beam => RGBColor(r / 2, g / 2, b / 2),
    }
}

/// How the stages after a run's first shade their method's colour: the
/// fraction of the way to white (positive) or to black (negative).
const STAGE_SHADES: [f64; 3] = [0.45, -0.45, 0.7];

/// A configuration's colour: its method's for the run's first shadow stage
/// (`stage` 0), then lighter, darker and lighter still for the second,
/// third and fourth ([`STAGE_SHADES`]); a colour too dark to darken
/// (black) is lightened a little instead.
fn colour(method: MethodName, stage: usize) -> RGBColor {
    let base = method_colour(method);
    let Some(s) = stage.checked_sub(1) else {
        return base;
    };
    let mut f = STAGE_SHADES[s % STAGE_SHADES.len()];
    if f < 0.0 && base.0.max(base.1).max(base.2) < 40 {
        f = 0.2;
    }
    let to = if f < 0.0 { 0.0 } else { 255.0 };
    let mix = |c: u8| (c as f64 + (to - c as f64) * f.abs()).round() as u8;
    RGBColor(mix(base.0), mix(base.1), mix(base.2))
}

/// A scene's name as part of a file name: `scenes/teapot-6.nff` gives
/// `scenes-teapot-6`, `paper-random:7` gives `paper-random-7`.
pub fn slug(scene: &str) -> String {
    scene
        .trim_end_matches(".nff")
        .trim_start_matches("./")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// What a chart shows of a measured cell: a value and the range it spans
/// over the repeats, `(value, low, high)`.
type Value = fn(&Row, &Measurement) -> Option<(f64, f64, f64)>;

/// The compared time, median with the fastest and slowest repeats.
fn time(_: &Row, m: &Measurement) -> Option<(f64, f64, f64)> {
    let t = m.time();
    Some((t.median, t.min, t.max))
}

/// Millions of primary rays per second of primary visibility.
fn speed(r: &Row, m: &Measurement) -> Option<(f64, f64, f64)> {
    let speed = |s: f64| r.primary_rays as f64 / s / 1e6;
    let p = m.primary;
    Some((speed(p.median), speed(p.max), speed(p.min)))
}

/// Intersection tests per primary ray (deterministic: no range).
fn tests(r: &Row, m: &Measurement) -> Option<(f64, f64, f64)> {
    let n = m.stats.primary.intersection_tests as f64 / r.primary_rays.max(1) as f64;
    (n > 0.0).then_some((n, n, n))
}

/// A chart's texts, configurations and value.
struct Chart<'a> {
    title: String,
    x_desc: &'static str,
    y_desc: &'static str,
    /// Lines under the legend.
    notes: Vec<String>,
    configurations: &'a [Configuration],
    /// The run's shadow stages, in order (a configuration's colour depends
    /// on its stage's place; labels name the stage when there are several).
    stages: &'a [ShadowKind],
    value: Value,
}

impl Chart<'_> {
    fn colour(&self, configuration: Configuration) -> RGBColor {
        let stage = self
            .stages
            .iter()
            .position(|&s| s == configuration.shadows)
            .unwrap_or(0);
        colour(configuration.method, stage)
    }

    fn label(&self, configuration: Configuration) -> String {
        configuration.label(self.stages.len() > 1)
    }

    fn legend_width(&self) -> u32 {
        match self.stages.len() {
            0 | 1 => LEGEND_WIDTH,
            _ => LEGEND_WIDTH_STAGES,
        }
    }
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type DrawResult = Result<(), String>;

/// Draws every figure of `results` into `dir`.
pub fn write_plots(dir: &Path, results: &BenchResults) -> Result<Vec<PathBuf>, BenchError> {
    let mut written = Vec::new();
    let mut save = |name: String, draw: &dyn Fn(&Area) -> DrawResult| {
        let path = dir.join(name);
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
            draw(&root)
                .and_then(|()| root.present().map_err(text_err))
                .map_err(|message| BenchError::Plot {
                    path: path.display().to_string(),
                    message,
                })?;
        }
        svg.push('\n');
        super::report::write(&path, svg.as_bytes())?;
        written.push(path);
        Ok::<(), BenchError>(())
    };
    let meta = &results.meta;
    let configurations = results.configurations();
    let resolutions = results.resolutions();
    let spps = results.spps();
    let (time_desc, time_note) = if meta.primary_only {
        (
            "primary visibility time (s)",
            "time: primary visibility alone",
        )
    } else {
        ("render time (s)", "time: build + primary + shading")
    };
    let runs = format!(
        "median of {} run(s), {} thread(s)",
        meta.repeats, meta.threads
    );
    for (scene, objects) in results.scenes() {
        let slug = slug(scene);
        let rows: Vec<&Row> = results.of_scene(scene).collect();
        let chart = |what: &str, y_desc, notes: &[&str], value| Chart {
            title: format!("{scene} ({objects} objects): {what}"),
            x_desc: "image resolution (pixels)",
            y_desc,
            notes: notes.iter().map(|n| n.to_string()).collect(),
            configurations: &configurations,
            stages: &meta.shadows,
            value,
        };
        for &spp in &spps {
            let suffix = match spps.len() {
                1 => String::new(),
                _ => format!("-spp{spp}"),
            };
            let rows: Vec<&Row> = rows.iter().filter(|r| r.spp == spp).copied().collect();
            let spp_note = format!("{spp} sample(s) per pixel");
            let times = chart(
                "time by resolution",
                time_desc,
                &[
                    &spp_note,
                    time_note,
                    &runs,
                    "whiskers: fastest to slowest run",
                ],
                time,
            );
            save(format!("time-by-resolution-{slug}{suffix}.svg"), &|root| {
                let (clip, top) = linear_top(&rows, &times);
                bars(root, &times, &rows, &resolutions, (0.0..top, 0.0, clip))
            })?;
            let counts = chart(
                "intersection tests per ray",
                "ray-object tests per primary ray (log scale)",
                &[&spp_note, "primary rays only"],
                tests,
            );
            save(format!("tests-per-ray-{slug}{suffix}.svg"), &|root| {
                let (lo, hi) = decades(extent(&rows, &counts));
                bars(
                    root,
                    &counts,
                    &rows,
                    &resolutions,
                    ((lo..hi).log_scale(), lo, hi),
                )
            })?;
        }
        let x_desc = "primary rays (millions)";
        let against_rays = Chart {
            x_desc,
            ..chart("time against rays", time_desc, &[time_note, &runs], time)
        };
        save(format!("time-vs-rays-{slug}.svg"), &|root| {
            let (clip, top) = linear_top(&rows, &against_rays);
            lines(root, &against_rays, &rows, 0.0..top, clip)
        })?;
        let speeds = Chart {
            x_desc,
            ..chart(
                "primary visibility speed",
                "primary rays per second (millions)",
                &[&runs],
                speed,
            )
        };
        save(format!("rays-per-second-{slug}.svg"), &|root| {
            let (clip, top) = linear_top(&rows, &speeds);
            lines(root, &speeds, &rows, 0.0..top, clip)
        })?;
    }
    Ok(written)
}

/// The smallest positive low and the largest high of `chart`'s values
/// over `rows` (`(1, 1)` when there are none).
fn extent(rows: &[&Row], chart: &Chart) -> (f64, f64) {
    let (lo, hi) = rows
        .iter()
        .filter_map(|r| (chart.value)(r, r.measured()?))
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), (_, l, h)| {
            (if l > 0.0 { lo.min(l) } else { lo }, hi.max(h))
        });
    if lo.is_finite() && hi > 0.0 {
        (lo, hi)
    } else {
        (1.0, 1.0)
    }
}

/// Where a linear axis cuts values, and where it ends: above every value,
/// unless one configuration's values dwarf the others' (its highest more
/// than 2.5 times the next configuration's), when values above 1.3 times
/// the next one's highest are cut so that the rest stay readable.
fn linear_top(rows: &[&Row], chart: &Chart) -> (f64, f64) {
    let mut highs: Vec<f64> = chart
        .configurations
        .iter()
        .map(|&configuration| {
            rows.iter()
                .filter(|r| r.configuration() == configuration)
                .filter_map(|r| (chart.value)(r, r.measured()?))
                .fold(0.0, |m, (_, _, hi)| f64::max(m, hi))
        })
        .collect();
    highs.sort_by(|a, b| b.total_cmp(a));
    let clip = match highs[..] {
        [first, second, ..] if second > 0.0 && first > 2.5 * second => 1.3 * second,
        [first, ..] if first > 0.0 => first,
        _ => 1.0,
    };
    (clip, clip * 1.1)
}

/// The pieces of a line below `clip`, each crossing of `clip` ending or
/// starting a piece.
fn clip_line(points: &[(f64, f64)], clip: f64) -> Vec<Vec<(f64, f64)>> {
    let mut pieces = Vec::new();
    let mut piece = Vec::new();
    for (i, &(x, y)) in points.iter().enumerate() {
        if let Some(&(px, py)) = i.checked_sub(1).and_then(|j| points.get(j)) {
            if (py <= clip) != (y <= clip) {
                let crossing = (px + (clip - py) / (y - py) * (x - px), clip);
                piece.push(crossing);
                if y > clip {
                    pieces.push(std::mem::take(&mut piece));
                }
            }
        }
        if y <= clip {
            piece.push((x, y));
        }
    }
    if !piece.is_empty() {
        pieces.push(piece);
    }
    pieces
}

/// A log axis from the decade below `lo` to the one above `hi`, a little
/// wider so that both decades get a label.
fn decades((lo, hi): (f64, f64)) -> (f64, f64) {
    let bottom = lo.log10().floor();
    let top = hi.log10().ceil().max(bottom + 1.0);
    (10f64.powf(bottom) * 0.8, 10f64.powf(top) * 1.25)
}

/// Axis numbers with as many decimals as their size needs.
fn number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else if a >= 0.01 {
        format!("{v:.3}")
    } else {
        format!("{v:.1e}")
    }
}

fn text_err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// The panel on the right: a swatch and the label of each configuration,
/// then the chart's notes and `cut`, the note on values cut at the top, if
/// any. Entries are packed closer, in a smaller font, when there are too
/// many for the panel's height at the usual spacing.
fn legend(area: &Area, chart: &Chart, cut: Option<&str>) -> DrawResult {
    let left = Pos::new(HPos::Left, VPos::Center);
    let notes = chart.notes.len() + cut.iter().len();
    let room = SIZE.1 as i32 - 60 - 18 * notes as i32 - 10;
    let entries = chart.configurations.len().max(1) as i32;
    let step = (room / entries).clamp(12, 24);
    let size = (step - 8).clamp(10, 14);
    let style = TextStyle::from((FONT, size).into_font()).pos(left);
    let half = (step / 2 - 2).clamp(4, 7);
    let mut y = 60;
    for &configuration in chart.configurations {
        let c = chart.colour(configuration);
        area.draw(&Rectangle::new([(6, y - half), (26, y + half)], c.filled()))
            .map_err(text_err)?;
        area.draw(&Text::new(
            chart.label(configuration),
            (32, y),
            style.clone(),
        ))
        .map_err(text_err)?;
        y += step;
    }
    let note = TextStyle::from((FONT, 12).into_font())
        .color(&RGBColor(80, 80, 80))
        .pos(left);
    for line in chart.notes.iter().map(String::as_str).chain(cut) {
        y += 18;
        area.draw(&Text::new(line, (6, y), note.clone()))
            .map_err(text_err)?;
    }
    Ok(())
}

/// Clears `root` and splits it into the plot and `chart`'s legend panel.
fn split<'b>(root: &Area<'b>, chart: &Chart) -> Result<(Area<'b>, Area<'b>), String> {
    root.fill(&WHITE).map_err(text_err)?;
    Ok(root.split_horizontally(SIZE.0 - chart.legend_width()))
}

/// The x range, how many labels at most and how to write them.
type XAxis<'a> = (std::ops::Range<f64>, usize, &'a dyn Fn(&f64) -> String);

/// The chart's coordinates on the plot area, with its title and axes: at
/// most `x_labels` labels on x, written by `x_label`.
fn frame<'p, 'b, Y>(
    plot: &'p Area<'b>,
    chart: &Chart,
    (x_range, x_labels, x_label): XAxis,
    y_range: Y,
) -> Result<ChartContext<'p, SVGBackend<'b>, Cartesian2d<RangedCoordf64, Y::CoordDescType>>, String>
where
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let mut context = ChartBuilder::on(plot)
        .caption(&chart.title, (FONT, 18))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(x_range, y_range)
        .map_err(text_err)?;
    context
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(TRANSPARENT)
        .x_labels(x_labels)
        .x_label_formatter(x_label)
        .y_label_formatter(&|v| number(*v))
        .x_desc(chart.x_desc)
        .y_desc(chart.y_desc)
        .axis_desc_style((FONT, 14))
        .draw()
        .map_err(text_err)?;
    Ok(context)
}

/// Grouped bars: one group per resolution, one bar per configuration, a whisker
/// over the repeats' range. `axis` is the y range, the bars' base (its
/// bottom) and the value above which bars are cut, with their value
/// written over them.
fn bars<Y>(
    root: &Area,
    chart: &Chart,
    rows: &[&Row],
    resolutions: &[(u32, u32)],
    (y_range, base, clip): (Y, f64, f64),
) -> DrawResult
where
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let n = resolutions.len();
    let (area, side) = split(root, chart)?;
    let label = |x: &f64| {
        let i = x.round();
        match resolutions.get(i as usize) {
            Some((w, h)) if (x - i).abs() < 1e-6 && i >= 0.0 => format!("{w}x{h}"),
            _ => String::new(),
        }
    };
    let mut plot = frame(&area, chart, (-0.5..n as f64 - 0.5, n, &label), y_range)?;
    let width = 0.8 / chart.configurations.len().max(1) as f64;
    let mut cut = false;
    for (j, &configuration) in chart.configurations.iter().enumerate() {
        let c = chart.colour(configuration);
        let placed: Vec<(f64, (f64, f64, f64))> = resolutions
            .iter()
            .enumerate()
            .filter_map(|(i, &(w, h))| {
                let row = rows.iter().find(|r| {
                    r.configuration() == configuration && r.width == w && r.height == h
                })?;
                let value = (chart.value)(row, row.measured()?)?;
                Some((i as f64 - 0.4 + j as f64 * width, value))
            })
            .collect();
        plot.draw_series(placed.iter().map(|&(x, (v, _, _))| {
            Rectangle::new([(x, base), (x + width * 0.9, v.min(clip))], c.filled())
        }))
        .map_err(text_err)?;
        plot.draw_series(
            placed
                .iter()
                .filter(|(_, (v, lo, hi))| hi > lo && *v <= clip)
                .map(|&(x, (_, lo, hi))| {
                    let xc = x + width * 0.45;
                    PathElement::new(vec![(xc, lo), (xc, hi.min(clip))], BLACK)
                }),
        )
        .map_err(text_err)?;
        let above =
            TextStyle::from((FONT, 11).into_font()).pos(Pos::new(HPos::Center, VPos::Bottom));
        plot.draw_series(
            placed
                .iter()
                .filter(|(_, (v, _, _))| *v > clip)
                .map(|&(x, (v, _, _))| {
                    Text::new(number(v), (x + width * 0.45, clip), above.clone())
                }),
        )
        .map_err(text_err)?;
        cut |= placed.iter().any(|(_, (v, _, _))| *v > clip);
    }
    legend(
        &side,
        chart,
        cut.then_some("bars past the top: cut, value written"),
    )
}

/// One line per configuration against the number of primary rays, a dot
/// at each point, cut above `clip`.
fn lines<Y>(root: &Area, chart: &Chart, rows: &[&Row], y_range: Y, clip: f64) -> DrawResult
where
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let millions = |r: &Row| r.primary_rays as f64 / 1e6;
    let x_max = rows.iter().map(|r| millions(r)).fold(0.0, f64::max);
    let (area, side) = split(root, chart)?;
    let x_range = 0.0..x_max.max(1e-6) * 1.05;
    let mut plot = frame(&area, chart, (x_range, 10, &|v| number(*v)), y_range)?;
    let mut cut = false;
    for &configuration in chart.configurations {
        let mut points: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.configuration() == configuration)
            .filter_map(|r| Some((millions(r), (chart.value)(r, r.measured()?)?.0)))
            .collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let c = chart.colour(configuration);
        for piece in clip_line(&points, clip) {
            plot.draw_series(LineSeries::new(piece, c.stroke_width(2)))
                .map_err(text_err)?;
        }
        plot.draw_series(
            points
                .iter()
                .filter(|p| p.1 <= clip)
                .map(|&p| Circle::new(p, 3, c.stroke_width(2))),
        )
        .map_err(text_err)?;
        cut |= points.iter().any(|p| p.1 > clip);
    }
    legend(&side, chart, cut.then_some("lines past the top: cut"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stages_shade_their_methods_colour_apart() {
        for method in MethodName::all() {
            assert_eq!(colour(method, 0), method_colour(method));
            let colours: Vec<RGBColor> = (0..ShadowKind::all().len())
                .map(|stage| colour(method, stage))
                .collect();
            for (i, a) in colours.iter().enumerate() {
                for b in &colours[i + 1..] {
                    assert_ne!(a, b, "{method}: stage {i} and a later one");
                }
            }
        }
    }

    #[test]
    fn slugs_are_file_names() {
        assert_eq!(slug("paper-random"), "paper-random");
        assert_eq!(slug("paper-random:7"), "paper-random-7");
        assert_eq!(slug("./scenes/teapot-6.nff"), "scenes-teapot-6");
    }

    #[test]
    fn lines_are_cut_where_they_cross_the_top() {
        let points = [(0.0, 1.0), (1.0, 3.0), (2.0, 3.0), (3.0, 1.0)];
        assert_eq!(
            clip_line(&points, 2.0),
            vec![vec![(0.0, 1.0), (0.5, 2.0)], vec![(2.5, 2.0), (3.0, 1.0)]]
        );
        assert_eq!(clip_line(&points, 5.0), vec![points.to_vec()]);
        assert!(clip_line(&points[1..3], 2.0).is_empty());
    }

    #[test]
    fn log_axes_span_whole_decades() {
        let (lo, hi) = decades((0.24, 400.0));
        assert!(lo < 0.1 && lo > 0.05, "{lo}");
        assert!(hi > 1000.0 && hi < 2000.0, "{hi}");
    }
}
