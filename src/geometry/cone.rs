//! Open truncated cones and cylinders (NFF `c`), without end caps.
//!
//! The surface is the set of points at axial coordinate `s` in `[0, h]` from
//! the base whose distance from the axis is `r(s) = rb + k s`, with
//! `k = (ra - rb) / h`. Substituting the ray gives a quadratic in `t`
//! (the classic formulation in Haines' SPD ray tracer, `lib/`); the root is
//! kept when its axial coordinate lies on the finite piece. Both radii
//! negative mean "inside only"; both sides are intersected, so only their
//! magnitudes matter.
//!
//! Invariants: `height > 0`, unit `axis`, radii non-negative and not both zero.

use super::{first_root_in_range, solve_quadratic};
use crate::math::{Aabb, Ray, Vec3};

#[derive(Clone, Debug)]
pub struct Cone {
    base: Vec3,
    apex: Vec3,
    axis: Vec3,
    height: f64,
    base_radius: f64,
    apex_radius: f64,
    slope: f64,
}

/// Why a cone could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum ConeDefect {
    BaseIsApex,
    ZeroRadii,
    MixedSigns,
}

impl Cone {
    pub fn new(
        base: Vec3,
        base_radius: f64,
        apex: Vec3,
        apex_radius: f64,
    ) -> Result<Cone, ConeDefect> {
        if (base_radius < 0.0 && apex_radius > 0.0) || (base_radius > 0.0 && apex_radius < 0.0) {
            return Err(ConeDefect::MixedSigns);
        }
        if base_radius == 0.0 && apex_radius == 0.0 {
            return Err(ConeDefect::ZeroRadii);
        }
        let height = (apex - base).length();
        if height == 0.0 || !height.is_finite() {
            return Err(ConeDefect::BaseIsApex);
        }
        let (base_radius, apex_radius) = (base_radius.abs(), apex_radius.abs());
        Ok(Cone {
            base,
            apex,
            axis: (apex - base) / height,
            height,
            base_radius,
            apex_radius,
            slope: (apex_radius - base_radius) / height,
        })
    }

    /// Centre of the base circle.
    pub fn base(&self) -> Vec3 {
        self.base
    }

    /// Centre of the apex circle.
    pub fn apex(&self) -> Vec3 {
        self.apex
    }

    /// Radius at the base (non-negative).
    pub fn base_radius(&self) -> f64 {
        self.base_radius
    }

    /// Radius at the apex (non-negative).
    pub fn apex_radius(&self) -> f64 {
        self.apex_radius
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<f64> {
        let w = self.axis;
        let oq = ray.origin - self.base;
        let os = oq.dot(w);
        let ds = ray.dir.dot(w);
        let op = oq - w * os;
        let dp = ray.dir - w * ds;
        let k = self.slope;
        let r0 = self.base_radius + k * os;
        let a = dp.length_squared() - k * k * ds * ds;
        let b = 2.0 * (op.dot(dp) - k * r0 * ds);
        let c = op.length_squared() - r0 * r0;
        let roots = solve_quadratic(a, b, c)?;
        first_root_in_range(roots, (ray.t_min, ray.t_max), |t| {
            let s = os + t * ds;
            (0.0..=self.height).contains(&s) && self.base_radius + k * s >= 0.0
        })
    }

    pub fn bounds(&self) -> Aabb {
        let disk = |centre: Vec3, r: f64| {
            let e = Vec3::new(
                r * (1.0 - self.axis.x * self.axis.x).max(0.0).sqrt(),
                r * (1.0 - self.axis.y * self.axis.y).max(0.0).sqrt(),
                r * (1.0 - self.axis.z * self.axis.z).max(0.0).sqrt(),
            );
            Aabb::new(centre - e, centre + e)
        };
        disk(self.base, self.base_radius).union(&disk(self.apex, self.apex_radius))
    }

    pub fn normal_at(&self, point: Vec3) -> Vec3 {
        let q = point - self.base;
        let radial = q - self.axis * q.dot(self.axis);
        let len = radial.length();
        if len == 0.0 {
            return self.axis;
        }
        (radial / len - self.axis * self.slope).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(o: Vec3, d: Vec3) -> Ray {
        Ray::new(o, d, 0.0, f64::INFINITY)
    }

    fn cylinder() -> Cone {
        Cone::new(Vec3::ZERO, 1.0, Vec3::new(0.0, 0.0, 2.0), 1.0).unwrap()
    }

    #[test]
    fn cylinder_hit_miss_inside_and_open_ends() {
        let c = cylinder();
        let t = c.intersect(&ray(Vec3::new(-5.0, 0.0, 1.0), Vec3::new(1.0, 0.0, 0.0)));
        assert_eq!(t, Some(4.0));
        // Above the finite piece: miss.
        assert!(c
            .intersect(&ray(Vec3::new(-5.0, 0.0, 3.0), Vec3::new(1.0, 0.0, 0.0)))
            .is_none());
        // Origin inside: the far wall.
        assert_eq!(
            c.intersect(&ray(Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.0, 1.0, 0.0))),
            Some(1.0)
        );
        // Along the axis through the open ends: never meets the wall.
        assert!(c
            .intersect(&ray(Vec3::new(0.0, 0.0, -1.0), Vec3::new(0.0, 0.0, 1.0)))
            .is_none());
        // Parallel to the axis on the wall's outside: miss; inside the tube: miss.
        assert!(c
            .intersect(&ray(Vec3::new(2.0, 0.0, -1.0), Vec3::new(0.0, 0.0, 1.0)))
            .is_none());
    }

    #[test]
    fn cone_hit_and_grazing() {
        let c = Cone::new(Vec3::ZERO, 1.0, Vec3::new(0.0, 0.0, 1.0), 0.0).unwrap();
        let t = c
            .intersect(&ray(Vec3::new(-5.0, 0.0, 0.5), Vec3::new(1.0, 0.0, 0.0)))
            .unwrap();
        assert!((t - 4.5).abs() < 1e-12);
        let n = c.normal_at(Vec3::new(-0.5, 0.0, 0.5));
        assert!(n.x < 0.0 && n.z > 0.0);
        // A ray along a ruling line of the cone's surface (a = 0 in the quadratic).
        let along = ray(Vec3::new(-2.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 1.0));
        let _ = c.intersect(&along); // must not panic; the answer is grazing
    }

    #[test]
    fn defects() {
        assert_eq!(
            Cone::new(Vec3::ZERO, 1.0, Vec3::ZERO, 1.0).unwrap_err(),
            ConeDefect::BaseIsApex
        );
        assert_eq!(
            Cone::new(Vec3::ZERO, 0.0, Vec3::ONE, 0.0).unwrap_err(),
            ConeDefect::ZeroRadii
        );
        assert_eq!(
            Cone::new(Vec3::ZERO, -1.0, Vec3::ONE, 1.0).unwrap_err(),
            ConeDefect::MixedSigns
        );
    }

    #[test]
    fn bounds_hold_the_surface() {
        let c = Cone::new(Vec3::ZERO, 1.0, Vec3::new(1.0, 1.0, 1.0), 0.5).unwrap();
        let b = c.bounds();
        for i in 0..100 {
            let phi = i as f64 * 0.0628;
            let r = ray(
                Vec3::new(phi.cos() * 5.0, phi.sin() * 5.0, 0.5),
                Vec3::new(-phi.cos(), -phi.sin(), 0.01),
            );
            if let Some(t) = c.intersect(&r) {
                assert!(b.expanded(1e-9).contains(r.at(t)));
            }
        }
    }
}
