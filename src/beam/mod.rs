//! The beam tracer: primary rays traced in beams through the octree (the
//! paper's "T.Haces", its "Cuadro 1", after Heckbert & Hanrahan 1984),
//! generalised to any camera as in `beam-design.md`.
//!
//! A beam is a convex polygon in screen space plus the samples it carries:
//! implicitly all samples inside the polygon, or an explicit list (after an
//! occupied leaf, the samples still unfinished; or, once the polygon has
//! become small, the few samples it holds). A list is split among the pieces
//! of a beam when the beam splits, each piece keeping the samples inside it
//! and shrinking to their bounding box; a piece left with no sample ends. Each screen tile starts as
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
use convex::{ConvexPolygon, Point};
use footprint::{can_exit_through, exit_sign, Footprint};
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
    /// Below this many unfinished samples after an occupied leaf, trace them
    /// one by one. Default 32, chosen by instruction counts (callgrind) of
    /// primary visibility at 320x240 over balls-4, teapot-6 and the paper's
    /// two scenes for thresholds 1, 4, 8, 32 and 10^6: 32 is best or within
    /// 3% of best on each (see the README).
    pub threshold: usize,
    pub neighbours: BeamNeighbours,
    /// A beam whose section is smaller than this many sample cells lists its samples.
    pub list_below_cells: f64,
    /// Time the phases (enumeration, intersection, hand-off) into the counters.
    pub time_phases: bool,
}

impl Default for BeamOptions {
    fn default() -> BeamOptions {
        BeamOptions {
            threshold: 32,
            neighbours: BeamNeighbours::Links,
            list_below_cells: 16.0,
            time_phases: false,
        }
    }
}

/// The samples a beam carries.
enum Samples {
    /// Every sample of the tile inside the polygon.
    All,
    /// These tile slots (all inside the polygon), shared by the pieces of a
    /// beam that did not cut it.
    List(Rc<Vec<u32>>),
}

struct Beam {
    leaf: NodeId,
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
    /// The earlier of `best` and the ray's hits in the leaves from `leaf`
    /// on, `leaf` included.
    fn trace_from(
        &self,
        leaf: NodeId,
        ray: &Ray,
        best: Option<Hit>,
        counters: &mut RayCounters,
    ) -> Option<Hit>;
    /// The same from the leaf after `leaf` along the ray.
    fn trace_after(
        &self,
        leaf: NodeId,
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
        leaf: NodeId,
        ray: &Ray,
        best: Option<Hit>,
        counters: &mut RayCounters,
    ) -> Option<Hit> {
        let t_enter = self
            .tree()
            .node(leaf)
            .bounds
            .slab_unclipped(ray)
            .0
            .max(ray.t_min);
        LeafToLeaf::trace_from(self, leaf, t_enter, ray, best, counters)
    }

    fn trace_after(
        &self,
        leaf: NodeId,
        ray: &Ray,
        best: Option<Hit>,
        counters: &mut RayCounters,
    ) -> Option<Hit> {
        let tree = self.tree();
        let Some((t_exit, face)) = exit_face(&tree.node(leaf).bounds, ray) else {
            return best;
        };
        counters.neighbour_lookups += 1;
        match self
            .finder()
            .next_leaf(tree, leaf, face, ray, t_exit, counters)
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
    options: BeamOptions,
    /// Every object's screen rectangle for the camera it was made for.
    rectangles: OnceLock<(Camera, Vec<ScreenRectangle>)>,
}

/// Everything one tile's traversal works with: the grid and tile, the
/// membership tolerance, each sample's screen point, ray (made on first use),
/// best hit so far and last leaf tested, the stack of pending beams and the
/// counters.
struct TileTrace<'g> {
    grid: &'g SampleGrid,
    tile: &'g Tile,
    eps: f64,
    /// Area of one sample cell on the screen.
    cell_area: f64,
    points: Vec<Point>,
    rays: Vec<Option<Ray>>,
    best: Vec<Option<Hit>>,
    last_leaf: Vec<NodeId>,
    stack: Vec<Beam>,
    stats: &'g mut TraceStats,
    /// Per-sample costs and beams, when asked for.
    traces: Option<&'g mut [SampleTrace]>,
    /// Identifier of the next beam created.
    next_id: u32,
}

impl TileTrace<'_> {
    fn new_beam(&mut self, leaf: NodeId, polygon: ConvexPolygon, samples: Samples) {
        self.stats.beam.beams_created += 1;
        self.next_id = self.next_id.wrapping_add(1);
        self.stack.push(Beam {
            leaf,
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

    fn ray(&mut self, s: usize) -> Ray {
        *self.rays[s].get_or_insert_with(|| {
            self.grid
                .camera
                .primary_ray(self.points[s].0, self.points[s].1)
        })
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

/// `(min, max)` corners of the bounding box of some points.
fn bounding_box(points: impl Iterator<Item = Point>) -> (Point, Point) {
    points.fold(
        (
            (f64::INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NEG_INFINITY),
        ),
        |(lo, hi), p| {
            (
                (lo.0.min(p.0), lo.1.min(p.1)),
                (hi.0.max(p.0), hi.1.max(p.1)),
            )
        },
    )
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
        BeamTracer {
            objects,
            walk,
            links,
            options,
            rectangles: OnceLock::new(),
        }
    }

    fn tree(&self) -> &Octree {
        self.walk.tree()
    }

    /// The screen rectangles of all objects for `camera`, made once for the
    /// first camera seen; `None` for any other camera.
    fn rectangles_for(&self, camera: &Camera) -> Option<&[ScreenRectangle]> {
        let (made_for, rects) = self.rectangles.get_or_init(|| {
            let rects = self
                .tree()
                .object_bounds
                .iter()
                .map(|b| screen_rectangle(camera, b))
                .collect();
            (camera.clone(), rects)
        });
        same_camera(made_for, camera).then_some(rects.as_slice())
    }

    fn neighbour(&self, leaf: NodeId, face: Face, stats: &mut TraceStats) -> Option<NodeId> {
        stats.beam.neighbour_lookups += 1;
        stats.primary.neighbour_lookups += 1;
        match &self.links {
            Some(links) => links.neighbour(leaf, face),
            None => self
                .tree()
                .neighbour_samet(leaf, face, &mut stats.primary.levels_climbed),
        }
    }

    /// Pushes a beam into `leaf` with the part of `samples` inside `polygon`
    /// (all of them when `uncut`: the polygon is the one they were listed
    /// in); a small section lists its samples, a listed beam shrinks to
    /// their bounding box, and a beam with no sample is dropped.
    fn push(
        &self,
        t: &mut TileTrace,
        leaf: NodeId,
        polygon: ConvexPolygon,
        samples: &Samples,
        uncut: bool,
    ) {
        let eps = t.eps;
        let list: Vec<u32> = match samples {
            Samples::List(parent) if uncut => {
                t.new_beam(leaf, polygon, Samples::List(Rc::clone(parent)));
                return;
            }
            Samples::All if polygon.area() >= self.options.list_below_cells * t.cell_area => {
                t.new_beam(leaf, polygon, Samples::All);
                return;
            }
            Samples::All => {
                let mut list = Vec::new();
                scan::for_each_sample(t.grid, t.tile, &polygon, eps, |a, b, _| {
                    list.push(t.tile.slot(a, b) as u32)
                });
                t.stats.beam.samples_enumerated += list.len() as u64;
                list
            }
            Samples::List(parent) => {
                let (lo, hi) = polygon.bounds();
                let (lo, hi) = ((lo.0 - eps, lo.1 - eps), (hi.0 + eps, hi.1 + eps));
                parent
                    .iter()
                    .copied()
                    .filter(|&s| {
                        let p = t.points[s as usize];
                        lo.0 <= p.0
                            && p.0 <= hi.0
                            && lo.1 <= p.1
                            && p.1 <= hi.1
                            && polygon.contains_widened(p, eps)
                    })
                    .collect()
            }
        };
        if list.is_empty() || list.len() < self.options.threshold {
            self.hand_off(t, &list, leaf, false, t.next_id);
            return;
        }
        let (lo, hi) = bounding_box(list.iter().map(|&s| t.points[s as usize]));
        let polygon = polygon.clip_all(
            ConvexPolygon::rectangle(lo.0 - eps, lo.1 - eps, hi.0 + eps, hi.1 + eps).edges(),
        );
        t.new_beam(leaf, polygon, Samples::List(Rc::new(list)));
    }

    /// Sends `polygon` into `node` through its face `face`: to the node itself if it is a leaf, else, level by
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
        if n.is_leaf() {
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
        let (camera, tile, k) = (&t.grid.camera, t.tile, t.grid.k);
        let (x0, y0) = camera.lattice_point(tile.a0 as f64, tile.b0 as f64, k);
        let (x1, y1) = camera.lattice_point(tile.a1 as f64, tile.b1 as f64, k);
        let screen = ConvexPolygon::rectangle(x0, y1, x1, y0);
        let root = self.tree().root();
        if root.bounds.contains(camera.eye) {
            let leaf = self.tree().leaf_at_point(camera.eye);
            self.push(t, leaf, screen, &Samples::All, false);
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

    /// Tests the beam's samples against its occupied leaf; returns the
    /// samples still unfinished.
    fn test_samples(&self, t: &mut TileTrace, beam: Beam) -> Vec<u32> {
        let timer = t.timer(&self.options);
        let mut found: Vec<u32> = match beam.samples {
            Samples::All => {
                let mut found = Vec::new();
                scan::for_each_sample(t.grid, t.tile, &beam.polygon, t.eps, |a, b, _| {
                    found.push(t.tile.slot(a, b) as u32)
                });
                t.stats.beam.samples_enumerated += found.len() as u64;
                found
            }
            Samples::List(list) => Rc::try_unwrap(list).unwrap_or_else(|shared| (*shared).clone()),
        };
        stop_timer(timer, &mut t.stats.beam.enumeration_nanos);
        let timer = t.timer(&self.options);
        // Samples another beam already tested against this leaf are not tested again.
        let mut fresh = Vec::with_capacity(found.len());
        for &slot in &found {
            let s = slot as usize;
            t.trace(s, 1, beam.id);
            if t.last_leaf[s] == beam.leaf {
                t.stats.beam.samples_tested_again += 1;
            } else {
                t.last_leaf[s] = beam.leaf;
                fresh.push(s);
            }
        }
        // Each object is tested only by the samples inside its box's screen
        // rectangle: a ray outside it cannot meet the box.
        let rects = self.rectangles_for(&t.grid.camera);
        for &o in self.tree().objects(beam.leaf) {
            let rect = match rects {
                Some(rects) => rects[o as usize],
                None => screen_rectangle(&t.grid.camera, &self.tree().object_bounds[o as usize]),
            };
            let object = &self.objects[o as usize];
            for &s in &fresh {
                if !rect.contains(t.points[s]) {
                    continue;
                }
                t.stats.primary.intersection_tests += 1;
                t.trace(s, 1, beam.id);
                let ray = t.ray(s);
                if let Some(hit_t) = object.intersect(&ray) {
                    t.best[s] = Hit::earliest(
                        t.best[s],
                        Some(Hit {
                            t: hit_t,
                            object: o,
                        }),
                    );
                }
            }
        }
        let bounds = self.tree().node(beam.leaf).bounds;
        found.retain(|&slot| {
            let s = slot as usize;
            match t.best[s] {
                Some(hit) => hit.t > bounds.slab_unclipped(&t.ray(s)).1,
                None => true,
            }
        });
        stop_timer(timer, &mut t.stats.beam.intersection_nanos);
        found
    }

    /// Marks the samples of a beam piece that leaves the scene as carried by
    /// beam `id` (for `--show beams`).
    fn mark_leaving(&self, t: &mut TileTrace, piece: &ConvexPolygon, samples: &Samples, id: u32) {
        let mut inside = Vec::new();
        match samples {
            Samples::All => scan::for_each_sample(t.grid, t.tile, piece, t.eps, |a, b, _| {
                inside.push(t.tile.slot(a, b))
            }),
            Samples::List(list) => inside.extend(
                list.iter()
                    .map(|&s| s as usize)
                    .filter(|&s| piece.contains_widened(t.points[s], t.eps)),
            ),
        }
        for s in inside {
            t.trace(s, 0, id);
        }
    }

    /// Finishes these samples one by one, from `leaf` (or from the leaf
    /// after it, when the samples were already tested against it).
    fn hand_off(&self, t: &mut TileTrace, samples: &[u32], leaf: NodeId, tested: bool, id: u32) {
        if samples.is_empty() {
            return;
        }
        let timer = t.timer(&self.options);
        t.stats.beam.rays_handed_off += samples.len() as u64;
        for &slot in samples {
            let s = slot as usize;
            let ray = t.ray(s);
            let counters = &mut t.stats.primary;
            let before = counters.intersection_tests + counters.traversal_steps;
            t.best[s] = if tested {
                self.walk.trace_after(leaf, &ray, t.best[s], counters)
            } else {
                self.walk.trace_from(leaf, &ray, t.best[s], counters)
            };
            let cost = counters.intersection_tests + counters.traversal_steps - before;
            t.trace(s, cost, id);
        }
        stop_timer(timer, &mut t.stats.beam.handoff_nanos);
    }
}

/// An axis-aligned screen rectangle, or the whole screen.
#[derive(Clone, Copy)]
struct ScreenRectangle {
    min: Point,
    max: Point,
}

impl ScreenRectangle {
    #[inline]
    fn contains(&self, p: Point) -> bool {
        self.min.0 <= p.0 && p.0 <= self.max.0 && self.min.1 <= p.1 && p.1 <= self.max.1
    }
}

/// Whether two cameras are the same to the bit.
fn same_camera(a: &Camera, b: &Camera) -> bool {
    let bits = |c: &Camera| {
        [c.eye, c.forward, c.right, c.up].map(|v| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
    };
    bits(a) == bits(b)
}

/// The screen rectangle holding the projection of `bounds`, grown by a
/// relative 10^-9 (the whole screen when the box reaches the eye plane).
fn screen_rectangle(camera: &Camera, bounds: &Aabb) -> ScreenRectangle {
    let everything = ScreenRectangle {
        min: (f64::NEG_INFINITY, f64::NEG_INFINITY),
        max: (f64::INFINITY, f64::INFINITY),
    };
    let pick = |bit: bool, lo: f64, hi: f64| if bit { hi } else { lo };
    let mut corners = [(0.0, 0.0); 8];
    for (i, corner) in corners.iter_mut().enumerate() {
        let c = Vec3::new(
            pick(i & 1 != 0, bounds.min.x, bounds.max.x),
            pick(i & 2 != 0, bounds.min.y, bounds.max.y),
            pick(i & 4 != 0, bounds.min.z, bounds.max.z),
        );
        match camera.project_direction(c - camera.eye) {
            Some(p) => *corner = p,
            None => return everything,
        }
    }
    let (min, max) = bounding_box(corners.into_iter());
    // Far above the rounding of the projections, like the beams' tolerance.
    let grow = 1e-9
        * (1.0
            + min
                .0
                .abs()
                .max(min.1.abs())
                .max(max.0.abs())
                .max(max.1.abs()));
    ScreenRectangle {
        min: (min.0 - grow, min.1 - grow),
        max: (max.0 + grow, max.1 + grow),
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
        let mut t = TileTrace {
            grid,
            tile,
            eps: 1e-9 * x0.abs().max(y0.abs()).max(1.0),
            cell_area: cell * cell,
            points: tile.cells().map(|(a, b)| grid.screen_point(a, b)).collect(),
            rays: vec![None; n],
            best: vec![None; n],
            last_leaf: vec![NO_NODE; n],
            stack: Vec::new(),
            stats,
            traces,
            next_id: tile.a0.wrapping_mul(7919) ^ tile.b0.wrapping_mul(104_729),
        };
        self.start(&mut t);
        while let Some(beam) = t.stack.pop() {
            t.stats.beam.leaves_visited += 1;
            t.stats.primary.leaves_visited += 1;
            t.stats.primary.traversal_steps += 1;
            let node = *self.tree().node(beam.leaf);
            let (leaf, polygon, id) = (beam.leaf, beam.polygon, beam.id);
            let samples = if node.object_count > 0 {
                let unfinished = self.test_samples(&mut t, beam);
                if unfinished.len() < self.options.threshold.max(1) {
                    self.hand_off(&mut t, &unfinished, leaf, true, id);
                    continue;
                }
                Samples::List(Rc::new(unfinished))
            } else {
                t.stats.primary.empty_leaves_visited += 1;
                beam.samples
            };
            for face in Face::ALL {
                if !can_exit_through(&grid.camera, &node.bounds, face) {
                    continue;
                }
                let sign = exit_sign(face);
                let piece = Footprint::new(&grid.camera, &node.bounds, face, sign).clip(&polygon);
                if piece.is_empty() {
                    continue;
                }
                let uncut = piece == polygon;
                match self.neighbour(leaf, face, t.stats) {
                    Some(next) => self.enter(&mut t, next, face.opposite(), piece, &samples, uncut),
                    None if t.traces.is_some() => self.mark_leaving(&mut t, &piece, &samples, id),
                    None => {}
                }
            }
        }
        hits.copy_from_slice(&t.best);
        stop_timer(timer, &mut t.stats.beam.total_nanos);
    }
}
