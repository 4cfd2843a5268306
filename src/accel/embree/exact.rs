//! `embree`: Embree's BVH over octobeam's own primitives, exact.
//!
//! Every object is one primitive of a single Embree user geometry. Embree
//! traverses its BVH in f32 and calls back for each primitive whose box the
//! ray reaches; the callback hands the object to the same query as
//! octobeam's hierarchies ([`crate::accel::query`]: closest hit or any hit,
//! f64 tests on the query's own ray, ties to the lower index) and shrinks
//! Embree's `tfar` to the query's cull distance, rounded up.
//!
//! Why f32 traversal cannot miss an object. The scene is mapped to Embree's
//! coordinates by `u = (x - c) * k`, `c` the centre and `1 / k` the largest
//! half extent of the objects' bounds, so that it spans `[-1, 1]`; each
//! object's box is grown by [`MARGIN`] there and rounded outward to f32.
//! Each ray is first clipped in f64 to the scene's box (grown the same way)
//! and starts at its entry `t0`, so Embree's origin lies within the box and
//! the parameter is `s = (t - t0) * k`. Rounding origin and direction to f32
//! moves the ray's point at any `s` inside the box by at most
//! `2^-24 * (|o| + s)`, under `2^-21` in Embree's units, far below the
//! margin; so the f32 ray passes through the grown box of every object at
//! the `s` where the f64 ray meets it, and Embree's robust traversal
//! (`RTC_SCENE_FLAG_ROBUST`), conservative for its own ray, reaches it
//! whenever `s` is below `tfar`, which is the cull distance rounded up.
//! A ray whose f64 clipping itself rounds by more than [`ROUNDING_BUDGET`]
//! (an origin some `2^30` scene sizes away) is answered by brute force.

use super::{
    context, outward_bounds, user_geometry, CommittedScene, Lanes, Quality, UserData, NO_HIT,
};
use crate::accel::query::{AnyHit, ClosestHit, ObjectQuery};
use crate::accel::{Accelerator, BruteForce, Hit};
use crate::geometry::{bounds_of, Primitive};
use crate::math::{f32_up, Aabb, Ray, Vec3};
use crate::stats::RayCounters;
use embree::sys;
use std::ops::ControlFlow;
use std::time::Instant;

/// The growth of every object's box in Embree's coordinates (the scene
/// spans `[-1, 1]`), a hundred times the f32 rounding of a ray.
const MARGIN: f64 = 1.0 / 65536.0;

/// The largest rounding of a clipped ray's f64 origin, in Embree's
/// coordinates, that the margin still covers with room to spare.
const ROUNDING_BUDGET: f64 = 1.0 / 4194304.0;

/// The map from world coordinates to Embree's.
#[derive(Clone, Copy, Debug)]
struct Frame {
    centre: Vec3,
    scale: f64,
    /// The scene's box in world coordinates, grown by the margin.
    clip: Aabb,
}

impl Frame {
    fn of(objects: &[Primitive]) -> Frame {
        let scene = bounds_of(objects);
        let centre = scene.centre();
        let half = scene.extent().max_component() * 0.5;
        let scale = if half > 0.0 && (1.0 / half).is_finite() {
            1.0 / half
        } else {
            1.0
        };
        Frame {
            centre,
            scale,
            clip: scene.expanded(2.0 * MARGIN / scale),
        }
    }

    /// A world box in Embree's coordinates, grown and rounded outward.
    fn embree_box(&self, b: &Aabb) -> sys::RTCBounds {
        let map = |p: Vec3| (p - self.centre) * self.scale;
        let margin = Vec3::splat(MARGIN);
        outward_bounds(&Aabb::new(map(b.min) - margin, map(b.max) + margin))
    }
}

/// What a callback needs: Embree's context first (Embree passes its
/// address), then the query and where the ray starts in Embree's terms.
#[repr(C)]
struct QueryContext<'q, Q> {
    embree: sys::RTCIntersectContext,
    query: &'q mut Q,
    counters: &'q mut RayCounters,
    /// The world `t` where Embree's ray starts.
    t0: f64,
    scale: f64,
}

impl<Q: ObjectQuery> QueryContext<'_, Q> {
    /// Embree's parameter for the world distance `t`, rounded up.
    fn embree_t(&self, t: f64) -> f32 {
        f32_up((t - self.t0) * self.scale).next_up()
    }

    /// Hands `object` to the query and shrinks the ray's `tfar` to its cull
    /// distance (or ends the traversal).
    fn visit(&mut self, object: u32, tfar: *mut f32) {
        let next = match self.query.test(object, self.counters) {
            ControlFlow::Break(()) => f32::NEG_INFINITY,
            ControlFlow::Continue(t) => self.embree_t(t),
        };
        // SAFETY: `tfar` points into the ray Embree is tracing.
        unsafe { *tfar = (*tfar).min(next) };
    }
}

/// The intersect callback: the closest-hit query.
///
/// # Safety
/// Called by Embree for a ray traced by [`EmbreeExact::trace`].
unsafe extern "C" fn intersect(args: *const sys::RTCIntersectFunctionNArguments) {
    let args = &*args;
    let context = &mut *(args.context as *mut QueryContext<ClosestHit>);
    let lanes = Lanes::new(args.rayhit, args.N);
    lanes.each_valid(args.valid, |lane| {
        context.visit(args.primID, lanes.at(Lanes::TFAR, lane))
    });
}

/// The occluded callback: the any-hit query.
///
/// # Safety
/// As [`intersect`].
unsafe extern "C" fn occluded(args: *const sys::RTCOccludedFunctionNArguments) {
    let args = &*args;
    let context = &mut *(args.context as *mut QueryContext<AnyHit>);
    let lanes = Lanes::new(args.ray, args.N);
    lanes.each_valid(args.valid, |lane| {
        context.visit(args.primID, lanes.at(Lanes::TFAR, lane))
    });
}

/// Embree's BVH over octobeam's primitives.
pub struct EmbreeExact<'s> {
    objects: &'s [Primitive],
    frame: Frame,
    /// `None` for a scene without objects. Declared before `user`, so
    /// that it is released first.
    scene: Option<CommittedScene>,
    /// The user geometry's boxes, which Embree reads through its user data
    /// (boxed, so that it stays put).
    user: Box<UserData<()>>,
    quality: Quality,
    build_seconds: f64,
}

impl<'s> EmbreeExact<'s> {
    pub fn new(objects: &'s [Primitive], quality: Quality) -> EmbreeExact<'s> {
        let start = Instant::now();
        let frame = Frame::of(objects);
        let boxes: Vec<sys::RTCBounds> = objects
            .iter()
            .map(|o| frame.embree_box(&o.bounds()))
            .collect();
        let user = Box::new(UserData { boxes, data: () });
        let scene = (!objects.is_empty()).then(|| {
            // SAFETY: `user` outlives the scene (both are fields of `self`,
            // the scene dropped first) and, boxed, never moves.
            unsafe {
                let geometry = user_geometry(&user, Some(intersect), Some(occluded));
                CommittedScene::commit(&[geometry], quality, true)
            }
        });
        EmbreeExact {
            objects,
            frame,
            scene,
            user,
            quality,
            build_seconds: start.elapsed().as_secs_f64(),
        }
    }

    /// Traces `ray` through Embree for `query`. Returns whether the query
    /// was answered (a ray that misses the scene's box is: there is nothing
    /// to find); `false` sends the ray to brute force.
    fn trace<Q: ObjectQuery>(
        &self,
        ray: &Ray,
        query: &mut Q,
        counters: &mut RayCounters,
        occlusion: bool,
    ) -> bool {
        let Some(scene) = &self.scene else {
            return true;
        };
        let Some((t0, _)) = self.frame.clip.slab(ray) else {
            return true;
        };
        if !t0.is_finite() {
            return false;
        }
        let origin = ray.at(t0);
        let rounding = f64::EPSILON * 4.0 * (ray.origin.abs().max_component() + t0.abs());
        if rounding * self.frame.scale > ROUNDING_BUDGET {
            return false;
        }
        let c = self.frame.centre;
        let scale = self.frame.scale;
        let mut context = QueryContext {
            embree: context(false),
            query,
            counters,
            t0,
            scale,
        };
        let tfar = if ray.t_max.is_finite() {
            context.embree_t(ray.t_max)
        } else {
            f32::INFINITY
        };
        let embree_ray = sys::RTCRay {
            org_x: ((origin.x - c.x) * scale) as f32,
            org_y: ((origin.y - c.y) * scale) as f32,
            org_z: ((origin.z - c.z) * scale) as f32,
            tnear: 0.0,
            dir_x: ray.dir.x as f32,
            dir_y: ray.dir.y as f32,
            dir_z: ray.dir.z as f32,
            time: 0.0,
            tfar,
            mask: u32::MAX,
            id: 0,
            flags: 0,
        };
        let context = &mut context as *mut QueryContext<Q> as *mut sys::RTCIntersectContext;
        // SAFETY: the context starts with Embree's and lives through the
        // call; the callbacks cast it back to the query type they serve
        // (intersect: `ClosestHit`, occluded: `AnyHit`).
        unsafe {
            if occlusion {
                let mut embree_ray = embree_ray;
                sys::rtcOccluded1(scene.0, context, &mut embree_ray);
            } else {
                let mut rayhit = sys::RTCRayHit {
                    ray: embree_ray,
                    hit: NO_HIT,
                };
                sys::rtcIntersect1(scene.0, context, &mut rayhit);
            }
        }
        true
    }
}

impl Accelerator for EmbreeExact<'_> {
    fn intersect(&self, ray: &Ray, counters: &mut RayCounters) -> Option<Hit> {
        let mut query = ClosestHit::new(self.objects, ray);
        if self.trace(ray, &mut query, counters, false) {
            query.best()
        } else {
            BruteForce::new(self.objects).intersect(ray, counters)
        }
    }

    fn occluder(&self, ray: &Ray, counters: &mut RayCounters) -> Option<u32> {
        let mut query = AnyHit::new(self.objects, ray);
        if self.trace(ray, &mut query, counters, true) {
            query.found()
        } else {
            BruteForce::new(self.objects).occluder(ray, counters)
        }
    }

    fn structure(&self) -> serde_json::Value {
        serde_json::json!({
            "objects": self.objects.len(),
            "embree": {
                "geometry": "user (octobeam's f64 primitive tests)",
                "build_quality": self.quality.name(),
                "scene_flags": "robust",
                "margin": MARGIN,
            },
            "build_seconds": self.build_seconds,
            "bytes": self.user.boxes.len() * std::mem::size_of::<sys::RTCBounds>(),
        })
    }
}
