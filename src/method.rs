//! Methods as compositions: a primary-visibility stage (primary rays one by
//! one, or in beams through an octree) and a ray-by-ray accelerator for
//! every other ray (shadow, reflected, refracted). This is the registry the
//! command line and the benchmarks build methods from, by name.
//!
//! Names: an accelerator's own name (`bvh-sah`, `octree-links`, ...) is
//! that accelerator for every ray, primary rays included (`rays+NAME` says
//! the same); `beam+NAME` traces primary rays in beams and every other ray
//! through `NAME`; `beam` alone is the paper's configuration, `beam` with
//! `octree-links` (its T.Haces).
//!
//! Invariants: every method is exact (each query's answer is brute force's,
//! [`crate::accel`], [`crate::visibility`]); rays that beams hand over go
//! through the method's accelerator when it is exact, from the eye, and
//! otherwise walk the beams' own octree from the cell where they were
//! handed over (`embree-native`, inexact, is never handed primary rays);
//! when the accelerator is that very walk (the same octree options and
//! neighbour finder), it is built once and serves both.

use crate::accel::octree::OctreeOptions;
use crate::accel::{AccelKind, AccelSpec, Accelerator, Hit};
use crate::beam::{BeamNeighbours, BeamOptions, BeamTracer};
use crate::geometry::Primitive;
use crate::math::Vec3;
use crate::sampling::{SampleGrid, Tile};
use crate::stats::TraceStats;
use crate::visibility::{PrimaryVisibility, RayByRay, SampleTrace};
use serde_json::json;

/// How primary rays are traced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PrimaryKind {
    /// One by one through the method's accelerator.
    Rays,
    /// In beams through an octree (the paper's T.Haces).
    Beam,
}

impl PrimaryKind {
    pub fn name(&self) -> &'static str {
        match self {
            PrimaryKind::Rays => "rays",
            PrimaryKind::Beam => "beam",
        }
    }

    /// The primary stage of `render`, `hits` and `stats` when none is asked
    /// for, with `accel` for the other rays, for an image of `samples`
    /// primary samples (the whole image's, whatever region is rendered;
    /// `stats`: the scene's own resolution at 1 spp) of a scene of `objects`
    /// objects: with `bvh-wide`, beams when there are at least
    /// [`BEAM_SAMPLES_PER_OBJECT`] samples per object and rays otherwise;
    /// with any other accelerator, beams. Beams pay for their octree and
    /// camera view per object and save per sample; with fewer samples per
    /// object than that, build and primary visibility took longer with
    /// beams than with the rays of `bvh-wide` (`docs/design/defaults.md`,
    /// "Beams or rays"), the only accelerator the rule was measured with.
    /// Both are exact, so the image is the same either way.
    pub fn default_for(accel: AccelKind, samples: u64, objects: usize) -> PrimaryKind {
        if accel != AccelKind::BvhWide
            || samples >= BEAM_SAMPLES_PER_OBJECT.saturating_mul(objects as u64)
        {
            PrimaryKind::Beam
        } else {
            PrimaryKind::Rays
        }
    }
}

/// Fewest primary samples per object for which the default traces primary
/// rays in beams ([`PrimaryKind::default_for`]).
pub const BEAM_SAMPLES_PER_OBJECT: u64 = 16;

/// A method by name: its primary stage and its accelerator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MethodName {
    pub primary: PrimaryKind,
    pub accel: AccelKind,
}

impl MethodName {
    /// Primary rays one by one through `accel`, like every other ray.
    pub const fn rays(accel: AccelKind) -> MethodName {
        MethodName {
            primary: PrimaryKind::Rays,
            accel,
        }
    }

    /// Primary rays in beams, every other ray through `accel`.
    pub const fn beam(accel: AccelKind) -> MethodName {
        MethodName {
            primary: PrimaryKind::Beam,
            accel,
        }
    }

    /// The paper's beam method (T.Haces): beams, and octree-links for the
    /// rest, on the beams' own octree.
    pub const PAPER_BEAM: MethodName = MethodName::beam(AccelKind::OctreeLinks);

    /// The default of `render`, `hits` and `stats` (with rays instead of
    /// beams for few samples per object, [`PrimaryKind::default_for`]), and a row of
    /// the bench's paper matrix: the fastest exact combination by
    /// measurement, beams and the wide BVH (`docs/design/defaults.md`, "The
    /// default method").
    pub const DEFAULT: MethodName = MethodName::beam(AccelKind::BvhWide);

    /// Every ray-by-ray method, then the paper's beam method, then beams
    /// with each other accelerator.
    pub fn all() -> Vec<MethodName> {
        let mut all: Vec<MethodName> = AccelKind::all().iter().map(|&k| Self::rays(k)).collect();
        all.push(Self::PAPER_BEAM);
        all.extend(
            AccelKind::all()
                .iter()
                .filter(|&&k| k != AccelKind::OctreeLinks)
                .map(|&k| Self::beam(k)),
        );
        all
    }
}

impl std::fmt::Display for MethodName {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self.primary {
            PrimaryKind::Rays => f.write_str(self.accel.name()),
            PrimaryKind::Beam if *self == MethodName::PAPER_BEAM => f.write_str("beam"),
            PrimaryKind::Beam => write!(f, "beam+{}", self.accel.name()),
        }
    }
}

impl std::str::FromStr for MethodName {
    type Err = String;
    fn from_str(s: &str) -> Result<MethodName, String> {
        if s == "beam" {
            return Ok(MethodName::PAPER_BEAM);
        }
        let (primary, accel) = match s.split_once('+') {
            Some(("beam", accel)) => (PrimaryKind::Beam, accel),
            Some(("rays", accel)) => (PrimaryKind::Rays, accel),
            Some((primary, _)) => {
                return Err(format!(
                    "unknown primary stage '{primary}' in '{s}', expected rays or beam"
                ))
            }
            None => (PrimaryKind::Rays, s),
        };
        let accel = accel
            .parse::<AccelKind>()
            .map_err(|e| format!("{e}; or beam (the paper's beam method), or beam+ACCELERATOR"))?;
        Ok(MethodName { primary, accel })
    }
}

/// A method with the options of its parts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Method {
    /// The accelerator of the rays the primary stage does not trace.
    pub accel: AccelSpec,
    /// The beam tracer's options, when primary rays go in beams.
    pub beam: Option<BeamOptions>,
}

impl Method {
    /// The method `name` with every part's default options.
    pub fn of(name: MethodName) -> Method {
        Method {
            accel: AccelSpec::of(name.accel),
            beam: (name.primary == PrimaryKind::Beam).then(BeamOptions::default),
        }
    }

    pub fn name(&self) -> MethodName {
        MethodName {
            primary: match self.beam {
                Some(_) => PrimaryKind::Beam,
                None => PrimaryKind::Rays,
            },
            accel: self.accel.kind(),
        }
    }

    /// Sets the build rule of every octree of the method (the accelerator's
    /// and the beams').
    pub fn set_octree(&mut self, set: impl Fn(&mut OctreeOptions)) {
        if let Some(octree) = self.accel.octree_mut() {
            set(octree);
        }
        if let Some(beam) = &mut self.beam {
            set(&mut beam.octree);
        }
    }

    /// Whether the accelerator is the beams' own octree walk.
    fn accel_is_beam_walk(&self) -> bool {
        let Some(beam) = &self.beam else {
            return false;
        };
        match (self.accel, beam.neighbours) {
            (AccelSpec::OctreeLinks(o), BeamNeighbours::Links)
            | (AccelSpec::OctreeSamet(o), BeamNeighbours::Samet)
            | (AccelSpec::OctreeRoot(o), BeamNeighbours::Root) => o == beam.octree,
            _ => false,
        }
    }

    /// Whether the method renders the scene of `objects` seen from `eye`
    /// faithfully, else why not: every exact method does; `embree-native`
    /// not beyond the scales its `f32` arithmetic holds
    /// ([`crate::accel::embree::check_native_scene`]).
    #[cfg_attr(not(feature = "embree"), allow(unused_variables))]
    pub fn check(&self, objects: &[Primitive], eye: Vec3) -> Result<(), String> {
        match self.accel {
            #[cfg(feature = "embree")]
            AccelSpec::EmbreeNative(_) => crate::accel::embree::check_native_scene(objects, eye),
            _ => Ok(()),
        }
    }

    /// Builds the method's structures over `objects`.
    pub fn build<'s>(&self, objects: &'s [Primitive]) -> Composed<'s> {
        let parts = match self.beam {
            None => Parts::Rays(self.accel.build(objects)),
            Some(options) => Parts::Beam {
                tracer: Box::new(BeamTracer::new(objects, options)),
                accel: (!self.accel_is_beam_walk()).then(|| self.accel.build(objects)),
            },
        };
        Composed {
            name: self.name(),
            parts,
        }
    }
}

/// A built method: primary visibility (it implements
/// [`PrimaryVisibility`]) and the accelerator for the other rays.
pub struct Composed<'s> {
    name: MethodName,
    parts: Parts<'s>,
}

enum Parts<'s> {
    /// Every ray through one accelerator.
    Rays(Box<dyn Accelerator + 's>),
    /// Beams, and an accelerator for the other rays: `None` when the beams'
    /// own octree walk serves as that accelerator.
    Beam {
        tracer: Box<BeamTracer<'s>>,
        accel: Option<Box<dyn Accelerator + 's>>,
    },
}

impl<'s> Composed<'s> {
    pub fn name(&self) -> MethodName {
        self.name
    }

    /// The accelerator of every ray the primary stage does not trace.
    pub fn accel(&self) -> &dyn Accelerator {
        match &self.parts {
            Parts::Rays(accel)
            | Parts::Beam {
                accel: Some(accel), ..
            } => &**accel,
            Parts::Beam {
                tracer,
                accel: None,
            } => tracer.walk(),
        }
    }

    /// The beam tracer, when primary rays go in beams.
    pub fn beam(&self) -> Option<&BeamTracer<'s>> {
        match &self.parts {
            Parts::Rays(_) => None,
            Parts::Beam { tracer, .. } => Some(tracer),
        }
    }

    /// The structure report of `octobeam stats`: the accelerator's, with
    /// the method's name, the beam tracer's report (octree, links, cells,
    /// camera view) under `beam`, and in `bytes` all the memory the method
    /// holds, a shared octree counted once.
    pub fn structure(&self) -> serde_json::Value {
        let mut report = self.accel().structure();
        let bytes_of = |r: &serde_json::Value| r.get("bytes").and_then(|b| b.as_u64()).unwrap_or(0);
        let accel_bytes = bytes_of(&report);
        if let Some(map) = report.as_object_mut() {
            map.insert("method".into(), json!(self.name.to_string()));
            if let Parts::Beam { tracer, accel } = &self.parts {
                let beam_report = tracer.structure();
                let shared = accel.is_none();
                let total = bytes_of(&beam_report) + if shared { 0 } else { accel_bytes };
                map.insert("accel_bytes".into(), json!(accel_bytes));
                map.insert("accel_is_beam_walk".into(), json!(shared));
                map.insert("beam".into(), beam_report);
                map.insert("bytes".into(), json!(total));
            }
        }
        report
    }
}

impl PrimaryVisibility for Composed<'_> {
    fn first_hits(
        &self,
        grid: &SampleGrid,
        tile: &Tile,
        hits: &mut [Option<Hit>],
        stats: &mut TraceStats,
        traces: Option<&mut [SampleTrace]>,
    ) {
        match &self.parts {
            Parts::Beam { tracer, accel } => {
                // Only an exact accelerator may finish primary rays.
                let handoff = accel.as_deref().filter(|_| self.name.accel.is_exact());
                tracer.first_hits_handing_to(handoff, grid, tile, hits, stats, traces)
            }
            Parts::Rays(accel) => {
                RayByRay { accel: &**accel }.first_hits(grid, tile, hits, stats, traces)
            }
        }
    }
}
