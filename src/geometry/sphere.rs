//! Ray–sphere intersection (the quadratic of Whitted 1980, in the stable form
//! of Press et al.). A negative NFF radius marks a sphere seen only from
//! inside; both sides are intersected, so only `|r|` matters here.
//! Invariant: `radius > 0` and finite; for parsed scenes at least
//! [`crate::scene::nff::MIN_RADIUS`], so that its square is a normal number.

use super::{first_root_in_range, solve_quadratic};
use crate::math::{Aabb, Ray, Vec3};

#[derive(Clone, Debug)]
pub struct Sphere {
    pub centre: Vec3,
    pub radius: f64,
}

impl Sphere {
    pub fn new(centre: Vec3, radius: f64) -> Sphere {
        Sphere {
            centre,
            radius: radius.abs(),
        }
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<f64> {
        self.intersect_along(ray.origin, ray.dir, (ray.t_min, ray.t_max))
    }

    /// [`Sphere::intersect`] of the ray from `origin` along the unit
    /// vector `dir` with `t` in `range`.
    #[inline]
    pub fn intersect_along(&self, origin: Vec3, dir: Vec3, range: (f64, f64)) -> Option<f64> {
        let oc = origin - self.centre;
        let b = 2.0 * oc.dot(dir);
        let c = oc.length_squared() - self.radius * self.radius;
        let roots = solve_quadratic(1.0, b, c)?;
        first_root_in_range(roots, range, |_| true)
    }

    pub fn bounds(&self) -> Aabb {
        let r = Vec3::splat(self.radius);
        Aabb::new(self.centre - r, self.centre + r)
    }

    pub fn normal_at(&self, point: Vec3) -> Vec3 {
        (point - self.centre) / self.radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(o: Vec3, d: Vec3) -> Ray {
        Ray::new(o, d, 0.0, f64::INFINITY)
    }

    #[test]
    fn hit_miss_inside_grazing() {
        let s = Sphere::new(Vec3::ZERO, 1.0);
        let t = s.intersect(&ray(Vec3::new(0.0, 0.0, -5.0), Vec3::new(0.0, 0.0, 1.0)));
        assert_eq!(t, Some(4.0));
        assert!(s
            .intersect(&ray(Vec3::new(0.0, 2.0, -5.0), Vec3::new(0.0, 0.0, 1.0)))
            .is_none());
        // Origin inside: the far side is hit.
        let t = s.intersect(&ray(Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0)));
        assert_eq!(t, Some(1.0));
        // Grazing: tangent ray touches at one point.
        let t = s.intersect(&ray(Vec3::new(1.0, 0.0, -5.0), Vec3::new(0.0, 0.0, 1.0)));
        assert_eq!(t, Some(5.0));
        // Behind the origin: no hit.
        assert!(s
            .intersect(&ray(Vec3::new(0.0, 0.0, 5.0), Vec3::new(0.0, 0.0, 1.0)))
            .is_none());
    }

    #[test]
    fn negative_radius_is_the_same_surface() {
        let s = Sphere::new(Vec3::ZERO, -2.0);
        assert_eq!(s.radius, 2.0);
        let n = s.normal_at(Vec3::new(0.0, 2.0, 0.0));
        assert_eq!(n, Vec3::new(0.0, 1.0, 0.0));
    }
}
