//! The cells beams travel through: a cut of the octree, each cell the
//! largest node holding at most `max_objects` distinct objects, or a leaf.
//!
//! The paper's beams stop at the octree's leaves. A beam pays per cell it
//! crosses (footprints, clipping, neighbours) and a leaf is sized for one
//! ray, so in a finely divided octree beams shatter into pieces of a few
//! samples. Inside a cell each object is tested only by the samples within
//! its screen rectangle, so a beam can afford more objects per cell than a
//! ray can: cutting the same octree higher up keeps beams whole for longer
//! while secondary rays still walk its leaves. With `max_objects` at most
//! the octree's own rule, the cells are exactly its leaves (the paper).
//!
//! Invariants: the cells partition the root box (every leaf lies in exactly
//! one cell, every node on the way from the root to a cell is not one); a
//! cell's objects are the union, ascending and without repeats, of the
//! objects of the leaves below it.

use crate::accel::octree::{NodeId, Octree, NO_NODE};

pub struct BeamCells {
    /// For every node, the cell holding it (itself or an ancestor), or
    /// [`NO_NODE`] for the nodes above the cut.
    cell_of: Vec<NodeId>,
    /// For every node that is a cell, its objects as a range of `objects`.
    ranges: Vec<(u32, u32)>,
    objects: Vec<u32>,
    /// For every object, the cells holding it:
    /// `object_cells[object_cells_start[o]..object_cells_start[o + 1]]`.
    object_cells_start: Vec<u32>,
    object_cells: Vec<NodeId>,
}

impl BeamCells {
    /// Bytes held: the node-to-cell table, the ranges, the object lists and
    /// each object's cells.
    pub fn bytes(&self) -> usize {
        self.cell_of.len() * std::mem::size_of::<NodeId>()
            + self.ranges.len() * std::mem::size_of::<(u32, u32)>()
            + self.objects.len() * std::mem::size_of::<u32>()
            + self.object_cells_start.len() * std::mem::size_of::<u32>()
            + self.object_cells.len() * std::mem::size_of::<NodeId>()
    }

    /// The number of cells.
    pub fn count(&self) -> usize {
        (0..self.cell_of.len() as NodeId)
            .filter(|&node| self.is_cell(node))
            .count()
    }

    /// The cut, top down: a node not inside a cell becomes one when it is
    /// a leaf or when at most `max_objects` distinct objects lie in the
    /// leaves below it (then each of its children could be one too, so the
    /// cell is the largest such node). Distinct objects are gathered by
    /// stamping each with the node, a walk stopped once too many are found,
    /// so a node costs at most the references below it.
    pub fn new(tree: &Octree, max_objects: usize) -> BeamCells {
        let n = tree.nodes.len();
        let mut cell_of = vec![NO_NODE; n];
        let mut ranges = vec![(0, 0); n];
        let mut objects = Vec::new();
        // stamp[o]: the last node whose objects listed o.
        let mut stamp = vec![NO_NODE; tree.object_bounds.len()];
        let (mut list, mut stack) = (Vec::new(), Vec::new());
        for id in 0..n {
            let parent = tree.nodes[id].parent;
            if parent != NO_NODE && cell_of[parent as usize] != NO_NODE {
                cell_of[id] = cell_of[parent as usize];
                continue;
            }
            list.clear();
            stack.clear();
            stack.push(id as NodeId);
            let mut fits = true;
            while let Some(node) = stack.pop() {
                if tree.node(node).is_leaf() {
                    for &o in tree.objects(node) {
                        if stamp[o as usize] != id as NodeId {
                            stamp[o as usize] = id as NodeId;
                            list.push(o);
                        }
                    }
                    if list.len() > max_objects && node != id as NodeId {
                        fits = false;
                        break;
                    }
                } else {
                    stack.extend((0..8).map(|octant| tree.node(node).child(octant)));
                }
            }
            if fits {
                list.sort_unstable();
                cell_of[id] = id as NodeId;
                ranges[id] = (objects.len() as u32, (objects.len() + list.len()) as u32);
                objects.extend_from_slice(&list);
            }
        }
        // Each object's cells, by a counting sort of the cells' lists.
        let mut object_cells_start = vec![0u32; tree.object_bounds.len() + 1];
        for &o in &objects {
            object_cells_start[o as usize + 1] += 1;
        }
        for o in 0..tree.object_bounds.len() {
            object_cells_start[o + 1] += object_cells_start[o];
        }
        let mut next = object_cells_start.clone();
        let mut object_cells = vec![NO_NODE; objects.len()];
        for (cell, &(from, to)) in ranges.iter().enumerate() {
            for &o in &objects[from as usize..to as usize] {
                object_cells[next[o as usize] as usize] = cell as NodeId;
                next[o as usize] += 1;
            }
        }
        BeamCells {
            cell_of,
            ranges,
            objects,
            object_cells_start,
            object_cells,
        }
    }

    /// The cell holding `node`, or `None` above the cut.
    #[inline]
    pub fn cell_of(&self, node: NodeId) -> Option<NodeId> {
        let cell = self.cell_of[node as usize];
        (cell != NO_NODE).then_some(cell)
    }

    #[inline]
    pub fn is_cell(&self, node: NodeId) -> bool {
        self.cell_of[node as usize] == node
    }

    /// The objects of cell `cell`, ascending.
    #[inline]
    pub fn objects(&self, cell: NodeId) -> &[u32] {
        self.objects_in(&self.objects, cell)
    }

    /// The objects of cell `cell` in `table`: the cells' own lists, or a
    /// copy from [`BeamCells::sorted_by_rank`].
    #[inline]
    pub fn objects_in<'t>(&self, table: &'t [u32], cell: NodeId) -> &'t [u32] {
        let (from, to) = self.ranges[cell as usize];
        &table[from as usize..to as usize]
    }

    /// The cells' lists, each sorted by `rank[object]`: the objects taken
    /// in rank order, each appended to the lists of its cells, so linear in
    /// the references, with no sort.
    ///
    /// # Panics
    /// Unless `rank` is a permutation of the objects (as [`rank_by`] gives).
    pub fn sorted_by_rank(&self, rank: &[u32]) -> Vec<u32> {
        assert_eq!(
            rank.len() + 1,
            self.object_cells_start.len(),
            "a rank per object"
        );
        let mut by_rank = vec![u32::MAX; rank.len()];
        for (o, &r) in rank.iter().enumerate() {
            let slot = &mut by_rank[r as usize];
            assert_eq!(*slot, u32::MAX, "ranks are distinct");
            *slot = o as u32;
        }
        let mut table = vec![0u32; self.objects.len()];
        let mut next: Vec<u32> = self.ranges.iter().map(|r| r.0).collect();
        for &o in &by_rank {
            let (from, to) = (
                self.object_cells_start[o as usize],
                self.object_cells_start[o as usize + 1],
            );
            for &cell in &self.object_cells[from as usize..to as usize] {
                table[next[cell as usize] as usize] = o;
                next[cell as usize] += 1;
            }
        }
        table
    }
}

/// Each object's place in the order of `key[object]` by [`f64::total_cmp`],
/// ties by object. The keys, as unsigned integers in `total_cmp`'s order
/// (its own map of a float's bits), are sorted with their objects by a
/// least-significant-digit radix sort, a byte at a time: stable, so ties
/// keep the objects' ascending order, and linear in the objects (a view of
/// half a million objects sorts them per image).
pub fn rank_by(key: &[f64]) -> Vec<u32> {
    let total_order = |x: f64| {
        let bits = x.to_bits();
        if bits >> 63 == 1 {
            !bits
        } else {
            bits | 1 << 63
        }
    };
    let mut order: Vec<(u64, u32)> = key
        .iter()
        .zip(0..)
        .map(|(&k, o)| (total_order(k), o))
        .collect();
    // Every byte's histogram in one pass; a byte all keys share needs no pass.
    let mut counts = vec![[0usize; 256]; 8];
    for &(k, _) in &order {
        for (byte, count) in counts.iter_mut().enumerate() {
            count[(k >> (8 * byte)) as usize & 255] += 1;
        }
    }
    let mut sorted = vec![(0, 0); order.len()];
    for (byte, count) in counts.iter().enumerate() {
        if count.contains(&order.len()) {
            continue;
        }
        let mut next = [0usize; 256];
        for digit in 1..256 {
            next[digit] = next[digit - 1] + count[digit - 1];
        }
        for &item in &order {
            let digit = (item.0 >> (8 * byte)) as usize & 255;
            sorted[next[digit]] = item;
            next[digit] += 1;
        }
        std::mem::swap(&mut order, &mut sorted);
    }
    let mut rank = vec![0; key.len()];
    for (place, &(_, o)) in order.iter().enumerate() {
        rank[o as usize] = place as u32;
    }
    rank
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::octree::OctreeOptions;
    use crate::geometry::{Primitive, Sphere};
    use crate::random::SplitMix64;

    #[test]
    fn ranks_follow_total_cmp_with_ties_by_object() {
        let mut rng = SplitMix64(3);
        let mut key: Vec<f64> = (0..500)
            .map(|_| (rng.range(-4.0, 4.0) * 4.0).round())
            .collect();
        // Keys differing in every byte, some repeated.
        key.extend((0..2000).map(|_| rng.range(-1.0, 1.0) * 10f64.powf(rng.range(-30.0, 30.0))));
        key.extend_from_within(600..900);
        key.extend([
            0.0,
            -0.0,
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e-310,
        ]);
        let mut expected: Vec<u32> = (0..key.len() as u32).collect();
        expected.sort_by(|&a, &b| key[a as usize].total_cmp(&key[b as usize]).then(a.cmp(&b)));
        let rank = rank_by(&key);
        for (place, &o) in expected.iter().enumerate() {
            assert_eq!(rank[o as usize], place as u32, "{}", key[o as usize]);
        }
    }

    fn tree() -> Octree {
        let mut rng = SplitMix64(11);
        let spheres: Vec<Primitive> = (0..300)
            .map(|_| Primitive::Sphere(Sphere::new(rng.in_cube(5.0), 0.05 + 0.2 * rng.unit())))
            .collect();
        Octree::build(
            &spheres,
            OctreeOptions {
                max_objects: 2,
                max_depth: 8,
                exact_overlap: false,
                ..OctreeOptions::default()
            },
        )
    }

    /// The distinct objects of the leaves below `id`, ascending.
    fn objects_below(tree: &Octree, id: NodeId) -> Vec<u32> {
        let mut union = Vec::new();
        let mut stack = vec![id];
        while let Some(n) = stack.pop() {
            if tree.node(n).is_leaf() {
                union.extend_from_slice(tree.objects(n));
            } else {
                stack.extend((0..8).map(|o| tree.node(n).child(o)));
            }
        }
        union.sort_unstable();
        union.dedup();
        union
    }

    /// Every leaf in one cell, nothing above the cut, each cell the largest
    /// node of at most `max_objects` objects (or a leaf), and each cell's
    /// objects the ascending union of its leaves'.
    fn check(tree: &Octree, cells: &BeamCells, max_objects: usize) {
        for (id, node) in tree.nodes.iter().enumerate() {
            let id = id as NodeId;
            let cell = cells.cell_of(id);
            if node.is_leaf() {
                assert!(cell.is_some());
            }
            if let Some(cell) = cell {
                // The cell is the node itself or an ancestor, and its parent is above the cut.
                let mut up = id;
                while up != cell {
                    up = tree.node(up).parent;
                    assert_ne!(up, NO_NODE);
                }
                // The largest such node: its parent holds too many objects.
                let parent = tree.node(cell).parent;
                assert!(parent == NO_NODE || cells.cell_of(parent).is_none());
                assert!(parent == NO_NODE || objects_below(tree, parent).len() > max_objects);
            }
            if cells.is_cell(id) {
                let union = objects_below(tree, id);
                assert_eq!(cells.objects(id), union.as_slice());
                assert!(node.is_leaf() || union.len() <= max_objects);
            }
        }
    }

    #[test]
    fn cells_partition_the_tree_and_hold_their_leaves_objects() {
        let tree = tree();
        let leaves = tree.leaf_counts().0;
        let mut previous = usize::MAX;
        for max_objects in [0, 2, 8, 32, 1000] {
            let cells = BeamCells::new(&tree, max_objects);
            check(&tree, &cells, max_objects);
            let count = (0..tree.nodes.len() as NodeId)
                .filter(|&id| cells.is_cell(id))
                .count();
            assert!(count <= previous);
            previous = count;
            if max_objects <= 2 {
                assert_eq!(
                    count, leaves,
                    "at the octree's own rule the cells are its leaves"
                );
            }
        }
        assert_eq!(previous, 1, "everything fits: the root is the one cell");
        let cells = BeamCells::new(&tree, 32);
        let key: Vec<f64> = (0..300).map(|o| ((o * 37) % 11) as f64).collect();
        let table = cells.sorted_by_rank(&rank_by(&key));
        for id in (0..tree.nodes.len() as NodeId).filter(|&id| cells.is_cell(id)) {
            let mut expected = cells.objects(id).to_vec();
            expected.sort_by_key(|&o| (((o * 37) % 11), o));
            assert_eq!(cells.objects_in(&table, id), expected.as_slice());
        }
    }
}
