//! Point in polygon by bands of edges: the even–odd crossing test over only
//! the edges that can cross, so that a many-vertex polygon (SPD's gears
//! have 144) is tested in about as many steps as a horizontal line crosses
//! its outline, not in as many as it has edges. This is the "bins of edges"
//! acceleration of the crossing test (Haines, "Point in Polygon
//! Strategies", Graphics Gems IV, 1994, the grid and trapezoid methods).
//!
//! The polygon's `v` range is cut into equal bands; each band lists the
//! edges whose closed `v` range meets it. An edge crosses the horizontal
//! line through the point only if exactly one endpoint lies above it
//! ([`crosses`]): an edge whose closed range misses the point's `v` has both
//! endpoints on one side and crosses nothing, whatever the arithmetic. The
//! band of a point is a monotone function of `v` (a subtraction, a product
//! and a truncation, each monotone in floating point), so every edge whose
//! range holds the point's `v` is listed in the point's band.
//!
//! Invariant: [`EdgeBands::contains`] is exactly (bit for bit the same
//! decision) the crossing test over all edges, [`crosses_all`]: the same
//! predicate on the same edges that can change the parity. Memory: at most
//! [`REFERENCES_PER_EDGE`] edge references per edge (fewer bands when
//! long edges would need more).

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
/// `points`, edge by edge.
#[inline]
pub fn crosses_all(points: &[(f64, f64)], pu: f64, pv: f64) -> bool {
    let mut inside = false;
    let mut prev = points[points.len() - 1];
    for &cur in points {
        inside ^= crosses(prev, cur, pu, pv);
        prev = cur;
    }
    inside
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
    }
}
