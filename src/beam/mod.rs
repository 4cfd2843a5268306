//! The beam tracer: primary rays traced in beams through the octree (the
//! paper's "T.Haces", its "Cuadro 1", after Heckbert & Hanrahan 1984),
//! generalised to any camera as in `beam-design.md`.
//!
//! A beam is a convex polygon in screen space plus the samples it carries:
//! implicitly all samples inside the polygon, or a bit mask of them
//! ([`mask`]: after an occupied cell, the samples still unfinished; or, once
//! the polygon has become small, the few samples it holds). When a masked
//! beam splits, each piece keeps the samples inside it (a scan-line fill of
//! the piece gated by the mask, [`scan`]) and shrinks to their bounding box;
//! a piece left with no sample ends. Each screen tile starts as one beam: in
//! the cell holding the eye when the eye is inside the root box, otherwise
//! through each front face of the root, split by the cells on that face.
//! Beams travel through [`cells`], a cut of the octree: its leaves (the
//! paper), or the largest nodes holding at most `cell_objects` objects. In a
//! cell:
//!
//! - *occupied*: the cell's objects are taken nearest first, and each is
//!   tested by the beam's samples inside its screen rectangle and silhouette
//!   whose best hit is not already nearer than its box nor on that object
//!   ([`culling`]); a sample is finished once its best hit lies in the cell; if fewer than `threshold` samples remain they are traced
//!   one by one through the octree, otherwise the beam goes on carrying just
//!   them;
//! - *then, or if empty*: the beam is clipped by the footprint of every face
//!   it can leave through ([`footprint`]); each piece goes to the
//!   equal-or-larger neighbour across that face (Samet's method or links), or
//!   is split again by the faces of the smaller cells behind it
//!   (Sutherland–Hodgman, [`convex`]).
//!
//! Exactness (the invariant: for every sample the first hit of brute force,
//! object and `t` to the bit). Sample membership is conservative (polygons
//! grown by a tiny `eps`), so near a shared edge a sample may ride in two
//! beams but never in none; every hit recorded is a real intersection of the
//! sample's own ray, and a sample's result is the earliest over every beam
//! that carried it (min-`t` merge, ties to the lower index). The copy that
//! follows the ray's true path visits every cell the ray crosses up to its
//! first hit; a cell holds every object of the leaves inside it, object
//! boxes are grown by the octree's margin and every culling test is
//! conservative, so that copy tests the brute-force hit's object; no copy
//! can find an earlier one. A sample that another visit already tested
//! against a cell is not tested there again.

pub mod cells;
pub mod convex;
pub mod culling;
pub mod footprint;
pub mod mask;
pub mod scan;

use crate::accel::octree::{
    exit_face, Face, LeafToLeaf, NeighbourFinder, NeighbourLinks, NodeId, Octree, NO_NODE,
};
use crate::accel::{Accelerator, Hit};
use crate::geometry::Primitive;
use crate::math::{Aabb, Ray, Vec3};
use crate::render::sampling::{SampleGrid, Tile};
use crate::scene::Camera;
use crate::stats::{RayCounters, TraceStats};
use crate::visibility::{PrimaryVisibility, SampleTrace};
use cells::BeamCells;
use convex::{ConvexPolygon, Point};
use culling::{CameraView, Coverage};
use footprint::{can_exit_through, exit_sign, Footprint};
use mask::SampleMask;
use scan::{samples_inside, TileLattice};
use std::rc::Rc;
use std::sync::OnceLock;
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
    /// Below this many unfinished samples after an occupied cell, trace them
    /// one by one. Default 32, chosen by instruction counts (callgrind) of
    /// primary visibility over balls-4 and the paper's two scenes (see the
    /// README): with the default cells, 1, 8 and 32 are within 1 % of each
    /// other everywhere measured, 128 up to 22 % worse (balls-4).
    pub threshold: usize,
    pub neighbours: BeamNeighbours,
    /// Beams travel through the largest octree nodes holding at most this
    /// many distinct objects (or leaves); see [`cells`]. Default 2048, chosen
    /// by instruction counts over the same scenes at 640x480 and at 320x200
    /// with 16 spp for 64, 512, 2048 and 8192 (see the README).
    pub cell_objects: usize,
    /// A beam whose section is smaller than this many sample cells masks its samples.
    pub mask_below_cells: f64,
    /// Time the phases (enumeration, intersection, hand-off) into the counters.
    pub time_phases: bool,
}

impl Default for BeamOptions {
    fn default() -> BeamOptions {
        BeamOptions {
            threshold: 32,
            neighbours: BeamNeighbours::Links,
            cell_objects: 2048,
            mask_below_cells: 16.0,
            time_phases: false,
        }
    }
}

/// The samples a beam carries.
enum Samples {
    /// Every sample of the tile inside the polygon.
    All,
    /// These samples (all inside the polygon), shared by the pieces of a
    /// beam that did not cut it.
    Mask(Rc<SampleMask>),
}

struct Beam {
    cell: NodeId,
    polygon: ConvexPolygon,
    samples: Samples,
    /// Identifier for `--show beams`.
    id: u32,
}

/// The ray-by-ray octree traversal behind a beam tracer: it answers
/// secondary rays and finishes the primary rays a beam hands over, from
/// where the beam leaves them.
pub trait OctreeWalk: Accelerator {
    fn tree(&self) -> &Octree;
    /// The earlier of `best` and the ray's hits in the leaves from node
    /// `node` on, `node` included.
    fn trace_from(
        &self,
        node: NodeId,
        ray: &Ray,
        best: Option<Hit>,
        counters: &mut RayCounters,
    ) -> Option<Hit>;
    /// The same from the leaf after node `node` along the ray.
    fn trace_after(
        &self,
        node: NodeId,
        ray: &Ray,
        best: Option<Hit>,
        counters: &mut RayCounters,
    ) -> Option<Hit>;
}

impl<F: NeighbourFinder> OctreeWalk for LeafToLeaf<'_, F> {
    fn tree(&self) -> &Octree {
        LeafToLeaf::tree(self)
    }

    fn trace_from(
        &self,
        node: NodeId,
        ray: &Ray,
        best: Option<Hit>,
        counters: &mut RayCounters,
    ) -> Option<Hit> {
        let tree = self.tree();
        let t_enter = tree.node(node).bounds.slab_unclipped(ray).0.max(ray.t_min);
        let leaf = tree.descend(node, ray, t_enter, &mut counters.traversal_steps);
        LeafToLeaf::trace_from(self, leaf, t_enter, ray, best, counters)
    }

    fn trace_after(
        &self,
        node: NodeId,
        ray: &Ray,
        best: Option<Hit>,
        counters: &mut RayCounters,
    ) -> Option<Hit> {
        let tree = self.tree();
        let Some((t_exit, face)) = exit_face(&tree.node(node).bounds, ray) else {
            return best;
        };
        counters.neighbour_lookups += 1;
        match self
            .finder()
            .next_leaf(tree, node, face, ray, t_exit, counters)
        {
            Some(next) => LeafToLeaf::trace_from(self, next, t_exit, ray, best, counters),
            None => best,
        }
    }
}

/// Primary visibility by beams through an octree; secondary rays, and the
/// primary rays handed over, go ray by ray through `walk` on the same octree.
pub struct BeamTracer<'a> {
    objects: &'a [Primitive],
    walk: Box<dyn OctreeWalk + 'a>,
    /// Links for the beams' own neighbour finding, when they use links.
    links: Option<NeighbourLinks>,
    cells: BeamCells,
    options: BeamOptions,
    /// The objects seen from the first camera asked for.
    view: OnceLock<CameraView>,
}

/// A beam's stay in an occupied cell: the cell, its box, the visit's number
/// in the tile and the beam's identifier.
struct Visit {
    cell: NodeId,
    bounds: Aabb,
    /// Whether the beam can leave the cell into another one (else finished
    /// samples need not be told apart).
    leads_on: bool,
    number: u32,
    id: u32,
}

/// The last cell a sample was tested in, and the number of that visit.
#[derive(Clone, Copy)]
struct Tested {
    cell: NodeId,
    visit: u32,
}

/// One of the visited cell's objects: its index, shape and the distance of
/// its box from the eye.
struct Candidate<'a> {
    index: u32,
    object: &'a Primitive,
    near: f64,
}

/// The per-sample arrays and stacks of a tile's traversal, kept per thread
/// from tile to tile (fresh ones cost page faults at every tile).
#[derive(Default)]
struct TileScratch {
    points: Vec<Point>,
    directions: Vec<Vec3>,
    tested: Vec<Tested>,
    pending: SampleMask,
    stack: Vec<Beam>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<TileScratch> = Default::default();
}

/// Everything one tile's traversal works with: the grid and tile, the
/// membership tolerance, the objects as the camera sees them, each sample's
/// screen point, best hit so far and last cell tested, the stack of pending
/// beams and the counters.
struct TileTrace<'g> {
    grid: &'g SampleGrid,
    /// The objects seen from the grid's camera.
    view: &'g CameraView,
    lattice: TileLattice<'g>,
    eps: f64,
    /// Area of one sample cell on the screen.
    cell_area: f64,
    points: Vec<Point>,
    /// Each sample's unit ray direction (made once per tile: most samples
    /// need it two or more times, to test objects and to leave cells).
    directions: Vec<Vec3>,
    best: &'g mut [Option<Hit>],
    /// The last cell whose objects each sample was tested against, and in
    /// which visit.
    tested: Vec<Tested>,
    /// Visits to occupied cells so far.
    visits: u32,
    /// Room for the samples still to test in the current visit.
    pending: SampleMask,
    stack: Vec<Beam>,
    stats: &'g mut TraceStats,
    /// Per-sample costs and beams, when asked for.
    traces: Option<&'g mut [SampleTrace]>,
    /// Identifier of the next beam created.
    next_id: u32,
}

impl TileTrace<'_> {
    fn new_beam(&mut self, cell: NodeId, polygon: ConvexPolygon, samples: Samples) {
        self.stats.beam.beams_created += 1;
        self.next_id = self.next_id.wrapping_add(1);
        self.stack.push(Beam {
            cell,
            polygon,
            samples,
            id: self.next_id,
        });
    }

    /// Charges `cost` to sample `s` and marks it as carried by beam `id`.
    fn trace(&mut self, s: usize, cost: u64, id: u32) {
        if let Some(traces) = self.traces.as_deref_mut() {
            traces[s].cost = traces[s]
                .cost
                .saturating_add(cost.min(u32::MAX as u64) as u32);
            traces[s].beam = id;
        }
    }

    /// The primary ray of sample `s`.
    #[inline]
    fn ray(&self, s: usize) -> Ray {
        self.grid.camera.primary_ray_along(self.directions[s])
    }
    /// Sample `s`, of tile row `row`, against the visited cell's object `candidate`: whether
    /// `s` stays pending for the cell's later objects (not once its best hit
    /// is nearer than the object's box). `coverage` says where its ray
    /// passes, asked only when the object can still matter. A sample is
    /// finished, and leaves `mask`, once its best hit lies in the cell, so
    /// before the ray leaves it (the point rounded within far less than the
    /// octree's margin, and every object within the margin of the cell is
    /// one of its own); such a hit is on one of the cell's objects, so this
    /// is seen when that object is tested, or skipped as the best one.
    #[inline]
    fn test_sample(
        &mut self,
        mask: &mut SampleMask,
        visit: &Visit,
        candidate: &Candidate,
        row: u32,
        s: usize,
        coverage: impl FnOnce(&Self) -> Coverage,
    ) -> bool {
        let o = candidate.index;
        if self.best[s].is_some_and(|hit| hit.t < candidate.near) {
            return false;
        }
        // Another visit to this cell already tested the sample against all
        // of its objects (leaving the visit's pending samples only by this
        // distance test, which stays true).
        let tested = &mut self.tested[s];
        if tested.cell != visit.cell {
            *tested = Tested {
                cell: visit.cell,
                visit: visit.number,
            };
        } else if tested.visit != visit.number {
            self.stats.beam.samples_tested_again += 1;
            return false;
        }
        if self.best[s].is_none_or(|hit| hit.object != o) {
            let coverage = coverage(self);
            if coverage == Coverage::Outside {
                return true;
            }
            self.stats.primary.intersection_tests += 1;
            self.trace(s, 1, visit.id);
            let hit_t = if coverage == Coverage::Inside {
                candidate.object.intersect_inside_outline(
                    self.grid.camera.eye,
                    self.directions[s],
                    Camera::PRIMARY_RANGE,
                )
            } else {
                candidate.object.intersect(&self.ray(s))
            };
            let Some(t) = hit_t else {
                return true;
            };
            self.best[s] = Hit::earliest(self.best[s], Some(Hit { t, object: o }));
        }
        let eye = self.grid.camera.eye;
        if visit.leads_on
            && self.best[s]
                .is_some_and(|hit| visit.bounds.contains(eye + self.directions[s] * hit.t))
        {
            mask.remove(row, s);
        }
        true
    }

    /// `polygon` cut to the bounding rectangle of the samples of `mask`.
    fn shrink(&self, polygon: ConvexPolygon, mask: &SampleMask) -> ConvexPolygon {
        let Some((columns, rows)) = mask.bounds() else {
            return polygon;
        };
        let (lo, hi) = self.lattice.rectangle_of(columns, rows);
        let eps = self.eps;
        polygon.clip_all(
            ConvexPolygon::rectangle(lo.0 - eps, lo.1 - eps, hi.0 + eps, hi.1 + eps).edges(),
        )
    }

    /// The samples inside `polygon` among those of `samples`.
    fn inside(&self, polygon: &ConvexPolygon, samples: &Samples) -> SampleMask {
        let within = match samples {
            Samples::All => None,
            Samples::Mask(mask) => Some(mask.as_ref()),
        };
        samples_inside(&self.lattice, &self.points, polygon, self.eps, within)
    }

    /// The same, counting the samples enumerated from the lattice (those of
    /// a beam that carried all its samples implicitly).
    fn enumerate(&mut self, polygon: &ConvexPolygon, samples: &Samples) -> SampleMask {
        let mask = self.inside(polygon, samples);
        if matches!(samples, Samples::All) {
            self.stats.beam.samples_enumerated += mask.count() as u64;
        }
        mask
    }

    /// Starts a phase timer when phases are timed.
    fn timer(&self, options: &BeamOptions) -> Option<Instant> {
        options.time_phases.then(Instant::now)
    }
}

/// Adds the time since `start` (if timing) to `total`.
fn stop_timer(start: Option<Instant>, total: &mut u64) {
    if let Some(start) = start {
        *total += start.elapsed().as_nanos() as u64;
    }
}

impl<'a> BeamTracer<'a> {
    /// A beam tracer over the octree of `walk` (built over `objects`).
    pub fn new(
        objects: &'a [Primitive],
        walk: Box<dyn OctreeWalk + 'a>,
        options: BeamOptions,
    ) -> BeamTracer<'a> {
        let links = (options.neighbours == BeamNeighbours::Links)
            .then(|| NeighbourLinks::build(walk.tree()));
        let cells = BeamCells::new(walk.tree(), options.cell_objects);
        BeamTracer {
            objects,
            walk,
            links,
            cells,
            options,
            view: OnceLock::new(),
        }
    }

    fn tree(&self) -> &Octree {
        self.walk.tree()
    }

    /// The objects seen from `camera`, made once for the first camera
    /// asked for; `None` for any other camera.
    fn view_for(&self, camera: &Camera) -> Option<&CameraView> {
        let view = self
            .view
            .get_or_init(|| CameraView::new(camera, self.objects, self.tree(), &self.cells));
        view.is_for(camera).then_some(view)
    }

    /// The equal-or-larger neighbour of cell `cell` across `face`: the cell
    /// holding it, or a node above the cut to enter.
    fn neighbour(&self, cell: NodeId, face: Face, stats: &mut TraceStats) -> Option<NodeId> {
        stats.beam.neighbour_lookups += 1;
        stats.primary.neighbour_lookups += 1;
        let node = match &self.links {
            Some(links) => links.neighbour(cell, face),
            None => self
                .tree()
                .neighbour_samet(cell, face, &mut stats.primary.levels_climbed),
        }?;
        Some(self.cells.cell_of(node).unwrap_or(node))
    }

    /// Pushes a beam into `cell` with the part of `samples` inside `polygon`
    /// (all of them when `uncut`: the polygon is the one they were masked
    /// in); a small section masks its samples, a masked beam shrinks to
    /// their bounding box, and a beam with fewer than `threshold` samples
    /// hands them over (none: it ends).
    fn push(
        &self,
        t: &mut TileTrace,
        cell: NodeId,
        polygon: ConvexPolygon,
        samples: &Samples,
        uncut: bool,
    ) {
        match samples {
            Samples::Mask(parent) if uncut => {
                t.new_beam(cell, polygon, Samples::Mask(Rc::clone(parent)));
                return;
            }
            Samples::All if polygon.area() >= self.options.mask_below_cells * t.cell_area => {
                t.new_beam(cell, polygon, Samples::All);
                return;
            }
            _ => {}
        }
        let mask = t.enumerate(&polygon, samples);
        if mask.count() < self.options.threshold.max(1) {
            self.hand_off(t, &mask, cell, false, t.next_id);
            return;
        }
        let polygon = t.shrink(polygon, &mask);
        t.new_beam(cell, polygon, Samples::Mask(Rc::new(mask.trimmed())));
    }

    /// Sends `polygon` into `node` through its face `face`: to the node itself if it is a cell, else, level by
    /// level, into the children on that face whose face rectangle the beam
    /// meets (a split when it meets several).
    fn enter(
        &self,
        t: &mut TileTrace,
        node: NodeId,
        face: Face,
        polygon: ConvexPolygon,
        samples: &Samples,
        uncut: bool,
    ) {
        // Entering through `face`, the rays move away from it.
        let sign = -exit_sign(face);
        let n = self.tree().node(node);
        if self.cells.is_cell(node) {
            self.push(t, node, polygon, samples, uncut);
            return;
        }
        let axis_bit = 1usize << face.axis();
        let mut pieces = 0;
        for octant in (0..8).filter(|&o| (o & axis_bit != 0) == face.positive()) {
            let child = n.child(octant);
            let bounds = self.tree().node(child).bounds;
            let piece =
                Footprint::new(&t.grid.camera, &bounds, face, sign).clip_to_rectangle(&polygon);
            if !piece.is_empty() {
                pieces += 1;
                let uncut = uncut && piece == polygon;
                self.enter(t, child, face, piece, samples, uncut);
            }
        }
        t.stats.beam.splits += (pieces as u64).saturating_sub(1);
    }

    /// The initial beams of the tile.
    fn start(&self, t: &mut TileTrace) {
        let (camera, tile, k) = (&t.grid.camera, t.lattice.tile, t.grid.k);
        let (x0, y0) = camera.lattice_point(tile.a0 as f64, tile.b0 as f64, k);
        let (x1, y1) = camera.lattice_point(tile.a1 as f64, tile.b1 as f64, k);
        let screen = ConvexPolygon::rectangle(x0, y1, x1, y0);
        let root = self.tree().root();
        if root.bounds.contains(camera.eye) {
            let leaf = self.tree().leaf_at_point(camera.eye);
            let cell = self.cells.cell_of(leaf).expect("every leaf lies in a cell");
            self.push(t, cell, screen, &Samples::All, false);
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
            let piece = Footprint::new(&t.grid.camera, &root.bounds, face, sign).clip(&screen);
            if !piece.is_empty() {
                self.enter(t, 0, face, piece, &Samples::All, false);
            }
        }
    }

    /// Tests the beam's samples against its occupied cell; returns the
    /// samples still unfinished.
    fn test_samples(&self, t: &mut TileTrace, beam: Beam) -> SampleMask {
        let timer = t.timer(&self.options);
        let mut mask = match beam.samples {
            Samples::All => t.enumerate(&beam.polygon, &Samples::All),
            Samples::Mask(mask) => Rc::try_unwrap(mask).unwrap_or_else(|shared| (*shared).clone()),
        };
        stop_timer(timer, &mut t.stats.beam.enumeration_nanos);
        let timer = t.timer(&self.options);
        if t.traces.is_some() {
            mask.for_each(|s| t.trace(s, 1, beam.id));
        }
        let cell = beam.cell;
        // Each object, nearest first, is tested only by the samples inside
        // its screen rectangle whose best hit is not nearer than its box.
        let view = t.view;
        // The samples still to test in this visit: a sample leaves once its
        // best hit is nearer than the next object's box (then than all the
        // rest, nearer first), or once found tested here in another visit.
        let mut pending = std::mem::take(&mut t.pending);
        pending.clone_from(&mask);
        let mut pending_count = pending.count();
        t.visits += 1;
        let bounds = self.tree().node(cell).bounds;
        let root = self.tree().root().bounds;
        let leads_on = Face::ALL.into_iter().any(|face| {
            let a = face.axis();
            can_exit_through(&t.grid.camera, &bounds, face)
                && if face.positive() {
                    bounds.max[a] < root.max[a]
                } else {
                    bounds.min[a] > root.min[a]
                }
        });
        let visit = Visit {
            cell,
            number: t.visits,
            bounds,
            leads_on,
            id: beam.id,
        };
        let regular = t.grid.jitter_seed.is_none();
        let width = t.lattice.tile.width();
        let (lo, hi) = beam.polygon.bounds();
        for &o in self.cells.objects_in(&view.by_distance, cell) {
            if pending_count == 0 {
                break;
            }
            let rect = view.rectangles[o as usize];
            if rect.max.0 < lo.0 - t.eps
                || rect.min.0 > hi.0 + t.eps
                || rect.max.1 < lo.1 - t.eps
                || rect.min.1 > hi.1 + t.eps
            {
                continue;
            }
            let (Some(columns), Some(rows)) = (
                t.lattice.columns_meeting(rect.min.0, rect.max.0),
                t.lattice.rows_meeting(rect.min.1, rect.max.1),
            ) else {
                continue;
            };
            let candidate = Candidate {
                index: o,
                object: &self.objects[o as usize],
                near: view.near[o as usize],
            };
            let Some((first, last)) = pending.held_rows_in(rows) else {
                continue;
            };
            for row in first..=last {
                if !regular {
                    // Jittered: each sample's own point against the silhouette.
                    pending_count -= pending.retain_in((row, row), columns, |s| {
                        t.test_sample(&mut mask, &visit, &candidate, row, s, |t| {
                            let p = t.points[s];
                            if rect.contains(p) {
                                view.coverage(o as usize, p)
                            } else {
                                Coverage::Outside
                            }
                        })
                    });
                    continue;
                }
                // Regular: a row's samples share one y, so the silhouette
                // cuts the row once.
                let y = t.points[(row * width) as usize].1;
                let (maybe, inside) = view.row_spans(o as usize, y);
                let Some(columns) = t.lattice.columns_meeting(maybe.0, maybe.1) else {
                    continue;
                };
                let inside = t.lattice.columns_within(inside.0, inside.1);
                pending_count -= pending.retain_in((row, row), columns, |s| {
                    let column = s as u32 - row * width;
                    t.test_sample(&mut mask, &visit, &candidate, row, s, |_| {
                        if inside.is_some_and(|(a, b)| a <= column && column <= b) {
                            Coverage::Inside
                        } else {
                            Coverage::Unsure
                        }
                    })
                });
            }
        }
        t.pending = pending;
        stop_timer(timer, &mut t.stats.beam.intersection_nanos);
        mask
    }

    /// Marks the samples of a beam piece that leaves the scene as carried by
    /// beam `id` (for `--show beams`).
    fn mark_leaving(&self, t: &mut TileTrace, piece: &ConvexPolygon, samples: &Samples, id: u32) {
        t.inside(piece, samples).for_each(|s| t.trace(s, 0, id));
    }

    /// Finishes these samples one by one, from `cell` (or from the leaf
    /// after it, when the samples were already tested against it).
    fn hand_off(
        &self,
        t: &mut TileTrace,
        samples: &SampleMask,
        cell: NodeId,
        tested: bool,
        id: u32,
    ) {
        let timer = t.timer(&self.options);
        samples.for_each(|s| {
            t.stats.beam.rays_handed_off += 1;
            let ray = t.ray(s);
            let counters = &mut t.stats.primary;
            let before = counters.intersection_tests + counters.traversal_steps;
            t.best[s] = if tested {
                self.walk.trace_after(cell, &ray, t.best[s], counters)
            } else {
                self.walk.trace_from(cell, &ray, t.best[s], counters)
            };
            let cost = counters.intersection_tests + counters.traversal_steps - before;
            t.trace(s, cost, id);
        });
        stop_timer(timer, &mut t.stats.beam.handoff_nanos);
    }
}

impl Accelerator for BeamTracer<'_> {
    fn intersect(&self, ray: &Ray, counters: &mut RayCounters) -> Option<Hit> {
        self.walk.intersect(ray, counters)
    }

    fn occluded(&self, ray: &Ray, counters: &mut RayCounters) -> bool {
        self.walk.occluded(ray, counters)
    }

    fn structure(&self) -> serde_json::Value {
        let mut report = self.walk.structure();
        if let Some(map) = report.as_object_mut() {
            map.insert("beam_threshold".into(), self.options.threshold.into());
            let neighbours = match self.options.neighbours {
                BeamNeighbours::Samet => "samet",
                BeamNeighbours::Links => "links",
            };
            map.insert("beam_neighbours".into(), neighbours.into());
        }
        report
    }

    fn primary_visibility(&self) -> Option<&dyn PrimaryVisibility> {
        Some(self)
    }
}

impl PrimaryVisibility for BeamTracer<'_> {
    fn first_hits(
        &self,
        grid: &SampleGrid,
        tile: &Tile,
        hits: &mut [Option<Hit>],
        stats: &mut TraceStats,
        traces: Option<&mut [SampleTrace]>,
    ) {
        let timer = self.options.time_phases.then(Instant::now);
        let n = tile.len();
        let (x0, y0) = grid
            .camera
            .lattice_point(tile.a0 as f64, tile.b0 as f64, grid.k);
        let cell = grid.camera.pitch / grid.k as f64;
        hits.fill(None);
        let own_view;
        let view = match self.view_for(&grid.camera) {
            Some(view) => view,
            None => {
                own_view = CameraView::new(&grid.camera, self.objects, self.tree(), &self.cells);
                &own_view
            }
        };
        let mut scratch = SCRATCH.take();
        grid.screen_points_into(tile, &mut scratch.points);
        scratch.directions.clear();
        scratch.directions.extend(
            scratch
                .points
                .iter()
                .map(|&(x, y)| grid.camera.primary_direction(x, y)),
        );
        scratch.tested.clear();
        scratch.tested.resize(
            n,
            Tested {
                cell: NO_NODE,
                visit: 0,
            },
        );
        let mut t = TileTrace {
            grid,
            view,
            lattice: TileLattice::new(grid, tile),
            eps: 1e-9 * x0.abs().max(y0.abs()).max(1.0),
            cell_area: cell * cell,
            points: scratch.points,
            directions: scratch.directions,
            best: hits,
            tested: scratch.tested,
            visits: 0,
            pending: scratch.pending,
            stack: scratch.stack,
            stats,
            traces,
            next_id: tile.a0.wrapping_mul(7919) ^ tile.b0.wrapping_mul(104_729),
        };
        self.start(&mut t);
        while let Some(beam) = t.stack.pop() {
            t.stats.beam.leaves_visited += 1;
            t.stats.primary.leaves_visited += 1;
            t.stats.primary.traversal_steps += 1;
            let (cell, mut polygon, id) = (beam.cell, beam.polygon, beam.id);
            let bounds = self.tree().node(cell).bounds;
            let samples = if !self.cells.objects(cell).is_empty() {
                let unfinished = self.test_samples(&mut t, beam);
                if unfinished.count() < self.options.threshold.max(1) {
                    self.hand_off(&mut t, &unfinished, cell, true, id);
                    continue;
                }
                polygon = t.shrink(polygon, &unfinished);
                Samples::Mask(Rc::new(unfinished.trimmed()))
            } else {
                t.stats.primary.empty_leaves_visited += 1;
                beam.samples
            };
            for face in Face::ALL {
                if !can_exit_through(&grid.camera, &bounds, face) {
                    continue;
                }
                let sign = exit_sign(face);
                let piece = Footprint::new(&grid.camera, &bounds, face, sign).clip(&polygon);
                if piece.is_empty() {
                    continue;
                }
                let uncut = piece == polygon;
                match self.neighbour(cell, face, t.stats) {
                    Some(next) => self.enter(&mut t, next, face.opposite(), piece, &samples, uncut),
                    None if t.traces.is_some() => self.mark_leaving(&mut t, &piece, &samples, id),
                    None => {}
                }
            }
        }
        stop_timer(timer, &mut t.stats.beam.total_nanos);
        SCRATCH.set(TileScratch {
            points: t.points,
            directions: t.directions,
            tested: t.tested,
            pending: t.pending,
            stack: t.stack,
        });
    }
}
