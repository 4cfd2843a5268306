//! Shadow beams through the octree: the step the seed paper announces
//! after primary beams. A batch of shadow segments toward one point light
//! (a tile's, at one ray depth) is traced as beams with the light as the
//! apex and the segments' points as the samples. The points are scattered
//! and may surround the light, so the batch is split by the face of the
//! cube around the light that each point's direction passes through (as
//! Haines & Greenberg's light buffer divides directions, [`super::light_buffer`]);
//! each part is bounded by the rectangle of its points' tangents on that
//! face, and the octree is descended from the root, nearest the light first,
//! into the nodes whose boxes, seen from the light, meet the rectangle and
//! are no farther from it than the farthest unfinished point. Each object
//! of the leaves reached is tested once per beam, only on the segments
//! whose tangents lie in its footprint and whose points lie beyond its
//! box; a segment is finished at its first blocker (any hit, not
//! the closest). A part of fewer than [`MIN_SEGMENTS`] segments is handed
//! back to be answered ray by ray.
//!
//! Exactness (every answer brute force's `occluded` for the same segment):
//! an object `o` that the segment hits has the computed hit point `q`
//! strictly inside its padded reference box (the hierarchies' fact,
//! [`super::bvh`]); the point of `o`'s unpadded box nearest `q` lies in some
//! leaf, which stores `o` (the octree stores an object in every leaf its
//! box overlaps), and that leaf's box and all its ancestors', grown by the
//! same padding, hold `q`. The footprints and distances of boxes are the
//! light buffer's, with its argument: every box nearer the light than
//! [`NEAR_LIGHT`]` * S` is taken for every direction, and for every other
//! one `q`'s tangents differ from the segment's by far less than the
//! [`super::light_buffer::TANGENT_MARGIN`] footprints are widened by; a box
//! farther from the light than the segment's point (with a relative margin)
//! holds no point of it. So every node on the way to that leaf is entered
//! and `o` is tested (there or in an earlier leaf) on the segment with [`Primitive::intersect`], on the
//! segment's own ray, like every method. Culling only skips tests that
//! cannot hit; the order (nearest first) only makes blockers found sooner.
//!
//! Invariants: segments are numbered by their place in the batch; every
//! segment is either answered (blocked or not) or handed back, never both;
//! a segment is tested at most once per object.

use super::bvh::{reference_boxes, PADDING};
use super::light_buffer::{
    box_scale, distance_below, face_and_tangents, footprint_on, scale, NEAR_LIGHT, TANGENT_MARGIN,
};
use super::octree::{NodeId, Octree, OctreeOptions};
use crate::geometry::Primitive;
use crate::math::{Aabb, Ray, Vec3};
use crate::stats::RayCounters;

/// Fewer segments than this on one face of the cube are answered ray by ray.
pub const MIN_SEGMENTS: usize = 16;
/// The most segments of one beam: more are split into several beams (of at
/// least [`MIN_SEGMENTS`] each).
pub const BEAM_SEGMENTS: usize = 128;

/// The octree of the shadow beams, with the boxes they see.
pub struct ShadowBeams {
    tree: Octree,
    /// Every object's padded reference box.
    boxes: Vec<Aabb>,
    /// Every node's box grown by the reference boxes' padding.
    node_boxes: Vec<Aabb>,
    /// The largest coordinate magnitude of the boxes.
    box_scale: f64,
}

/// A segment of one part of a batch: its tangents on the part's face, how
/// far from the light a box may start and still hold a point of it, and
/// its place in the batch.
#[derive(Clone, Copy, Debug)]
struct Entry {
    tangents: [f64; 2],
    reach: f64,
    index: u32,
}

/// What a batch's beams did.
#[derive(Clone, Copy, Debug, Default)]
pub struct BeamTally {
    /// Parts traced as beams.
    pub beams: u64,
    /// Segments handed back to be answered ray by ray.
    pub handed_over: u64,
}

/// The working memory of a thread's shadow beams, kept from batch to batch
/// (and from tile to tile).
#[derive(Default)]
pub struct BeamScratch {
    parts: [Vec<Entry>; 6],
    stack: Vec<NodeId>,
    /// The beam each object was last tested in.
    tested_in: Vec<u32>,
    /// The current beam's number (from 1; 0 is no beam).
    beam: u32,
}

impl BeamScratch {
    /// Starts a beam over `objects` objects: none tested yet.
    fn start_beam(&mut self, objects: usize) {
        if self.tested_in.len() != objects || self.beam == u32::MAX {
            self.tested_in.clear();
            self.tested_in.resize(objects, 0);
            self.beam = 0;
        }
        self.beam += 1;
    }

    /// Whether `object` is yet untested in this beam; marks it tested.
    #[inline]
    fn first_test(&mut self, object: u32) -> bool {
        let stamp = &mut self.tested_in[object as usize];
        let first = *stamp != self.beam;
        *stamp = self.beam;
        first
    }
}

impl ShadowBeams {
    /// The shadow beams' octree over `objects` (the default octree rule).
    pub fn new(objects: &[Primitive]) -> ShadowBeams {
        // The exactness argument needs every object in every leaf its box
        // overlaps: no exact overlap.
        let options = OctreeOptions {
            exact_overlap: false,
            ..OctreeOptions::default()
        };
        let tree = Octree::build(objects, options);
        let boxes = reference_boxes(objects);
        let box_scale = box_scale(&boxes);
        let pad = PADDING * box_scale;
        let node_boxes = tree.nodes.iter().map(|n| n.bounds.expanded(pad)).collect();
        ShadowBeams {
            tree,
            boxes,
            node_boxes,
            box_scale,
        }
    }

    /// The structure report: the octree's, and the bytes of the boxes.
    pub fn structure(&self) -> serde_json::Value {
        let mut report = self.tree.report();
        report["box_bytes"] = serde_json::json!(
            std::mem::size_of_val(self.boxes.as_slice())
                + std::mem::size_of_val(self.node_boxes.as_slice())
        );
        report
    }

    /// Answers the batch `segments` (rays from points toward the light at
    /// `light`, each `t_max` the light's distance): sets `blocked[i]` for
    /// every segment found blocked (the others are left as they are, to be
    /// false) except those handed back, whose indices are pushed onto
    /// `handed`; adds each segment's intersection tests to `work[i]`.
    #[allow(clippy::too_many_arguments)]
    pub fn answer(
        &self,
        objects: &[Primitive],
        light: Vec3,
        segments: &[Ray],
        blocked: &mut [bool],
        work: &mut [u32],
        handed: &mut Vec<u32>,
        scratch: &mut BeamScratch,
        counters: &mut RayCounters,
    ) -> BeamTally {
        let mut tally = BeamTally::default();
        for part in &mut scratch.parts {
            part.clear();
        }
        for (index, segment) in segments.iter().enumerate() {
            let (face, tangents) = face_and_tangents(segment.origin - light);
            scratch.parts[face].push(Entry {
                tangents,
                reach: segment.t_max * (1.0 + 1e-9),
                index: index as u32,
            });
        }
        let near_everywhere = NEAR_LIGHT * scale(self.box_scale, light);
        for face in 0..6 {
            let mut part = std::mem::take(&mut scratch.parts[face]);
            if part.len() < MIN_SEGMENTS {
                handed.extend(part.iter().map(|e| e.index));
                tally.handed_over += part.len() as u64;
            } else {
                let mut beam = Beam {
                    beams: self,
                    objects,
                    light,
                    face,
                    near_everywhere,
                    segments,
                    blocked,
                    work,
                    counters,
                };
                tally.beams += beam.split(&mut part, scratch);
            }
            scratch.parts[face] = part;
        }
        tally
    }
}

/// One beam: a part of a batch on one face.
struct Beam<'a, 'b> {
    beams: &'a ShadowBeams,
    objects: &'a [Primitive],
    light: Vec3,
    face: usize,
    near_everywhere: f64,
    segments: &'b [Ray],
    blocked: &'b mut [bool],
    work: &'b mut [u32],
    counters: &'b mut RayCounters,
}

impl Beam<'_, '_> {
    /// The distance from the light of `b` (rounded down) and its
    /// footprint on the beam's face: `None` for a box near the light (every
    /// direction); nothing when the box is not seen on the face.
    fn footprint(&self, b: &Aabb) -> Option<(f64, Option<[[f64; 2]; 2]>)> {
        let near = f64::from(distance_below(b, self.light));
        if near < self.near_everywhere {
            return Some((near, None));
        }
        footprint_on(b, self.light, self.face).map(|f| (near, Some(f)))
    }

    /// Traces `entries` as beams of at most [`BEAM_SEGMENTS`] segments:
    /// split in halves across the longer side of their tangents' rectangle
    /// until they fit; returns how many beams.
    fn split(&mut self, entries: &mut [Entry], scratch: &mut BeamScratch) -> u64 {
        if entries.len() <= BEAM_SEGMENTS {
            self.trace(entries, scratch);
            return 1;
        }
        let (rect, _) = bounds(entries.iter());
        let axis = usize::from(rect[1][1] - rect[1][0] > rect[0][1] - rect[0][0]);
        let middle = entries.len() / 2;
        entries.select_nth_unstable_by(middle, |a, b| {
            a.tangents[axis]
                .total_cmp(&b.tangents[axis])
                .then(a.index.cmp(&b.index))
        });
        let (low, high) = entries.split_at_mut(middle);
        self.split(low, scratch) + self.split(high, scratch)
    }

    /// Traces one beam of `entries` (sorted here by first tangent):
    /// descends the octree nearest the light first into the nodes that see
    /// some of the beam's rectangle of tangents no farther than its
    /// farthest point, and tests each object of the leaves reached once.
    fn trace(&mut self, entries: &mut [Entry], scratch: &mut BeamScratch) {
        entries.sort_unstable_by(|a, b| {
            a.tangents[0]
                .total_cmp(&b.tangents[0])
                .then(a.index.cmp(&b.index))
        });
        let (rect, farthest_reach) = bounds(entries.iter());
        let tree = &self.beams.tree;
        scratch.start_beam(self.objects.len());
        let mut stack = std::mem::take(&mut scratch.stack);
        stack.clear();
        stack.push(0);
        let mut open = entries.len();
        while let Some(id) = stack.pop() {
            let node = tree.node(id);
            if node.is_leaf() {
                self.counters.leaves_visited += 1;
                for &object in tree.objects(id) {
                    if scratch.first_test(object) {
                        open -= self.test_object(object, entries, &rect);
                    }
                }
                if open == 0 {
                    break;
                }
                continue;
            }
            let (l, c) = (self.light, node.centre);
            let nearest =
                usize::from(l.x > c.x) | usize::from(l.y > c.y) << 1 | usize::from(l.z > c.z) << 2;
            for k in (0..8).rev() {
                let child = node.child(nearest ^ k);
                let child_node = tree.node(child);
                if child_node.is_leaf() && child_node.object_count == 0 {
                    continue;
                }
                self.counters.traversal_steps += 1;
                let b = &self.beams.node_boxes[child as usize];
                match self.footprint(b) {
                    Some((near, f))
                        if near <= farthest_reach && f.is_none_or(|f| meets(&f, &rect)) =>
                    {
                        stack.push(child)
                    }
                    _ => {}
                }
            }
        }
        scratch.stack = stack;
    }

    /// Tests `object` on the unfinished segments of `entries` (sorted by
    /// first tangent, within `rect`) in its footprint and beyond its box;
    /// returns how many it blocks.
    fn test_object(&mut self, object: u32, entries: &[Entry], rect: &[[f64; 2]; 2]) -> usize {
        let Some((near, own)) = self.footprint(&self.beams.boxes[object as usize]) else {
            return 0;
        };
        let first = match own {
            Some(f) if !meets(&f, rect) => return 0,
            Some(f) => entries.partition_point(|e| e.tangents[0] < f[0][0] - TANGENT_MARGIN),
            None => 0,
        };
        let mut found = 0;
        for e in &entries[first..] {
            if own.is_some_and(|f| e.tangents[0] > f[0][1] + TANGENT_MARGIN) {
                break;
            }
            let i = e.index as usize;
            if self.blocked[i]
                || e.reach < near
                || own.is_some_and(|f| !footprint_holds(&f, e.tangents))
            {
                continue;
            }
            self.counters.intersection_tests += 1;
            self.work[i] += 1;
            if self.objects[object as usize]
                .intersect(&self.segments[i])
                .is_some()
            {
                self.blocked[i] = true;
                found += 1;
            }
        }
        found
    }
}

/// The rectangle of the tangents of `entries`, and the greatest of their
/// reaches.
fn bounds<'e>(entries: impl Iterator<Item = &'e Entry>) -> ([[f64; 2]; 2], f64) {
    let mut rect = [[f64::INFINITY, f64::NEG_INFINITY]; 2];
    let mut farthest = 0.0_f64;
    for e in entries {
        for (r, t) in rect.iter_mut().zip(e.tangents) {
            *r = [r[0].min(t), r[1].max(t)];
        }
        farthest = farthest.max(e.reach);
    }
    (rect, farthest)
}

/// Whether the footprint `f`, widened by the margin, meets the rectangle
/// `rect` of tangents.
fn meets(f: &[[f64; 2]; 2], rect: &[[f64; 2]; 2]) -> bool {
    (0..2).all(|k| f[k][0] - TANGENT_MARGIN <= rect[k][1] && rect[k][0] <= f[k][1] + TANGENT_MARGIN)
}

/// Whether the tangent ranges `footprint`, widened by the margin, hold the
/// tangents `t`.
#[inline]
fn footprint_holds(footprint: &[[f64; 2]; 2], t: [f64; 2]) -> bool {
    (0..2).all(|k| {
        footprint[k][0] - TANGENT_MARGIN <= t[k] && t[k] <= footprint[k][1] + TANGENT_MARGIN
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::{Accelerator, BruteForce};
    use crate::random::SplitMix64;
    use crate::scene::generate::random_scene;

    /// Points whose directions from the light lie on the edges and corners
    /// of the cube around it (ties between faces, broken to the lower axis)
    /// and on its faces' axes, several along each direction (equal
    /// tangents, different reaches), and at random: every answer is brute
    /// force's, and the parts too small for a beam are handed back.
    #[test]
    fn ties_between_faces_and_equal_tangents_answer_as_brute_force() {
        let mut rng = SplitMix64(3);
        let mut directions = Vec::new();
        for a in [-1.0, 0.0, 1.0] {
            for b in [-1.0, 0.0, 1.0] {
                for c in [-1.0, 0.0, 1.0] {
                    if (a, b, c) != (0.0, 0.0, 0.0) {
                        directions.push(Vec3::new(a, b, c));
                    }
                }
            }
        }
        directions.extend((0..40).map(|_| rng.in_cube(1.0)));
        for seed in [1, 2, 3] {
            let scene = random_scene(seed, 80);
            let (brute, beams) = (
                BruteForce::new(&scene.objects),
                ShadowBeams::new(&scene.objects),
            );
            let size = scene.bounds.diagonal();
            let mut counters = RayCounters::default();
            let mut answered = 0;
            for light in [
                scene.bounds.centre(),
                scene.bounds.min,
                scene.bounds.centre() + Vec3::new(0.0, 0.0, 3.0 * size),
            ] {
                let segments: Vec<Ray> = directions
                    .iter()
                    .flat_map(|&d| (1..=6).map(move |k| light + d * (size * k as f64 / 6.0)))
                    .map(|p| {
                        let to = light - p;
                        Ray::new(p, to / to.length(), scene.ray_offset(), to.length())
                    })
                    .collect();
                let mut blocked = vec![false; segments.len()];
                let mut work = vec![0; segments.len()];
                let mut handed = Vec::new();
                let mut scratch = BeamScratch::default();
                let tally = beams.answer(
                    &scene.objects,
                    light,
                    &segments,
                    &mut blocked,
                    &mut work,
                    &mut handed,
                    &mut scratch,
                    &mut counters,
                );
                assert!(tally.beams > 0);
                assert_eq!(tally.handed_over as usize, handed.len());
                for (i, segment) in segments.iter().enumerate() {
                    let expected = brute.occluded(segment, &mut counters);
                    if handed.contains(&(i as u32)) {
                        assert!(!blocked[i], "a handed-back segment is left unanswered");
                        continue;
                    }
                    assert_eq!(
                        blocked[i], expected,
                        "seed {seed}, light {light:?}, segment {i}"
                    );
                    answered += usize::from(expected);
                }
            }
            assert!(answered > 0, "seed {seed}: some blocked");
        }
    }
}
