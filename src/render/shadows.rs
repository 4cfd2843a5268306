//! The shadow stage of a render: whether the segment from a hit point
//! toward a point light is blocked, asked once per light for every shaded
//! point (`docs/design/shading.md`).
//!
//! - `rays`: one occlusion query per segment through the method's
//!   accelerator ([`Accelerator::occluder`]).
//! - `cache`: Haines & Greenberg's shadow cache ("The Light Buffer", IEEE
//!   CG&A 1986): per light and per ray depth, the last object found
//!   blocking a segment is tested first on the next one; only when it does
//!   not block is the accelerator asked, and the blocker it names takes
//!   its place. Neighbouring samples' shadow segments toward one light tend
//!   to be blocked by the same object, which then answers in one test. The
//!   cache lives for one tile (it starts empty in every tile, so that the
//!   counters, like the image, are the same for every thread count).
//!
//! Invariant: every answer is the segment's own ray's, exactly: a cached
//! object is tested with the same [`Primitive::intersect`] on the same ray
//! (the same `t_min` offset and the light's distance as `t_max`) as every
//! accelerator and brute force, so when it reports a hit, brute force's
//! occlusion query, which tests every object so, reports one too. A cache
//! changes how soon a blocker is found, never whether.

use crate::accel::{Accelerator, UNNAMED};
use crate::geometry::Primitive;
use crate::math::Ray;
use crate::stats::TraceStats;
use std::time::Instant;

/// How shadow rays are answered (`--shadows`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ShadowKind {
    /// One occlusion query per segment through the accelerator.
    Rays,
    /// The last occluder per light and depth tested first.
    #[default]
    Cache,
}

impl ShadowKind {
    pub fn name(self) -> &'static str {
        match self {
            ShadowKind::Rays => "rays",
            ShadowKind::Cache => "cache",
        }
    }
}

/// No object cached.
const EMPTY: u32 = u32::MAX;

/// The shadow stage's state within one tile.
pub struct Shadows {
    kind: ShadowKind,
    /// The last occluder of light `l` at depth `d` at `d * lights + l`.
    last: Vec<u32>,
    lights: usize,
}

impl Shadows {
    /// An empty cache for `lights` lights and rays up to `max_depth` deep.
    pub fn new(kind: ShadowKind, lights: usize, max_depth: u32) -> Shadows {
        let entries = match kind {
            ShadowKind::Rays => 0,
            ShadowKind::Cache => lights * max_depth as usize,
        };
        Shadows {
            kind,
            last: vec![EMPTY; entries],
            lights,
        }
    }

    /// Whether `segment`, from a point of a ray of depth `depth` (from 1)
    /// toward light `light`, is blocked; counts the ray and its work.
    pub fn occluded(
        &mut self,
        accel: &dyn Accelerator,
        objects: &[Primitive],
        segment: &Ray,
        light: usize,
        depth: u32,
        stats: &mut TraceStats,
    ) -> bool {
        let start = stats.time_phases.then(Instant::now);
        stats.shadow.rays += 1;
        let blocked = match self.kind {
            ShadowKind::Rays => accel.occluded(segment, &mut stats.shadow),
            ShadowKind::Cache => {
                let entry = &mut self.last[(depth as usize - 1) * self.lights + light];
                let cached = *entry != EMPTY && {
                    stats.shadow.intersection_tests += 1;
                    objects[*entry as usize].intersect(segment).is_some()
                };
                if cached {
                    stats.shadow_cache_hits += 1;
                    true
                } else {
                    match accel.occluder(segment, &mut stats.shadow) {
                        Some(object) => {
                            if object != UNNAMED {
                                *entry = object;
                            }
                            true
                        }
                        None => false,
                    }
                }
            }
        };
        stats.shadow_blocked += blocked as u64;
        if let Some(start) = start {
            stats.shadow_nanos += start.elapsed().as_nanos() as u64;
        }
        blocked
    }
}
