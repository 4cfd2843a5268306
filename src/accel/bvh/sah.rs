//! A binary hierarchy built top-down by the binned surface area heuristic of
//! Wald, "On fast construction of SAH-based bounding volume hierarchies",
//! IEEE Symposium on Interactive Ray Tracing 2007, with the cost model of
//! MacDonald & Booth (1990).
//!
//! Build: a node's objects are binned by the centres of their reference
//! boxes into equal intervals of the centres' extent on each axis; the
//! boundary between bins with the lowest cost `2 * BOX_TEST_COST +
//! c * (area(L) * |L| + area(R) * |R|) / area(node)` splits the node,
//! unless keeping it as a leaf (`c * |objects|`) is no dearer: leaf sizes
//! come from the cost model, whose object test cost `c`
//! ([`SahOptions::object_cost`], in box tests) is `OBJECT_TEST_COST` unless
//! a caller asks otherwise (the wide BVH, whose box tests are cheaper).
//! From depth [`DEPTH_LIMIT`] on, a split divides the objects at their
//! median instead, so the depth never exceeds `DEPTH_LIMIT + 32`. Large
//! nodes build their two subtrees in parallel (`rayon::join`).
//!
//! Layout: nodes in depth-first preorder; an interior node's first child
//! follows it and its second is `offset` nodes after it; a leaf's objects are
//! `order[offset..offset + count]`. Traversal goes front to back: both child
//! boxes are tested, the nearer entered and the farther kept on a stack with
//! its entry distance, which is dropped when it lies beyond the best hit.
//! The ray–box test is the shared sign-selected slab test (`BoxTest`), free
//! of NaN for axis-parallel rays.
//!
//! Invariants: `count == 0` exactly for interior nodes; every node's box is
//! the union of its children's (leaves: of their objects' reference boxes);
//! the depth is below [`STACK_SIZE`], the traversal stack's capacity.

use super::{
    any_hit, closest_hit, reference_boxes, validate, BoxTest, BvhReport, Contents, Hierarchy,
    ObjectQuery, Traversal, BOX_TEST_COST, OBJECT_TEST_COST,
};
use crate::accel::{Accelerator, Hit};
use crate::geometry::Primitive;
use crate::math::{Aabb, Ray, Vec3};
use crate::stats::RayCounters;

/// Fewest and most bins per axis; requests outside are clamped.
const MIN_BINS: u32 = 2;
const MAX_BINS: u32 = 32;

/// Depth from which splits fall back to the median.
const DEPTH_LIMIT: usize = 48;
/// Capacity of the traversal stack: above `DEPTH_LIMIT` plus the 32 median
/// levels that at most `u32::MAX` objects need.
const STACK_SIZE: usize = 96;
/// Nodes with at least this many objects build their subtrees in parallel.
const PARALLEL_MIN_OBJECTS: usize = 4096;

/// A node of the flattened hierarchy.
#[derive(Clone, Copy, Debug)]
pub(super) struct SahNode {
    pub(super) bounds: Aabb,
    /// Leaf: first object in `order`. Interior: distance to the second child.
    pub(super) offset: u32,
    /// Leaf: number of objects (at least one). Interior: zero.
    pub(super) count: u32,
}

/// The binned-SAH build's options.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SahOptions {
    /// Bins per axis (clamped to `MIN_BINS..=MAX_BINS`; default 16).
    pub bins: u32,
    /// The cost of an object test in the cost model, in box tests (at least
    /// 1; default `OBJECT_TEST_COST`, 1): the dearer, the smaller the leaves.
    pub object_cost: u32,
}

impl Default for SahOptions {
    fn default() -> SahOptions {
        SahOptions {
            bins: 16,
            object_cost: OBJECT_TEST_COST as u32,
        }
    }
}

/// A binned-SAH hierarchy over a scene's objects.
pub struct SahBvh<'s> {
    objects: &'s [Primitive],
    nodes: Vec<SahNode>,
    /// The objects in leaf order.
    order: Vec<u32>,
    options: SahOptions,
}

/// An object as the builder moves it around.
#[derive(Clone, Copy, Debug)]
struct Reference {
    bounds: Aabb,
    centre: Vec3,
    object: u32,
}

impl<'s> SahBvh<'s> {
    /// Builds the hierarchy by `options` (bins clamped to
    /// `MIN_BINS..=MAX_BINS`, the object cost to at least 1).
    pub fn new(objects: &'s [Primitive], options: SahOptions) -> SahBvh<'s> {
        SahBvh::with_depth_limit(objects, options, DEPTH_LIMIT)
    }

    /// [`SahBvh::new`] with median splits from `depth_limit` on.
    fn with_depth_limit(
        objects: &'s [Primitive],
        options: SahOptions,
        depth_limit: usize,
    ) -> SahBvh<'s> {
        let options = SahOptions {
            bins: options.bins.clamp(MIN_BINS, MAX_BINS),
            object_cost: options.object_cost.max(1),
        };
        let settings = Settings {
            bins: options.bins as usize,
            object_cost: options.object_cost as f64,
            depth_limit: depth_limit.min(DEPTH_LIMIT),
        };
        let mut refs: Vec<Reference> = reference_boxes(objects)
            .into_iter()
            .enumerate()
            .map(|(i, bounds)| Reference {
                bounds,
                centre: bounds.centre(),
                object: i as u32,
            })
            .collect();
        let mut nodes = Vec::with_capacity(most_nodes(refs.len()));
        if !refs.is_empty() {
            build(&mut refs, 0, 0, &settings, &mut nodes);
        }
        nodes.shrink_to_fit();
        SahBvh {
            objects,
            nodes,
            order: refs.iter().map(|r| r.object).collect(),
            options,
        }
    }

    /// The structure report, with every broken invariant listed.
    pub fn validate(&self) -> BvhReport {
        let mut report = validate(self, &reference_boxes(self.objects));
        if report.max_depth >= STACK_SIZE {
            report.errors.push(format!(
                "depth {} exceeds the traversal stack of {STACK_SIZE}",
                report.max_depth
            ));
        }
        report
    }

    /// The objects, the nodes in preorder and the objects in leaf order, for
    /// the wide hierarchy collapsed from this one.
    pub(super) fn into_parts(self) -> (&'s [Primitive], Vec<SahNode>, Vec<u32>, SahOptions) {
        (self.objects, self.nodes, self.order, self.options)
    }

    /// The two children of interior node `index`.
    #[inline]
    fn children(&self, index: usize) -> (usize, usize) {
        (index + 1, index + self.nodes[index].offset as usize)
    }
}

/// What the builder is told.
#[derive(Clone, Copy, Debug)]
struct Settings {
    bins: usize,
    /// [`SahOptions::object_cost`].
    object_cost: f64,
    /// Depth from which splits fall back to the median; at most [`DEPTH_LIMIT`].
    depth_limit: usize,
}

/// The most nodes of a binary tree over `refs` references, each leaf
/// holding at least one: room reserved so that a build never grows its
/// node vectors (the whole tree's is shrunk to fit once, at the end).
fn most_nodes(refs: usize) -> usize {
    (2 * refs).saturating_sub(1)
}

/// Builds the subtree over `refs`, whose first element is `order[first]`,
/// appending its nodes in preorder to `out`.
fn build(
    refs: &mut [Reference],
    first: usize,
    depth: usize,
    settings: &Settings,
    out: &mut Vec<SahNode>,
) {
    // The centres' box only places the bins, so the sign of a zero in it
    // changes nothing; the node's box is kept exactly.
    let (bounds, centres) = refs.iter().fold((Aabb::EMPTY, Aabb::EMPTY), |(b, c), r| {
        let centre = Aabb {
            min: r.centre,
            max: r.centre,
        };
        (b.union(&r.bounds), finite_union(&c, &centre))
    });
    let index = out.len();
    let leaf = SahNode {
        bounds,
        offset: first as u32,
        count: refs.len() as u32,
    };
    let Some(left_count) = partition(refs, &bounds, &centres, depth, settings) else {
        out.push(leaf);
        return;
    };
    out.push(SahNode {
        bounds,
        offset: 0,
        count: 0,
    });
    let parallel = refs.len() >= PARALLEL_MIN_OBJECTS;
    let (left, right) = refs.split_at_mut(left_count);
    let right_first = first + left_count;
    if parallel {
        let ((), right_nodes) = rayon::join(
            || build(left, first, depth + 1, settings, out),
            || {
                let mut nodes = Vec::with_capacity(most_nodes(right.len()));
                build(right, right_first, depth + 1, settings, &mut nodes);
                nodes
            },
        );
        out[index].offset = (out.len() - index) as u32;
        out.extend(right_nodes);
    } else {
        build(left, first, depth + 1, settings, out);
        out[index].offset = (out.len() - index) as u32;
        build(right, right_first, depth + 1, settings, out);
    }
}

/// Splits `refs` in place into two non-empty runs and returns the length of
/// the first, or `None` when the cost model prefers a leaf.
fn partition(
    refs: &mut [Reference],
    bounds: &Aabb,
    centres: &Aabb,
    depth: usize,
    settings: &Settings,
) -> Option<usize> {
    if refs.len() < 2 {
        return None;
    }
    let split = best_split(refs, centres, settings.bins)?;
    let object_cost = settings.object_cost;
    let cost = 2.0 * BOX_TEST_COST + object_cost * split.weighted_area / bounds.area();
    // A NaN cost (a box of zero area) keeps the leaf too.
    if cost.is_nan() || cost >= object_cost * refs.len() as f64 {
        return None;
    }
    if depth >= settings.depth_limit {
        let axis = centres.extent().dominant_axis();
        let mid = refs.len() / 2;
        refs.select_nth_unstable_by(mid, |a, b| a.centre[axis].total_cmp(&b.centre[axis]));
        return Some(mid);
    }
    // Two-pointer partition by the same bin function that counted the bins.
    let (mut i, mut j) = (0, refs.len());
    while i < j {
        if split.binning.bin(&refs[i]) < split.boundary {
            i += 1;
        } else {
            j -= 1;
            refs.swap(i, j);
        }
    }
    Some(i)
}

/// Equal intervals of the centres' extent along one axis.
#[derive(Clone, Copy, Debug)]
struct Binning {
    axis: usize,
    min: f64,
    scale: f64,
    bins: usize,
}

impl Binning {
    /// `None` when the centres do not spread along `axis`.
    fn new(centres: &Aabb, axis: usize, bins: usize) -> Option<Binning> {
        let extent = centres.max[axis] - centres.min[axis];
        (extent > 0.0 && extent.is_finite()).then(|| Binning {
            axis,
            min: centres.min[axis],
            scale: bins as f64 / extent,
            bins,
        })
    }

    #[inline]
    fn bin(&self, r: &Reference) -> usize {
        // `as` saturates and truncates towards zero, so rounding below the
        // minimum lands in bin 0 (through `i64`, whose conversion is
        // cheaper than `usize`'s).
        let bin = ((r.centre[self.axis] - self.min) * self.scale) as i64;
        bin.clamp(0, self.bins as i64 - 1) as usize
    }
}

/// [`Aabb::union`] of boxes without NaN by plain comparisons (one
/// instruction each, where `f64::min` also handles NaN): the same box but
/// perhaps for the sign of a zero, which no area or comparison of the
/// sweep tells apart.
#[inline]
fn finite_union(a: &Aabb, b: &Aabb) -> Aabb {
    let lower = |x: f64, y: f64| if y < x { y } else { x };
    let upper = |x: f64, y: f64| if y > x { y } else { x };
    Aabb {
        min: Vec3::new(
            lower(a.min.x, b.min.x),
            lower(a.min.y, b.min.y),
            lower(a.min.z, b.min.z),
        ),
        max: Vec3::new(
            upper(a.max.x, b.max.x),
            upper(a.max.y, b.max.y),
            upper(a.max.z, b.max.z),
        ),
    }
}

/// The best bin boundary: bins below `boundary` go to the first child.
struct Split {
    binning: Binning,
    boundary: usize,
    /// `area(L) * |L| + area(R) * |R|`.
    weighted_area: f64,
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: Aabb,
    count: usize,
}

/// Wald's binned sweep over the three axes, the references binned on all
/// three in one pass over them. Only boundaries just above an occupied bin
/// are weighed: every boundary up to the next occupied bin splits the same
/// way at the same cost (a union with an empty bin changes no bit), and the
/// first of equal costs is the one kept. Kept out of line so that the bins
/// do not sit in every frame of the recursive build.
#[inline(never)]
fn best_split(refs: &[Reference], centres: &Aabb, bins: usize) -> Option<Split> {
    let binnings: [Option<Binning>; 3] =
        std::array::from_fn(|axis| Binning::new(centres, axis, bins));
    let empty = Bin {
        bounds: Aabb::EMPTY,
        count: 0,
    };
    let mut all_counts = [[empty; MAX_BINS as usize]; 3];
    // Bit `k`: bin `k` holds a reference.
    let mut all_occupied = [0u32; 3];
    for r in refs {
        for ((binning, counts), occupied) in
            binnings.iter().zip(&mut all_counts).zip(&mut all_occupied)
        {
            if let Some(binning) = binning {
                let k = binning.bin(r);
                let bin = &mut counts[k];
                bin.bounds = finite_union(&bin.bounds, &r.bounds);
                bin.count += 1;
                *occupied |= 1 << k;
            }
        }
    }
    let mut best: Option<Split> = None;
    for ((binning, counts), occupied) in binnings.into_iter().zip(&all_counts).zip(all_occupied) {
        let Some(binning) = binning else {
            continue;
        };
        // right[k], for an occupied bin k: area times count of bins k.. together.
        let mut right = [0.0; MAX_BINS as usize];
        let (mut union, mut count) = (Aabb::EMPTY, 0);
        let mut rest = occupied;
        while rest != 0 {
            let k = (u32::BITS - 1 - rest.leading_zeros()) as usize;
            rest &= !(1 << k);
            union = union.union(&counts[k].bounds);
            count += counts[k].count;
            right[k] = union.area() * count as f64;
        }
        // The boundary above occupied bin k, with the next occupied bin
        // the first on its right.
        let (mut union, mut count) = (Aabb::EMPTY, 0);
        let mut rest = occupied;
        while rest != 0 {
            let k = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            union = union.union(&counts[k].bounds);
            count += counts[k].count;
            if rest == 0 {
                break;
            }
            let weighted_area = union.area() * count as f64 + right[rest.trailing_zeros() as usize];
            if best
                .as_ref()
                .is_none_or(|b| weighted_area < b.weighted_area)
            {
                best = Some(Split {
                    binning,
                    boundary: k + 1,
                    weighted_area,
                });
            }
        }
    }
    best
}

impl Hierarchy for SahBvh<'_> {
    type Node = usize;

    fn root(&self) -> Option<(Aabb, usize)> {
        self.nodes.first().map(|n| (n.bounds, 0))
    }

    fn contents(&self, index: usize) -> Contents<usize> {
        let node = self.nodes[index];
        if node.count > 0 {
            let first = node.offset as usize;
            Contents::Leaf(self.order[first..first + node.count as usize].to_vec())
        } else {
            let (l, r) = self.children(index);
            Contents::Interior(vec![(self.nodes[l].bounds, l), (self.nodes[r].bounds, r)])
        }
    }

    fn bytes(&self) -> usize {
        std::mem::size_of_val(self.nodes.as_slice()) + std::mem::size_of_val(self.order.as_slice())
    }
}

impl Traversal for SahBvh<'_> {
    fn objects(&self) -> &[Primitive] {
        self.objects
    }

    fn traverse<Q: ObjectQuery>(&self, ray: &Ray, query: &mut Q, counters: &mut RayCounters) {
        let Some(root) = self.nodes.first() else {
            return;
        };
        let test = BoxTest::new(ray);
        let mut cull = ray.t_max;
        counters.box_tests += 1;
        if test.entry(&root.bounds, cull).is_none() {
            return;
        }
        // Farther children still to visit, with their entry distances: at
        // most one per level. Left uninitialised (a fresh array would be
        // cleared for every ray); only `stack[..top]` is ever read.
        let mut stack = [const { std::mem::MaybeUninit::<(usize, f64)>::uninit() }; STACK_SIZE];
        let mut top = 0;
        let mut current = 0;
        loop {
            let node = &self.nodes[current];
            counters.node_visits += 1;
            counters.traversal_steps += 1;
            if node.count > 0 {
                counters.leaves_visited += 1;
                let first = node.offset as usize;
                let objects = &self.order[first..first + node.count as usize];
                if query.test_each(objects, &mut cull, counters).is_break() {
                    return;
                }
            } else {
                let (l, r) = self.children(current);
                counters.box_tests += 2;
                let near_l = test.entry(&self.nodes[l].bounds, cull);
                let near_r = test.entry(&self.nodes[r].bounds, cull);
                match (near_l, near_r) {
                    (Some(el), Some(er)) => {
                        let (near, far, far_entry) = if er < el { (r, l, el) } else { (l, r, er) };
                        stack[top].write((far, far_entry));
                        top += 1;
                        current = near;
                        continue;
                    }
                    (Some(_), None) => {
                        current = l;
                        continue;
                    }
                    (None, Some(_)) => {
                        current = r;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Resume at the nearest pending child not culled since it was pushed.
            loop {
                if top == 0 {
                    return;
                }
                top -= 1;
                // SAFETY: slot `top` (below the old `top`) was written by the
                // push that raised `top` past it; pushes write before
                // raising `top`.
                let (index, entry) = unsafe { stack[top].assume_init() };
                if entry <= cull {
                    current = index;
                    break;
                }
            }
        }
    }
}

impl Accelerator for SahBvh<'_> {
    fn intersect(&self, ray: &Ray, counters: &mut RayCounters) -> Option<Hit> {
        closest_hit(self, ray, counters)
    }

    fn occluder(&self, ray: &Ray, counters: &mut RayCounters) -> Option<u32> {
        any_hit(self, ray, counters)
    }

    fn structure(&self) -> serde_json::Value {
        let mut report = self.validate().to_json();
        if let Some(map) = report.as_object_mut() {
            map.insert("bins".into(), self.options.bins.into());
            map.insert("object_cost".into(), self.options.object_cost.into());
        }
        report
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{random_scene, spd_scene};
    use super::*;

    #[test]
    fn hierarchies_of_generated_scenes_are_valid() {
        for (seed, n) in [(1, 0), (2, 1), (3, 2), (4, 3), (5, 17), (6, 300)] {
            let scene = random_scene(seed, n);
            for (bins, object_cost) in [(0, 1), (2, 0), (12, 4), (32, 1), (1000, 64)] {
                let options = SahOptions { bins, object_cost };
                let report = SahBvh::new(&scene.objects, options).validate();
                assert!(report.is_valid(), "{n} objects, {options:?}:\n{report}");
                assert_eq!(report.objects, n);
            }
        }
    }

    #[test]
    fn hierarchies_of_spd_scenes_are_valid_and_cheaper_than_a_flat_list() {
        for name in ["balls-4", "gears-4", "teapot-6", "tetra-6"] {
            let scene = spd_scene(name);
            let report = SahBvh::new(&scene.objects, SahOptions::default()).validate();
            assert!(report.is_valid(), "{name}:\n{report}");
            assert!(report.max_depth < DEPTH_LIMIT, "{name}: {report}");
            assert!(
                report.sah_cost < 0.1 * scene.objects.len() as f64,
                "{name}: {report}"
            );
        }
    }

    #[test]
    fn median_splits_below_the_depth_limit_keep_the_tree_valid_and_shallow() {
        let scene = random_scene(8, 500);
        for limit in [0, 1, 3] {
            let report =
                SahBvh::with_depth_limit(&scene.objects, SahOptions::default(), limit).validate();
            assert!(report.is_valid(), "depth limit {limit}:\n{report}");
            // Median splits halve: at most ceil(log2(500)) = 9 levels below the limit.
            assert!(
                report.max_depth <= limit + 9,
                "depth limit {limit}: {report}"
            );
        }
    }

    /// Every boundary of every axis weighed, empty bins included: the sweep
    /// `best_split` shortens.
    fn best_split_weighing_every_boundary(
        refs: &[Reference],
        centres: &Aabb,
        bins: usize,
    ) -> Option<(usize, usize, f64)> {
        let mut best: Option<(usize, usize, f64)> = None;
        for axis in 0..3 {
            let Some(binning) = Binning::new(centres, axis, bins) else {
                continue;
            };
            let mut counts = vec![(Aabb::EMPTY, 0); bins];
            for r in refs {
                let bin = &mut counts[binning.bin(r)];
                *bin = (bin.0.union(&r.bounds), bin.1 + 1);
            }
            for boundary in 1..bins {
                let side = |range: std::ops::Range<usize>| {
                    counts[range]
                        .iter()
                        .fold((Aabb::EMPTY, 0), |(u, n), (b, c)| (u.union(b), n + c))
                };
                let (left, right) = (side(0..boundary), side(boundary..bins));
                if left.1 == 0 || right.1 == 0 {
                    continue;
                }
                let cost = left.0.area() * left.1 as f64 + right.0.area() * right.1 as f64;
                if best.is_none_or(|b| cost < b.2) {
                    best = Some((axis, boundary, cost));
                }
            }
        }
        best
    }

    #[test]
    fn the_sweep_over_occupied_bins_finds_the_full_sweeps_split() {
        let mut rng = crate::random::SplitMix64(11);
        for n in [2, 3, 5, 9, 40, 400] {
            for round in 0..50 {
                // Clustered centres leave most bins empty; some repeat.
                let refs: Vec<Reference> = (0..n)
                    .map(|i| {
                        let cluster = (i % 3) as f64 * if round % 2 == 0 { 1.0 } else { 100.0 };
                        let centre = Vec3::new(
                            cluster + rng.unit(),
                            (rng.unit() * 4.0).floor(),
                            rng.unit() * rng.unit(),
                        );
                        let half = Vec3::new(rng.unit(), 0.5, rng.unit() * 3.0);
                        Reference {
                            bounds: Aabb::new(centre - half, centre + half),
                            centre,
                            object: i as u32,
                        }
                    })
                    .collect();
                let centres = refs
                    .iter()
                    .fold(Aabb::EMPTY, |c, r| c.union(&Aabb::new(r.centre, r.centre)));
                for bins in [2, 5, 16, 32] {
                    let got = best_split(&refs, &centres, bins)
                        .map(|s| (s.binning.axis, s.boundary, s.weighted_area));
                    let expected = best_split_weighing_every_boundary(&refs, &centres, bins);
                    assert_eq!(
                        got.map(|g| (g.0, g.1, g.2.to_bits())),
                        expected.map(|e| (e.0, e.1, e.2.to_bits())),
                        "{n} references, {bins} bins, round {round}"
                    );
                }
            }
        }
    }

    #[test]
    fn validate_reports_a_loose_leaf() {
        let scene = random_scene(9, 40);
        let mut bvh = SahBvh::new(&scene.objects, SahOptions::default());
        assert!(bvh.validate().is_valid());
        let last = bvh.nodes.len() - 1;
        bvh.nodes[last].bounds = bvh.nodes[last].bounds.expanded(1.0);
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
    }
}
