//! The octree walk as the beam tracer needs it: continue a ray's
//! leaf-to-leaf traversal from a given node, and find a node's neighbour
//! across a face with the walk's own neighbour finder, so that beams and
//! the rays they hand over share one octree and one set of links.
//!
//! Invariant: `trace_from(node, ray, best)` and `trace_after(node, ray,
//! best)` return brute force's first hit of `ray` whenever `best` is the
//! earliest hit of the objects in the leaves the ray crossed before `node`
//! (before and in `node`, for `trace_after`), or earlier still.

use super::traversal::{exit_face, LeafToLeaf, NeighbourFinder};
use super::{Face, NodeId, Octree};
use crate::accel::{Accelerator, Hit};
use crate::math::Ray;
use crate::stats::RayCounters;

/// A ray-by-ray octree traversal that can be resumed at any node.
pub trait OctreeWalk: Accelerator {
    fn tree(&self) -> &Octree;
    /// The earlier of `best` and the ray's hits in the leaves from node
    /// `node` on, `node` included.
    fn trace_from(
        &self,
        node: NodeId,
        ray: &Ray,
        best: Option<Hit>,
        counters: &mut RayCounters,
    ) -> Option<Hit>;
    /// The same from the leaf after node `node` along the ray.
    fn trace_after(
        &self,
        node: NodeId,
        ray: &Ray,
        best: Option<Hit>,
        counters: &mut RayCounters,
    ) -> Option<Hit>;
    /// The equal-or-larger neighbour of `node` across `face` by the walk's
    /// neighbour finder; `None` on the root's boundary.
    fn neighbour(&self, node: NodeId, face: Face, counters: &mut RayCounters) -> Option<NodeId>;
    /// The name of the walk's neighbour finder.
    fn finder_name(&self) -> &'static str;
}

impl<F: NeighbourFinder> OctreeWalk for LeafToLeaf<'_, F> {
    fn tree(&self) -> &Octree {
        LeafToLeaf::tree(self)
    }

    fn trace_from(
        &self,
        node: NodeId,
        ray: &Ray,
        best: Option<Hit>,
        counters: &mut RayCounters,
    ) -> Option<Hit> {
        let tree = LeafToLeaf::tree(self);
        let t_enter = tree.node(node).bounds.slab_unclipped(ray).0.max(ray.t_min);
        let leaf = tree.descend(node, ray, t_enter, &mut counters.traversal_steps);
        LeafToLeaf::trace_from(self, leaf, t_enter, ray, best, counters)
    }

    fn trace_after(
        &self,
        node: NodeId,
        ray: &Ray,
        best: Option<Hit>,
        counters: &mut RayCounters,
    ) -> Option<Hit> {
        let tree = LeafToLeaf::tree(self);
        let Some((t_exit, face)) = exit_face(&tree.node(node).bounds, ray) else {
            return best;
        };
        counters.neighbour_lookups += 1;
        match self
            .finder()
            .next_leaf(tree, node, face, ray, t_exit, counters)
        {
            Some(next) => LeafToLeaf::trace_from(self, next, t_exit, ray, best, counters),
            None => best,
        }
    }

    fn neighbour(&self, node: NodeId, face: Face, counters: &mut RayCounters) -> Option<NodeId> {
        self.finder()
            .neighbour(LeafToLeaf::tree(self), node, face, counters)
    }

    fn finder_name(&self) -> &'static str {
        self.finder().name()
    }
}
