//! Convex polygons in screen space and their clipping by half-planes
//! (Sutherland & Hodgman 1974, one clip edge at a time).
//!
//! A beam's section is a convex polygon, counter-clockwise in screen
//! coordinates (`x` right, `y` up). Clipping by a half-plane keeps it convex
//! and counter-clockwise; clipping convex by convex is clipping by each of
//! the clipper's half-planes in turn.
//!
//! Every edge remembers the line it lies on, the half-plane it came from
//! (a side of the tile or a face footprint's plane, computed straight from
//! the geometry). Membership is tested against those lines, never against
//! differences of clipped vertices, whose direction is noise for a tiny edge.
//! Membership is *conservative*: [`ConvexPolygon::contains_widened`] accepts
//! points within a distance `eps` outside the polygon, so a sample that
//! rounding puts on the wrong side of a shared edge is found by both beams,
//! never by neither (`docs/design/beam-tracer.md`, "Exactness").
//!
//! Polygons live inline (no allocation in the beam loop), with room for
//! [`MAX_VERTICES`]; a clip that would exceed it first replaces the polygon
//! by its bounding rectangle. A larger section is always safe: it only makes
//! a beam carry extra samples, which the exact per-ray acceptance rejects.

use crate::geometry::edge_bands::orient;

/// A screen point `(x, y)`.
pub type Point = (f64, f64);

/// Vertex capacity of a [`ConvexPolygon`].
pub const MAX_VERTICES: usize = 10;

/// The half-plane `c + nx * x + ny * y >= 0`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HalfPlane {
    pub c: f64,
    pub nx: f64,
    pub ny: f64,
}

impl HalfPlane {
    #[inline]
    pub fn value(&self, p: Point) -> f64 {
        self.c + self.nx * p.0 + self.ny * p.1
    }

    /// The same half-plane scaled so that `value` is a signed distance (left
    /// unchanged when the boundary is not a line: `nx = ny = 0`).
    pub fn normalized(self) -> HalfPlane {
        let norm = (self.nx * self.nx + self.ny * self.ny).sqrt();
        if norm > 0.0 {
            HalfPlane {
                c: self.c / norm,
                nx: self.nx / norm,
                ny: self.ny / norm,
            }
        } else {
            self
        }
    }
}

/// Where a polygon lies relative to a half-plane.
enum Side {
    Inside,
    Outside,
    Straddling,
}

#[inline]
fn inside(value: f64, strict: bool) -> bool {
    if strict {
        value > 0.0
    } else {
        value >= 0.0
    }
}

/// A convex polygon, counter-clockwise; `edges()[i]` is the normalised
/// half-plane whose boundary carries the edge from vertex `i` to vertex
/// `i + 1`. Fewer than three vertices means empty.
#[derive(Clone, Copy)]
pub struct ConvexPolygon {
    len: usize,
    /// Bounding box of the vertices, for quick half-plane classification.
    lo: Point,
    hi: Point,
    vertices: [Point; MAX_VERTICES],
    edges: [HalfPlane; MAX_VERTICES],
}

impl Default for ConvexPolygon {
    fn default() -> ConvexPolygon {
        ConvexPolygon {
            len: 0,
            lo: (f64::INFINITY, f64::INFINITY),
            hi: (f64::NEG_INFINITY, f64::NEG_INFINITY),
            vertices: [(0.0, 0.0); MAX_VERTICES],
            edges: [HalfPlane::default(); MAX_VERTICES],
        }
    }
}

impl PartialEq for ConvexPolygon {
    fn eq(&self, other: &ConvexPolygon) -> bool {
        self.vertices() == other.vertices() && self.edges() == other.edges()
    }
}

impl std::fmt::Debug for ConvexPolygon {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.debug_list().entries(self.vertices()).finish()
    }
}

impl ConvexPolygon {
    /// The axis-aligned rectangle `[x0, x1] x [y0, y1]`.
    pub fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> ConvexPolygon {
        let mut p = ConvexPolygon::default();
        let side = |c, nx, ny| HalfPlane { c, nx, ny };
        p.push((x0, y0), side(-y0, 0.0, 1.0));
        p.push((x1, y0), side(x1, -1.0, 0.0));
        p.push((x1, y1), side(y1, 0.0, -1.0));
        p.push((x0, y1), side(-x0, 1.0, 0.0));
        p
    }

    /// The polygon with these counter-clockwise vertices (at most
    /// [`MAX_VERTICES`]), its edge lines taken from the vertices.
    pub fn from_vertices(vertices: Vec<Point>) -> ConvexPolygon {
        let n = vertices.len().min(MAX_VERTICES);
        let mut p = ConvexPolygon::default();
        for i in 0..n {
            let (a, b) = (vertices[i], vertices[(i + 1) % n]);
            let (nx, ny) = (a.1 - b.1, b.0 - a.0);
            p.push(
                a,
                HalfPlane {
                    c: -(nx * a.0 + ny * a.1),
                    nx,
                    ny,
                }
                .normalized(),
            );
        }
        p
    }

    pub fn vertices(&self) -> &[Point] {
        &self.vertices[..self.len]
    }

    pub fn edges(&self) -> &[HalfPlane] {
        &self.edges[..self.len]
    }

    #[inline]
    fn push(&mut self, vertex: Point, edge: HalfPlane) {
        self.lo = (self.lo.0.min(vertex.0), self.lo.1.min(vertex.1));
        self.hi = (self.hi.0.max(vertex.0), self.hi.1.max(vertex.1));
        self.vertices[self.len] = vertex;
        self.edges[self.len] = edge;
        self.len += 1;
    }

    /// `(min, max)` corners of the bounding box of the vertices.
    pub fn bounds(&self) -> (Point, Point) {
        (self.lo, self.hi)
    }

    pub fn is_empty(&self) -> bool {
        self.len < 3
    }

    /// Signed area (positive for counter-clockwise).
    pub fn area(&self) -> f64 {
        let v = self.vertices();
        (0..v.len())
            .map(|i| {
                let (a, b) = (v[i], v[(i + 1) % v.len()]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum::<f64>()
            / 2.0
    }

    /// The bounding rectangle: a superset with four vertices.
    fn bounding_rectangle(&self) -> ConvexPolygon {
        let (lo, hi) = self.vertices().iter().fold(
            (
                (f64::INFINITY, f64::INFINITY),
                (f64::NEG_INFINITY, f64::NEG_INFINITY),
            ),
            |(lo, hi), p| {
                (
                    (lo.0.min(p.0), lo.1.min(p.1)),
                    (hi.0.max(p.0), hi.1.max(p.1)),
                )
            },
        );
        ConvexPolygon::rectangle(lo.0, lo.1, hi.0, hi.1)
    }

    /// The part of the polygon in `h` (Sutherland–Hodgman against one edge).
    pub fn clip(&self, h: &HalfPlane) -> ConvexPolygon {
        self.clip_sequence(std::iter::once(*h), false)
    }

    /// The part of the polygon inside every half-plane of `planes`.
    pub fn clip_all(&self, planes: &[HalfPlane]) -> ConvexPolygon {
        self.clip_sequence(planes.iter().copied(), false)
    }

    /// The part of the polygon inside every half-plane of `planes`, the first
    /// taken strictly when `strict_first` (`value > 0`: a polygon lying on
    /// its boundary line comes out empty). Planes that keep or drop the whole
    /// polygon cost no copy.
    pub fn clip_sequence(
        &self,
        planes: impl IntoIterator<Item = HalfPlane>,
        strict_first: bool,
    ) -> ConvexPolygon {
        let mut clipped: Option<ConvexPolygon> = None;
        for (i, h) in planes.into_iter().enumerate() {
            let strict = strict_first && i == 0;
            let current = clipped.as_ref().unwrap_or(self);
            match current.side_of(&h, strict) {
                Side::Inside => {}
                Side::Outside => return ConvexPolygon::default(),
                Side::Straddling => clipped = Some(current.clip_straddling(&h, strict)),
            }
        }
        clipped.unwrap_or(*self)
    }

    fn side_of(&self, h: &HalfPlane, strict: bool) -> Side {
        if self.len < 3 {
            return Side::Outside;
        }
        // The extreme values over the bounding box decide most cases at once.
        let (x0, x1) = (h.nx * self.lo.0, h.nx * self.hi.0);
        let (y0, y1) = (h.ny * self.lo.1, h.ny * self.hi.1);
        if inside(h.c + x0.min(x1) + y0.min(y1), strict) {
            return Side::Inside;
        }
        if !inside(h.c + x0.max(x1) + y0.max(y1), strict) {
            return Side::Outside;
        }
        let (mut any_in, mut all_in) = (false, true);
        for &p in self.vertices() {
            let inside = inside(h.value(p), strict);
            any_in |= inside;
            all_in &= inside;
        }
        match (any_in, all_in) {
            (_, true) => Side::Inside,
            (false, _) => Side::Outside,
            _ => Side::Straddling,
        }
    }

    /// Sutherland–Hodgman against one edge that has vertices on both sides.
    /// Should the result not fit (a nearly degenerate polygon can cross the
    /// line more than twice), the bounding rectangle is clipped instead.
    fn clip_straddling(&self, h: &HalfPlane, strict: bool) -> ConvexPolygon {
        let n = self.len;
        let clip_line = h.normalized();
        let mut out = ConvexPolygon::default();
        for i in 0..n {
            let j = (i + 1) % n;
            let (p, q) = (self.vertices[i], self.vertices[j]);
            let (vp, vq) = (h.value(p), h.value(q));
            let (p_in, q_in) = (inside(vp, strict), inside(vq, strict));
            if out.len + (p_in as usize) + (p_in != q_in) as usize > MAX_VERTICES {
                return self
                    .bounding_rectangle()
                    .clip_sequence(std::iter::once(*h), strict);
            }
            let crossing = || {
                let s = vp / (vp - vq);
                (p.0 + (q.0 - p.0) * s, p.1 + (q.1 - p.1) * s)
            };
            match (p_in, q_in) {
                (true, true) => out.push(p, self.edges[i]),
                (true, false) => {
                    out.push(p, self.edges[i]);
                    out.push(crossing(), clip_line);
                }
                (false, true) => out.push(crossing(), self.edges[i]),
                (false, false) => {}
            }
        }
        out
    }

    /// Whether `p` lies inside the polygon grown by `eps`.
    #[inline]
    pub fn contains_widened(&self, p: Point, eps: f64) -> bool {
        self.len >= 3 && self.edges().iter().all(|e| e.value(p) >= -eps)
    }

    /// `(min, max)` of the polygon's `y`.
    pub fn y_range(&self) -> (f64, f64) {
        self.vertices()
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.1), hi.max(p.1))
            })
    }

    /// `(min, max)` of `x` over the part of the polygon with `y` in `[y0, y1]`,
    /// or `None` when that part is empty.
    pub fn x_range_in_band(&self, y0: f64, y1: f64) -> Option<(f64, f64)> {
        let v = self.vertices();
        let mut range = (f64::INFINITY, f64::NEG_INFINITY);
        let mut include = |x: f64| range = (range.0.min(x), range.1.max(x));
        for i in 0..v.len() {
            let (p, q) = (v[i], v[(i + 1) % v.len()]);
            if (y0..=y1).contains(&p.1) {
                include(p.0);
            }
            // Where the edge crosses the band's boundary lines.
            for y in [y0, y1] {
                if (p.1 < y) != (q.1 < y) {
                    let s = (y - p.1) / (q.1 - p.1);
                    include(p.0 + (q.0 - p.0) * s);
                }
            }
        }
        (range.0 <= range.1).then_some(range)
    }
}

/// The convex hull of the points `outline[i]` for `i` in `of`, as indices,
/// counter-clockwise (Andrew's monotone chain, ties of the sort in the
/// order of `of`), without the corners that turn left by no more than
/// `area` (`orient`; a NaN turn counts as no turn).
pub fn convex_hull(outline: &[(f64, f64)], of: &[usize], area: f64) -> Vec<usize> {
    let mut sorted = of.to_vec();
    sorted.sort_by(|&a, &b| {
        outline[a]
            .0
            .total_cmp(&outline[b].0)
            .then(outline[a].1.total_cmp(&outline[b].1))
    });
    let turns_left =
        |a: usize, b: usize, c: usize| orient(outline[a], outline[b], outline[c]) > area;
    let mut hull: Vec<usize> = Vec::with_capacity(2 * sorted.len());
    for pass in [sorted.clone(), sorted.into_iter().rev().collect()] {
        let start = hull.len();
        for i in pass {
            while hull.len() >= start + 2
                && !turns_left(hull[hull.len() - 2], hull[hull.len() - 1], i)
            {
                hull.pop();
            }
            hull.push(i);
        }
        hull.pop();
    }
    hull
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> ConvexPolygon {
        ConvexPolygon::rectangle(0.0, 0.0, 1.0, 1.0)
    }

    #[test]
    fn clip_against_a_rectangle() {
        // A triangle poking out of the unit square, clipped by its four sides.
        let tri = ConvexPolygon::from_vertices(vec![(-0.5, 0.5), (0.5, -0.5), (1.5, 0.5)]);
        let sides = [
            HalfPlane {
                c: 0.0,
                nx: 1.0,
                ny: 0.0,
            },
            HalfPlane {
                c: 1.0,
                nx: -1.0,
                ny: 0.0,
            },
            HalfPlane {
                c: 0.0,
                nx: 0.0,
                ny: 1.0,
            },
            HalfPlane {
                c: 1.0,
                nx: 0.0,
                ny: -1.0,
            },
        ];
        let clipped = tri.clip_all(&sides);
        // At height y the triangle spans x in [-y, 1 + y]: inside the square
        // it is the full-width band 0 <= y <= 0.5.
        for &(x, y) in clipped.vertices() {
            assert!((-1e-12..=1.0 + 1e-12).contains(&x) && (-1e-12..=1.0 + 1e-12).contains(&y));
        }
        assert!(
            (clipped.area() - 0.5).abs() < 1e-12,
            "area {}",
            clipped.area()
        );
    }

    #[test]
    fn clip_against_a_convex_polygon_keeps_orientation() {
        let diamond = [
            HalfPlane {
                c: 1.0,
                nx: -1.0,
                ny: -1.0,
            }, // x + y <= 1
            HalfPlane {
                c: 0.0,
                nx: 1.0,
                ny: 1.0,
            }, // x + y >= 0
        ];
        let clipped = square().clip_all(&diamond);
        assert!((clipped.area() - 0.5).abs() < 1e-12);
        assert!(clipped.area() > 0.0);
    }

    #[test]
    fn degenerate_and_sliver_cases() {
        // Clip to a line (two opposite half-planes): measure zero.
        let line = square().clip_all(&[
            HalfPlane {
                c: -0.5,
                nx: 1.0,
                ny: 0.0,
            },
            HalfPlane {
                c: 0.5,
                nx: -1.0,
                ny: 0.0,
            },
        ]);
        assert!(line.area().abs() < 1e-15);
        // A sliver keeps its samples in the widened test.
        let sliver = square().clip(&HalfPlane {
            c: -1.0 + 1e-13,
            nx: 1.0,
            ny: 0.0,
        });
        assert!(sliver.contains_widened((1.0, 0.5), 1e-9));
        // Entirely outside: empty; entirely inside: unchanged.
        assert!(square()
            .clip(&HalfPlane {
                c: -2.0,
                nx: 1.0,
                ny: 0.0
            })
            .is_empty());
        assert_eq!(
            square().clip(&HalfPlane {
                c: 2.0,
                nx: 1.0,
                ny: 0.0
            }),
            square()
        );
        assert!(ConvexPolygon::default()
            .clip(&HalfPlane {
                c: 1.0,
                nx: 0.0,
                ny: 0.0
            })
            .is_empty());
    }

    #[test]
    fn membership_uses_edge_lines_not_tiny_vertex_differences() {
        // Clipping exactly through a vertex leaves a near-duplicate vertex; the
        // tiny edge between them must not reject interior points.
        let p = square()
            .clip(&HalfPlane {
                c: 1.0,
                nx: -1.0,
                ny: -1.0,
            })
            .clip(&HalfPlane {
                c: 1.0 + 1e-17,
                nx: -1.0,
                ny: -1.0,
            });
        assert!(p.contains_widened((0.2, 0.3), 0.0));
        assert_eq!(p.vertices().len(), p.edges().len());
    }

    #[test]
    fn overflow_falls_back_to_a_conservative_bounding_rectangle() {
        // Clip a square by many lines cutting tiny corners until the vertex
        // capacity is exceeded: the result must still hold every point of the
        // exact intersection.
        let mut p = ConvexPolygon::rectangle(-1.0, -1.0, 1.0, 1.0);
        let mut planes = vec![];
        for i in 0..64 {
            let a = i as f64 * std::f64::consts::TAU / 64.0;
            planes.push(HalfPlane {
                c: 1.0,
                nx: -a.cos(),
                ny: -a.sin(),
            });
        }
        for h in &planes {
            p = p.clip(h);
        }
        for i in 0..100 {
            let q = (
                (i as f64 * 0.37).sin() * 0.99,
                (i as f64 * 0.53).cos() * 0.99,
            );
            if planes.iter().all(|h| h.value(q) >= 0.0) {
                assert!(p.contains_widened(q, 0.0));
            }
        }
    }

    #[test]
    fn widened_membership() {
        let s = square();
        assert!(s.contains_widened((0.5, 0.5), 0.0));
        assert!(s.contains_widened((1.0 + 1e-10, 0.5), 1e-9));
        assert!(!s.contains_widened((1.0 + 1e-8, 0.5), 1e-9));
        assert!(!ConvexPolygon::default().contains_widened((0.0, 0.0), 1.0));
    }

    #[test]
    fn band_x_range() {
        let tri = ConvexPolygon::from_vertices(vec![(0.0, 0.0), (2.0, 0.0), (0.0, 2.0)]);
        let (lo, hi) = tri.x_range_in_band(1.0, 1.0).unwrap();
        assert!((lo - 0.0).abs() < 1e-15 && (hi - 1.0).abs() < 1e-15);
        assert!(tri.x_range_in_band(3.0, 4.0).is_none());
        let (lo, hi) = tri.x_range_in_band(-1.0, 0.5).unwrap();
        assert_eq!((lo, hi), (0.0, 2.0));
    }
}
