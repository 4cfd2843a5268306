//! Polygons, convex or concave, and polygonal patches.
//!
//! The plane is the one through the first vertex with Newell's normal, so
//! the polygon of vertices that are not coplanar (which NFF allows) is the
//! plane's region over their projected outline, whose corners
//! ([`Polygon::accepted_corners`]) the bounding box holds as well as the
//! vertices. A ray meets the polygon's plane at one `t`; the hit counts when the point,
//! projected onto the coordinate plane that drops the normal's dominant axis,
//! lies inside the polygon by the even–odd crossing rule (Haines, "Point in
//! Polygon Strategies", Graphics Gems IV, 1994). The crossing rule is right for
//! concave polygons, which the SPD gears contain; a triangle fan would not be.
//! A point exactly on an edge or a vertex is inside or not by the rule's own
//! arithmetic ([`edge_bands::crosses`]). Polygons of many vertices look the point's
//! cell up, or test only the edges of its band ([`edge_bands`]), which is
//! the same decision bit for bit, so every method (brute force too) gets the same answer.
//!
//! Patches (`pp`) carry one normal per vertex. For shading the polygon is
//! split by ear clipping (Meisters 1975) and the normal interpolated with
//! barycentric weights inside the triangle that holds the point.
//!
//! Invariants: at least three vertices, non-zero area (Newell's normal is
//! non-zero), unit `normal`, for patches non-zero vertex normals, and
//! `bounds` holding the vertices and the accepted corners.

use super::edge_bands::{self, EdgeBands};
use crate::math::{Aabb, Ray, Vec3};

#[derive(Clone, Debug)]
pub struct Polygon {
    vertices: Vec<Vec3>,
    /// Vertices projected onto the plane of axes `(u_axis, v_axis)`.
    projected: Vec<(f64, f64)>,
    normal: Vec3,
    plane_offset: f64,
    u_axis: usize,
    v_axis: usize,
    bounds: Aabb,
    vertex_normals: Option<Vec<Vec3>>,
    /// Ear-clipping triangulation (indices into `vertices`), only for patches.
    triangles: Vec<[usize; 3]>,
    /// The edges by bands of `v`, for polygons of many vertices.
    bands: Option<Box<EdgeBands>>,
}

/// Why a polygon could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum PolygonDefect {
    /// All vertices on one line (or one point).
    ZeroArea,
    /// Vertices that span a plane, around an outline that crosses itself so
    /// that its loops cancel (a symmetric bow-tie): no normal can be had.
    SelfIntersecting,
    ZeroVertexNormal,
}

impl Polygon {
    /// A polygon over `vertices` (counter-clockwise seen from the front), with
    /// optional per-vertex normals for a patch.
    pub fn new(
        vertices: Vec<Vec3>,
        vertex_normals: Option<Vec<Vec3>>,
    ) -> Result<Polygon, PolygonDefect> {
        let newell = newell_normal(&vertices);
        let bounds = Aabb::from_points(vertices.iter().copied());
        // Lengths and areas measured at their own scales (so that tiny and
        // huge polygons are judged as unit ones are), an area negligible
        // against the box's diagonal squared unless `area / scale > 1e-12
        // scale`.
        let scale = if bounds.is_empty() {
            0.0
        } else {
            bounds.extent().scaled_length()
        };
        let substantial = |area: Vec3| scale > 0.0 && area.scaled_length() / scale > 1e-12 * scale;
        if vertices.len() < 3 || !substantial(newell) || !newell.is_finite() {
            // Off the line from the first vertex to the farthest one?
            let first = vertices.first().copied().unwrap_or(Vec3::ZERO);
            let far = vertices
                .iter()
                .map(|&v| v - first)
                .fold(Vec3::ZERO, |a, d| {
                    if d.scaled_length() > a.scaled_length() {
                        d
                    } else {
                        a
                    }
                });
            let spans_a_plane = vertices
                .iter()
                .any(|&v| substantial((v - first).cross(far)));
            return Err(
                if vertices.len() >= 4 && spans_a_plane && newell.is_finite() {
                    PolygonDefect::SelfIntersecting
                } else {
                    PolygonDefect::ZeroArea
                },
            );
        }
        // Newell's vector is the area's: its squares overflow for
        // coordinates above about 1e77 and underflow below about 1e-77.
        let normal = newell.scaled_normalize();
        let drop = normal.dominant_axis();
        let (u_axis, v_axis) = ((drop + 1) % 3, (drop + 2) % 3);
        let projected: Vec<(f64, f64)> = vertices.iter().map(|v| (v[u_axis], v[v_axis])).collect();
        let vertex_normals = match vertex_normals {
            Some(ns) => {
                if ns.iter().any(|n| n.scaled_length() == 0.0) {
                    return Err(PolygonDefect::ZeroVertexNormal);
                }
                Some(ns.into_iter().map(Vec3::scaled_normalize).collect())
            }
            None => None,
        };
        let triangles = if vertex_normals.is_some() {
            ear_clip(&projected)
        } else {
            Vec::new()
        };
        let mut polygon = Polygon {
            bands: EdgeBands::new(&projected).map(Box::new),
            plane_offset: normal.dot(vertices[0]),
            vertices,
            projected,
            normal,
            u_axis,
            v_axis,
            bounds,
            vertex_normals,
            triangles,
        };
        // The region the inside test accepts leaves the vertices' box when
        // they are not coplanar: the box holds both, so that every hit
        // lies in it.
        polygon.bounds = bounds.union(&Aabb::from_points(polygon.accepted_corners()));
        Ok(polygon)
    }

    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices
    }

    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    /// The vertices projected onto the plane the inside test works in.
    pub fn projected(&self) -> &[(f64, f64)] {
        &self.projected
    }

    /// The polygon split into triangles by ear clipping (indices into
    /// [`Polygon::vertices`]), for renderers that only take triangles.
    pub fn triangles(&self) -> Vec<[usize; 3]> {
        if self.vertex_normals.is_some() {
            self.triangles.clone()
        } else {
            ear_clip(&self.projected)
        }
    }

    pub fn has_vertex_normals(&self) -> bool {
        self.vertex_normals.is_some()
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<f64> {
        self.intersect_along(ray.origin, ray.dir, (ray.t_min, ray.t_max))
    }

    /// [`Polygon::intersect`] of the ray from `origin` along `dir` with `t`
    /// in `range` (no inverse direction needed).
    #[inline]
    pub fn intersect_along(&self, origin: Vec3, dir: Vec3, range: (f64, f64)) -> Option<f64> {
        let t = self.plane_hit_along(origin, dir, range)?;
        let p = origin + dir * t;
        self.contains_projected(p[self.u_axis], p[self.v_axis])
            .then_some(t)
    }

    /// The `t` in `range` where the ray from `origin` along `dir` meets the
    /// polygon's plane: [`Polygon::intersect`] without its inside test.
    #[inline]
    pub fn plane_hit_along(&self, origin: Vec3, dir: Vec3, range: (f64, f64)) -> Option<f64> {
        let denom = self.normal.dot(dir);
        if denom == 0.0 {
            return None;
        }
        let t = (self.plane_offset - self.normal.dot(origin)) / denom;
        (t > range.0 && t < range.1).then_some(t)
    }

    /// The distance of `point` from the polygon's plane.
    pub fn plane_distance(&self, point: Vec3) -> f64 {
        (self.normal.dot(point) - self.plane_offset).abs()
    }

    /// Even–odd crossing test of the projected point against the projected
    /// polygon: over the point's band of edges when the polygon has them.
    #[inline]
    fn contains_projected(&self, pu: f64, pv: f64) -> bool {
        match &self.bands {
            Some(bands) => bands.contains(&self.projected, pu, pv),
            None => edge_bands::crosses_all(&self.projected, pu, pv),
        }
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The point of the polygon's plane over `(u, v)` of the plane the
    /// inside test works in. Over the projected vertices these are the
    /// corners of the region [`Polygon::intersect`] accepts (the vertices
    /// themselves when the polygon is planar).
    pub fn point_over(&self, (u, v): (f64, f64)) -> Vec3 {
        let drop = (self.u_axis + 2) % 3;
        let w = (self.plane_offset - self.normal[self.u_axis] * u - self.normal[self.v_axis] * v)
            / self.normal[drop];
        Vec3::ZERO
            .with_axis(self.u_axis, u)
            .with_axis(self.v_axis, v)
            .with_axis(drop, w)
    }

    /// The corners of the region [`Polygon::intersect`] accepts: the
    /// plane's points over the projected vertices ([`Polygon::point_over`]),
    /// the vertices themselves, within rounding, when they are coplanar
    /// (NFF does not require it).
    pub fn accepted_corners(&self) -> impl Iterator<Item = Vec3> + '_ {
        self.projected.iter().map(|&q| self.point_over(q))
    }

    pub fn normal_at(&self, point: Vec3) -> Vec3 {
        let Some(normals) = &self.vertex_normals else {
            return self.normal;
        };
        let p = (point[self.u_axis], point[self.v_axis]);
        let mut best = (f64::NEG_INFINITY, Vec3::ZERO);
        for tri in &self.triangles {
            let w = barycentric(
                p,
                self.projected[tri[0]],
                self.projected[tri[1]],
                self.projected[tri[2]],
            );
            let worst = w[0].min(w[1]).min(w[2]);
            if worst > best.0 {
                let n = normals[tri[0]] * w[0] + normals[tri[1]] * w[1] + normals[tri[2]] * w[2];
                best = (worst, n);
            }
            if worst >= 0.0 {
                break;
            }
        }
        if best.1.length() > 0.0 {
            best.1.normalize()
        } else {
            self.normal
        }
    }
}

/// Newell's normal: twice the vector area, robust for non-convex polygons.
fn newell_normal(vertices: &[Vec3]) -> Vec3 {
    let mut n = Vec3::ZERO;
    for (i, &cur) in vertices.iter().enumerate() {
        let next = vertices[(i + 1) % vertices.len()];
        n += Vec3::new(
            (cur.y - next.y) * (cur.z + next.z),
            (cur.z - next.z) * (cur.x + next.x),
            (cur.x - next.x) * (cur.y + next.y),
        );
    }
    n
}

fn barycentric(p: (f64, f64), a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> [f64; 3] {
    let area = edge_bands::orient(a, b, c);
    if area == 0.0 {
        return [f64::NEG_INFINITY; 3];
    }
    [
        edge_bands::orient(p, b, c) / area,
        edge_bands::orient(a, p, c) / area,
        edge_bands::orient(a, b, p) / area,
    ]
}

/// Ear clipping of a simple 2D polygon into `n - 2` triangles.
fn ear_clip(points: &[(f64, f64)]) -> Vec<[usize; 3]> {
    let signed_area: f64 = (0..points.len())
        .map(|i| {
            let (a, b) = (points[i], points[(i + 1) % points.len()]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum();
    let mut ring: Vec<usize> = (0..points.len()).collect();
    if signed_area < 0.0 {
        ring.reverse();
    }
    let mut triangles = Vec::with_capacity(points.len().saturating_sub(2));
    while ring.len() > 3 {
        let n = ring.len();
        let ear = (0..n).find(|&i| {
            let (a, b, c) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
            edge_bands::orient(points[a], points[b], points[c]) > 0.0
                && ring.iter().all(|&k| {
                    k == a || k == b || k == c || {
                        let w = barycentric(points[k], points[a], points[b], points[c]);
                        w.iter().any(|&x| x < 0.0)
                    }
                })
        });
        // A polygon with no strictly convex ear is degenerate in its projection;
        // clip the first vertex so the loop always ends.
        let i = ear.unwrap_or(0);
        triangles.push([ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]]);
        ring.remove(i);
    }
    triangles.push([ring[0], ring[1], ring[2]]);
    triangles
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(o: Vec3, d: Vec3) -> Ray {
        Ray::new(o, d, 0.0, f64::INFINITY)
    }

    fn square() -> Polygon {
        Polygon::new(
            vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            None,
        )
        .unwrap()
    }

    /// A quadrilateral whose vertices leave its plane: every point it is
    /// hit at lies in its box (the accepted region's corners leave the
    /// vertices' own box along the plane's normal).
    #[test]
    fn the_box_holds_every_hit_of_a_polygon_off_its_plane() {
        let quad = Polygon::new(
            vec![
                Vec3::new(0.0, 0.0, 0.47),
                Vec3::new(1.0, 0.0, 0.5),
                Vec3::new(1.0, 1.0, 0.5),
                Vec3::new(0.0, 1.0, -0.49),
            ],
            None,
        )
        .unwrap();
        let vertex_box = Aabb::from_points(quad.vertices().iter().copied());
        let mut rng = crate::random::SplitMix64(5);
        let (mut hits, mut outside_vertex_box) = (0, 0);
        for _ in 0..20_000 {
            let origin = rng.in_cube(3.0);
            let target = Vec3::new(rng.range(0.0, 1.0), rng.range(0.0, 1.0), 0.0);
            let r = ray(origin, (target - origin).normalize());
            if let Some(t) = quad.intersect(&r) {
                hits += 1;
                let p = r.at(t);
                assert!(quad.bounds().expanded(1e-12).contains(p), "{p:?}");
                outside_vertex_box += usize::from(!vertex_box.contains(p));
            }
        }
        assert!(
            hits > 1000 && outside_vertex_box > 100,
            "{hits} hits, {outside_vertex_box} outside"
        );
    }

    #[test]
    fn hit_miss_back_side_and_parallel() {
        let p = square();
        let down = Vec3::new(0.0, 0.0, -1.0);
        assert_eq!(p.intersect(&ray(Vec3::new(0.5, 0.5, 2.0), down)), Some(2.0));
        assert_eq!(
            p.intersect(&ray(Vec3::new(0.5, 0.5, -2.0), -down)),
            Some(2.0)
        );
        assert!(p.intersect(&ray(Vec3::new(1.5, 0.5, 2.0), down)).is_none());
        // A ray in a direction parallel to the plane never hits.
        assert!(p
            .intersect(&ray(Vec3::new(-1.0, 0.5, 0.0), Vec3::new(1.0, 0.0, 0.0)))
            .is_none());
        assert!(p
            .intersect(&ray(Vec3::new(-1.0, 0.5, 1.0), Vec3::new(1.0, 0.0, 0.0)))
            .is_none());
    }

    #[test]
    fn concave_polygon_notch_is_empty() {
        // A "U": the notch between the arms must not be hit (a fan from vertex 0 would hit it).
        let u = Polygon::new(
            [
                (0.0, 0.0),
                (3.0, 0.0),
                (3.0, 3.0),
                (2.0, 3.0),
                (2.0, 1.0),
                (1.0, 1.0),
                (1.0, 3.0),
                (0.0, 3.0),
            ]
            .iter()
            .map(|&(x, y)| Vec3::new(x, y, 0.0))
            .collect(),
            None,
        )
        .unwrap();
        let down = Vec3::new(0.0, 0.0, -1.0);
        assert!(u.intersect(&ray(Vec3::new(1.5, 2.0, 1.0), down)).is_none());
        assert!(u.intersect(&ray(Vec3::new(0.5, 2.0, 1.0), down)).is_some());
        assert!(u.intersect(&ray(Vec3::new(1.5, 0.5, 1.0), down)).is_some());
    }

    #[test]
    fn zero_area_is_a_defect() {
        let line = vec![
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
        ];
        assert_eq!(
            Polygon::new(line, None).unwrap_err(),
            PolygonDefect::ZeroArea
        );
    }

    #[test]
    fn patch_normals_interpolate() {
        let v = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let n = vec![
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(0.0, 0.0, 1.0),
        ];
        let p = Polygon::new(v, Some(n)).unwrap();
        assert_eq!(p.normal_at(Vec3::ZERO), Vec3::new(0.0, 0.0, 1.0));
        let mid = p.normal_at(Vec3::new(0.5, 0.0, 0.0));
        assert!(mid.x > 0.3 && mid.z > 0.3);
    }

    #[test]
    fn ear_clipping_concave_gives_n_minus_two_inside_triangles() {
        let pts = [
            (0.0, 0.0),
            (3.0, 0.0),
            (3.0, 3.0),
            (2.0, 3.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 3.0),
            (0.0, 3.0),
        ];
        let tris = ear_clip(&pts);
        assert_eq!(tris.len(), pts.len() - 2);
        let total: f64 = tris
            .iter()
            .map(|t| edge_bands::orient(pts[t[0]], pts[t[1]], pts[t[2]]) / 2.0)
            .sum();
        assert!((total - 7.0).abs() < 1e-12);
    }
}
