//! Ray-by-ray octree traversal, leaf to leaf, with a choice of neighbour
//! finder: Glassner's root descent (Glassner 1984, "Space subdivision for
//! fast ray tracing"), Samet's common-ancestor method (Samet 1989,
//! "Implementing ray tracing with octrees and neighbor finding") or
//! precomputed links (Endl & Sommer 1994). One loop serves all three; the
//! finder is a type parameter ([`NeighbourFinder`]).
//!
//! The walk: find the leaf holding the ray just past its start (the later
//! of `t_min` and the root's entry), test its objects, take the exit face
//! (the axis whose far plane has the smallest parameter, [`exit_face`]),
//! move to the neighbour across it and descend to the leaf holding the ray
//! just past the exit parameter ([`Octree::descend`]).
//!
//! Invariants:
//! - *Exact.* The best hit is kept over every leaf visited
//!   (`candidates::closest`), and the walk stops after a leaf whose exit
//!   parameter is at or past the best `t`, the ray's `t_max` or the root's
//!   exit. Since object boxes are grown by [`Octree::margin`], a surface
//!   point within rounding of a visited leaf is stored in it, so no
//!   earlier or tied hit can lie in a leaf not yet visited.
//! - *Monotone.* Leaf parameters never decrease: a split plane's parameter
//!   is computed from the same `f64` at every level, and `descend` treats a
//!   plane crossed at or before `t` as crossed, so a plane once crossed
//!   stays crossed. Through an edge or corner the walk may visit leaves the
//!   ray only touches (zero-length intervals), at most one per axis crossed
//!   at the same parameter, so it never revisits a leaf and visits at most
//!   every leaf once. The loop is bounded by the number of nodes; should
//!   that bound ever be reached, the remaining answer is computed by brute
//!   force, so even a broken invariant could not make a result inexact.
//! - Zero direction components never produce NaN: an axis along which the
//!   ray does not move (`inv_dir` infinite) has no exit plane, and
//!   `child_along` decides it by the origin alone.
//!
//! Counters: `traversal_steps` counts every node stepped onto (the root or
//! a neighbour, each level descended, and for Samet each level climbed and
//! mirrored back down); `neighbour_lookups` one per leaf left;
//! `levels_climbed` Samet's climb.

use super::{Face, NeighbourLinks, NodeId, Octree};
use crate::accel::candidates::{self, Mailbox, NoMailbox, RecentObjects};
use crate::accel::{Accelerator, Hit};
use crate::geometry::Primitive;
use crate::math::{Aabb, Ray};
use crate::stats::RayCounters;

/// How the walk finds the leaf after the one it leaves.
pub trait NeighbourFinder: Send + Sync {
    /// The leaf holding the ray just past `t_exit`, where it leaves `leaf`
    /// through `face`; `None` when that face lies on the root's boundary.
    fn next_leaf(
        &self,
        tree: &Octree,
        leaf: NodeId,
        face: Face,
        ray: &Ray,
        t_exit: f64,
        counters: &mut RayCounters,
    ) -> Option<NodeId>;

    /// The equal-or-larger neighbour of `node` across `face`; `None` when
    /// that face lies on the root's boundary.
    fn neighbour(
        &self,
        tree: &Octree,
        node: NodeId,
        face: Face,
        counters: &mut RayCounters,
    ) -> Option<NodeId>;

    /// The finder's name in reports and on the command line.
    fn name(&self) -> &'static str;

    /// The method's name and what it adds to the structure report.
    fn report(&self) -> serde_json::Value;
}

/// Glassner 1984: descend from the root to the leaf just past the exit.
pub struct RootDescent;

impl NeighbourFinder for RootDescent {
    #[inline]
    fn next_leaf(
        &self,
        tree: &Octree,
        leaf: NodeId,
        face: Face,
        ray: &Ray,
        t_exit: f64,
        counters: &mut RayCounters,
    ) -> Option<NodeId> {
        let (b, root) = (&tree.node(leaf).bounds, &tree.root().bounds);
        let axis = face.axis();
        let on_root_boundary = if face.positive() {
            b.max[axis] == root.max[axis]
        } else {
            b.min[axis] == root.min[axis]
        };
        if on_root_boundary {
            return None;
        }
        counters.traversal_steps += 1;
        Some(tree.descend(0, ray, t_exit, &mut counters.traversal_steps))
    }

    fn neighbour(
        &self,
        tree: &Octree,
        node: NodeId,
        face: Face,
        _counters: &mut RayCounters,
    ) -> Option<NodeId> {
        tree.neighbour_by_root_descent(node, face)
    }

    fn name(&self) -> &'static str {
        "root"
    }

    fn report(&self) -> serde_json::Value {
        serde_json::json!({ "neighbour_finder": "root descent (Glassner 1984)" })
    }
}

/// Samet 1989: climb to the common ancestor, mirror back down, then descend.
pub struct SametParent;

impl NeighbourFinder for SametParent {
    #[inline]
    fn next_leaf(
        &self,
        tree: &Octree,
        leaf: NodeId,
        face: Face,
        ray: &Ray,
        t_exit: f64,
        counters: &mut RayCounters,
    ) -> Option<NodeId> {
        let mut climbed = 0;
        let neighbour = tree.neighbour_samet(leaf, face, &mut climbed)?;
        counters.levels_climbed += climbed;
        // Up `climbed` levels, across to a sibling, down to the neighbour.
        let mirrored = tree.node(neighbour).depth as u64 + climbed - tree.node(leaf).depth as u64;
        counters.traversal_steps += climbed + 1 + mirrored;
        Some(tree.descend(neighbour, ray, t_exit, &mut counters.traversal_steps))
    }

    fn neighbour(
        &self,
        tree: &Octree,
        node: NodeId,
        face: Face,
        counters: &mut RayCounters,
    ) -> Option<NodeId> {
        tree.neighbour_samet(node, face, &mut counters.levels_climbed)
    }

    fn name(&self) -> &'static str {
        "samet"
    }

    fn report(&self) -> serde_json::Value {
        serde_json::json!({ "neighbour_finder": "common ancestor (Samet 1989)" })
    }
}

/// Endl & Sommer 1994: follow the precomputed link, then descend.
impl NeighbourFinder for NeighbourLinks {
    #[inline]
    fn next_leaf(
        &self,
        tree: &Octree,
        leaf: NodeId,
        face: Face,
        ray: &Ray,
        t_exit: f64,
        counters: &mut RayCounters,
    ) -> Option<NodeId> {
        let neighbour = self.neighbour(leaf, face)?;
        counters.traversal_steps += 1;
        Some(tree.descend(neighbour, ray, t_exit, &mut counters.traversal_steps))
    }

    fn neighbour(
        &self,
        _tree: &Octree,
        node: NodeId,
        face: Face,
        _counters: &mut RayCounters,
    ) -> Option<NodeId> {
        NeighbourLinks::neighbour(self, node, face)
    }

    fn name(&self) -> &'static str {
        "links"
    }

    fn report(&self) -> serde_json::Value {
        serde_json::json!({
            "neighbour_finder": "links (Endl & Sommer 1994)",
            "link_bytes": self.bytes(),
            "link_build_seconds": self.build_seconds,
        })
    }
}

/// The parameter at which the ray leaves `bounds` and the face it leaves
/// through (the first axis of the smallest parameter on ties); `None` only
/// for a ray that moves along no axis.
#[inline]
pub fn exit_face(bounds: &Aabb, ray: &Ray) -> Option<(f64, Face)> {
    let mut exit: Option<(f64, Face)> = None;
    for axis in 0..3 {
        let inv = ray.inv_dir[axis];
        if !inv.is_finite() {
            continue;
        }
        let positive = inv > 0.0;
        let plane = if positive {
            bounds.max[axis]
        } else {
            bounds.min[axis]
        };
        let t = (plane - ray.origin[axis]) * inv;
        if exit.is_none_or(|(best, _)| t < best) {
            exit = Some((t, Face::new(axis, positive)));
        }
    }
    exit
}

/// Ray-by-ray traversal of an octree, leaf to leaf, with neighbour finder `F`.
pub struct LeafToLeaf<'s, F> {
    objects: &'s [Primitive],
    tree: Octree,
    finder: F,
    mailbox: bool,
}

/// Whether the walk went on to its natural end or ran into its step bound.
enum Walk {
    Done,
    Exhausted,
}

impl<'s, F: NeighbourFinder> LeafToLeaf<'s, F> {
    /// A traversal of `tree`, built over `objects`, with `finder`; with
    /// `mailbox` each ray tests an object at most once.
    pub fn new(objects: &'s [Primitive], tree: Octree, finder: F, mailbox: bool) -> Self {
        LeafToLeaf {
            objects,
            tree,
            finder,
            mailbox,
        }
    }

    pub fn tree(&self) -> &Octree {
        &self.tree
    }

    pub fn finder(&self) -> &F {
        &self.finder
    }

    /// The ray's parameter range inside the root, `(start, end)`, clipped to
    /// `(t_min, t_max)`; `None` when the ray misses the root.
    #[inline]
    pub fn root_range(&self, ray: &Ray) -> Option<(f64, f64)> {
        let (enter, exit) = self.tree.root().bounds.slab_unclipped(ray);
        let (start, end) = (enter.max(ray.t_min), exit.min(ray.t_max));
        (start <= end).then_some((start, end))
    }

    /// The leaf holding the ray just past `t`, counting the descent.
    #[inline]
    pub fn leaf_at(&self, ray: &Ray, t: f64, counters: &mut RayCounters) -> NodeId {
        counters.traversal_steps += 1;
        self.tree.descend(0, ray, t, &mut counters.traversal_steps)
    }

    /// Continues a closest-hit traversal from `leaf`, which the ray enters at
    /// parameter `t_enter`: the earlier of `best` and every hit found from
    /// `leaf` on, by the walk's stopping rule.
    ///
    /// Exact (equal to brute force) when `best` is the earliest hit of the
    /// objects stored in the leaves the ray crossed before `t_enter`, or an
    /// earlier hit; the beam tracer hands rays over this way.
    pub fn trace_from(
        &self,
        leaf: NodeId,
        t_enter: f64,
        ray: &Ray,
        best: Option<Hit>,
        counters: &mut RayCounters,
    ) -> Option<Hit> {
        match self.root_range(ray) {
            Some((_, end)) if t_enter <= end => self.closest_from(leaf, end, ray, best, counters),
            _ => best,
        }
    }

    fn closest_from(
        &self,
        leaf: NodeId,
        end: f64,
        ray: &Ray,
        best: Option<Hit>,
        counters: &mut RayCounters,
    ) -> Option<Hit> {
        if self.mailbox {
            self.closest_with(leaf, end, ray, best, &mut RecentObjects::new(), counters)
        } else {
            self.closest_with(leaf, end, ray, best, &mut NoMailbox, counters)
        }
    }

    fn closest_with<M: Mailbox>(
        &self,
        leaf: NodeId,
        end: f64,
        ray: &Ray,
        mut best: Option<Hit>,
        mailbox: &mut M,
        counters: &mut RayCounters,
    ) -> Option<Hit> {
        let mut visit = |ids: &[u32], c: &mut RayCounters| {
            candidates::closest(self.objects, ids, ray, &mut best, mailbox, c);
            best.map_or(f64::INFINITY, |b| b.t)
        };
        if let Walk::Exhausted = self.walk(leaf, end, ray, counters, &mut visit) {
            visit(&self.all_objects(), counters);
        }
        best
    }

    fn occluded_with<M: Mailbox>(
        &self,
        leaf: NodeId,
        end: f64,
        ray: &Ray,
        mailbox: &mut M,
        counters: &mut RayCounters,
    ) -> Option<u32> {
        let mut found = None;
        let mut visit = |ids: &[u32], c: &mut RayCounters| {
            found = candidates::any(self.objects, ids, ray, mailbox, c);
            if found.is_some() {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            }
        };
        if let Walk::Exhausted = self.walk(leaf, end, ray, counters, &mut visit) {
            visit(&self.all_objects(), counters);
        }
        found
    }

    fn all_objects(&self) -> Vec<u32> {
        (0..self.objects.len() as u32).collect()
    }

    /// The one traversal loop: visits leaves from `leaf` in ray order until
    /// a leaf's exit is at or past the bound `visit` returns (the best `t`
    /// so far), or at or past `end`, or on the root's boundary.
    #[inline]
    fn walk(
        &self,
        mut leaf: NodeId,
        end: f64,
        ray: &Ray,
        counters: &mut RayCounters,
        visit: &mut impl FnMut(&[u32], &mut RayCounters) -> f64,
    ) -> Walk {
        for _ in 0..self.tree.nodes.len() {
            let ids = self.tree.objects(leaf);
            counters.leaves_visited += 1;
            if ids.is_empty() {
                counters.empty_leaves_visited += 1;
            }
            let bound = visit(ids, counters);
            let Some((t_exit, face)) = exit_face(&self.tree.node(leaf).bounds, ray) else {
                return Walk::Done;
            };
            if bound <= t_exit || t_exit >= end {
                return Walk::Done;
            }
            counters.neighbour_lookups += 1;
            match self
                .finder
                .next_leaf(&self.tree, leaf, face, ray, t_exit, counters)
            {
                Some(next) => leaf = next,
                None => return Walk::Done,
            }
        }
        Walk::Exhausted
    }
}

impl<F: NeighbourFinder> Accelerator for LeafToLeaf<'_, F> {
    fn intersect(&self, ray: &Ray, counters: &mut RayCounters) -> Option<Hit> {
        let (start, end) = self.root_range(ray)?;
        let leaf = self.leaf_at(ray, start, counters);
        self.closest_from(leaf, end, ray, None, counters)
    }

    fn occluder(&self, ray: &Ray, counters: &mut RayCounters) -> Option<u32> {
        let (start, end) = self.root_range(ray)?;
        let leaf = self.leaf_at(ray, start, counters);
        if self.mailbox {
            self.occluded_with(leaf, end, ray, &mut RecentObjects::new(), counters)
        } else {
            self.occluded_with(leaf, end, ray, &mut NoMailbox, counters)
        }
    }

    fn structure(&self) -> serde_json::Value {
        let mut report = self.tree.report();
        if let (Some(map), serde_json::Value::Object(extra)) =
            (report.as_object_mut(), self.finder.report())
        {
            let link_bytes = extra.get("link_bytes").and_then(|b| b.as_u64());
            map.extend(extra);
            map.insert("mailbox".into(), self.mailbox.into());
            if let Some(link_bytes) = link_bytes {
                map.insert(
                    "bytes".into(),
                    (self.tree.bytes() as u64 + link_bytes).into(),
                );
            }
        }
        report
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::octree::OctreeOptions;
    use crate::accel::BruteForce;
    use crate::geometry::Sphere;
    use crate::math::Vec3;

    fn scene() -> Vec<Primitive> {
        (0..150)
            .map(|i| {
                let f = i as f64;
                Primitive::Sphere(Sphere::new(
                    Vec3::new(
                        (f * 0.37).sin() * 4.0,
                        (f * 0.71).cos() * 4.0,
                        (f * 1.3).sin() * 4.0,
                    ),
                    0.2 + 0.1 * (f * 0.5).cos(),
                ))
            })
            .collect()
    }

    /// Rays handed over mid-way (after the k-th leaf, with the best hit of
    /// the leaves before) finish with brute force's answer.
    #[test]
    fn trace_from_continues_a_walk_exactly() {
        let objects = scene();
        let options = OctreeOptions {
            max_objects: 2,
            max_depth: 6,
            exact_overlap: false,
            ..OctreeOptions::default()
        };
        let tracer = LeafToLeaf::new(
            &objects,
            Octree::build(&objects, options),
            SametParent,
            false,
        );
        let brute = BruteForce::new(&objects);
        let mut c = RayCounters::default();
        for i in 0..200 {
            let f = i as f64;
            let ray = Ray::new(
                Vec3::new(-9.0, (f * 0.3).sin() * 3.0, (f * 0.7).cos() * 3.0),
                Vec3::new(1.0, (f * 0.11).sin() * 0.4, (f * 0.13).cos() * 0.4),
                0.0,
                f64::INFINITY,
            );
            let expected = brute.intersect(&ray, &mut c);
            let Some((start, _)) = tracer.root_range(&ray) else {
                assert!(expected.is_none());
                continue;
            };
            for handover in 0..6 {
                let (mut leaf, mut t_enter) = (tracer.leaf_at(&ray, start, &mut c), start);
                let mut best = None;
                let mut left_root = false;
                for _ in 0..handover {
                    let tree = tracer.tree();
                    let ids = tree.objects(leaf);
                    candidates::closest(&objects, ids, &ray, &mut best, &mut NoMailbox, &mut c);
                    let (t_exit, face) = exit_face(&tree.node(leaf).bounds, &ray).unwrap();
                    match SametParent.next_leaf(tree, leaf, face, &ray, t_exit, &mut c) {
                        Some(next) => (leaf, t_enter) = (next, t_exit),
                        None => {
                            left_root = true;
                            break;
                        }
                    }
                }
                if left_root {
                    assert_eq!(best, expected, "ray {i}, walked out of the root");
                    break;
                }
                let got = tracer.trace_from(leaf, t_enter, &ray, best, &mut c);
                assert_eq!(got, expected, "ray {i}, handover after {handover} leaves");
            }
        }
    }
}
