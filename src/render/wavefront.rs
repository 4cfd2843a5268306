//! Breadth-first shading of a tile, a wavefront per tile as in pbrt-v4's
//! wavefront integrator (Pharr, Jakob & Humphreys, "Physically Based
//! Rendering", 4th ed., 2023, ch. 15): the tile's primary hits; then, per
//! light, the shadow segments of all of them as one batch for the shadow
//! stage; then their reflected and refracted rays as one batch of the next
//! depth, whose hits are shaded the same way, until no ray is left.
//!
//! Invariants: the image, and every counter the shading keeps (for every
//! shadow stage but `beam`, whose batches are the wavefront's), are those
//! of depth-first shading ([`Whitted::shade_primary`], `--shading
//! depth-first`), to the bit. A hit's colour is made of the same terms by
//! the same code ([`Whitted`]'s steps) added in the same order: its lights'
//! terms in light order (the batches go light by light), then its
//! reflected and then its refracted ray's colour times their weights,
//! added once every deeper ray is shaded (children are stored after their
//! parents, so one pass from the last ray to the first does it). A tile is
//! shaded in runs of consecutive samples, and a depth whose rays would pass
//! [`MAX_WAVE`] is finished depth first, ray by ray in order: both keep
//! those orders, and bound a thread's memory whatever the depth. Within a
//! depth the rays are in depth-first order (a ray's children follow its
//! predecessors' children), so the shadow cache, whose entries are per light
//! and depth, sees the segments in the same order and makes the same
//! answers from the same states.

use super::shadows::{ShadowBatch, Shadows};
use super::whitted::{Surface, ToLight, Whitted};
use crate::accel::Hit;
use crate::math::{Ray, Vec3};
use crate::stats::TraceStats;
use crate::visibility::SampleTrace;

/// The order hits are shaded in (`--shading`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShadingOrder {
    /// A tile depth by depth, each depth's shadow segments in batches per
    /// light.
    #[default]
    Wavefront,
    /// Sample by sample, each ray's secondary rays at once (Whitted's
    /// recursion): the reference, one shadow segment at a time.
    DepthFirst,
}

impl ShadingOrder {
    pub fn name(self) -> &'static str {
        match self {
            ShadingOrder::Wavefront => "wavefront",
            ShadingOrder::DepthFirst => "depth-first",
        }
    }
}

/// The most rays one wavefront holds, whatever the depth and materials: a
/// tile's samples are shaded in runs of at most a quarter of it, and a
/// depth whose secondary rays would pass it is finished depth first, ray
/// by ray in order (the same colours, added in the same order, and the same
/// order of segments per light and depth), so that a thread's memory stays
/// within about 16 MB.
pub const MAX_WAVE: usize = 1 << 16;

/// No ray.
const NONE: u32 = u32::MAX;

/// A ray of the tile's wavefront, once traced.
struct Shaded<'a> {
    /// Where it hits (`None`: it misses).
    surface: Option<Surface<'a>>,
    colour: Vec3,
    /// The sample it descends from.
    sample: u32,
    /// Its reflected and refracted rays, with their weights.
    children: [(u32, f64); 2],
}

/// The buffers of the wavefronts, kept from tile to tile.
pub struct Wavefront<'a> {
    wave: Vec<Shaded<'a>>,
    batch: ShadowBatch,
    owners: Vec<(usize, ToLight)>,
    /// The most rays of one wave: [`MAX_WAVE`] (smaller in the tests).
    limit: usize,
}

impl Default for Wavefront<'_> {
    fn default() -> Self {
        Wavefront {
            wave: Vec::new(),
            batch: ShadowBatch::default(),
            owners: Vec::new(),
            limit: MAX_WAVE,
        }
    }
}

impl<'a> Wavefront<'a> {
    /// Shades the samples whose primary rays are `rays` and first hits
    /// `hits`, breadth first, in runs of at most a quarter of the wave's
    /// limit of samples; returns their colours in order. With `costs`, adds each sample's
    /// shadow work (at every depth) to its trace's cost.
    pub fn shade_tile(
        &mut self,
        shader: &Whitted<'a>,
        shadows: &mut Shadows,
        rays: impl Iterator<Item = Ray>,
        hits: &[Option<Hit>],
        stats: &mut TraceStats,
        mut costs: Option<&mut [SampleTrace]>,
    ) -> Vec<Vec3> {
        let mut rays = rays;
        let mut colours = Vec::with_capacity(hits.len());
        let run_samples = (self.limit / 4).max(1);
        for (run, run_hits) in hits.chunks(run_samples).enumerate() {
            let first = run * run_samples;
            let run_costs = costs
                .as_deref_mut()
                .map(|c| &mut c[first..first + run_hits.len()]);
            let run_rays = rays.by_ref().take(run_hits.len());
            let samples = (run_rays, run_hits);
            self.shade_run((shader, shadows), samples, (stats, run_costs));
            colours.extend(self.wave[..run_hits.len()].iter().map(|ray| ray.colour));
        }
        colours
    }

    /// Shades one run of samples, their primary rays and first hits: their
    /// colours are those of the wave's first rays.
    fn shade_run(
        &mut self,
        (shader, shadows): (&Whitted<'a>, &mut Shadows),
        (rays, hits): (impl Iterator<Item = Ray>, &[Option<Hit>]),
        (stats, mut costs): (&mut TraceStats, Option<&mut [SampleTrace]>),
    ) {
        let scene = shader.scene;
        let shaded = |ray: &Ray, hit: Option<Hit>, sample: u32| Shaded {
            surface: hit.map(|h| shader.surface(ray, h)),
            colour: if hit.is_some() {
                Vec3::ZERO
            } else {
                scene.background
            },
            sample,
            children: [(NONE, 0.0); 2],
        };
        let Wavefront {
            wave,
            batch,
            owners,
            limit,
        } = self;
        wave.clear();
        wave.extend(
            rays.zip(hits)
                .enumerate()
                .map(|(i, (ray, &hit))| shaded(&ray, hit, i as u32)),
        );
        let (mut start, mut depth) = (0, 1);
        while start < wave.len() {
            let end = wave.len();
            for (index, light) in scene.lights.iter().enumerate() {
                batch.clear();
                owners.clear();
                for (j, ray) in wave.iter().enumerate().take(end).skip(start) {
                    let segment = ray.surface.and_then(|s| shader.shadow_segment(&s, light));
                    if let Some(to_light) = segment {
                        batch.push(to_light.segment);
                        owners.push((j, to_light));
                    }
                }
                if owners.is_empty() {
                    continue;
                }
                let (accel, objects) = (shader.accel, &scene.objects);
                shadows.answer(accel, objects, index, light.position, depth, batch, stats);
                for (k, (j, to_light)) in owners.iter().enumerate() {
                    let ray = &mut wave[*j];
                    if let Some(costs) = costs.as_deref_mut() {
                        let cost = &mut costs[ray.sample as usize].cost;
                        *cost = cost.saturating_add(batch.work[k]);
                    }
                    if let (false, Some(surface)) = (batch.blocked[k], &ray.surface) {
                        shader.add_light(&mut ray.colour, surface, light, to_light);
                    }
                }
            }
            let children: usize = wave[start..end]
                .iter()
                .filter_map(|ray| ray.surface)
                .map(|s| shader.secondary_rays(&s, depth).iter().flatten().count())
                .sum();
            let depth_first = wave.len() + children > *limit;
            for j in start..end {
                let Some(surface) = wave[j].surface else {
                    continue;
                };
                for (c, secondary) in shader.secondary_rays(&surface, depth).iter().enumerate() {
                    let Some(secondary) = secondary else {
                        continue;
                    };
                    if depth_first {
                        // The rest of this ray's tree, depth first.
                        let before = stats.shadow;
                        let seen = shader.shade_secondary(secondary, depth + 1, shadows, stats);
                        wave[j].colour += seen * secondary.weight;
                        if let Some(costs) = costs.as_deref_mut() {
                            let cost = &mut costs[wave[j].sample as usize].cost;
                            *cost = cost.saturating_add(stats.shadow.work_since(&before));
                        }
                        continue;
                    }
                    let hit = shader.trace(&secondary.ray, secondary.kind, stats);
                    let child = shaded(&secondary.ray, hit, wave[j].sample);
                    wave[j].children[c] = (wave.len() as u32, secondary.weight);
                    wave.push(child);
                }
            }
            start = end;
            depth += 1;
        }
        for j in (0..wave.len()).rev() {
            for (child, weight) in wave[j].children {
                if child != NONE {
                    let seen = wave[child as usize].colour;
                    wave[j].colour += seen * weight;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::{AccelKind, AccelSpec};
    use crate::render::shadows::{ShadowKind, ShadowStructures};
    use crate::sampling::SampleGrid;
    use crate::scene::{spd_scene, Camera};
    use crate::stats::RayCounters;

    /// Waves of every bound, down to runs of two samples whose every
    /// depth past the first is finished depth first, shade gears-4 (mirrors
    /// and glass) at depth 6 as depth-first shading does: the same colours
    /// to the bit, the same counters, the shadow cache's included.
    #[test]
    fn bounded_waves_shade_as_depth_first() {
        let scene = spd_scene("gears-4");
        let accel = AccelSpec::of(AccelKind::BvhSah).build(&scene.objects);
        let shader = Whitted::new(&scene, &*accel, 6);
        let grid = SampleGrid::new(Camera::new(&scene.view, 24, 16).unwrap(), 1, None);
        let rays: Vec<Ray> = (0..16)
            .flat_map(|y| (0..24).map(move |x| (x, y)))
            .map(|(x, y)| grid.ray(x, y))
            .collect();
        let mut counters = RayCounters::default();
        let hits: Vec<Option<Hit>> = rays
            .iter()
            .map(|r| accel.intersect(r, &mut counters))
            .collect();
        let structures = ShadowStructures::default();
        let lights = scene.lights.len();
        let shadows = || Shadows::new(ShadowKind::Cache, &structures, lights, 6);
        let bits = |c: &[Vec3]| -> Vec<[u64; 3]> {
            c.iter()
                .map(|v| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
                .collect()
        };
        let mut reference_stats = TraceStats::default();
        let mut reference_shadows = shadows();
        let reference: Vec<Vec3> = rays
            .iter()
            .zip(&hits)
            .map(|(r, &h)| shader.shade_primary(r, h, &mut reference_shadows, &mut reference_stats))
            .collect();
        let (reflected, refracted) = (
            reference_stats.reflected.rays,
            reference_stats.refracted.rays,
        );
        assert!(
            reflected > 0 && refracted > 0,
            "{reflected} reflected, {refracted} refracted"
        );
        for limit in [8, 64, 1000, MAX_WAVE] {
            let mut wavefront = Wavefront {
                limit,
                ..Wavefront::default()
            };
            let mut stats = TraceStats::default();
            let rays = rays.iter().copied();
            let colours =
                wavefront.shade_tile(&shader, &mut shadows(), rays, &hits, &mut stats, None);
            assert!(bits(&colours) == bits(&reference), "limit {limit}");
            assert_eq!(stats, reference_stats, "limit {limit}");
        }
    }
}
