//! The traversal of Kay & Kajiya, "Ray tracing complex scenes", SIGGRAPH
//! 1986, over a Goldsmith–Salmon hierarchy.
//!
//! The boxes the ray enters wait in a priority queue (a binary heap) keyed by
//! their entry distance. The nearest is taken out: an object is intersected,
//! a node has the slab test run against each child's box and the children
//! entered are queued. The traversal stops when the nearest entry lies
//! beyond the best hit found, since nothing queued can then be closer.
//!
//! Invariants: every queued box was entered at a distance no greater than
//! the cull distance when it was queued; boxes leave the queue in
//! nondecreasing entry order; a box whose entry equals the cull distance is
//! still expanded (ties in `t` are resolved by the object index, see the
//! module doc of `bvh`).

use super::goldsmith_salmon::{GoldsmithSalmonBvh, Target};
use super::{any_hit, closest_hit, BoxTest, Traversal};
use crate::accel::query::ObjectQuery;
use crate::accel::{Accelerator, Hit};
use crate::geometry::Primitive;
use crate::math::Ray;
use crate::stats::RayCounters;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Initial capacity of the queue, enough for most rays without regrowing.
const QUEUE_CAPACITY: usize = 64;

/// A box on the queue; ordered so that the max-heap yields the nearest.
#[derive(Clone, Copy, Debug)]
struct Queued {
    entry: f64,
    target: Target,
}

impl PartialEq for Queued {
    fn eq(&self, other: &Queued) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Queued {}

impl PartialOrd for Queued {
    fn partial_cmp(&self, other: &Queued) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Queued {
    fn cmp(&self, other: &Queued) -> Ordering {
        other.entry.total_cmp(&self.entry)
    }
}

impl Traversal for GoldsmithSalmonBvh<'_> {
    fn objects(&self) -> &[Primitive] {
        self.objects
    }

    fn traverse<Q: ObjectQuery>(&self, ray: &Ray, query: &mut Q, counters: &mut RayCounters) {
        let Some(root) = self.root else {
            return;
        };
        let test = BoxTest::new(ray);
        let mut cull = ray.t_max;
        let mut queue = BinaryHeap::with_capacity(QUEUE_CAPACITY);
        counters.box_tests += 1;
        if let Some(entry) = test.entry(&root.bounds, cull) {
            queue.push(Queued {
                entry,
                target: root.target,
            });
        }
        while let Some(Queued { entry, target }) = queue.pop() {
            if entry > cull {
                break;
            }
            counters.node_visits += 1;
            counters.traversal_steps += 1;
            match target {
                Target::Object(object) => {
                    counters.leaves_visited += 1;
                    let objects = std::slice::from_ref(&object);
                    if query.test_each(objects, &mut cull, counters).is_break() {
                        return;
                    }
                }
                Target::Node(node) => {
                    for c in self.children_of(node) {
                        counters.box_tests += 1;
                        if let Some(entry) = test.entry(&c.bounds, cull) {
                            queue.push(Queued {
                                entry,
                                target: c.target,
                            });
                        }
                    }
                }
            }
        }
    }
}

impl Accelerator for GoldsmithSalmonBvh<'_> {
    fn intersect(&self, ray: &Ray, counters: &mut RayCounters) -> Option<Hit> {
        closest_hit(self, ray, counters)
    }

    fn occluder(&self, ray: &Ray, counters: &mut RayCounters) -> Option<u32> {
        any_hit(self, ray, counters)
    }

    fn structure(&self) -> serde_json::Value {
        self.structure_json()
    }
}
