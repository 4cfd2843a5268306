//! Point in polygon by bands of edges and classified cells: the even–odd
//! crossing test over only the edges that can cross, and none at all where
//! the point's cell lies wholly inside or outside, so that a many-vertex
//! polygon (SPD's gears have 144) is tested in a look-up or in about as
//! many steps as a horizontal line crosses its outline, not in as many as
//! it has edges. These are the "bins of edges" and grid accelerations of
//! the crossing test (Haines, "Point in Polygon Strategies", Graphics Gems
//! IV, 1994).
//!
//! *Bands*: the polygon's `v` range is cut into equal bands; each band
//! lists the edges whose closed `v` range meets it. An edge crosses the
//! horizontal line through the point only if exactly one endpoint lies
//! above it ([`crosses`]): an edge whose closed range misses the point's
//! `v` has both endpoints on one side and crosses nothing, whatever the
//! arithmetic. The band of a point is a monotone function of `v` (a
//! subtraction, a product and a truncation, each monotone in floating
//! point), so every edge whose range holds the point's `v` is listed in
//! the point's band.
//!
//! *Cells*: a grid over the outline's box, grown by a margin `m` of
//! [`CELL_MARGIN`] times the largest coordinate `C`; a cell no edge comes
//! within `m` of is classified by the crossing test at its centre (a row's
//! run of such cells all at once, by its first: no edge separates them). A point
//! in such a cell (or off the grid) lies at least `m` minus the rounding of
//! its cell's index (`~eps C`) from every edge, so each edge's computed
//! abscissa at the point's `v` (rounded by at most `4 eps C`: three
//! correctly rounded operations on differences, one sum) falls on the same
//! side of the point as the exact one: the test computes the exact parity,
//! which is the same for every point of the cell (a convex region the
//! outline does not meet), the centre's. Off the grid the parity is even
//! (right of every edge, or left of an even number: a closed outline
//! crosses a line an even number of times).
//!
//! Invariant: [`EdgeBands::contains`] is exactly (bit for bit the same
//! decision) the crossing test over all edges, [`crosses_all`]. Memory: at
//! most [`REFERENCES_PER_EDGE`] edge references per edge (fewer bands when
//! long edges would need more) and [`CELLS_PER_VERTEX`] bytes of cells per
//! vertex.

/// Polygons with fewer vertices are tested edge by edge.
pub const MIN_VERTICES: usize = 16;

/// Most edge references per edge, over all bands.
pub const REFERENCES_PER_EDGE: usize = 4;

/// Most bands of one polygon.
const MAX_BANDS: usize = 1 << 16;

/// Whether the edge from `prev` to `cur` crosses the ray from `(pu, pv)`
/// towards `+u`: one endpoint strictly above `pv`, the other not, and `pu`
/// strictly left of the edge's abscissa at `pv` as computed in `f64`. A
/// point exactly on an edge or a vertex is inside or not by this rule.
#[inline]
pub fn crosses(prev: (f64, f64), cur: (f64, f64), pu: f64, pv: f64) -> bool {
    (cur.1 > pv) != (prev.1 > pv) && pu < (prev.0 - cur.0) * (pv - cur.1) / (prev.1 - cur.1) + cur.0
}

/// The even–odd crossing test of `(pu, pv)` against the closed outline
/// `points`, edge by edge ([`crosses_each_edge`]; a triangle's three edges
/// unrolled, the same crossings).
#[inline]
pub fn crosses_all(points: &[(f64, f64)], pu: f64, pv: f64) -> bool {
    if let &[a, b, c] = points {
        return crosses(c, a, pu, pv) ^ crosses(a, b, pu, pv) ^ crosses(b, c, pu, pv);
    }
    crosses_each_edge(points, pu, pv)
}

/// The even–odd crossing test, edge by edge in a loop.
#[inline]
fn crosses_each_edge(points: &[(f64, f64)], pu: f64, pv: f64) -> bool {
    let mut inside = false;
    let mut prev = points[points.len() - 1];
    for &cur in points {
        inside ^= crosses(prev, cur, pu, pv);
        prev = cur;
    }
    inside
}

/// `(b - a) x (c - a)`: positive when `a`, `b`, `c` turn
/// counter-clockwise (twice the signed area of their triangle).
#[inline]
pub fn orient(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> f64 {
    (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
}

/// The largest magnitude of any coordinate of `points` (the scale of their
/// rounding).
pub fn largest_coordinate(points: &[(f64, f64)]) -> f64 {
    points
        .iter()
        .fold(0.0f64, |m, p| m.max(p.0.abs()).max(p.1.abs()))
}

/// The bands of edges of one outline.
#[derive(Clone, Debug)]
pub struct EdgeBands {
    v_min: f64,
    v_max: f64,
    /// Bands per unit of `v`.
    scale: f64,
    bands: usize,
    /// Band `b` lists `edges[start[b]..start[b + 1]]`.
    start: Vec<u32>,
    /// Edge `i` runs from vertex `i - 1` (the last for `i = 0`) to `i`.
    edges: Vec<u32>,
    cells: CellClasses,
}

impl EdgeBands {
    /// The bands of `points`, an outline of at least [`MIN_VERTICES`]
    /// vertices spanning a `v` range; `None` otherwise.
    pub fn new(points: &[(f64, f64)]) -> Option<EdgeBands> {
        let n = points.len();
        if n < MIN_VERTICES || n > u32::MAX as usize {
            return None;
        }
        let v_min = points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let v_max = points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let range = v_max - v_min;
        if !(range.is_finite() && range > 0.0) {
            return None;
        }
        let edge_range = |i: usize| {
            let (a, b) = (points[(i + n - 1) % n].1, points[i].1);
            (a.min(b), a.max(b))
        };
        let budget = REFERENCES_PER_EDGE * n;
        let mut bands = n.min(MAX_BANDS);
        loop {
            let mut grid = EdgeBands {
                v_min,
                v_max,
                scale: bands as f64 / range,
                bands,
                start: Vec::new(),
                edges: Vec::new(),
                cells: CellClasses::default(),
            };
            let references: usize = (0..n)
                .map(|i| {
                    let (lo, hi) = edge_range(i);
                    grid.band(hi) - grid.band(lo) + 1
                })
                .sum();
            if references > budget && bands > 1 {
                bands /= 2;
                continue;
            }
            // Counting sort of the references by band.
            let mut count = vec![0u32; bands + 1];
            for i in 0..n {
                let (lo, hi) = edge_range(i);
                for b in grid.band(lo)..=grid.band(hi) {
                    count[b + 1] += 1;
                }
            }
            for b in 0..bands {
                count[b + 1] += count[b];
            }
            let mut next = count.clone();
            let mut edges = vec![0u32; references];
            for i in 0..n {
                let (lo, hi) = edge_range(i);
                for b in grid.band(lo)..=grid.band(hi) {
                    edges[next[b] as usize] = i as u32;
                    next[b] += 1;
                }
            }
            grid.start = count;
            grid.edges = edges;
            grid.cells = CellClasses::new(points, &grid);
            return Some(grid);
        }
    }

    /// The band of `v`, for `v` in `[v_min, v_max]`.
    #[inline]
    fn band(&self, v: f64) -> usize {
        (((v - self.v_min) * self.scale) as usize).min(self.bands - 1)
    }

    /// The even–odd crossing test of `(pu, pv)` against `points`, the
    /// outline these bands were made of: [`crosses_all`]'s answer.
    #[inline]
    pub fn contains(&self, points: &[(f64, f64)], pu: f64, pv: f64) -> bool {
        if let Some(inside) = self.cells.class_of(pu, pv) {
            return inside;
        }
        self.band_contains(points, pu, pv)
    }

    /// [`EdgeBands::contains`] by the point's band alone.
    #[inline]
    fn band_contains(&self, points: &[(f64, f64)], pu: f64, pv: f64) -> bool {
        // Outside the range (or NaN) every edge has both ends on one side.
        if !(pv >= self.v_min && pv <= self.v_max) {
            return false;
        }
        let b = self.band(pv);
        let n = points.len();
        let mut inside = false;
        for &i in &self.edges[self.start[b] as usize..self.start[b + 1] as usize] {
            let i = i as usize;
            let prev = points[if i == 0 { n - 1 } else { i - 1 }];
            inside ^= crosses(prev, points[i], pu, pv);
        }
        inside
    }

    /// Edge references over all bands.
    pub fn references(&self) -> usize {
        self.edges.len()
    }

    /// The share of the outline's box in cells known inside or outside.
    pub fn classified_share(&self) -> f64 {
        let known = self.cells.class.iter().filter(|&&c| c != CROSSED).count();
        known as f64 / self.cells.class.len().max(1) as f64
    }
}

/// Most cells per vertex of the outline.
pub const CELLS_PER_VERTEX: usize = 32;

/// Most cells of one outline.
const MAX_CELLS: usize = 1 << 20;

/// How far (relative to the largest coordinate) an edge must stay from a
/// cell for the cell to be classified: above 10^4 times the rounding of
/// [`crosses`] (`4 eps` of it) and of the cells' own arithmetic.
const CELL_MARGIN: f64 = 1e-11;

const CROSSED: u8 = 0;
const OUTSIDE: u8 = 1;
const INSIDE: u8 = 2;

/// A grid of cells over the outline's box (Haines' grid method), each
/// crossed by the outline (within [`CELL_MARGIN`]), or not and then wholly
/// inside or wholly outside: the crossing test's answer at the cell's centre.
#[derive(Clone, Debug, Default)]
struct CellClasses {
    u_min: f64,
    v_min: f64,
    /// Cells per unit of `u` and of `v`.
    u_scale: f64,
    v_scale: f64,
    columns: usize,
    rows: usize,
    /// Row by row, [`CROSSED`], [`OUTSIDE`] or [`INSIDE`].
    class: Vec<u8>,
}

impl CellClasses {
    fn new(points: &[(f64, f64)], bands: &EdgeBands) -> CellClasses {
        let n = points.len();
        let margin = 2.0 * CELL_MARGIN * largest_coordinate(points);
        // The outline's box grown by twice the margin: off it every point
        // is outside by the crossing test too.
        let grown = |values: &mut dyn Iterator<Item = f64>| {
            let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            });
            (lo - 2.0 * margin, hi + 2.0 * margin)
        };
        let (u_min, u_max) = grown(&mut points.iter().map(|p| p.0));
        let (v_min, v_max) = grown(&mut points.iter().map(|p| p.1));
        let (width, height) = (u_max - u_min, v_max - v_min);
        if !(width.is_finite() && width > 0.0 && height.is_finite() && height > 0.0) {
            return CellClasses::default();
        }
        let cells = (CELLS_PER_VERTEX * n).min(MAX_CELLS);
        let columns = ((cells as f64 * width / height).sqrt().round() as usize).clamp(1, cells);
        let rows = (cells / columns).max(1);
        let mut grid = CellClasses {
            u_min,
            v_min,
            u_scale: columns as f64 / width,
            v_scale: rows as f64 / height,
            columns,
            rows,
            class: vec![OUTSIDE; columns * rows],
        };
        let (cell_width, cell_height) = (width / columns as f64, height / rows as f64);
        // Every cell within the margin of an edge point is crossed: per row
        // of cells, the part of the edge in the row's (grown) `v` range.
        let mut prev = points[n - 1];
        for &cur in points {
            let (lo, hi) = if prev.1 <= cur.1 {
                (prev, cur)
            } else {
                (cur, prev)
            };
            for row in grid.row_of(lo.1 - margin)..=grid.row_of(hi.1 + margin) {
                let below = (v_min + row as f64 * cell_height - margin).max(lo.1);
                let above = (v_min + (row + 1) as f64 * cell_height + margin).min(hi.1);
                if below > above {
                    continue;
                }
                let (a, b) = if hi.1 == lo.1 {
                    (lo.0, hi.0)
                } else {
                    let u_at = |v: f64| lo.0 + (hi.0 - lo.0) * ((v - lo.1) / (hi.1 - lo.1));
                    (u_at(below), u_at(above))
                };
                let first = grid.column_of(a.min(b) - margin);
                let last = grid.column_of(a.max(b) + margin);
                grid.class[row * columns + first..=row * columns + last].fill(CROSSED);
            }
            prev = cur;
        }
        // A run of cells in a row that no edge crosses has one class: the
        // segment between two of their centres crosses no edge (an edge
        // crossing it would mark a cell of the run crossed), so it joins
        // points of one parity, which the crossing test computes exactly at
        // each centre. So the first cell of each run is tested for all.
        for row in 0..rows {
            let v = v_min + (row as f64 + 0.5) * cell_height;
            let mut run_class = None;
            for column in 0..columns {
                let cell = &mut grid.class[row * columns + column];
                if *cell == CROSSED {
                    run_class = None;
                    continue;
                }
                *cell = *run_class.get_or_insert_with(|| {
                    let u = u_min + (column as f64 + 0.5) * cell_width;
                    if bands.band_contains(points, u, v) {
                        INSIDE
                    } else {
                        OUTSIDE
                    }
                });
            }
        }
        grid
    }

    /// The cell column of `u`, clamped to the grid.
    fn column_of(&self, u: f64) -> usize {
        (((u - self.u_min) * self.u_scale) as usize).min(self.columns - 1)
    }

    /// The cell row of `v`, clamped to the grid.
    fn row_of(&self, v: f64) -> usize {
        (((v - self.v_min) * self.v_scale) as usize).min(self.rows - 1)
    }

    /// Inside or outside when the point's cell is not crossed, outside off
    /// the grid; `None` when the cell is crossed or the point is NaN (or
    /// there is no grid).
    #[inline]
    fn class_of(&self, pu: f64, pv: f64) -> Option<bool> {
        let column = (pu - self.u_min) * self.u_scale;
        let row = (pv - self.v_min) * self.v_scale;
        if !(column >= 0.0 && column < self.columns as f64 && row >= 0.0 && row < self.rows as f64)
        {
            return (self.columns > 0 && !column.is_nan() && !row.is_nan()).then_some(false);
        }
        match self.class[row as usize * self.columns + column as usize] {
            INSIDE => Some(true),
            OUTSIDE => Some(false),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::SplitMix64 as Rng;

    /// A star-shaped concave outline of `n` vertices: random radii around
    /// the centre, so that spikes and notches alternate at random.
    fn star(rng: &mut Rng, n: usize) -> Vec<(f64, f64)> {
        (0..n)
            .map(|i| {
                let a = i as f64 / n as f64 * std::f64::consts::TAU;
                let r = 0.2 + rng.unit();
                (r * a.cos(), r * a.sin())
            })
            .collect()
    }

    fn check(points: &[(f64, f64)], queries: &[(f64, f64)], what: &str) {
        let bands = EdgeBands::new(points);
        if points.len() >= MIN_VERTICES {
            assert!(bands.is_some(), "{what}: bands");
        }
        let Some(bands) = bands else { return };
        assert!(bands.references() <= REFERENCES_PER_EDGE * points.len());
        // Each classified cell holds the crossing test's answer at its own
        // centre (classes are copied along runs of cells no edge crosses).
        let cells = &bands.cells;
        let (cell_width, cell_height) = (1.0 / cells.u_scale, 1.0 / cells.v_scale);
        for (i, &class) in cells.class.iter().enumerate() {
            let (row, column) = (i / cells.columns, i % cells.columns);
            let u = cells.u_min + (column as f64 + 0.5) * cell_width;
            let v = cells.v_min + (row as f64 + 0.5) * cell_height;
            if class != CROSSED {
                let inside = bands.band_contains(points, u, v);
                assert_eq!(class == INSIDE, inside, "{what}: cell {column},{row}");
            }
        }
        for &(u, v) in queries {
            assert_eq!(
                bands.contains(points, u, v),
                crosses_all(points, u, v),
                "{what}: point {u},{v}"
            );
        }
    }

    /// Queries at random, on every vertex, on edge midpoints, and on every
    /// vertex's `v` (the bands' hardest lines).
    fn queries(rng: &mut Rng, points: &[(f64, f64)], random: usize) -> Vec<(f64, f64)> {
        let mut q: Vec<(f64, f64)> = (0..random)
            .map(|_| (rng.unit() * 3.0 - 1.5, rng.unit() * 3.0 - 1.5))
            .collect();
        let n = points.len();
        for i in 0..n {
            let (a, b) = (points[i], points[(i + 1) % n]);
            q.push(a);
            q.push(((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0));
            q.push((rng.unit() * 3.0 - 1.5, a.1));
            q.push((a.0, f64::from_bits(a.1.to_bits() + 1)));
            // About the cells' margin from the edge, either side (at some
            // 256 edges of a long outline).
            if i % (n / 256).max(1) != 0 {
                continue;
            }
            let largest = largest_coordinate(points);
            for k in [-16.0, -4.0, -2.0, -1.0, -0.5, 0.5, 1.0, 2.0, 4.0, 16.0] {
                let d = k * CELL_MARGIN * largest;
                let mid = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0);
                q.extend([(mid.0 + d, mid.1), (mid.0, mid.1 + d), (a.0 + d, a.1 - d)]);
            }
        }
        q.extend([
            (0.0, f64::NAN),
            (f64::NAN, 0.0),
            (0.0, f64::INFINITY),
            (f64::NEG_INFINITY, 0.0),
        ]);
        q
    }

    #[test]
    fn bands_answer_as_the_crossing_test_on_random_concave_polygons() {
        let mut rng = Rng(17);
        for n in [3, 4, 15, 16, 17, 50, 144, 1000, 10_000] {
            for _ in 0..3 {
                let points = star(&mut rng, n);
                let q = queries(&mut rng, &points, 2000);
                check(&points, &q, &format!("star of {n}"));
            }
        }
    }

    #[test]
    fn the_unrolled_triangle_test_answers_as_the_edge_loop() {
        let mut rng = Rng(23);
        let mut triangles: Vec<Vec<(f64, f64)>> = (0..200)
            .map(|_| {
                (0..3)
                    .map(|_| (rng.unit() * 2.0 - 1.0, rng.unit() * 2.0 - 1.0))
                    .collect()
            })
            .collect();
        // Degenerate ones: collinear, a repeated vertex, a point, edges
        // along u and v.
        triangles.extend([
            vec![(0.0, 0.0), (0.5, 0.5), (1.0, 1.0)],
            vec![(0.0, 0.0), (0.0, 0.0), (1.0, 0.5)],
            vec![(0.3, 0.3); 3],
            vec![(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)],
        ]);
        for t in &triangles {
            for (u, v) in queries(&mut rng, t, 200) {
                assert_eq!(
                    crosses_all(t, u, v),
                    crosses_each_edge(t, u, v),
                    "{t:?} at ({u:e}, {v:e})"
                );
            }
        }
    }

    #[test]
    fn bands_answer_as_the_crossing_test_on_degenerate_outlines() {
        let mut rng = Rng(5);
        // Collinear runs along u and v, repeated vertices, horizontal edges
        // on band boundaries, a comb of long vertical teeth (many bands per
        // edge: the budget halves the bands).
        let mut square_runs = Vec::new();
        for i in 0..10 {
            square_runs.push((i as f64 / 10.0, 0.0));
        }
        for i in 0..10 {
            square_runs.push((1.0, i as f64 / 10.0));
            square_runs.push((1.0, i as f64 / 10.0));
        }
        for i in 0..10 {
            square_runs.push((1.0 - i as f64 / 10.0, 1.0));
        }
        for i in 0..10 {
            square_runs.push((0.0, 1.0 - i as f64 / 10.0));
        }
        let q = queries(&mut rng, &square_runs, 2000);
        check(&square_runs, &q, "square of collinear runs");
        let mut comb = vec![(0.0, 0.0)];
        for i in 0..200 {
            let x = i as f64 / 200.0;
            comb.extend([
                (x, 1.0),
                (x + 0.0025, 1.0),
                (x + 0.0025, 0.01),
                (x + 0.005, 0.01),
            ]);
        }
        comb.push((1.0, 0.0));
        let q = queries(&mut rng, &comb, 2000);
        check(&comb, &q, "comb");
        let steps: Vec<(f64, f64)> = (0..64)
            .flat_map(|i| {
                let v = i as f64 / 64.0;
                [(v, v), (v + 1.0 / 64.0, v)]
            })
            .chain([(1.0, 1.0), (0.0, 1.0)])
            .collect();
        let q = queries(&mut rng, &steps, 2000);
        check(&steps, &q, "staircase");
        // Far from the origin (the margin grows with the coordinates) and
        // thin (one row or one column of cells).
        let far: Vec<(f64, f64)> = star(&mut rng, 144)
            .into_iter()
            .map(|(u, v)| (u + 1e6, v - 3e5))
            .collect();
        let mut q = queries(&mut rng, &far, 0);
        q.extend((0..2000).map(|_| (1e6 + rng.unit() * 3.0 - 1.5, -3e5 + rng.unit() * 3.0 - 1.5)));
        check(&far, &q, "star far from the origin");
        for (su, sv) in [(1.0, 1e-9), (1e-9, 1.0)] {
            let thin: Vec<(f64, f64)> = star(&mut rng, 64)
                .into_iter()
                .map(|(u, v)| (u * su, v * sv))
                .collect();
            let mut q = queries(&mut rng, &thin, 0);
            q.extend(
                (0..2000).map(|_| ((rng.unit() * 3.0 - 1.5) * su, (rng.unit() * 3.0 - 1.5) * sv)),
            );
            check(&thin, &q, "thin star");
        }
    }
}
