//! Embree 3 (Wald, Woop, Benthin, Johnson & Ernst, "Embree: a kernel
//! framework for efficient CPU ray tracing", ACM TOG 33(4), 2014), the ray
//! tracing kernels of production renderers, as two accelerators beside
//! octobeam's own, behind the cargo feature `embree`:
//! - [`EmbreeExact`] (`embree`): Embree's BVH built over octobeam's own
//!   primitives as user geometry, whose callbacks run octobeam's f64 tests
//!   on the query's own ray; exact like every octobeam method.
//! - [`EmbreeNative`] (`embree-native`): Embree's own primitives in f32, as
//!   a user of Embree builds them (spheres as points with a radius,
//!   polygons and patches as triangles, cones as user geometry), primary
//!   rays in packets; fast and not exact.
//!
//! Bindings: the raw `embree::sys` of the `embree` crate (0.3, generated
//! for Embree 3.12, whose ABI Debian's 3.13 keeps); its safe layer has no
//! user geometry and no point geometry, so this module holds its own small
//! safe layer: one device per process ([`device`]) and committed scenes
//! ([`CommittedScene`]).
//!
//! Invariants: a scene is committed once and then only read, so queries
//! from many threads at once are Embree's documented use; the device is
//! created with `threads=1`, so that Embree's builds, like octobeam's, run
//! on one thread (its queries run on the caller's threads). An Embree error
//! (out of memory, an unsupported processor) is fatal, like a failed
//! allocation.

mod exact;
mod native;

pub use exact::EmbreeExact;
pub use native::{check_scene as check_native_scene, EmbreeNative, NativeOptions, Packet};

use crate::math::{f32_down, f32_up, Aabb};
use embree::sys;
use std::sync::OnceLock;

/// Embree's build quality (`RTC_BUILD_QUALITY_*`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Quality {
    Low,
    /// Embree's default.
    #[default]
    Medium,
    High,
}

impl Quality {
    pub fn name(self) -> &'static str {
        match self {
            Quality::Low => "low",
            Quality::Medium => "medium",
            Quality::High => "high",
        }
    }

    fn raw(self) -> sys::RTCBuildQuality {
        match self {
            Quality::Low => sys::RTCBuildQuality::LOW,
            Quality::Medium => sys::RTCBuildQuality::MEDIUM,
            Quality::High => sys::RTCBuildQuality::HIGH,
        }
    }
}

impl std::str::FromStr for Quality {
    type Err = String;
    fn from_str(s: &str) -> Result<Quality, String> {
        [Quality::Low, Quality::Medium, Quality::High]
            .into_iter()
            .find(|q| q.name() == s)
            .ok_or_else(|| format!("unknown build quality '{s}', expected low, medium or high"))
    }
}

/// The process's Embree device.
struct Device(sys::RTCDevice);

// SAFETY: an Embree device may be used from any thread (Embree's API is
// thread-safe for distinct scenes, and queries on committed scenes).
unsafe impl Send for Device {}
unsafe impl Sync for Device {}

/// The device, created on first use.
fn device() -> sys::RTCDevice {
    static DEVICE: OnceLock<Device> = OnceLock::new();
    DEVICE
        .get_or_init(|| {
            // SAFETY: a NUL-terminated configuration string.
            let raw = unsafe { sys::rtcNewDevice(c"threads=1".as_ptr()) };
            assert!(
                !raw.is_null(),
                "Embree could not create a device (unsupported processor or no memory)"
            );
            Device(raw)
        })
        .0
}

/// Panics with Embree's last error, if there was one.
fn check(what: &str) {
    // SAFETY: the device is valid for the whole process.
    let error = unsafe { sys::rtcGetDeviceError(device()) };
    assert!(
        error == sys::RTCError::NONE,
        "Embree failed to {what}: {error:?}"
    );
}

/// A committed Embree scene; released when dropped.
struct CommittedScene(sys::RTCScene);

// SAFETY: a committed scene is only read, and Embree supports queries on it
// from many threads at once.
unsafe impl Send for CommittedScene {}
unsafe impl Sync for CommittedScene {}

impl CommittedScene {
    /// Builds a scene of `geometries` (each committed here and attached in
    /// order, so the n-th has geometry id n) with the given build quality,
    /// robust traversal when `robust`.
    ///
    /// # Safety
    /// The geometries' buffers and user data must outlive the scene.
    unsafe fn commit(
        geometries: &[sys::RTCGeometry],
        quality: Quality,
        robust: bool,
    ) -> CommittedScene {
        let scene = sys::rtcNewScene(device());
        check("create a scene");
        sys::rtcSetSceneBuildQuality(scene, quality.raw());
        let flags = if robust {
            sys::RTCSceneFlags::ROBUST
        } else {
            sys::RTCSceneFlags::NONE
        };
        sys::rtcSetSceneFlags(scene, flags);
        for &geometry in geometries {
            sys::rtcSetGeometryBuildQuality(geometry, quality.raw());
            sys::rtcCommitGeometry(geometry);
            sys::rtcAttachGeometry(scene, geometry);
            sys::rtcReleaseGeometry(geometry);
        }
        sys::rtcCommitScene(scene);
        check("build its BVH");
        CommittedScene(scene)
    }
}

impl Drop for CommittedScene {
    fn drop(&mut self) {
        // SAFETY: the scene was created by `commit` and is released once.
        unsafe { sys::rtcReleaseScene(self.0) }
    }
}

/// A fresh intersection context (`rtcInitIntersectContext`, an inline
/// function of Embree's header).
fn context(coherent: bool) -> sys::RTCIntersectContext {
    sys::RTCIntersectContext {
        flags: sys::RTCIntersectContextFlags(u32::from(coherent)),
        filter: None,
        instID: [u32::MAX],
    }
}

/// The hit record of a ray before it hits.
const NO_HIT: sys::RTCHit = sys::RTCHit {
    Ng_x: 0.0,
    Ng_y: 0.0,
    Ng_z: 0.0,
    u: 0.0,
    v: 0.0,
    primID: u32::MAX,
    geomID: u32::MAX,
    instID: [u32::MAX],
};

/// The Embree box holding `b`: its corners rounded outward to `f32`.
fn outward_bounds(b: &Aabb) -> sys::RTCBounds {
    sys::RTCBounds {
        lower_x: f32_down(b.min.x),
        lower_y: f32_down(b.min.y),
        lower_z: f32_down(b.min.z),
        align0: 0.0,
        upper_x: f32_up(b.max.x),
        upper_y: f32_up(b.max.y),
        upper_z: f32_up(b.max.z),
        align1: 0.0,
    }
}

/// The bounds callback of user geometry: the primitive's box.
///
/// # Safety
/// Called by Embree with the user data set by [`user_geometry`] (its
/// `boxes` at the start, whatever its `T`).
unsafe extern "C" fn boxes_bounds(args: *const sys::RTCBoundsFunctionArguments) {
    let args = &*args;
    let boxes = &*(args.geometryUserPtr as *const Vec<sys::RTCBounds>);
    *args.bounds_o = boxes[args.primID as usize];
}

/// What user geometry holds: one box per primitive (read by the bounds
/// callback) and what its intersect and occluded callbacks need.
#[repr(C)]
struct UserData<T> {
    /// First, so that [`boxes_bounds`] reads it whatever `T` is.
    boxes: Vec<sys::RTCBounds>,
    data: T,
}

/// A user geometry of `user.boxes.len()` primitives.
///
/// # Safety
/// `user` must outlive the scene the geometry goes into, unmoved.
unsafe fn user_geometry<T>(
    user: &UserData<T>,
    intersect: sys::RTCIntersectFunctionN,
    occluded: sys::RTCOccludedFunctionN,
) -> sys::RTCGeometry {
    let geometry = sys::rtcNewGeometry(device(), sys::RTCGeometryType::USER);
    check("create user geometry");
    sys::rtcSetGeometryUserPrimitiveCount(geometry, user.boxes.len() as u32);
    sys::rtcSetGeometryUserData(
        geometry,
        user as *const UserData<T> as *mut std::ffi::c_void,
    );
    sys::rtcSetGeometryBoundsFunction(geometry, Some(boxes_bounds), std::ptr::null_mut());
    sys::rtcSetGeometryIntersectFunction(geometry, intersect);
    sys::rtcSetGeometryOccludedFunction(geometry, occluded);
    geometry
}

/// Where a ray of a callback lives: Embree's `RTCRayHitN`/`RTCRayN` are
/// structures of arrays of `n` lanes, field `f` of lane `i` at float `f * n + i`.
#[derive(Clone, Copy)]
struct Lanes {
    base: *mut f32,
    n: usize,
}

impl Lanes {
    fn new<T>(base: *mut T, n: u32) -> Lanes {
        Lanes {
            base: base as *mut f32,
            n: n as usize,
        }
    }

    /// Calls `f` with every lane that `valid` marks.
    ///
    /// # Safety
    /// `valid` holds `self.n` flags.
    unsafe fn each_valid(self, valid: *const i32, mut f: impl FnMut(usize)) {
        for lane in 0..self.n {
            if *valid.add(lane) != 0 {
                f(lane);
            }
        }
    }

    const ORG: usize = 0;
    const DIR: usize = 4;
    const TNEAR: usize = 3;
    const TFAR: usize = 8;
    const GEOM_ID: usize = 18;
    const PRIM_ID: usize = 17;

    /// # Safety
    /// `field` and `lane` within the structure.
    unsafe fn at(self, field: usize, lane: usize) -> *mut f32 {
        self.base.add(field * self.n + lane)
    }
}
