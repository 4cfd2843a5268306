//! Neighbour finding in the octree: the node of equal or greater size across
//! a face of a node.
//!
//! - Samet 1989 ("parent method"): climb to the nearest common ancestor of
//!   the node and its neighbour, then descend along the path mirrored across
//!   the face; stop early at a leaf, which is then larger than the node.
//! - Endl & Sommer 1994 ("link method"): [`NeighbourLinks`] stores, for each
//!   node and face, the answer of Samet's method, computed once after the
//!   build.
//! - Glassner 1984 ("root method"): descend from the root to the node that
//!   holds a point just past the face; [`neighbour_by_root_descent`] gives
//!   its equal-or-larger answer, against which the other two are checked.
//!
//! Invariant: all three give the same node for every node and face, or
//! `None` on the root's boundary.

use super::{NodeId, Octree, NO_NODE};

/// A face of an axis-aligned box: `axis` 0, 1, 2 and a side.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Face(u8);

impl Face {
    pub const ALL: [Face; 6] = [Face(0), Face(1), Face(2), Face(3), Face(4), Face(5)];

    pub fn new(axis: usize, positive: bool) -> Face {
        Face((axis * 2 + positive as usize) as u8)
    }

    pub fn axis(self) -> usize {
        (self.0 / 2) as usize
    }

    /// Whether the face is on the high side of its axis.
    pub fn positive(self) -> bool {
        self.0 % 2 == 1
    }

    pub fn index(self) -> usize {
        self.0 as usize
    }

    pub fn opposite(self) -> Face {
        Face(self.0 ^ 1)
    }
}

impl Octree {
    /// Samet's equal-or-larger neighbour of `id` across `face`, counting the
    /// levels climbed; `None` when the face lies on the root's boundary.
    pub fn neighbour_samet(
        &self,
        id: NodeId,
        face: Face,
        levels_climbed: &mut u64,
    ) -> Option<NodeId> {
        self.neighbour_from_parents(id, face, |parent| {
            *levels_climbed += 1;
            self.neighbour_samet(parent, face, levels_climbed)
        })
    }

    /// One step of Samet's method: the neighbour of `id` across `face` is
    /// its sibling, or else `parents_neighbour(parent)`, the parent's
    /// neighbour across that face (asked only then), if that is a leaf or
    /// none, or else that neighbour's child mirrored across the face.
    fn neighbour_from_parents(
        &self,
        id: NodeId,
        face: Face,
        parents_neighbour: impl FnOnce(NodeId) -> Option<NodeId>,
    ) -> Option<NodeId> {
        let node = self.node(id);
        if node.parent == NO_NODE {
            return None;
        }
        let axis_bit = 1u8 << face.axis();
        let mirrored = (node.octant ^ axis_bit) as usize;
        let on_face_side = (node.octant & axis_bit != 0) == face.positive();
        if !on_face_side {
            return Some(self.node(node.parent).child(mirrored));
        }
        let across = parents_neighbour(node.parent)?;
        let across_node = self.node(across);
        Some(if across_node.is_leaf() {
            across
        } else {
            across_node.child(mirrored)
        })
    }

    /// Glassner's answer to the same question: from the root, descend towards
    /// the centre of the equal-size cell across the face, stopping at a leaf or
    /// at the node's depth.
    pub fn neighbour_by_root_descent(&self, id: NodeId, face: Face) -> Option<NodeId> {
        let node = self.node(id);
        let root = self.root().bounds;
        let axis = face.axis();
        let extent = node.bounds.max[axis] - node.bounds.min[axis];
        let beyond = if face.positive() {
            node.bounds.max[axis] + extent / 2.0
        } else {
            node.bounds.min[axis] - extent / 2.0
        };
        if beyond < root.min[axis] || beyond > root.max[axis] {
            return None;
        }
        let target = node.bounds.centre().with_axis(axis, beyond);
        let mut current = 0;
        loop {
            let n = self.node(current);
            if n.is_leaf() || n.depth == node.depth {
                return Some(current);
            }
            let octant = (target.x >= n.centre.x) as usize
                | ((target.y >= n.centre.y) as usize) << 1
                | ((target.z >= n.centre.z) as usize) << 2;
            current = n.child(octant);
        }
    }

    /// The leaves inside node `id` that touch its face `face`, in octant order
    /// (depth first).
    pub fn leaves_on_face(&self, id: NodeId, face: Face, out: &mut Vec<NodeId>) {
        let node = self.node(id);
        if node.is_leaf() {
            out.push(id);
            return;
        }
        let axis_bit = 1usize << face.axis();
        for octant in 0..8 {
            if (octant & axis_bit != 0) == face.positive() {
                self.leaves_on_face(node.child(octant), face, out);
            }
        }
    }
}

/// Precomputed neighbour links (Endl & Sommer 1994): for every node and face,
/// the equal-or-larger neighbour, or [`NO_NODE`].
#[derive(Clone, Debug)]
pub struct NeighbourLinks {
    links: Vec<[NodeId; 6]>,
    pub build_seconds: f64,
}

impl NeighbourLinks {
    /// Samet's answers for every node, top down: each node's by one step
    /// of his method from its parent's, already linked (parents come before
    /// their children), so one step per node and face instead of a climb.
    pub fn build(tree: &Octree) -> NeighbourLinks {
        let start = std::time::Instant::now();
        let mut links = vec![[NO_NODE; 6]; tree.nodes.len()];
        for id in 1..tree.nodes.len() {
            for face in Face::ALL {
                let linked = |parent: NodeId| {
                    let across = links[parent as usize][face.index()];
                    (across != NO_NODE).then_some(across)
                };
                links[id][face.index()] = tree
                    .neighbour_from_parents(id as NodeId, face, linked)
                    .unwrap_or(NO_NODE);
            }
        }
        NeighbourLinks {
            links,
            build_seconds: start.elapsed().as_secs_f64(),
        }
    }

    #[inline]
    pub fn neighbour(&self, id: NodeId, face: Face) -> Option<NodeId> {
        let n = self.links[id as usize][face.index()];
        (n != NO_NODE).then_some(n)
    }

    pub fn bytes(&self) -> usize {
        self.links.len() * std::mem::size_of::<[NodeId; 6]>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::octree::OctreeOptions;
    use crate::geometry::{Primitive, Sphere};
    use crate::math::Vec3;
    use crate::scene::generate::Generator;

    fn tree() -> Octree {
        // A cluster near one corner makes a deep, unbalanced tree.
        let objects: Vec<Primitive> = (0..120)
            .map(|i| {
                let f = i as f64;
                let c = if i % 3 == 0 {
                    Vec3::new(f.sin() * 8.0, f.cos() * 8.0, (f * 0.3).sin() * 8.0)
                } else {
                    Vec3::new(
                        3.0 + (f * 0.7).sin() * 0.5,
                        3.0 + (f * 0.9).cos() * 0.5,
                        3.0 + (f * 1.1).sin() * 0.5,
                    )
                };
                Primitive::Sphere(Sphere::new(c, 0.05))
            })
            .collect();
        Octree::build(
            &objects,
            OctreeOptions {
                max_objects: 2,
                max_depth: 9,
                exact_overlap: false,
                ..OctreeOptions::default()
            },
        )
    }

    /// Samet's method and the links give Glassner's answer for every node and
    /// face, an equal-or-larger node sharing the face plane.
    fn check_neighbours(tree: &Octree, what: &str) {
        tree.validate().unwrap();
        let links = NeighbourLinks::build(tree);
        for id in 0..tree.nodes.len() as NodeId {
            for face in Face::ALL {
                let expected = tree.neighbour_by_root_descent(id, face);
                let mut levels = 0;
                assert_eq!(
                    tree.neighbour_samet(id, face, &mut levels),
                    expected,
                    "{what}: node {id} face {face:?}"
                );
                assert_eq!(
                    links.neighbour(id, face),
                    expected,
                    "{what}: links: node {id} face {face:?}"
                );
                if let Some(n) = expected {
                    let (a, b) = (tree.node(id), tree.node(n));
                    assert!(b.depth <= a.depth, "neighbour is equal or larger");
                    let axis = face.axis();
                    let shared = if face.positive() {
                        a.bounds.max[axis] == b.bounds.min[axis]
                    } else {
                        a.bounds.min[axis] == b.bounds.max[axis]
                    };
                    assert!(shared, "neighbour shares the face plane");
                }
            }
        }
    }

    #[test]
    fn samet_and_links_equal_root_descent_for_every_node_and_face() {
        check_neighbours(&tree(), "clustered spheres");
    }

    #[test]
    fn samet_and_links_equal_root_descent_on_the_paper_and_spd_scenes() {
        let paper_rule = OctreeOptions {
            max_objects: 2,
            ..OctreeOptions::default()
        };
        for generator in Generator::all() {
            let scene = generator.scene(1).unwrap();
            for options in [OctreeOptions::default(), paper_rule] {
                let tree = Octree::build(&scene.objects, options);
                check_neighbours(&tree, generator.name());
            }
        }
        let scene = crate::scene::spd_scene("teapot-6");
        check_neighbours(
            &Octree::build(&scene.objects, OctreeOptions::default()),
            "teapot-6",
        );
    }

    #[test]
    fn leaves_on_face_touch_the_face() {
        let tree = tree();
        for face in Face::ALL {
            let mut leaves = vec![];
            tree.leaves_on_face(0, face, &mut leaves);
            let axis = face.axis();
            let plane = if face.positive() {
                tree.root().bounds.max[axis]
            } else {
                tree.root().bounds.min[axis]
            };
            for leaf in leaves {
                let b = tree.node(leaf).bounds;
                assert!(b.min[axis] == plane || b.max[axis] == plane);
            }
        }
    }
}
