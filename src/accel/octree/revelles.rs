//! Top-down parametric octree traversal (Revelles, Ureña & Lastra 2000,
//! "An efficient parametric algorithm for octree traversal"), the modern
//! octree baseline.
//!
//! Each node is entered with the ray parameters `t0`, `t1` of its near and
//! far planes on every axis; a child's parameters are picked from its
//! parent's `t0`, `tm` (the split planes) and `t1`, so the only arithmetic
//! is one parameter per split plane. The first child is found from the
//! entry parameter, the following ones with the paper's next-node table
//! ([`NEXT`]): the exit axis of a child (the smallest of its `t1`) either
//! sets that axis' bit or leaves the parent. A negative direction component
//! is handled by the paper's mirroring mask `a`: the children are numbered
//! as if the ray went the positive way, and the real octant is `i ^ a`.
//!
//! Differences from the paper, each needed for exactness or robustness:
//! - `tm` is the parameter of the split plane itself, `(centre - o) / d`,
//!   not the midpoint `(t0 + t1) / 2`; so is every `t0`, `t1`, and the
//!   parameters are the same `f64`s the leaf-to-leaf traversal uses.
//! - An axis along which the ray does not move (`inv_dir` infinite) gets
//!   parameters `-inf` for planes at or below the origin and `+inf` above it
//!   (never `0 * inf = NaN`), and no mirroring; this puts the ray on the high
//!   side of a plane it lies in, as [`super::Octree::child_along`] does.
//! - The first child is chosen at the later of the node's entry and the
//!   ray's start (a plane crossed at or before it counts as crossed), so
//!   origins inside the octree need no pruning of nodes behind them.
//! - The closest hit stops the traversal after the first leaf whose exit
//!   is at or past the best `t`, the same exact rule as
//!   [`super::LeafToLeaf`] (see `traversal.rs`).
//!
//! Counters: `traversal_steps` counts nodes entered, `leaves_visited` and
//! `empty_leaves_visited` the leaves; there are no neighbour look-ups.

use super::{NodeId, Octree};
use crate::accel::candidates::{self, CellWalk};
use crate::accel::{Accelerator, Hit};
use crate::geometry::Primitive;
use crate::math::Ray;
use crate::stats::RayCounters;
use std::ops::ControlFlow;

/// The next-node table: `NEXT[i][axis]` is the child after child `i` (in
/// mirrored numbering) when the ray leaves it across `axis`, or 8 when it
/// leaves the parent. Bit 0 is x, bit 1 y, bit 2 z.
pub const NEXT: [[u8; 3]; 8] = [
    [1, 2, 4],
    [8, 3, 5],
    [3, 8, 6],
    [8, 8, 7],
    [5, 6, 8],
    [8, 7, 8],
    [7, 8, 8],
    [8, 8, 8],
];

/// Revelles et al.'s traversal over an octree.
pub struct Revelles<'s> {
    objects: &'s [Primitive],
    tree: Octree,
    mailbox: bool,
}

/// What a ray needs at every node.
struct Setup {
    origin: [f64; 3],
    inv_dir: [f64; 3],
    /// Bit `axis` set when the ray goes the negative way along it.
    a: usize,
    start: f64,
    end: f64,
}

impl Setup {
    /// The parameter of the plane `coordinate` on `axis`.
    #[inline]
    fn param(&self, axis: usize, coordinate: f64) -> f64 {
        let (o, inv) = (self.origin[axis], self.inv_dir[axis]);
        if inv.is_finite() {
            (coordinate - o) * inv
        } else if coordinate <= o {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        }
    }
}

/// The axis of the smallest of `t1`, with the paper's tie rule.
#[inline]
fn exit_axis(t1: [f64; 3]) -> usize {
    if t1[0] < t1[1] {
        if t1[0] < t1[2] {
            0
        } else {
            2
        }
    } else if t1[1] < t1[2] {
        1
    } else {
        2
    }
}

impl<'s> Revelles<'s> {
    pub fn new(objects: &'s [Primitive], tree: Octree, mailbox: bool) -> Revelles<'s> {
        Revelles {
            objects,
            tree,
            mailbox,
        }
    }

    pub fn tree(&self) -> &Octree {
        &self.tree
    }

    /// Runs the traversal, `visit` returning the bound past which nothing
    /// more is needed (the best `t` so far).
    fn traverse(
        &self,
        ray: &Ray,
        counters: &mut RayCounters,
        visit: &mut impl FnMut(&[u32], &mut RayCounters) -> f64,
    ) {
        let root = self.tree.root();
        let mut setup = Setup {
            origin: [ray.origin.x, ray.origin.y, ray.origin.z],
            inv_dir: [ray.inv_dir.x, ray.inv_dir.y, ray.inv_dir.z],
            a: 0,
            start: ray.t_min,
            end: ray.t_max,
        };
        let (mut t0, mut t1) = ([0.0; 3], [0.0; 3]);
        for axis in 0..3 {
            let inv = ray.inv_dir[axis];
            let (near, far) = if inv.is_finite() && inv < 0.0 {
                setup.a |= 1 << axis;
                (root.bounds.max[axis], root.bounds.min[axis])
            } else {
                (root.bounds.min[axis], root.bounds.max[axis])
            };
            t0[axis] = setup.param(axis, near);
            t1[axis] = setup.param(axis, far);
        }
        let entry = t0[0].max(t0[1]).max(t0[2]);
        let exit = t1[0].min(t1[1]).min(t1[2]);
        setup.start = setup.start.max(entry);
        setup.end = setup.end.min(exit);
        if setup.start <= setup.end {
            let _ = self.subtree(0, t0, t1, &setup, counters, visit);
        }
    }

    /// The paper's `proc_subtree`: `Break` once nothing more is needed.
    fn subtree(
        &self,
        id: NodeId,
        t0: [f64; 3],
        t1: [f64; 3],
        setup: &Setup,
        counters: &mut RayCounters,
        visit: &mut impl FnMut(&[u32], &mut RayCounters) -> f64,
    ) -> ControlFlow<()> {
        let entry = t0[0].max(t0[1]).max(t0[2]);
        if entry > setup.end {
            return ControlFlow::Break(());
        }
        counters.traversal_steps += 1;
        let node = self.tree.node(id);
        if node.is_leaf() {
            let ids = self.tree.objects(id);
            counters.leaves_visited += 1;
            if ids.is_empty() {
                counters.empty_leaves_visited += 1;
            }
            let bound = visit(ids, counters);
            let exit = t1[0].min(t1[1]).min(t1[2]);
            return if bound <= exit || exit >= setup.end {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            };
        }
        let c = node.centre;
        let tm = [
            setup.param(0, c.x),
            setup.param(1, c.y),
            setup.param(2, c.z),
        ];
        let now = entry.max(setup.start);
        let mut local = (0..3).fold(0, |bits, axis| bits | ((tm[axis] <= now) as usize) << axis);
        loop {
            let (mut c0, mut c1) = ([0.0; 3], [0.0; 3]);
            for axis in 0..3 {
                (c0[axis], c1[axis]) = if local >> axis & 1 == 1 {
                    (tm[axis], t1[axis])
                } else {
                    (t0[axis], tm[axis])
                };
            }
            let child = node.child(local ^ setup.a);
            self.subtree(child, c0, c1, setup, counters, visit)?;
            local = NEXT[local][exit_axis(c1)] as usize;
            if local == 8 {
                return ControlFlow::Continue(());
            }
        }
    }
}

impl CellWalk for Revelles<'_> {
    fn objects(&self) -> &[Primitive] {
        self.objects
    }

    fn mailbox(&self) -> bool {
        self.mailbox
    }

    fn walk<V: FnMut(&[u32], &mut RayCounters) -> f64>(
        &self,
        ray: &Ray,
        counters: &mut RayCounters,
        visit: &mut V,
    ) {
        self.traverse(ray, counters, visit)
    }
}

impl Accelerator for Revelles<'_> {
    fn intersect(&self, ray: &Ray, counters: &mut RayCounters) -> Option<Hit> {
        candidates::walk_closest(self, ray, counters)
    }

    fn occluder(&self, ray: &Ray, counters: &mut RayCounters) -> Option<u32> {
        candidates::walk_occluded(self, ray, counters)
    }

    fn structure(&self) -> serde_json::Value {
        let mut report = self.tree.report();
        if let Some(map) = report.as_object_mut() {
            map.insert(
                "traversal".into(),
                "top-down parametric (Revelles, Ureña & Lastra 2000)".into(),
            );
            map.insert("mailbox".into(), self.mailbox.into());
        }
        report
    }
}
