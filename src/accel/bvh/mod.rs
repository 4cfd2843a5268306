//! Bounding-volume hierarchies of axis-aligned boxes.
//!
//! Two builders and two traversals over the same vocabulary:
//! - [`goldsmith_salmon`]: the incremental build of Goldsmith & Salmon (1987),
//!   traversed as Kay & Kajiya (1986) do in [`kay_kajiya`], a priority queue of
//!   boxes ordered by entry distance. This is the paper's "B.Box" competitor
//!   (Wilt's OORT library, 1994).
//! - [`sah`]: a binned surface-area-heuristic build (Wald 2007) flattened in
//!   depth-first order and traversed front to back with a stack: the modern
//!   baseline.
//!
//! Shared here: the padded reference boxes of the objects, the ray–box test,
//! the traversal that hands each object it reaches to a query
//! ([`crate::accel::query`]: closest hit, any hit), the cost model (MacDonald & Booth 1990; the estimate Goldsmith & Salmon
//! minimise) and [`validate`], the structural checker both hierarchies answer.
//!
//! Invariants of both hierarchies, checked by [`validate`]: every node's box
//! is the union of its children's boxes (so every child box lies inside its
//! parent's) and a leaf's box the union of its objects' reference boxes (tight
//! leaves); an interior node has at least two children and a leaf at least
//! one object; every object is reachable from the root exactly once.
//!
//! Exactness against brute force rests on two facts. (1) An object's
//! reference box is its bounding box padded by [`PADDING`] times the scene's
//! coordinate scale, far above the rounding of a slab test or of a hit point,
//! so the point `ray.at(t)` of every hit `t` that [`Primitive::intersect`]
//! reports lies strictly inside the boxes of every node holding the object,
//! whose computed entry distance is therefore below `t`. (2) Boxes are culled
//! only when their entry distance exceeds the best hit's `t` (ties are
//! entered), while objects are intersected with `t_max` one float above the
//! best `t`, so an object at the same `t` with a lower index still wins
//! through [`Hit::is_before`].

mod goldsmith_salmon;
mod kay_kajiya;
mod sah;
pub mod wide;

pub use goldsmith_salmon::{GoldsmithSalmonBvh, InsertionOrder};
pub use sah::{SahBvh, SahOptions};
pub use wide::WideOptions;

use super::query::{AnyHit, ClosestHit, ObjectQuery};
use super::Hit;
use crate::geometry::Primitive;
use crate::math::{Aabb, Ray, Vec3};
use crate::stats::RayCounters;
use std::fmt;

/// Padding of the reference boxes, relative to the largest coordinate
/// magnitude of the scene. The rounding it must cover is a few units in the
/// last place (about `1e-16` relative) of coordinates as large as a ray's
/// origin, so the padding holds for ray origins up to about a million scene
/// scales from the scene.
pub(crate) const PADDING: f64 = 1e-9;

/// Cost of one ray–box test in the cost model, the unit.
const BOX_TEST_COST: f64 = 1.0;
/// Cost of one ray–object intersection test in the cost model, in box tests.
const OBJECT_TEST_COST: f64 = 1.0;

/// The boxes the hierarchies are built over: each object's bounds padded by
/// [`PADDING`] times the largest coordinate magnitude among all bounds.
pub(crate) fn reference_boxes(objects: &[Primitive]) -> Vec<Aabb> {
    let bounds: Vec<Aabb> = objects.iter().map(Primitive::bounds).collect();
    let scale = bounds.iter().fold(0.0_f64, |s, b| s.max(b.magnitude()));
    let margin = PADDING * scale;
    bounds.iter().map(|b| b.expanded(margin)).collect()
}

/// The slab test specialised for one ray tested against many boxes: the
/// near and far planes of each axis are chosen once from the direction's
/// signs. Same arithmetic as [`Aabb::slab`], so the same answers, including
/// for axis-parallel rays: a `0 * inf = NaN` slab bound is ignored by
/// `f64::max`/`f64::min`, the axis then not restricting the interval.
#[derive(Clone, Copy, Debug)]
struct BoxTest {
    origin: Vec3,
    inv_dir: Vec3,
    negative: [bool; 3],
    t_min: f64,
}

impl BoxTest {
    fn new(ray: &Ray) -> BoxTest {
        let inv = ray.inv_dir;
        BoxTest {
            origin: ray.origin,
            inv_dir: inv,
            negative: [inv.x < 0.0, inv.y < 0.0, inv.z < 0.0],
            t_min: ray.t_min,
        }
    }

    /// The distance at which the ray enters `b` within `[t_min, t_max]`, or
    /// `None` when it misses it there. The interval is closed: a box whose
    /// entry equals `t_max` is entered.
    #[inline(always)]
    fn entry(&self, b: &Aabb, t_max: f64) -> Option<f64> {
        #[inline(always)]
        fn axis(lo: f64, hi: f64, origin: f64, inv: f64, negative: bool) -> (f64, f64) {
            let (near, far) = if negative { (hi, lo) } else { (lo, hi) };
            ((near - origin) * inv, (far - origin) * inv)
        }
        let (o, inv, neg) = (self.origin, self.inv_dir, self.negative);
        let (nx, fx) = axis(b.min.x, b.max.x, o.x, inv.x, neg[0]);
        let (ny, fy) = axis(b.min.y, b.max.y, o.y, inv.y, neg[1]);
        let (nz, fz) = axis(b.min.z, b.max.z, o.z, inv.z, neg[2]);
        let enter = self.t_min.max(nx).max(ny).max(nz);
        let exit = t_max.min(fx).min(fy).min(fz);
        (enter <= exit).then_some(enter)
    }
}

/// A hierarchy's traversal: reaches every object whose boxes the ray enters
/// before the query's cull distance, and hands it to the query.
trait Traversal {
    fn objects(&self) -> &[Primitive];
    fn traverse<Q: ObjectQuery>(&self, ray: &Ray, query: &mut Q, counters: &mut RayCounters);
}

/// The closest hit of `ray` through `bvh`.
fn closest_hit(bvh: &impl Traversal, ray: &Ray, counters: &mut RayCounters) -> Option<Hit> {
    let mut query = ClosestHit::new(bvh.objects(), ray);
    bvh.traverse(ray, &mut query, counters);
    query.best()
}

/// Whether anything blocks `ray` through `bvh`.
fn any_hit(bvh: &impl Traversal, ray: &Ray, counters: &mut RayCounters) -> Option<u32> {
    let mut query = AnyHit::new(bvh.objects(), ray);
    bvh.traverse(ray, &mut query, counters);
    query.found()
}

/// What a node of a hierarchy holds, as [`validate`] sees it.
enum Contents<N> {
    /// Child nodes, each with its box.
    Interior(Vec<(Aabb, N)>),
    /// Objects, by index.
    Leaf(Vec<u32>),
}

/// A hierarchy seen node by node, the view [`validate`] checks.
trait Hierarchy {
    type Node: Copy;
    /// The root with its box; `None` for an empty hierarchy.
    fn root(&self) -> Option<(Aabb, Self::Node)>;
    fn contents(&self, node: Self::Node) -> Contents<Self::Node>;
    /// Memory of the structure in bytes.
    fn bytes(&self) -> usize;
}

/// The structure report of a hierarchy and the invariants it breaks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BvhReport {
    pub objects: usize,
    /// Interior nodes and leaves.
    pub nodes: usize,
    pub leaves: usize,
    /// Depth of the deepest leaf; the root is at depth 0.
    pub max_depth: usize,
    /// Number of nodes at each depth.
    pub nodes_per_level: Vec<usize>,
    /// The cost model's estimate for a ray that enters the root: box tests
    /// plus weighted object tests (`BOX_TEST_COST`, `OBJECT_TEST_COST`).
    pub sah_cost: f64,
    pub bytes: usize,
    /// Broken invariants, one line each.
    pub errors: Vec<String>,
}

impl BvhReport {
    pub fn is_valid(&self) -> bool {
        self.errors.is_empty()
    }

    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "objects": self.objects,
            "nodes": self.nodes,
            "interior_nodes": self.nodes - self.leaves,
            "leaves": self.leaves,
            "max_depth": self.max_depth,
            "nodes_per_level": self.nodes_per_level,
            "sah_cost": self.sah_cost,
            "bytes": self.bytes,
            "valid": self.is_valid(),
        })
    }
}

impl fmt::Display for BvhReport {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        writeln!(
            f,
            "{} objects, {} nodes ({} leaves), max depth {}, SAH cost {:.3}, {} bytes",
            self.objects, self.nodes, self.leaves, self.max_depth, self.sah_cost, self.bytes
        )?;
        writeln!(f, "nodes per level: {:?}", self.nodes_per_level)?;
        for e in &self.errors {
            writeln!(f, "error: {e}")?;
        }
        Ok(())
    }
}

/// Most errors [`validate`] lists; it counts the rest.
const MAX_LISTED_ERRORS: usize = 20;

/// Checks the invariants of the module doc on `h`, whose objects have the
/// reference boxes `boxes`, and measures it.
fn validate<H: Hierarchy>(h: &H, boxes: &[Aabb]) -> BvhReport {
    let mut report = BvhReport {
        objects: boxes.len(),
        bytes: h.bytes(),
        ..BvhReport::default()
    };
    let mut errors = vec![];
    let mut seen = vec![0u32; boxes.len()];
    // A tree whose interior nodes have two children or more and whose leaves
    // hold an object or more has fewer than twice as many nodes as objects.
    let node_limit = 2 * boxes.len();
    let mut cost = 0.0;
    let root = h.root();
    let root_area = root.map_or(0.0, |(b, _)| b.area());
    let mut stack: Vec<(Aabb, H::Node, usize)> = root.map(|(b, n)| (b, n, 0)).into_iter().collect();
    if root.is_none() && !boxes.is_empty() {
        errors.push(format!("{} objects but no root", boxes.len()));
    }
    while let Some((bounds, node, depth)) = stack.pop() {
        report.nodes += 1;
        if report.nodes > node_limit {
            errors.push(format!(
                "more than {node_limit} nodes: a cycle or empty nodes"
            ));
            break;
        }
        if report.nodes_per_level.len() <= depth {
            report.nodes_per_level.resize(depth + 1, 0);
        }
        report.nodes_per_level[depth] += 1;
        match h.contents(node) {
            Contents::Interior(children) => {
                cost += BOX_TEST_COST * bounds.area() * children.len() as f64;
                if children.len() < 2 {
                    errors.push(format!(
                        "interior node at depth {depth} has {} children",
                        children.len()
                    ));
                }
                let union = children.iter().fold(Aabb::EMPTY, |u, (b, _)| u.union(b));
                for (b, _) in &children {
                    if !bounds.contains_box(b) {
                        errors.push(format!(
                            "child box {b:?} at depth {} outside its parent {bounds:?}",
                            depth + 1
                        ));
                    }
                }
                if union != bounds {
                    errors.push(format!(
                        "node box {bounds:?} at depth {depth} is not the union of its children's {union:?}"
                    ));
                }
                stack.extend(children.into_iter().map(|(b, n)| (b, n, depth + 1)));
            }
            Contents::Leaf(objects) => {
                report.leaves += 1;
                report.max_depth = report.max_depth.max(depth);
                cost += OBJECT_TEST_COST * bounds.area() * objects.len() as f64;
                if objects.is_empty() {
                    errors.push(format!("empty leaf at depth {depth}"));
                }
                let mut union = Aabb::EMPTY;
                for &o in &objects {
                    match (boxes.get(o as usize), seen.get_mut(o as usize)) {
                        (Some(b), Some(count)) => {
                            union = union.union(b);
                            *count += 1;
                        }
                        _ => errors.push(format!("leaf holds unknown object {o}")),
                    }
                }
                if union != bounds {
                    errors.push(format!(
                        "leaf box {bounds:?} at depth {depth} is not tight: its objects span {union:?}"
                    ));
                }
            }
        }
    }
    for (object, &count) in seen.iter().enumerate() {
        if count != 1 {
            errors.push(format!("object {object} reachable {count} times"));
        }
    }
    report.sah_cost = if root_area > 0.0 {
        cost / root_area
    } else {
        0.0
    };
    if errors.len() > MAX_LISTED_ERRORS {
        let more = errors.len() - MAX_LISTED_ERRORS;
        errors.truncate(MAX_LISTED_ERRORS);
        errors.push(format!("and {more} more errors"));
    }
    report.errors = errors;
    report
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::Accelerator;
    use crate::random::SplitMix64;
    use crate::scene::{nff, ParseOptions, Scene};

    pub(super) use crate::scene::generate::random_scene;
    pub(super) use crate::scene::spd_scene;

    #[test]
    fn box_test_agrees_with_aabb_slab() {
        let mut rng = SplitMix64(7);
        let boxes: Vec<Aabb> = (0..50)
            .map(|_| {
                let (a, b) = (rng.in_cube(2.0), rng.in_cube(2.0));
                Aabb::new(a.min(b), a.max(b))
            })
            .chain([
                Aabb::new(Vec3::ZERO, Vec3::ONE),
                Aabb::new(Vec3::ZERO, Vec3::new(0.0, 1.0, 1.0)),
            ])
            .collect();
        let mut rays = vec![];
        for _ in 0..200 {
            let d = rng.in_cube(1.0);
            if d.length() > 0.0 {
                rays.push(Ray::new(rng.in_cube(3.0), d, 0.0, 1.0 + 5.0 * rng.unit()));
            }
        }
        // Axis-parallel rays on the face planes of the unit box.
        for axis in 0..3 {
            for sign in [-1.0, 1.0] {
                let d = Vec3::ZERO.with_axis(axis, sign);
                for o in [
                    Vec3::ZERO,
                    Vec3::ONE,
                    Vec3::new(0.0, 0.5, 0.5),
                    Vec3::new(0.5, 0.0, 1.0),
                ] {
                    let o = o.with_axis(axis, -2.0 * sign + 0.5);
                    rays.push(Ray::new(o, d, 0.0, f64::INFINITY));
                }
            }
        }
        for ray in &rays {
            let test = BoxTest::new(ray);
            for b in &boxes {
                let expected = b.slab(ray).map(|(enter, _)| enter);
                let got = test.entry(b, ray.t_max);
                assert_eq!(
                    got.map(f64::to_bits),
                    expected.map(f64::to_bits),
                    "{ray:?} {b:?}"
                );
                assert!(got.is_none_or(|t| !t.is_nan()));
            }
        }
    }

    #[test]
    fn axis_parallel_ray_along_a_face_enters_the_box() {
        let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
        let r = Ray::new(
            Vec3::new(0.0, 0.5, -1.0),
            Vec3::new(0.0, 0.0, 1.0),
            0.0,
            f64::INFINITY,
        );
        assert_eq!(BoxTest::new(&r).entry(&b, r.t_max), Some(1.0));
    }

    #[test]
    fn hit_points_lie_strictly_inside_reference_boxes() {
        for scene in [random_scene(3, 80), axis_aligned_squares()] {
            let boxes = reference_boxes(&scene.objects);
            let mut rng = SplitMix64(11);
            let mut hits = 0;
            for _ in 0..4000 {
                let target = rng.in_cube(4.0);
                let origin = rng.in_cube(8.0);
                if (target - origin).length() == 0.0 {
                    continue;
                }
                let ray = Ray::new(origin, target - origin, 0.0, f64::INFINITY);
                let test = BoxTest::new(&ray);
                for (object, b) in scene.objects.iter().zip(&boxes) {
                    if let Some(t) = object.intersect(&ray) {
                        hits += 1;
                        let entry = test.entry(b, t).expect("a hit lies in its reference box");
                        assert!(entry < t, "entry {entry} not before hit {t}");
                    }
                }
            }
            assert!(hits > 100);
        }
    }

    /// Axis-aligned squares in the planes x, y, z = k / 3: a hit's `t` comes
    /// from the plane equation, its box's slab from a multiplication by the
    /// reciprocal, and the two differ in the last place.
    fn axis_aligned_squares() -> Scene {
        let mut text =
            String::from("v from 0 -10 3 at 0 0 0 up 0 0 1 angle 45 hither 1 resolution 8 8\n");
        for k in -6..=6 {
            let c = k as f64 / 3.0;
            let corners = [(-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)];
            for axis in 0..3 {
                text += "p 4\n";
                for (u, v) in corners {
                    let p = match axis {
                        0 => Vec3::new(c, u, v),
                        1 => Vec3::new(u, c, v),
                        _ => Vec3::new(u, v, c),
                    };
                    text += &format!("{} {} {}\n", p.x, p.y, p.z);
                }
            }
        }
        nff::parse(text.as_bytes(), "<test>", &ParseOptions::default()).expect("test scene parses")
    }

    #[test]
    fn ties_in_t_go_to_the_lower_index_as_in_brute_force() {
        // Every object three times, the copies far apart in file order, so
        // that every hit is a three-way tie in `t`.
        for base in [random_scene(21, 60), axis_aligned_squares()] {
            let n = base.objects.len();
            let objects: Vec<Primitive> = (0..3 * n)
                .map(|i| base.objects[(i * 7) % n].clone())
                .collect();
            assert_matches_brute_force(&objects);
        }
    }

    fn assert_matches_brute_force(objects: &[Primitive]) {
        let brute = crate::accel::BruteForce::new(objects);
        let gs_file = GoldsmithSalmonBvh::new(objects, InsertionOrder::File);
        let gs_shuffled = GoldsmithSalmonBvh::new(objects, InsertionOrder::Shuffled { seed: 3 });
        let sah = SahBvh::new(objects, SahOptions::default());
        let methods: [&dyn Accelerator; 3] = [&gs_file, &gs_shuffled, &sah];
        let mut rng = SplitMix64(5);
        let mut c = RayCounters::default();
        let mut hits = 0;
        for _ in 0..3000 {
            let (origin, target) = (rng.in_cube(8.0), rng.in_cube(4.0));
            if (target - origin).length() == 0.0 {
                continue;
            }
            let ray = Ray::new(origin, target - origin, 1e-9, f64::INFINITY);
            let expected = brute.intersect(&ray, &mut c);
            hits += expected.is_some() as usize;
            for method in methods {
                let got = method.intersect(&ray, &mut c);
                assert_eq!(
                    got.map(|h| (h.object, h.t.to_bits())),
                    expected.map(|h| (h.object, h.t.to_bits())),
                    "{ray:?}"
                );
                assert_eq!(method.occluded(&ray, &mut c), expected.is_some());
            }
        }
        assert!(hits > 500, "{hits} hits");
    }
}
