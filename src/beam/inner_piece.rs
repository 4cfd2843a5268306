//! A convex piece of a concave polygon's inside, for the beams' culling:
//! where the samples are surely inside the polygon's outline, so that a
//! sample well inside the piece needs only the polygon's plane
//! ([`super::culling`]'s `Coverage::Inside`), as a convex polygon's samples
//! well inside its own outline do.
//!
//! The piece is the convex hull of the outline's reflex vertices (where it
//! turns inwards; of all its vertices when there are fewer than three),
//! thinned to at most a given number of its corners (a subset of a convex
//! polygon's corners, in order, is convex and inside it). SPD's gear faces,
//! whose reflex vertices are the roots of their teeth, get most of their
//! disc; a convex polygon of many edges, most of itself.
//!
//! It is kept only when proved inside the outline, in the plane the
//! polygon's inside test works in (its projected vertices), each test
//! decided with a margin far above its rounding, a doubtful case giving no
//! piece: (1) no edge of the outline reaches more than the margin into the
//! piece (a line through an edge of the piece, or the edge's own line,
//! separates them but for that much: the separating-axis test of two convex
//! sets), and (2) the centroid of the piece's corners lies deeper in it
//! than the margin, farther than the margin from every edge of the
//! outline, and inside the outline by the even–odd rule. By (1) no edge
//! meets the part of the piece deeper than the margin, a convex region, so
//! the even–odd rule gives all of it one answer, which by (2) is inside.
//! The outline may be any polygon, simple or not.
//!
//! Invariant: every point of a returned piece a little deeper inside it
//! than [`MARGIN`] times the outline's extent (by a few `eps` of it, the
//! frame's rounding) is inside the outline by the even–odd rule, in exact
//! arithmetic; the callers' margins, far above this one, keep their
//! samples that deep. The tests work in a frame where the outline spans 1,
//! so they hold at every scale and distance from the origin.

use super::convex::convex_hull;
use crate::geometry::edge_bands::{crosses_all, orient};

/// The margin of the tests, relative to the outline's extent: far above
/// the rounding of the frame and of the tests' products of differences
/// (`~1e-16`), far below the margins of the silhouettes that use a piece
/// (`~1e-9` of the coordinates' magnitude).
pub const MARGIN: f64 = 1e-12;

/// Indices into `outline` (the projected vertices of a polygon) of the
/// corners, in order around it, of a convex piece of its inside with at
/// most `max_corners` corners; `None` when none is found or proved.
pub fn inner_piece(outline: &[(f64, f64)], max_corners: usize) -> Option<Vec<usize>> {
    let n = outline.len();
    if n < 4 || max_corners < 3 {
        return None;
    }
    let fold = |f: fn(f64, f64) -> f64, g: fn(&(f64, f64)) -> f64, start: f64| {
        outline.iter().map(g).fold(start, f)
    };
    let (u0, u1) = (
        fold(f64::min, |p| p.0, f64::INFINITY),
        fold(f64::max, |p| p.0, f64::NEG_INFINITY),
    );
    let (v0, v1) = (
        fold(f64::min, |p| p.1, f64::INFINITY),
        fold(f64::max, |p| p.1, f64::NEG_INFINITY),
    );
    let extent = (u1 - u0).max(v1 - v0);
    if !(extent >= f64::MIN_POSITIVE && extent.is_finite()) {
        return None;
    }
    // In a frame where the outline spans 1, so that no product of the
    // tests overflows or underflows at any scale; the frame's own rounding
    // (`~eps` of the extent: each difference is rounded relative to
    // itself) lies far within the margin.
    let outline = Ring::new(
        outline
            .iter()
            .map(|p| ((p.0 - u0) / extent, (p.1 - v0) / extent))
            .collect(),
    );
    let area = (0..n).fold(0.0, |a, i| {
        let (p, q, _) = outline.edge(i);
        a + p.0 * q.1 - q.0 * p.1
    });
    if area.abs() <= MARGIN {
        return None;
    }
    let side = area.signum();
    let reflex: Vec<usize> = (0..n)
        .filter(|&i| {
            let (a, b, before) = outline.edge((i + n - 1) % n);
            let (_, c, after) = outline.edge(i);
            orient(a, b, c) * side < -MARGIN * (before + after)
        })
        .collect();
    let all: Vec<usize>;
    let corners = if reflex.len() >= 3 {
        &reflex
    } else {
        all = (0..n).collect();
        &all
    };
    let hull = convex_hull(&outline.points, corners, MARGIN);
    if hull.len() < 3 {
        return None;
    }
    let piece: Vec<usize> = if hull.len() > max_corners {
        (0..max_corners)
            .map(|k| hull[k * hull.len() / max_corners])
            .collect()
    } else {
        hull
    };
    let corners = Ring::new(piece.iter().map(|&i| outline.points[i]).collect());
    let centre = centroid(&corners.points);
    let deep = (0..corners.points.len()).all(|i| {
        let (c, d, length) = corners.edge(i);
        orient(c, d, centre) > MARGIN * length
    });
    let mut last = 0;
    let outside = (0..n).all(|i| apart(outline.edge(i), &corners, MARGIN, &mut last));
    (deep && outside && surely_inside(&outline, centre, MARGIN)).then_some(piece)
}

/// A closed outline with the length of each edge (from each point to the
/// next).
struct Ring {
    points: Vec<(f64, f64)>,
    lengths: Vec<f64>,
}

impl Ring {
    /// Points of coordinates of order 1 (no square overflows or underflows).
    fn new(points: Vec<(f64, f64)>) -> Ring {
        let n = points.len();
        let lengths = (0..n)
            .map(|i| {
                let (a, b) = (points[i], points[(i + 1) % n]);
                ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt()
            })
            .collect();
        Ring { points, lengths }
    }

    /// Edge `i`: its ends and its length.
    fn edge(&self, i: usize) -> ((f64, f64), (f64, f64), f64) {
        let n = self.points.len();
        (self.points[i], self.points[(i + 1) % n], self.lengths[i])
    }
}

/// The mean of `points`.
fn centroid(points: &[(f64, f64)]) -> (f64, f64) {
    let sum = points
        .iter()
        .fold((0.0, 0.0), |s, p| (s.0 + p.0, s.1 + p.1));
    (sum.0 / points.len() as f64, sum.1 / points.len() as f64)
}

/// Whether the segment from `a` to `b` (of length `length`) reaches no
/// deeper than `margin` into the convex polygon of `corners`
/// (counter-clockwise): some line through an edge of the polygon, or the
/// segment's own line, has the one on its outer side and the other on its
/// inner side, but for `margin`. The polygon's edges are tried from
/// `last`, the one that separated the segment before (neighbouring
/// segments mostly share it), which becomes the one found.
fn apart(
    (a, b, length): ((f64, f64), (f64, f64), f64),
    corners: &Ring,
    margin: f64,
    last: &mut usize,
) -> bool {
    let k = corners.points.len();
    let by_edge = (0..k).map(|i| (*last + i) % k).find(|&i| {
        let (c, d, length) = corners.edge(i);
        let slack = margin * length;
        orient(c, d, a) <= slack && orient(c, d, b) <= slack
    });
    if let Some(i) = by_edge {
        *last = i;
        return true;
    }
    let slack = margin * length;
    corners.points.iter().all(|&c| orient(a, b, c) >= -slack)
        || corners.points.iter().all(|&c| orient(a, b, c) <= slack)
}

/// Whether `m` lies farther than `margin` from every edge of `outline` and
/// inside it by the even–odd rule (the polygons' own crossing test).
fn surely_inside(outline: &Ring, m: (f64, f64), margin: f64) -> bool {
    (0..outline.points.len()).all(|e| {
        let (a, b, _) = outline.edge(e);
        squared_distance(m, a, b) > margin * margin
    }) && crosses_all(&outline.points, m.0, m.1)
}

/// The squared distance from `p` to the segment from `a` to `b`.
fn squared_distance(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let squared = dx * dx + dy * dy;
    let s = if squared > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / squared).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.0 - a.0 - s * dx).powi(2) + (p.1 - a.1 - s * dy).powi(2)
}

/// A gear face as SPD's gears make it, for tests: `teeth` teeth around
/// `centre`, each a root corner, two tip corners and a root corner again,
/// at radii 1 and `tip`.
#[cfg(test)]
pub(crate) fn gear(teeth: usize, tip: f64, centre: (f64, f64)) -> Vec<(f64, f64)> {
    let step = std::f64::consts::TAU / (4 * teeth) as f64;
    (0..4 * teeth)
        .map(|i| {
            let r = if i % 4 == 1 || i % 4 == 2 { tip } else { 1.0 };
            let a = step * i as f64;
            (centre.0 + r * a.cos(), centre.1 + r * a.sin())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points of the piece, its corners' convex combinations on a lattice.
    fn inside_points(outline: &[(f64, f64)], piece: &[usize]) -> Vec<(f64, f64)> {
        let c = piece
            .iter()
            .fold((0.0, 0.0), |c, &i| (c.0 + outline[i].0, c.1 + outline[i].1));
        let c = (c.0 / piece.len() as f64, c.1 / piece.len() as f64);
        let mut points = Vec::new();
        for k in 0..piece.len() {
            let (a, b) = (outline[piece[k]], outline[piece[(k + 1) % piece.len()]]);
            for s in 0..=10 {
                for t in 1..10 {
                    let (s, t) = (s as f64 / 10.0, t as f64 / 10.0);
                    let edge = (a.0 + (b.0 - a.0) * s, a.1 + (b.1 - a.1) * s);
                    points.push((c.0 + (edge.0 - c.0) * t, c.1 + (edge.1 - c.1) * t));
                }
            }
        }
        points
    }

    #[test]
    fn a_gear_gets_an_octagon_of_its_roots_inside_it() {
        for centre in [(0.0, 0.0), (1e3, -2e3)] {
            let outline = gear(36, 1.3, centre);
            let piece = inner_piece(&outline, 8).expect("a piece");
            assert_eq!(piece.len(), 8);
            assert!(piece.iter().all(|&i| i % 4 == 0 || i % 4 == 3), "{piece:?}");
            assert!(inside_points(&outline, &piece)
                .iter()
                .all(|&p| crosses_all(&outline, p.0, p.1)));
            // The same piece at the extremes of scale.
            for scale in [1e-150, 1e150] {
                let scaled: Vec<(f64, f64)> =
                    outline.iter().map(|p| (p.0 * scale, p.1 * scale)).collect();
                assert_eq!(
                    inner_piece(&scaled, 8),
                    Some(piece.clone()),
                    "scale {scale}"
                );
            }
        }
        // Far from the origin for its size, a piece all the same.
        let far = gear(36, 1.3, (1e10, 0.0));
        let piece = inner_piece(&far, 8).expect("a piece far away");
        assert_eq!(piece.len(), 8);
        assert!(inside_points(&far, &piece)
            .iter()
            .all(|&p| crosses_all(&far, p.0, p.1)));
    }

    #[test]
    fn pieces_of_random_stars_and_tangles_lie_inside_them() {
        let mut state = 7u64;
        let mut random = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut found = 0;
        for _ in 0..1000 {
            let n = 4 + (random() * 60.0) as usize;
            let mut outline: Vec<(f64, f64)> = (0..n)
                .map(|i| {
                    let a = std::f64::consts::TAU * (i as f64 + 0.8 * random()) / n as f64;
                    let r = 0.2 + random();
                    (r * a.cos(), r * a.sin())
                })
                .collect();
            if random() < 0.5 {
                outline.reverse();
            }
            // Some crossing themselves: two vertices swapped.
            if random() < 0.3 {
                let (i, j) = (
                    (random() * n as f64) as usize,
                    (random() * n as f64) as usize,
                );
                outline.swap(i, j);
            }
            if let Some(piece) = inner_piece(&outline, 8) {
                found += 1;
                assert!(piece.len() <= 8);
                let points = inside_points(&outline, &piece);
                assert!(
                    points.iter().all(|&p| crosses_all(&outline, p.0, p.1)),
                    "{outline:?} {piece:?}"
                );
            }
        }
        assert!(found > 80, "{found} pieces");
    }

    #[test]
    fn convex_outlines_are_their_own_piece_and_unsure_ones_get_none() {
        // An L: one reflex vertex, and the hull of all its vertices holds
        // its notch.
        let l = [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (0.0, 2.0),
        ];
        assert_eq!(inner_piece(&l, 8), None);
        // A convex outline is its own piece, thinned.
        let square = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        assert_eq!(inner_piece(&square, 8), Some(vec![0, 1, 2, 3]));
        let disc: Vec<(f64, f64)> = (0..32)
            .map(|i| (std::f64::consts::TAU * f64::from(i) / 32.0).sin_cos())
            .collect();
        assert_eq!(inner_piece(&disc, 8).map(|p| p.len()), Some(8));
        // Reflex vertices whose hull reaches outside: a comb whose notches
        // are deep enough that the chord between two notch bottoms crosses
        // a tooth.
        let comb = [
            (0.0, 0.0),
            (5.0, 0.0),
            (5.0, 3.0),
            (4.0, 3.0),
            (4.0, 1.0),
            (3.0, 1.0),
            (3.0, 3.0),
            (2.0, 3.0),
            (2.0, 0.5),
            (1.0, 0.5),
            (1.0, 3.0),
            (0.0, 3.0),
        ];
        assert_eq!(inner_piece(&comb, 8), None);
        // A gear whose roots' octagon a spike crosses.
        let mut spiked = gear(8, 1.5, (0.0, 0.0));
        spiked.insert(2, (0.0, 0.0));
        assert_eq!(inner_piece(&spiked, 8), None);
    }
}
