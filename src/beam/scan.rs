//! Scan-line enumeration of the samples inside a beam's section
//! (the paper's "finding the rays in a beam"; `beam-design.md`).
//!
//! For each lattice row whose samples can lie in the polygon, the polygon
//! cuts one `x` interval; the lattice columns inside it are the candidates,
//! and each candidate's exact screen point is then tested against the polygon
//! grown by `eps`. For the regular pattern a row's samples share one `y`; for
//! the jittered pattern a row is a band of cells, and the interval is taken
//! over the whole band. Candidates well inside a regular row's cut skip the
//! per-point test. Invariant: exactly the tile's samples whose screen
//! point lies in the grown polygon are reported, each once, row by row.

use super::convex::{ConvexPolygon, Point};
use crate::render::sampling::{SampleGrid, Tile};

/// Calls `visit(a, b, point)` for every sample of `tile` inside `polygon`
/// grown by `eps`.
pub fn for_each_sample(
    grid: &SampleGrid,
    tile: &Tile,
    polygon: &ConvexPolygon,
    eps: f64,
    mut visit: impl FnMut(u32, u32, Point),
) {
    if polygon.is_empty() || tile.is_empty() {
        return;
    }
    let camera = &grid.camera;
    let k = grid.k as f64;
    let (half_w, half_h, pitch) = (
        camera.width as f64 / 2.0,
        camera.height as f64 / 2.0,
        camera.pitch,
    );
    // Lattice coordinate (in cells, from the top-left) of screen coordinates.
    let column_of = |x: f64| (x / pitch + half_w) * k;
    let row_of = |y: f64| (half_h - y / pitch) * k;
    let jittered = grid.jitter_seed.is_some();
    // A cell's sample is at cell + offset, offset in [0, 1) (0.5 when regular).
    let (lo_offset, hi_offset) = if jittered { (0.0, 1.0) } else { (0.5, 0.5) };
    let clamp = |v: f64, lo: u32, hi: u32| v.max(lo as f64).min(hi as f64) as u32;

    let (y_min, y_max) = polygon.y_range();
    let first_row = clamp(
        (row_of(y_max + eps) - hi_offset).floor() - 1.0,
        tile.b0,
        tile.b1 - 1,
    );
    let last_row = clamp(
        (row_of(y_min - eps) - lo_offset).ceil() + 1.0,
        tile.b0,
        tile.b1 - 1,
    );
    for b in first_row..=last_row {
        let (band_lo, band_hi) = if jittered {
            let top = camera.lattice_point(0.0, b as f64, grid.k).1;
            let bottom = camera.lattice_point(0.0, b as f64 + 1.0, grid.k).1;
            (bottom, top)
        } else {
            let y = grid.screen_point(tile.a0, b).1;
            (y, y)
        };
        let Some((x_lo, x_hi)) = polygon.x_range_in_band(band_lo - eps, band_hi + eps) else {
            continue;
        };
        let first = clamp(
            (column_of(x_lo - eps) - hi_offset).floor() - 1.0,
            tile.a0,
            tile.a1 - 1,
        );
        let last = clamp(
            (column_of(x_hi + eps) - lo_offset).ceil() + 1.0,
            tile.a0,
            tile.a1 - 1,
        );
        // On a regular row the polygon's own cut at the row's y holds its
        // points for sure (shrunk by half the tolerance for rounding); only
        // the candidates near its ends need the full test.
        let sure = if jittered {
            None
        } else {
            polygon
                .x_range_in_band(band_lo, band_hi)
                .map(|(lo, hi)| (lo + eps / 2.0, hi - eps / 2.0))
        };
        for a in first..=last {
            let point = grid.screen_point(a, b);
            let surely_inside = sure.is_some_and(|(lo, hi)| lo < point.0 && point.0 < hi);
            if surely_inside || polygon.contains_widened(point, eps) {
                visit(a, b, point);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use crate::scene::{Camera, View};

    fn grid(spp: u32, jitter: Option<u64>) -> SampleGrid {
        let view = View {
            from: Vec3::ZERO,
            at: Vec3::new(0.0, 1.0, 0.0),
            up: Vec3::new(0.0, 0.0, 1.0),
            angle_degrees: 50.0,
            hither: 1.0,
            width: 23,
            height: 17,
        };
        SampleGrid::new(Camera::from_view(&view).unwrap(), spp, jitter)
    }

    fn check(grid: &SampleGrid, polygon: &ConvexPolygon) {
        let eps = 1e-9;
        let tile = Tile {
            a0: 0,
            b0: 0,
            a1: grid.lattice_width(),
            b1: grid.lattice_height(),
        };
        let mut found = vec![0u32; tile.len()];
        for_each_sample(grid, &tile, polygon, eps, |a, b, p| {
            assert_eq!(p, grid.screen_point(a, b));
            found[tile.slot(a, b)] += 1;
        });
        for (a, b) in tile.cells() {
            let inside = polygon.contains_widened(grid.screen_point(a, b), eps);
            assert_eq!(
                found[tile.slot(a, b)],
                inside as u32,
                "sample ({a}, {b}) inside={inside}"
            );
        }
    }

    #[test]
    fn every_lattice_point_inside_found_exactly_once() {
        let polygons = [
            ConvexPolygon::from_vertices(vec![
                (-0.3, -0.2),
                (0.25, -0.31),
                (0.4, 0.1),
                (0.0, 0.35),
                (-0.35, 0.1),
            ]),
            ConvexPolygon::from_vertices(vec![(-0.01, -0.5), (0.01, -0.5), (0.012, 0.5)]),
            ConvexPolygon::rectangle(-1.0, -1.0, 1.0, 1.0),
            // Exactly through sample rows and columns: regular 1 spp samples
            // sit at multiples of the pitch from the centre.
            ConvexPolygon::rectangle(
                0.0,
                0.0,
                grid(1, None).camera.pitch * 3.0,
                grid(1, None).camera.pitch * 2.0,
            ),
        ];
        for spp in [1, 4, 16] {
            for jitter in [None, Some(3)] {
                let g = grid(spp, jitter);
                for p in &polygons {
                    check(&g, p);
                }
            }
        }
    }

    #[test]
    fn a_sub_tile_only_reports_its_own_samples() {
        let g = grid(4, None);
        let tile = Tile {
            a0: 10,
            b0: 6,
            a1: 20,
            b1: 14,
        };
        let mut count = 0;
        for_each_sample(
            &g,
            &tile,
            &ConvexPolygon::rectangle(-5.0, -5.0, 5.0, 5.0),
            1e-9,
            |a, b, _| {
                assert!((tile.a0..tile.a1).contains(&a) && (tile.b0..tile.b1).contains(&b));
                count += 1;
            },
        );
        assert_eq!(count, tile.len());
    }
}
