//! A wide BVH: the binned-SAH binary hierarchy ([`super::SahBvh`]) collapsed
//! into nodes of `W` children (4 or 8; "MBVH"/"QBVH", Dammertz, Hanika &
//! Keller 2008; Wald, Benthin & Boulos 2008), whose child boxes a ray tests
//! all at once, with SIMD where the processor has it.
//!
//! Collapse: a wide node starts from a binary node's two children and
//! repeatedly opens the interior child of largest surface area into its own
//! two children, until it has `W` children or only leaves; each child keeps
//! the very box of the binary node it came from. A node stores its children's
//! boxes as structure of arrays, in `f64`: each axis's lower and upper
//! bounds, one array each, so that a ray picks its near and far planes by
//! index, once per ray.
//!
//! Traversal: the shared sign-selected slab test of [`super::BoxTest`], lane
//! by lane, in the same operations and order (no fused multiply-add), so
//! every path gives the same entry distances to the bit: the scalar loop,
//! SSE2 (two lanes at a time, the x86-64 baseline) and AVX (four lanes,
//! chosen at run time with `is_x86_feature_detected!`), one generic node
//! test over [`Lanes`]. The whole traversal is compiled once per path (the
//! AVX one with AVX enabled), so that the node test inlines and the ray's
//! broadcast planes stay in registers. `max`/`min` take their operands in
//! the order that makes the vector instructions ignore a NaN lane exactly
//! as `f64::max`/`f64::min` do. The children entered before the cull
//! distance (a bit mask) are visited nearest first (ties in lane order),
//! the others kept on a stack with their entry distances and dropped once
//! beyond the best hit.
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
    /// The binary hierarchy it is collapsed from; by default with
    /// [`OBJECT_COST`].
    pub sah: super::SahOptions,
    /// The box-test path.
    pub simd: Simd,
}

impl Default for WideOptions {
    fn default() -> WideOptions {
        WideOptions {
            width: 4,
            sah: super::SahOptions {
                object_cost: OBJECT_COST,
                ..super::SahOptions::default()
            },
            simd: Simd::Auto,
        }
    }
}

/// The object test cost, in box tests, of the binary build a wide BVH is
/// collapsed from by default: one node visit tests all its children's boxes
/// at once, so an object test is worth more of them than in the binary
/// tree, and smaller leaves pay (measured: primary rays of six scenes at
/// 640x512 take 4 to 32 % fewer instructions than with the binary tree's
/// cost of 1; with 8, within 1 % of 4; with 2, up to 5 % more).
pub const OBJECT_COST: u32 = 4;

/// A child slot: an interior node (`count == 0`, `child` its index) or a
/// leaf (`count` objects from `order[child]`).
#[derive(Clone, Copy, Debug, Default)]
struct Slot {
    child: u32,
    count: u32,
}

/// A node of `W` children, boxes as structure of arrays: `planes[2 * axis]`
/// holds the children's lower bounds on `axis`, `planes[2 * axis + 1]` their
/// upper bounds, so that a ray picks its near and far planes by index.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct WideNode<const W: usize> {
    planes: [[f64; W]; 6],
    slots: [Slot; W],
    /// Children in use (the first `len` lanes).
    len: u32,
}

impl<const W: usize> WideNode<W> {
    fn empty() -> WideNode<W> {
        WideNode {
            planes: std::array::from_fn(|plane| {
                [if plane % 2 == 0 {
                    f64::INFINITY
                } else {
                    f64::NEG_INFINITY
                }; W]
            }),
            slots: [Slot::default(); W],
            len: 0,
        }
    }
}

/// A ray as the node tests see it: [`BoxTest`] with each axis's near and
/// far plane as an index into [`WideNode::planes`].
struct LaneTest {
    origin: [f64; 3],
    inv_dir: [f64; 3],
    near: [usize; 3],
    far: [usize; 3],
    t_min: f64,
}

impl LaneTest {
    fn new(test: &BoxTest) -> LaneTest {
        // The near plane is the upper one along a negative direction.
        let [x, y, z] = test.negative.map(usize::from);
        LaneTest {
            origin: [test.origin.x, test.origin.y, test.origin.z],
            inv_dir: [test.inv_dir.x, test.inv_dir.y, test.inv_dir.z],
            near: [x, 2 + y, 4 + z],
            far: [1 - x, 3 - y, 5 - z],
            t_min: test.t_min,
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
    /// The options the binary tree was built with (as clamped there).
    build: super::SahOptions,
}

/// Levels of the deepest tree: no deeper than the binary one
/// (`DEPTH_LIMIT + 32` = 80), and one more for the root.
const LEVELS: usize = 81;

impl<'s, const W: usize> WideBvh<'s, W> {
    /// Collapses `binary` into nodes of `W` children, tested by `simd`
    /// (resolved; the caller checks the processor has it).
    fn collapse(binary: SahBvh<'s>, simd: Simd) -> WideBvh<'s, W> {
        // Every path's lanes divide the width (the aligned loads rely on it).
        const { assert!(W.is_multiple_of(4)) };
        let (objects, binary_nodes, order, build) = binary.into_parts();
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
                wide.planes[2 * axis][lane] = child.bounds.min[axis];
                wide.planes[2 * axis + 1][lane] = child.bounds.max[axis];
            }
            wide.slots[lane] = slot;
        }
        self.nodes[id].len = lanes.len() as u32;
        deepest
    }
}

/// The operations of a node test on `STEP` lanes at a time: the scalar
/// path (`f64`, one lane) and the vector instruction sets. `max(x, acc)`
/// is `acc.max(x)`: `acc` when `x` is NaN (`acc` is never NaN); likewise
/// `min`; `entered` is false for a NaN operand, as `<=` is. The vector
/// implementations are inlined into a traversal compiled for their
/// instruction set.
///
/// # Safety
/// Every operation requires the processor to have the instructions it uses;
/// `load` and `store` take `STEP` valid `f64`s, aligned to `STEP * 8` bytes
/// (a node's planes and [`Entries`] are aligned to 32, and lanes start at
/// multiples of `STEP`).
trait Lanes: Copy {
    const STEP: usize;
    unsafe fn splat(x: f64) -> Self;
    unsafe fn load(from: *const f64) -> Self;
    unsafe fn store(self, to: *mut f64);
    unsafe fn sub(self, other: Self) -> Self;
    unsafe fn mul(self, other: Self) -> Self;
    unsafe fn max(x: Self, acc: Self) -> Self;
    unsafe fn min(x: Self, acc: Self) -> Self;
    /// Bit `i` set where lane `i` of `near` is at or before that of `far`.
    unsafe fn entered(near: Self, far: Self) -> u32;
}

impl Lanes for f64 {
    const STEP: usize = 1;
    #[inline(always)]
    unsafe fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    unsafe fn load(from: *const f64) -> f64 {
        *from
    }
    #[inline(always)]
    unsafe fn store(self, to: *mut f64) {
        *to = self
    }
    #[inline(always)]
    unsafe fn sub(self, other: f64) -> f64 {
        self - other
    }
    #[inline(always)]
    unsafe fn mul(self, other: f64) -> f64 {
        self * other
    }
    #[inline(always)]
    unsafe fn max(x: f64, acc: f64) -> f64 {
        acc.max(x)
    }
    #[inline(always)]
    unsafe fn min(x: f64, acc: f64) -> f64 {
        acc.min(x)
    }
    #[inline(always)]
    unsafe fn entered(near: f64, far: f64) -> u32 {
        (near <= far) as u32
    }
}

/// [`Lanes`] for one vector type of `std::arch::x86_64`.
macro_rules! vector_lanes {
    ($vector:ident, $step:literal, $set1:ident, $load:ident, $store:ident, $sub:ident,
     $mul:ident, $max:ident, $min:ident, $le:expr, $movemask:ident) => {
        #[cfg(target_arch = "x86_64")]
        impl Lanes for std::arch::x86_64::$vector {
            const STEP: usize = $step;
            #[inline(always)]
            unsafe fn splat(x: f64) -> Self {
                std::arch::x86_64::$set1(x)
            }
            #[inline(always)]
            unsafe fn load(from: *const f64) -> Self {
                std::arch::x86_64::$load(from)
            }
            #[inline(always)]
            unsafe fn store(self, to: *mut f64) {
                std::arch::x86_64::$store(to, self)
            }
            #[inline(always)]
            unsafe fn sub(self, other: Self) -> Self {
                std::arch::x86_64::$sub(self, other)
            }
            #[inline(always)]
            unsafe fn mul(self, other: Self) -> Self {
                std::arch::x86_64::$mul(self, other)
            }
            #[inline(always)]
            unsafe fn max(x: Self, acc: Self) -> Self {
                std::arch::x86_64::$max(x, acc)
            }
            #[inline(always)]
            unsafe fn min(x: Self, acc: Self) -> Self {
                std::arch::x86_64::$min(x, acc)
            }
            #[inline(always)]
            unsafe fn entered(near: Self, far: Self) -> u32 {
                use std::arch::x86_64::*;
                $movemask($le(near, far)) as u32
            }
        }
    };
}

// Two lanes at a time (SSE2, the x86-64 baseline) and four (AVX).
vector_lanes!(
    __m128d,
    2,
    _mm_set1_pd,
    _mm_load_pd,
    _mm_store_pd,
    _mm_sub_pd,
    _mm_mul_pd,
    _mm_max_pd,
    _mm_min_pd,
    _mm_cmple_pd,
    _mm_movemask_pd
);
vector_lanes!(
    __m256d,
    4,
    _mm256_set1_pd,
    _mm256_load_pd,
    _mm256_store_pd,
    _mm256_sub_pd,
    _mm256_mul_pd,
    _mm256_max_pd,
    _mm256_min_pd,
    _mm256_cmp_pd::<_CMP_LE_OQ>,
    _mm256_movemask_pd
);

/// [`BoxTest::entry`]'s slabs for every lane of `node`, `L::STEP` at a time,
/// in the same operations and order: each lane's entry distance written to
/// `enter`, the mask of lanes entered within `[t_min, cull]` returned.
///
/// # Safety
/// The processor has the instructions `L` uses.
#[inline(always)]
unsafe fn slabs<L: Lanes, const W: usize>(
    node: &WideNode<W>,
    test: &LaneTest,
    cull: f64,
    enter: &mut Entries<W>,
) -> u32 {
    let mut entered = 0;
    for lane in (0..W).step_by(L::STEP) {
        let mut near = L::splat(test.t_min);
        let mut far = L::splat(cull);
        for axis in 0..3 {
            let (origin, scale) = (L::splat(test.origin[axis]), L::splat(test.inv_dir[axis]));
            // SAFETY: plane indices are below 6 (`LaneTest::new`) and
            // `lane + L::STEP <= W` (W is a multiple of every step); each
            // plane's row starts the node (aligned to 32) plus a multiple
            // of `W * 8` bytes, and `lane` is a multiple of `L::STEP`.
            let n = L::load(
                node.planes
                    .get_unchecked(test.near[axis])
                    .as_ptr()
                    .add(lane),
            );
            let f = L::load(node.planes.get_unchecked(test.far[axis]).as_ptr().add(lane));
            near = L::max(n.sub(origin).mul(scale), near);
            far = L::min(f.sub(origin).mul(scale), far);
        }
        near.store(enter.0.as_mut_ptr().add(lane));
        entered |= L::entered(near, far) << lane;
    }
    entered
}

/// The lanes' entry distances, aligned for vector stores.
#[repr(C, align(32))]
struct Entries<const W: usize>([f64; W]);

impl<const W: usize> WideBvh<'_, W> {
    /// The traversal compiled with AVX enabled, so that its node tests
    /// inline.
    ///
    /// # Safety
    /// The processor has AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn traverse_avx<Q: ObjectQuery>(
        &self,
        ray: &Ray,
        query: &mut Q,
        counters: &mut RayCounters,
    ) {
        self.traverse_with::<std::arch::x86_64::__m256d, Q>(ray, query, counters)
    }

    /// The traversal with the node tests of `L`.
    ///
    /// # Safety
    /// The processor has the instructions `L` uses.
    #[inline(always)]
    unsafe fn traverse_with<L: Lanes, Q: ObjectQuery>(
        &self,
        ray: &Ray,
        query: &mut Q,
        counters: &mut RayCounters,
    ) {
        let Some(root) = self.root else {
            return;
        };
        let test = BoxTest::new(ray);
        let mut cull = ray.t_max;
        counters.box_tests += 1;
        if test.entry(&root, cull).is_none() {
            return;
        }
        let lanes = LaneTest::new(&test);
        // Children still to visit with their entries, nearer on top: at most
        // `W - 1` pushed per level. Left uninitialised (a fresh array would
        // be cleared for every ray); only `stack[..top]` is ever read.
        let mut stack = [const { std::mem::MaybeUninit::<(Slot, f64)>::uninit() }; LEVELS * 7];
        let mut top = 0;
        let mut current = Slot { child: 0, count: 0 };
        // The node counters, kept in registers and added once at the end.
        let (mut steps, mut leaves, mut nodes, mut boxes) = (0u64, 0u64, 0u64, 0u64);
        'walk: loop {
            steps += 1;
            if current.count > 0 {
                leaves += 1;
                let first = current.child as usize;
                let objects = &self.order[first..first + current.count as usize];
                if query.test_each(objects, &mut cull, counters).is_break() {
                    break 'walk;
                }
            } else {
                let node = &self.nodes[current.child as usize];
                nodes += 1;
                boxes += node.len as u64;
                let mut enter = Entries([0.0; W]);
                let mut entered =
                    slabs::<L, W>(node, &lanes, cull, &mut enter) & ((1 << node.len) - 1);
                if entered != 0 {
                    let lane = entered.trailing_zeros() as usize;
                    entered &= entered - 1;
                    if entered == 0 {
                        current = node.slots[lane];
                        continue;
                    }
                    // Two or more children entered: nearest first (ties in
                    // lane order), or in lane order for a query that does
                    // not gain from it; all but the first pushed, farthest
                    // first. Two, the commonest, without the sort.
                    if entered & (entered - 1) == 0 {
                        let other = entered.trailing_zeros() as usize;
                        let (near, far) = if Q::NEAREST_FIRST && enter.0[other] < enter.0[lane] {
                            (other, lane)
                        } else {
                            (lane, other)
                        };
                        stack[top].write((node.slots[far], enter.0[far]));
                        top += 1;
                        current = node.slots[near];
                        continue;
                    }
                    let mut hit = [(node.slots[lane], enter.0[lane]); W];
                    let mut n = 1;
                    while entered != 0 {
                        let lane = entered.trailing_zeros() as usize;
                        entered &= entered - 1;
                        let e = enter.0[lane];
                        let mut at = n;
                        while Q::NEAREST_FIRST && at > 0 && hit[at - 1].1 > e {
                            hit[at] = hit[at - 1];
                            at -= 1;
                        }
                        hit[at] = (node.slots[lane], e);
                        n += 1;
                    }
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
                    break 'walk;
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
        counters.traversal_steps += steps;
        counters.leaves_visited += leaves;
        counters.node_visits += nodes;
        counters.box_tests += boxes;
    }
}

impl<const W: usize> Traversal for WideBvh<'_, W> {
    fn objects(&self) -> &[Primitive] {
        self.objects
    }

    fn traverse<Q: ObjectQuery>(&self, ray: &Ray, query: &mut Q, counters: &mut RayCounters) {
        // SAFETY: the path was resolved against the processor's features
        // (SSE2 is part of the x86-64 baseline).
        unsafe {
            match self.simd {
                #[cfg(target_arch = "x86_64")]
                Simd::Avx => self.traverse_avx(ray, query, counters),
                #[cfg(target_arch = "x86_64")]
                Simd::Sse2 => {
                    self.traverse_with::<std::arch::x86_64::__m128d, Q>(ray, query, counters)
                }
                _ => self.traverse_with::<f64, Q>(ray, query, counters),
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
        let leaf_sizes: Vec<u32> = self
            .nodes
            .iter()
            .flat_map(|n| n.slots[..n.len as usize].iter())
            .filter(|s| s.count > 0)
            .map(|s| s.count)
            .collect();
        let leaves = leaf_sizes.len();
        serde_json::json!({
            "width": W,
            "simd": self.simd.name(),
            "nodes": self.nodes.len(),
            "leaves": leaves,
            "mean_leaf_objects": self.order.len() as f64 / leaves.max(1) as f64,
            "max_leaf_objects": leaf_sizes.iter().max().copied().unwrap_or(0),
            "mean_children": lanes as f64 / self.nodes.len().max(1) as f64,
            "max_depth": self.depth,
            "objects": self.objects.len(),
            "bins": self.build.bins,
            "object_cost": self.build.object_cost,
            "bytes": std::mem::size_of_val(self.nodes.as_slice()) + std::mem::size_of_val(self.order.as_slice()),
        })
    }
}

/// Builds the wide BVH of `options` over `objects` (the SIMD path asked
/// for, or the scalar one where the processor lacks it; `stats` says which).
pub fn build<'s>(objects: &'s [Primitive], options: WideOptions) -> Box<dyn Accelerator + 's> {
    let simd = options.simd.resolve();
    let binary = SahBvh::new(objects, options.sah);
    match options.width {
        8 => Box::new(WideBvh::<8>::collapse(binary, simd)),
        _ => Box::new(WideBvh::<4>::collapse(binary, simd)),
    }
}
