//! Trace counters, kept per thread and merged once per tile (pbrt's habit):
//! plain integers in structs passed by `&mut`, added with `AddAssign` after a
//! parallel fold, so traversal never touches an atomic or a global.

use serde::{Deserialize, Serialize};
use std::ops::AddAssign;

/// What the rays of one kind cost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RayCounters {
    /// Rays traced.
    pub rays: u64,
    /// Ray–object intersection tests.
    pub intersection_tests: u64,
    /// Steps of a traversal: cells, nodes or leaves entered.
    pub traversal_steps: u64,
    /// Leaves (octree) or cells (grid) visited.
    pub leaves_visited: u64,
    /// Of those, leaves that held no object.
    pub empty_leaves_visited: u64,
    /// Neighbour look-ups (octree ray-by-ray methods).
    pub neighbour_lookups: u64,
    /// Tree levels climbed by Samet's neighbour finder.
    pub levels_climbed: u64,
    /// Hierarchy nodes visited (BVH).
    pub node_visits: u64,
    /// Ray–box slab tests (BVH).
    pub box_tests: u64,
}

impl RayCounters {
    /// The work these counters count for a cost picture: intersection tests
    /// plus traversal steps.
    pub fn work(&self) -> u64 {
        self.intersection_tests + self.traversal_steps
    }

    /// The work counted since `before` (an earlier copy), capped to `u32`.
    pub fn work_since(&self, before: &RayCounters) -> u32 {
        (self.work() - before.work()).min(u32::MAX as u64) as u32
    }
}

impl AddAssign for RayCounters {
    fn add_assign(&mut self, o: RayCounters) {
        self.rays += o.rays;
        self.intersection_tests += o.intersection_tests;
        self.traversal_steps += o.traversal_steps;
        self.leaves_visited += o.leaves_visited;
        self.empty_leaves_visited += o.empty_leaves_visited;
        self.neighbour_lookups += o.neighbour_lookups;
        self.levels_climbed += o.levels_climbed;
        self.node_visits += o.node_visits;
        self.box_tests += o.box_tests;
    }
}

/// What the beam tracer did (`docs/design/beam-tracer.md`, "What is counted").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct BeamCounters {
    /// Beams created: initial beams and every beam entering a cell.
    pub beams_created: u64,
    /// Beams split by smaller neighbours across a face (one per extra piece).
    pub splits: u64,
    /// Beam cells entered by beams (the octree's leaves when the cells are
    /// its leaves).
    pub leaves_visited: u64,
    /// Samples found by scan-line enumeration of beams that carried all
    /// their samples implicitly.
    pub samples_enumerated: u64,
    /// Sample tests skipped because another visit to the same cell had
    /// already tested that sample against its objects (a sample near a
    /// shared edge rides in two beams).
    pub samples_tested_again: u64,
    /// Rays handed to individual ray-by-ray tracing below the threshold.
    pub rays_handed_off: u64,
    /// Neighbour look-ups made by beams.
    pub neighbour_lookups: u64,
    /// Time spent enumerating samples, in nanoseconds.
    pub enumeration_nanos: u64,
    /// Time spent on ray–object tests in occupied leaves, in nanoseconds.
    pub intersection_nanos: u64,
    /// Time spent tracing handed-off rays, in nanoseconds.
    pub handoff_nanos: u64,
    /// Time spent in the beam tracer in all, in nanoseconds (summed over
    /// threads, like the phases).
    pub total_nanos: u64,
}

impl BeamCounters {
    /// Shares of the beam tracer's time: enumeration, intersection, hand-off
    /// and the rest (beam traversal: clipping and neighbour finding); zeros
    /// when phases were not timed.
    pub fn phase_shares(&self) -> [(&'static str, f64); 4] {
        let total = self.total_nanos.max(1) as f64;
        let share = |n: u64| {
            if self.total_nanos == 0 {
                0.0
            } else {
                n as f64 / total
            }
        };
        let rest = self
            .total_nanos
            .saturating_sub(self.enumeration_nanos + self.intersection_nanos + self.handoff_nanos);
        [
            ("enumeration", share(self.enumeration_nanos)),
            ("intersection", share(self.intersection_nanos)),
            ("handoff", share(self.handoff_nanos)),
            ("beam_traversal", share(rest)),
        ]
    }
}

impl AddAssign for BeamCounters {
    fn add_assign(&mut self, o: BeamCounters) {
        self.beams_created += o.beams_created;
        self.splits += o.splits;
        self.leaves_visited += o.leaves_visited;
        self.samples_enumerated += o.samples_enumerated;
        self.samples_tested_again += o.samples_tested_again;
        self.rays_handed_off += o.rays_handed_off;
        self.neighbour_lookups += o.neighbour_lookups;
        self.enumeration_nanos += o.enumeration_nanos;
        self.intersection_nanos += o.intersection_nanos;
        self.handoff_nanos += o.handoff_nanos;
        self.total_nanos += o.total_nanos;
    }
}

/// The kinds of rays a Whitted ray tracer shoots.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RayKind {
    Primary,
    Shadow,
    Reflected,
    Refracted,
}

/// All counters of a render.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TraceStats {
    pub primary: RayCounters,
    pub shadow: RayCounters,
    pub reflected: RayCounters,
    pub refracted: RayCounters,
    /// Primary samples whose first hit is an object.
    pub primary_hits: u64,
    /// Shadow rays that found a blocker.
    pub shadow_blocked: u64,
    /// Shadow rays the shadow cache answered blocked by its cached object
    /// (`--shadows cache`; counted in `shadow_blocked` too).
    pub shadow_cache_hits: u64,
    /// Shadow beams traced (`--shadows beam`: one per light, depth, tile
    /// and face of the cube around the light with enough segments).
    #[serde(default)]
    pub shadow_beams: u64,
    /// Shadow segments the beams handed over to be traced ray by ray.
    #[serde(default)]
    pub shadow_handed_over: u64,
    /// Time spent answering shadow rays, in nanoseconds summed over threads
    /// (when phases are timed, `--stats`).
    pub shadow_nanos: u64,
    /// Time spent finding the first hits of reflected and refracted rays,
    /// in nanoseconds summed over threads (when phases are timed).
    pub secondary_nanos: u64,
    /// The beam tracer's own counters (zero for ray-by-ray primary visibility).
    pub beam: BeamCounters,
    /// Whether the stages time their phases into these counters (the beam
    /// tracer's `*_nanos`): a setting of the statistics, not a count.
    #[serde(skip)]
    pub time_phases: bool,
}

impl TraceStats {
    /// Zero counters, with the phases timed or not.
    pub fn new(time_phases: bool) -> TraceStats {
        TraceStats {
            time_phases,
            ..TraceStats::default()
        }
    }

    pub fn counters(&mut self, kind: RayKind) -> &mut RayCounters {
        match kind {
            RayKind::Primary => &mut self.primary,
            RayKind::Shadow => &mut self.shadow,
            RayKind::Reflected => &mut self.reflected,
            RayKind::Refracted => &mut self.refracted,
        }
    }

    /// Intersection tests over all ray kinds.
    pub fn intersection_tests(&self) -> u64 {
        self.primary.intersection_tests
            + self.shadow.intersection_tests
            + self.reflected.intersection_tests
            + self.refracted.intersection_tests
    }
}

impl AddAssign for TraceStats {
    fn add_assign(&mut self, o: TraceStats) {
        self.primary += o.primary;
        self.shadow += o.shadow;
        self.reflected += o.reflected;
        self.refracted += o.refracted;
        self.primary_hits += o.primary_hits;
        self.shadow_blocked += o.shadow_blocked;
        self.shadow_cache_hits += o.shadow_cache_hits;
        self.shadow_beams += o.shadow_beams;
        self.shadow_handed_over += o.shadow_handed_over;
        self.shadow_nanos += o.shadow_nanos;
        self.secondary_nanos += o.secondary_nanos;
        self.beam += o.beam;
        self.time_phases |= o.time_phases;
    }
}
