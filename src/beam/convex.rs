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
//! never by neither (`beam-design.md`, "Staying exact").

/// A screen point `(x, y)`.
pub type Point = (f64, f64);

/// The half-plane `c + nx * x + ny * y >= 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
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

/// A convex polygon, counter-clockwise; `edges[i]` is the normalised
/// half-plane whose boundary carries the edge from vertex `i` to vertex
/// `i + 1`. Fewer than three vertices means empty.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ConvexPolygon {
    pub vertices: Vec<Point>,
    pub edges: Vec<HalfPlane>,
}

impl ConvexPolygon {
    /// The axis-aligned rectangle `[x0, x1] x [y0, y1]`.
    pub fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> ConvexPolygon {
        ConvexPolygon {
            vertices: vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)],
            edges: vec![
                HalfPlane {
                    c: -y0,
                    nx: 0.0,
                    ny: 1.0,
                },
                HalfPlane {
                    c: x1,
                    nx: -1.0,
                    ny: 0.0,
                },
                HalfPlane {
                    c: y1,
                    nx: 0.0,
                    ny: -1.0,
                },
                HalfPlane {
                    c: -x0,
                    nx: 1.0,
                    ny: 0.0,
                },
            ],
        }
    }

    /// The polygon with these counter-clockwise vertices, its edge lines
    /// taken from the vertices.
    pub fn from_vertices(vertices: Vec<Point>) -> ConvexPolygon {
        let n = vertices.len();
        let edges = (0..n)
            .map(|i| {
                let (p, q) = (vertices[i], vertices[(i + 1) % n]);
                let (nx, ny) = (p.1 - q.1, q.0 - p.0);
                HalfPlane {
                    c: -(nx * p.0 + ny * p.1),
                    nx,
                    ny,
                }
                .normalized()
            })
            .collect();
        ConvexPolygon { vertices, edges }
    }

    pub fn is_empty(&self) -> bool {
        self.vertices.len() < 3
    }

    /// Signed area (positive for counter-clockwise).
    pub fn area(&self) -> f64 {
        let n = self.vertices.len();
        (0..n)
            .map(|i| {
                let (a, b) = (self.vertices[i], self.vertices[(i + 1) % n]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum::<f64>()
            / 2.0
    }

    /// The part of the polygon in `h` (Sutherland–Hodgman against one edge).
    pub fn clip(&self, h: &HalfPlane) -> ConvexPolygon {
        self.clip_by(h, false)
    }

    /// The part of the polygon strictly inside `h` (`value > 0`): a polygon
    /// lying on the boundary line comes out empty.
    pub fn clip_strict(&self, h: &HalfPlane) -> ConvexPolygon {
        self.clip_by(h, true)
    }

    fn clip_by(&self, h: &HalfPlane, strict: bool) -> ConvexPolygon {
        let n = self.vertices.len();
        if n < 3 {
            return ConvexPolygon::default();
        }
        let inside = |v: f64| if strict { v > 0.0 } else { v >= 0.0 };
        let values: Vec<f64> = self.vertices.iter().map(|&p| h.value(p)).collect();
        if values.iter().all(|&v| inside(v)) {
            return self.clone();
        }
        if !values.iter().any(|&v| inside(v)) {
            return ConvexPolygon::default();
        }
        let clip_line = h.normalized();
        let mut out = ConvexPolygon {
            vertices: Vec::with_capacity(n + 1),
            edges: Vec::with_capacity(n + 1),
        };
        for i in 0..n {
            let j = (i + 1) % n;
            let (p, q) = (self.vertices[i], self.vertices[j]);
            let (vp, vq) = (values[i], values[j]);
            let crossing = || {
                let s = vp / (vp - vq);
                (p.0 + (q.0 - p.0) * s, p.1 + (q.1 - p.1) * s)
            };
            match (inside(vp), inside(vq)) {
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

    fn push(&mut self, vertex: Point, edge: HalfPlane) {
        self.vertices.push(vertex);
        self.edges.push(edge);
    }

    /// The part of the polygon inside every half-plane of `planes`.
    pub fn clip_all(&self, planes: &[HalfPlane]) -> ConvexPolygon {
        let mut out = self.clone();
        for h in planes {
            if out.is_empty() {
                break;
            }
            out = out.clip(h);
        }
        out
    }

    /// Whether `p` lies inside the polygon grown by `eps`.
    #[inline]
    pub fn contains_widened(&self, p: Point, eps: f64) -> bool {
        self.vertices.len() >= 3 && self.edges.iter().all(|e| e.value(p) >= -eps)
    }

    /// `(min, max)` of the polygon's `y`.
    pub fn y_range(&self) -> (f64, f64) {
        self.vertices
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.1), hi.max(p.1))
            })
    }

    /// `(min, max)` of `x` over the part of the polygon with `y` in `[y0, y1]`,
    /// or `None` when that part is empty.
    pub fn x_range_in_band(&self, y0: f64, y1: f64) -> Option<(f64, f64)> {
        let n = self.vertices.len();
        let mut range = (f64::INFINITY, f64::NEG_INFINITY);
        let mut include = |x: f64| range = (range.0.min(x), range.1.max(x));
        for i in 0..n {
            let (p, q) = (self.vertices[i], self.vertices[(i + 1) % n]);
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
        for &(x, y) in &clipped.vertices {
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
        assert_eq!(p.vertices.len(), p.edges.len());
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
