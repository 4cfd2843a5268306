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
//! - `light-buffer`: the cache, then, when it misses, the light's light
//!   buffer ([`LightBuffer`], the same paper's main idea) instead of the
//!   accelerator: the objects listed in the direction cell of the segment,
//!   nearest the light first. The buffers are built once per render, in
//!   the shading phase, one per light.
//!
//! Invariant: every answer is the segment's own ray's, exactly: a cached
//! object is tested with the same [`Primitive::intersect`] on the same ray
//! (the same `t_min` offset and the light's distance as `t_max`) as every
//! accelerator and brute force, so when it reports a hit, brute force's
//! occlusion query, which tests every object so, reports one too. A cache
//! changes how soon a blocker is found, never whether. A light buffer's
//! answer is exact by its own invariant (see there).

use crate::accel::light_buffer::LightBuffer;
use crate::accel::{Accelerator, UNNAMED};
use crate::geometry::Primitive;
use crate::math::Ray;
use crate::scene::Scene;
use crate::stats::TraceStats;
use rayon::prelude::*;
use std::time::Instant;

/// How shadow rays are answered (`--shadows`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ShadowKind {
    /// One occlusion query per segment through the accelerator.
    Rays,
    /// The last occluder per light and depth tested first.
    Cache,
    /// The last occluder first, then the light's light buffer.
    #[default]
    #[value(name = "light-buffer")]
    #[serde(rename = "light-buffer")]
    LightBuffer,
}

impl ShadowKind {
    /// Every stage.
    pub fn all() -> [ShadowKind; 3] {
        [ShadowKind::Rays, ShadowKind::Cache, ShadowKind::LightBuffer]
    }

    pub fn name(self) -> &'static str {
        match self {
            ShadowKind::Rays => "rays",
            ShadowKind::Cache => "cache",
            ShadowKind::LightBuffer => "light-buffer",
        }
    }
}

/// The most the light buffers of one render may hold, in bytes, by
/// [`LightBuffer::max_bytes`].
pub const LIGHT_BUFFER_BYTES: usize = 1 << 30;

/// The light buffers `kind` asks for: for `light-buffer`, one per light of
/// `scene` (built in parallel), as many lights, in file order, as fit in
/// [`LIGHT_BUFFER_BYTES`] (the others' shadow rays go to the accelerator,
/// behind the cache); none otherwise.
pub fn light_buffers(kind: ShadowKind, scene: &Scene) -> Vec<LightBuffer> {
    match kind {
        ShadowKind::LightBuffer => {
            let each = LightBuffer::max_bytes(scene.objects.len());
            let lights = scene.lights.len().min(LIGHT_BUFFER_BYTES / each);
            scene.lights[..lights]
                .par_iter()
                .map(|light| LightBuffer::new(&scene.objects, light.position))
                .collect()
        }
        ShadowKind::Rays | ShadowKind::Cache => Vec::new(),
    }
}

/// No object cached.
const EMPTY: u32 = u32::MAX;

/// The shadow stage's state within one tile.
pub struct Shadows<'a> {
    kind: ShadowKind,
    /// The light buffer of each light that has one (`light-buffer`: the
    /// first lights; empty otherwise).
    buffers: &'a [LightBuffer],
    /// The last occluder of light `l` at depth `d` at `d * lights + l`.
    last: Vec<u32>,
    lights: usize,
}

impl<'a> Shadows<'a> {
    /// An empty cache for `lights` lights and rays up to `max_depth` deep,
    /// with the lights' `buffers` for `light-buffer`.
    pub fn new(
        kind: ShadowKind,
        buffers: &'a [LightBuffer],
        lights: usize,
        max_depth: u32,
    ) -> Shadows<'a> {
        let entries = match kind {
            ShadowKind::Rays => 0,
            ShadowKind::Cache | ShadowKind::LightBuffer => lights * max_depth as usize,
        };
        Shadows {
            kind,
            buffers,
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
            ShadowKind::Cache | ShadowKind::LightBuffer => {
                let entry = &mut self.last[(depth as usize - 1) * self.lights + light];
                let cached = *entry != EMPTY && {
                    stats.shadow.intersection_tests += 1;
                    objects[*entry as usize].intersect(segment).is_some()
                };
                if cached {
                    stats.shadow_cache_hits += 1;
                    true
                } else {
                    let found = match self.buffers.get(light) {
                        Some(buffer) => buffer.occluder(objects, segment, &mut stats.shadow),
                        None => accel.occluder(segment, &mut stats.shadow),
                    };
                    match found {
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
