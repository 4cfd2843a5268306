//! Object culling for beams: what a beam needs to know of every object for
//! one camera, so that in a cell each object is tested only by the samples
//! that can hit it (the "beam-object" culling of Heckbert & Hanrahan 1984,
//! reduced to rectangles and distances).
//!
//! - the *screen rectangle* of the object's (grown) box: a ray through a
//!   screen point outside it cannot meet the box (of a box reaching the
//!   eye plane, the part of it that a ray through the screen can reach);
//! - its *silhouette*, where the object's shape allows a cheap exact one: the
//!   screen points whose rays pass within the (grown) radius of a sphere, or
//!   those whose rays pass inside every plane through the eye and an edge of
//!   a convex polygon (the region its intersection test accepts); a ray
//!   well inside every such plane (by a margin that bounds the inside
//!   test's rounding, see `Silhouette::convex`) is accepted by that test, so
//!   the plane's `t` alone answers it, the same to the bit; a concave
//!   polygon, or one of more than eight edges, by the planes through the
//!   edges of an octagon around it in its plane (`bounding_octagon`), and
//!   where a convex piece of its inside is proved ([`inner_piece`]), the
//!   rays well inside that piece's planes are accepted as a convex
//!   polygon's well inside its own are;
//! - for the regular pattern, whose rows share one `y`, the same per *row*:
//!   the `x` span of the silhouette (a quadratic's roots for a sphere, the
//!   half-planes' cuts for a polygon) and the span surely inside a
//!   polygon's outline, so that rows, not samples, are tested;
//! - the *distance* from the eye to the box, less the octree's margin: no
//!   hit on the object comes earlier, so a sample whose best hit is already
//!   nearer skips it;
//! - each cell's objects *nearest first*, so that near hits come first and
//!   make the distance test cut the most.
//!
//! Invariant: every test is conservative (rectangles and silhouettes grown
//! by a relative 10^-9, far above the rounding of projections and of the
//! intersection routines; distances shrunk by the octree's margin); the
//! order only changes
//! which tests are skipped, never a sample's first hit (ties are broken by
//! object index whatever the order).

use super::cells::{rank_by, BeamCells};
use super::convex::{convex_hull, ConvexPolygon, HalfPlane, Point};
use super::inner_piece::inner_piece;
use crate::accel::octree::Octree;
use crate::geometry::edge_bands::largest_coordinate;
use crate::geometry::{Cone, Polygon, Primitive};
use crate::math::{Aabb, Vec3};
use crate::scene::Camera;

/// The objects seen from one camera.
pub struct CameraView {
    pub camera: Camera,
    pub rectangles: Vec<ScreenRectangle>,
    silhouettes: Vec<Silhouette>,
    /// The half-planes of the convex silhouettes.
    edges: Vec<HalfPlane>,
    /// Lower bound on the `t` of any hit of each object on a primary ray.
    pub near: Vec<f64>,
    /// The cells' objects, each cell's nearest first (a table for
    /// [`BeamCells::objects_in`]).
    pub by_distance: Vec<u32>,
    /// Each object's place in the order of `near`, ties by index: the
    /// order of every cell's list in `by_distance`.
    pub rank: Vec<u32>,
    /// The screen rectangle of every interior octree node's box grown by
    /// the octree's margin: a ray through a point outside it does not pass
    /// through the node. A leaf has the union of its objects' rectangles
    /// cut to its parent's (an empty leaf [`ScreenRectangle::NOTHING`]): a
    /// ray through a point outside it meets none of the leaf's objects
    /// where it passes through the leaf.
    pub node_rectangles: Vec<ScreenRectangle>,
}

impl CameraView {
    pub fn new(
        camera: &Camera,
        objects: &[Primitive],
        tree: &Octree,
        cells: &BeamCells,
    ) -> CameraView {
        let near: Vec<f64> = tree
            .object_bounds
            .iter()
            .map(|b| (b.distance_to(camera.eye) - tree.margin).max(0.0))
            .collect();
        let rank = rank_by(&near);
        let by_distance = cells.sorted_by_rank(&rank);
        let mut edges = Vec::new();
        let size = tree.root().bounds.diagonal();
        let silhouettes: Vec<Silhouette> = objects
            .iter()
            .zip(&near)
            .map(|(o, &near)| Silhouette::new(camera, o, tree.margin, near, size, &mut edges))
            .collect();
        // The box's rectangle, cut to the part of the screen a convex
        // silhouette leaves (a polygon reaching behind the eye has its box
        // cut at the eye, see `screen_rectangle`). The screen grown by a
        // pixel holds every sample.
        let (lo, hi) = grown_screen(camera);
        let screen = ConvexPolygon::rectangle(lo.0, lo.1, hi.0, hi.1);
        let longest = longest_direction(camera);
        let grow = slack(lo, hi);
        // Cutting a rectangle of a few pixels gains no rows worth the cut.
        let pixel = camera.lattice_point(1.0, 0.0, 1).0 - camera.lattice_point(0.0, 0.0, 1).0;
        let small = CUT_ABOVE_PIXELS * pixel;
        let rectangles: Vec<ScreenRectangle> = tree
            .object_bounds
            .iter()
            .zip(&silhouettes)
            .map(|(b, silhouette)| {
                let rectangle = screen_rectangle(camera, b, longest);
                let (Silhouette::Convex(convex) | Silhouette::Concave { bound: convex, .. }) =
                    silhouette
                else {
                    return rectangle;
                };
                if rectangle.max.0 - rectangle.min.0 <= small
                    && rectangle.max.1 - rectangle.min.1 <= small
                {
                    return rectangle;
                }
                let grown = convex.planes.of(&edges).iter().map(|e| HalfPlane {
                    c: e.c + convex.eps,
                    ..*e
                });
                let seen = screen.clip_sequence(grown, false);
                if seen.is_empty() {
                    return ScreenRectangle::NOTHING;
                }
                let (seen_lo, seen_hi) = seen.bounds();
                ScreenRectangle {
                    min: (
                        rectangle.min.0.max(seen_lo.0 - grow),
                        rectangle.min.1.max(seen_lo.1 - grow),
                    ),
                    max: (
                        rectangle.max.0.min(seen_hi.0 + grow),
                        rectangle.max.1.min(seen_hi.1 + grow),
                    ),
                }
            })
            .collect();
        let mut node_rectangles: Vec<ScreenRectangle> = Vec::with_capacity(tree.nodes.len());
        for (node, id) in tree.nodes.iter().zip(0..) {
            let rectangle = if node.is_leaf() {
                let objects = tree.objects(id).iter().map(|&o| rectangles[o as usize]);
                let within = node_rectangles.get(node.parent as usize);
                objects
                    .fold(ScreenRectangle::NOTHING, ScreenRectangle::union)
                    .within(within.copied().unwrap_or(ScreenRectangle::EVERYTHING))
            } else {
                screen_rectangle(camera, &node.bounds.expanded(tree.margin), longest)
            };
            node_rectangles.push(rectangle);
        }
        CameraView {
            camera: camera.clone(),
            rectangles,
            silhouettes,
            edges,
            near,
            by_distance,
            rank,
            node_rectangles,
        }
    }

    /// Whether a ray through screen point `p` can meet object `o`, by its
    /// silhouette (the rectangle is tested apart), and whether it surely
    /// passes inside a polygon's outline.
    #[inline]
    pub fn coverage(&self, o: usize, p: Point) -> Coverage {
        match self.silhouettes[o] {
            Silhouette::Unknown => Coverage::Unsure,
            Silhouette::Sphere {
                centre, threshold, ..
            } => {
                let d = self.camera.direction(p.0, p.1);
                let along = centre.dot(d);
                if along * along >= threshold * d.dot(d) {
                    Coverage::Unsure
                } else {
                    Coverage::Outside
                }
            }
            Silhouette::Convex(convex) => {
                let mut well_inside = true;
                for e in convex.planes.of(&self.edges) {
                    let value = e.value(p);
                    if value < -convex.eps {
                        return Coverage::Outside;
                    }
                    well_inside &= value >= convex.inner;
                }
                if well_inside {
                    Coverage::Inside
                } else {
                    Coverage::Unsure
                }
            }
            Silhouette::Concave { bound, piece } => {
                if bound
                    .planes
                    .of(&self.edges)
                    .iter()
                    .any(|e| e.value(p) < -bound.eps)
                {
                    Coverage::Outside
                } else if piece
                    .planes
                    .of(&self.edges)
                    .iter()
                    .all(|e| e.value(p) >= piece.inner)
                {
                    Coverage::Inside
                } else {
                    Coverage::Unsure
                }
            }
        }
    }

    /// The `x` ranges of screen row `y` (of the regular pattern) where a
    /// ray can meet object `o`, within its rectangle, and where it surely
    /// passes inside a polygon's outline (as [`CameraView::coverage`] has
    /// them; empty for other shapes): `(maybe, inside)`, empty when
    /// `lo > hi`. Conservative as `coverage` is: a sample outside `maybe`
    /// is `Outside`, one inside `inside` is `Inside`.
    pub fn row_spans(&self, o: usize, y: f64) -> (Span, Span) {
        let rect = &self.rectangles[o];
        if y < rect.min.1 || y > rect.max.1 {
            return (EMPTY_SPAN, EMPTY_SPAN);
        }
        let within_rect = (rect.min.0, rect.max.0);
        match self.silhouettes[o] {
            Silhouette::Unknown => (within_rect, EMPTY_SPAN),
            Silhouette::Sphere { centre, span, .. } => {
                let camera = &self.camera;
                (
                    cut(within_rect, sphere_row(camera, centre, span, y)),
                    EMPTY_SPAN,
                )
            }
            Silhouette::Convex(convex) if convex.inner == f64::INFINITY => {
                // A bound: nothing is surely inside.
                let mut maybe = within_rect;
                for e in convex.planes.of(&self.edges) {
                    maybe = cut(maybe, half_line(e.c + e.ny * y + convex.eps, e.nx));
                }
                (maybe, EMPTY_SPAN)
            }
            Silhouette::Convex(convex) => {
                let (mut maybe, mut inside) = (within_rect, within_rect);
                for e in convex.planes.of(&self.edges) {
                    let at_y = e.c + e.ny * y;
                    maybe = cut(maybe, half_line(at_y + convex.eps, e.nx));
                    inside = cut(inside, half_line(at_y - convex.inner, e.nx));
                }
                (maybe, inside)
            }
            Silhouette::Concave { bound, piece } => {
                let mut maybe = within_rect;
                for e in bound.planes.of(&self.edges) {
                    maybe = cut(maybe, half_line(e.c + e.ny * y + bound.eps, e.nx));
                }
                let mut inside = maybe;
                for e in piece.planes.of(&self.edges) {
                    inside = cut(inside, half_line(e.c + e.ny * y - piece.inner, e.nx));
                }
                (maybe, inside)
            }
        }
    }

    /// Bytes held by the per-object tables.
    pub fn bytes(&self) -> usize {
        use std::mem::size_of;
        self.rectangles.len() * size_of::<ScreenRectangle>()
            + self.silhouettes.len() * size_of::<Silhouette>()
            + self.edges.len() * size_of::<HalfPlane>()
            + self.near.len() * size_of::<f64>()
            + self.by_distance.len() * size_of::<u32>()
            + self.rank.len() * size_of::<u32>()
            + self.node_rectangles.len() * size_of::<ScreenRectangle>()
    }

    /// Whether this view was made for `camera` (the same to the bit, and
    /// the same screen: the rectangles hold only the rays through it).
    pub fn is_for(&self, camera: &Camera) -> bool {
        let bits = |c: &Camera| {
            let axes = [c.eye, c.forward, c.right, c.up]
                .map(|v| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]);
            (axes, c.pitch.to_bits(), c.width, c.height)
        };
        bits(&self.camera) == bits(camera)
    }
}

/// Where a ray passes with respect to an object's silhouette.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coverage {
    /// Outside: the ray cannot meet the object.
    Outside,
    /// Perhaps inside: the intersection test decides.
    Unsure,
    /// Well inside a polygon's outline: its intersection test would accept
    /// wherever the ray meets its plane ([`Primitive::intersect_inside_outline`]).
    Inside,
}

/// An object's silhouette on the screen, for [`CameraView::coverage`].
#[derive(Clone, Copy)]
enum Silhouette {
    /// None known: only the rectangle is tested.
    Unknown,
    /// The rays `d` from the eye with `(centre . d)^2 >= threshold |d|^2`,
    /// `centre` the unit vector from the eye towards the sphere's centre:
    /// those within the grown radius; `span`,
    /// the same for a radius grown further, for [`CameraView::row_spans`]
    /// (NaN: too small to cut rows by).
    Sphere {
        centre: Vec3,
        threshold: f64,
        span: f64,
    },
    /// The screen points within a convex polygon's edge planes.
    Convex(ConvexSilhouette),
    /// A concave polygon's: the screen points within the planes of a
    /// convex bound of it (`bound`), and those well inside a convex piece
    /// of its inside (`piece`), surely inside its outline.
    Concave {
        bound: ConvexSilhouette,
        piece: InnerPiece,
    },
}

/// Half-planes `first .. first + len` of [`CameraView`]'s edges.
#[derive(Clone, Copy)]
struct Planes {
    first: u32,
    len: u8,
}

impl Planes {
    fn of<'a>(&self, all: &'a [HalfPlane]) -> &'a [HalfPlane] {
        &all[self.first as usize..self.first as usize + self.len as usize]
    }
}

/// The half-planes of a convex piece of a polygon's inside: screen points
/// at least `inner` inside them all are well inside the polygon's outline.
#[derive(Clone, Copy)]
struct InnerPiece {
    planes: Planes,
    inner: f64,
}

/// Screen points within `eps` of its half-planes; those at least `inner`
/// inside them all are well inside the outline.
#[derive(Clone, Copy)]
struct ConvexSilhouette {
    planes: Planes,
    eps: f64,
    inner: f64,
}

/// Rectangles of at most this many pixels a side are not cut to their
/// silhouettes (the cut is optional: it only tightens a conservative
/// rectangle).
const CUT_ABOVE_PIXELS: f64 = 8.0;

/// Room for the half-planes of a convex silhouette.
const MAX_SILHOUETTE_EDGES: usize = 8;

impl Silhouette {
    /// `near`: the object box's distance from the eye; `size`: the scene's.
    fn new(
        camera: &Camera,
        object: &Primitive,
        margin: f64,
        near: f64,
        size: f64,
        edges: &mut Vec<HalfPlane>,
    ) -> Silhouette {
        match object {
            Primitive::Sphere(s) => {
                // Measured in the centre's distance from the eye, so that
                // the silhouette's squares and the row quadratic's
                // products of squares neither overflow nor underflow at
                // any scale of the scene.
                let offset = s.centre - camera.eye;
                let distance = offset.scaled_length();
                let radius = (s.radius + margin + 1e-9 * distance) / distance;
                // Far from the eye only: inside, every ray meets it (and a
                // radius beyond measure, from a distance of subnormal size,
                // gives no silhouette either).
                if radius.is_nan() || 1.0 <= radius * radius * (1.0 + 1e-6) {
                    return Silhouette::Unknown;
                }
                let span_radius = radius + 1e-7;
                Silhouette::Sphere {
                    centre: offset.scaled_normalize(),
                    threshold: 1.0 - radius * radius - 1e-9,
                    span: if radius >= 1e-4 {
                        1.0 - span_radius * span_radius - 1e-9
                    } else {
                        f64::NAN
                    },
                }
            }
            Primitive::Polygon(p) => {
                let distance = p.plane_distance(camera.eye);
                // The outline the inside test accepts (the plane's points
                // over the projected vertices), when it has few enough corners.
                let projected = p.projected();
                let exact = if projected.len() <= MAX_SILHOUETTE_EDGES {
                    let mut outline = [Vec3::ZERO; MAX_SILHOUETTE_EDGES];
                    for (corner, q) in outline.iter_mut().zip(p.accepted_corners()) {
                        *corner = q;
                    }
                    Silhouette::convex(
                        camera,
                        &outline[..projected.len()],
                        Accepted::All,
                        distance,
                        near,
                        size,
                        edges,
                    )
                } else {
                    Silhouette::Unknown
                };
                match exact {
                    Silhouette::Unknown => {
                        let bound = Silhouette::convex(
                            camera,
                            &bounding_octagon(p),
                            Accepted::Part,
                            distance,
                            near,
                            size,
                            edges,
                        );
                        match bound {
                            Silhouette::Convex(bound) => {
                                Silhouette::concave(camera, p, bound, (distance, near, size), edges)
                            }
                            other => other,
                        }
                    }
                    known => known,
                }
            }
            Primitive::Cone(c) => {
                let outline = bounding_frustum_outline(camera, c, margin);
                match outline {
                    Some(outline) => Silhouette::convex(
                        camera,
                        &outline,
                        Accepted::Part,
                        near,
                        near,
                        size,
                        edges,
                    ),
                    None => Silhouette::Unknown,
                }
            }
        }
    }

    /// A concave polygon's (or one of many edges) silhouette: `bound`, and a
    /// convex piece of its inside ([`inner_piece`]) when one is found whose
    /// rays can be told well inside; else `bound` alone.
    fn concave(
        camera: &Camera,
        polygon: &Polygon,
        bound: ConvexSilhouette,
        (distance, near, size): (f64, f64, f64),
        edges: &mut Vec<HalfPlane>,
    ) -> Silhouette {
        let projected = polygon.projected();
        let Some(corners) = inner_piece(projected, MAX_SILHOUETTE_EDGES) else {
            return Silhouette::Convex(bound);
        };
        let outline: Vec<Vec3> = corners
            .iter()
            .map(|&i| polygon.point_over(projected[i]))
            .collect();
        // The coordinates' magnitude of the whole polygon (its box holds
        // the vertices and the corners its inside test works with).
        let magnitude = polygon.bounds().magnitude();
        let before = edges.len();
        match Silhouette::convex(
            camera,
            &outline,
            Accepted::Piece(magnitude),
            distance,
            near,
            size,
            edges,
        ) {
            Silhouette::Convex(piece) if piece.inner.is_finite() => Silhouette::Concave {
                bound,
                piece: InnerPiece {
                    planes: piece.planes,
                    inner: piece.inner,
                },
            },
            _ => {
                edges.truncate(before);
                Silhouette::Convex(bound)
            }
        }
    }

    /// The rays through a convex outline (`accepted`: whether the
    /// polygon's inside test accepts all of the region inside it, or only a
    /// part, when it is a bound): for each edge, the plane through
    /// the eye and the edge, as a half-plane of screen points (the ray of
    /// `(x, y)` is `forward + right x + up y`, linear in `x` and `y`). Used
    /// when the outline is well away from the eye and every corner lies on
    /// the inner side of every edge's plane (then every ray through the
    /// region inside the outline passes them all); edges that subtend too
    /// small an angle for their plane to be accurate are left out, which
    /// only grows the region.
    ///
    /// A ray at least `inner` inside every plane (when none was left out
    /// and the outline is the polygon's own, or a piece of its inside)
    /// makes an angle of at least `mu = inner / longest` with each, so it
    /// meets the outline's plane at least `mu t >= mu near` from every edge,
    /// and at least `mu near / sqrt 3` after the inside test's projection.
    /// The rounding of that test's point (of `t`, relatively `~3 eps (C +
    /// t) / h` with `h` the eye's distance from the plane and `C` the
    /// coordinates' magnitude, the polygon's whole outline's for a piece,
    /// and of `origin + dir t`, `~eps (C + t)`) and of its crossings (`~eps
    /// C`) lies some 10^6 times below that with `mu = 10^-9 (C + far) /
    /// min(h, near)`, so the test accepts. For a piece, that depth is also
    /// some 190 times what [`inner_piece`] proves inside the outline
    /// (`10^-12` of its extent, at most `2 C`).
    fn convex(
        camera: &Camera,
        outline: &[Vec3],
        accepted: Accepted,
        plane_distance: f64,
        near: f64,
        size: f64,
        edges: &mut Vec<HalfPlane>,
    ) -> Silhouette {
        let n = outline.len();
        if !(3..=MAX_SILHOUETTE_EDGES).contains(&n) || near <= 1e-6 * size {
            return Silhouette::Unknown;
        }
        let mut from_eye = [Vec3::ZERO; MAX_SILHOUETTE_EDGES];
        for (v, &corner) in from_eye.iter_mut().zip(outline) {
            *v = corner - camera.eye;
        }
        let from_eye = &from_eye[..n];
        // The corners' distances from the eye, each taken once.
        let mut distances = [0.0; MAX_SILHOUETTE_EDGES];
        for (d, v) in distances.iter_mut().zip(from_eye) {
            *d = v.length();
        }
        let distances = &distances[..n];
        let centroid = from_eye.iter().fold(Vec3::ZERO, |acc, &v| acc + v) * (1.0 / n as f64);
        let centroid_distance = centroid.length();
        let mut planes = [Vec3::ZERO; MAX_SILHOUETTE_EDGES];
        let mut count = 0;
        let mut side = 0.0;
        for i in 0..n {
            let (a, b) = (from_eye[i], from_eye[(i + 1) % n]);
            let normal = a.cross(b);
            let length = normal.length();
            if length.is_nan() || length <= 1e-6 * distances[i] * distances[(i + 1) % n] {
                continue;
            }
            let normal = normal * (1.0 / length);
            let centre_side = normal.dot(centroid);
            if side == 0.0 {
                side = centre_side.signum();
            }
            if centre_side * side <= 1e-9 * centroid_distance {
                return Silhouette::Unknown;
            }
            planes[count] = normal * side;
            count += 1;
        }
        let planes = &planes[..count];
        let holds_corners = planes.iter().all(|normal| {
            from_eye
                .iter()
                .zip(distances)
                .all(|(&v, &d)| normal.dot(v) >= -1e-12 * d)
        });
        if planes.is_empty() || !holds_corners {
            return Silhouette::Unknown;
        }
        let first = edges.len() as u32;
        edges.extend(planes.iter().map(|normal| HalfPlane {
            c: normal.dot(camera.forward),
            nx: normal.dot(camera.right),
            ny: normal.dot(camera.up),
        }));
        // The unit normals' dot with the ray, whose length is at most the
        // screen corner's, within a relative 10^-9.
        let corner = camera.lattice_point(0.0, 0.0, 1);
        let longest = camera.direction(corner.0, corner.1).length();
        let magnitude = |v: Vec3| v.x.abs().max(v.y.abs()).max(v.z.abs());
        let polygon_coordinates = match accepted {
            Accepted::Piece(magnitude) => magnitude,
            _ => 0.0,
        };
        let coordinates = outline
            .iter()
            .fold(magnitude(camera.eye).max(polygon_coordinates), |m, &v| {
                m.max(magnitude(v))
            });
        let far = distances.iter().fold(0.0f64, |m, &d| m.max(d));
        let mu = 1e-9 * (coordinates + far) / plane_distance.min(near);
        let inner =
            if accepted != Accepted::Part && planes.len() == n && plane_distance > 0.0 && mu < 1e-2
            {
                mu * longest
            } else {
                f64::INFINITY
            };
        Silhouette::Convex(ConvexSilhouette {
            planes: Planes {
                first,
                len: planes.len() as u8,
            },
            eps: 1e-9 * longest,
            inner,
        })
    }
}

/// How much of the region inside a convex outline the polygon's inside
/// test accepts.
#[derive(Clone, Copy, PartialEq)]
enum Accepted {
    /// All of it: the outline is the polygon's own.
    All,
    /// All of it: the outline is a convex piece of the inside of a concave
    /// polygon ([`inner_piece`]) whose coordinates reach this magnitude.
    Piece(f64),
    /// Some of it: the outline bounds the polygon.
    Part,
}

/// How far the bounding octagon lies outside the outline's bounds,
/// relative to the largest coordinate: above 10^3 times the rounding of
/// the bounds and of a point the inside test accepts (`~8 eps` of it).
const OCTAGON_MARGIN: f64 = 1e-12;

/// The points of a polygon's plane over an octagon around its projected
/// outline: the outline's bounds along `u`, `v`, `u + v` and `u - v`, grown
/// by [`OCTAGON_MARGIN`]. A convex region holding every point the inside
/// test accepts, with at most [`MAX_SILHOUETTE_EDGES`] edges, for polygons
/// whose own outline is concave or has more edges (SPD's gear faces: 144
/// vertices); corners that coincide make edges the silhouette leaves out.
fn bounding_octagon(polygon: &Polygon) -> Vec<Vec3> {
    let points = polygon.projected();
    let grow = OCTAGON_MARGIN * largest_coordinate(points);
    let bounds = |f: fn((f64, f64)) -> f64| {
        let (lo, hi) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &p| {
                (lo.min(f(p)), hi.max(f(p)))
            });
        (lo - grow, hi + grow)
    };
    let (u0, u1) = bounds(|p| p.0);
    let (v0, v1) = bounds(|p| p.1);
    let (s0, s1) = bounds(|p| p.0 + p.1);
    let (d0, d1) = bounds(|p| p.0 - p.1);
    // Counter-clockwise from the bottom edge's right end: each corner where
    // two neighbouring bounds meet.
    [
        (d1 + v0, v0),
        (u1, u1 - d1),
        (u1, s1 - u1),
        (s1 - v1, v1),
        (d0 + v1, v1),
        (u0, u0 - d0),
        (u0, s0 - u0),
        (s0 - v0, v0),
    ]
    .into_iter()
    .map(|p| polygon.point_over(p))
    .collect()
}

/// The corners, in screen order, of the outline of a cone's bounding
/// frustum seen from the eye: the squares around its end circles (radii
/// grown by the octree's `margin` and 10^-9 of the cone's distance, which
/// also moves each square that far past its end along the axis), whose
/// convex hull holds the cone; of the eight corners, those on the hull of
/// their screen points, counter-clockwise. `None` when a corner does not
/// lie in front of the eye.
fn bounding_frustum_outline(camera: &Camera, cone: &Cone, margin: f64) -> Option<Vec<Vec3>> {
    let (base, apex) = (cone.base(), cone.apex());
    let axis = (apex - base).normalize();
    // Any two unit vectors perpendicular to the axis and to each other.
    let helper = if axis.x.abs() < 0.6 {
        Vec3::new(1.0, 0.0, 0.0)
    } else {
        Vec3::new(0.0, 1.0, 0.0)
    };
    let u = axis.cross(helper).normalize();
    let v = axis.cross(u);
    let distance = ((base + apex) * 0.5 - camera.eye).length();
    let grow = margin + 1e-9 * distance;
    let mut corners = Vec::with_capacity(8);
    for (centre, radius, outwards) in [
        (base, cone.base_radius(), -1.0),
        (apex, cone.apex_radius(), 1.0),
    ] {
        let centre = centre + axis * (outwards * grow);
        let r = radius + grow;
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let corner = centre + u * (a * r) + v * (b * r);
            corners.push((camera.project_direction(corner - camera.eye)?, corner));
        }
    }
    // Collinear points dropped.
    let screen: Vec<Point> = corners.iter().map(|&(p, _)| p).collect();
    let all: Vec<usize> = (0..corners.len()).collect();
    let hull = convex_hull(&screen, &all, 0.0);
    Some(hull.into_iter().map(|i| corners[i].1).collect())
}

/// A screen `x` interval `(lo, hi)`, empty when `lo > hi`.
pub type Span = (f64, f64);

const EMPTY_SPAN: Span = (f64::INFINITY, f64::NEG_INFINITY);

/// The intersection of two spans.
fn cut(a: Span, b: Span) -> Span {
    (a.0.max(b.0), a.1.min(b.1))
}

/// The `x` with `at_x0 + slope x >= 0`.
fn half_line(at_x0: f64, slope: f64) -> Span {
    let bound = -at_x0 / slope;
    if slope > 0.0 {
        (bound, f64::INFINITY)
    } else if slope < 0.0 {
        (f64::NEG_INFINITY, bound)
    } else if at_x0 >= 0.0 {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        EMPTY_SPAN
    }
}

/// The `x` of row `y` whose rays `d = forward + right x + up y` have
/// `(centre . d)^2 >= threshold |d|^2`: with `alpha + beta x = centre . d`,
/// the quadratic `a x^2 + 2 b x + c >= 0` below. `threshold` is that of a
/// sphere grown by a further 10^-7 of its distance (at least 10^-4 of it):
/// every ray the silhouette holds then has the quadratic at least
/// `~2 10^-7 r |centre| |d|^2` above zero, far above its coefficients'
/// rounding (`~40 eps |centre|^2 |d|^2`); the discriminant is raised above
/// its own rounding and the roots widened above theirs. Unbounded (the
/// cone opens sideways, `a` not well below zero): the whole row.
fn sphere_row(camera: &Camera, centre: Vec3, threshold: f64, y: f64) -> Span {
    const WHOLE_ROW: Span = (f64::NEG_INFINITY, f64::INFINITY);
    if threshold.is_nan() {
        return WHOLE_ROW;
    }
    let row = camera.forward + camera.up * y;
    let (alpha, beta) = (centre.dot(row), centre.dot(camera.right));
    let right2 = camera.right.length_squared();
    let a = beta * beta - threshold * right2;
    if a >= -1e-6 * (beta * beta + threshold.abs() * right2) {
        return WHOLE_ROW;
    }
    let b = alpha * beta - threshold * row.dot(camera.right);
    let c = alpha * alpha - threshold * row.length_squared();
    let scale = b * b + (a * c).abs();
    let disc = b * b - a * c + 1e-12 * scale;
    if disc < 0.0 {
        return EMPTY_SPAN;
    }
    let root = disc.sqrt();
    let grow = 1e-12 * (b.abs() + root) / -a;
    ((-b + root) / a - grow, (-b - root) / a + grow)
}

/// An axis-aligned screen rectangle, or the whole screen.
#[derive(Clone, Copy)]
pub struct ScreenRectangle {
    pub min: Point,
    pub max: Point,
}

impl ScreenRectangle {
    /// The smallest rectangle holding both.
    fn union(self, other: ScreenRectangle) -> ScreenRectangle {
        ScreenRectangle {
            min: (self.min.0.min(other.min.0), self.min.1.min(other.min.1)),
            max: (self.max.0.max(other.max.0), self.max.1.max(other.max.1)),
        }
    }

    /// The part of it within `other`.
    fn within(self, other: ScreenRectangle) -> ScreenRectangle {
        ScreenRectangle {
            min: (self.min.0.max(other.min.0), self.min.1.max(other.min.1)),
            max: (self.max.0.min(other.max.0), self.max.1.min(other.max.1)),
        }
    }

    /// Holds no point.
    const NOTHING: ScreenRectangle = ScreenRectangle {
        min: (f64::INFINITY, f64::INFINITY),
        max: (f64::NEG_INFINITY, f64::NEG_INFINITY),
    };

    /// Holds every point.
    const EVERYTHING: ScreenRectangle = ScreenRectangle {
        min: (f64::NEG_INFINITY, f64::NEG_INFINITY),
        max: (f64::INFINITY, f64::INFINITY),
    };

    /// The rectangle from `min` to `max` grown by `grow` on every side.
    #[inline]
    fn around(min: Point, max: Point, grow: f64) -> ScreenRectangle {
        ScreenRectangle {
            min: (min.0 - grow, min.1 - grow),
            max: (max.0 + grow, max.1 + grow),
        }
    }

    #[inline]
    pub fn contains(&self, p: Point) -> bool {
        self.min.0 <= p.0 && p.0 <= self.max.0 && self.min.1 <= p.1 && p.1 <= self.max.1
    }

    /// Whether it meets the rectangle from `lo` to `hi` grown by `eps`.
    #[inline]
    pub fn meets(&self, lo: Point, hi: Point, eps: f64) -> bool {
        !(self.max.0 < lo.0 - eps
            || self.min.0 > hi.0 + eps
            || self.max.1 < lo.1 - eps
            || self.min.1 > hi.1 + eps)
    }
}

/// The corners of the screen grown by a pixel, which holds every sample.
fn grown_screen(camera: &Camera) -> (Point, Point) {
    (
        camera.lattice_point(-1.0, camera.height as f64 + 1.0, 1),
        camera.lattice_point(camera.width as f64 + 1.0, -1.0, 1),
    )
}

/// The length of the longest direction `forward + right x + up y` of a
/// point of the grown screen (at one of its corners).
fn longest_direction(camera: &Camera) -> f64 {
    let (lo, hi) = grown_screen(camera);
    [lo, hi, (lo.0, hi.1), (hi.0, lo.1)]
        .iter()
        .fold(0.0f64, |m, p| m.max(camera.direction(p.0, p.1).length()))
}

/// A tolerance for screen coordinates up to these corners: far above their
/// rounding, like the beams' own.
fn slack(lo: Point, hi: Point) -> f64 {
    1e-9 * (1.0 + lo.0.abs().max(lo.1.abs()).max(hi.0.abs()).max(hi.1.abs()))
}

/// The screen rectangle holding the projection of `bounds`, grown by a
/// relative 10^-9, for the rays through screen points whose directions
/// `forward + right x + up y` are at most `longest` long.
///
/// A box reaching the eye plane is cut to its part at least `D / longest`
/// in front of the eye, `D` its distance from the eye (the whole screen
/// when that is 0): a ray of such a screen point that meets the box at
/// distance `t >= D` from the eye is there `t / |direction| >= D / longest`
/// in front of it. That part's corners are the box's corners beyond the cut
/// and the points where its edges cross it.
///
/// Each corner is projected as [`Camera::project_direction`] projects its
/// direction from the eye, to the bit: a corner's dot product with a camera
/// axis is the sum, in [`Vec3::dot`]'s order, of one of two products per
/// coordinate, and those six products per camera axis (and the four sums
/// of the first two coordinates) are computed once for all eight corners;
/// four corners at a time with AVX where the processor has it
/// ([`avx::screen_rectangle`], the same operations: the same rectangle to
/// the bit).
fn screen_rectangle(camera: &Camera, bounds: &Aabb, longest: f64) -> ScreenRectangle {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the processor has AVX.
        return unsafe { avx::screen_rectangle(camera, bounds, longest) };
    }
    corners_rectangle(camera, bounds, longest)
}

/// [`screen_rectangle`] corner by corner.
fn corners_rectangle(camera: &Camera, bounds: &Aabb, longest: f64) -> ScreenRectangle {
    let (near, far) = (bounds.min - camera.eye, bounds.max - camera.eye);
    // Corner `i` takes the upper bound on axis `k` where bit `k` of `i` is set.
    let dots = |axis: Vec3| -> [f64; 8] {
        let terms = |k: usize| [near[k] * axis[k], far[k] * axis[k]];
        let (x, y, z) = (terms(0), terms(1), terms(2));
        let xy = [x[0] + y[0], x[1] + y[0], x[0] + y[1], x[1] + y[1]];
        std::array::from_fn(|i| xy[i & 3] + z[i >> 2])
    };
    let (depth, right, up) = (dots(camera.forward), dots(camera.right), dots(camera.up));
    let (mut min, mut max) = (
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for i in 0..8 {
        if depth[i] <= 0.0 || depth[i].is_nan() {
            return cut_at_eye(camera, bounds, longest, [depth, right, up]);
        }
        let p = (right[i] / depth[i], up[i] / depth[i]);
        min = (min.0.min(p.0), min.1.min(p.1));
        max = (max.0.max(p.0), max.1.max(p.1));
    }
    ScreenRectangle::around(min, max, slack(min, max))
}

/// [`screen_rectangle`] of a box reaching the eye plane, from its corners'
/// depths and screen coordinates times depth.
#[cold]
fn cut_at_eye(
    camera: &Camera,
    bounds: &Aabb,
    longest: f64,
    [depth, right, up]: [[f64; 8]; 3],
) -> ScreenRectangle {
    let cut = bounds.distance_to(camera.eye) / longest * (1.0 - 1e-6);
    if cut <= 0.0 || cut.is_nan() || depth.iter().any(|d| d.is_nan()) {
        return ScreenRectangle::EVERYTHING;
    }
    let (mut min, mut max) = (
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    let mut add = |p: Point| {
        min = (min.0.min(p.0), min.1.min(p.1));
        max = (max.0.max(p.0), max.1.max(p.1));
    };
    for i in 0..8 {
        if depth[i] >= cut {
            add((right[i] / depth[i], up[i] / depth[i]));
        }
        // The edges from corner `i` to the corners one upper bound further.
        for j in (0..3).map(|k| i | 1 << k).filter(|&j| j != i) {
            if (depth[i] < cut) != (depth[j] < cut) {
                let s = (cut - depth[i]) / (depth[j] - depth[i]);
                let at = |v: &[f64; 8]| (v[i] + s * (v[j] - v[i])) / cut;
                add((at(&right), at(&up)));
            }
        }
    }
    if min.0 > max.0 {
        return ScreenRectangle::NOTHING;
    }
    // The crossings' rounding: a few units in the last place of the
    // corners' products, over `cut`.
    let magnitude = right.iter().chain(&up).fold(0.0f64, |m, v| m.max(v.abs()));
    ScreenRectangle::around(min, max, slack(min, max) + 1e-9 * magnitude / cut)
}

/// [`screen_rectangle`] with AVX: the eight corners in two vectors of four
/// (the lower and the upper `z`; lane `i` takes the upper `x` where bit 0
/// of `i` is set, the upper `y` where bit 1 is), each product and sum the
/// scalar one. (No intrinsics in closures: those would not inherit AVX,
/// and the intrinsics would not inline.)
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::{corners_rectangle, cut_at_eye, slack, Camera, ScreenRectangle};
    use crate::math::{Aabb, Vec3};
    use std::arch::x86_64::*;

    /// The eight corners' dot products with `axis`, from the corners'
    /// coordinates relative to the eye: `x` and `y` in their lanes, `z`
    /// lower and upper.
    #[inline(always)]
    unsafe fn dots(x: __m256d, y: __m256d, z: (f64, f64), axis: Vec3) -> [__m256d; 2] {
        let xy = _mm256_add_pd(
            _mm256_mul_pd(x, _mm256_set1_pd(axis.x)),
            _mm256_mul_pd(y, _mm256_set1_pd(axis.y)),
        );
        [
            _mm256_add_pd(xy, _mm256_set1_pd(z.0 * axis.z)),
            _mm256_add_pd(xy, _mm256_set1_pd(z.1 * axis.z)),
        ]
    }

    /// The eight corners' values of two vectors, corner `i` at `i`.
    #[inline(always)]
    unsafe fn lanes(v: [__m256d; 2]) -> [f64; 8] {
        let mut out = [0.0; 8];
        _mm256_storeu_pd(out.as_mut_ptr(), v[0]);
        _mm256_storeu_pd(out.as_mut_ptr().add(4), v[1]);
        out
    }

    /// The least and the greatest of the eight lanes of two vectors.
    #[inline(always)]
    unsafe fn extremes(v: __m256d, w: __m256d) -> (f64, f64) {
        let (low, high) = (_mm256_min_pd(v, w), _mm256_max_pd(v, w));
        let low = _mm_min_pd(_mm256_castpd256_pd128(low), _mm256_extractf128_pd(low, 1));
        let high = _mm_max_pd(_mm256_castpd256_pd128(high), _mm256_extractf128_pd(high, 1));
        (
            _mm_cvtsd_f64(_mm_min_sd(low, _mm_unpackhi_pd(low, low))),
            _mm_cvtsd_f64(_mm_max_sd(high, _mm_unpackhi_pd(high, high))),
        )
    }

    /// [`super::screen_rectangle`].
    ///
    /// # Safety
    /// The processor has AVX.
    #[target_feature(enable = "avx")]
    pub unsafe fn screen_rectangle(
        camera: &Camera,
        bounds: &Aabb,
        longest: f64,
    ) -> ScreenRectangle {
        let (near, far) = (bounds.min - camera.eye, bounds.max - camera.eye);
        let x = _mm256_set_pd(far.x, near.x, far.x, near.x);
        let y = _mm256_set_pd(far.y, far.y, near.y, near.y);
        let z = (near.z, far.z);
        let depth = dots(x, y, z, camera.forward);
        let (right, up) = (dots(x, y, z, camera.right), dots(x, y, z, camera.up));
        let zero = _mm256_setzero_pd();
        let ahead = _mm256_movemask_pd(_mm256_cmp_pd(depth[0], zero, _CMP_GT_OQ))
            & _mm256_movemask_pd(_mm256_cmp_pd(depth[1], zero, _CMP_GT_OQ));
        if ahead != 0b1111 {
            return cut_at_eye(
                camera,
                bounds,
                longest,
                [lanes(depth), lanes(right), lanes(up)],
            );
        }
        let xs = [
            _mm256_div_pd(right[0], depth[0]),
            _mm256_div_pd(right[1], depth[1]),
        ];
        let ys = [
            _mm256_div_pd(up[0], depth[0]),
            _mm256_div_pd(up[1], depth[1]),
        ];
        // A NaN (from infinite products) is skipped by the scalar minimum
        // and maximum, not by these: that rare box goes corner by corner.
        // Otherwise only the sign of a zero extreme may differ from the
        // scalar fold's, which growing by the slack (at least 1e-9) erases.
        let unordered = _mm256_or_pd(
            _mm256_cmp_pd(xs[0], xs[1], _CMP_UNORD_Q),
            _mm256_cmp_pd(ys[0], ys[1], _CMP_UNORD_Q),
        );
        if _mm256_movemask_pd(unordered) != 0 {
            return corners_rectangle(camera, bounds, longest);
        }
        let (x_min, x_max) = extremes(xs[0], xs[1]);
        let (y_min, y_max) = extremes(ys[0], ys[1]);
        let (min, max) = ((x_min, y_min), (x_max, y_max));
        ScreenRectangle::around(min, max, slack(min, max))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::octree::OctreeOptions;
    use crate::geometry::{Polygon, Sphere};
    use crate::random::SplitMix64;
    use crate::scene::View;

    /// A gear face of radii `size` and `1.3 size` around `c`, in the plane
    /// of `a` and `b` ([`super::super::inner_piece::gear`]).
    fn gear(c: Vec3, a: Vec3, b: Vec3, size: f64, teeth: usize) -> Vec<Vec3> {
        let normal = a.cross(b).normalize();
        let u = a.cross(normal).normalize() * size;
        let v = normal.cross(u);
        super::super::inner_piece::gear(teeth, 1.3, (0.0, 0.0))
            .into_iter()
            .map(|(x, y)| c + u * x + v * y)
            .collect()
    }

    /// A star of `n` vertices around `c` in the plane of `a` and `b`, at
    /// random radii up to `size` (concave: spikes and notches alternate at
    /// random; its silhouette is the octagon around it).
    fn star(rng: &mut SplitMix64, c: Vec3, a: Vec3, b: Vec3, size: f64, n: usize) -> Vec<Vec3> {
        let normal = a.cross(b).normalize();
        let u = a.cross(normal).normalize();
        let v = normal.cross(u);
        (0..n)
            .map(|i| {
                let angle = i as f64 / n as f64 * std::f64::consts::TAU;
                let r = size * rng.range(0.2, 1.0);
                c + u * (r * angle.cos()) + v * (r * angle.sin())
            })
            .collect()
    }

    /// A cone, cylinder or pointed cone of length up to `2 size` through
    /// `c`, in a random direction (`None` if degenerate).
    fn random_cone(rng: &mut SplitMix64, c: Vec3, size: f64) -> Option<Primitive> {
        let half = rng.direction() * (size * rng.range(0.1, 1.0));
        let base_radius = size * rng.range(0.02, 0.5);
        let apex_radius = match rng.below(3) {
            0 => base_radius,
            1 => 0.0,
            _ => size * rng.range(0.02, 0.5),
        };
        Cone::new(c - half, base_radius, c + half, apex_radius)
            .ok()
            .map(Primitive::Cone)
    }

    /// `(min, max)` corners of the bounding box of some points.
    fn bounding_box(points: impl Iterator<Item = Point>) -> (Point, Point) {
        points.fold(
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
        )
    }

    #[test]
    fn screen_rectangles_project_every_corner_as_the_camera_does() {
        let mut rng = SplitMix64(41);
        let (mut cameras, mut cut_boxes, mut seen_points) = (0, 0, 0);
        while cameras < 20 {
            let (from, at) = (rng.in_cube(4.0), rng.in_cube(1.0));
            let Some(camera) = random_camera(from, at, &mut rng) else {
                continue;
            };
            let longest = longest_direction(&camera);
            cameras += 1;
            for _ in 0..200 {
                let (a, b) = (rng.in_cube(3.0), rng.in_cube(3.0));
                let bounds = Aabb::new(a.min(b), a.max(b));
                let corners: Option<Vec<Point>> = (0..8)
                    .map(|i| camera.project_direction(box_corner(&bounds, i) - camera.eye))
                    .collect();
                let got = screen_rectangle(&camera, &bounds, longest);
                let bits =
                    |r: ScreenRectangle| [r.min.0, r.min.1, r.max.0, r.max.1].map(f64::to_bits);
                match corners {
                    None => {
                        // Reaching the eye plane: every point of the box
                        // seen through the grown screen is inside, points
                        // of its faces, edges and corners among them.
                        cut_boxes += usize::from(got.min.0 > f64::NEG_INFINITY);
                        for _ in 0..100 {
                            let coordinate =
                                |rng: &mut SplitMix64, lo: f64, hi: f64| match rng.below(4) {
                                    0 => lo,
                                    1 => hi,
                                    _ => rng.range(lo, hi),
                                };
                            let q = Vec3::new(
                                coordinate(&mut rng, bounds.min.x, bounds.max.x),
                                coordinate(&mut rng, bounds.min.y, bounds.max.y),
                                coordinate(&mut rng, bounds.min.z, bounds.max.z),
                            );
                            let Some(p) = camera.project_direction(q - camera.eye) else {
                                continue;
                            };
                            if camera.direction(p.0, p.1).length() <= longest {
                                seen_points += 1;
                                assert!(got.contains(p), "{bounds:?} {q:?}");
                            }
                        }
                    }
                    Some(corners) => {
                        let (lo, hi) = bounding_box(corners.into_iter());
                        let expected = ScreenRectangle::around(lo, hi, slack(lo, hi));
                        assert_eq!(bits(got), bits(expected), "{bounds:?}");
                    }
                }
            }
        }
        assert!(cut_boxes > 150, "{cut_boxes} boxes cut at the eye");
        assert!(seen_points > 3000, "{seen_points} points of them seen");
    }

    /// Spheres, triangles, tilted squares, L shapes, stars and cones around
    /// the origin.
    fn objects(rng: &mut SplitMix64) -> Vec<Primitive> {
        let mut objects = Vec::new();
        for i in 0..90 {
            let c = rng.in_cube(3.0);
            let (a, b) = (rng.direction(), rng.direction());
            let size = rng.range(0.05, 1.5);
            let vertices = match i % 6 {
                0 => {
                    objects.push(Primitive::Sphere(Sphere::new(c, size * 0.5)));
                    continue;
                }
                5 => {
                    objects.extend(random_cone(rng, c, size));
                    continue;
                }
                1 => vec![c, c + a * size, c + b * size],
                2 => {
                    let n = a.cross(b).normalize();
                    let u = a.cross(n).normalize() * size;
                    let v = n.cross(u);
                    vec![c - u - v, c + u - v, c + u + v, c - u + v]
                }
                4 if rng.below(2) == 0 => star(rng, c, a, b, size, 40),
                4 => gear(c, a, b, size * 0.5, 36),
                _ => {
                    // An L, concave at its inner corner.
                    let n = a.cross(b).normalize();
                    let u = a.cross(n).normalize() * size;
                    let v = n.cross(u);
                    vec![
                        c,
                        c + u * 2.0,
                        c + u * 2.0 + v,
                        c + u + v,
                        c + u + v * 2.0,
                        c + v * 2.0,
                    ]
                }
            };
            if let Ok(p) = Polygon::new(vertices, None) {
                objects.push(Primitive::Polygon(p));
            }
        }
        objects
    }

    /// A 32x32 camera from `from` towards `at` (random up and angle) and the
    /// view of `objects` from it, `None` if the camera is degenerate.
    fn view_of(
        objects: &[Primitive],
        from: Vec3,
        at: Vec3,
        rng: &mut SplitMix64,
    ) -> Option<(Camera, CameraView)> {
        let camera = random_camera(from, at, rng)?;
        let tree = Octree::build(objects, OctreeOptions::default());
        let cells = BeamCells::new(&tree, 16);
        let culling = CameraView::new(&camera, objects, &tree, &cells);
        Some((camera, culling))
    }

    /// AVX's rectangles are the corner-by-corner ones to the bit: boxes
    /// in front, flat, reaching the eye plane, at scales from 1e-150 to
    /// 1e300, and near the largest floats, where products and sums
    /// overflow and a corner's projection is NaN (the scalar path's).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn screen_rectangles_with_avx_are_the_corner_by_corner_ones() {
        if !std::arch::is_x86_feature_detected!("avx") {
            return;
        }
        let mut rng = SplitMix64(43);
        let (mut boxes, mut nan_corners) = (0, 0);
        while boxes < 20_000 {
            let (scale, reach) = [
                (1.0, 3.0),
                (1e-150, 3.0),
                (1e150, 3.0),
                (1e300, 3.0),
                (1e308, 1.7),
            ][rng.below(5)];
            let (from, at) = (rng.in_cube(1.0) * scale, rng.in_cube(1.0) * scale);
            let Some(camera) = random_camera(from, at, &mut rng) else {
                continue;
            };
            let longest = longest_direction(&camera);
            for _ in 0..100 {
                let (a, mut b) = (rng.in_cube(reach) * scale, rng.in_cube(reach) * scale);
                if rng.below(8) == 0 {
                    b.z = a.z;
                }
                let bounds = Aabb::new(a.min(b), a.max(b));
                let corners = (0..8).map(|i| box_corner(&bounds, i) - camera.eye);
                let ahead = corners.clone().all(|d| camera.forward.dot(d) > 0.0);
                nan_corners += usize::from(
                    ahead
                        && corners.clone().any(|d| {
                            let depth = camera.forward.dot(d);
                            (camera.right.dot(d) / depth).is_nan()
                                || (camera.up.dot(d) / depth).is_nan()
                        }),
                );
                let bits =
                    |r: ScreenRectangle| [r.min.0, r.min.1, r.max.0, r.max.1].map(f64::to_bits);
                // SAFETY: the processor has AVX.
                let avx = unsafe { avx::screen_rectangle(&camera, &bounds, longest) };
                let expected = corners_rectangle(&camera, &bounds, longest);
                assert_eq!(bits(avx), bits(expected), "{bounds:?} {camera:?}");
                boxes += 1;
            }
        }
        assert!(nan_corners > 20, "{nan_corners} boxes with a NaN corner");
    }

    /// Corner `i` of `bounds`: the upper bound on axis `k` where bit `k` of
    /// `i` is set (the corner order of `screen_rectangle`).
    fn box_corner(bounds: &Aabb, i: usize) -> Vec3 {
        let pick = |k: usize| {
            if i & 1 << k != 0 {
                bounds.max[k]
            } else {
                bounds.min[k]
            }
        };
        Vec3::new(pick(0), pick(1), pick(2))
    }

    /// A 32x32 camera from `from` towards `at`, random up and angle; `None`
    /// if degenerate.
    fn random_camera(from: Vec3, at: Vec3, rng: &mut SplitMix64) -> Option<Camera> {
        let view = View {
            from,
            at,
            up: rng.direction(),
            angle_degrees: rng.range(10.0, 150.0),
            hither: 0.0,
            width: 32,
            height: 32,
        };
        Camera::from_view(&view).ok()
    }

    /// The last point towards `outside` from `inside` (where `holds` is
    /// true) at which `holds` still is, by 80 bisections.
    fn last_holding(mut inside: Point, mut outside: Point, holds: impl Fn(Point) -> bool) -> Point {
        for _ in 0..80 {
            let mid = ((inside.0 + outside.0) / 2.0, (inside.1 + outside.1) / 2.0);
            if holds(mid) {
                inside = mid;
            } else {
                outside = mid;
            }
        }
        inside
    }

    /// A sphere enclosing the eye, its centre a subnormal distance away
    /// (whose reciprocal overflows): never culled.
    #[test]
    fn sphere_a_subnormal_distance_from_the_eye_is_never_culled() {
        let centre = Vec3::new(1e-310, 0.0, 0.0);
        let objects = vec![Primitive::Sphere(Sphere::new(centre, 100.0))];
        let mut rng = SplitMix64(1);
        let at = Vec3::new(0.0, 0.0, -1.0);
        let (camera, culling) = view_of(&objects, Vec3::ZERO, at, &mut rng).expect("a camera");
        for b in 0..32 {
            for a in 0..32 {
                let p = camera.lattice_point(a as f64 + 0.5, b as f64 + 0.5, 1);
                assert_ne!(culling.coverage(0, p), Coverage::Outside, "{p:?}");
            }
        }
    }

    /// At the very edge of where a polygon's coverage is `Inside` (found by
    /// bisection towards points that are not), the plane's `t` is still the
    /// intersection test's answer: for triangles, quads and gear faces (a
    /// convex piece of their inside) seen from near and far, at grazing
    /// angles and far from the origin.
    #[test]
    fn surely_inside_holds_up_to_its_edge() {
        let (mut edges_found, mut gear_edges) = (0, 0);
        for seed in 0..600u64 {
            let mut rng = SplitMix64(seed);
            let offset = Vec3::splat([0.0, 1e3, 1e6][seed as usize / 3 % 3]);
            let (a, b) = (rng.direction(), rng.direction());
            let c = offset + rng.in_cube(0.5);
            let size = rng.range(0.01, 2.0);
            let n = a.cross(b).normalize();
            let vertices = match seed % 3 {
                0 => vec![c, c + a * size, c + b * size],
                1 => {
                    let u = a.cross(n).normalize() * size;
                    let v = n.cross(u);
                    vec![c - u - v, c + u - v, c + u + v, c - u + v]
                }
                _ => gear(c, a, b, size, 36),
            };
            let Ok(polygon) = Polygon::new(vertices.clone(), None) else {
                continue;
            };
            let objects = vec![Primitive::Polygon(polygon)];
            // Eyes near and far; every fourth one almost in the plane.
            let mut from = c + rng.direction() * rng.range(0.05, 50.0) * size;
            if seed % 4 == 1 {
                from = from - n * (n.dot(from - c) * (1.0 - 1e-4));
            }
            let Some((camera, culling)) = view_of(&objects, from, c, &mut rng) else {
                continue;
            };
            let centre = camera.lattice_point(16.0, 16.0, 1);
            let reach = camera.lattice_point(0.0, 0.0, 1);
            // Towards random directions, and past every vertex (the corners
            // of a gear's piece among them, where its edges leave the
            // outline's).
            let random = (0..20).map(|_| {
                let angle = rng.range(0.0, std::f64::consts::TAU);
                (
                    centre.0 + (reach.0 - centre.0).abs() * 2.0 * angle.cos(),
                    centre.1 + (reach.1 - centre.1).abs() * 2.0 * angle.sin(),
                )
            });
            let corners = vertices.iter().filter_map(|&v| {
                let p = camera.project_direction(v - camera.eye)?;
                Some((
                    centre.0 + (p.0 - centre.0) * 1.2,
                    centre.1 + (p.1 - centre.1) * 1.2,
                ))
            });
            let targets: Vec<Point> = random.chain(corners).collect();
            for far in targets {
                let surely_inside = |p: Point| culling.coverage(0, p) == Coverage::Inside;
                if !surely_inside(centre) || surely_inside(far) {
                    continue;
                }
                let inside = last_holding(centre, far, surely_inside);
                edges_found += 1;
                gear_edges += usize::from(seed % 3 == 2);
                let ray = camera.primary_ray(inside.0, inside.1);
                let t = objects[0].intersect(&ray).map(f64::to_bits);
                assert!(t.is_some(), "seed {seed}: no hit at {inside:?}");
                assert_eq!(
                    objects[0]
                        .intersect_inside_outline(ray.origin, ray.dir, (ray.t_min, ray.t_max))
                        .map(f64::to_bits),
                    t,
                    "seed {seed}"
                );
            }
        }
        assert!(edges_found > 1000, "{edges_found} edges found");
        assert!(
            gear_edges > 10_000,
            "{gear_edges} edges of gear pieces found"
        );
    }

    /// Along screen rows, the last points whose rays still hit a sphere or
    /// a polygon (found by bisection between hits and misses) lie in the
    /// row's span: near and far eyes, large coordinates, wide angles.
    #[test]
    fn row_spans_hold_every_hit_to_its_edge() {
        let mut edges_found = 0;
        for seed in 0..1000u64 {
            let mut rng = SplitMix64(seed);
            let offset = Vec3::splat([0.0, 1e3, 1e5][seed as usize % 3]);
            let c = offset + rng.in_cube(0.5);
            let size = rng.range(0.01, 2.0);
            let object = if seed % 4 == 0 {
                Primitive::Sphere(Sphere::new(c, size))
            } else if seed % 4 == 3 {
                match random_cone(&mut rng, c, size) {
                    Some(cone) => cone,
                    None => continue,
                }
            } else {
                let (a, b) = (rng.direction(), rng.direction());
                let vertices = if seed % 4 == 1 {
                    vec![c, c + a * size, c + b * size]
                } else {
                    star(&mut rng, c, a, b, size, 24)
                };
                match Polygon::new(vertices, None) {
                    Ok(p) => Primitive::Polygon(p),
                    Err(_) => continue,
                }
            };
            let objects = vec![object];
            let from = c + rng.direction() * size * rng.range(1.2, 30.0);
            let at = c + rng.in_cube(size * 0.3);
            let Some((camera, culling)) = view_of(&objects, from, at, &mut rng) else {
                continue;
            };
            let hits = |p: Point| {
                objects[0]
                    .intersect(&camera.primary_ray(p.0, p.1))
                    .is_some()
            };
            let (left, top) = camera.lattice_point(0.0, 0.0, 1);
            let (right, bottom) = camera.lattice_point(32.0, 32.0, 1);
            for row in 0..16 {
                let y = top + (bottom - top) * (row as f64 + rng.range(0.0, 1.0)) / 16.0;
                let xs: Vec<f64> = (0..=200)
                    .map(|i| left + (right - left) * i as f64 / 200.0)
                    .collect();
                let (maybe, _) = culling.row_spans(0, y);
                for pair in xs.windows(2) {
                    let (a, b) = ((pair[0], y), (pair[1], y));
                    let (hit, miss) = match (hits(a), hits(b)) {
                        (true, false) => (a, b),
                        (false, true) => (b, a),
                        _ => continue,
                    };
                    let hit = last_holding(hit, miss, hits).0;
                    edges_found += 1;
                    assert!(
                        maybe.0 <= hit && hit <= maybe.1,
                        "seed {seed} row {row}: {hit} outside {maybe:?}"
                    );
                }
            }
        }
        assert!(edges_found > 2000, "{edges_found} edges found");
    }

    /// Every sample whose primary ray hits an object is inside its rectangle
    /// and silhouette, at or past its distance; one surely inside a polygon's
    /// outline gets the intersection test's own answer from its plane alone.
    #[test]
    fn culling_never_rejects_a_hit() {
        let (mut hits, mut inside) = (0, 0);
        for seed in 0..12u64 {
            let mut rng = SplitMix64(seed);
            let objects = objects(&mut rng);
            let tree = Octree::build(&objects, OctreeOptions::default());
            let cells = BeamCells::new(&tree, 16);
            let from = if seed % 3 == 0 {
                rng.in_cube(2.0)
            } else {
                rng.direction() * rng.range(4.0, 12.0)
            };
            let view = View {
                from,
                at: rng.in_cube(1.0),
                up: rng.direction(),
                angle_degrees: rng.range(20.0, 120.0),
                hither: 0.0,
                width: 48,
                height: 40,
            };
            let Ok(camera) = Camera::from_view(&view) else {
                continue;
            };
            let culling = CameraView::new(&camera, &objects, &tree, &cells);
            assert!(culling.is_for(&camera));
            for b in 0..view.height {
                for a in 0..view.width {
                    let p = camera.lattice_point(a as f64 + 0.5, b as f64 + 0.5, 1);
                    let ray = camera.primary_ray(p.0, p.1);
                    for (o, object) in objects.iter().enumerate() {
                        if culling.coverage(o, p) == Coverage::Inside {
                            inside += 1;
                            let fast = object.intersect_inside_outline(
                                ray.origin,
                                ray.dir,
                                (ray.t_min, ray.t_max),
                            );
                            assert_eq!(
                                fast.map(f64::to_bits),
                                object.intersect(&ray).map(f64::to_bits),
                                "seed {seed} object {o}"
                            );
                        }
                        let (maybe, inside_row) = culling.row_spans(o, p.1);
                        if inside_row.0 <= p.0 && p.0 <= inside_row.1 {
                            assert_eq!(
                                object
                                    .intersect_inside_outline(
                                        ray.origin,
                                        ray.dir,
                                        (ray.t_min, ray.t_max)
                                    )
                                    .map(f64::to_bits),
                                object.intersect(&ray).map(f64::to_bits),
                                "seed {seed} object {o}"
                            );
                        }
                        if let Some(t) = object.intersect(&ray) {
                            hits += 1;
                            assert!(maybe.0 <= p.0 && p.0 <= maybe.1, "seed {seed} object {o}");
                            assert!(culling.rectangles[o].contains(p), "seed {seed} object {o}");
                            let coverage = culling.coverage(o, p);
                            assert_ne!(coverage, Coverage::Outside, "seed {seed} object {o}");
                            assert!(culling.near[o] <= t, "seed {seed} object {o}");
                        }
                    }
                }
            }
            // The silhouettes do cull: some object is rejected somewhere.
            let rejected =
                (0..objects.len()).any(|o| culling.coverage(o, (0.0, 0.0)) == Coverage::Outside);
            assert!(rejected || objects.is_empty(), "seed {seed}");
        }
        assert!(hits > 5000, "{hits} hits");
        assert!(inside > 2000, "{inside} samples surely inside");
    }
}
