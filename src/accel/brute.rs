//! Brute force (Whitted 1980): every ray is tested against every object.
//! It is the reference every other method is checked against.
//!
//! Invariant: objects are tested in index order and a hit replaces the best
//! only when strictly closer, so ties in `t` go to the lower index.

use super::{Accelerator, Hit};
use crate::geometry::Primitive;
use crate::math::Ray;
use crate::stats::RayCounters;

pub struct BruteForce<'s> {
    objects: &'s [Primitive],
}

impl<'s> BruteForce<'s> {
    pub fn new(objects: &'s [Primitive]) -> BruteForce<'s> {
        BruteForce { objects }
    }
}

impl Accelerator for BruteForce<'_> {
    fn intersect(&self, ray: &Ray, counters: &mut RayCounters) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut ray = *ray;
        for (index, object) in self.objects.iter().enumerate() {
            counters.intersection_tests += 1;
            if let Some(t) = object.intersect(&ray) {
                best = Some(Hit {
                    t,
                    object: index as u32,
                });
                ray.t_max = t;
            }
        }
        best
    }

    fn occluder(&self, ray: &Ray, counters: &mut RayCounters) -> Option<u32> {
        let found = self.objects.iter().position(|object| {
            counters.intersection_tests += 1;
            object.intersect(ray).is_some()
        });
        found.map(|i| i as u32)
    }

    fn structure(&self) -> serde_json::Value {
        serde_json::json!({ "objects": self.objects.len(), "bytes": 0 })
    }
}
