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
mod candidates;
pub mod grid;
pub mod octree;

pub use brute::BruteForce;
pub use bvh::{BvhReport, GoldsmithSalmonBvh, InsertionOrder, SahBvh};
pub use grid::Grid;

use crate::beam::{BeamOptions, BeamTracer, OctreeWalk};
use crate::math::Ray;
use crate::scene::Scene;
use crate::stats::RayCounters;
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
    /// Primary rays in beams through the octree (the paper's "T.Haces");
    /// other rays leaf to leaf through the same octree (`--secondary`).
    Beam,
}

/// The ray-by-ray octree method of the beam tracer's secondary rays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Secondary {
    #[value(name = "octree-links")]
    OctreeLinks,
    #[value(name = "octree-samet")]
    OctreeSamet,
    #[value(name = "octree-root")]
    OctreeRoot,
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
            AccelKind::Beam => "beam",
        }
    }

    /// Every method, in the order reports list them.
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
            AccelKind::Beam,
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

/// Options of the structures' builders.
#[derive(Clone, Debug)]
pub struct BuildOptions {
    /// The octree's build rule (every octree method).
    pub octree: OctreeOptions,
    /// Test each object at most once per ray even when it sits in several
    /// leaves or cells (octree and grid methods).
    pub mailbox: bool,
    /// The grid's cells per axis; `None` for about `grid_lambda` cells per object.
    pub grid_resolution: Option<[u32; 3]>,
    /// Cells per object of the grid when its resolution is not given.
    pub grid_lambda: f64,
    /// Order in which `bvh-gs` inserts the objects. Default: shuffled with
    /// seed 1, as Goldsmith & Salmon advise: file order is a little better on
    /// the small balls-4 but worse on teapot-6 and tetra-6, and on the 600k
    /// spheres of balls-6 it builds a tree 9980 deep with 7 times the cost.
    pub insertion_order: InsertionOrder,
    /// Bins per axis of the `bvh-sah` build (clamped to 2..=32).
    pub sah_bins: u32,
    /// The beam tracer's options.
    pub beam: BeamOptions,
    /// How the beam tracer traces secondary and handed-over rays.
    pub secondary: Secondary,
}

impl Default for BuildOptions {
    fn default() -> BuildOptions {
        BuildOptions {
            octree: OctreeOptions::default(),
            mailbox: DEFAULT_MAILBOX,
            grid_resolution: None,
            grid_lambda: grid::DEFAULT_LAMBDA,
            insertion_order: InsertionOrder::Shuffled { seed: 1 },
            sah_bins: 16,
            beam: BeamOptions::default(),
            secondary: Secondary::OctreeLinks,
        }
    }
}

/// Whether mailboxing is on by default (chosen by measurement; see the
/// `candidates` module).
pub const DEFAULT_MAILBOX: bool = true;

/// Builds the accelerator `kind` over `scene`'s objects.
pub fn build<'s>(
    kind: AccelKind,
    scene: &'s Scene,
    options: &BuildOptions,
) -> Box<dyn Accelerator + 's> {
    let objects = &scene.objects;
    let tree = || octree::Octree::build(objects, options.octree);
    let mailbox = options.mailbox;
    match kind {
        AccelKind::Brute => Box::new(BruteForce::new(objects)),
        AccelKind::OctreeRoot => Box::new(LeafToLeaf::new(objects, tree(), RootDescent, mailbox)),
        AccelKind::OctreeSamet => Box::new(LeafToLeaf::new(objects, tree(), SametParent, mailbox)),
        AccelKind::OctreeLinks => {
            let tree = tree();
            let links = NeighbourLinks::build(&tree);
            Box::new(LeafToLeaf::new(objects, tree, links, mailbox))
        }
        AccelKind::OctreeRevelles => Box::new(Revelles::new(objects, tree(), mailbox)),
        AccelKind::Grid => Box::new(Grid::build(
            objects,
            options.grid_resolution,
            options.grid_lambda,
            mailbox,
        )),
        AccelKind::BvhGs => Box::new(GoldsmithSalmonBvh::new(objects, options.insertion_order)),
        AccelKind::BvhSah => Box::new(SahBvh::new(objects, options.sah_bins)),
        AccelKind::Beam => {
            let tree = tree();
            let walk: Box<dyn OctreeWalk + 's> = match options.secondary {
                Secondary::OctreeLinks => {
                    let links = NeighbourLinks::build(&tree);
                    Box::new(LeafToLeaf::new(objects, tree, links, mailbox))
                }
                Secondary::OctreeSamet => {
                    Box::new(LeafToLeaf::new(objects, tree, SametParent, mailbox))
                }
                Secondary::OctreeRoot => {
                    Box::new(LeafToLeaf::new(objects, tree, RootDescent, mailbox))
                }
            };
            Box::new(BeamTracer::new(objects, walk, options.beam))
        }
    }
}
