//! The octree: the scene's box split recursively at its centre into eight
//! equal octants (Glassner 1984; the paper's object-coherence structure).
//!
//! Build rule: an object is stored in every child whose box its bounding box
//! overlaps (closed intervals: touching counts); a node becomes a leaf when it
//! holds at most `max_objects` objects or reaches `max_depth` (root depth 0).
//! Two further rules bound the tree whatever the scene (coincident,
//! concentric or nested objects, many polygons sharing a vertex): a node is
//! a leaf when every one of its eight children would hold all its objects
//! (no split separates them), and when splitting it would pass the build's
//! budget of 64 nodes and 64 object references per object (plus 2^20 of
//! each); both are counted in the structure report (`leaves_unseparated`,
//! `leaves_at_budget`). Any such tree is as exact as another: exactness
//! rests on where objects are stored, not on how deep the tree is.
//! Object boxes are grown by [`Octree::margin`], a length far above rounding
//! error and far below any feature (a billionth of the scene's diagonal), so
//! that a surface point computed within rounding of a cell face is stored on
//! both sides; this is what makes every traversal exact. The root is the
//! scene's box grown by the same margin ([`GrownBounds`], shared with the
//! grid).
//!
//! With [`OctreeOptions::exact_overlap`] an object is further kept only in
//! the children whose box, grown by twice the margin, its *surface* meets
//! ([`overlap`]: Arvo's test for spheres, Sutherland–Hodgman clipping for
//! polygons, a conservative test for cones); the extra margin absorbs the
//! rounding of the test itself, so no cell within rounding of a surface point
//! loses the object.
//!
//! Defaults, chosen by measurement (`docs/design/defaults.md`,
//! sweep `octree-rule` of `docs/bench/sweeps.sh`): `octree-links` rendering balls-4, teapot-6,
//! gears-4 and paper-random at 512x512 with primary and shadow rays, one
//! thread, for `max_objects` in {1, 2, 4, 8} and `max_depth` in
//! {6, 8, 10, 12}; per rule the least process CPU time over several runs
//! (build included), divided by the scene's best and summed over the scenes
//! (4 would be best everywhere). Small `max_objects` with deep limits grow
//! to millions of nodes where objects share a vertex or overlap (teapot-6,
//! gears-4) and lose on build time alone; depth 6 caps the tree but
//! quadruples the tests per ray on balls-4. The rules (8, 8) and (8, 10)
//! came out best and within noise of each other (scores 4.21 and 4.28 in
//! the final interleaved run, (8, 10) first in the first sweep); (8, 10) is
//! the default for its headroom on larger scenes. `max_objects` 12 and 16
//! were no better. The paper's scene 2 uses "at most two objects per node":
//! pass `--max-objects 2` for it.
//!
//! Layout: nodes in one vector, the root first; an interior node's eight
//! children are contiguous, in octant order (bit 0: high x, bit 1: high y,
//! bit 2: high z). A child's box is bounded by its parent's centre, the very
//! same `f64`, so a ray's parameter at a split plane is computed identically
//! at every level. Leaves index a shared list of object ordinals, ascending.
//!
//! Invariants (checked by [`Octree::validate`] and, with the objects,
//! [`Octree::validate_with`]): each object is in every leaf its grown box
//! overlaps and in no other (with exact overlap: in exactly those of them
//! whose grown box its surface meets); children tile their parent; depth and
//! parent links are consistent.
//!
//! Traversals: [`LeafToLeaf`] (ray by ray, leaf to leaf, with the root,
//! Samet or link neighbour finders; resumable at any node through
//! [`OctreeWalk`], as the beam tracer's hand-over needs) and [`Revelles`]
//! (top-down parametric).

mod neighbours;
pub mod overlap;
mod revelles;
mod traversal;
mod walk;

pub use neighbours::{Face, NeighbourLinks};
pub use revelles::Revelles;
pub use traversal::{exit_face, LeafToLeaf, NeighbourFinder, RootDescent, SametParent};
pub use walk::OctreeWalk;

use crate::geometry::Primitive;
use crate::math::{Aabb, Ray, Vec3};
use std::ops::Range;

/// Index of a node in [`Octree::nodes`].
pub type NodeId = u32;

/// The parent of the root.
pub const NO_NODE: NodeId = u32::MAX;

/// Octree build rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OctreeOptions {
    /// A node with at most this many objects is a leaf (default 8, chosen by
    /// measurement, see the module documentation).
    pub max_objects: usize,
    /// A node at this depth is a leaf (root depth 0; default 10).
    pub max_depth: u32,
    /// Keep an object only in the cells its surface meets, not every cell
    /// its bounding box overlaps.
    pub exact_overlap: bool,
    /// Traversals test each object at most once per ray even when it sits
    /// in several leaves (on by default, chosen by measurement: see
    /// [`crate::accel::candidates`]).
    pub mailbox: bool,
}

impl OctreeOptions {
    /// The deepest tree the builder accepts; deeper cells would approach the
    /// margin in size.
    pub const DEPTH_LIMIT: u32 = 24;
}

impl Default for OctreeOptions {
    fn default() -> OctreeOptions {
        OctreeOptions {
            max_objects: 8,
            max_depth: 10,
            exact_overlap: false,
            mailbox: true,
        }
    }
}

/// The boxes every spatial subdivision of a scene shares: each object's box
/// grown by the margin, and the root (the scene's box grown by the same).
#[derive(Clone, Debug)]
pub struct GrownBounds {
    /// A billionth of the scene's diagonal: far above rounding error, far
    /// below any feature.
    pub margin: f64,
    pub root: Aabb,
    pub objects: Vec<Aabb>,
}

impl GrownBounds {
    pub fn new(objects: &[Primitive]) -> GrownBounds {
        let scene = crate::geometry::bounds_of(objects);
        let margin = if scene.is_empty() {
            1e-9
        } else {
            (scene.diagonal() * 1e-9).max(1e-300)
        };
        let root = if scene.is_empty() {
            Aabb::new(Vec3::splat(-margin), Vec3::splat(margin))
        } else {
            scene.expanded(margin)
        };
        GrownBounds {
            margin,
            root,
            objects: objects
                .iter()
                .map(|o| o.bounds().expanded(margin))
                .collect(),
        }
    }
}

/// One octree node.
#[derive(Clone, Copy, Debug)]
pub struct Node {
    pub bounds: Aabb,
    /// The split point of an interior node (the centre of `bounds`).
    pub centre: Vec3,
    pub parent: NodeId,
    /// First of the eight contiguous children, or [`NO_NODE`] for a leaf.
    pub first_child: NodeId,
    /// The leaf's objects: `object_refs[first_object..first_object + object_count]`.
    pub first_object: u32,
    pub object_count: u32,
    pub depth: u16,
    /// Which octant of its parent this node is.
    pub octant: u8,
}

impl Node {
    pub fn is_leaf(&self) -> bool {
        self.first_child == NO_NODE
    }

    pub fn child(&self, octant: usize) -> NodeId {
        self.first_child + octant as NodeId
    }
}

/// An octree over a scene's objects.
#[derive(Clone, Debug)]
pub struct Octree {
    pub nodes: Vec<Node>,
    pub object_refs: Vec<u32>,
    pub options: OctreeOptions,
    /// How much object boxes (and the root) were grown.
    pub margin: f64,
    /// The grown box of every object.
    pub object_bounds: Vec<Aabb>,
    /// Nodes made leaves by the rules beyond `options`.
    pub stops: BuildStops,
}

/// Nodes the build made leaves although they held more than
/// `max_objects` objects above the depth limit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BuildStops {
    /// Every child would have held every one of the node's objects.
    pub unseparated: u32,
    /// The split would have passed the node or reference budget.
    pub budget: u32,
}

/// The build's budget: at most [`Budget::NODES_PER_OBJECT`] nodes and
/// [`Budget::REFS_PER_OBJECT`] object references per object (plus a
/// floor for small scenes), so that no scene, however its objects
/// overlap, can make the tree outgrow memory.
struct Budget {
    nodes: usize,
    max_refs: u64,
    /// References held by the leaves and the nodes still to split.
    refs: u64,
}

impl Budget {
    const NODES_PER_OBJECT: usize = 64;
    const REFS_PER_OBJECT: u64 = 64;
    const FLOOR: usize = 1 << 20;

    /// The budget of `n` objects, within what node and reference indices
    /// (`u32`) can address.
    fn for_objects(n: usize) -> Budget {
        let most = u32::MAX as u64 / 2;
        let floor = Self::FLOOR as u64;
        let nodes = (n as u64 * Self::NODES_PER_OBJECT as u64 + floor).min(most);
        Budget {
            nodes: nodes as usize,
            max_refs: (n as u64 * Self::REFS_PER_OBJECT + floor).min(most),
            refs: n as u64,
        }
    }
}

impl Octree {
    /// Builds the octree of `objects` by the rule in `options`.
    /// `options.max_depth` is clamped to [`OctreeOptions::DEPTH_LIMIT`].
    pub fn build(objects: &[Primitive], options: OctreeOptions) -> Octree {
        let options = OctreeOptions {
            max_depth: options.max_depth.min(OctreeOptions::DEPTH_LIMIT),
            ..options
        };
        let GrownBounds {
            margin,
            root: root_box,
            objects: object_bounds,
        } = GrownBounds::new(objects);
        let mut tree = Octree {
            nodes: vec![Node {
                bounds: root_box,
                centre: root_box.centre(),
                parent: NO_NODE,
                first_child: NO_NODE,
                first_object: 0,
                object_count: 0,
                depth: 0,
                octant: 0,
            }],
            object_refs: Vec::new(),
            options,
            margin,
            object_bounds,
            stops: BuildStops::default(),
        };
        let mut lists: Vec<u32> = (0..objects.len() as u32).collect();
        let mut budget = Budget::for_objects(objects.len());
        tree.subdivide(objects, 0, 0..lists.len(), &mut lists, &mut budget);
        tree
    }

    /// The box of octant `octant` of a node with box `bounds` split at `centre`.
    pub fn octant_box(bounds: &Aabb, centre: Vec3, octant: usize) -> Aabb {
        let pick = |bit: usize, axis: usize| {
            if octant >> bit & 1 == 1 {
                (centre[axis], bounds.max[axis])
            } else {
                (bounds.min[axis], centre[axis])
            }
        };
        let (x, y, z) = (pick(0, 0), pick(1, 1), pick(2, 2));
        Aabb::new(Vec3::new(x.0, y.0, z.0), Vec3::new(x.1, y.1, z.1))
    }

    /// Whether object `o` belongs in a node with box `bounds` by the build rule.
    fn belongs(&self, primitive: &Primitive, o: u32, bounds: &Aabb) -> bool {
        self.object_bounds[o as usize].overlaps(bounds)
            && (!self.options.exact_overlap
                || overlap::surface_meets_box(primitive, &bounds.expanded(2.0 * self.margin)))
    }

    /// The objects of `node`, `lists[objects]`, that belong in each of its
    /// octants by the build rule, ascending, appended to `lists`: the
    /// octants' ranges. Each object's box is compared once with the node's
    /// centre and sides, the same comparisons as [`Aabb::overlaps`] against
    /// each [`Octree::octant_box`], so the same answer as
    /// [`Octree::belongs`] per octant.
    fn split_by_octant(
        &self,
        primitives: &[Primitive],
        node: &Node,
        objects: Range<usize>,
        lists: &mut Vec<u32>,
    ) -> [Range<usize>; 8] {
        // The octants on the low and on the high side of each axis (octant
        // bit `axis` clear or set).
        const LOW: [u8; 3] = [0x55, 0x33, 0x0f];
        let (min, centre, max) = (node.bounds.min, node.centre, node.bounds.max);
        let octants_of = |o: u32| {
            let b = &self.object_bounds[o as usize];
            let mut octants = 0xffu8;
            for axis in 0..3 {
                let low = b.min[axis] <= centre[axis] && min[axis] <= b.max[axis];
                let high = b.min[axis] <= max[axis] && centre[axis] <= b.max[axis];
                octants &= if low { LOW[axis] } else { 0 } | if high { !LOW[axis] } else { 0 };
            }
            if self.options.exact_overlap {
                for octant in 0..8 {
                    let bounds = Octree::octant_box(&node.bounds, centre, octant);
                    if octants >> octant & 1 == 1
                        && !self.belongs(&primitives[o as usize], o, &bounds)
                    {
                        octants &= !(1 << octant);
                    }
                }
            }
            octants
        };
        // Each object's octants once, then counted and placed: each octant's
        // list in one run after the others.
        let masks: Vec<u8> = lists[objects.clone()]
            .iter()
            .map(|&o| octants_of(o))
            .collect();
        let mut counts = [0usize; 8];
        for &mask in &masks {
            for (octant, count) in counts.iter_mut().enumerate() {
                *count += (mask >> octant & 1) as usize;
            }
        }
        let mut next = [0usize; 8];
        let mut end = lists.len();
        let ranges: [Range<usize>; 8] = std::array::from_fn(|octant| {
            next[octant] = end;
            end += counts[octant];
            next[octant]..end
        });
        lists.resize(end, 0);
        for (i, mut mask) in objects.zip(masks) {
            let o = lists[i];
            while mask != 0 {
                let octant = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                lists[next[octant]] = o;
                next[octant] += 1;
            }
        }
        ranges
    }

    /// Makes node `id`, holding the objects `lists[objects]`, a leaf or
    /// splits it, by the build rule and within `budget`. `lists` is the
    /// stack of the object lists of the nodes being built: the children's
    /// pushed after their parent's, dropped once their subtrees are built.
    fn subdivide(
        &mut self,
        primitives: &[Primitive],
        id: NodeId,
        objects: Range<usize>,
        lists: &mut Vec<u32>,
        budget: &mut Budget,
    ) {
        let node = self.nodes[id as usize];
        let count = objects.len();
        let by_rule =
            count <= self.options.max_objects || node.depth as u32 >= self.options.max_depth;
        if !by_rule {
            let base = lists.len();
            let children = self.split_by_octant(primitives, &node, objects.clone(), lists);
            // The references after the split (`budget.refs` holds this node's).
            let after = budget.refs - count as u64 + (lists.len() - base) as u64;
            if children.iter().all(|c| c.len() == count) {
                // Every child would hold every object: no split separates them.
                self.stops.unseparated += 1;
            } else if self.nodes.len() + 8 > budget.nodes || after > budget.max_refs {
                self.stops.budget += 1;
            } else {
                budget.refs = after;
                let first_child = self.nodes.len() as NodeId;
                self.nodes[id as usize].first_child = first_child;
                for octant in 0..8 {
                    let bounds = Octree::octant_box(&node.bounds, node.centre, octant);
                    self.nodes.push(Node {
                        bounds,
                        centre: bounds.centre(),
                        parent: id,
                        first_child: NO_NODE,
                        first_object: 0,
                        object_count: 0,
                        depth: node.depth + 1,
                        octant: octant as u8,
                    });
                }
                for (octant, inside) in children.into_iter().enumerate() {
                    let child = first_child + octant as NodeId;
                    self.subdivide(primitives, child, inside, lists, budget);
                }
                lists.truncate(base);
                return;
            }
            lists.truncate(base);
        }
        let n = &mut self.nodes[id as usize];
        n.first_object = self.object_refs.len() as u32;
        n.object_count = count as u32;
        self.object_refs.extend_from_slice(&lists[objects]);
    }

    pub fn root(&self) -> &Node {
        &self.nodes[0]
    }

    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id as usize]
    }

    /// The objects of a leaf, ascending.
    pub fn objects(&self, id: NodeId) -> &[u32] {
        let n = &self.nodes[id as usize];
        &self.object_refs[n.first_object as usize..(n.first_object + n.object_count) as usize]
    }

    /// The octant of `node` that holds the ray just past parameter `t`,
    /// decided by the ray parameters at the split planes (a plane crossed at
    /// or before `t` counts as crossed), never by nudging a point.
    #[inline]
    pub fn child_along(node: &Node, ray: &Ray, t: f64) -> usize {
        let mut octant = 0;
        for axis in 0..3 {
            let d = ray.dir[axis];
            let high = if d > 0.0 {
                (node.centre[axis] - ray.origin[axis]) * ray.inv_dir[axis] <= t
            } else if d < 0.0 {
                (node.centre[axis] - ray.origin[axis]) * ray.inv_dir[axis] > t
            } else {
                ray.origin[axis] >= node.centre[axis]
            };
            octant |= (high as usize) << axis;
        }
        octant
    }

    /// Descends from `from` to the leaf holding the ray just past `t`;
    /// counts the levels descended into `steps`.
    #[inline]
    pub fn descend(&self, from: NodeId, ray: &Ray, t: f64, steps: &mut u64) -> NodeId {
        let mut id = from;
        loop {
            let node = &self.nodes[id as usize];
            if node.is_leaf() {
                return id;
            }
            id = node.child(Octree::child_along(node, ray, t));
            *steps += 1;
        }
    }

    /// The leaf holding point `p` (high side on ties); `p` is assumed inside the root.
    pub fn leaf_at_point(&self, p: Vec3) -> NodeId {
        let mut id = 0;
        loop {
            let node = &self.nodes[id as usize];
            if node.is_leaf() {
                return id;
            }
            let octant = (p.x >= node.centre.x) as usize
                | ((p.y >= node.centre.y) as usize) << 1
                | ((p.z >= node.centre.z) as usize) << 2;
            id = node.child(octant);
        }
    }

    /// Number of leaves and of empty leaves.
    pub fn leaf_counts(&self) -> (usize, usize) {
        let leaves = self.nodes.iter().filter(|n| n.is_leaf());
        let empty = leaves.clone().filter(|n| n.object_count == 0).count();
        (leaves.count(), empty)
    }

    /// Node count per depth, root first.
    pub fn nodes_per_depth(&self) -> Vec<usize> {
        let max = self
            .nodes
            .iter()
            .map(|n| n.depth as usize)
            .max()
            .unwrap_or(0);
        let mut counts = vec![0; max + 1];
        for n in &self.nodes {
            counts[n.depth as usize] += 1;
        }
        counts
    }

    /// Memory held by nodes and object lists.
    pub fn bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>() + self.object_refs.len() * 4
    }

    /// The structure report of `octobeam stats`.
    pub fn report(&self) -> serde_json::Value {
        let (leaves, empty_leaves) = self.leaf_counts();
        let per_depth = self.nodes_per_depth();
        serde_json::json!({
            "nodes": self.nodes.len(),
            "interior_nodes": self.nodes.len() - leaves,
            "leaves": leaves,
            "empty_leaves": empty_leaves,
            "object_refs": self.object_refs.len(),
            "max_depth": per_depth.len() - 1,
            "nodes_per_depth": per_depth,
            "max_objects_rule": self.options.max_objects,
            "max_depth_rule": self.options.max_depth,
            "exact_overlap": self.options.exact_overlap,
            "leaves_unseparated": self.stops.unseparated,
            "leaves_at_budget": self.stops.budget,
            "bytes": self.bytes(),
        })
    }

    /// Checks the structural invariants; returns a description of the first
    /// violation. Without the objects, the exact-overlap rule can only be
    /// checked as "stored implies the grown box overlaps";
    /// [`Octree::validate_with`] checks it fully.
    pub fn validate(&self) -> Result<(), String> {
        self.validate_membership(|o, bounds| {
            let overlaps = self.object_bounds[o as usize].overlaps(bounds);
            (overlaps, !self.options.exact_overlap && overlaps)
        })
    }

    /// [`Octree::validate`] with the full build rule: each object is stored in
    /// exactly the leaves where [`Octree::build`]'s rule puts it.
    pub fn validate_with(&self, objects: &[Primitive]) -> Result<(), String> {
        if objects.len() != self.object_bounds.len() {
            return Err(format!(
                "{} objects given, the tree was built over {}",
                objects.len(),
                self.object_bounds.len()
            ));
        }
        self.validate_membership(|o, bounds| {
            let belongs = self.belongs(&objects[o as usize], o, bounds);
            (belongs, belongs)
        })
    }

    /// The structural checks, with `rule(object, node box)` giving
    /// `(may be stored, must be stored)`; `may` must hold on the whole path
    /// from the root, as the build filters level by level. Each object is
    /// followed down the nodes it may belong to, so the cost is that of the
    /// build, not leaves times objects.
    fn validate_membership(&self, rule: impl Fn(u32, &Aabb) -> (bool, bool)) -> Result<(), String> {
        for (id, node) in self.nodes.iter().enumerate() {
            if id > 0 {
                let parent = &self.nodes[node.parent as usize];
                if parent.child(node.octant as usize) != id as NodeId
                    || node.depth != parent.depth + 1
                {
                    return Err(format!("node {id}: parent link or depth inconsistent"));
                }
                if node.bounds
                    != Octree::octant_box(&parent.bounds, parent.centre, node.octant as usize)
                {
                    return Err(format!("node {id}: box is not its octant of the parent"));
                }
            }
            if node.is_leaf() && self.objects(id as NodeId).windows(2).any(|w| w[0] >= w[1]) {
                return Err(format!("leaf {id}: objects not strictly ascending"));
            }
        }
        // Per leaf, the objects that may be and that must be stored, ascending.
        let mut may: Vec<Vec<u32>> = vec![Vec::new(); self.nodes.len()];
        let mut must: Vec<Vec<u32>> = vec![Vec::new(); self.nodes.len()];
        let mut stack = Vec::new();
        for o in 0..self.object_bounds.len() as u32 {
            stack.push(0);
            while let Some(id) = stack.pop() {
                let node = &self.nodes[id as usize];
                let (may_here, must_here) = rule(o, &node.bounds);
                if !may_here {
                    continue;
                }
                if node.is_leaf() {
                    may[id as usize].push(o);
                    if must_here {
                        must[id as usize].push(o);
                    }
                } else {
                    stack.extend((0..8).map(|octant| node.child(octant)));
                }
            }
        }
        for (id, node) in self.nodes.iter().enumerate() {
            if !node.is_leaf() {
                continue;
            }
            let stored = self.objects(id as NodeId);
            if let Some(o) = stored.iter().find(|o| may[id].binary_search(o).is_err()) {
                return Err(format!(
                    "leaf {id}: stores object {o}, which the rule does not allow"
                ));
            }
            if let Some(o) = must[id].iter().find(|o| stored.binary_search(o).is_err()) {
                return Err(format!(
                    "leaf {id}: misses object {o}, which the rule requires"
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Sphere;

    fn spheres(n: usize) -> Vec<Primitive> {
        (0..n)
            .map(|i| {
                let f = i as f64;
                Primitive::Sphere(Sphere::new(
                    Vec3::new(
                        (f * 0.37).sin() * 4.0,
                        (f * 0.71).cos() * 4.0,
                        (f * 1.3).sin() * 4.0,
                    ),
                    0.3,
                ))
            })
            .collect()
    }

    #[test]
    fn one_pass_split_matches_the_rule_per_octant() {
        // Boxes whose sides lie on the node's sides, on its centre, just
        // either side of it, or outside: every case of the comparisons.
        let objects = spheres(8);
        for exact_overlap in [false, true] {
            let mut tree = Octree::build(
                &objects,
                OctreeOptions {
                    exact_overlap,
                    ..OctreeOptions::default()
                },
            );
            let node = tree.nodes[0];
            let coordinate = |axis: usize, k: usize| {
                let (lo, c, hi) = (
                    node.bounds.min[axis],
                    node.centre[axis],
                    node.bounds.max[axis],
                );
                [lo - 1.0, lo, c.next_down(), c, c.next_up(), hi, hi + 1.0][k]
            };
            let mut boxes = Vec::new();
            for k in 0..7usize.pow(6) {
                let digit = |i: u32| k / 7usize.pow(i) % 7;
                let min = Vec3::new(
                    coordinate(0, digit(0)),
                    coordinate(1, digit(1)),
                    coordinate(2, digit(2)),
                );
                let max = Vec3::new(
                    coordinate(0, digit(3)),
                    coordinate(1, digit(4)),
                    coordinate(2, digit(5)),
                );
                if min.x <= max.x && min.y <= max.y && min.z <= max.z {
                    boxes.push(Aabb::new(min, max));
                }
            }
            let primitives: Vec<Primitive> =
                (0..boxes.len()).map(|i| objects[i % 8].clone()).collect();
            tree.object_bounds = boxes;
            let all: Vec<u32> = (0..primitives.len() as u32).collect();
            let mut lists = all.clone();
            let split = tree.split_by_octant(&primitives, &node, 0..all.len(), &mut lists);
            for (octant, inside) in split.into_iter().enumerate() {
                let inside = &lists[inside];
                let bounds = Octree::octant_box(&node.bounds, node.centre, octant);
                let expected: Vec<u32> = all
                    .iter()
                    .copied()
                    .filter(|&o| tree.belongs(&primitives[o as usize], o, &bounds))
                    .collect();
                assert_eq!(
                    inside, expected,
                    "octant {octant}, exact overlap {exact_overlap}"
                );
            }
        }
    }

    #[test]
    fn coincident_and_nested_objects_stop_the_split() {
        let sphere = |r: f64| Primitive::Sphere(Sphere::new(Vec3::new(0.3, 0.1, 0.2), r));
        let coincident: Vec<Primitive> = (0..50).map(|_| sphere(1.0)).collect();
        let nested: Vec<Primitive> = (1..=40).map(|i| sphere(i as f64 * 0.1)).collect();
        for objects in [coincident, nested] {
            let options = OctreeOptions {
                max_objects: 1,
                max_depth: OctreeOptions::DEPTH_LIMIT,
                ..OctreeOptions::default()
            };
            let tree = Octree::build(&objects, options);
            tree.validate_with(&objects).unwrap();
            assert!(tree.stops.unseparated > 0);
            assert!(tree.nodes.len() < 100_000, "{} nodes", tree.nodes.len());
        }
    }

    #[test]
    fn the_budget_bounds_any_tree() {
        // Thin crossing needles at every depth of a deep tree: each split
        // separates a few, so only the budget stops it.
        let objects: Vec<Primitive> = (0..200)
            .map(|i| {
                let f = i as f64 * 0.031;
                Primitive::Sphere(Sphere::new(Vec3::new(f.sin(), f.cos(), f), 1e-7))
            })
            .chain(std::iter::repeat_n(
                Primitive::Sphere(Sphere::new(Vec3::ZERO, 5.0)),
                3,
            ))
            .collect();
        let options = OctreeOptions {
            max_objects: 0,
            max_depth: OctreeOptions::DEPTH_LIMIT,
            ..OctreeOptions::default()
        };
        let tree = Octree::build(&objects, options);
        tree.validate_with(&objects).unwrap();
        let n = objects.len();
        assert!(tree.nodes.len() <= n * 64 + (1 << 20));
        assert!(tree.object_refs.len() as u64 <= n as u64 * 64 + (1 << 20));
    }

    #[test]
    fn build_obeys_the_rule_and_invariants() {
        let objects = spheres(200);
        let tree = Octree::build(
            &objects,
            OctreeOptions {
                max_objects: 2,
                max_depth: 8,
                exact_overlap: false,
                ..OctreeOptions::default()
            },
        );
        tree.validate().unwrap();
        // Every leaf obeys the rule but those the further rules stopped.
        let beyond_the_rule = tree
            .nodes
            .iter()
            .filter(|n| n.is_leaf() && n.object_count > 2 && n.depth < 8)
            .count();
        assert_eq!(
            beyond_the_rule as u32,
            tree.stops.unseparated + tree.stops.budget
        );
        assert!(tree.nodes.len() > 9);
    }

    #[test]
    fn descend_decides_by_ray_parameter() {
        let objects = spheres(50);
        let tree = Octree::build(
            &objects,
            OctreeOptions {
                max_objects: 1,
                max_depth: 3,
                exact_overlap: false,
                ..OctreeOptions::default()
            },
        );
        let c = tree.root().centre;
        // A ray along +x through the root centre: just past the centre's
        // parameter it is in the high-x octant, just before in the low one.
        let ray = Ray::new(
            Vec3::new(tree.root().bounds.min.x - 1.0, c.y, c.z),
            Vec3::new(1.0, 0.0, 0.0),
            0.0,
            f64::INFINITY,
        );
        let t_centre = (c.x - ray.origin.x) * ray.inv_dir.x;
        assert_eq!(Octree::child_along(tree.root(), &ray, t_centre) & 1, 1);
        assert_eq!(
            Octree::child_along(tree.root(), &ray, t_centre * 0.999) & 1,
            0
        );
    }

    #[test]
    fn validate_catches_a_dropped_or_extra_object() {
        let objects = spheres(60);
        let tree = Octree::build(&objects, OctreeOptions::default());
        let leaf = (0..tree.nodes.len())
            .find(|&i| tree.nodes[i].is_leaf() && tree.nodes[i].object_count > 0)
            .unwrap();
        let mut dropped = tree.clone();
        dropped.nodes[leaf].object_count -= 1;
        assert!(dropped.validate().is_err());
        let mut extra = tree.clone();
        let first = extra.nodes[leaf].first_object as usize;
        extra.object_refs[first] = (0..60)
            .find(|o| !extra.object_bounds[*o as usize].overlaps(&extra.nodes[leaf].bounds))
            .unwrap();
        assert!(extra.validate().is_err());
        assert!(extra.validate_with(&objects).is_err());
    }

    #[test]
    fn empty_scene_is_one_leaf() {
        let tree = Octree::build(&[], OctreeOptions::default());
        assert_eq!(tree.nodes.len(), 1);
        tree.validate().unwrap();
    }
}
