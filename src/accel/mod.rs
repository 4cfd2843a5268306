//! The accelerator interface and the registry of methods by name.
//!
//! An accelerator answers the two queries of pbrt's aggregates: the closest
//! hit ([`Accelerator::intersect`]) and whether anything blocks a segment
//! ([`Accelerator::occluded`]). Invariant of every implementation: the
//! closest hit is the one of brute force, object and `t` to the bit, ties in
//! `t` going to the lower object index; `occluded` is true exactly when brute
//! force finds some hit in `(t_min, t_max)`.

mod brute;
mod bvh;
pub mod octree;

pub use brute::BruteForce;
pub use bvh::{BvhReport, GoldsmithSalmonBvh, InsertionOrder, SahBvh};

use crate::math::Ray;
use crate::scene::Scene;
use crate::stats::RayCounters;

/// The first object a ray meets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the unit ray.
    pub t: f64,
    /// The object's ordinal in file order.
    pub object: u32,
}

impl Hit {
    /// Whether `self` comes before `other`: smaller `t`, ties to the lower index.
    #[inline]
    pub fn is_before(&self, other: &Hit) -> bool {
        self.t < other.t || (self.t == other.t && self.object < other.object)
    }

    /// The earlier of two optional hits.
    #[inline]
    pub fn earliest(a: Option<Hit>, b: Option<Hit>) -> Option<Hit> {
        match (a, b) {
            (Some(x), Some(y)) => Some(if y.is_before(&x) { y } else { x }),
            (x, None) => x,
            (None, y) => y,
        }
    }
}

/// A spatial index over a scene's objects.
pub trait Accelerator: Send + Sync {
    /// The closest hit in `(ray.t_min, ray.t_max)`.
    fn intersect(&self, ray: &Ray, counters: &mut RayCounters) -> Option<Hit>;
    /// Whether any object is hit in `(ray.t_min, ray.t_max)`; stops at the first.
    fn occluded(&self, ray: &Ray, counters: &mut RayCounters) -> bool;
    /// The structure report of `octobeam stats`, as a JSON object.
    fn structure(&self) -> serde_json::Value;
    /// The method's own primary-visibility stage (the beam tracer), when it
    /// has one; otherwise primary rays go one by one through `intersect`
    /// ([`crate::visibility::primary_of`]).
    fn primary_visibility(&self) -> Option<&dyn crate::visibility::PrimaryVisibility> {
        None
    }
}

/// The acceleration methods, by the names the command line uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum AccelKind {
    /// Every ray against every object (Whitted 1980); the reference.
    Brute,
    /// Bounding-box hierarchy built incrementally (Goldsmith & Salmon 1987),
    /// traversed nearest box first (Kay & Kajiya 1986): the paper's B.Box.
    BvhGs,
    /// Binary bounding-box hierarchy by the binned surface area heuristic
    /// (Wald 2007), traversed front to back.
    BvhSah,
}

impl AccelKind {
    pub fn name(&self) -> &'static str {
        match self {
            AccelKind::Brute => "brute",
            AccelKind::BvhGs => "bvh-gs",
            AccelKind::BvhSah => "bvh-sah",
        }
    }

    /// Every method, in the order reports list them.
    pub fn all() -> &'static [AccelKind] {
        &[AccelKind::Brute, AccelKind::BvhGs, AccelKind::BvhSah]
    }
}

impl std::fmt::Display for AccelKind {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for AccelKind {
    type Err = String;
    fn from_str(s: &str) -> Result<AccelKind, String> {
        AccelKind::all()
            .iter()
            .copied()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = AccelKind::all().iter().map(|k| k.name()).collect();
                format!(
                    "unknown accelerator '{s}', expected one of: {}",
                    names.join(", ")
                )
            })
    }
}

/// Options of the structures' builders.
#[derive(Clone, Debug)]
pub struct BuildOptions {
    /// Order in which `bvh-gs` inserts the objects. Default: shuffled with
    /// seed 1, as Goldsmith & Salmon advise: file order is a little better on
    /// the small balls-4 but worse on teapot-6 and tetra-6, and on the 600k
    /// spheres of balls-6 it builds a tree 9980 deep with 7 times the cost.
    pub insertion_order: InsertionOrder,
    /// Bins per axis of the `bvh-sah` build (clamped to 2..=32).
    pub sah_bins: u32,
}

impl Default for BuildOptions {
    fn default() -> BuildOptions {
        BuildOptions {
            insertion_order: InsertionOrder::Shuffled { seed: 1 },
            sah_bins: 16,
        }
    }
}

/// Builds the accelerator `kind` over `scene`'s objects.
pub fn build<'s>(
    kind: AccelKind,
    scene: &'s Scene,
    options: &BuildOptions,
) -> Box<dyn Accelerator + 's> {
    match kind {
        AccelKind::Brute => Box::new(BruteForce::new(&scene.objects)),
        AccelKind::BvhGs => Box::new(GoldsmithSalmonBvh::new(
            &scene.objects,
            options.insertion_order,
        )),
        AccelKind::BvhSah => Box::new(SahBvh::new(&scene.objects, options.sah_bins)),
    }
}
