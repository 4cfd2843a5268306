//! Ray-by-ray accelerators: the interface, the structures, and how to build
//! one by name with its own options ([`AccelSpec`]).
//!
//! An accelerator answers the two queries of pbrt's aggregates: the closest
//! hit ([`Accelerator::intersect`]) and whether anything blocks a segment
//! ([`Accelerator::occluded`]). Invariant of every implementation: the
//! closest hit is the one of brute force, object and `t` to the bit, ties in
//! `t` going to the lower object index; `occluded` is true exactly when brute
//! force finds some hit in `(t_min, t_max)`. The one exception, by design,
//! is `embree-native` (the `embree` feature), Embree in its own f32
//! ([`AccelKind::is_exact`]).

mod brute;
pub mod bvh;
mod candidates;
#[cfg(feature = "embree")]
pub mod embree;
pub mod grid;
pub mod light_buffer;
pub mod octree;
pub(crate) mod query;
pub mod shadow_beam;

pub use brute::BruteForce;
pub use bvh::{BvhReport, GoldsmithSalmonBvh, InsertionOrder, SahBvh, SahOptions, WideOptions};
pub use grid::Grid;

use crate::geometry::Primitive;
use crate::math::Ray;
use crate::stats::RayCounters;
use grid::GridOptions;
use octree::{LeafToLeaf, NeighbourLinks, OctreeOptions, Revelles, RootDescent, SametParent};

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

/// The blocker [`Accelerator::occluder`] reports when it cannot name it.
pub const UNNAMED: u32 = u32::MAX;

/// A spatial index over a scene's objects.
pub trait Accelerator: Send + Sync {
    /// The closest hit in `(ray.t_min, ray.t_max)`.
    fn intersect(&self, ray: &Ray, counters: &mut RayCounters) -> Option<Hit>;
    /// An object hit in `(ray.t_min, ray.t_max)`, if any: the first found
    /// (the search stops there), or [`UNNAMED`] from an accelerator that
    /// finds blockers without saying which.
    fn occluder(&self, ray: &Ray, counters: &mut RayCounters) -> Option<u32>;
    /// Whether any object is hit in `(ray.t_min, ray.t_max)`.
    fn occluded(&self, ray: &Ray, counters: &mut RayCounters) -> bool {
        self.occluder(ray, counters).is_some()
    }
    /// The block of samples `(width, height)` whose primary rays
    /// [`Accelerator::intersect_block`] takes at once: `(1, 1)` for an
    /// accelerator that traces rays one by one.
    fn block(&self) -> (u32, u32) {
        (1, 1)
    }
    /// How far past a surface a ray leaving it must start when the surface
    /// point comes from this accelerator's hit: 0 for an exact accelerator
    /// (the scene's own [`crate::scene::Scene::ray_offset`] suffices), more
    /// for one whose hits are only `f32`-precise. Shading starts its shadow
    /// and secondary rays at the larger of the two, so that every shadow
    /// stage, not only this accelerator's own queries, sees the same rays.
    fn surface_offset(&self) -> f64 {
        0.0
    }
    /// The closest hit of each ray of a block (at most `block()`'s area of
    /// them, neighbouring samples): one by one unless the accelerator has
    /// packets.
    fn intersect_block(&self, rays: &[Ray], hits: &mut [Option<Hit>], counters: &mut RayCounters) {
        for (ray, hit) in rays.iter().zip(hits) {
            *hit = self.intersect(ray, counters);
        }
    }
    /// The structure report of `octobeam stats`, as a JSON object.
    fn structure(&self) -> serde_json::Value;
}

/// The ray-by-ray accelerators, by the names the command line uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum AccelKind {
    /// Every ray against every object (Whitted 1980); the reference.
    Brute,
    /// Octree, leaf to leaf; the next leaf by descending from the root just
    /// past the exit point (Glassner 1984).
    OctreeRoot,
    /// Octree, leaf to leaf; the neighbour by Samet's common-ancestor method
    /// (Samet 1989), then a descent: the paper's "Samet-Estándar".
    OctreeSamet,
    /// Octree, leaf to leaf; the neighbour by precomputed links (Endl &
    /// Sommer 1994), then a descent: the paper's "Samet-Net".
    OctreeLinks,
    /// Octree, top-down parametric traversal with the next-node table
    /// (Revelles, Ureña & Lastra 2000).
    OctreeRevelles,
    /// Uniform grid, 3D-DDA (Amanatides & Woo 1987).
    Grid,
    /// Bounding-box hierarchy built incrementally (Goldsmith & Salmon 1987),
    /// traversed nearest box first (Kay & Kajiya 1986): the paper's B.Box.
    BvhGs,
    /// Binary bounding-box hierarchy by the binned surface area heuristic
    /// (Wald 2007), traversed front to back.
    BvhSah,
    /// The same collapsed into 4- or 8-wide nodes tested by SIMD
    /// (Dammertz et al. 2008; Wald et al. 2008).
    BvhWide,
    /// Embree's BVH over octobeam's own primitives, exact (the `embree`
    /// feature; Wald et al. 2014).
    #[cfg(feature = "embree")]
    Embree,
    /// Embree's own f32 primitives, packets for primary rays; not exact.
    #[cfg(feature = "embree")]
    EmbreeNative,
}

impl AccelKind {
    pub fn name(&self) -> &'static str {
        match self {
            AccelKind::Brute => "brute",
            AccelKind::OctreeRoot => "octree-root",
            AccelKind::OctreeSamet => "octree-samet",
            AccelKind::OctreeLinks => "octree-links",
            AccelKind::OctreeRevelles => "octree-revelles",
            AccelKind::Grid => "grid",
            AccelKind::BvhGs => "bvh-gs",
            AccelKind::BvhSah => "bvh-sah",
            AccelKind::BvhWide => "bvh-wide",
            #[cfg(feature = "embree")]
            AccelKind::Embree => "embree",
            #[cfg(feature = "embree")]
            AccelKind::EmbreeNative => "embree-native",
        }
    }

    /// Whether the accelerator gives brute force's answers to the bit
    /// (all do but `embree-native`).
    pub fn is_exact(&self) -> bool {
        #[cfg(feature = "embree")]
        if *self == AccelKind::EmbreeNative {
            return false;
        }
        true
    }

    /// Every accelerator, in the order reports list them.
    pub fn all() -> &'static [AccelKind] {
        &[
            AccelKind::Brute,
            AccelKind::OctreeRoot,
            AccelKind::OctreeSamet,
            AccelKind::OctreeLinks,
            AccelKind::OctreeRevelles,
            AccelKind::Grid,
            AccelKind::BvhGs,
            AccelKind::BvhSah,
            AccelKind::BvhWide,
            #[cfg(feature = "embree")]
            AccelKind::Embree,
            #[cfg(feature = "embree")]
            AccelKind::EmbreeNative,
        ]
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

/// An accelerator with its own build options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AccelSpec {
    Brute,
    OctreeRoot(OctreeOptions),
    OctreeSamet(OctreeOptions),
    OctreeLinks(OctreeOptions),
    OctreeRevelles(OctreeOptions),
    Grid(GridOptions),
    BvhGs(InsertionOrder),
    BvhSah(SahOptions),
    BvhWide(WideOptions),
    #[cfg(feature = "embree")]
    Embree(embree::Quality),
    #[cfg(feature = "embree")]
    EmbreeNative(embree::NativeOptions),
}

impl AccelSpec {
    /// `kind` with its default options.
    pub fn of(kind: AccelKind) -> AccelSpec {
        let octree = OctreeOptions::default();
        match kind {
            AccelKind::Brute => AccelSpec::Brute,
            AccelKind::OctreeRoot => AccelSpec::OctreeRoot(octree),
            AccelKind::OctreeSamet => AccelSpec::OctreeSamet(octree),
            AccelKind::OctreeLinks => AccelSpec::OctreeLinks(octree),
            AccelKind::OctreeRevelles => AccelSpec::OctreeRevelles(octree),
            AccelKind::Grid => AccelSpec::Grid(GridOptions::default()),
            AccelKind::BvhGs => AccelSpec::BvhGs(InsertionOrder::default()),
            AccelKind::BvhSah => AccelSpec::BvhSah(SahOptions::default()),
            AccelKind::BvhWide => AccelSpec::BvhWide(WideOptions::default()),
            #[cfg(feature = "embree")]
            AccelKind::Embree => AccelSpec::Embree(embree::Quality::default()),
            #[cfg(feature = "embree")]
            AccelKind::EmbreeNative => AccelSpec::EmbreeNative(embree::NativeOptions::default()),
        }
    }

    pub fn kind(&self) -> AccelKind {
        match self {
            AccelSpec::Brute => AccelKind::Brute,
            AccelSpec::OctreeRoot(_) => AccelKind::OctreeRoot,
            AccelSpec::OctreeSamet(_) => AccelKind::OctreeSamet,
            AccelSpec::OctreeLinks(_) => AccelKind::OctreeLinks,
            AccelSpec::OctreeRevelles(_) => AccelKind::OctreeRevelles,
            AccelSpec::Grid(_) => AccelKind::Grid,
            AccelSpec::BvhGs(_) => AccelKind::BvhGs,
            AccelSpec::BvhSah(_) => AccelKind::BvhSah,
            AccelSpec::BvhWide(_) => AccelKind::BvhWide,
            #[cfg(feature = "embree")]
            AccelSpec::Embree(_) => AccelKind::Embree,
            #[cfg(feature = "embree")]
            AccelSpec::EmbreeNative(_) => AccelKind::EmbreeNative,
        }
    }

    /// The octree's options, for the octree methods.
    pub fn octree(&self) -> Option<OctreeOptions> {
        match *self {
            AccelSpec::OctreeRoot(o)
            | AccelSpec::OctreeSamet(o)
            | AccelSpec::OctreeLinks(o)
            | AccelSpec::OctreeRevelles(o) => Some(o),
            _ => None,
        }
    }

    /// The same, to change.
    pub fn octree_mut(&mut self) -> Option<&mut OctreeOptions> {
        match self {
            AccelSpec::OctreeRoot(o)
            | AccelSpec::OctreeSamet(o)
            | AccelSpec::OctreeLinks(o)
            | AccelSpec::OctreeRevelles(o) => Some(o),
            _ => None,
        }
    }

    /// Builds the accelerator over `objects`.
    pub fn build<'s>(&self, objects: &'s [Primitive]) -> Box<dyn Accelerator + 's> {
        let tree = |options: &OctreeOptions| octree::Octree::build(objects, *options);
        match *self {
            AccelSpec::Brute => Box::new(BruteForce::new(objects)),
            AccelSpec::OctreeRoot(o) => {
                Box::new(LeafToLeaf::new(objects, tree(&o), RootDescent, o.mailbox))
            }
            AccelSpec::OctreeSamet(o) => {
                Box::new(LeafToLeaf::new(objects, tree(&o), SametParent, o.mailbox))
            }
            AccelSpec::OctreeLinks(o) => {
                let tree = tree(&o);
                let links = NeighbourLinks::build(&tree);
                Box::new(LeafToLeaf::new(objects, tree, links, o.mailbox))
            }
            AccelSpec::OctreeRevelles(o) => Box::new(Revelles::new(objects, tree(&o), o.mailbox)),
            AccelSpec::Grid(g) => Box::new(Grid::build(objects, g)),
            AccelSpec::BvhGs(order) => Box::new(GoldsmithSalmonBvh::new(objects, order)),
            AccelSpec::BvhSah(sah) => Box::new(SahBvh::new(objects, sah)),
            AccelSpec::BvhWide(wide) => bvh::wide::build(objects, wide),
            #[cfg(feature = "embree")]
            AccelSpec::Embree(quality) => Box::new(embree::EmbreeExact::new(objects, quality)),
            #[cfg(feature = "embree")]
            AccelSpec::EmbreeNative(options) => {
                Box::new(embree::EmbreeNative::new(objects, options))
            }
        }
    }
}
