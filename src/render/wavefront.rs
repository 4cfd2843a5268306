//! Breadth-first shading of a tile, a wavefront per tile as in pbrt-v4's
//! wavefront integrator (Pharr, Jakob & Humphreys, "Physically Based
//! Rendering", 4th ed., 2023, ch. 15): the tile's primary hits; then, per
//! light, the shadow segments of all of them as one batch for the shadow
//! stage; then their reflected and refracted rays as one batch of the next
//! depth, whose hits are shaded the same way, until no ray is left.
//!
//! Invariants: the image, and every counter the shading keeps, are those
//! of depth-first shading ([`Whitted::shade_primary`], `--shading
//! depth-first`), to the bit. A hit's colour is made of the same terms by
//! the same code ([`Whitted`]'s steps) added in the same order: its lights'
//! terms in light order (the batches go light by light), then its
//! reflected and then its refracted ray's colour times their weights,
//! added once every deeper ray is shaded (children are stored after their
//! parents, so one pass from the last ray to the first does it). Within a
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

/// The buffers of a thread's wavefronts, kept from tile to tile.
#[derive(Default)]
pub struct Wavefront<'a> {
    wave: Vec<Shaded<'a>>,
    batch: ShadowBatch,
    owners: Vec<(usize, ToLight)>,
}

impl<'a> Wavefront<'a> {
    /// Shades the samples whose primary rays are `rays` and first hits
    /// `hits`, breadth first; returns their colours in order. With
    /// `costs`, adds each sample's shadow work (at every depth) to its
    /// trace's cost.
    pub fn shade_tile(
        &mut self,
        shader: &Whitted<'a>,
        shadows: &mut Shadows,
        rays: impl Iterator<Item = Ray>,
        hits: &[Option<Hit>],
        stats: &mut TraceStats,
        mut costs: Option<&mut [SampleTrace]>,
    ) -> Vec<Vec3> {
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
            for j in start..end {
                let Some(surface) = wave[j].surface else {
                    continue;
                };
                for (c, secondary) in shader.secondary_rays(&surface, depth).iter().enumerate() {
                    let Some(secondary) = secondary else {
                        continue;
                    };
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
        wave[..hits.len()].iter().map(|ray| ray.colour).collect()
    }
}
