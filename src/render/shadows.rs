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
//! - `beam`: shadow beams through an octree ([`ShadowBeams`]): the
//!   segments of a batch (a tile's, toward one light, at one depth) traced
//!   together from the light; parts of a batch too small for a beam, and
//!   single segments (depth-first shading), go ray by ray through the
//!   accelerator.
//!
//! Invariant: every answer is the segment's own ray's, exactly: a cached
//! object is tested with the same [`Primitive::intersect`] on the same ray
//! (the same `t_min` offset and the light's distance as `t_max`) as every
//! accelerator and brute force, so when it reports a hit, brute force's
//! occlusion query, which tests every object so, reports one too. A cache
//! changes how soon a blocker is found, never whether. A light buffer's
//! answer is exact by its own invariant (see there).

use super::wavefront::ShadingOrder;
use crate::accel::light_buffer::LightBuffer;
use crate::accel::shadow_beam::{BeamScratch, ShadowBeams};
use crate::accel::{Accelerator, UNNAMED};
use crate::geometry::Primitive;
use crate::math::{Ray, Vec3};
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
    /// A batch's segments traced together as shadow beams.
    Beam,
}

impl ShadowKind {
    /// Every stage.
    pub fn all() -> [ShadowKind; 4] {
        [
            ShadowKind::Rays,
            ShadowKind::Cache,
            ShadowKind::LightBuffer,
            ShadowKind::Beam,
        ]
    }

    pub fn name(self) -> &'static str {
        match self {
            ShadowKind::Rays => "rays",
            ShadowKind::Cache => "cache",
            ShadowKind::LightBuffer => "light-buffer",
            ShadowKind::Beam => "beam",
        }
    }
}

/// The most the light buffers of one render may hold, in bytes, by
/// [`LightBuffer::max_bytes`].
pub const LIGHT_BUFFER_BYTES: usize = 1 << 30;

/// The structures a shadow stage answers from, built once per render.
#[derive(Default)]
pub struct ShadowStructures {
    /// `light-buffer`'s light buffers (empty for the other stages).
    pub light_buffers: Vec<LightBuffer>,
    /// `beam`'s octree.
    pub beams: Option<ShadowBeams>,
}

impl ShadowStructures {
    /// What `kind` answers from over `scene` shaded in `order`: the light
    /// buffers, or the shadow beams' octree (with wavefront shading only:
    /// depth first, the beam stage sees one segment at a time and answers
    /// it ray by ray).
    pub fn build(kind: ShadowKind, scene: &Scene, order: ShadingOrder) -> ShadowStructures {
        let beams = kind == ShadowKind::Beam && order == ShadingOrder::Wavefront;
        ShadowStructures {
            light_buffers: light_buffers(kind, scene),
            beams: beams.then(|| ShadowBeams::new(&scene.objects)),
        }
    }
}

/// The light buffers `kind` asks for: for `light-buffer`, one per light of
/// `scene` (built in parallel), as many lights, in file order, as fit in
/// [`LIGHT_BUFFER_BYTES`] (the others' shadow rays go to the accelerator,
/// behind the cache); none otherwise.
fn light_buffers(kind: ShadowKind, scene: &Scene) -> Vec<LightBuffer> {
    match kind {
        ShadowKind::LightBuffer => {
            let each = LightBuffer::max_bytes(scene.objects.len());
            let lights = scene.lights.len().min(LIGHT_BUFFER_BYTES / each);
            scene.lights[..lights]
                .par_iter()
                .map(|light| LightBuffer::new(&scene.objects, light.position))
                .collect()
        }
        ShadowKind::Rays | ShadowKind::Cache | ShadowKind::Beam => Vec::new(),
    }
}

/// A batch of shadow segments toward one light, with their answers and
/// each one's work: the intersection tests plus traversal steps of its own
/// query, or for a segment a beam answers, the tests on it (the beam's
/// traversal is the batch's).
#[derive(Default)]
pub struct ShadowBatch {
    pub segments: Vec<Ray>,
    pub blocked: Vec<bool>,
    pub work: Vec<u32>,
    handed: Vec<u32>,
}

impl ShadowBatch {
    pub fn clear(&mut self) {
        self.segments.clear();
    }

    pub fn push(&mut self, segment: Ray) {
        self.segments.push(segment);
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
    /// `beam`'s octree, and its working memory.
    beams: Option<&'a ShadowBeams>,
    scratch: BeamScratch,
    /// The last occluder of light `l` at depth `d` at `d * lights + l`.
    last: Vec<u32>,
    lights: usize,
}

impl<'a> Shadows<'a> {
    /// An empty cache for `lights` lights and rays up to `max_depth` deep,
    /// answering from `structures` (built for `kind`).
    pub fn new(
        kind: ShadowKind,
        structures: &'a ShadowStructures,
        lights: usize,
        max_depth: u32,
    ) -> Shadows<'a> {
        let entries = match kind {
            ShadowKind::Rays | ShadowKind::Beam => 0,
            ShadowKind::Cache | ShadowKind::LightBuffer => lights * max_depth as usize,
        };
        Shadows {
            kind,
            buffers: &structures.light_buffers,
            beams: structures.beams.as_ref(),
            scratch: BeamScratch::default(),
            last: vec![EMPTY; entries],
            lights,
        }
    }

    /// The same, with the working memory of an earlier tile's beams (kept
    /// from tile to tile by a thread's run of tiles: it holds a stamp per
    /// object).
    pub fn with_scratch(self, scratch: BeamScratch) -> Shadows<'a> {
        Shadows { scratch, ..self }
    }

    /// The beams' working memory, for the next tile.
    pub fn into_scratch(self) -> BeamScratch {
        self.scratch
    }

    /// Answers `batch`, segments from points of rays of depth `depth`
    /// toward light `light` (at `position`), into `batch.blocked`, with
    /// each segment's work; counts the rays and the work. The answers, the
    /// counts of rays and blocked ones, and (for every stage but `beam`)
    /// every counter are those of asking [`Shadows::occluded`] segment by
    /// segment in batch order. The phase timer times the batch as a whole
    /// (two clock reads per segment would cost about as much as a shadow
    /// ray through a BVH).
    #[allow(clippy::too_many_arguments)]
    pub fn answer(
        &mut self,
        accel: &dyn Accelerator,
        objects: &[Primitive],
        light: usize,
        position: Vec3,
        depth: u32,
        batch: &mut ShadowBatch,
        stats: &mut TraceStats,
    ) {
        let start = stats.time_phases.then(Instant::now);
        let n = batch.segments.len();
        batch.blocked.clear();
        batch.blocked.resize(n, false);
        batch.work.clear();
        batch.work.resize(n, 0);
        match self.beams.filter(|_| self.kind == ShadowKind::Beam) {
            None => {
                for i in 0..n {
                    self.answer_one(accel, objects, light, depth, batch, i, stats);
                }
            }
            Some(beams) => {
                batch.handed.clear();
                let tally = beams.answer(
                    objects,
                    position,
                    &batch.segments,
                    &mut batch.blocked,
                    &mut batch.work,
                    &mut batch.handed,
                    &mut self.scratch,
                    &mut stats.shadow,
                );
                stats.shadow_beams += tally.beams;
                stats.shadow_handed_over += tally.handed_over;
                stats.shadow.rays += (n - batch.handed.len()) as u64;
                stats.shadow_blocked += batch.blocked.iter().filter(|&&b| b).count() as u64;
                let handed = std::mem::take(&mut batch.handed);
                for &i in &handed {
                    self.answer_one(accel, objects, light, depth, batch, i as usize, stats);
                }
                batch.handed = handed;
            }
        }
        if let Some(start) = start {
            stats.shadow_nanos += start.elapsed().as_nanos() as u64;
        }
    }

    /// Answers segment `i` of `batch` by [`Shadows::occluded`], with its work.
    #[allow(clippy::too_many_arguments)]
    fn answer_one(
        &mut self,
        accel: &dyn Accelerator,
        objects: &[Primitive],
        light: usize,
        depth: u32,
        batch: &mut ShadowBatch,
        i: usize,
        stats: &mut TraceStats,
    ) {
        let before = stats.shadow;
        let segment = &batch.segments[i];
        batch.blocked[i] = self.occluded(accel, objects, segment, light, depth, stats);
        batch.work[i] = stats.shadow.work_since(&before);
    }

    /// Whether `segment`, from a point of a ray of depth `depth` (from 1)
    /// toward light `light`, is blocked; counts the ray and its work. Not
    /// timed: [`Shadows::answer`] times its batches, depth-first shading
    /// each call.
    pub fn occluded(
        &mut self,
        accel: &dyn Accelerator,
        objects: &[Primitive],
        segment: &Ray,
        light: usize,
        depth: u32,
        stats: &mut TraceStats,
    ) -> bool {
        stats.shadow.rays += 1;
        let blocked = match self.kind {
            ShadowKind::Rays | ShadowKind::Beam => accel.occluded(segment, &mut stats.shadow),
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
        blocked
    }
}
