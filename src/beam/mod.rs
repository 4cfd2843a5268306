//! The beam tracer: primary rays traced in beams through the octree (the
//! paper's "T.Haces", its "Cuadro 1", after Heckbert & Hanrahan 1984),
//! generalised to any camera as in `beam-design.md`.
//!
//! A beam is a convex polygon in screen space plus the samples it carries:
//! implicitly all samples inside the polygon, or, after an occupied leaf, an
//! explicit list of the samples still unfinished. Each screen tile starts as
//! one beam: in the leaf holding the eye when the eye is inside the root box,
//! otherwise through each front face of the root, split by the leaves on that
//! face. In a leaf:
//!
//! - *occupied*: the samples inside the polygon are enumerated (scan-line
//!   fill, [`scan`]) and each is tested against the leaf's objects; a sample is
//!   finished once its best hit lies at or before its own exit from the leaf;
//!   if fewer than `threshold` samples remain they are traced one by one,
//!   otherwise the beam goes on carrying just them;
//! - *then, or if empty*: the beam is clipped by the footprint of every face
//!   it can leave through ([`footprint`]); each piece goes to the
//!   equal-or-larger neighbour across that face (Samet's method or links), or
//!   is split again by the faces of the smaller leaves behind it
//!   (Sutherland–Hodgman, [`convex`]).
//!
//! Exactness (the invariant: for every sample the first hit of brute force,
//! object and `t` to the bit). Sample membership is conservative (polygons
//! grown by a tiny `eps`), so near a shared edge a sample may ride in two
//! beams but never in none; every hit recorded is a real intersection of the
//! sample's own ray, and a sample's result is the earliest over every beam
//! that carried it (min-`t` merge, ties to the lower index). The copy that
//! follows the ray's true path visits every leaf the ray crosses up to its
//! first hit, and object boxes are grown by the octree's margin, so that copy
//! finds the brute-force hit; no other copy can find an earlier one.

pub mod convex;
pub mod footprint;
pub mod scan;

use crate::accel::octree::{Face, NeighbourLinks, NodeId, Octree, NO_NODE};
use crate::accel::{Accelerator, Hit};
use crate::geometry::Primitive;
use crate::math::Ray;
use crate::render::sampling::{SampleGrid, Tile};
use crate::stats::TraceStats;
use crate::visibility::PrimaryVisibility;
use convex::ConvexPolygon;
use footprint::{can_exit_through, clip_to_footprint, exit_sign, face_footprint};
use std::rc::Rc;
use std::time::Instant;

/// How beams find the neighbour across a face.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BeamNeighbours {
    /// Samet's common-ancestor method, as in the paper.
    Samet,
    /// Precomputed neighbour links (Endl & Sommer 1994).
    Links,
}

/// Beam tracer options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamOptions {
    /// Below this many unfinished samples after an occupied leaf, trace them one by one.
    pub threshold: usize,
    pub neighbours: BeamNeighbours,
}

impl Default for BeamOptions {
    fn default() -> BeamOptions {
        BeamOptions {
            threshold: 8,
            neighbours: BeamNeighbours::Links,
        }
    }
}

/// The samples a beam carries.
#[derive(Clone)]
enum Samples {
    /// Every sample of the tile inside the polygon.
    All,
    /// These tile slots, where inside the polygon.
    List(Rc<Vec<u32>>),
}

struct Beam {
    leaf: NodeId,
    polygon: ConvexPolygon,
    samples: Samples,
}

/// Primary visibility by beams through an octree.
pub struct BeamTracer<'a> {
    objects: &'a [Primitive],
    tree: &'a Octree,
    links: Option<NeighbourLinks>,
    /// Finishes the rays handed over below the threshold.
    individual: &'a dyn Accelerator,
    options: BeamOptions,
}

/// Per-tile state: each sample's ray (made on first use), best hit so far,
/// and the last leaf it was tested against.
struct TileState {
    rays: Vec<Option<Ray>>,
    best: Vec<Option<Hit>>,
    last_leaf: Vec<NodeId>,
}

impl<'a> BeamTracer<'a> {
    /// A beam tracer over `tree` (built over `objects`), handing rays over to
    /// `individual`, which must be exact over the same objects.
    pub fn new(
        objects: &'a [Primitive],
        tree: &'a Octree,
        individual: &'a dyn Accelerator,
        options: BeamOptions,
    ) -> BeamTracer<'a> {
        let links =
            (options.neighbours == BeamNeighbours::Links).then(|| NeighbourLinks::build(tree));
        BeamTracer {
            objects,
            tree,
            links,
            individual,
            options,
        }
    }

    fn neighbour(&self, leaf: NodeId, face: Face, stats: &mut TraceStats) -> Option<NodeId> {
        stats.beam.neighbour_lookups += 1;
        stats.primary.neighbour_lookups += 1;
        match &self.links {
            Some(links) => links.neighbour(leaf, face),
            None => self
                .tree
                .neighbour_samet(leaf, face, &mut stats.primary.levels_climbed),
        }
    }

    /// Sends `polygon` into `node` through its face `face` (crossed in
    /// direction `sign`): to the node itself if it is a leaf, else split by
    /// the faces of its leaves on that face.
    #[allow(clippy::too_many_arguments)]
    fn enter(
        &self,
        grid: &SampleGrid,
        node: NodeId,
        face: Face,
        sign: f64,
        polygon: ConvexPolygon,
        samples: &Samples,
        stack: &mut Vec<Beam>,
        stats: &mut TraceStats,
    ) {
        if self.tree.node(node).is_leaf() {
            stats.beam.beams_created += 1;
            stack.push(Beam {
                leaf: node,
                polygon,
                samples: samples.clone(),
            });
            return;
        }
        let mut leaves = Vec::new();
        self.tree.leaves_on_face(node, face, &mut leaves);
        let before = stack.len();
        for leaf in leaves {
            let bounds = self.tree.node(leaf).bounds;
            let piece = polygon.clip_all(&face_footprint(&grid.camera, &bounds, face, sign)[1..]);
            if !piece.is_empty() {
                stack.push(Beam {
                    leaf,
                    polygon: piece,
                    samples: samples.clone(),
                });
            }
        }
        let pieces = (stack.len() - before) as u64;
        stats.beam.beams_created += pieces;
        stats.beam.splits += pieces.saturating_sub(1);
    }

    /// The initial beams of a tile.
    fn start(&self, grid: &SampleGrid, tile: &Tile, stack: &mut Vec<Beam>, stats: &mut TraceStats) {
        let camera = &grid.camera;
        let (x0, y0) = camera.lattice_point(tile.a0 as f64, tile.b0 as f64, grid.k);
        let (x1, y1) = camera.lattice_point(tile.a1 as f64, tile.b1 as f64, grid.k);
        let screen = ConvexPolygon::rectangle(x0, y1, x1, y0);
        let root = self.tree.root();
        if root.bounds.contains(camera.eye) {
            stats.beam.beams_created += 1;
            stack.push(Beam {
                leaf: self.tree.leaf_at_point(camera.eye),
                polygon: screen,
                samples: Samples::All,
            });
            return;
        }
        for face in Face::ALL {
            let a = face.axis();
            let outside = if face.positive() {
                camera.eye[a] > root.bounds.max[a]
            } else {
                camera.eye[a] < root.bounds.min[a]
            };
            if !outside {
                continue;
            }
            let sign = -exit_sign(face);
            let piece =
                clip_to_footprint(&screen, &face_footprint(camera, &root.bounds, face, sign));
            if !piece.is_empty() {
                self.enter(grid, 0, face, sign, piece, &Samples::All, stack, stats);
            }
        }
    }

    /// Tests the beam's samples against an occupied leaf; returns the slots
    /// still unfinished.
    fn test_samples(
        &self,
        grid: &SampleGrid,
        tile: &Tile,
        beam: &Beam,
        eps: f64,
        state: &mut TileState,
        stats: &mut TraceStats,
    ) -> Vec<u32> {
        let timer = Instant::now();
        let mut found: Vec<u32> = Vec::new();
        match &beam.samples {
            Samples::All => scan::for_each_sample(grid, tile, &beam.polygon, eps, |a, b, _| {
                found.push(tile.slot(a, b) as u32)
            }),
            Samples::List(list) => found.extend(list.iter().copied().filter(|&slot| {
                let (a, b) = (tile.a0 + slot % tile.width(), tile.b0 + slot / tile.width());
                beam.polygon.contains_widened(grid.screen_point(a, b), eps)
            })),
        }
        let timer = split_timer(timer, &mut stats.beam.enumeration_nanos);
        stats.beam.samples_enumerated += found.len() as u64;
        let node = self.tree.node(beam.leaf);
        let objects = self.tree.objects(beam.leaf);
        found.retain(|&slot| {
            let s = slot as usize;
            let ray = *state.rays[s].get_or_insert_with(|| {
                let (a, b) = (tile.a0 + slot % tile.width(), tile.b0 + slot / tile.width());
                grid.ray(a, b)
            });
            if state.last_leaf[s] == beam.leaf {
                stats.beam.samples_tested_again += 1;
            } else {
                state.last_leaf[s] = beam.leaf;
                stats.primary.intersection_tests += objects.len() as u64;
                for &o in objects {
                    if let Some(t) = self.objects[o as usize].intersect(&ray) {
                        state.best[s] = Hit::earliest(state.best[s], Some(Hit { t, object: o }));
                    }
                }
            }
            let (_, t_exit) = node.bounds.slab_unclipped(&ray);
            !state.best[s].is_some_and(|h| h.t <= t_exit)
        });
        split_timer(timer, &mut stats.beam.intersection_nanos);
        found
    }

    /// Finishes `slots` one by one.
    fn hand_off(&self, slots: &[u32], state: &mut TileState, stats: &mut TraceStats) {
        let timer = Instant::now();
        stats.beam.rays_handed_off += slots.len() as u64;
        for &slot in slots {
            let s = slot as usize;
            if let Some(ray) = &state.rays[s] {
                let hit = self.individual.intersect(ray, &mut stats.primary);
                state.best[s] = Hit::earliest(state.best[s], hit);
            }
        }
        split_timer(timer, &mut stats.beam.handoff_nanos);
    }
}

/// Adds the time since `start` to `total` and returns a fresh start.
fn split_timer(start: Instant, total: &mut u64) -> Instant {
    let now = Instant::now();
    *total += (now - start).as_nanos() as u64;
    now
}

impl PrimaryVisibility for BeamTracer<'_> {
    fn first_hits(
        &self,
        grid: &SampleGrid,
        tile: &Tile,
        hits: &mut [Option<Hit>],
        stats: &mut TraceStats,
    ) {
        let n = tile.len();
        let mut state = TileState {
            rays: vec![None; n],
            best: vec![None; n],
            last_leaf: vec![NO_NODE; n],
        };
        let (x0, y0) = grid
            .camera
            .lattice_point(tile.a0 as f64, tile.b0 as f64, grid.k);
        let eps = 1e-9 * x0.abs().max(y0.abs()).max(1.0);
        let mut stack = Vec::new();
        self.start(grid, tile, &mut stack, stats);
        while let Some(beam) = stack.pop() {
            stats.beam.leaves_visited += 1;
            stats.primary.leaves_visited += 1;
            stats.primary.traversal_steps += 1;
            let node = *self.tree.node(beam.leaf);
            let samples = if node.object_count > 0 {
                let unfinished = self.test_samples(grid, tile, &beam, eps, &mut state, stats);
                if unfinished.len() < self.options.threshold {
                    self.hand_off(&unfinished, &mut state, stats);
                    continue;
                }
                Samples::List(Rc::new(unfinished))
            } else {
                stats.primary.empty_leaves_visited += 1;
                beam.samples
            };
            for face in Face::ALL {
                if !can_exit_through(&grid.camera, &node.bounds, face) {
                    continue;
                }
                let sign = exit_sign(face);
                let piece = clip_to_footprint(
                    &beam.polygon,
                    &face_footprint(&grid.camera, &node.bounds, face, sign),
                );
                if piece.is_empty() {
                    continue;
                }
                if let Some(next) = self.neighbour(beam.leaf, face, stats) {
                    self.enter(
                        grid,
                        next,
                        face.opposite(),
                        sign,
                        piece,
                        &samples,
                        &mut stack,
                        stats,
                    );
                }
            }
        }
        hits.copy_from_slice(&state.best);
    }
}
