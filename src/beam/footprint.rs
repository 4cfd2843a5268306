//! Footprints of box faces on the screen, as half-planes.
//!
//! The screen point `(x, y)` stands for the direction `d = f + x r + y u`
//! from the eye `e`. The rays that cross an axis-aligned rectangle (a face on
//! the plane `p_a = v`, spanning `[lo_b, hi_b]` on each other axis `b`) while
//! moving in direction `s` along `a` are those with `s d_a >= 0` and, for each
//! other axis, `lo_b <= e_b + (v - e_a) d_b / d_a <= hi_b`. Multiplying by
//! `s d_a >= 0` makes each condition linear in `d`, hence a half-plane in
//! screen space: a face's footprint is the intersection of five half-planes
//! (`docs/design/beam-tracer.md`, "Leaving a cell"). The same formula gives entry
//! faces (eye outside) and exit faces (eye inside or anywhere on the inner
//! side), needs no clipping to the eye plane, and stays right when the eye
//! lies on the face's plane: the footprint becomes the half-screen `s d_a >= 0`.
//!
//! The first half-plane, `s d_a >= 0`, is applied strictly (see
//! [`Footprint::clip`]): rays parallel to the face's plane never cross it,
//! and a beam lying on that line must not bounce between the two boxes that
//! share a plane through the eye.
//!
//! Invariant: the exit footprints of a box's faces that have the eye on their
//! inner side cover every ray through the box, overlapping only on shared
//! edges.

use super::convex::{ConvexPolygon, HalfPlane};
use crate::accel::octree::Face;
use crate::math::{Aabb, Vec3};
use crate::scene::Camera;

/// The footprint of a face of a box for rays from the eye crossing it in
/// direction `sign` (+1 or -1) along the face's axis, as five half-planes
/// made on demand (a clip that finds the beam outside one needs no more).
/// Valid when the face's plane is not behind the eye in that direction
/// (`sign * (plane - eye) >= 0`).
pub struct Footprint {
    axis: usize,
    sign: f64,
    /// `sign * (plane - eye[axis])`.
    along: f64,
    eye: [f64; 3],
    lo: [f64; 3],
    hi: [f64; 3],
    forward: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
}

fn array(v: Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl Footprint {
    pub fn new(camera: &Camera, bounds: &Aabb, face: Face, sign: f64) -> Footprint {
        let axis = face.axis();
        let plane = if face.positive() {
            bounds.max[axis]
        } else {
            bounds.min[axis]
        };
        Footprint {
            axis,
            sign,
            along: (plane - camera.eye[axis]) * sign,
            eye: array(camera.eye),
            lo: array(bounds.min),
            hi: array(bounds.max),
            forward: array(camera.forward),
            right: array(camera.right),
            up: array(camera.up),
        }
    }

    /// The screen half-plane of directions `d` with `w . d >= 0`, for
    /// `w = alpha e_axis + beta e_b`.
    #[inline]
    fn direction_half_plane(&self, alpha: f64, b: usize, beta: f64) -> HalfPlane {
        let a = self.axis;
        HalfPlane {
            c: alpha * self.forward[a] + beta * self.forward[b],
            nx: alpha * self.right[a] + beta * self.right[b],
            ny: alpha * self.up[a] + beta * self.up[b],
        }
    }

    /// Half-plane `i`: 0 is `s d_a >= 0`; 1 to 4 bound the crossing point,
    /// `lo_b <= e_b + (v - e_a) d_b / d_a <= hi_b`, multiplied by `s d_a`.
    #[inline]
    pub fn plane(&self, i: usize) -> HalfPlane {
        let b = (self.axis + 1 + i / 3) % 3;
        match i {
            0 => self.direction_half_plane(self.sign, self.axis, 0.0),
            1 | 3 => {
                self.direction_half_plane(-(self.lo[b] - self.eye[b]) * self.sign, b, self.along)
            }
            _ => self.direction_half_plane((self.hi[b] - self.eye[b]) * self.sign, b, -self.along),
        }
    }

    pub fn planes(&self) -> [HalfPlane; 5] {
        [0, 1, 2, 3, 4].map(|i| self.plane(i))
    }

    /// The part of `polygon` whose rays cross the face: strictly in front
    /// along the face's axis, and inside the four edge half-planes.
    pub fn clip(&self, polygon: &ConvexPolygon) -> ConvexPolygon {
        polygon.clip_sequence((0..5).map(|i| self.plane(i)), true)
    }

    /// The part of `polygon` inside the face's four edge half-planes only,
    /// for a polygon already known to cross the face's plane.
    pub fn clip_to_rectangle(&self, polygon: &ConvexPolygon) -> ConvexPolygon {
        polygon.clip_sequence((1..5).map(|i| self.plane(i)), false)
    }
}

/// Whether rays from the eye can leave `bounds` through `face`: the eye is on
/// the face's inner side or on its plane.
pub fn can_exit_through(camera: &Camera, bounds: &Aabb, face: Face) -> bool {
    let a = face.axis();
    if face.positive() {
        camera.eye[a] <= bounds.max[a]
    } else {
        camera.eye[a] >= bounds.min[a]
    }
}

/// The direction (+1 or -1) of rays leaving through `face`.
pub fn exit_sign(face: Face) -> f64 {
    if face.positive() {
        1.0
    } else {
        -1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::View;

    fn camera(from: Vec3, at: Vec3) -> Camera {
        let view = View {
            from,
            at,
            up: Vec3::new(0.0, 0.0, 1.0),
            angle_degrees: 90.0,
            hither: 1.0,
            width: 64,
            height: 64,
        };
        Camera::from_view(&view).unwrap()
    }

    /// Whether the ray through screen point `p` crosses the face, by brute force.
    fn crosses(cam: &Camera, bounds: &Aabb, face: Face, sign: f64, p: (f64, f64)) -> bool {
        let d = cam.direction(p.0, p.1);
        let a = face.axis();
        if d[a] * sign <= 0.0 {
            return false;
        }
        let plane = if face.positive() {
            bounds.max[a]
        } else {
            bounds.min[a]
        };
        let t = (plane - cam.eye[a]) / d[a];
        if t < 0.0 {
            return false;
        }
        let hit = cam.eye + d * t;
        (0..3)
            .filter(|&b| b != a)
            .all(|b| bounds.min[b] <= hit[b] && hit[b] <= bounds.max[b])
    }

    fn check(cam: &Camera, bounds: &Aabb) {
        let screen = ConvexPolygon::rectangle(-3.0, -3.0, 3.0, 3.0);
        for face in Face::ALL {
            for sign in [-1.0, 1.0] {
                let a = face.axis();
                let plane = if face.positive() {
                    bounds.max[a]
                } else {
                    bounds.min[a]
                };
                if sign * (plane - cam.eye[a]) < 0.0 {
                    continue; // the face is behind the eye for this direction
                }
                let footprint = Footprint::new(cam, bounds, face, sign);
                let planes = footprint.planes();
                let fp = footprint.clip(&screen);
                for i in 0..41 {
                    for j in 0..41 {
                        let p = (
                            -2.9 + 0.145 * i as f64 + 0.0123,
                            -2.9 + 0.145 * j as f64 + 0.0071,
                        );
                        let inside = planes.iter().all(|h| h.value(p) >= 0.0);
                        assert_eq!(
                            inside,
                            crosses(cam, bounds, face, sign, p),
                            "face {face:?} sign {sign} at {p:?}"
                        );
                        if inside {
                            assert!(fp.contains_widened(p, 1e-9), "{fp:?} {planes:?} {p:?}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn footprints_match_brute_force_crossing_eye_outside_and_inside() {
        let b = Aabb::new(Vec3::new(-1.0, -1.0, -1.0), Vec3::new(1.0, 1.0, 1.0));
        check(&camera(Vec3::new(3.0, -4.0, 2.0), Vec3::ZERO), &b);
        check(
            &camera(Vec3::new(0.2, -0.3, 0.1), Vec3::new(1.0, 2.0, 0.5)),
            &b,
        );
    }

    #[test]
    fn footprint_with_the_eye_on_the_face_plane_is_a_half_screen() {
        // Faces crossing the eye plane: the eye sits on the plane x = 1.
        let b = Aabb::new(Vec3::new(-1.0, -1.0, -1.0), Vec3::new(1.0, 1.0, 1.0));
        let cam = camera(Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 0.0));
        check(&cam, &b);
        let planes = Footprint::new(&cam, &b, Face::new(0, true), 1.0).planes();
        // Right half of the screen (d.x > 0) crosses, left half does not.
        assert!(planes.iter().all(|h| h.value((0.5, 0.2)) >= 0.0));
        assert!(!planes.iter().all(|h| h.value((-0.5, 0.2)) >= 0.0));
    }
}
