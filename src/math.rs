//! Vectors, rays and axis-aligned boxes in `f64`.
//!
//! Everything geometric in octobeam is double precision: accelerators and the
//! beam tracer all call the same primitive routines on the same [`Ray`], so
//! their answers agree to the bit, and `f64` keeps beam geometry far from its
//! rounding limits.
//!
//! Invariants: a [`Ray`] built with [`Ray::new`] has a unit direction and its
//! `inv_dir` is the componentwise reciprocal (±infinity for zero components,
//! which the slab test in [`Aabb::slab`] handles without producing NaN).

use std::ops::{Add, AddAssign, Div, Index, Mul, Neg, Sub};

/// A 3-vector of `f64`, used for points, directions and colours.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Vec3 {
    pub const ZERO: Vec3 = Vec3::new(0.0, 0.0, 0.0);
    pub const ONE: Vec3 = Vec3::new(1.0, 1.0, 1.0);

    pub const fn new(x: f64, y: f64, z: f64) -> Vec3 {
        Vec3 { x, y, z }
    }

    pub fn splat(v: f64) -> Vec3 {
        Vec3::new(v, v, v)
    }

    pub fn dot(self, o: Vec3) -> f64 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    pub fn cross(self, o: Vec3) -> Vec3 {
        Vec3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }

    pub fn length(self) -> f64 {
        self.dot(self).sqrt()
    }

    pub fn length_squared(self) -> f64 {
        self.dot(self)
    }

    /// The unit vector along `self`; the caller guarantees a non-zero length.
    pub fn normalize(self) -> Vec3 {
        self / self.length()
    }

    /// [`Vec3::length`] without overflow or underflow in its squares: the
    /// same when they are normal numbers, otherwise measured at the
    /// vector's own scale (its largest component).
    pub fn scaled_length(self) -> f64 {
        let largest = self.abs().max_component();
        if self.length_squared().is_normal() || largest == 0.0 || !largest.is_finite() {
            self.length()
        } else {
            largest * (self / largest).length()
        }
    }

    /// [`Vec3::normalize`] without overflow or underflow in the length's
    /// squares (see [`Vec3::scaled_length`]): the same when they are normal.
    pub fn scaled_normalize(self) -> Vec3 {
        if self.length_squared().is_normal() {
            self.normalize()
        } else {
            (self / self.abs().max_component()).normalize()
        }
    }

    pub fn mul_elem(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x * o.x, self.y * o.y, self.z * o.z)
    }

    pub fn min(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x.min(o.x), self.y.min(o.y), self.z.min(o.z))
    }

    pub fn max(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x.max(o.x), self.y.max(o.y), self.z.max(o.z))
    }

    pub fn abs(self) -> Vec3 {
        Vec3::new(self.x.abs(), self.y.abs(), self.z.abs())
    }

    pub fn max_component(self) -> f64 {
        self.x.max(self.y).max(self.z)
    }

    /// Index (0, 1, 2) of the component with the largest absolute value.
    pub fn dominant_axis(self) -> usize {
        let a = self.abs();
        if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        }
    }

    pub fn recip(self) -> Vec3 {
        Vec3::new(1.0 / self.x, 1.0 / self.y, 1.0 / self.z)
    }

    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }

    pub fn with_axis(mut self, axis: usize, value: f64) -> Vec3 {
        match axis {
            0 => self.x = value,
            1 => self.y = value,
            _ => self.z = value,
        }
        self
    }
}

impl Index<usize> for Vec3 {
    type Output = f64;
    fn index(&self, axis: usize) -> &f64 {
        match axis {
            0 => &self.x,
            1 => &self.y,
            _ => &self.z,
        }
    }
}

impl Add for Vec3 {
    type Output = Vec3;
    fn add(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl AddAssign for Vec3 {
    fn add_assign(&mut self, o: Vec3) {
        *self = *self + o;
    }
}

impl Sub for Vec3 {
    type Output = Vec3;
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl Mul<f64> for Vec3 {
    type Output = Vec3;
    fn mul(self, s: f64) -> Vec3 {
        Vec3::new(self.x * s, self.y * s, self.z * s)
    }
}

impl Div<f64> for Vec3 {
    type Output = Vec3;
    fn div(self, s: f64) -> Vec3 {
        Vec3::new(self.x / s, self.y / s, self.z / s)
    }
}

impl Neg for Vec3 {
    type Output = Vec3;
    fn neg(self) -> Vec3 {
        Vec3::new(-self.x, -self.y, -self.z)
    }
}

/// A half-line `origin + t * dir` restricted to `t_min < t < t_max`.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
    pub inv_dir: Vec3,
    pub t_min: f64,
    pub t_max: f64,
}

impl Ray {
    /// A ray along the unit vector of `dir` (which must be non-zero).
    pub fn new(origin: Vec3, dir: Vec3, t_min: f64, t_max: f64) -> Ray {
        Ray::along_unit(origin, dir.normalize(), t_min, t_max)
    }

    /// A ray along `dir`, already a unit vector (as [`Ray::new`] makes it).
    pub fn along_unit(origin: Vec3, dir: Vec3, t_min: f64, t_max: f64) -> Ray {
        Ray {
            origin,
            dir,
            inv_dir: dir.recip(),
            t_min,
            t_max,
        }
    }

    pub fn at(&self, t: f64) -> Vec3 {
        self.origin + self.dir * t
    }
}

/// An axis-aligned box `[min, max]` (closed). The empty box has `min > max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY),
        max: Vec3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY),
    };

    pub fn new(min: Vec3, max: Vec3) -> Aabb {
        Aabb { min, max }
    }

    pub fn from_points(points: impl IntoIterator<Item = Vec3>) -> Aabb {
        points
            .into_iter()
            .fold(Aabb::EMPTY, |b, p| Aabb::new(b.min.min(p), b.max.max(p)))
    }

    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x || self.min.y > self.max.y || self.min.z > self.max.z
    }

    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb::new(self.min.min(o.min), self.max.max(o.max))
    }

    pub fn extent(&self) -> Vec3 {
        self.max - self.min
    }

    pub fn centre(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    pub fn diagonal(&self) -> f64 {
        if self.is_empty() {
            0.0
        } else {
            self.extent().length()
        }
    }

    /// Surface area; zero for the empty box.
    pub fn area(&self) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        let e = self.extent();
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }

    /// Closed-interval overlap: boxes that only touch overlap.
    pub fn overlaps(&self, o: &Aabb) -> bool {
        self.min.x <= o.max.x
            && o.min.x <= self.max.x
            && self.min.y <= o.max.y
            && o.min.y <= self.max.y
            && self.min.z <= o.max.z
            && o.min.z <= self.max.z
    }

    pub fn contains(&self, p: Vec3) -> bool {
        self.min.x <= p.x
            && p.x <= self.max.x
            && self.min.y <= p.y
            && p.y <= self.max.y
            && self.min.z <= p.z
            && p.z <= self.max.z
    }

    pub fn contains_box(&self, o: &Aabb) -> bool {
        o.is_empty() || (self.contains(o.min) && self.contains(o.max))
    }

    /// The largest magnitude of its corners' coordinates.
    pub fn magnitude(&self) -> f64 {
        self.min
            .abs()
            .max_component()
            .max(self.max.abs().max_component())
    }

    /// The distance from `p` to the box (zero inside it).
    pub fn distance_to(&self, p: Vec3) -> f64 {
        let gap = |v: f64, lo: f64, hi: f64| (lo - v).max(v - hi).max(0.0);
        Vec3::new(
            gap(p.x, self.min.x, self.max.x),
            gap(p.y, self.min.y, self.max.y),
            gap(p.z, self.min.z, self.max.z),
        )
        .length()
    }

    /// The box grown by `margin` on every side.
    pub fn expanded(&self, margin: f64) -> Aabb {
        Aabb::new(
            self.min - Vec3::splat(margin),
            self.max + Vec3::splat(margin),
        )
    }

    /// Slab test (Kay & Kajiya 1986): the parameter interval `[t_enter, t_exit]`
    /// of the ray inside the box, clipped to `[ray.t_min, ray.t_max]`, or `None`
    /// when it is empty. An axis-parallel ray whose origin lies exactly on a slab
    /// plane would give `0 * inf = NaN`; `min`/`max` with NaN return the other
    /// operand, so such an axis simply does not restrict the interval.
    pub fn slab(&self, ray: &Ray) -> Option<(f64, f64)> {
        let (enter, exit) = self.slab_unclipped(ray);
        let enter = enter.max(ray.t_min);
        let exit = exit.min(ray.t_max);
        (enter <= exit).then_some((enter, exit))
    }

    /// The slab interval without clipping to the ray's range; may be empty
    /// (`enter > exit`).
    pub fn slab_unclipped(&self, ray: &Ray) -> (f64, f64) {
        let mut enter = f64::NEG_INFINITY;
        let mut exit = f64::INFINITY;
        for axis in 0..3 {
            let inv = ray.inv_dir[axis];
            let t0 = (self.min[axis] - ray.origin[axis]) * inv;
            let t1 = (self.max[axis] - ray.origin[axis]) * inv;
            let (near, far) = if inv >= 0.0 { (t0, t1) } else { (t1, t0) };
            enter = enter.max(near);
            exit = exit.min(far);
        }
        (enter, exit)
    }
}

/// `x` rounded to an `f32` not above it.
pub fn f32_down(x: f64) -> f32 {
    let f = x as f32;
    if f as f64 > x {
        f.next_down()
    } else {
        f
    }
}

/// `x` rounded to an `f32` not below it.
pub fn f32_up(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) < x {
        f.next_up()
    } else {
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slab_axis_parallel_ray_on_face_plane_has_no_nan() {
        let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
        let r = Ray::new(
            Vec3::new(0.0, 0.5, -1.0),
            Vec3::new(0.0, 0.0, 1.0),
            0.0,
            f64::INFINITY,
        );
        let (t0, t1) = b
            .slab(&r)
            .expect("ray along the x = 0 face hits the closed box");
        assert_eq!((t0, t1), (1.0, 2.0));
    }

    #[test]
    fn slab_miss_and_behind() {
        let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
        let miss = Ray::new(
            Vec3::new(2.0, 2.0, -1.0),
            Vec3::new(0.0, 0.0, 1.0),
            0.0,
            f64::INFINITY,
        );
        assert!(b.slab(&miss).is_none());
        let behind = Ray::new(
            Vec3::new(0.5, 0.5, 2.0),
            Vec3::new(0.0, 0.0, 1.0),
            0.0,
            f64::INFINITY,
        );
        assert!(b.slab(&behind).is_none());
    }

    #[test]
    fn touching_boxes_overlap() {
        let a = Aabb::new(Vec3::ZERO, Vec3::ONE);
        let b = Aabb::new(Vec3::new(1.0, 0.0, 0.0), Vec3::new(2.0, 1.0, 1.0));
        assert!(a.overlaps(&b));
        assert!(a.union(&b).contains_box(&b));
        assert_eq!(Aabb::EMPTY.area(), 0.0);
    }
}
