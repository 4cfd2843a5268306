//! The exact NFF pinhole camera (`docs/design/nff-and-camera.md`, "The camera").
//!
//! A screen point `(x, y)` stands for the direction `d + x r + y u` on the
//! plane at distance 1 from the eye. Pixel `(i, j)` (column from the left,
//! row from the top) has its centre at `x = (i - (W-1)/2) p`,
//! `y = ((H-1)/2 - j) p` with pitch `p = 2 tan(angle/2) / (H-1)`: the centres
//! of the outer rows span `angle`, pixels are square, and `up` need not be
//! perpendicular to the view.
//!
//! Invariant: every primary ray of every method is made by
//! [`Camera::primary_ray_along`] from [`Camera::primary_direction`], or
//! from a direction of [`Camera::primary_directions_into`] (AVX: the same
//! operations in the same order), so the same screen point gives the same
//! ray to the bit wherever it is traced.

use crate::math::{Ray, Vec3};
use crate::scene::View;

#[derive(Clone, Debug)]
pub struct Camera {
    pub eye: Vec3,
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
    pub width: u32,
    pub height: u32,
    /// Distance between neighbouring pixel centres on the plane at distance 1.
    pub pitch: f64,
}

/// Why a view cannot make a camera.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CameraError {
    #[error("expected a camera with 'from' different from 'at', found both equal")]
    FromEqualsAt,
    #[error("expected an 'up' vector not parallel to the view direction, found a parallel one")]
    UpParallel,
    #[error("expected an angle strictly between 0 and 180 degrees, found {0}")]
    BadAngle(f64),
    #[error("expected a resolution of at least 1x1, found {0}x{1}")]
    ZeroResolution(u32, u32),
}

impl Camera {
    /// The camera of `view`, at `width x height` pixels.
    pub fn new(view: &View, width: u32, height: u32) -> Result<Camera, CameraError> {
        if width == 0 || height == 0 {
            return Err(CameraError::ZeroResolution(width, height));
        }
        if !(view.angle_degrees > 0.0 && view.angle_degrees < 180.0) {
            return Err(CameraError::BadAngle(view.angle_degrees));
        }
        // Lengths at their own scales: `from` and `at` may be 1e-300 apart.
        let view_dir = view.at - view.from;
        if view_dir.scaled_length() == 0.0 {
            return Err(CameraError::FromEqualsAt);
        }
        let forward = view_dir.scaled_normalize();
        let side = forward.cross(view.up);
        if side.scaled_length() <= 1e-12 * view.up.scaled_length() || !side.is_finite() {
            return Err(CameraError::UpParallel);
        }
        let right = side.scaled_normalize();
        let up = right.cross(forward);
        let span = 2.0 * (view.angle_degrees.to_radians() / 2.0).tan();
        let gaps = if height > 1 {
            height - 1
        } else {
            width.max(2) - 1
        };
        Ok(Camera {
            eye: view.from,
            forward,
            right,
            up,
            width,
            height,
            pitch: span / gaps as f64,
        })
    }

    /// The camera at the view's own resolution.
    pub fn from_view(view: &View) -> Result<Camera, CameraError> {
        Camera::new(view, view.width, view.height)
    }

    /// The screen point of the centre of pixel `(i, j)`.
    pub fn pixel_centre(&self, i: u32, j: u32) -> (f64, f64) {
        self.lattice_point(i as f64 + 0.5, j as f64 + 0.5, 1)
    }

    /// The screen point at lattice position `(a, b)` of a lattice refined `k`
    /// times per pixel, where `a` counts sub-pixel columns from the left edge
    /// of the image and `b` sub-pixel rows from the top edge (so pixel
    /// centres of the unrefined lattice are at `i + 0.5`).
    pub fn lattice_point(&self, a: f64, b: f64, k: u32) -> (f64, f64) {
        let k = k as f64;
        let x = (a / k - self.width as f64 / 2.0) * self.pitch;
        let y = (self.height as f64 / 2.0 - b / k) * self.pitch;
        (x, y)
    }

    /// Direction (not normalised) of the screen point `(x, y)`.
    pub fn direction(&self, x: f64, y: f64) -> Vec3 {
        self.forward + self.right * x + self.up * y
    }

    /// The primary ray through screen point `(x, y)`: from the eye, unit
    /// direction, `t` in `(0, inf)`.
    pub fn primary_ray(&self, x: f64, y: f64) -> Ray {
        self.primary_ray_along(self.primary_direction(x, y))
    }

    /// The unit direction of the primary ray through screen point `(x, y)`.
    pub fn primary_direction(&self, x: f64, y: f64) -> Vec3 {
        self.direction(x, y).normalize()
    }

    /// [`Camera::primary_direction`] of each of `points`, appended to
    /// `out`: four at a time with AVX where the processor has it, in the
    /// same operations and order (no fused multiply-add), so the same
    /// directions to the bit; their square roots and divisions, the cost
    /// of a direction, take about half the time.
    pub fn primary_directions_into(&self, points: &[(f64, f64)], out: &mut Vec<Vec3>) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the processor has AVX.
            unsafe { avx::directions(self, points, out) };
            return;
        }
        out.extend(points.iter().map(|&(x, y)| self.primary_direction(x, y)));
    }

    /// The primary ray along the unit vector `dir` (a
    /// [`Camera::primary_direction`]).
    pub fn primary_ray_along(&self, dir: Vec3) -> Ray {
        let (t_min, t_max) = Camera::PRIMARY_RANGE;
        Ray::along_unit(self.eye, dir, t_min, t_max)
    }

    /// The `t` range of primary rays.
    pub const PRIMARY_RANGE: (f64, f64) = (0.0, f64::INFINITY);

    /// The screen point of a direction, or `None` when it does not point forward.
    pub fn project_direction(&self, dir: Vec3) -> Option<(f64, f64)> {
        let depth = dir.dot(self.forward);
        (depth > 0.0).then(|| (dir.dot(self.right) / depth, dir.dot(self.up) / depth))
    }
}

/// [`Camera::primary_direction`] with AVX, four lanes at a time, in its
/// own operations and order. (No intrinsics in closures: those would not
/// inherit AVX, and the intrinsics would not inline.)
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::Camera;
    use crate::math::Vec3;
    use std::arch::x86_64::*;

    /// [`Camera::primary_directions_into`].
    ///
    /// # Safety
    /// The processor has AVX.
    #[target_feature(enable = "avx")]
    pub unsafe fn directions(camera: &Camera, points: &[(f64, f64)], out: &mut Vec<Vec3>) {
        let (f, r, u) = (camera.forward, camera.right, camera.up);
        let (fx, fy, fz) = (
            _mm256_set1_pd(f.x),
            _mm256_set1_pd(f.y),
            _mm256_set1_pd(f.z),
        );
        let (rx, ry, rz) = (
            _mm256_set1_pd(r.x),
            _mm256_set1_pd(r.y),
            _mm256_set1_pd(r.z),
        );
        let (ux, uy, uz) = (
            _mm256_set1_pd(u.x),
            _mm256_set1_pd(u.y),
            _mm256_set1_pd(u.z),
        );
        out.reserve(points.len());
        let mut quads = points.chunks_exact(4);
        let mut unit = [[0.0; 4]; 3];
        for q in &mut quads {
            let x = _mm256_set_pd(q[3].0, q[2].0, q[1].0, q[0].0);
            let y = _mm256_set_pd(q[3].1, q[2].1, q[1].1, q[0].1);
            // Camera::direction: (forward + right x) + up y.
            let dx = _mm256_add_pd(
                _mm256_add_pd(fx, _mm256_mul_pd(rx, x)),
                _mm256_mul_pd(ux, y),
            );
            let dy = _mm256_add_pd(
                _mm256_add_pd(fy, _mm256_mul_pd(ry, x)),
                _mm256_mul_pd(uy, y),
            );
            let dz = _mm256_add_pd(
                _mm256_add_pd(fz, _mm256_mul_pd(rz, x)),
                _mm256_mul_pd(uz, y),
            );
            // Vec3::normalize: each component over sqrt((x x + y y) + z z).
            let squares = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                _mm256_mul_pd(dz, dz),
            );
            let length = _mm256_sqrt_pd(squares);
            _mm256_storeu_pd(unit[0].as_mut_ptr(), _mm256_div_pd(dx, length));
            _mm256_storeu_pd(unit[1].as_mut_ptr(), _mm256_div_pd(dy, length));
            _mm256_storeu_pd(unit[2].as_mut_ptr(), _mm256_div_pd(dz, length));
            out.extend((0..4).map(|i| Vec3::new(unit[0][i], unit[1][i], unit[2][i])));
        }
        let rest = quads.remainder().iter();
        out.extend(rest.map(|&(x, y)| camera.primary_direction(x, y)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(w: u32, h: u32) -> View {
        View {
            from: Vec3::new(0.0, 0.0, 0.0),
            at: Vec3::new(0.0, 1.0, 0.0),
            up: Vec3::new(0.0, 0.0, 1.0),
            angle_degrees: 90.0,
            hither: 1.0,
            width: w,
            height: h,
        }
    }

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-12
    }

    /// `from` and `at` 1e-300 apart, `up` of length 1e-300 or 1e300: the
    /// same axes as at unit scale.
    #[test]
    fn any_scale_of_view_and_up() {
        let unit = Camera::from_view(&view(3, 3)).unwrap();
        for (apart, up) in [(1e-300, 1e-300), (1e-300, 1e300), (1e300, 1e-300)] {
            let mut v = view(3, 3);
            v.at = Vec3::new(0.0, apart, 0.0);
            v.up = Vec3::new(0.0, 0.0, up);
            let c = Camera::from_view(&v).unwrap();
            assert!(close(c.forward, unit.forward), "{apart} {up}");
            assert!(
                close(c.right, unit.right) && close(c.up, unit.up),
                "{apart} {up}"
            );
        }
    }

    /// The batch gives each point's own direction to the bit (four lanes
    /// at a time where the processor has AVX): random cameras and points,
    /// points at extreme scales, every remainder of a run of four.
    #[test]
    fn directions_in_a_batch_are_each_points_own() {
        let mut random = crate::random::SplitMix64(17);
        let mut unit = || 2.0 * random.unit() - 1.0;
        let mut directions = Vec::new();
        for case in 0..200 {
            let mut v = view(640, 480);
            v.at = Vec3::new(unit(), unit(), unit());
            v.up = Vec3::new(unit(), unit(), unit());
            v.angle_degrees = 1.0 + 178.0 * (0.5 + unit() / 2.0);
            let Ok(camera) = Camera::from_view(&v) else {
                continue;
            };
            let scale = [1.0, 1e-300, 1e-160, 1e150, 1e300][case % 5];
            let points: Vec<(f64, f64)> = (0..case % 23)
                .map(|_| (scale * unit(), scale * unit()))
                .collect();
            directions.clear();
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx") {
                // SAFETY: the processor has AVX.
                unsafe { avx::directions(&camera, &points, &mut directions) };
            }
            if directions.is_empty() {
                camera.primary_directions_into(&points, &mut directions);
            }
            assert_eq!(directions.len(), points.len());
            for (&(x, y), d) in points.iter().zip(&directions) {
                let own = camera.primary_direction(x, y);
                let bits = |v: Vec3| [v.x, v.y, v.z].map(f64::to_bits);
                assert_eq!(bits(*d), bits(own), "case {case} point {x} {y}");
            }
        }
    }

    #[test]
    fn corner_and_centre_rays_by_hand() {
        // Looking along +y with z up: right is +x. With angle 90 and 3x3 pixels
        // the outer row centres are at 45 degrees: tan(45) = 1 at distance 1.
        let c = Camera::from_view(&view(3, 3)).unwrap();
        assert!((c.pitch - 1.0).abs() < 1e-15);
        let (x, y) = c.pixel_centre(1, 1);
        assert_eq!((x, y), (0.0, 0.0));
        assert!(close(c.primary_ray(x, y).dir, Vec3::new(0.0, 1.0, 0.0)));
        let (x, y) = c.pixel_centre(0, 0);
        let top_left = Vec3::new(-1.0, 1.0, 1.0).normalize();
        assert!(close(c.primary_ray(x, y).dir, top_left));
        let (x, y) = c.pixel_centre(2, 2);
        assert!(close(
            c.primary_ray(x, y).dir,
            Vec3::new(1.0, 1.0, -1.0).normalize()
        ));
    }

    #[test]
    fn non_square_keeps_square_pixels_and_angle_on_rows() {
        let c = Camera::from_view(&view(5, 3)).unwrap();
        assert!((c.pitch - 1.0).abs() < 1e-15);
        // tan(45 deg) rounds to 1 - 2^-53, so the pitch is not exactly 1.
        let (x, _) = c.pixel_centre(0, 1);
        assert!((x + 2.0).abs() < 1e-15, "{x}");
    }

    #[test]
    fn up_not_perpendicular_is_made_perpendicular() {
        let mut v = view(3, 3);
        v.up = Vec3::new(0.0, 1.0, 1.0);
        let c = Camera::from_view(&v).unwrap();
        assert!(close(c.up, Vec3::new(0.0, 0.0, 1.0)));
    }

    #[test]
    fn invalid_views() {
        let mut v = view(3, 3);
        v.up = Vec3::new(0.0, 2.0, 0.0);
        assert_eq!(Camera::from_view(&v).unwrap_err(), CameraError::UpParallel);
        let mut v = view(3, 3);
        v.at = v.from;
        assert_eq!(
            Camera::from_view(&v).unwrap_err(),
            CameraError::FromEqualsAt
        );
        let mut v = view(3, 3);
        v.angle_degrees = 180.0;
        assert_eq!(
            Camera::from_view(&v).unwrap_err(),
            CameraError::BadAngle(180.0)
        );
        assert_eq!(
            Camera::new(&view(3, 3), 0, 3).unwrap_err(),
            CameraError::ZeroResolution(0, 3)
        );
    }

    #[test]
    fn supersample_lattice_refines_pixel_squares() {
        let c = Camera::from_view(&view(3, 3)).unwrap();
        // 2x2 sub-samples of pixel (1,1) sit at +-p/4 around its centre.
        let (x, y) = c.lattice_point(2.0 + 0.5, 2.0 + 0.5, 2);
        assert!(
            (x + 0.25).abs() < 1e-15 && (y - 0.25).abs() < 1e-15,
            "{x} {y}"
        );
    }
}
