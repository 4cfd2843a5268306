//! `embree-native`: Embree's own primitives in f32, as a user of Embree
//! would build them, for the speed an industrial kernel reaches on the same
//! rays. Not exact: its answers are Embree's float ones.
//!
//! Geometry (ids in this order, present kinds only): spheres as
//! `RTC_GEOMETRY_TYPE_SPHERE_POINT` (centre and radius in f32), polygons and
//! patches as one triangle mesh (each polygon split by ear clipping, so
//! concave ones too), cones as user geometry whose callback runs octobeam's
//! cone test on Embree's ray. A hit's object is looked up from its geometry
//! and primitive ids. Single rays go through `rtcIntersect1` and
//! `rtcOccluded1`; primary rays in packets of 4, 8 or 16
//! (`rtcIntersect4/8/16` over 2x2, 4x2 or 4x4 samples, [`Packet`]).
//!
//! Secondary rays: a ray that starts on a surface (`t_min > 0`) starts at
//! least [`SURFACE_OFFSET`] of the scene's diagonal past it, as Embree's
//! users offset their rays: its origin and the f32 distance of the hit it
//! starts from are only f32-precise, and octobeam's own offset (a billionth
//! of the scene) would let it hit its own surface. The accelerator reports
//! the offset ([`Accelerator::surface_offset`]), so that shading starts its
//! rays there too, and the shadow stages that answer without Embree (the
//! cache's test, the light buffers, shadow beams) see the same segments.
//!
//! Invariant: the object ids agree with brute force's on all but a few
//! samples on silhouettes (`tests/embree.rs`).

use super::{
    check, context, device, user_geometry, CommittedScene, Lanes, Quality, UserData, NO_HIT,
};
use crate::accel::{Accelerator, Hit, UNNAMED};
use crate::geometry::{bounds_of, Cone, Primitive};
use crate::math::{Ray, Vec3};
use crate::stats::RayCounters;
use embree::sys;
use std::time::Instant;

/// How primary rays go to Embree.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Packet {
    /// One `rtcIntersect1` per ray.
    Single,
    /// `rtcIntersect4` over 2x2 samples.
    Four,
    /// `rtcIntersect8` over 4x2 samples.
    Eight,
    /// `rtcIntersect16` over 4x4 samples.
    Sixteen,
}

impl Packet {
    pub fn name(self) -> &'static str {
        match self {
            Packet::Single => "1",
            Packet::Four => "4",
            Packet::Eight => "8",
            Packet::Sixteen => "16",
        }
    }

    /// The block of samples one packet covers, `(width, height)`.
    pub fn block(self) -> (u32, u32) {
        match self {
            Packet::Single => (1, 1),
            Packet::Four => (2, 2),
            Packet::Eight => (4, 2),
            Packet::Sixteen => (4, 4),
        }
    }
}

impl std::str::FromStr for Packet {
    type Err = String;
    fn from_str(s: &str) -> Result<Packet, String> {
        [Packet::Single, Packet::Four, Packet::Eight, Packet::Sixteen]
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| format!("unknown packet size '{s}', expected 1, 4, 8 or 16"))
    }
}

/// The options of `embree-native`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NativeOptions {
    pub quality: Quality,
    /// Primary rays: single or in packets (default by measurement,
    /// `docs/design/defaults.md`).
    pub packet: Packet,
}

impl Default for NativeOptions {
    fn default() -> NativeOptions {
        NativeOptions {
            quality: Quality::default(),
            packet: Packet::Eight,
        }
    }
}

/// The least start of a ray leaving a surface, relative to the scene's
/// diagonal: a few hundred times f32's rounding of a hit point.
const SURFACE_OFFSET: f64 = 1.0 / 16384.0;

/// The largest coordinate magnitude (objects' boxes and the eye) of a scene
/// `embree-native` renders: Embree asserts, aborting the process, on rays
/// from beyond about 1.8e18, and its `f32` arithmetic fails well before.
pub const MAX_MAGNITUDE: f64 = 1e15;

/// The smallest diagonal of the objects' box it renders: below about 1e-15
/// Embree's `f32` tests report wrong objects or none.
pub const MIN_SIZE: f64 = 1e-12;

/// The most the coordinates' magnitude may exceed the objects' diagonal:
/// beyond it the `f32` rounding of hit points passes the surface offset
/// ([`SURFACE_OFFSET`] of the diagonal) and shadow rays hit the surface
/// they leave (measured at 80x80: balls-4, whose objects span 34, moved
/// 3e3 from the origin, about 90 times that, blocked as many shadow rays
/// as at the origin, within 1.5 % of the exact count; moved 1e4, about
/// 300 times, 4.4 % too many).
pub const MAX_MAGNITUDE_PER_SIZE: f64 = 100.0;

/// The most vertices of a polygon it splits into triangles: ear clipping
/// takes time quadratic in them (measured: 40,000 vertices 3.2 s), and a
/// scene may hold polygons of up to 2^20.
pub const MAX_CLIPPED_VERTICES: usize = 1 << 14;

/// Whether `embree-native` renders the scene of `objects` seen from `eye`
/// faithfully; else why not.
pub fn check_scene(objects: &[Primitive], eye: Vec3) -> Result<(), String> {
    if objects.is_empty() {
        return Ok(());
    }
    let most_vertices = objects
        .iter()
        .filter_map(|o| match o {
            Primitive::Polygon(p) => Some(p.vertices().len()),
            _ => None,
        })
        .max()
        .unwrap_or(0);
    let bounds = bounds_of(objects);
    let size = bounds.diagonal();
    let magnitude = bounds
        .min
        .abs()
        .max(bounds.max.abs())
        .max(eye.abs())
        .max_component();
    let refused = |why: String| {
        Err(format!(
            "embree-native (f32) cannot render this scene faithfully: {why}; use an exact method (--accel bvh-wide, the default, or embree)"
        ))
    };
    if most_vertices > MAX_CLIPPED_VERTICES {
        refused(format!(
            "a polygon has {most_vertices} vertices, above the {MAX_CLIPPED_VERTICES} its ear clipping takes"
        ))
    } else if magnitude > MAX_MAGNITUDE {
        refused(format!(
            "its coordinates reach {magnitude:e}, above {MAX_MAGNITUDE:e}"
        ))
    } else if size < MIN_SIZE {
        refused(format!("its objects span {size:e}, below {MIN_SIZE:e}"))
    } else if magnitude > MAX_MAGNITUDE_PER_SIZE * size {
        refused(format!(
            "its coordinates reach {magnitude:e}, more than {MAX_MAGNITUDE_PER_SIZE:e} times the {size:e} its objects span (f32 hit points would be rounded past its surface offset)"
        ))
    } else {
        Ok(())
    }
}

/// The cones of the cone geometry, in primitive order.
type Cones = Vec<Cone>;

/// Intersects lane `lane` of a callback's rays with `cone`; on a hit, moves
/// `tfar` to it and, for the intersect query (`hit`), records the ids.
///
/// # Safety
/// `lanes` is the callback's ray structure.
unsafe fn cone_lane(cone: &Cone, lanes: Lanes, lane: usize, hit: Option<(u32, u32)>) {
    let field = |f: usize| *lanes.at(f, lane) as f64;
    let origin = Vec3::new(
        field(Lanes::ORG),
        field(Lanes::ORG + 1),
        field(Lanes::ORG + 2),
    );
    let dir = Vec3::new(
        field(Lanes::DIR),
        field(Lanes::DIR + 1),
        field(Lanes::DIR + 2),
    );
    let ray = Ray::along_unit(origin, dir, field(Lanes::TNEAR), field(Lanes::TFAR));
    if let Some(t) = cone.intersect(&ray) {
        match hit {
            Some((geometry, primitive)) => {
                *lanes.at(Lanes::TFAR, lane) = t as f32;
                *(lanes.at(Lanes::GEOM_ID, lane) as *mut u32) = geometry;
                *(lanes.at(Lanes::PRIM_ID, lane) as *mut u32) = primitive;
            }
            None => *lanes.at(Lanes::TFAR, lane) = f32::NEG_INFINITY,
        }
    }
}

/// # Safety
/// Called by Embree for the cone geometry, whose user data is `UserData<Cones>`.
unsafe extern "C" fn cone_intersect(args: *const sys::RTCIntersectFunctionNArguments) {
    let args = &*args;
    let cones = &(*(args.geometryUserPtr as *const UserData<Cones>)).data;
    let lanes = Lanes::new(args.rayhit, args.N);
    let ids = Some((args.geomID, args.primID));
    lanes.each_valid(args.valid, |lane| {
        cone_lane(&cones[args.primID as usize], lanes, lane, ids)
    });
}

/// # Safety
/// As [`cone_intersect`].
unsafe extern "C" fn cone_occluded(args: *const sys::RTCOccludedFunctionNArguments) {
    let args = &*args;
    let cones = &(*(args.geometryUserPtr as *const UserData<Cones>)).data;
    let lanes = Lanes::new(args.ray, args.N);
    lanes.each_valid(args.valid, |lane| {
        cone_lane(&cones[args.primID as usize], lanes, lane, None)
    });
}

/// Embree's own primitives over a scene.
pub struct EmbreeNative<'s> {
    objects: &'s [Primitive],
    /// `None` for a scene without objects; released before `cones`.
    scene: Option<CommittedScene>,
    /// Per geometry id, the object of each primitive.
    owners: Vec<Vec<u32>>,
    /// The cone geometry's boxes and cones (boxed, so that they stay put).
    cones: Box<UserData<Cones>>,
    options: NativeOptions,
    /// The least `tnear` of a ray that leaves a surface.
    surface_offset: f32,
    triangles: usize,
    build_seconds: f64,
}

impl<'s> EmbreeNative<'s> {
    pub fn new(objects: &'s [Primitive], options: NativeOptions) -> EmbreeNative<'s> {
        let start = Instant::now();
        let mut spheres: Vec<([f32; 4], u32)> = Vec::new();
        let mut vertices: Vec<[f32; 3]> = Vec::new();
        let mut triangles: Vec<([u32; 3], u32)> = Vec::new();
        let mut cones = Box::new(UserData {
            boxes: Vec::new(),
            data: Cones::new(),
        });
        let mut cone_owners = Vec::new();
        for (index, object) in objects.iter().enumerate() {
            let index = index as u32;
            match object {
                Primitive::Sphere(s) => {
                    let (c, r) = (s.centre, s.radius as f32);
                    spheres.push(([c.x as f32, c.y as f32, c.z as f32, r], index));
                }
                Primitive::Polygon(p) => {
                    let first = vertices.len() as u32;
                    let v = p.vertices();
                    vertices.extend(v.iter().map(|v| [v.x as f32, v.y as f32, v.z as f32]));
                    triangles.extend(p.triangles().into_iter().map(|[a, b, c]| {
                        let corner = |i: usize| first + i as u32;
                        ([corner(a), corner(b), corner(c)], index)
                    }));
                }
                Primitive::Cone(c) => {
                    cones.boxes.push(super::outward_bounds(&c.bounds()));
                    cones.data.push(c.clone());
                    cone_owners.push(index);
                }
            }
        }
        let mut geometries = Vec::new();
        let mut owners = Vec::new();
        // SAFETY: Embree copies the buffers made by rtcSetNewGeometryBuffer
        // into its own storage; `cones` outlives the scene, boxed.
        unsafe {
            if !spheres.is_empty() {
                let geometry = sys::rtcNewGeometry(device(), sys::RTCGeometryType::SPHERE_POINT);
                let (points, sphere_owners): (Vec<[f32; 4]>, Vec<u32>) =
                    spheres.into_iter().unzip();
                let (kind, format) = (sys::RTCBufferType::VERTEX, sys::RTCFormat::FLOAT4);
                set_buffer(geometry, kind, format, &points);
                geometries.push(geometry);
                owners.push(sphere_owners);
            }
            if !triangles.is_empty() {
                let geometry = sys::rtcNewGeometry(device(), sys::RTCGeometryType::TRIANGLE);
                let (kind, format) = (sys::RTCBufferType::VERTEX, sys::RTCFormat::FLOAT3);
                set_buffer(geometry, kind, format, &vertices);
                let (corners, triangle_owners): (Vec<[u32; 3]>, Vec<u32>) =
                    triangles.iter().copied().unzip();
                let (kind, format) = (sys::RTCBufferType::INDEX, sys::RTCFormat::UINT3);
                set_buffer(geometry, kind, format, &corners);
                geometries.push(geometry);
                owners.push(triangle_owners);
            }
            if !cones.data.is_empty() {
                geometries.push(user_geometry(
                    &cones,
                    Some(cone_intersect),
                    Some(cone_occluded),
                ));
                owners.push(cone_owners);
            }
        }
        let scene = (!geometries.is_empty()).then(|| {
            // SAFETY: as above.
            unsafe { CommittedScene::commit(&geometries, options.quality, false) }
        });
        let diagonal = bounds_of(objects).diagonal();
        EmbreeNative {
            objects,
            scene,
            owners,
            cones,
            options,
            surface_offset: (diagonal * SURFACE_OFFSET) as f32,
            triangles: triangles.len(),
            build_seconds: start.elapsed().as_secs_f64(),
        }
    }

    /// The object of a hit's ids, `None` for no hit.
    fn owner(&self, geometry: u32, primitive: u32) -> Option<u32> {
        self.owners
            .get(geometry as usize)
            .and_then(|o| o.get(primitive as usize))
            .copied()
    }
}

/// Gives `geometry` a buffer holding a copy of `data`.
///
/// # Safety
/// `T` must be the layout of `format`.
unsafe fn set_buffer<T: Copy>(
    geometry: sys::RTCGeometry,
    kind: sys::RTCBufferType,
    format: sys::RTCFormat,
    data: &[T],
) {
    let size = std::mem::size_of::<T>();
    let buffer = sys::rtcSetNewGeometryBuffer(geometry, kind, 0, format, size, data.len());
    check("allocate a geometry buffer");
    std::slice::from_raw_parts_mut(buffer as *mut T, data.len()).copy_from_slice(data);
}

/// Embree's ray for `ray`, in f32, starting at least `surface_offset` past
/// its origin when it leaves a surface.
fn embree_ray(ray: &Ray, surface_offset: f32) -> sys::RTCRay {
    let tnear = ray.t_min as f32;
    sys::RTCRay {
        org_x: ray.origin.x as f32,
        org_y: ray.origin.y as f32,
        org_z: ray.origin.z as f32,
        tnear: if tnear > 0.0 {
            tnear.max(surface_offset)
        } else {
            tnear
        },
        dir_x: ray.dir.x as f32,
        dir_y: ray.dir.y as f32,
        dir_z: ray.dir.z as f32,
        time: 0.0,
        tfar: ray.t_max as f32,
        mask: u32::MAX,
        id: 0,
        flags: 0,
    }
}

/// A packet's mask of valid lanes, aligned as Embree requires (to the
/// packet's size in bytes, at most 64).
#[repr(C, align(64))]
struct Valid<const N: usize>([i32; N]);

/// One packet query of `N` lanes: fills the structure of arrays from
/// `rays`, traces it, reads the hits back.
macro_rules! packet {
    ($self:ident, $rays:ident, $hits:ident, $n:literal, $ty:ident, $intersect:ident) => {{
        // SAFETY: an all-zero packet is valid plain data.
        let mut packet: sys::$ty = unsafe { std::mem::zeroed() };
        let mut valid = Valid([0i32; $n]);
        for (lane, ray) in $rays.iter().enumerate() {
            let r = embree_ray(ray, $self.surface_offset);
            let p = &mut packet.ray;
            (p.org_x[lane], p.org_y[lane], p.org_z[lane]) = (r.org_x, r.org_y, r.org_z);
            (p.dir_x[lane], p.dir_y[lane], p.dir_z[lane]) = (r.dir_x, r.dir_y, r.dir_z);
            (p.tnear[lane], p.tfar[lane], p.mask[lane]) = (r.tnear, r.tfar, u32::MAX);
            packet.hit.geomID[lane] = u32::MAX;
            valid.0[lane] = -1;
        }
        let mut context = context(true);
        if let Some(scene) = &$self.scene {
            // SAFETY: a committed scene, a valid packet and mask.
            unsafe { sys::$intersect(valid.0.as_ptr(), scene.0, &mut context, &mut packet) };
        }
        for (lane, hit) in $hits.iter_mut().enumerate() {
            *hit = $self
                .owner(packet.hit.geomID[lane], packet.hit.primID[lane])
                .map(|object| Hit {
                    t: packet.ray.tfar[lane] as f64,
                    object,
                });
        }
    }};
}

impl Accelerator for EmbreeNative<'_> {
    fn surface_offset(&self) -> f64 {
        self.surface_offset as f64
    }

    fn intersect(&self, ray: &Ray, _counters: &mut RayCounters) -> Option<Hit> {
        let scene = self.scene.as_ref()?;
        let mut rayhit = sys::RTCRayHit {
            ray: embree_ray(ray, self.surface_offset),
            hit: NO_HIT,
        };
        let mut context = context(false);
        // SAFETY: a committed scene and a valid ray.
        unsafe { sys::rtcIntersect1(scene.0, &mut context, &mut rayhit) };
        self.owner(rayhit.hit.geomID, rayhit.hit.primID)
            .map(|object| Hit {
                t: rayhit.ray.tfar as f64,
                object,
            })
    }

    /// Embree's occlusion query does not say which object blocks:
    /// [`UNNAMED`].
    fn occluder(&self, ray: &Ray, _counters: &mut RayCounters) -> Option<u32> {
        let Some(scene) = &self.scene else {
            return None;
        };
        let mut embree = embree_ray(ray, self.surface_offset);
        let mut context = context(false);
        // SAFETY: a committed scene and a valid ray.
        unsafe { sys::rtcOccluded1(scene.0, &mut context, &mut embree) };
        (embree.tfar == f32::NEG_INFINITY).then_some(UNNAMED)
    }

    fn block(&self) -> (u32, u32) {
        self.options.packet.block()
    }

    fn intersect_block(&self, rays: &[Ray], hits: &mut [Option<Hit>], counters: &mut RayCounters) {
        match rays.len() {
            1 => hits[0] = self.intersect(&rays[0], counters),
            2..=4 => packet!(self, rays, hits, 4, RTCRayHit4, rtcIntersect4),
            5..=8 => packet!(self, rays, hits, 8, RTCRayHit8, rtcIntersect8),
            _ => packet!(self, rays, hits, 16, RTCRayHit16, rtcIntersect16),
        }
    }

    fn structure(&self) -> serde_json::Value {
        let count = |kind: &str| {
            self.objects
                .iter()
                .filter(|o| o.kind_name() == kind)
                .count()
        };
        serde_json::json!({
            "objects": self.objects.len(),
            "embree": {
                "spheres": count("spheres"),
                "triangles": self.triangles,
                "cones_as_user_geometry": self.cones.data.len(),
                "build_quality": self.options.quality.name(),
                "scene_flags": "none",
                "primary_packet": self.options.packet.name(),
            },
            "build_seconds": self.build_seconds,
            // Embree's own memory is not reported by its API.
            "bytes": self.cones.boxes.len() * std::mem::size_of::<sys::RTCBounds>(),
        })
    }
}
