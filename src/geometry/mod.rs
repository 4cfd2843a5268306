//! The closed set of primitives of the NFF format, dispatched statically.
//!
//! Each primitive answers three questions: its bounding box, the smallest ray
//! parameter `t` with `ray.t_min < t < ray.t_max` at which the ray meets its
//! surface (both sides count, see `docs/design/shading.md`), and the surface normal at a point
//! on it. Every accelerator and the beam tracer call [`Primitive::intersect`]
//! and nothing else to decide a hit, which is why their answers agree to the
//! bit with brute force.

mod cone;
pub mod edge_bands;
mod polygon;
mod sphere;

pub use cone::{Cone, ConeDefect};
pub use polygon::{Polygon, PolygonDefect};
pub use sphere::Sphere;

use crate::math::{Aabb, Ray, Vec3};

/// One NFF object's shape.
#[derive(Clone, Debug)]
pub enum Primitive {
    Sphere(Sphere),
    /// A `p` polygon, or a `pp` patch when it carries vertex normals.
    Polygon(Polygon),
    Cone(Cone),
}

impl Primitive {
    /// The nearest `t` in `(ray.t_min, ray.t_max)` where the ray meets the surface.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<f64> {
        match self {
            Primitive::Sphere(s) => s.intersect(ray),
            Primitive::Polygon(p) => p.intersect(ray),
            Primitive::Cone(c) => c.intersect(ray),
        }
    }

    /// [`Primitive::intersect`] for the ray from `origin` along the unit
    /// vector `dir`, `t` in `range`, known to pass well inside the outline
    /// of a polygon (its plane's points over its projected vertices,
    /// [`Polygon::point_over`], so that its
    /// inside test would accept): the plane's `t` alone, the same to the
    /// bit. Other shapes take the whole test.
    #[inline]
    pub fn intersect_inside_outline(
        &self,
        origin: Vec3,
        dir: Vec3,
        range: (f64, f64),
    ) -> Option<f64> {
        match self {
            Primitive::Polygon(p) => p.plane_hit_along(origin, dir, range),
            _ => self.intersect(&Ray::along_unit(origin, dir, range.0, range.1)),
        }
    }

    pub fn bounds(&self) -> Aabb {
        match self {
            Primitive::Sphere(s) => s.bounds(),
            Primitive::Polygon(p) => p.bounds(),
            Primitive::Cone(c) => c.bounds(),
        }
    }

    /// Unit shading normal at `point` (interpolated for patches); its sign is
    /// arbitrary, the shader turns it towards the incoming ray.
    pub fn normal_at(&self, point: Vec3) -> Vec3 {
        match self {
            Primitive::Sphere(s) => s.normal_at(point),
            Primitive::Polygon(p) => p.normal_at(point),
            Primitive::Cone(c) => c.normal_at(point),
        }
    }

    /// The kind's name as `octobeam info` reports it.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Primitive::Sphere(_) => "spheres",
            Primitive::Polygon(p) if p.has_vertex_normals() => "patches",
            Primitive::Polygon(_) => "polygons",
            Primitive::Cone(_) => "cones",
        }
    }
}

/// The smallest box holding every object (empty for no objects).
pub fn bounds_of(objects: &[Primitive]) -> Aabb {
    objects
        .iter()
        .fold(Aabb::EMPTY, |b, o| b.union(&o.bounds()))
}

/// Roots of `a t^2 + b t + c = 0` in increasing order, computed in the
/// cancellation-free form; `None` when there is no real root. A zero `a`
/// degrades to the linear equation (one root, reported twice).
pub(crate) fn solve_quadratic(a: f64, b: f64, c: f64) -> Option<(f64, f64)> {
    if a == 0.0 {
        if b == 0.0 {
            return None;
        }
        let t = -c / b;
        return Some((t, t));
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return None;
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let (r0, r1) = if q == 0.0 { (0.0, 0.0) } else { (q / a, c / q) };
    Some(if r0 <= r1 { (r0, r1) } else { (r1, r0) })
}

/// The first of two increasing candidate roots inside the open ray range that
/// also passes `accept`.
pub(crate) fn first_root_in_range(
    roots: (f64, f64),
    (t_min, t_max): (f64, f64),
    accept: impl Fn(f64) -> bool,
) -> Option<f64> {
    [roots.0, roots.1]
        .into_iter()
        .find(|&t| t > t_min && t < t_max && accept(t))
}
