//! Testing the candidate objects of one cell (an octree leaf or a grid
//! cell) against a ray, shared by every spatial subdivision.
//!
//! The closest-hit rule that keeps subdivisions exact against brute force
//! (Whitted 1980; the invariant of [`super`]): the best hit is kept over all
//! cells visited so far, and each object is tested with the ray's range cut
//! at the best `t` *nudged up one ulp*, so that an object hit at exactly the
//! best `t` is still found and the tie goes to the lower index
//! ([`Hit::is_before`]). A primitive's answer does not depend on `t_max`
//! except by being filtered by it (see [`crate::geometry`]), so this gives
//! the same `t` as brute force for every object that could win.
//!
//! Mailboxing (Amanatides & Woo 1987; Kirk & Arvo 1991) skips an object
//! already tested by the same ray in an earlier cell. It lives on the stack
//! of one ray, without atomics or globals: a small direct-mapped table of the
//! last object ids tested ([`RecentObjects`]). Forgetting an id only costs a
//! repeated test, which gives the same answer, so the table never changes a
//! result. Measured (`docs/design/defaults.md`, sweep `mailbox`, 512x512
//! primary and shadow rays): `octree-links` tests per ray drop by 47% on
//! balls-4, 33% on teapot-6, 35% on gears-4 and 10% on paper-random, and the
//! time by 0 to 10%; with 64 slots rather than 16 a few more tests go
//! (grid cells often hold more than 16 objects); so it is on by default.

use super::Hit;
use crate::geometry::Primitive;
use crate::math::Ray;
use crate::stats::RayCounters;

/// Remembers which objects a ray has already been tested against.
pub(crate) trait Mailbox {
    /// Whether `object` was tested before; records it as tested.
    fn seen(&mut self, object: u32) -> bool;
}

/// No mailbox: every stored reference is tested.
pub(crate) struct NoMailbox;

impl Mailbox for NoMailbox {
    #[inline]
    fn seen(&mut self, _object: u32) -> bool {
        false
    }
}

/// Slots of [`RecentObjects`], a power of two.
const RECENT_SLOTS: usize = 64;

/// A direct-mapped table of recently tested object ids, one slot per
/// `id mod RECENT_SLOTS`.
pub(crate) struct RecentObjects {
    slots: [u32; RECENT_SLOTS],
}

impl RecentObjects {
    #[inline]
    pub(crate) fn new() -> RecentObjects {
        RecentObjects {
            slots: [u32::MAX; RECENT_SLOTS],
        }
    }
}

impl Mailbox for RecentObjects {
    #[inline]
    fn seen(&mut self, object: u32) -> bool {
        let slot = &mut self.slots[object as usize % RECENT_SLOTS];
        let seen = *slot == object;
        *slot = object;
        seen
    }
}

/// Folds the hits of `ids` into `best`, counting the tests.
#[inline]
pub(crate) fn closest<M: Mailbox>(
    objects: &[Primitive],
    ids: &[u32],
    ray: &Ray,
    best: &mut Option<Hit>,
    mailbox: &mut M,
    counters: &mut RayCounters,
) {
    let mut cut = *ray;
    if let Some(b) = best {
        cut.t_max = b.t.next_up();
    }
    for &id in ids {
        if mailbox.seen(id) {
            continue;
        }
        counters.intersection_tests += 1;
        if let Some(t) = objects[id as usize].intersect(&cut) {
            let hit = Hit { t, object: id };
            if best.is_none_or(|b| hit.is_before(&b)) {
                *best = Some(hit);
                cut.t_max = t.next_up();
            }
        }
    }
}

/// The first of `ids` hit in the ray's range, if any, counting the tests.
#[inline]
pub(crate) fn any<M: Mailbox>(
    objects: &[Primitive],
    ids: &[u32],
    ray: &Ray,
    mailbox: &mut M,
    counters: &mut RayCounters,
) -> Option<u32> {
    ids.iter().copied().find(|&id| {
        !mailbox.seen(id) && {
            counters.intersection_tests += 1;
            objects[id as usize].intersect(ray).is_some()
        }
    })
}

/// A subdivision that visits its cells along a ray, nearest first (the grid,
/// Revelles' octree traversal): the two queries of [`super::Accelerator`]
/// follow from the walk.
pub(crate) trait CellWalk {
    fn objects(&self) -> &[Primitive];
    fn mailbox(&self) -> bool;
    /// Visits the cells the ray crosses in order, handing `visit` each
    /// cell's objects; stops after a cell whose exit parameter is at or past
    /// the bound `visit` returns.
    fn walk<V: FnMut(&[u32], &mut RayCounters) -> f64>(
        &self,
        ray: &Ray,
        counters: &mut RayCounters,
        visit: &mut V,
    );
}

/// The closest hit along a [`CellWalk`], exact by the rule above.
pub(crate) fn walk_closest<W: CellWalk>(
    walk: &W,
    ray: &Ray,
    counters: &mut RayCounters,
) -> Option<Hit> {
    fn with<W: CellWalk, M: Mailbox>(
        walk: &W,
        ray: &Ray,
        mailbox: &mut M,
        counters: &mut RayCounters,
    ) -> Option<Hit> {
        let mut best = None;
        walk.walk(ray, counters, &mut |ids, c| {
            closest(walk.objects(), ids, ray, &mut best, mailbox, c);
            best.map_or(f64::INFINITY, |b: Hit| b.t)
        });
        best
    }
    if walk.mailbox() {
        with(walk, ray, &mut RecentObjects::new(), counters)
    } else {
        with(walk, ray, &mut NoMailbox, counters)
    }
}

/// The first blocker found along a [`CellWalk`], if any; stops there.
pub(crate) fn walk_occluded<W: CellWalk>(
    walk: &W,
    ray: &Ray,
    counters: &mut RayCounters,
) -> Option<u32> {
    fn with<W: CellWalk, M: Mailbox>(
        walk: &W,
        ray: &Ray,
        mailbox: &mut M,
        counters: &mut RayCounters,
    ) -> Option<u32> {
        let mut found = None;
        walk.walk(ray, counters, &mut |ids, c| {
            found = any(walk.objects(), ids, ray, mailbox, c);
            if found.is_some() {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            }
        });
        found
    }
    if walk.mailbox() {
        with(walk, ray, &mut RecentObjects::new(), counters)
    } else {
        with(walk, ray, &mut NoMailbox, counters)
    }
}
