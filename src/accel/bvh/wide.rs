//! A wide BVH: the binned-SAH binary hierarchy ([`super::SahBvh`]) collapsed
//! into nodes of `W` children (4 or 8; "MBVH"/"QBVH", Dammertz, Hanika &
//! Keller 2008; Wald, Benthin & Boulos 2008), whose child boxes a ray tests
//! all at once, with SIMD where the processor has it.
//!
//! Collapse: a wide node starts from a binary node's two children and
//! repeatedly opens the interior child of largest surface area into its own
//! two children, until it has `W` children or only leaves; each child keeps
//! the very box of the binary node it came from. A node stores its children's
//! boxes as structure of arrays (`min[axis][lane]`, `max[axis][lane]`), in
//! `f64`.
//!
//! Traversal: the shared sign-selected slab test of [`super::BoxTest`], lane
//! by lane, in the same operations and order (no fused multiply-add), so
//! every path gives the same entry distances to the bit: the scalar loop,
//! SSE2 (two lanes at a time, the x86-64 baseline) and AVX (four lanes,
//! chosen at run time with `is_x86_feature_detected!`). `max`/`min` take
//! their operands in the order that makes the vector instructions ignore a
//! NaN lane exactly as `f64::max`/`f64::min` do. Children entered before
//! the cull distance are visited nearest first (ties in lane order), the
//! others kept on a stack with their entry distances and dropped once beyond
//! the best hit.
//!
//! Invariants: exact like the binary hierarchy (the boxes are its boxes and
//! the culling rule is its rule: an object whose every enclosing box the ray
//! enters at or before the best `t` is tested); padding lanes hold empty
//! boxes and are never entered.

use super::{any_hit, closest_hit, BoxTest, SahBvh, Traversal};
use crate::accel::query::ObjectQuery;
use crate::accel::{Accelerator, Hit};
use crate::geometry::Primitive;
use crate::math::{Aabb, Ray};
use crate::stats::RayCounters;

/// How a wide BVH tests a ray against a node's children.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Simd {
    /// The widest the processor has: AVX, else SSE2 (x86-64), else scalar.
    Auto,
    Scalar,
    Sse2,
    Avx,
}

impl Simd {
    /// This path, or the best one the processor has for `Auto`; the scalar
    /// path when the processor lacks the one asked for.
    pub fn resolve(self) -> Simd {
        #[cfg(target_arch = "x86_64")]
        let (sse2, avx) = (true, std::arch::is_x86_feature_detected!("avx"));
        #[cfg(not(target_arch = "x86_64"))]
        let (sse2, avx) = (false, false);
        match self {
            Simd::Auto | Simd::Avx if avx => Simd::Avx,
            Simd::Auto | Simd::Sse2 if sse2 => Simd::Sse2,
            _ => Simd::Scalar,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Simd::Auto => "auto",
            Simd::Scalar => "scalar",
            Simd::Sse2 => "sse2",
            Simd::Avx => "avx",
        }
    }
}

/// The wide BVH's options.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WideOptions {
    /// Children per node: 4 or 8.
    pub width: u32,
    /// The binary hierarchy it is collapsed from.
    pub sah: super::SahOptions,
    /// The box-test path.
    pub simd: Simd,
}

impl Default for WideOptions {
    fn default() -> WideOptions {
        WideOptions {
            width: 4,
            sah: super::SahOptions::default(),
            simd: Simd::Auto,
        }
    }
}

/// A child slot: an interior node (`count == 0`, `child` its index) or a
/// leaf (`count` objects from `order[child]`).
#[derive(Clone, Copy, Debug, Default)]
struct Slot {
    child: u32,
    count: u32,
}

/// A node of `W` children, boxes as structure of arrays.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct WideNode<const W: usize> {
    min: [[f64; W]; 3],
    max: [[f64; W]; 3],
    slots: [Slot; W],
    /// Children in use (the first `len` lanes).
    len: u32,
}

impl<const W: usize> WideNode<W> {
    fn empty() -> WideNode<W> {
        WideNode {
            min: [[f64::INFINITY; W]; 3],
            max: [[f64::NEG_INFINITY; W]; 3],
            slots: [Slot::default(); W],
            len: 0,
        }
    }
}

/// A wide BVH of `W` children per node.
pub struct WideBvh<'s, const W: usize> {
    objects: &'s [Primitive],
    nodes: Vec<WideNode<W>>,
    order: Vec<u32>,
    /// The root's box (the binary root's).
    root: Option<Aabb>,
    /// Depth of the deepest node, the root at depth 0.
    depth: usize,
    simd: Simd,
    build: super::SahOptions,
}

/// Levels of the deepest tree: no deeper than the binary one
/// (`DEPTH_LIMIT + 32` = 80), and one more for the root.
const LEVELS: usize = 81;

impl<'s, const W: usize> WideBvh<'s, W> {
    /// Collapses `binary` into nodes of `W` children, tested by `simd`
    /// (resolved; the caller checks the processor has it).
    fn collapse(binary: SahBvh<'s>, simd: Simd, build: super::SahOptions) -> WideBvh<'s, W> {
        let (objects, binary_nodes, order) = binary.into_parts();
        let mut wide = WideBvh {
            objects,
            nodes: Vec::new(),
            order,
            root: binary_nodes.first().map(|n| n.bounds),
            depth: 0,
            simd,
            build,
        };
        if !binary_nodes.is_empty() {
            wide.depth = wide.collapse_node(&binary_nodes, 0, 0);
        }
        wide
    }

    /// Makes the wide node of binary node `index`; returns the depth of its
    /// deepest descendant.
    fn collapse_node(
        &mut self,
        binary: &[super::sah::SahNode],
        index: usize,
        depth: usize,
    ) -> usize {
        let node = binary[index];
        let mut lanes = if node.count > 0 {
            vec![index]
        } else {
            let (l, r) = (index + 1, index + node.offset as usize);
            vec![l, r]
        };
        while lanes.len() < W {
            let widest = lanes
                .iter()
                .enumerate()
                .filter(|&(_, &n)| binary[n].count == 0)
                .max_by(|a, b| {
                    binary[*a.1]
                        .bounds
                        .area()
                        .total_cmp(&binary[*b.1].bounds.area())
                })
                .map(|(lane, _)| lane);
            let Some(lane) = widest else { break };
            let open = lanes[lane];
            let (l, r) = (open + 1, open + binary[open].offset as usize);
            lanes.splice(lane..=lane, [l, r]);
        }
        let id = self.nodes.len();
        self.nodes.push(WideNode::empty());
        let mut deepest = depth;
        for (lane, &n) in lanes.iter().enumerate() {
            let child = binary[n];
            let slot = if child.count > 0 {
                Slot {
                    child: child.offset,
                    count: child.count,
                }
            } else {
                let below = self.nodes.len() as u32;
                deepest = deepest.max(self.collapse_node(binary, n, depth + 1));
                Slot {
                    child: below,
                    count: 0,
                }
            };
            let wide = &mut self.nodes[id];
            for axis in 0..3 {
                wide.min[axis][lane] = child.bounds.min[axis];
                wide.max[axis][lane] = child.bounds.max[axis];
            }
            wide.slots[lane] = slot;
        }
        self.nodes[id].len = lanes.len() as u32;
        deepest
    }

    /// Each lane's entry distance into node `node`'s child boxes within
    /// `[t_min, cull]`, `None` where the ray misses it there.
    #[inline(always)]
    fn entries(&self, node: &WideNode<W>, test: &BoxTest, cull: f64) -> [Option<f64>; W] {
        let mut enter = [0.0; W];
        let mut exit = [0.0; W];
        match self.simd {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the path was resolved against the processor's features.
            Simd::Avx => unsafe { slabs_avx(node, test, cull, &mut enter, &mut exit) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: SSE2 is part of the x86-64 baseline.
            Simd::Sse2 => unsafe { slabs_sse2(node, test, cull, &mut enter, &mut exit) },
            _ => slabs_scalar(node, test, cull, &mut enter, &mut exit),
        }
        std::array::from_fn(|lane| {
            (lane < node.len as usize && enter[lane] <= exit[lane]).then_some(enter[lane])
        })
    }
}

/// The near and far planes of each axis for the ray's signs.
#[inline(always)]
fn planes<'n, const W: usize>(
    node: &'n WideNode<W>,
    test: &BoxTest,
) -> [(&'n [f64; W], &'n [f64; W]); 3] {
    std::array::from_fn(|axis| match test.negative[axis] {
        true => (&node.max[axis], &node.min[axis]),
        false => (&node.min[axis], &node.max[axis]),
    })
}

/// [`BoxTest::entry`]'s slabs, lane by lane: `enter` and `exit` distances.
#[inline(always)]
fn slabs_scalar<const W: usize>(
    node: &WideNode<W>,
    test: &BoxTest,
    cull: f64,
    enter: &mut [f64; W],
    exit: &mut [f64; W],
) {
    let p = planes(node, test);
    let (o, inv) = (test.origin, test.inv_dir);
    for lane in 0..W {
        let (nx, fx) = ((p[0].0[lane] - o.x) * inv.x, (p[0].1[lane] - o.x) * inv.x);
        let (ny, fy) = ((p[1].0[lane] - o.y) * inv.y, (p[1].1[lane] - o.y) * inv.y);
        let (nz, fz) = ((p[2].0[lane] - o.z) * inv.z, (p[2].1[lane] - o.z) * inv.z);
        enter[lane] = test.t_min.max(nx).max(ny).max(nz);
        exit[lane] = cull.min(fx).min(fy).min(fz);
    }
}

/// The same with one vector instruction set: `$step` lanes at a time.
/// `max(x, acc)` returns `acc` when `x` is NaN, as `acc.max(x)` does
/// (`acc` is never NaN); likewise `min`.
macro_rules! slabs_simd {
    ($(#[$doc:meta])* $name:ident, $feature:literal, $step:literal,
     $set1:ident, $load:ident, $store:ident, $sub:ident, $mul:ident, $max:ident, $min:ident) => {
        $(#[$doc])*
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $feature)]
        unsafe fn $name<const W: usize>(
            node: &WideNode<W>,
            test: &BoxTest,
            cull: f64,
            enter: &mut [f64; W],
            exit: &mut [f64; W],
        ) {
            use std::arch::x86_64::*;
            let p = planes(node, test);
            let o = [test.origin.x, test.origin.y, test.origin.z];
            let inv = [test.inv_dir.x, test.inv_dir.y, test.inv_dir.z];
            for lane in (0..W).step_by($step) {
                let mut near = $set1(test.t_min);
                let mut far = $set1(cull);
                for axis in 0..3 {
                    let (origin, scale) = ($set1(o[axis]), $set1(inv[axis]));
                    let n = $load(p[axis].0.as_ptr().add(lane));
                    let f = $load(p[axis].1.as_ptr().add(lane));
                    near = $max($mul($sub(n, origin), scale), near);
                    far = $min($mul($sub(f, origin), scale), far);
                }
                $store(enter.as_mut_ptr().add(lane), near);
                $store(exit.as_mut_ptr().add(lane), far);
            }
        }
    };
}

slabs_simd!(
    /// Two lanes at a time (SSE2, the x86-64 baseline).
    slabs_sse2, "sse2", 2, _mm_set1_pd, _mm_loadu_pd, _mm_storeu_pd, _mm_sub_pd, _mm_mul_pd,
    _mm_max_pd, _mm_min_pd
);
slabs_simd!(
    /// Four lanes at a time (AVX).
    slabs_avx, "avx", 4, _mm256_set1_pd, _mm256_loadu_pd, _mm256_storeu_pd, _mm256_sub_pd,
    _mm256_mul_pd, _mm256_max_pd, _mm256_min_pd
);

impl<const W: usize> Traversal for WideBvh<'_, W> {
    fn objects(&self) -> &[Primitive] {
        self.objects
    }

    fn traverse<Q: ObjectQuery>(&self, ray: &Ray, query: &mut Q, counters: &mut RayCounters) {
        let Some(root) = self.root else {
            return;
        };
        let test = BoxTest::new(ray);
        let mut cull = ray.t_max;
        counters.box_tests += 1;
        if test.entry(&root, cull).is_none() {
            return;
        }
        // Children still to visit with their entries, nearer on top: at most
        // `W - 1` pushed per level. Left uninitialised (a fresh array would
        // be cleared for every ray); only `stack[..top]` is ever read.
        let mut stack = [const { std::mem::MaybeUninit::<(Slot, f64)>::uninit() }; LEVELS * 7];
        let mut top = 0;
        let mut current = Slot { child: 0, count: 0 };
        loop {
            counters.traversal_steps += 1;
            if current.count > 0 {
                counters.leaves_visited += 1;
                let first = current.child as usize;
                let objects = &self.order[first..first + current.count as usize];
                if query.test_each(objects, &mut cull, counters).is_break() {
                    return;
                }
            } else {
                let node = &self.nodes[current.child as usize];
                counters.node_visits += 1;
                counters.box_tests += node.len as u64;
                let entries = self.entries(node, &test, cull);
                // The children entered, nearest first (ties in lane order),
                // or in lane order for a query that does not gain from it.
                let mut hit = [(Slot::default(), 0.0f64); W];
                let mut n = 0;
                for (lane, entry) in entries.iter().enumerate() {
                    if let Some(e) = *entry {
                        let mut at = n;
                        while Q::NEAREST_FIRST && at > 0 && hit[at - 1].1 > e {
                            hit[at] = hit[at - 1];
                            at -= 1;
                        }
                        hit[at] = (node.slots[lane], e);
                        n += 1;
                    }
                }
                if n > 0 {
                    for &pending in hit[1..n].iter().rev() {
                        stack[top].write(pending);
                        top += 1;
                    }
                    current = hit[0].0;
                    continue;
                }
            }
            // Resume at the nearest pending child not culled since it was pushed.
            loop {
                if top == 0 {
                    return;
                }
                top -= 1;
                // SAFETY: every entry below `top` was written before.
                let (slot, entry) = unsafe { stack[top].assume_init() };
                if entry <= cull {
                    current = slot;
                    break;
                }
            }
        }
    }
}

impl<const W: usize> Accelerator for WideBvh<'_, W> {
    fn intersect(&self, ray: &Ray, counters: &mut RayCounters) -> Option<Hit> {
        closest_hit(self, ray, counters)
    }

    fn occluder(&self, ray: &Ray, counters: &mut RayCounters) -> Option<u32> {
        any_hit(self, ray, counters)
    }

    fn structure(&self) -> serde_json::Value {
        let lanes: u64 = self.nodes.iter().map(|n| n.len as u64).sum();
        let leaves: u64 = self
            .nodes
            .iter()
            .flat_map(|n| n.slots[..n.len as usize].iter())
            .filter(|s| s.count > 0)
            .count() as u64;
        serde_json::json!({
            "width": W,
            "simd": self.simd.name(),
            "nodes": self.nodes.len(),
            "leaves": leaves,
            "mean_children": lanes as f64 / self.nodes.len().max(1) as f64,
            "max_depth": self.depth,
            "objects": self.objects.len(),
            "bins": self.build.bins,
            "bytes": std::mem::size_of_val(self.nodes.as_slice()) + std::mem::size_of_val(self.order.as_slice()),
        })
    }
}

/// Builds the wide BVH of `options` over `objects` (the SIMD path asked
/// for, or the scalar one where the processor lacks it; `stats` says which).
pub fn build<'s>(objects: &'s [Primitive], options: WideOptions) -> Box<dyn Accelerator + 's> {
    let simd = options.simd.resolve();
    let binary = SahBvh::new(objects, options.sah.bins);
    match options.width {
        8 => Box::new(WideBvh::<8>::collapse(binary, simd, options.sah)),
        _ => Box::new(WideBvh::<4>::collapse(binary, simd, options.sah)),
    }
}
