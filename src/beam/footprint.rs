//! Footprints of box faces on the screen, as half-planes.
//!
//! The screen point `(x, y)` stands for the direction `d = f + x r + y u`
//! from the eye `e`. The rays that cross an axis-aligned rectangle (a face on
//! the plane `p_a = v`, spanning `[lo_b, hi_b]` on each other axis `b`) while
//! moving in direction `s` along `a` are those with `s d_a >= 0` and, for each
//! other axis, `lo_b <= e_b + (v - e_a) d_b / d_a <= hi_b`. Multiplying by
//! `s d_a >= 0` makes each condition linear in `d`, hence a half-plane in
//! screen space: a face's footprint is the intersection of five half-planes
//! (`beam-design.md`, "Work in screen space"). The same formula gives entry
//! faces (eye outside) and exit faces (eye inside or anywhere on the inner
//! side), needs no clipping to the eye plane, and stays right when the eye
//! lies on the face's plane: the footprint becomes the half-screen `s d_a >= 0`.
//!
//! The first half-plane, `s d_a >= 0`, is to be applied strictly (see
//! [`clip_to_footprint`]): rays parallel to the face's plane never cross it,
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

/// The screen half-plane of directions `d` with `w . d >= 0`.
fn direction_half_plane(camera: &Camera, w: Vec3) -> HalfPlane {
    HalfPlane {
        c: w.dot(camera.forward),
        nx: w.dot(camera.right),
        ny: w.dot(camera.up),
    }
}

/// The footprint of `face` of `bounds` for rays from the eye crossing it in
/// direction `sign` (+1 or -1) along the face's axis. Valid when the face's
/// plane is not behind the eye in that direction (`sign * (plane - eye) >= 0`).
pub fn face_footprint(camera: &Camera, bounds: &Aabb, face: Face, sign: f64) -> [HalfPlane; 5] {
    let a = face.axis();
    let e = camera.eye;
    let plane = if face.positive() {
        bounds.max[a]
    } else {
        bounds.min[a]
    };
    let along = plane - e[a];
    let unit = |axis: usize| Vec3::ZERO.with_axis(axis, 1.0);
    let (ua, b, c) = (unit(a), (a + 1) % 3, (a + 2) % 3);
    let edge_planes = |axis: usize| {
        let ub = unit(axis);
        let low = (ub * along - ua * (bounds.min[axis] - e[axis])) * sign;
        let high = (ua * (bounds.max[axis] - e[axis]) - ub * along) * sign;
        [
            direction_half_plane(camera, low),
            direction_half_plane(camera, high),
        ]
    };
    let [b0, b1] = edge_planes(b);
    let [c0, c1] = edge_planes(c);
    [direction_half_plane(camera, ua * sign), b0, b1, c0, c1]
}

/// The part of `polygon` whose rays cross the face: strictly in front along
/// the face's axis, and inside the four edge half-planes.
pub fn clip_to_footprint(polygon: &ConvexPolygon, planes: &[HalfPlane; 5]) -> ConvexPolygon {
    polygon.clip_sequence(planes, true)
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
                let planes = face_footprint(cam, bounds, face, sign);
                let fp = clip_to_footprint(&screen, &planes);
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
        let planes = face_footprint(&cam, &b, Face::new(0, true), 1.0);
        // Right half of the screen (d.x > 0) crosses, left half does not.
        assert!(planes.iter().all(|h| h.value((0.5, 0.2)) >= 0.0));
        assert!(!planes.iter().all(|h| h.value((-0.5, 0.2)) >= 0.0));
    }
}
