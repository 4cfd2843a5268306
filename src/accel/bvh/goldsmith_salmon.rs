//! The incremental hierarchy of Goldsmith & Salmon, "Automatic creation of
//! object hierarchies for ray tracing", IEEE Computer Graphics and
//! Applications 7(5), 1987.
//!
//! The tree is n-ary and its leaves are the objects themselves. Its cost
//! estimate is the expected number of box tests of a ray that enters the
//! root: each interior node `n` costs `area(n) / area(root)` times its number
//! of children (a ray entering `n` tests every child's box). Objects are
//! inserted one at a time. An insertion descends from the root along the
//! child whose cost grows least (the growth of its area times its number of
//! children), and the object is placed at the cheapest of the places met on
//! the way, counting the growth of every box above it: as one more child of
//! a node on the path, or paired with one of that node's children (an object
//! or a subtree) under a new two-child node. The descent stops when no deeper
//! place can beat the best found.
//!
//! The result depends on the order of insertion; Goldsmith & Salmon found a
//! random order much better than a spatially sorted one, hence
//! [`InsertionOrder`]. The traversal is Kay & Kajiya's (`kay_kajiya.rs`).
//!
//! Invariants: after the build, nodes are numbered in depth-first preorder,
//! the children of node `n` are the contiguous run `nodes[n]` of `children`,
//! and each child carries its own box: a subtree's is the union of its
//! children's, an object's its reference box. Every interior node has at
//! least two children.

use super::{reference_boxes, validate, BvhReport, Contents, Hierarchy};
use crate::geometry::Primitive;
use crate::math::Aabb;
use crate::random::SplitMix64;

/// The order in which the Goldsmith–Salmon build inserts the objects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InsertionOrder {
    /// The scene file's order.
    File,
    /// A uniformly random permutation drawn from the seed; the same seed
    /// gives the same tree.
    Shuffled { seed: u64 },
}

impl Default for InsertionOrder {
    /// Shuffled with seed 1, as Goldsmith & Salmon advise: file order is a
    /// little better on the small balls-4 but worse on teapot-6 and tetra-6,
    /// and on the 600k spheres of balls-6 it builds a tree 9980 deep with 7
    /// times the cost.
    fn default() -> InsertionOrder {
        InsertionOrder::Shuffled { seed: 1 }
    }
}

/// What a child slot holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Target {
    /// An interior node, by index.
    Node(u32),
    /// An object, by index in the scene.
    Object(u32),
}

/// A child slot: what it holds and that thing's box.
#[derive(Clone, Copy, Debug)]
pub(super) struct Child {
    pub(super) bounds: Aabb,
    pub(super) target: Target,
}

/// The run of `children` that belongs to one interior node.
#[derive(Clone, Copy, Debug)]
pub(super) struct ChildRun {
    pub(super) first: u32,
    pub(super) count: u32,
}

/// A Goldsmith–Salmon hierarchy over a scene's objects.
pub struct GoldsmithSalmonBvh<'s> {
    pub(super) objects: &'s [Primitive],
    /// The root slot; `None` for an empty scene.
    pub(super) root: Option<Child>,
    pub(super) nodes: Vec<ChildRun>,
    pub(super) children: Vec<Child>,
    order: InsertionOrder,
}

impl<'s> GoldsmithSalmonBvh<'s> {
    /// Builds the hierarchy by inserting `objects` in `order`.
    pub fn new(objects: &'s [Primitive], order: InsertionOrder) -> GoldsmithSalmonBvh<'s> {
        let boxes = reference_boxes(objects);
        let mut builder = Builder {
            boxes: &boxes,
            root: None,
            nodes: vec![],
            path_nodes: vec![],
            path_slots: vec![],
        };
        for object in insertion_sequence(objects.len(), order) {
            builder.insert(object);
        }
        let (root, nodes, children) = flatten(builder.root, builder.nodes);
        GoldsmithSalmonBvh {
            objects,
            root,
            nodes,
            children,
            order,
        }
    }

    /// The child slots of interior node `node`.
    #[inline]
    pub(super) fn children_of(&self, node: u32) -> &[Child] {
        let run = self.nodes[node as usize];
        &self.children[run.first as usize..(run.first + run.count) as usize]
    }

    /// The structure report, with every broken invariant listed.
    pub fn validate(&self) -> BvhReport {
        validate(self, &reference_boxes(self.objects))
    }

    pub(super) fn structure_json(&self) -> serde_json::Value {
        let mut report = self.validate().to_json();
        if let Some(map) = report.as_object_mut() {
            let (order, seed) = match self.order {
                InsertionOrder::File => ("file", None),
                InsertionOrder::Shuffled { seed } => ("shuffled", Some(seed)),
            };
            map.insert("insertion_order".into(), order.into());
            map.insert("shuffle_seed".into(), seed.into());
        }
        report
    }
}

impl Hierarchy for GoldsmithSalmonBvh<'_> {
    type Node = Target;

    fn root(&self) -> Option<(Aabb, Target)> {
        self.root.map(|c| (c.bounds, c.target))
    }

    fn contents(&self, node: Target) -> Contents<Target> {
        match node {
            Target::Node(n) => Contents::Interior(
                self.children_of(n)
                    .iter()
                    .map(|c| (c.bounds, c.target))
                    .collect(),
            ),
            Target::Object(o) => Contents::Leaf(vec![o]),
        }
    }

    fn bytes(&self) -> usize {
        std::mem::size_of_val(self.nodes.as_slice())
            + std::mem::size_of_val(self.children.as_slice())
            + std::mem::size_of::<Option<Child>>()
    }
}

/// The objects `0..n` in insertion order: file order, or a Fisher–Yates
/// shuffle driven by SplitMix64 from the seed.
fn insertion_sequence(n: usize, order: InsertionOrder) -> Vec<u32> {
    let mut sequence: Vec<u32> = (0..n as u32).collect();
    if let InsertionOrder::Shuffled { seed } = order {
        let mut rng = SplitMix64(seed);
        for i in (1..n).rev() {
            sequence.swap(i, rng.below(i + 1));
        }
    }
    sequence
}

/// Where an insertion puts the object.
#[derive(Clone, Copy, Debug)]
enum Place {
    /// Paired with the whole tree under a new root.
    PairWithRoot,
    /// One more child of the node at this depth of the descent path.
    ChildOf { depth: usize },
    /// Paired with child `slot` of the node at this depth, under a new node.
    PairWith { depth: usize, slot: usize },
}

/// The tree while objects are inserted: interior nodes own their child slots.
struct Builder<'b> {
    boxes: &'b [Aabb],
    root: Option<Child>,
    nodes: Vec<Vec<Child>>,
    /// The nodes of the current descent, root first.
    path_nodes: Vec<u32>,
    /// `path_slots[d]`: the slot of `path_nodes[d]` the descent went down.
    path_slots: Vec<usize>,
}

impl Builder<'_> {
    fn insert(&mut self, object: u32) {
        let b = self.boxes[object as usize];
        let leaf = Child {
            bounds: b,
            target: Target::Object(object),
        };
        let Some(root) = self.root else {
            self.root = Some(leaf);
            return;
        };
        let place = match root.target {
            Target::Object(_) => Place::PairWithRoot,
            Target::Node(node) => self.cheapest_place(root, node, b),
        };
        self.place(place, leaf);
    }

    /// The descent: follows the child whose cost grows least and returns the
    /// cheapest place met on the way, filling the path.
    fn cheapest_place(&mut self, root: Child, root_node: u32, b: Aabb) -> Place {
        self.path_nodes.clear();
        self.path_slots.clear();
        let area_b = b.area();
        let mut best = (2.0 * root.bounds.union(&b).area(), Place::PairWithRoot);
        let (mut node, mut old, mut grown) = (root_node, root.bounds, root.bounds.union(&b));
        // The cost growth of the boxes above and including `node`.
        let mut inherited = 0.0;
        loop {
            let children = &self.nodes[node as usize];
            inherited += (grown.area() - old.area()) * children.len() as f64;
            let depth = self.path_nodes.len();
            self.path_nodes.push(node);
            let here = inherited + grown.area();
            if here < best.0 {
                best = (here, Place::ChildOf { depth });
            }
            // The subtree whose cost grows least: (growth, slot, node, old box, grown box).
            let mut next: Option<(f64, usize, u32, Aabb, Aabb)> = None;
            for (slot, c) in children.iter().enumerate() {
                let union = c.bounds.union(&b);
                let pair = inherited + 2.0 * union.area();
                if pair < best.0 {
                    best = (pair, Place::PairWith { depth, slot });
                }
                if let Target::Node(m) = c.target {
                    let k = self.nodes[m as usize].len() as f64;
                    let growth = (union.area() - c.bounds.area()) * k;
                    if next.is_none_or(|n| growth < n.0) {
                        next = Some((growth, slot, m, c.bounds, union));
                    }
                }
            }
            // Any place below costs at least its growth plus one more box test
            // of an area no smaller than the object's.
            match next {
                Some((growth, slot, m, c_old, c_grown)) if inherited + growth + area_b < best.0 => {
                    self.path_slots.push(slot);
                    (node, old, grown) = (m, c_old, c_grown);
                }
                _ => return best.1,
            }
        }
    }

    /// Grows the boxes above `place` and links the object in.
    fn place(&mut self, place: Place, leaf: Child) {
        let b = leaf.bounds;
        let Some(root) = self.root.as_mut() else {
            return;
        };
        let depth = match place {
            Place::PairWithRoot => {
                let pair = self.nodes.len() as u32;
                self.nodes.push(vec![*root, leaf]);
                *root = Child {
                    bounds: root.bounds.union(&b),
                    target: Target::Node(pair),
                };
                return;
            }
            Place::ChildOf { depth } | Place::PairWith { depth, .. } => depth,
        };
        root.bounds = root.bounds.union(&b);
        for d in 0..depth {
            let slot = &mut self.nodes[self.path_nodes[d] as usize][self.path_slots[d]];
            slot.bounds = slot.bounds.union(&b);
        }
        let node = self.path_nodes[depth] as usize;
        match place {
            Place::PairWith { slot, .. } => {
                let pair = self.nodes.len() as u32;
                let sibling = self.nodes[node][slot];
                self.nodes.push(vec![sibling, leaf]);
                self.nodes[node][slot] = Child {
                    bounds: sibling.bounds.union(&b),
                    target: Target::Node(pair),
                };
            }
            _ => self.nodes[node].push(leaf),
        }
    }
}

/// Renumbers the built tree in depth-first preorder with each node's
/// children stored contiguously.
fn flatten(
    root: Option<Child>,
    nodes: Vec<Vec<Child>>,
) -> (Option<Child>, Vec<ChildRun>, Vec<Child>) {
    // Preorder numbering: `renumbered[old] = new`.
    let mut renumbered = vec![0u32; nodes.len()];
    let mut preorder = Vec::with_capacity(nodes.len());
    let mut stack: Vec<u32> = vec![];
    if let Some(Child {
        target: Target::Node(n),
        ..
    }) = root
    {
        stack.push(n);
    }
    while let Some(n) = stack.pop() {
        renumbered[n as usize] = preorder.len() as u32;
        preorder.push(n);
        stack.extend(
            nodes[n as usize]
                .iter()
                .rev()
                .filter_map(|c| match c.target {
                    Target::Node(m) => Some(m),
                    Target::Object(_) => None,
                }),
        );
    }
    let renumber = |c: &Child| Child {
        bounds: c.bounds,
        target: match c.target {
            Target::Node(m) => Target::Node(renumbered[m as usize]),
            object => object,
        },
    };
    let mut runs = Vec::with_capacity(preorder.len());
    let mut children = Vec::with_capacity(nodes.iter().map(Vec::len).sum());
    for &n in &preorder {
        let slots = &nodes[n as usize];
        runs.push(ChildRun {
            first: children.len() as u32,
            count: slots.len() as u32,
        });
        children.extend(slots.iter().map(renumber));
    }
    (root.as_ref().map(renumber), runs, children)
}

#[cfg(test)]
mod tests {
    use super::super::tests::{random_scene, spd_scene};
    use super::*;

    #[test]
    fn shuffle_is_a_reproducible_permutation() {
        let a = insertion_sequence(1000, InsertionOrder::Shuffled { seed: 5 });
        let b = insertion_sequence(1000, InsertionOrder::Shuffled { seed: 5 });
        let c = insertion_sequence(1000, InsertionOrder::Shuffled { seed: 6 });
        assert_eq!(a, b);
        assert_ne!(a, c);
        let mut sorted = a.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, insertion_sequence(1000, InsertionOrder::File));
        assert_ne!(a, sorted);
    }

    #[test]
    fn hierarchies_of_generated_scenes_are_valid() {
        for (seed, n) in [(1, 0), (2, 1), (3, 2), (4, 3), (5, 17), (6, 200)] {
            let scene = random_scene(seed, n);
            for order in [InsertionOrder::File, InsertionOrder::Shuffled { seed }] {
                let report = GoldsmithSalmonBvh::new(&scene.objects, order).validate();
                assert!(report.is_valid(), "{n} objects, {order:?}:\n{report}");
                assert_eq!(report.objects, n);
                assert_eq!(report.leaves, n, "the leaves are the objects");
            }
        }
    }

    #[test]
    fn hierarchies_of_spd_scenes_are_valid_and_cheaper_than_a_flat_list() {
        for name in ["balls-4", "gears-4", "teapot-6", "tetra-6"] {
            let scene = spd_scene(name);
            for order in [InsertionOrder::File, InsertionOrder::Shuffled { seed: 1 }] {
                let report = GoldsmithSalmonBvh::new(&scene.objects, order).validate();
                assert!(report.is_valid(), "{name}, {order:?}:\n{report}");
                // A flat list (root with every object as a child) costs n box
                // tests plus the object tests.
                assert!(
                    report.sah_cost < scene.objects.len() as f64,
                    "{name}: {report}"
                );
            }
        }
    }

    #[test]
    fn validate_reports_a_loose_box_and_a_lost_object() {
        let scene = random_scene(9, 40);
        let mut bvh = GoldsmithSalmonBvh::new(&scene.objects, InsertionOrder::File);
        assert!(bvh.validate().is_valid());
        let last = bvh.children.len() - 1;
        bvh.children[last].bounds = bvh.children[last].bounds.expanded(1.0);
        let report = bvh.validate();
        assert!(
            report
                .errors
                .iter()
                .any(|e| e.contains("outside its parent")),
            "{report}"
        );
        assert!(
            report.errors.iter().any(|e| e.contains("not tight")),
            "{report}"
        );
        let target = bvh.children[last].target;
        bvh.children[last - 1].target = target;
        let report = bvh.validate();
        assert!(
            report.errors.iter().any(|e| e.contains("reachable")),
            "{report}"
        );
    }
}
