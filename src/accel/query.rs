//! The queries a hierarchy's traversal runs on the objects it reaches: the
//! closest hit and any hit, shared by the bounding-volume hierarchies and by
//! Embree's user geometry (`embree`), so that every tree-shaped method
//! decides hits by the same rule.
//!
//! Invariant (what keeps them exact against brute force, [`super`]): the
//! closest hit tests each object with `t_max` one float above the best `t`
//! so far, so an object hit at exactly that `t` is still found and the tie
//! goes to the lower index ([`Hit::is_before`]); it asks the traversal to
//! cull only boxes entered beyond the best `t`. Any hit stops at the first
//! object hit in the ray's own range.

use super::Hit;
use crate::geometry::Primitive;
use crate::math::Ray;
use crate::stats::RayCounters;
use std::ops::ControlFlow;

/// What a traversal does with each object it reaches.
pub(crate) trait ObjectQuery {
    /// Whether the query gains from meeting objects nearest first (a
    /// closest hit culls by its best `t`; any hit never culls, and a
    /// traversal may then skip ordering children).
    const NEAREST_FIRST: bool;

    /// Tests one object. `Break` ends the traversal; `Continue(t)` tells it
    /// to cull boxes entered beyond `t` from now on.
    fn test(&mut self, object: u32, counters: &mut RayCounters) -> ControlFlow<(), f64>;

    /// Tests `objects` in order (a leaf's), lowering `cull` to each test's
    /// cull distance; `Break` as soon as the query ends the traversal.
    #[inline]
    fn test_each(
        &mut self,
        objects: &[u32],
        cull: &mut f64,
        counters: &mut RayCounters,
    ) -> ControlFlow<()> {
        for &object in objects {
            *cull = self.test(object, counters)?;
        }
        ControlFlow::Continue(())
    }
}

/// The closest hit: the best by [`Hit::is_before`] of all objects tested.
pub(crate) struct ClosestHit<'a> {
    objects: &'a [Primitive],
    /// The ray the objects are intersected with: `t_max` one float above the
    /// best hit, so that a tie in `t` is still reported.
    probe: Ray,
    best: Option<Hit>,
}

impl<'a> ClosestHit<'a> {
    pub(crate) fn new(objects: &'a [Primitive], ray: &Ray) -> ClosestHit<'a> {
        ClosestHit {
            objects,
            probe: *ray,
            best: None,
        }
    }

    pub(crate) fn best(&self) -> Option<Hit> {
        self.best
    }
}

impl ObjectQuery for ClosestHit<'_> {
    const NEAREST_FIRST: bool = true;

    #[inline]
    fn test(&mut self, object: u32, counters: &mut RayCounters) -> ControlFlow<(), f64> {
        counters.intersection_tests += 1;
        if let Some(t) = self.objects[object as usize].intersect(&self.probe) {
            let hit = Hit { t, object };
            if self.best.is_none_or(|best| hit.is_before(&best)) {
                self.best = Some(hit);
                self.probe.t_max = t.next_up();
            }
        }
        ControlFlow::Continue(self.best.map_or(self.probe.t_max, |best| best.t))
    }
}

/// Any hit: stops at the first object hit in the ray's range.
pub(crate) struct AnyHit<'a> {
    objects: &'a [Primitive],
    ray: Ray,
    found: Option<u32>,
}

impl<'a> AnyHit<'a> {
    pub(crate) fn new(objects: &'a [Primitive], ray: &Ray) -> AnyHit<'a> {
        AnyHit {
            objects,
            ray: *ray,
            found: None,
        }
    }

    /// The object found hit, if any.
    pub(crate) fn found(&self) -> Option<u32> {
        self.found
    }
}

impl ObjectQuery for AnyHit<'_> {
    const NEAREST_FIRST: bool = false;

    #[inline]
    fn test(&mut self, object: u32, counters: &mut RayCounters) -> ControlFlow<(), f64> {
        counters.intersection_tests += 1;
        if self.objects[object as usize].intersect(&self.ray).is_some() {
            self.found = Some(object);
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(self.ray.t_max)
        }
    }
}
