//! Whitted shading (Whitted 1980) with the rules SPD's statistics assume
//! (`docs/design/shading.md`): Phong diffuse and specular terms per point light, one shadow
//! ray per light that is not behind the surface, a reflected ray when
//! `Ks > 0` and a refracted ray when `T > 0` (total internal reflection sends
//! the refracted share along the mirror direction), the background for misses,
//! and a bound on ray depth (primary rays have depth 1).
//!
//! Both sides of every surface are visible: the normal is turned towards the
//! incoming ray. Secondary rays start at the hit point with `t_min` set to
//! the scene's [`Scene::ray_offset`], a length relative to the scene's size,
//! or the accelerator's [`Accelerator::surface_offset`] when larger (an
//! accelerator whose hits are `f32`-precise).
//!
//! The shading of one hit is cut into its steps ([`Whitted::surface`],
//! [`Whitted::shadow_segment`], [`Whitted::add_light`],
//! [`Whitted::secondary_rays`]) so that the depth-first order
//! ([`Whitted::shade_primary`], the reference) and the breadth-first one of
//! [`super::wavefront`] run the very same arithmetic. Invariant: a hit's
//! colour is its lights' terms added in light order, then its reflected
//! ray's colour times `Ks`, then its refracted ray's times `T`; both orders
//! add in exactly this order, so their images are the same to the bit.

use super::shadows::Shadows;
use crate::accel::{Accelerator, Hit};
use crate::math::{Ray, Vec3};
use crate::scene::{Light, Material, Scene};
use crate::stats::{RayKind, TraceStats};
use std::time::Instant;

pub struct Whitted<'a> {
    pub scene: &'a Scene,
    pub accel: &'a dyn Accelerator,
    pub max_depth: u32,
    offset: f64,
}

/// What shading needs of a hit.
#[derive(Clone, Copy, Debug)]
pub struct Surface<'a> {
    pub point: Vec3,
    /// The surface normal turned towards the incoming ray.
    pub normal: Vec3,
    /// The incoming ray's direction.
    pub incoming: Vec3,
    /// Whether the ray enters the object (meets the side its normal leaves).
    pub entering: bool,
    pub material: &'a Material,
}

/// The shadow segment of a hit toward a light.
#[derive(Clone, Copy, Debug)]
pub struct ToLight {
    pub segment: Ray,
    /// The unit direction toward the light, as computed (the segment's
    /// own is normalised again).
    pub direction: Vec3,
    /// Its cosine with the normal, positive.
    pub cos_light: f64,
}

/// A secondary ray of a hit, with the weight of its colour.
#[derive(Clone, Copy, Debug)]
pub struct Secondary {
    pub ray: Ray,
    pub kind: RayKind,
    pub weight: f64,
}

impl<'a> Whitted<'a> {
    pub fn new(scene: &'a Scene, accel: &'a dyn Accelerator, max_depth: u32) -> Whitted<'a> {
        Whitted {
            scene,
            accel,
            max_depth,
            offset: scene.ray_offset().max(accel.surface_offset()),
        }
    }

    /// Colour seen along a primary ray whose first hit is already known,
    /// depth first: each secondary ray traced as soon as it is made;
    /// shadow rays through `shadows`, one at a time.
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

    /// The first hit of a secondary ray of kind `kind`, counted (and timed
    /// when phases are).
    pub fn trace(&self, ray: &Ray, kind: RayKind, stats: &mut TraceStats) -> Option<Hit> {
        let start = stats.time_phases.then(Instant::now);
        let counters = stats.counters(kind);
        counters.rays += 1;
        let hit = self.accel.intersect(ray, counters);
        if let Some(start) = start {
            stats.secondary_nanos += start.elapsed().as_nanos() as u64;
        }
        hit
    }

    /// The point, normal and material of `hit` of `ray`.
    pub fn surface(&self, ray: &Ray, hit: Hit) -> Surface<'a> {
        let point = ray.at(hit.t);
        let surface_normal = self.scene.objects[hit.object as usize].normal_at(point);
        let entering = surface_normal.dot(ray.dir) < 0.0;
        Surface {
            point,
            normal: if entering {
                surface_normal
            } else {
                -surface_normal
            },
            incoming: ray.dir,
            entering,
            material: self.scene.material_of(hit.object),
        }
    }

    /// The shadow segment from `surface` toward `light`, with the
    /// direction and the cosine of the light's angle to the normal; none
    /// when the light is at the point or behind the surface (no shadow ray
    /// is cast).
    pub fn shadow_segment(&self, surface: &Surface, light: &Light) -> Option<ToLight> {
        let to_light = light.position - surface.point;
        let distance = to_light.length();
        if distance == 0.0 {
            return None;
        }
        let l = to_light / distance;
        let cos_light = surface.normal.dot(l);
        if cos_light <= 0.0 {
            return None;
        }
        Some(ToLight {
            segment: Ray::new(surface.point, l, self.offset, distance),
            direction: l,
            cos_light,
        })
    }

    /// Adds to `colour` the diffuse and specular terms of `light`, whose
    /// shadow segment `to_light` is not blocked.
    pub fn add_light(
        &self,
        colour: &mut Vec3,
        surface: &Surface,
        light: &Light,
        to_light: &ToLight,
    ) {
        let (material, cos_light) = (surface.material, to_light.cos_light);
        *colour += material.colour.mul_elem(light.colour) * (material.diffuse * cos_light);
        if material.specular > 0.0 {
            let mirrored = surface.normal * (2.0 * cos_light) - to_light.direction;
            let cos_view = mirrored.dot(-surface.incoming);
            if cos_view > 0.0 {
                *colour += light.colour * (material.specular * cos_view.powf(material.shine));
            }
        }
    }

    /// The reflected and the refracted ray of `surface`, hit by a ray of
    /// depth `depth`, in that order, where the material and the depth
    /// make them.
    pub fn secondary_rays(&self, surface: &Surface, depth: u32) -> [Option<Secondary>; 2] {
        if depth >= self.max_depth {
            return [None, None];
        }
        let (d, normal, material) = (surface.incoming, surface.normal, surface.material);
        let reflect_dir = d - normal * (2.0 * d.dot(normal));
        let reflected = (material.specular > 0.0).then(|| Secondary {
            ray: Ray::new(surface.point, reflect_dir, self.offset, f64::INFINITY),
            kind: RayKind::Reflected,
            weight: material.specular,
        });
        let refracted = (material.transmittance > 0.0).then(|| {
            let eta = if surface.entering {
                1.0 / material.ior
            } else {
                material.ior
            };
            let cos_in = -d.dot(normal);
            let k = 1.0 - eta * eta * (1.0 - cos_in * cos_in);
            let (dir, kind) = if k < 0.0 {
                (reflect_dir, RayKind::Reflected) // total internal reflection
            } else {
                (
                    d * eta + normal * (eta * cos_in - k.sqrt()),
                    RayKind::Refracted,
                )
            };
            Secondary {
                ray: Ray::new(surface.point, dir, self.offset, f64::INFINITY),
                kind,
                weight: material.transmittance,
            }
        });
        [reflected, refracted]
    }

    fn shade_hit(
        &self,
        ray: &Ray,
        hit: Hit,
        depth: u32,
        shadows: &mut Shadows,
        stats: &mut TraceStats,
    ) -> Vec3 {
        let surface = self.surface(ray, hit);
        let mut colour = Vec3::ZERO;
        for (index, light) in self.scene.lights.iter().enumerate() {
            let Some(to_light) = self.shadow_segment(&surface, light) else {
                continue;
            };
            let (objects, segment) = (&self.scene.objects, &to_light.segment);
            let start = stats.time_phases.then(Instant::now);
            let blocked = shadows.occluded(self.accel, objects, segment, index, depth, stats);
            if let Some(start) = start {
                stats.shadow_nanos += start.elapsed().as_nanos() as u64;
            }
            if !blocked {
                self.add_light(&mut colour, &surface, light, &to_light);
            }
        }
        for secondary in self.secondary_rays(&surface, depth).into_iter().flatten() {
            colour +=
                self.shade_secondary(&secondary, depth + 1, shadows, stats) * secondary.weight;
        }
        colour
    }

    /// The colour seen along `secondary`, a ray of depth `depth`, shaded
    /// depth first.
    pub fn shade_secondary(
        &self,
        secondary: &Secondary,
        depth: u32,
        shadows: &mut Shadows,
        stats: &mut TraceStats,
    ) -> Vec3 {
        match self.trace(&secondary.ray, secondary.kind, stats) {
            Some(hit) => self.shade_hit(&secondary.ray, hit, depth, shadows, stats),
            None => self.scene.background,
        }
    }
}
