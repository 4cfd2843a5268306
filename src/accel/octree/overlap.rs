//! Whether a primitive's *surface* meets a closed box: the test behind
//! [`super::OctreeOptions::exact_overlap`].
//!
//! - Sphere: Arvo's test ("A simple method for box-sphere intersection
//!   testing", Graphics Gems, 1990) against the shell: the surface meets the
//!   box exactly when the squared distances from the centre to the nearest
//!   and to the farthest point of the box bracket the squared radius. A box
//!   entirely inside the sphere is rejected.
//! - Polygon: the polygon is clipped to the box, one face plane at a time
//!   (Sutherland & Hodgman 1974); it meets the box when something is left.
//!   For a concave polygon the clipped result can keep a degenerate edge
//!   that bridges two parts along a box face, so a box that only such an
//!   edge reaches is accepted: a false positive, never a false negative.
//! - Cone: conservative. The cone is cut into [`CONE_SLICES`] pieces along
//!   its axis; each piece's surface lies in the box of its two end circles
//!   (a piece is the convex hull of its end circles), and a box that misses
//!   every piece's box is rejected. A box whose eight corners all lie
//!   strictly inside the infinite cone (distance to the axis below the
//!   radius there, a convex condition) holds no surface point and is
//!   rejected too. Anything else is accepted.
//!
//! Invariant: the answer is `true` whenever the exact surface meets the box
//! (up to the test's own rounding, a few ulps of the scene's size; callers
//! pass boxes grown by a margin far above that).

use crate::geometry::{Cone, Polygon, Primitive, Sphere};
use crate::math::{Aabb, Vec3};

/// Axial pieces of the conservative cone test.
pub const CONE_SLICES: usize = 8;

/// Whether the surface of `object` meets the closed box `b` (conservative).
pub fn surface_meets_box(object: &Primitive, b: &Aabb) -> bool {
    match object {
        Primitive::Sphere(s) => sphere_meets_box(s, b),
        Primitive::Polygon(p) => polygon_meets_box(p, b),
        Primitive::Cone(c) => cone_meets_box(c, b),
    }
}

/// Arvo's test against the spherical shell.
fn sphere_meets_box(s: &Sphere, b: &Aabb) -> bool {
    let mut nearest = 0.0;
    let mut farthest = 0.0;
    for axis in 0..3 {
        let c = s.centre[axis];
        let (lo, hi) = (b.min[axis] - c, b.max[axis] - c);
        if lo > 0.0 {
            nearest += lo * lo;
        } else if hi < 0.0 {
            nearest += hi * hi;
        }
        farthest += (lo * lo).max(hi * hi);
    }
    let r2 = s.radius * s.radius;
    nearest <= r2 && r2 <= farthest
}

/// Sutherland–Hodgman clipping of the region the polygon's inside test
/// accepts (its [`Polygon::accepted_corners`]) to the box.
fn polygon_meets_box(p: &Polygon, b: &Aabb) -> bool {
    // The plane must pass through the box: corners on both sides (or on it).
    let (n, offset) = (p.normal(), p.normal().dot(p.vertices()[0]));
    let (mut below, mut above) = (false, false);
    for corner in corners(b) {
        let d = n.dot(corner) - offset;
        below |= d <= 0.0;
        above |= d >= 0.0;
    }
    if !(below && above) {
        return false;
    }
    let mut poly: Vec<Vec3> = p.accepted_corners().collect();
    let mut next = Vec::with_capacity(poly.len() + 6);
    for axis in 0..3 {
        for (bound, keep_above) in [(b.min[axis], true), (b.max[axis], false)] {
            let inside = |v: &Vec3| {
                if keep_above {
                    v[axis] >= bound
                } else {
                    v[axis] <= bound
                }
            };
            next.clear();
            for (i, &cur) in poly.iter().enumerate() {
                let prev = poly[(i + poly.len() - 1) % poly.len()];
                let (cur_in, prev_in) = (inside(&cur), inside(&prev));
                if cur_in != prev_in {
                    let s = (bound - prev[axis]) / (cur[axis] - prev[axis]);
                    next.push((prev + (cur - prev) * s).with_axis(axis, bound));
                }
                if cur_in {
                    next.push(cur);
                }
            }
            if next.is_empty() {
                return false;
            }
            std::mem::swap(&mut poly, &mut next);
        }
    }
    true
}

/// The conservative cone test described in the module documentation.
fn cone_meets_box(c: &Cone, b: &Aabb) -> bool {
    let (base, apex) = (c.base(), c.apex());
    let (rb, ra) = (c.base_radius(), c.apex_radius());
    let height = (apex - base).length();
    let axis = (apex - base) / height;
    let spread = Vec3::new(
        (1.0 - axis.x * axis.x).max(0.0).sqrt(),
        (1.0 - axis.y * axis.y).max(0.0).sqrt(),
        (1.0 - axis.z * axis.z).max(0.0).sqrt(),
    );
    let circle_box = |f: f64| {
        let centre = base + (apex - base) * f;
        let e = spread * (rb + (ra - rb) * f);
        Aabb::new(centre - e, centre + e)
    };
    let pieces = CONE_SLICES as f64;
    let near_a_piece = (0..CONE_SLICES).any(|i| {
        circle_box(i as f64 / pieces)
            .union(&circle_box((i + 1) as f64 / pieces))
            .overlaps(b)
    });
    if !near_a_piece {
        return false;
    }
    let slope = (ra - rb) / height;
    let strictly_inside = |p: Vec3| {
        let q = p - base;
        let s = q.dot(axis);
        (q - axis * s).length() < rb + slope * s
    };
    !corners(b).into_iter().all(strictly_inside)
}

fn corners(b: &Aabb) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        Vec3::new(
            if i & 1 == 0 { b.min.x } else { b.max.x },
            if i & 2 == 0 { b.min.y } else { b.max.y },
            if i & 4 == 0 { b.min.z } else { b.max.z },
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::octree::{NodeId, Octree, OctreeOptions};
    use crate::math::Ray;
    use crate::scene::generate::Generator;

    /// Every leaf whose closed box holds `p`.
    fn leaves_holding(tree: &Octree, id: NodeId, p: Vec3, out: &mut Vec<NodeId>) {
        let node = tree.node(id);
        if !node.bounds.contains(p) {
            return;
        }
        if node.is_leaf() {
            out.push(id);
        } else {
            for octant in 0..8 {
                leaves_holding(tree, node.child(octant), p, out);
            }
        }
    }

    /// With exact overlap, the tree follows its rule (`validate_with`), and
    /// every surface point that the intersection routines produce lies only
    /// in leaves that store its object.
    fn check_exact_tree(objects: &[Primitive], rays: usize, what: &str) {
        let options = OctreeOptions {
            max_objects: 2,
            max_depth: 8,
            exact_overlap: true,
            ..OctreeOptions::default()
        };
        let tree = Octree::build(objects, options);
        tree.validate_with(objects).unwrap();
        let root = tree.root().bounds;
        let (mut state, mut leaves) = (0x5eed_u64, vec![]);
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..rays {
            let o = root.min + root.extent().mul_elem(Vec3::new(next(), next(), next()));
            let d = Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5);
            if d.length() < 1e-3 {
                continue;
            }
            let ray = Ray::new(o, d, 0.0, f64::INFINITY);
            for (i, object) in objects.iter().enumerate() {
                let Some(t) = object.intersect(&ray) else {
                    continue;
                };
                leaves.clear();
                leaves_holding(&tree, 0, ray.at(t), &mut leaves);
                for &leaf in &leaves {
                    assert!(
                        tree.objects(leaf).contains(&(i as u32)),
                        "{what}: object {i} hit at {:?} in leaf {leaf}, which does not store it",
                        ray.at(t)
                    );
                }
            }
        }
    }

    #[test]
    fn exact_trees_store_every_surface_point() {
        for generator in Generator::all() {
            let scene = generator.scene(3).unwrap();
            check_exact_tree(&scene.objects, 600, generator.name());
        }
        for name in ["gears-4", "teapot-6"] {
            let scene = crate::scene::spd_scene(name);
            check_exact_tree(&scene.objects, 40, name);
        }
    }

    fn cube(centre: Vec3, half: f64) -> Aabb {
        Aabb::new(centre - Vec3::splat(half), centre + Vec3::splat(half))
    }

    #[test]
    fn sphere_shell_not_ball() {
        let s = Primitive::Sphere(Sphere::new(Vec3::ZERO, 2.0));
        // Entirely inside the ball: the surface does not meet it.
        assert!(!surface_meets_box(&s, &cube(Vec3::ZERO, 0.5)));
        // Straddling the shell.
        assert!(surface_meets_box(&s, &cube(Vec3::new(2.0, 0.0, 0.0), 0.1)));
        // Outside, near a corner of the bounding box.
        assert!(!surface_meets_box(&s, &cube(Vec3::splat(1.8), 0.1)));
        // Containing the whole sphere.
        assert!(surface_meets_box(&s, &cube(Vec3::ZERO, 3.0)));
    }

    #[test]
    fn polygon_clipping() {
        let tri = Primitive::Polygon(
            Polygon::new(
                vec![
                    Vec3::new(0.0, 0.0, 0.0),
                    Vec3::new(4.0, 0.0, 0.0),
                    Vec3::new(0.0, 4.0, 0.0),
                ],
                None,
            )
            .unwrap(),
        );
        assert!(surface_meets_box(
            &tri,
            &cube(Vec3::new(1.0, 1.0, 0.0), 0.1)
        ));
        // In the bounding box, beyond the hypotenuse.
        assert!(!surface_meets_box(
            &tri,
            &cube(Vec3::new(3.0, 3.0, 0.0), 0.5)
        ));
        // Off the plane.
        assert!(!surface_meets_box(
            &tri,
            &cube(Vec3::new(1.0, 1.0, 1.0), 0.5)
        ));
        // Touching the hypotenuse at one corner of the box.
        assert!(surface_meets_box(
            &tri,
            &Aabb::new(Vec3::new(2.0, 2.0, -1.0), Vec3::new(3.0, 3.0, 1.0))
        ));
        // A box inside the polygon's interior, its boundary far away.
        assert!(surface_meets_box(
            &tri,
            &cube(Vec3::new(0.5, 0.5, 0.0), 0.01)
        ));
    }

    #[test]
    fn cone_rejects_inside_and_far_pieces() {
        let c =
            Primitive::Cone(Cone::new(Vec3::ZERO, 1.0, Vec3::new(10.0, 10.0, 10.0), 1.0).unwrap());
        // Inside the tube.
        assert!(!surface_meets_box(&c, &cube(Vec3::splat(5.0), 0.2)));
        // On the wall.
        let wall = Vec3::splat(5.0) + Vec3::new(1.0, -1.0, 0.0).normalize();
        assert!(surface_meets_box(&c, &cube(wall, 0.05)));
        // In the cone's bounding box but far from the diagonal tube.
        assert!(!surface_meets_box(&c, &cube(Vec3::new(9.0, 1.0, 1.0), 0.5)));
    }
}
