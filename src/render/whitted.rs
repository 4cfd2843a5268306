//! Whitted shading (Whitted 1980) with the rules SPD's statistics assume
//! (`docs/design/shading.md`): Phong diffuse and specular terms per point light, one shadow
//! ray per light that is not behind the surface, a reflected ray when
//! `Ks > 0` and a refracted ray when `T > 0` (total internal reflection sends
//! the refracted share along the mirror direction), the background for misses,
//! and a bound on ray depth (primary rays have depth 1).
//!
//! Both sides of every surface are visible: the normal is turned towards the
//! incoming ray. Secondary rays start at the hit point with `t_min` set to
//! the scene's [`Scene::ray_offset`], a length relative to the scene's size.

use super::shadows::Shadows;
use crate::accel::light_buffer::LightBuffer;
use crate::accel::{Accelerator, Hit};
use crate::math::{Ray, Vec3};
use crate::scene::Scene;
use crate::stats::{RayKind, TraceStats};
use std::time::Instant;

pub struct Whitted<'a> {
    pub scene: &'a Scene,
    pub accel: &'a dyn Accelerator,
    pub max_depth: u32,
    /// The lights' light buffers, for the `light-buffer` shadow stage
    /// (empty for the others).
    pub light_buffers: &'a [LightBuffer],
    offset: f64,
}

impl<'a> Whitted<'a> {
    pub fn new(
        scene: &'a Scene,
        accel: &'a dyn Accelerator,
        max_depth: u32,
        light_buffers: &'a [LightBuffer],
    ) -> Whitted<'a> {
        Whitted {
            scene,
            accel,
            max_depth,
            light_buffers,
            offset: scene.ray_offset(),
        }
    }

    /// Colour seen along a primary ray whose first hit is already known;
    /// shadow rays through `shadows`.
    pub fn shade_primary(
        &self,
        ray: &Ray,
        hit: Option<Hit>,
        shadows: &mut Shadows,
        stats: &mut TraceStats,
    ) -> Vec3 {
        match hit {
            Some(hit) => self.shade_hit(ray, hit, 1, shadows, stats),
            None => self.scene.background,
        }
    }

    /// Traces a secondary ray of depth `depth` and returns its colour.
    fn trace(
        &self,
        ray: &Ray,
        kind: RayKind,
        depth: u32,
        shadows: &mut Shadows,
        stats: &mut TraceStats,
    ) -> Vec3 {
        let start = stats.time_phases.then(Instant::now);
        let counters = stats.counters(kind);
        counters.rays += 1;
        let hit = self.accel.intersect(ray, counters);
        if let Some(start) = start {
            stats.secondary_nanos += start.elapsed().as_nanos() as u64;
        }
        match hit {
            Some(hit) => self.shade_hit(ray, hit, depth, shadows, stats),
            None => self.scene.background,
        }
    }

    fn shade_hit(
        &self,
        ray: &Ray,
        hit: Hit,
        depth: u32,
        shadows: &mut Shadows,
        stats: &mut TraceStats,
    ) -> Vec3 {
        let material = self.scene.material_of(hit.object);
        let point = ray.at(hit.t);
        let surface_normal = self.scene.objects[hit.object as usize].normal_at(point);
        let entering = surface_normal.dot(ray.dir) < 0.0;
        let normal = if entering {
            surface_normal
        } else {
            -surface_normal
        };
        let view = -ray.dir;
        let mut colour = Vec3::ZERO;

        for (index, light) in self.scene.lights.iter().enumerate() {
            let to_light = light.position - point;
            let distance = to_light.length();
            if distance == 0.0 {
                continue;
            }
            let l = to_light / distance;
            let cos_light = normal.dot(l);
            if cos_light <= 0.0 {
                continue; // light behind the surface: no shadow ray
            }
            let shadow = Ray::new(point, l, self.offset, distance);
            let objects = &self.scene.objects;
            if shadows.occluded(self.accel, objects, &shadow, index, depth, stats) {
                continue;
            }
            colour += material.colour.mul_elem(light.colour) * (material.diffuse * cos_light);
            if material.specular > 0.0 {
                let mirrored = normal * (2.0 * cos_light) - l;
                let cos_view = mirrored.dot(view);
                if cos_view > 0.0 {
                    colour += light.colour * (material.specular * cos_view.powf(material.shine));
                }
            }
        }

        if depth >= self.max_depth {
            return colour;
        }
        let reflect_dir = ray.dir - normal * (2.0 * ray.dir.dot(normal));
        if material.specular > 0.0 {
            let reflected = Ray::new(point, reflect_dir, self.offset, f64::INFINITY);
            colour += self.trace(&reflected, RayKind::Reflected, depth + 1, shadows, stats)
                * material.specular;
        }
        if material.transmittance > 0.0 {
            let eta = if entering {
                1.0 / material.ior
            } else {
                material.ior
            };
            let cos_in = -ray.dir.dot(normal);
            let k = 1.0 - eta * eta * (1.0 - cos_in * cos_in);
            let (dir, kind) = if k < 0.0 {
                (reflect_dir, RayKind::Reflected) // total internal reflection
            } else {
                (
                    ray.dir * eta + normal * (eta * cos_in - k.sqrt()),
                    RayKind::Refracted,
                )
            };
            let transmitted = Ray::new(point, dir, self.offset, f64::INFINITY);
            colour +=
                self.trace(&transmitted, kind, depth + 1, shadows, stats) * material.transmittance;
        }
        colour
    }
}
